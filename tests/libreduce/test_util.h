// Helpers shared by the libreduce tests: grids from text, files in tests/data.
#pragma once

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <libreduce/tree/grid.h>

namespace testing {

inline std::string data_path(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/" + name; }

inline std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

// A FILE* over an in-memory text or byte string (fmemopen), closed on scope exit.
struct MemFile {
    std::string bytes;
    std::FILE* f = nullptr;
    explicit MemFile(std::string b) : bytes(std::move(b)) {
        f = fmemopen(bytes.empty() ? nullptr : bytes.data(), bytes.size(), "r");
        if (!f) f = std::tmpfile();  // fmemopen of an empty buffer
    }
    ~MemFile() { if (f) std::fclose(f); }
    operator std::FILE*() const { return f; }
};

// The Radiance regression input: floor(40*sin(pi*k/256)), k = 1..256.
inline std::string regression_input() {
    std::string s;
    for (int k = 1; k <= 256; ++k) s += std::to_string(int(std::floor(40 * std::sin(M_PI * k / 256)))) + "\n";
    return s;
}

inline bsdf::Grid grid_from_text(int rank, int log2, const std::string& text) {
    bsdf::Grid g(rank, log2);
    MemFile f(text);
    bsdf::read_grid(f, "test", bsdf::GridFormat::Ascii, g);
    return g;
}

}  // namespace testing
