// libFuzzer's entry point for one target, chosen at compile time
// (FASTBSDF_FUZZ_TARGET=fuzz_mgf, ...; tests/fuzz/CMakeLists.txt).
#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return fuzzing::FASTBSDF_FUZZ_TARGET(data, size);
}
