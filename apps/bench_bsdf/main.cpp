// bench_bsdf: timings of the BSDF document library (issue 3), run by
// scripts/bench-bsdf: load time of an XML file (parse + Bsdf construction),
// evaluations per second, sampling per second (one incident direction, i.e. the
// cached table, and random incident directions), single thread.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

bsdf::Vec3 random_direction(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    const double z = 2 * u(rng) - 1, phi = 2 * bsdf::kPi * u(rng), s = std::sqrt(std::max(0.0, 1 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
}

struct BenchConfig {
    std::vector<std::string> files;
    int repeats = 5;
    long queries = 2000000;
    long samples = 2000000;
};

}  // namespace

int main(int argc, char** argv) {
    BenchConfig cfg;
    CLI::App app{"bench_bsdf: load, query and sampling speed of BSDF XML files"};
    app.add_option("files", cfg.files, "BSDF XML files")->required();
    app.add_option("--repeats", cfg.repeats, "load repetitions (the median is reported)");
    app.add_option("--queries", cfg.queries, "evaluations per file");
    app.add_option("--samples", cfg.samples, "samples per file");
    CLI11_PARSE(app, argc, argv);
    try {
        std::printf("%-40s %9s %9s %12s %12s %12s %12s %12s\n", "file", "parse s", "build s", "eval/s", "eval/s",
                    "dhemi/s", "sample/s", "sample/s");
        std::printf("%-40s %9s %9s %12s %12s %12s %12s %12s\n", "", "", "", "(random)", "(radiance)", "(random in)",
                    "(fixed in)", "(random in)");
        for (const std::string& f : cfg.files) {
            std::vector<double> parse, build;
            std::unique_ptr<bsdf::Bsdf> b;
            for (int r = 0; r < cfg.repeats; ++r) {
                const auto t0 = Clock::now();
                bsdf::BsdfDocument doc = bsdf::read_bsdf_document(f);
                const auto t1 = Clock::now();
                b = std::make_unique<bsdf::Bsdf>(doc);
                const auto t2 = Clock::now();
                parse.push_back(seconds(t0, t1));
                build.push_back(seconds(t1, t2));
            }
            std::sort(parse.begin(), parse.end());
            std::sort(build.begin(), build.end());
            std::mt19937_64 rng(1);
            std::uniform_real_distribution<double> u(0, 1);
            std::vector<bsdf::Vec3> dirs(4096);
            for (auto& d : dirs) d = random_direction(rng);
            double sink = 0;
            auto t0 = Clock::now();
            for (long k = 0; k < cfg.queries; ++k) sink += b->eval(dirs[k & 4095], dirs[(k * 7 + 13) & 4095]);
            const double eval_rate = cfg.queries / seconds(t0, Clock::now());
            t0 = Clock::now();
            for (long k = 0; k < cfg.queries; ++k) sink += b->eval_radiance(dirs[k & 4095], dirs[(k * 7 + 13) & 4095]);
            const double radiance_rate = cfg.queries / seconds(t0, Clock::now());
            const long nh = cfg.queries / 10;
            t0 = Clock::now();
            for (long k = 0; k < nh; ++k) sink += b->direct_hemi(dirs[k & 4095]);
            const double hemi_rate = nh / seconds(t0, Clock::now());
            const bsdf::Vec3 fixed = bsdf::direction_from_angles(0.6, 1.1, 1);
            t0 = Clock::now();
            for (long k = 0; k < cfg.samples; ++k) sink += b->sample(fixed, u(rng), {u(rng), u(rng)}).direction.z;
            const double fixed_rate = cfg.samples / seconds(t0, Clock::now());
            const long nr = cfg.samples / 10;
            t0 = Clock::now();
            for (long k = 0; k < nr; ++k) sink += b->sample(dirs[k & 4095], u(rng), {u(rng), u(rng)}).direction.z;
            const double random_rate = nr / seconds(t0, Clock::now());
            std::string name = f.substr(f.find_last_of('/') + 1);
            if (name.size() > 40) name = name.substr(0, 40);
            std::printf("%-40s %9.4f %9.4f %12.3g %12.3g %12.3g %12.3g %12.3g\n", name.c_str(),
                        parse[parse.size() / 2], build[build.size() / 2], eval_rate, radiance_rate, hemi_rate,
                        fixed_rate, random_rate);
            if (sink == 12345.678) std::printf(" ");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_bsdf: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
