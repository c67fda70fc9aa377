// Helpers for the scene tests: data paths (tests/data copies first, so the suite
// runs without ../shared), warning capture, temporary files.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <libgen/io/scene_input.h>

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

// Brute-force first hit along a ray (Moller-Trumbore over all triangles): the
// triangle index, or -1. For checking known geometric properties of small models.
inline long first_hit(const bsdf::Scene& s, bsdf::Vec3 org, bsdf::Vec3 dir, double* t_hit = nullptr) {
    long best = -1;
    double tbest = 1e300;
    for (std::size_t i = 0; i < s.triangles.size(); ++i) {
        const auto& t = s.triangles[i];
        const bsdf::Vec3 a = s.vertices[t.v[0]], e1 = s.vertices[t.v[1]] - a, e2 = s.vertices[t.v[2]] - a;
        const bsdf::Vec3 p = bsdf::cross(dir, e2);
        const double det = bsdf::dot(e1, p);
        if (std::fabs(det) < 1e-18) continue;
        const bsdf::Vec3 q = org - a;
        const double u = bsdf::dot(q, p) / det;
        if (u < 0 || u > 1) continue;
        const bsdf::Vec3 r = bsdf::cross(q, e1);
        const double v = bsdf::dot(dir, r) / det;
        if (v < 0 || u + v > 1) continue;
        const double d = bsdf::dot(e2, r) / det;
        if (d > 1e-9 && d < tbest) {
            tbest = d;
            best = long(i);
        }
    }
    if (t_hit) *t_hit = tbest;
    return best;
}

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
