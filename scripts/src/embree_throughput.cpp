// Embree's raw throughput on a CFS scene, the ceiling for the photon sampler
// (scripts/bench-genbsdf): random rays from just outside the room-side aperture
// plane into the device, cosine distributed about -Z, one rtcIntersect1 each, on
// all cores.    embree_throughput [-n rays] scene-file ...    -> "<rays/s> <hit fraction>"
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include <libgen/trace/embree_scene.h>
#include <libgen/trace/rng.h>
#include <libgen/io/scene_input.h>

int main(int argc, char** argv) {
    std::uint64_t n = 20000000;
    int i = 1;
    if (i + 1 < argc && std::strcmp(argv[i], "-n") == 0) {
        n = std::strtoull(argv[i + 1], nullptr, 10);
        i += 2;
    }
    std::vector<std::filesystem::path> files(argv + i, argv + argc);
    if (files.empty()) {
        std::fprintf(stderr, "usage: embree_throughput [-n rays] scene ...\n");
        return 2;
    }
    try {
        const bsdf::Scene scene = bsdf::load_scene(files, bsdf::ReadOptions{});
        const bsdf::Bounds b = scene.bounds();
        bsdf::EmbreeDevice dev;
        bsdf::EmbreeScene rt(dev, scene);
        const std::uint64_t chunk = 65536, chunks = (n + chunk - 1) / chunk;
        std::atomic<std::uint64_t> hits{0};
        const auto t0 = std::chrono::steady_clock::now();
        tbb::parallel_for(std::uint64_t(0), chunks, [&](std::uint64_t c) {
            bsdf::Rng rng = bsdf::Rng::for_item(1, 0, c, 0);
            std::uint64_t h = 0;
            const std::uint64_t k1 = std::min(n, (c + 1) * chunk);
            for (std::uint64_t k = c * chunk; k < k1; ++k) {
                const bsdf::Vec3 o{b.lo.x + rng.uniform() * (b.hi.x - b.lo.x),
                                   b.lo.y + rng.uniform() * (b.hi.y - b.lo.y), b.hi.z + 1e-5};
                const double r = std::sqrt(rng.uniform()), phi = 2 * bsdf::kPi * rng.uniform();
                const bsdf::Vec3 d{r * std::cos(phi), r * std::sin(phi), -std::sqrt(std::max(0.0, 1 - r * r))};
                h += rt.intersect(o, d, 0, 1e30).hit;
            }
            hits += h;
        });
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("%.4g %.4f\n", double(n) / s, double(hits) / double(n));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "embree_throughput: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
