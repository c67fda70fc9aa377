#include <doctest/doctest.h>

#include <libgen/scene/polygon.h>

#include <cmath>

using namespace bsdf;

TEST_CASE("polygon: ear clipping covers concave loops and seams") {
    // L shape, area 3.
    const std::vector<Vec3> l = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
    const auto tris = triangulate_polygon(l);
    CHECK(tris.size() == 4);
    double a = 0;
    for (const auto& t : tris) {
        const double z = cross(l[t[1]] - l[t[0]], l[t[2]] - l[t[0]]).z;
        CHECK(z > 0);
        a += 0.5 * z;
    }
    CHECK(a == doctest::Approx(3.0));
    CHECK(analyse_polygon(l).area == doctest::Approx(3.0));
    // Square with a square hole as a seamed contour (mgf-subset.md §5): area 4 - 1.
    // The hole runs clockwise and starts from its last vertex (the seam point).
    const std::vector<Vec3> s = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {.5, 1.5, 0}, {1.5, 1.5, 0},
                                 {1.5, .5, 0}, {.5, .5, 0}, {.5, 1.5, 0}, {0, 2, 0}};
    double sa = 0;
    for (const auto& t : triangulate_polygon(s)) sa += 0.5 * cross(s[t[1]] - s[t[0]], s[t[2]] - s[t[0]]).z;
    CHECK(sa == doctest::Approx(3.0));
    CHECK(triangulate_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}).empty());
    CHECK(analyse_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}).degenerate());
}

TEST_CASE("polygon: planarity and Newell normal") {
    const std::vector<Vec3> sq = {{0, 0, 1}, {0, 1, 1}, {0, 1, 2}, {0, 0, 2}};  // in the plane x = 0
    const auto info = analyse_polygon(sq);
    CHECK(info.normal.x == doctest::Approx(1.0));
    CHECK(info.area == doctest::Approx(1.0));
    CHECK(!info.nonplanar());
    const std::vector<Vec3> bent = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.1}, {0, 1, 0}};
    const auto b = analyse_polygon(bent);
    CHECK(b.nonplanar());
    // From the mean plane: Newell normal (-0.1, -0.1, 2) through the centroid
    // (0.5, 0.5, 0.025) leaves every corner 0.05 / |n| off it.
    CHECK(b.max_deviation == doctest::Approx(0.05 / std::sqrt(4.02)).epsilon(1e-12).scale(0));
    CHECK(triangulate_polygon(bent).size() == 2);
}
