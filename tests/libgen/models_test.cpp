// The bundled models (models/README.md): every stated number.
#include <doctest/doctest.h>

#include <libgen/scene/blinds.h>
#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_reader.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/scene_input.h>

#include <cmath>

#include "test_util.h"

using namespace bsdf;

namespace {

// Fraction of a regular grid of rays travelling along -Z over [x0,x1]x[y0,y1] that
// hit no triangle (2-D point-in-triangle in the XY projection).
double open_fraction(const Scene& s, double x0, double x1, double y0, double y1, int n = 200) {
    int open = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            // Offsets keep grid points off the triangles' shared (diagonal) edges.
            const double x = x0 + (i + 0.5) / n * (x1 - x0), y = y0 + (j + 0.3137) / n * (y1 - y0);
            bool hit = false;
            for (const Triangle& t : s.triangles) {
                const Vec3 a = s.vertices[t.v[0]], b = s.vertices[t.v[1]], c = s.vertices[t.v[2]];
                const double d1 = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
                const double d2 = (c.x - b.x) * (y - b.y) - (c.y - b.y) * (x - b.x);
                const double d3 = (a.x - c.x) * (y - c.y) - (a.y - c.y) * (x - c.x);
                if ((d1 > 0 && d2 > 0 && d3 > 0) || (d1 < 0 && d2 < 0 && d3 < 0)) { hit = true; break; }
            }
            open += !hit;
        }
    return double(open) / (double(n) * n);
}

// Volume enclosed by a closed, outward-oriented surface (divergence theorem).
double volume(const Scene& s) {
    double v = 0;
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t) {
        const auto& tri = s.triangles[t];
        v += dot(s.vertices[tri.v[0]], cross(s.vertices[tri.v[1]], s.vertices[tri.v[2]])) / 6;
    }
    return v;
}

}  // namespace

TEST_CASE("models: venetian_blind.mgf is genblinds' flat blind") {
    const Scene s = read_mgf(testutil::model("venetian_blind.mgf"));
    CHECK(s.face_count() == 20);
    CHECK(s.total_area() == doctest::Approx(0.2));
    const Bounds b = s.bounds();
    CHECK(b.lo.x == doctest::Approx(-0.2));
    CHECK(b.hi.x == doctest::Approx(0.2));
    CHECK(b.lo.y == doctest::Approx(0.0));
    CHECK(b.hi.y == doctest::Approx(0.3925));
    CHECK(b.lo.z == doctest::Approx(-0.0216506).epsilon(1e-5));
    CHECK(b.hi.z == doctest::Approx(0.0));
    CHECK(check_device(b).warnings.empty());
    const Material& m = s.materials[s.faces[0].material[0]];
    CHECK(m.name() == "white_slat");
    CHECK(m.albedo({0, 0, -1}, {0, 0, 1}, Side::front).reflect == doctest::Approx(0.7).epsilon(1e-3));
    CHECK(s.faces[0].material[1] == s.faces[0].material[0]);
    // The generator's own scene is the same, bit for bit.
    BlindSpec spec;
    spec.material_name = "white_slat";
    const Scene g = make_blinds(spec);
    REQUIRE(g.face_count() == s.face_count());
    for (std::size_t i = 0; i < g.faces.size(); ++i)
        for (std::size_t k = 0; k < 4; ++k) CHECK(g.vertices[g.faces[i].loop[k]] == s.vertices[s.faces[i].loop[k]]);
    CHECK(blind_open_fraction(spec) == doctest::Approx(19 * 7.5 / (19 * 20 + 12.5)));
    CHECK(blind_open_fraction_infinite(spec) == doctest::Approx(0.375));
    // Rays through a thin strip at mid-length see the same open fraction.
    CHECK(open_fraction(s, -0.01, 0.01, 0, 0.3925, 400) == doctest::Approx(0.363057).epsilon(5e-3));
}

TEST_CASE("models: curved_blind.mgf") {
    const Scene s = read_mgf(testutil::model("curved_blind.mgf"));
    CHECK(s.face_count() == 160);
    const double a = std::asin(0.0125 / 0.05);
    CHECK(s.total_area() == doctest::Approx(20 * 0.4 * 8 * 2 * 0.05 * std::sin(a / 8)));
    CHECK(s.total_area() == doctest::Approx(0.2021106).epsilon(1e-6));
    CHECK(s.bounds().size().x == doctest::Approx(0.4));
    CHECK(s.bounds().hi.z == doctest::Approx(0.0).epsilon(1e-15));
}

TEST_CASE("models: corrugated_tile.mgf (seed paper Figure 7a)") {
    const Scene s = read_mgf(testutil::model("corrugated_tile.mgf"));
    CHECK(s.face_count() == 20);
    CHECK(s.total_area() == doctest::Approx(std::sqrt(2.0) * 0.01));
    CHECK(s.faces_per_material().at("lambertian") == 10);
    CHECK(s.faces_per_material().at("mirror") == 10);
    const Bounds b = s.bounds();
    CHECK(b.size().x == doctest::Approx(0.1));
    CHECK(b.size().y == doctest::Approx(0.1));
    CHECK(b.lo.z == doctest::Approx(-0.005));
    CHECK(b.hi.z == doctest::Approx(0.0));
    const double r = 1 / std::sqrt(2.0);
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t) {
        const Material& m = s.material(t, Side::front);
        const Vec3 n = s.normal(t);
        if (m.name() == "lambertian") {
            CHECK(n.y == doctest::Approx(r));
            CHECK(n.z == doctest::Approx(r));
            CHECK(m.albedo({0, 0, -1}, n, Side::front).reflect == doctest::Approx(0.8).epsilon(1e-3));
        } else {
            CHECK(n.y == doctest::Approx(-r));
            CHECK(n.z == doctest::Approx(r));
            // A normally incident ray leaves the mirror horizontally, toward -Y.
            const ScatterSample out = m.sample({0, 0, -1}, n, Side::front, 0.5, 0.5, 0.5);
            CHECK(out.event == Event::reflect);
            CHECK(out.specular);
            CHECK(out.direction.y == doctest::Approx(-1.0));
            CHECK(out.direction.z == doctest::Approx(0.0).epsilon(1e-12));
            CHECK(m.albedo({0, 0, -1}, n, Side::front).reflect == doctest::Approx(0.95).epsilon(1e-2));
        }
    }
    CHECK(open_fraction(s, -0.05, 0.05, -0.05, 0.05, 100) == 0.0);
    // Rays along -Z: half land on Lambertian facets directly; the other half hit a
    // mirror, leave along -Y and land on the Lambertian facet of the same groove.
    int direct = 0, via_mirror = 0, n = 0;
    for (int i = 0; i < 400; ++i) {
        const Vec3 org{0.01, -0.05 + (i + 0.37) * 0.1 / 400, 0.01};
        double t = 0;
        const long hit = testutil::first_hit(s, org, {0, 0, -1}, &t);
        REQUIRE(hit >= 0);
        ++n;
        const auto tri = std::uint32_t(hit);
        if (s.material(tri, Side::front).name() == "lambertian") {
            ++direct;
            continue;
        }
        const Vec3 p = org + Vec3{0, 0, -1} * t;
        const ScatterSample out = s.material(tri, Side::front).sample({0, 0, -1}, s.normal(tri), Side::front, 0.5, 0.5, 0.5);
        const long next = testutil::first_hit(s, p, out.direction);
        REQUIRE(next >= 0);
        CHECK(s.material(std::uint32_t(next), Side::front).name() == "lambertian");
        via_mirror += s.material(std::uint32_t(next), Side::front).name() == "lambertian";
    }
    CHECK(direct == n / 2);
    CHECK(via_mirror == n / 2);
}

TEST_CASE("models: perforated_screen.mgf, open fraction 0.25") {
    const Scene s = read_mgf(testutil::model("perforated_screen.mgf"));
    CHECK(s.face_count() == 154);
    CHECK(s.total_area() == doctest::Approx(25 * (3e-4 + 3e-4 + 8e-5) + 4 * 0.1 * 0.002));
    CHECK(open_fraction(s, -0.05, 0.05, -0.05, 0.05, 200) == doctest::Approx(0.25).epsilon(1e-9));
    CHECK(volume(s) == doctest::Approx(0.1 * 0.1 * 0.002 - 25 * 1e-4 * 0.002));
    const Bounds b = s.bounds();
    CHECK(b.lo.z == doctest::Approx(-0.002));
    CHECK(b.hi.z == doctest::Approx(0.0));
    CHECK(check_device(b).thickness() == doctest::Approx(0.002));
    // Oblique incidence in the XZ plane: straight-through fraction 0.25 (1 - 0.2 tan theta).
    for (double th : {30.0, 45.0, 60.0}) {
        CAPTURE(th);
        const double tn = std::tan(th * kPi / 180);
        const Vec3 dir = normalize(Vec3{tn, 0, -1});
        int open = 0, n = 0;
        for (int i = 0; i < 200; ++i)
            for (int j = 0; j < 50; ++j) {
                // Entry points on z = 0.001 over the central 3 x 3 cells (all hole columns alike).
                const Vec3 org{-0.03 + (i + 0.5) * 0.06 / 200 - 0.001 * tn, -0.03 + (j + 0.31) * 0.06 / 50, 0.001};
                ++n;
                open += testutil::first_hit(s, org, dir) < 0;
            }
        CHECK(double(open) / n == doctest::Approx(0.25 * (1 - 0.2 * tn)).epsilon(0.02));
    }
}

TEST_CASE("models: clear_glass.rad") {
    const Scene s = load_scene(testutil::model("clear_glass.rad"), {});
    CHECK(s.face_count() == 1);
    CHECK(s.total_area() == doctest::Approx(1.0));
    CHECK(s.normal(0).z == doctest::Approx(1.0));
    const Material& g = s.material(0, Side::front);
    CHECK(g.type() == MaterialType::glass);
    const auto a = g.albedo({0, 0, -1}, {0, 0, 1}, Side::front);
    CHECK(a.transmit == doctest::Approx(0.88146).epsilon(1e-5));
    CHECK(a.reflect == doctest::Approx(0.078611).epsilon(1e-4));
    CHECK(check_device(s.bounds()).thickness() == doctest::Approx(0.006));
    CHECK(check_device(s.bounds()).warnings.empty());
}
