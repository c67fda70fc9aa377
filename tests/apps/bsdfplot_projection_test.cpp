// bsdfplot's projection (direction <-> disk <-> page, equal area) and colour map (apps/bsdfplot).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include <bsdfplot/colormap.h>
#include <bsdfplot/projection.h>
#include <libreduce/bsdf/bsdf.h>

#include "bsdfplot_helpers.h"

using namespace bsdfplot_test;

// ------------------------------------------------------------------ projection

TEST_CASE("bsdfplot projection: direction -> disk -> direction round trip, both hemispheres") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 20000; ++k) {
        const int side = k % 2 ? 1 : -1;
        // Uniform on the hemisphere, plus the pole and the horizon.
        double z = u(rng);
        if (k < 4) z = k < 2 ? 1.0 : 0.0;
        const double phi = 2 * bsdf::kPi * u(rng), s = std::sqrt(1 - z * z);
        const bsdf::Vec3 d{s * std::cos(phi), s * std::sin(phi), side * z};
        const bsdf::Point2 p = bsdfplot::direction_to_disk(d);
        REQUIRE(p.x * p.x + p.y * p.y <= 1 + 1e-12);
        const bsdf::Vec3 e = bsdfplot::disk_to_direction(p, side);
        CHECK(std::fabs(e.x - d.x) < 1e-12);
        CHECK(std::fabs(e.y - d.y) < 1e-12);
        CHECK(std::fabs(e.z - d.z) < 1e-12);
        // The documented formula: radius sqrt(2) sin(theta/2), azimuth kept.
        const double theta = std::acos(std::fabs(d.z));
        CHECK(std::hypot(p.x, p.y) == doctest::Approx(std::sqrt(2.0) * std::sin(theta / 2)).epsilon(1e-12));
        if (s > 1e-6) CHECK(std::fabs(std::remainder(std::atan2(p.y, p.x) - phi, 2 * bsdf::kPi)) < 1e-9);
    }
}

TEST_CASE("bsdfplot projection: disk -> direction -> disk round trip, unit vectors, page round trip") {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    const bsdfplot::DiskLayout layout{260, 300, 200};
    for (int k = 0; k < 20000; ++k) {
        const bsdf::Point2 p{u(rng), u(rng)};
        if (p.x * p.x + p.y * p.y > 1) continue;
        const bsdf::Vec3 d = bsdfplot::disk_to_direction(p, k % 2 ? 1 : -1);
        CHECK(bsdf::length(d) == doctest::Approx(1).epsilon(1e-12));
        CHECK((d.z >= 0) == (k % 2 == 1));
        const bsdf::Point2 r = bsdfplot::direction_to_disk(d);
        CHECK(std::fabs(r.x - p.x) < 1e-12);
        CHECK(std::fabs(r.y - p.y) < 1e-12);
        const bsdfplot::PagePoint g = bsdfplot::disk_to_page(p, layout);
        const bsdf::Point2 back = bsdfplot::page_to_disk(g, layout);
        CHECK(std::fabs(back.x - p.x) < 1e-12);
        CHECK(std::fabs(back.y - p.y) < 1e-12);
    }
    // Disk +Y is page up, +X right.
    const bsdfplot::PagePoint up = bsdfplot::disk_to_page({0, 1}, layout), right = bsdfplot::disk_to_page({1, 0}, layout);
    CHECK(up.x == 260);
    CHECK(up.y == 100);
    CHECK(right.x == 460);
    CHECK(right.y == 300);
    for (double t = 0; t <= 90; t += 7.5)
        CHECK(bsdfplot::radius_to_theta(bsdfplot::theta_to_radius(t * kDeg)) == doctest::Approx(t * kDeg).epsilon(1e-12));
    CHECK(bsdfplot::theta_to_radius(bsdf::kPi / 2) == doctest::Approx(1).epsilon(1e-15));
}

TEST_CASE("bsdfplot projection: equal area (solid angle = 2 x disk area)") {
    // Rings: the band [t0, t1] holds 2 pi (cos t0 - cos t1) sr and covers
    // pi (r1^2 - r0^2) of the disk.
    for (int t0 = 0; t0 < 90; t0 += 5) {
        const double a = t0 * kDeg, b = (t0 + 5) * kDeg;
        const double r0 = bsdfplot::theta_to_radius(a), r1 = bsdfplot::theta_to_radius(b);
        CHECK(2 * bsdf::kPi * (std::cos(a) - std::cos(b)) == doctest::Approx(2 * bsdf::kPi * (r1 * r1 - r0 * r0)));
    }
    // Any region: points uniform on the disk become directions uniform on the
    // hemisphere (mean cos theta 1/2, mean cos^2 theta 1/3, octants equally filled).
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    double m1 = 0, m2 = 0;
    int n = 0, cap = 0;
    for (int k = 0; k < 400000; ++k) {
        const bsdf::Point2 p{u(rng), u(rng)};
        if (p.x * p.x + p.y * p.y >= 1) continue;
        const bsdf::Vec3 d = bsdfplot::disk_to_direction(p, 1);
        m1 += d.z;
        m2 += d.z * d.z;
        cap += d.z > std::cos(40 * kDeg) && d.x > 0 && d.y > 0;
        ++n;
    }
    CHECK(m1 / n == doctest::Approx(0.5).epsilon(0.005));
    CHECK(m2 / n == doctest::Approx(1.0 / 3).epsilon(0.005));
    // The 0-40 degree cap's quarter holds (1 - cos 40)/4 of the hemisphere.
    CHECK(double(cap) / n == doctest::Approx((1 - std::cos(40 * kDeg)) / 4).epsilon(0.02));
}

// ------------------------------------------------------------------ colour map

TEST_CASE("bsdfplot colormap: viridis ends, increasing lightness, colour -> position round trip") {
    CHECK(packed(bsdfplot::colormap(0)) == 0xff440154u);
    CHECK(packed(bsdfplot::colormap(1)) == 0xfffde725u);
    CHECK(packed(bsdfplot::colormap(-3)) == 0xff440154u);
    CHECK(packed(bsdfplot::colormap(7)) == 0xfffde725u);
    double last = -1;
    for (int k = 0; k <= 1000; ++k) {
        const double t = k / 1000.0;
        const bsdfplot::Rgb c = bsdfplot::colormap(t);
        const double L = bsdfplot::lightness(c);
        CHECK(L > last);  // perceptual order: brighter is higher
        last = L;
        // Through 8-bit sRGB, as a PNG stores it, and back.
        const std::uint32_t v = packed(c);
        const bsdfplot::Rgb r{((v >> 16) & 255) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0};
        CHECK(std::fabs(bsdfplot::colormap_position(r) - t) < 0.01);
        CHECK(std::fabs(bsdfplot::colormap_position(c) - t) < 1e-9);
    }
}

TEST_CASE("bsdfplot colormap: the value scale and its inverse") {
    const bsdfplot::ColourScale log{0.01, 100, true}, lin{2, 6, false};
    for (double t = 0; t <= 1; t += 0.05) {
        CHECK(log.position(log.value(t)) == doctest::Approx(t).epsilon(1e-12).scale(1));
        CHECK(lin.position(lin.value(t)) == doctest::Approx(t).epsilon(1e-12).scale(1));
    }
    CHECK(log.position(1) == doctest::Approx(0.5));
    CHECK(log.position(0) == 0);
    CHECK(log.position(1e9) == 1);
    CHECK(lin.position(3) == doctest::Approx(0.25));
    // A zero minimum on a log scale: the bar starts at the smallest positive value.
    const bsdfplot::ColourScale z = bsdfplot::make_scale(0, 0.5, 8, true);
    CHECK(z.log);
    CHECK(z.lo == 0.5);
    CHECK(bsdfplot::bottom_is_positive_min(0, 0.5, true));
    CHECK_FALSE(bsdfplot::bottom_is_positive_min(0, 0.5, false));
    CHECK_FALSE(bsdfplot::bottom_is_positive_min(0.1, 0.1, true));
    // Constant slices: one colour (the top); all zero: the bottom.
    const bsdfplot::ColourScale c = bsdfplot::make_scale(0.3, 0.3, 0.3 * (1 + 1e-12), true);
    CHECK(c.position(0.3) == 1);
    CHECK(c.position(0.3 * (1 + 1e-12)) == 1);
    CHECK(bsdfplot::make_scale(0, 0, 0, true).position(0) == 0);
}
