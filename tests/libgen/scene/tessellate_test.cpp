#include <doctest/doctest.h>

#include <libgen/scene/polygon.h>
#include <libgen/scene/tessellate.h>

#include <cmath>

using namespace bsdf;

namespace {
// Sum over loops of area * (normal . centroid offset): positive when all face outward.
double outwardness(const std::vector<Loop>& loops, Vec3 centre) {
    double s = 0;
    for (const Loop& l : loops) {
        Vec3 c;
        for (Vec3 p : l) c += p;
        c = c / double(l.size());
        const auto info = analyse_polygon(l);
        s += dot(info.normal, c - centre) > 0 ? 1 : -1;
    }
    return s / double(loops.size());
}
}  // namespace

TEST_CASE("tessellate: area within the stated tolerance, never above the exact area") {
    for (double tol : {1e-2, 1e-3, 1e-4}) {
        CAPTURE(tol);
        const auto sph = tessellate_sphere({1, 2, 3}, 0.5, false, tol);
        CHECK(std::fabs(loops_area(sph) - sphere_area(0.5)) <= tol * sphere_area(0.5));
        const auto cyl = tessellate_cone({0, 0, 0}, {0, 1, 1}, 0.3, 0.3, false, tol);
        CHECK(std::fabs(loops_area(cyl) - cone_area(std::sqrt(2.0), 0.3, 0.3)) <= tol * cone_area(std::sqrt(2.0), 0.3, 0.3));
        const auto cone = tessellate_cone({0, 0, 0}, {0, 0, 2}, 1, 0, false, tol);
        CHECK(std::fabs(loops_area(cone) - cone_area(2, 1, 0)) <= tol * cone_area(2, 1, 0));
        const auto ring = tessellate_ring({0, 0, 0}, {1, 1, 0}, 0.2, 1, tol);
        CHECK(std::fabs(loops_area(ring) - ring_area(0.2, 1)) <= tol * ring_area(0.2, 1));
        const auto tor = tessellate_torus({0, 0, 0}, {0, 0, 1}, 1, 2, false, tol);
        CHECK(std::fabs(loops_area(tor) - torus_area(1, 2)) <= tol * torus_area(1, 2));
        CHECK(loops_area(sph) <= sphere_area(0.5));
    }
    // Default: 0.1%; a cylinder needs about 41 facets for that.
    const auto cyl = tessellate_cone({0, 0, 0}, {0, 0, 1}, 1, 1, false);
    CHECK(cyl.size() >= 41);
    CHECK(cyl.size() <= 60);
}

TEST_CASE("tessellate: orientation (outward unless inward; ring faces its normal)") {
    CHECK(outwardness(tessellate_sphere({0, 0, 0}, 1, false), {0, 0, 0}) == 1.0);
    CHECK(outwardness(tessellate_sphere({0, 0, 0}, 1, true), {0, 0, 0}) == -1.0);
    // Cylinder along z: outward means away from the axis.
    for (const Loop& l : tessellate_cone({0, 0, 0}, {0, 0, 1}, 1, 1, false)) {
        const auto info = analyse_polygon(l);
        const Vec3 c = (l[0] + l[2]) / 2.0;
        CHECK(dot(info.normal, Vec3{c.x, c.y, 0}) > 0);
        CHECK(!info.nonplanar(1e-9));
    }
    for (const Loop& l : tessellate_ring({0, 0, 0}, {0, 1, 0}, 0, 1)) CHECK(analyse_polygon(l).normal.y == doctest::Approx(1.0));
    CHECK(outwardness(tessellate_torus({0, 0, 0}, {0, 0, 1}, 1, 3, false), {0, 0, 0}) > 0.2);
}

TEST_CASE("tessellate: axis-aligned primitives keep their exact bounding box") {
    double lo = 1e9, hi = -1e9, ylo = 1e9;
    for (const Loop& l : tessellate_cone({0, 0, 0}, {0, 0, 1}, 0.5, 0.5, false))
        for (Vec3 p : l) {
            lo = std::min(lo, p.x);
            hi = std::max(hi, p.x);
            ylo = std::min(ylo, p.y);
        }
    CHECK(lo == doctest::Approx(-0.5));
    CHECK(hi == doctest::Approx(0.5));
    CHECK(ylo == doctest::Approx(-0.5));
    double rz = -1e9;
    for (const Loop& l : tessellate_ring({0, 0, 0}, {1, 0, 0}, 0, 2))
        for (Vec3 p : l) rz = std::max(rz, p.z);
    CHECK(rz == doctest::Approx(2.0));
}
