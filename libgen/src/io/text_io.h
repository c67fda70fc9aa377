// Small text helpers shared by libgen's readers and writers (private header).
#pragma once

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <libreduce/core/error.h>

namespace bsdf::detail {

// The whole file; `from` says who asked (an include line, or the file itself).
inline std::string read_text(const std::filesystem::path& p, const FileLoc& from) {
    std::ifstream f(p, std::ios::binary);
    if (!f) throw InputError(from, "cannot open '" + p.string() + "'");
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

// The shortest decimal that reads back as the same double.
inline std::string shortest(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

}  // namespace bsdf::detail
