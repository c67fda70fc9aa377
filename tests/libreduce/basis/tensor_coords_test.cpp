#include <doctest/doctest.h>

#include <random>

#include <libreduce/basis/tensor_coords.h>

using namespace bsdf;

namespace {
Vec3 dir(double theta_deg, double phi_deg, int side) {
    return direction_from_angles(theta_deg * kPi / 180, phi_deg * kPi / 180, side);
}
}  // namespace

// spec/tensor-tree.md §13: the cells the reference library looks up.
TEST_CASE("tensor_coords: reference cells of tensor-tree.md §13") {
    CHECK(rank4_cell(dir(20, 30, 1), dir(50, 120, 1), 4) == GridCell{1, 1, 0, 3});
    CHECK(rank4_cell(dir(70, 200, 1), dir(10, 300, 1), 4) == GridCell{3, 2, 2, 1});
    CHECK(rank4_cell(dir(45, 0, 1), dir(45, 180, 1), 4) == GridCell{0, 2, 0, 2});
    CHECK(rank3_cell(dir(20, 30, 1), dir(50, 120, 1), 8) == GridCell{2, 4, 0, 0});
    CHECK(rank3_cell(dir(70, 200, 1), dir(10, 300, 1), 8) == GridCell{0, 4, 3, 0});
    CHECK(rank3_cell(dir(45, 0, 1), dir(45, 180, 1), 8) == GridCell{1, 6, 3, 0});
    CHECK(rank3_cell(dir(45, 90, 1), dir(45, 270, 1), 8) == GridCell{1, 6, 4, 0});
}

TEST_CASE("tensor_coords: specular and straight-through land on the diagonal") {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> th(0, 85), ph(0, 360);
    for (int k = 0; k < 500; ++k) {
        const Vec3 i = dir(th(rng), ph(rng), 1);
        const TreePoint t = rank4_coords(i, -i);                        // transmission
        const TreePoint r = rank4_coords(i, Vec3{-i.x, -i.y, i.z});     // mirror reflection
        CHECK(t[0] == doctest::Approx(t[2]).epsilon(1e-12));
        CHECK(t[1] == doctest::Approx(t[3]).epsilon(1e-12));
        CHECK(r[0] == doctest::Approx(r[2]).epsilon(1e-12));
        CHECK(r[1] == doctest::Approx(r[3]).epsilon(1e-12));
        // Rank 3: the propagation direction's azimuth becomes 0, so the exiting
        // square point lies on p2 = 0.5 at p1 = 1 - p0 (up to the 1e-6 offset).
        const TreePoint q = rank3_coords(i, -i);
        CHECK(q[2] == doctest::Approx(0.5).epsilon(1e-9));
        CHECK(q[1] == doctest::Approx(1.0 - q[0]).epsilon(1e-5));
        CHECK(q[0] < 0.5);
    }
}

TEST_CASE("tensor_coords: square <-> direction maps are inverses") {
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 2000; ++k) {
        const Point2 a{u(rng), u(rng)}, b{u(rng), u(rng)};
        for (int side : {1, -1}) {
            const Vec3 i = incident_from_square(a, side), o = exiting_from_square(b, -side);
            CHECK(length(i) == doctest::Approx(1.0));
            CHECK(i.z * side >= 0);
            const TreePoint p = rank4_coords(i, o);
            CHECK(std::abs(p[0] - a.x) < 1e-9);
            CHECK(std::abs(p[1] - a.y) < 1e-9);
            CHECK(std::abs(p[2] - b.x) < 1e-9);
            CHECK(std::abs(p[3] - b.y) < 1e-9);
        }
    }
}

TEST_CASE("tensor_coords: cell centres map back to their cells") {
    for (int n : {2, 4, 8, 32}) {
        for (int ix = 0; ix < n; ++ix)
            for (int iy = 0; iy < n; ++iy) {
                const Vec3 i = rank4_incident_center(ix, iy, n, 1);
                const Vec3 o = exiting_center(iy, ix, n, -1);
                CHECK(rank4_cell(i, o, n) == GridCell{ix, iy, iy, ix});
            }
        for (int ix = 0; ix < n / 2; ++ix) {
            const Vec3 i = rank3_incident_center(ix, n, 1);
            CHECK(length(i) == doctest::Approx(1.0));
            CHECK(rank3_cell(i, Vec3{0, 0, 1}, n)[0] == ix);
        }
    }
}

TEST_CASE("tensor_coords: horizontal vectors clamp into the grid") {
    // Exactly horizontal vectors map a hair outside [0,1] (tensor-tree.md §2).
    const GridCell c = rank4_cell(Vec3{-1, 0, 0}, Vec3{1, 0, 0}, 8);
    CHECK(c == GridCell{7, 4, 7, 4});
    CHECK(coord_to_index(-1e-6, 8) == 0);
    CHECK(coord_to_index(1.0 + 5e-14, 8) == 7);
    CHECK(coord_to_index(0.5, 8) == 4);
}
