#include <doctest/doctest.h>

#include <libgen/scene/blinds.h>
#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_reader.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/obj_reader.h>
#include <libgen/io/obj_writer.h>

#include <cmath>
#include <fstream>

#include "test_util.h"

using namespace bsdf;

namespace {
// Fraction of rays travelling along -Z, on a fine grid over the bounding box, that
// cross no slat: a brute-force check of blind_open_fraction.
double open_fraction_by_rays(const Scene& s, int n = 4000) {
    const Bounds b = s.bounds();
    int open = 0;
    for (int i = 0; i < n; ++i) {
        const double y = b.lo.y + (i + 0.5) / n * (b.hi.y - b.lo.y);
        bool hit = false;
        for (std::uint32_t t = 0; t < s.triangles.size() && !hit; ++t) {
            const auto& tri = s.triangles[t];
            const Vec3 a = s.vertices[tri.v[0]], c = s.vertices[tri.v[1]], d = s.vertices[tri.v[2]];
            // Triangles span the full slat length in x, so test in the (y) projection.
            const double lo = std::min({a.y, c.y, d.y}), hi = std::max({a.y, c.y, d.y});
            hit = y > lo && y < hi;
        }
        open += !hit;
    }
    return double(open) / n;
}
}  // namespace

TEST_CASE("blinds: flat slats, known area, box and open fraction") {
    BlindSpec b;  // 25 mm slats, 20 mm pitch, 30 deg, 20 slats, 0.4 m long
    const Scene s = make_blinds(b);
    CHECK(s.face_count() == 20);
    CHECK(s.total_area() == doctest::Approx(20 * 0.025 * 0.4));
    const Bounds box = s.bounds();
    CHECK(box.hi.z == doctest::Approx(0.0).epsilon(1e-15));
    CHECK(box.lo.z == doctest::Approx(-0.025 * std::cos(kPi / 6)));
    CHECK(box.lo.y == doctest::Approx(0.0).epsilon(1e-15));
    CHECK(box.hi.y == doctest::Approx(19 * 0.02 + 0.025 * 0.5));
    CHECK(box.size().x == doctest::Approx(0.4));
    // Front = upper side n = (0, cos 30, sin 30).
    CHECK(s.normal(0).y == doctest::Approx(std::cos(kPi / 6)));
    CHECK(s.normal(0).z == doctest::Approx(0.5));
    CHECK(blind_open_fraction_infinite(b) == doctest::Approx(1 - 0.0125 / 0.02));
    CHECK(blind_open_fraction(b) == doctest::Approx(19 * 0.0075 / (19 * 0.02 + 0.0125)));
    CHECK(open_fraction_by_rays(s) == doctest::Approx(blind_open_fraction(b)).epsilon(2e-3));
    CHECK(check_device(box).warnings.empty());
    b.tilt_deg = 90;  // closed: slats overlap in projection
    CHECK(blind_open_fraction(b) == 0);
    CHECK_THROWS_AS(make_blinds(BlindSpec{.slat_width = -1}), UsageError);
}

TEST_CASE("blinds: curved slats (arc through both edges, crown up)") {
    BlindSpec b;
    b.curvature_radius = 0.05;
    b.facets = 10;
    b.tilt_deg = 0;
    const Scene s = make_blinds(b);
    CHECK(s.face_count() == 200);
    const double a = std::asin(0.0125 / 0.05);
    const double polyline = 10 * 2 * 0.05 * std::sin(a / 10);
    CHECK(s.total_area() == doctest::Approx(20 * 0.4 * polyline));
    CHECK(s.total_area() == doctest::Approx(20 * 0.4 * 2 * 0.05 * a).epsilon(1e-3));  // arc length
    // Sagitta: the crown rises R(1 - cos a) above the edges.
    CHECK(s.bounds().hi.y == doctest::Approx(19 * 0.02 + 0.05 * (1 - std::cos(a))));
    CHECK(open_fraction_by_rays(s) == doctest::Approx(blind_open_fraction(b)).epsilon(2e-3));
}

TEST_CASE("blinds: MGF and OBJ output read back to the same scene") {
    BlindSpec b;
    b.curvature_radius = 0.04;
    b.material.rs = 0.1;
    b.material.rs_a = 0.05;
    b.material.rd = 0.6;
    const Scene s = make_blinds(b);
    const Scene m = read_mgf_string(mgf_string(s), "b.mgf");
    CHECK(m.face_count() == s.face_count());
    CHECK(m.total_area() == s.total_area());
    CHECK(m.materials[m.faces[0].material[0]] == s.materials[s.faces[0].material[0]]);
    testutil::TempDir dir;
    {
        std::ofstream o(dir.path / "b.obj"), t(dir.path / "b.mtl");
        write_obj(o, s, "b.mtl");
        write_mtl(t, s);
    }
    testutil::Warnings w;
    const Scene o = read_obj(dir.path / "b.obj", w.options());
    CHECK(w.list.empty());
    CHECK(o.face_count() == s.face_count());
    CHECK(o.total_area() == doctest::Approx(s.total_area()).epsilon(1e-12));
    const MgfMaterial& g = o.materials[o.faces[0].material[0]].mgf();
    CHECK(g.rd == doctest::Approx(0.6).epsilon(1e-4));
    CHECK(g.rs == doctest::Approx(0.1).epsilon(1e-4));
    CHECK(g.rs_a == doctest::Approx(0.05).epsilon(1e-9));
}
