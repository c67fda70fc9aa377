#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include <libreduce/basis/klems_patch_table.h>

#include "klems_edge_vectors.h"

using namespace bsdf;

TEST_CASE("klems_patch_table: the lookup gives patch_of_exact's index, on and near every edge and square") {
    // Random vectors, vectors on and a few ulps to a micro-degree either side of
    // every band edge and azimuth boundary, vectors on the squares' sides and
    // corners, and vectors slightly off unit length (the band comes from z, the
    // azimuth from the square): all must get the exact index.
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> u01(0, 1);
    for (const KlemsBasis* b : testing::edge_test_bases()) {
        const KlemsPatchTable table(*b);
        long compared = 0, differ = 0;
        auto same = [&](Vec3 v) {
            ++compared;
            const int t = table.patch_of(v), exact = b->patch_of_exact(v);
            if (t != exact) {
                ++differ;
                CAPTURE(v.x);
                CAPTURE(v.y);
                CAPTURE(v.z);
                CHECK(t == exact);
            }
        };
        for (int i = 0; i < 300000; ++i) {
            const double z = u01(rng), phi = 2 * kPi * u01(rng), s = std::sqrt(1 - z * z);
            const double len = i % 3 == 0 ? 1 + (u01(rng) - 0.5) * 2e-5 : 1.0;
            same(Vec3{s * std::cos(phi), s * std::sin(phi), z} * len);
        }
        testing::for_each_edge_vector(*b, same);
        // On the squares' sides and corners (x or y a multiple of the step).
        const double step = 2.0 / KlemsPatchTable::kCells;
        for (int i = 0; i <= KlemsPatchTable::kCells; ++i)
            for (int j = 0; j < 40; ++j) {
                const double x = -1 + i * step, y = -1 + 2 * u01(rng), r2 = x * x + y * y;
                if (r2 >= 1) continue;
                same({x, y, std::sqrt(1 - r2)});
                same({y, x, std::sqrt(1 - r2)});
                const double yc = -1 + (j % KlemsPatchTable::kCells) * step;
                if (x * x + yc * yc < 1) same({x, yc, std::sqrt(1 - x * x - yc * yc)});
            }
        for (const Vec3 v : {Vec3{0, 0, -1}, Vec3{0.1, 0.1, std::nan("")}, Vec3{1, 1, 1}}) same(v);
        CHECK(compared > 300000);
        CHECK(differ == 0);
        // The table resolves most of the disk (else it would not pay).
        CHECK(table.resolved_share() > 0.7);
    }
}

TEST_CASE("klems_patch_table: vectors outside [-1, 1)^2 and bases of 256 patches or more go to patch_of") {
    // x just below -1 must not be read from square 0 (truncation toward zero):
    // with 152 azimuths a boundary crosses that sliver. A basis of 301 patches has
    // no table (a byte per square), and patch 255 is a real patch there.
    const KlemsBasis narrow("narrow", {5, 90}, {1, 152});
    const KlemsBasis wide("wide", {5, 90}, {1, 300});
    std::mt19937_64 rng(29);
    std::uniform_real_distribution<double> u01(0, 1);
    for (const KlemsBasis* b : {&narrow, &wide}) {
        const KlemsPatchTable table(*b);
        long differ = 0;
        auto same = [&](Vec3 v) { differ += table.patch_of(v) != b->patch_of_exact(v); };
        same({-1.007, 0.0625, 0.1});
        for (int i = 0; i < 100000; ++i) {
            const double z = u01(rng), phi = 2 * kPi * u01(rng), s = std::sqrt(1 - z * z);
            const double len = i % 2 ? 1.0 : 1 + 0.02 * u01(rng);  // some outside the unit disk
            same(Vec3{s * std::cos(phi), s * std::sin(phi), z} * len);
        }
        CAPTURE(b->name());
        CHECK(differ == 0);
    }
    CHECK(KlemsPatchTable(wide).resolved_share() == 0.0);
}
