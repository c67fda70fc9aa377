// Every input the fuzzers found a problem with (tests/data/fuzz/<target>/) runs
// through its target again, uninstrumented: it must be handled (read or refused
// with a one-line error), never crash or throw anything else.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_targets.h"

namespace fs = std::filesystem;

TEST_CASE("every kept fuzz finding is handled by its target") {
    const fs::path root = fs::path(FASTBSDF_TEST_DATA) / "fuzz";
    REQUIRE(fs::is_directory(root));
    int files = 0;
    for (const fuzzing::NamedTarget& t : fuzzing::targets()) {
        const fs::path dir = root / t.name;
        if (!fs::is_directory(dir)) continue;
        std::vector<fs::path> inputs;
        for (const auto& e : fs::directory_iterator(dir))
            if (e.is_regular_file()) inputs.push_back(e.path());
        std::sort(inputs.begin(), inputs.end());
        for (const fs::path& p : inputs) {
            CAPTURE(p.string());
            std::ifstream f(p, std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
            CHECK(t.fn(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) == 0);
            ++files;
        }
    }
    MESSAGE(files << " kept fuzz inputs replayed");
    CHECK(files > 0);
}

TEST_CASE("the targets handle empty and tiny input") {
    const std::uint8_t bytes[] = {'v', ' ', '1', '\n', 0, 255};
    for (const fuzzing::NamedTarget& t : fuzzing::targets()) {
        CAPTURE(t.name);
        for (std::size_t n = 0; n <= sizeof bytes; ++n) CHECK(t.fn(bytes, n) == 0);
    }
}
