// How many rays pass through a tessellated slat in Embree's fast and robust modes
// (the measurement behind kFastLeakLimit, libgen/trace/embree_scene.h).
//
//   embree_leak [rays]   (default 2e7 per row)
//
// The slat is 3 m x 4 cm, tilted 20 degrees, as n x n quads (two triangles each);
// every ray aims at a point at least 1% of the slat's width inside it, from
// directions at most 80 degrees off the slat's normal (no grazing), so every miss
// is a leak through an edge. Prints per mode and n: misses, their fraction, and
// fast_mode_leak's estimate (the automatic mode is fast where it is at most 1e-5).
#include <libgen/scene/material.h>
#include <libgen/scene/scene.h>
#include <libgen/trace/embree_scene.h>
#include <libgen/trace/rng.h>

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace bsdf;

namespace {

Scene slat(int n) {
    Scene s;
    const std::uint32_t m = s.add_material(Material::lambertian("white", 0.5));
    const std::uint32_t obj = s.object_index("slat");
    const double c = std::cos(20 * kPi / 180), sn = std::sin(20 * kPi / 180);
    std::vector<std::uint32_t> v;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const double x = -1.5 + 3.0 * i / n, y = 0.04 * j / n;
            v.push_back(s.add_vertex({x, y * c, y * sn - 0.02}));
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const std::uint32_t a = v[std::size_t(j * (n + 1) + i)], b = a + 1, d = a + std::uint32_t(n) + 1;
            s.add_face(std::vector<std::uint32_t>{a, b, d + 1, d}, m, m, obj);
        }
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    const long rays = argc > 1 ? std::atol(argv[1]) : 20000000L;
    const double c = std::cos(20 * kPi / 180), sn = std::sin(20 * kPi / 180);
    const Vec3 normal{0, -sn, c};  // of the tilted slat (y' = (0, c, sn))
    const Vec3 along{0, c, sn};
    std::printf("%-7s %4s %10s %8s %10s %10s\n", "mode", "n", "rays", "misses", "fraction", "estimate");
    for (int n : {1, 4, 16, 64})
      for (EmbreeMode mode : {EmbreeMode::fast, EmbreeMode::robust}) {
        const Scene scene = slat(n);
        EmbreeDevice dev;
        EmbreeScene rt(dev, scene, mode);
        Rng rng(7);
        long miss = 0;
        for (long k = 0; k < rays; ++k) {
            const double x = -1.5 + 3 * (0.01 + 0.98 * rng.uniform()), y = 0.04 * (0.01 + 0.98 * rng.uniform());
            const Vec3 target = Vec3{x, 0, -0.02} + along * y;
            // Uniform in solid angle within 80 degrees of the normal.
            const double z = 1 - rng.uniform() * (1 - std::cos(80 * kPi / 180)), r = std::sqrt(1 - z * z);
            const double phi = 2 * kPi * rng.uniform();
            const Vec3 d = normal * z + Vec3{1, 0, 0} * (r * std::cos(phi)) + along * (r * std::sin(phi));
            if (!rt.intersect(target - d * 0.5, d, 0, 10).hit) ++miss;
        }
        std::printf("%-7s %4d %10ld %8ld %10.3g %10.3g\n", rt.robust() ? "robust" : "fast", n, rays, miss,
                    double(miss) / double(rays), fast_mode_leak(scene));
    }
}
