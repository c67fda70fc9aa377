#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <libreduce/basis/vec.h>

using namespace bsdf;

TEST_CASE("vec: dot, cross and normalize") {
    const Vec3 x{1, 0, 0}, y{0, 1, 0};
    CHECK(dot(x, y) == 0.0);
    CHECK(cross(x, y) == Vec3{0, 0, 1});  // right-handed
    CHECK(length(normalize(Vec3{3, 4, 12})) == doctest::Approx(1.0));
    CHECK(length(Vec3{3, 4, 12}) == doctest::Approx(13.0));
}

TEST_CASE("vec: frame round trip and orthonormality") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int k = 0; k < 1000; ++k) {
        const Vec3 n = normalize(Vec3{u(rng), u(rng), u(rng)});
        const Frame f = Frame::from_normal(n);
        CHECK(dot(f.s, f.t) == doctest::Approx(0.0).epsilon(1e-12));
        CHECK(dot(f.s, f.n) == doctest::Approx(0.0).epsilon(1e-12));
        CHECK(length(f.s) == doctest::Approx(1.0));
        CHECK(dot(cross(f.s, f.t), f.n) == doctest::Approx(1.0));  // right-handed
        const Vec3 v{u(rng), u(rng), u(rng)};
        const Vec3 back = f.to_world(f.to_local(v));
        CHECK(length(back - v) < 1e-12);
    }
}

TEST_CASE("vec: direction_from_angles follows tensor-tree.md §13") {
    const Vec3 d = direction_from_angles(kPi / 2, 0, 1);
    CHECK(d.x == doctest::Approx(1.0));
    const Vec3 b = direction_from_angles(0, 0, -1);
    CHECK(b.z == -1.0);
}

TEST_CASE("vec: sincos_turn is sin and cos of 2 pi v to a few ulps") {
    // Dense sweep, the quadrant and fold points and their neighbours, and values
    // outside [0, 1) (taken modulo 1).
    double worst = 0, norm = 0;
    auto check = [&](double v) {
        double s, c;
        sincos_turn(v, s, c);
        const double a = 2 * kPi * (v - std::floor(v));
        worst = std::max({worst, std::fabs(s - std::sin(a)), std::fabs(c - std::cos(a))});
        norm = std::max(norm, std::fabs(s * s + c * c - 1));
    };
    for (int i = 0; i <= 1000000; ++i) check(i / 1000000.0 * 0.999999999);
    for (double q : {0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875})
        for (double d : {0.0, 1e-17, 1e-12, -1e-12, 1e-6})
            if (q + d >= 0) check(q + d);
    for (double v : {1.0, 1.25, -0.25, 3.7, -2.1}) check(v);
    CHECK(worst < 1e-15);
    CHECK(norm < 1e-15);
    double s, c;
    sincos_turn(0.25, s, c);
    CHECK(s == 1.0);
    CHECK(std::fabs(c) < 1e-16);
    sincos_turn(0, s, c);
    CHECK(s == 0.0);
    CHECK(c == 1.0);
    for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
        sincos_turn(bad, s, c);
        CHECK(std::isnan(s));
        CHECK(std::isnan(c));
    }
}
