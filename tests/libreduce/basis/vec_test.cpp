#include <doctest/doctest.h>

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
