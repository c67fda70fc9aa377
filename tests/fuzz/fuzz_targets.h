// The fuzz targets (scripts/fuzz): one entry per way bytes get into the tools.
// Each returns 0 for input handled, including input refused with InputError or
// UsageError (the one-line errors the tools print); any other exception, crash,
// sanitizer report, leak or hang is a finding. The same functions replay the
// findings kept in tests/data/fuzz/<target>/ in the normal suite (regression_test.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fuzzing {

using Target = int (*)(const std::uint8_t* data, std::size_t size);

int fuzz_mgf(const std::uint8_t* data, std::size_t size);       // MGF reader
int fuzz_radiance(const std::uint8_t* data, std::size_t size);  // Radiance scene reader, no !commands
int fuzz_obj(const std::uint8_t* data, std::size_t size);       // OBJ, then "\n#@MTL\n", then its MTL
int fuzz_xml(const std::uint8_t* data, std::size_t size);       // BSDF XML -> Bsdf, queried
int fuzz_grid(const std::uint8_t* data, std::size_t size);      // rttree_reduce's input, reduced

struct NamedTarget {
    const char* name;
    Target fn;
};
// Every target by name (the folder names under tests/data/fuzz).
const std::vector<NamedTarget>& targets();

}  // namespace fuzzing
