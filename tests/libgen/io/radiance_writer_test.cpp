// Scene -> Radiance primitives by mgf2rad's rules (spec/mgf-subset.md §9).
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/radiance_reader.h>
#include <libgen/io/radiance_writer.h>

#include "test_util.h"

using namespace bsdf;

namespace {

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

// Faces of a written scene read back: same order, same vertices in metres.
void check_same_faces(const Scene& a, const Scene& b, double scale_a = 1.0) {
    REQUIRE(a.face_count() == b.face_count());
    for (std::size_t i = 0; i < a.faces.size(); ++i) {
        const Face& fa = a.faces[i];
        const Face& fb = b.faces[i];
        REQUIRE(fa.loop.size() == fb.loop.size());
        for (std::size_t k = 0; k < fa.loop.size(); ++k) {
            const Vec3 pa = a.vertices[fa.loop[k]] * scale_a, pb = b.vertices[fb.loop[k]];
            CHECK(length(pa - pb) <= 1e-11 * (1 + length(pa)));
        }
    }
}

const char* kTwoMaterials =
    "m paint =\n\tc\n\trd 0.5\n"
    "m film =\n\tsides 1\n\tc\n\trd 0.2\n\ttd 0.3\n"
    "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 1 1 0\nv d =\n\tp 0 1 0\n"
    "o outer\no inner\n"
    "m paint\nf a b c d\n"
    "o\no\n"
    "m film\nf a b c\n"
    "xf -mx\nm paint\nf a b c d\nxf\n";

}  // namespace

TEST_CASE("radiance_writer: mgf2rad layout, materials, names and orientation") {
    const Scene s = read_mgf_string(kTwoMaterials, "two.mgf");
    const std::string rad = radiance_string(s);
    CHECK(rad.rfind("## Translated from MGF Version 2.0\n## fastbsdf\n", 0) == 0);
    // plastic: rd/(1 - rs) at neutral grey (mgf-subset.md §9 item 4), "%f" values.
    CHECK(contains(rad, "\nvoid plastic paint\n0\n0\n5 0.50000"));
    // trans (item 3): d = rd + td = 0.5, a6 = 0.6, colour x rd/(1-rs)/(1-a6) = 0.5;
    // tspec = ts/(ts+td) = 0; one-sided -> mixfunc with an invisible back (item 6).
    CHECK(contains(rad, "\nvoid trans film\n0\n0\n7 0.50000"));
    CHECK(contains(rad, "\n\t0.000000 0.000000 0.600000 0.000000\n"));
    CHECK(contains(rad, "\nvoid mixfunc film\n4 film void if(Rdot,1,0) .\n0\n0\n"));
    // Object path: names followed by '.', per-type counter from 1.
    CHECK(contains(rad, "\npaint polygon outer.inner.f1\n0\n0\n12\n"));
    CHECK(contains(rad, "\nfilm polygon f2\n0\n0\n9\n"));
    CHECK(contains(rad, "\npaint polygon f3\n"));
    // Each material written once: paint is not redefined for its second use.
    CHECK(rad.find("void plastic paint") == rad.rfind("void plastic paint"));
    // Vertices "%18.12g" three to a line.
    CHECK(contains(rad, "                 0                  0                  0\n"));

    // Read back: same polygons in the same order; the mirrored face keeps its
    // reversed (front-preserving) order, so the normals agree.
    const Scene back = read_radiance_string(rad, "two.rad");
    check_same_faces(s, back);
    for (std::uint32_t t = 0; t < s.triangle_count(); ++t) CHECK(length(s.normal(t) - back.normal(t)) < 1e-12);
}

TEST_CASE("radiance_writer: a redefined MGF material is written again before its new use") {
    const std::string mgf =
        "m w =\n\tc\n\trd 0.5\nv a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nf a b c\n"
        "m w =\n\tc\n\trd 0.25\nf a b c\n";
    const std::string rad = radiance_string(read_mgf_string(mgf, "redef.mgf"));
    const std::size_t first = rad.find("void plastic w\n0\n0\n5 0.50000");
    const std::size_t second = rad.find("void plastic w\n0\n0\n5 0.25000");
    REQUIRE(first != std::string::npos);
    REQUIRE(second != std::string::npos);
    CHECK(first < rad.find("w polygon f1"));
    CHECK(rad.find("w polygon f1") < second);
    CHECK(second < rad.find("w polygon f2"));
}

TEST_CASE("radiance_writer: glass, dielectric and metal classes; units to metres") {
    const std::string mgf =
        "m g =\n\tir 1.52 0\n\tc\n\trs 0.08 0\n\tc\n\tts 0.84 0\n"
        "m d =\n\tsides 1\n\tir 1.52 0\n\tc\n\trs 0.04 0\n\tc\n\tts 0.9 0\n"
        "m al =\n\tc\n\trd 0.1\n\tc\n\tcxy 0.4 0.4\n\trs 0.8 0.05\n"
        "v a =\n\tp 0 0 0\nv b =\n\tp 100 0 0\nv c =\n\tp 0 100 0\n"
        "m g\nf a b c\nm d\nf a b c\nm al\nf a b c\n";
    // Centimetres through the XML unit wrapper (xml-format.md §4).
    const std::string in_metres = "xf -s 0.01000\n" + mgf + "\nxf\n";
    const Scene s = read_mgf_string(in_metres, "cm.mgf");
    const std::string rad = radiance_string(s);
    CHECK(contains(rad, "\nvoid glass g\n0\n0\n4 "));
    CHECK(contains(rad, " 1.520000\n"));
    CHECK(contains(rad, "\nvoid dielectric d\n0\n0\n5 "));
    CHECK(!contains(rad, "mixfunc d"));  // dielectrics are one-sided by nature
    CHECK(contains(rad, "\nvoid metal al\n0\n0\n5 "));
    // metal specularity rs/(rd+rs) = 0.888889, roughness 0.05.
    CHECK(contains(rad, " 0.888889 0.050000\n"));
    const Scene back = read_radiance_string(rad, "cm.rad");
    CHECK(back.bounds().hi.x == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(back.total_area() == doctest::Approx(3 * 0.5).epsilon(1e-12));
}

TEST_CASE("radiance_writer: the frads blinds (76 faces) keep area and bounds") {
    const Scene s = read_mgf(testutil::geometry("frads_blinds30_embedded.mgf"));
    const Scene back = read_radiance_string(radiance_string(s), "frads.rad");
    check_same_faces(s, back);
    // Independent sum over the MGF faces (Newell areas): 17.63865 m^2.
    CHECK(back.total_area() == doctest::Approx(17.63865).epsilon(1e-9));
    CHECK(back.bounds().lo.x == doctest::Approx(-1.53));
    CHECK(back.bounds().hi.y == doctest::Approx(0.885));
    CHECK(back.bounds().lo.z == doctest::Approx(-0.131650635095));
}

TEST_CASE("radiance_writer: an MGF emitter becomes a light of radiance ed/(pi*179)") {
    const std::string mgf =
        "m lamp =\n\tc\n\ted 1000\nv a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nf a b c\n";
    const std::string rad = radiance_string(read_mgf_string(mgf, "lamp.mgf"));
    CHECK(contains(rad, "\nvoid light lamp\n0\n0\n3 1.778268 1.778268 1.778268\n"));  // 1000/(pi*179)
    CHECK(contains(rad, "\nlamp polygon f1\n"));
}
