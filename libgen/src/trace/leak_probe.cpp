#include <libgen/trace/leak_probe.h>

#include <cmath>
#include <vector>

#include <libgen/scene/material.h>
#include <libgen/trace/rng.h>

namespace bsdf {

namespace {

constexpr double kTilt = 20 * kPi / 180;
// The slat's unit vector across its width, and its normal.
const Vec3 kAcross{0, std::cos(kTilt), std::sin(kTilt)};
const Vec3 kNormal{0, -std::sin(kTilt), std::cos(kTilt)};
constexpr double kWidth = 0.04;

}  // namespace

Scene tessellated_slat(int n) {
    Scene s;
    const std::uint32_t m = s.add_material(Material::lambertian("white", 0.5));
    const std::uint32_t obj = s.object_index("slat");
    std::vector<std::uint32_t> v;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) v.push_back(s.add_vertex(Vec3{-1.5 + 3.0 * i / n, 0, -0.02} + kAcross * (kWidth * j / n)));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const std::uint32_t a = v[std::size_t(j * (n + 1) + i)], b = a + 1, d = a + std::uint32_t(n) + 1;
            s.add_face(std::vector<std::uint32_t>{a, b, d + 1, d}, m, m, obj);
        }
    return s;
}

long leaked_rays(const EmbreeScene& rt, long rays, std::uint64_t seed) {
    Rng rng(seed);
    const double zmin = std::cos(80 * kPi / 180);
    long miss = 0;
    for (long k = 0; k < rays; ++k) {
        const double x = -1.5 + 3 * (0.01 + 0.98 * rng.uniform()), y = kWidth * (0.01 + 0.98 * rng.uniform());
        const Vec3 target = Vec3{x, 0, -0.02} + kAcross * y;
        const double z = 1 - rng.uniform() * (1 - zmin), r = std::sqrt(1 - z * z), phi = 2 * kPi * rng.uniform();
        const Vec3 d = kNormal * z + Vec3{1, 0, 0} * (r * std::cos(phi)) + kAcross * (r * std::sin(phi));
        miss += !rt.intersect(target - d * 0.5, d, 0, 10).hit;
    }
    return miss;
}

}  // namespace bsdf
