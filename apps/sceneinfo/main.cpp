// sceneinfo: loads scene files (MGF, Radiance, OBJ) as genbsdf does and reports
// faces, triangles, area, bounding box, materials, genBSDF's device checks and the
// load time; optionally writes the scene as MGF. Used by scripts/bench-load-obj.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/scene_input.h>
#include <libreduce/core/output_file.h>
#include <libreduce/core/error.h>

int main(int argc, char** argv) {
    std::vector<std::string> files;
    std::string mgf_out;
    double obj_unit = 1, tolerance = bsdf::kDefaultAreaTolerance;
    bool quiet = false;
    CLI::App app{"sceneinfo: load a CFS scene and summarise it"};
    app.add_option("files", files, "scene files (.mgf, .obj, anything else is Radiance)")->required();
    app.add_option("--obj-unit", obj_unit, "metres per OBJ unit")->capture_default_str();
    app.add_option("--tolerance", tolerance, "relative area tolerance for curved primitives")->capture_default_str();
    app.add_option("--mgf", mgf_out, "write the loaded scene as MGF to this file");
    app.add_flag("-q,--quiet", quiet, "no warnings on stderr");
    CLI11_PARSE(app, argc, argv);
    try {
        bsdf::ReadOptions o;
        o.obj_unit = obj_unit;
        o.area_tolerance = tolerance;
        if (!quiet) o.warn = [](const std::string& w) { std::fprintf(stderr, "sceneinfo: warning: %s\n", w.c_str()); };
        auto cpu = [] {
            rusage r{};
            getrusage(RUSAGE_SELF, &r);
            return double(r.ru_utime.tv_sec + r.ru_stime.tv_sec) + 1e-6 * double(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
        };
        const double c0 = cpu();
        const auto t0 = std::chrono::steady_clock::now();
        const bsdf::Scene s = bsdf::load_scene(std::vector<std::filesystem::path>(files.begin(), files.end()), o);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu_secs = cpu() - c0;
        const bsdf::Bounds b = s.bounds();
        std::printf("faces %zu\ntriangles %zu\nvertices %zu\narea %.9g\n", s.face_count(), s.triangle_count(),
                    s.vertices.size(), s.total_area());
        std::printf("bounds %.9g %.9g %.9g %.9g %.9g %.9g\n", b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z);
        for (const auto& [name, n] : s.faces_per_material()) std::printf("material %s faces %zu\n", name.c_str(), n);
        try {
            for (const auto& w : bsdf::check_device(b).warnings) std::printf("check %s\n", w.c_str());
        } catch (const bsdf::InputError& e) {
            std::printf("check %s\n", e.what());
        }
        rusage ru{};
        getrusage(RUSAGE_SELF, &ru);
        std::printf("load_seconds %.6f\nload_cpu_seconds %.6f\nfaces_per_second %.0f\npeak_rss_kb %ld\n", secs,
                    cpu_secs, secs > 0 ? double(s.face_count()) / secs : 0.0, ru.ru_maxrss);
        if (!mgf_out.empty()) {
            std::ostringstream f;
            bsdf::write_mgf(f, s);
            bsdf::write_output_file(mgf_out, f.str());
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sceneinfo: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
