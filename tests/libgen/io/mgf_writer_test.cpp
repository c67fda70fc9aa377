// Write -> read gives the same scene (issue 4, acceptance 2).
#include <doctest/doctest.h>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/obj_reader.h>
#include <libgen/io/radiance_reader.h>

#include <cmath>

#include "test_util.h"

using namespace bsdf;

namespace {

// Same faces (vertex positions in order), same materials on each side, same
// objects, bit for bit.
void check_same(const Scene& a, const Scene& b, bool same_materials = true) {
    REQUIRE(a.face_count() == b.face_count());
    REQUIRE(a.triangle_count() == b.triangle_count());
    for (std::size_t i = 0; i < a.faces.size(); ++i) {
        const Face& fa = a.faces[i];
        const Face& fb = b.faces[i];
        REQUIRE(fa.loop.size() == fb.loop.size());
        for (std::size_t k = 0; k < fa.loop.size(); ++k) CHECK(a.vertices[fa.loop[k]] == b.vertices[fb.loop[k]]);
        CHECK(a.objects[fa.object] == b.objects[fb.object]);
        for (int side = 0; side < 2; ++side) {
            const Material& ma = a.materials[fa.material[side]];
            const Material& mb = b.materials[fb.material[side]];
            CHECK(ma.name() == mb.name());
            if (same_materials) CHECK(ma == mb);
            else CHECK(ma.mgf() == mb.mgf());
        }
    }
    for (std::size_t t = 0; t < a.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) CHECK(a.vertices[a.triangles[t].v[k]] == b.vertices[b.triangles[t].v[k]]);
    CHECK(a.total_area() == b.total_area());
}

}  // namespace

TEST_CASE("mgf_writer: MGF scenes round trip exactly") {
    for (const char* f : {"radiance_blinds20c.mgf", "frads_blinds30_embedded.mgf", "pyradiance_blinds_embedded.mgf",
                          "radiance_examp1_luminaire.mgf"}) {
        CAPTURE(f);
        const Scene a = read_mgf(testutil::geometry(f));
        const std::string text = mgf_string(a);
        const Scene b = read_mgf_string(text, "written.mgf");
        check_same(a, b);
        CHECK(mgf_string(b) == text);  // and writing again is stable
    }
}

TEST_CASE("mgf_writer: Radiance and OBJ scenes round trip (materials through their MGF form)") {
    const Scene a = read_radiance(testutil::geometry("pyradiance_blinds.rad"));
    const Scene b = read_mgf_string(mgf_string(a), "written.mgf");
    check_same(a, b, false);
    // The MGF of Radiance glass 0.65 is rad2mgf's: ir 1.52, rs 0.0680, ts 0.5963.
    const auto& g = b.materials[*b.find_material("Glazing")].mgf();
    // rad2mgf prints 4 decimals: agreement to half a unit of the last one.
    CHECK(std::fabs(g.ts - 0.5963) <= 5e-5);
    CHECK(std::fabs(g.rs - 0.0680) <= 5e-5);
    CHECK(g.nr == 1.52);

    testutil::TempDir dir;
    const auto obj = dir.write("m.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv .5 .5 1\ng pyramid\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 4 3 2 1\n");
    const Scene o = read_obj(obj);
    const Scene ob = read_mgf_string(mgf_string(o), "o.mgf");
    check_same(o, ob);
}

TEST_CASE("mgf_writer: one-sided and invisible materials, units") {
    const Scene a = read_mgf_string(
        "m one =\n\tsides 1\n\trd .4\n\ttd .1\nv a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nf a b c\n", "x.mgf");
    const Scene b = read_mgf_string(mgf_string(a), "y.mgf");
    check_same(a, b);
    CHECK(b.faces[0].material[1] == kInvisibleMaterial);

    const Scene v = read_radiance_string("void polygon hole 0 0 9 0 0 0 1 0 0 0 1 0\n", "v.rad");
    const Scene vb = read_mgf_string(mgf_string(v), "v.mgf");
    CHECK(vb.faces[0].material[0] == kInvisibleMaterial);

    // Written in millimetres: coordinates x1000.
    MgfWriteOptions mm;
    mm.meters_per_unit = 0.001;
    const Scene s = read_mgf_string(mgf_string(a, mm), "mm.mgf");
    CHECK(s.bounds().hi.x == doctest::Approx(1000.0));
    CHECK(mgf_string(a, mm).find("1 unit = 0.001 m") != std::string::npos);
}
