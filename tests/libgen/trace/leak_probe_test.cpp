#include <doctest/doctest.h>

#include <cmath>

#include <libgen/trace/embree_scene.h>
#include <libgen/trace/leak_probe.h>

using namespace bsdf;

TEST_CASE("leak_probe: the slat is 3 m x 4 cm at 20 degrees, every ray aimed at it counts") {
    for (int n : {1, 4}) {
        const Scene s = tessellated_slat(n);
        CHECK(s.triangle_count() == std::size_t(2 * n * n));
        CHECK(s.total_area() == doctest::Approx(3 * 0.04).epsilon(1e-12));
        const Bounds b = s.bounds();
        CHECK(b.lo.x == doctest::Approx(-1.5));
        CHECK(b.hi.x == doctest::Approx(1.5));
        CHECK(b.hi.y - b.lo.y == doctest::Approx(0.04 * std::cos(20 * kPi / 180)));
        CHECK(b.hi.z - b.lo.z == doctest::Approx(0.04 * std::sin(20 * kPi / 180)));
    }
    // The rays find the slat they are aimed at (robust mode: none lost), and miss
    // a slat moved out of their way: every one of those is counted.
    EmbreeDevice dev;
    CHECK(leaked_rays(EmbreeScene(dev, tessellated_slat(1), EmbreeMode::robust), 100000, 3) == 0);
    Scene away = tessellated_slat(1);
    for (Vec3& v : away.vertices) v.x += 10;
    CHECK(leaked_rays(EmbreeScene(dev, away), 1000, 3) == 1000);
}
