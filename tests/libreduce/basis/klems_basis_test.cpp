#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include <libreduce/core/error.h>
#include <libreduce/basis/klems_basis.h>

#include "klems_edge_vectors.h"

using namespace bsdf;

namespace {
constexpr double kDeg = kPi / 180;
Vec3 vec(double t, double p, int side) { return direction_from_angles(t * kDeg, p * kDeg, side); }
}  // namespace

TEST_CASE("klems_basis: built-in sizes and lambdas sum to pi") {
    CHECK(KlemsBasis::full().size() == 145);
    CHECK(KlemsBasis::half().size() == 73);
    CHECK(KlemsBasis::quarter().size() == 41);
    for (const KlemsBasis* b : {&KlemsBasis::full(), &KlemsBasis::half(), &KlemsBasis::quarter()}) {
        double s = 0;
        for (int p = 0; p < b->size(); ++p) s += b->lambda(p);
        CHECK(s == doctest::Approx(kPi).epsilon(1e-12));
    }
    // klems.md §1 tables (rounded there to 6 decimals).
    CHECK(KlemsBasis::full().lambda(0) == doctest::Approx(0.023864).epsilon(2e-5));
    CHECK(KlemsBasis::full().lambda(100) == doctest::Approx(0.019685).epsilon(2e-5));
    CHECK(KlemsBasis::full().lambda(140) == doctest::Approx(0.017537).epsilon(2e-5));
    CHECK(KlemsBasis::half().lambda(70) == doctest::Approx(0.042802).epsilon(2e-5));
    CHECK(KlemsBasis::quarter().lambda(35) == doctest::Approx(0.064966).epsilon(2e-5));
    CHECK(KlemsBasis::full().band(8).first == 133);
    CHECK(KlemsBasis::builtin("lbnl/klems HALF") == &KlemsBasis::half());
    CHECK(KlemsBasis::builtin("LBNL/Klems") == nullptr);
}

TEST_CASE("klems_basis: orientation forms match the reference test vectors") {
    // klems.md §3 table: t, p, side -> fo, fi, bo, bi.
    struct Row { double t, p; int side, fo, fi, bo, bi; };
    const Row rows[] = {{0, 0, 1, 0, 0, -1, -1},      {10, 0, 1, 1, 5, -1, -1},   {10, 22, 1, 1, 5, -1, -1},
                        {10, 23, 1, 2, 6, -1, -1},    {40, 100, 1, 52, 64, -1, -1}, {80, 359, 1, 133, 139, -1, -1},
                        {89.9, 180, 1, 139, 133, -1, -1}, {30, 200, -1, -1, -1, 36, 26}};
    const KlemsBasis& B = KlemsBasis::full();
    for (const Row& r : rows) {
        const Vec3 v = vec(r.t, r.p, r.side);
        CAPTURE(r.t);
        CAPTURE(r.p);
        CHECK(B.patch_of(KlemsForm::FrontExiting, v) == r.fo);
        CHECK(B.patch_of(KlemsForm::FrontIncident, v) == r.fi);
        CHECK(B.patch_of(KlemsForm::BackExiting, v) == r.bo);
        CHECK(B.patch_of(KlemsForm::BackIncident, v) == r.bi);
    }
}

TEST_CASE("klems_basis: a polar angle on a band boundary belongs to the outer band") {
    CHECK(KlemsBasis::full().patch_of(vec(5.000001, 0, 1)) == 1);
    CHECK(KlemsBasis::full().patch_of(vec(4.999, 0, 1)) == 0);
}

TEST_CASE("klems_basis: patch directions stay in their patch, centres round trip") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u01(0, 1);
    for (const KlemsBasis* b : {&KlemsBasis::full(), &KlemsBasis::half(), &KlemsBasis::quarter()}) {
        for (KlemsForm f : {KlemsForm::FrontExiting, KlemsForm::BackExiting, KlemsForm::FrontIncident,
                            KlemsForm::BackIncident}) {
            for (int p = 0; p < b->size(); ++p) {
                CHECK(b->patch_of(f, b->patch_center(f, p)) == p);
                for (int k = 0; k < 8; ++k) {
                    // Keep away from the boundaries, where rounding decides.
                    const Point2 u{0.001 + 0.998 * u01(rng), 0.001 + 0.998 * u01(rng)};
                    const Vec3 v = b->patch_direction(f, p, u);
                    CHECK(length(v) == doctest::Approx(1.0));
                    CHECK(b->patch_of(f, v) == p);
                }
            }
        }
    }
}

TEST_CASE("klems_basis: patch_direction is uniform in projected solid angle") {
    // The mean of cos(theta) over a band patch, uniform in projected solid angle,
    // is (2/3)(c0^3 - c1^3)/(c0^2 - c1^2).
    const KlemsBasis& B = KlemsBasis::full();
    const int p = 50;  // band 4: 35-45 degrees
    const double c0 = std::cos(35 * kDeg), c1 = std::cos(45 * kDeg);
    double s = 0;
    const int n = 1000;
    for (int k = 0; k < n; ++k) s += B.patch_direction(p, {(k + 0.5) / n, 0.5}).z;
    CHECK(s / n == doctest::Approx(2.0 / 3 * (c0 * c0 * c0 - c1 * c1 * c1) / (c0 * c0 - c1 * c1)).epsilon(1e-6));
}

TEST_CASE("klems_basis: file-defined bases are validated") {
    const KlemsBasis b("Custom", {10, 50, 90}, {1, 6, 12});
    CHECK(b.size() == 19);
    CHECK(b.patch_of(vec(30, 60, 1)) == 1 + 1);
    CHECK_THROWS_AS(KlemsBasis("Bad", {10, 5, 90}, {1, 4, 4}), UsageError);
    CHECK_THROWS_AS(KlemsBasis("Bad", {10, 50, 90}, {1, 1, 4}), UsageError);
    CHECK_THROWS_AS(KlemsBasis("Bad", {10, 50, 90}, {1, 0, 4}), UsageError);
}

TEST_CASE("klems_basis: the fast patch_of equals the exact one, on and near every edge") {
    // patch_of's fast path (band from z, azimuth from cross products) must give
    // patch_of_exact's index for every vector: random ones, and ones placed on,
    // and a few ulps to a micro-degree either side of, every band edge and every
    // azimuth boundary, where the exact path's rounding decides.
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u01(0, 1);
    long compared = 0;
    for (const KlemsBasis* b : testing::edge_test_bases()) {
        auto same = [&](Vec3 v) {
            ++compared;
            const int fast = b->patch_of(v), exact = b->patch_of_exact(v);
            if (fast != exact) {
                CAPTURE(v.x);
                CAPTURE(v.y);
                CAPTURE(v.z);
                CHECK(fast == exact);
            }
        };
        for (int i = 0; i < 200000; ++i) {
            const double z = u01(rng), phi = 2 * kPi * u01(rng), s = std::sqrt(1 - z * z);
            same({s * std::cos(phi), s * std::sin(phi), z});
        }
        testing::for_each_edge_vector(*b, same);
    }
    CHECK(compared > 800000);
    // Not a direction: no index from either path.
    const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
    for (const Vec3 v : {Vec3{nan, 0, 0.5}, Vec3{0, nan, 0.5}, Vec3{0.1, 0.1, nan}, Vec3{inf, 0, 0.5}}) {
        CHECK(KlemsBasis::full().patch_of(v) == -1);
        CHECK(KlemsBasis::full().patch_of_exact(v) == -1);
    }
}
