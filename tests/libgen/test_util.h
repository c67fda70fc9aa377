// Helpers for the scene tests: data paths (tests/data copies first, so the suite
// runs without ../shared), warning capture, temporary files.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <libgen/scene_input.h>

namespace testutil {

inline std::filesystem::path geometry(const std::string& name) {
    const std::filesystem::path local = std::filesystem::path(FASTBSDF_TEST_DATA) / "geometry" / name;
    if (std::filesystem::exists(local)) return local;
    return std::filesystem::path(FASTBSDF_SHARED_DATA) / "geometry" / name;
}

inline std::filesystem::path model(const std::string& name) { return std::filesystem::path(FASTBSDF_MODELS) / name; }

struct Warnings {
    std::vector<std::string> list;
    bsdf::ReadOptions options() {
        bsdf::ReadOptions o;
        o.warn = [this](const std::string& s) { list.push_back(s); };
        return o;
    }
    bool any(const std::string& needle) const {
        for (const auto& w : list)
            if (w.find(needle) != std::string::npos) return true;
        return false;
    }
    std::size_t count(const std::string& needle) const {
        std::size_t n = 0;
        for (const auto& w : list) n += w.find(needle) != std::string::npos;
        return n;
    }
};

struct TempDir {
    std::filesystem::path path;
    TempDir() {
        std::string t = (std::filesystem::temp_directory_path() / "libgen-XXXXXX").string();
        path = mkdtemp(t.data());
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    std::filesystem::path write(const std::string& name, const std::string& text) const {
        const auto p = path / name;
        std::ofstream(p, std::ios::binary) << text;
        return p;
    }
};

// The message of the InputError thrown by f, or "" if none.
template <class F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const bsdf::InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace testutil
