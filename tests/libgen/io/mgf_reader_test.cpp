// MGF reader against the real CFS models of ../shared/data/geometry and small
// hand-made inputs with known areas.
#include <doctest/doctest.h>

#include <libgen/io/mgf_reader.h>

#include <cmath>

#include "test_util.h"

using namespace bsdf;
using testutil::error_of;
using testutil::Warnings;

TEST_CASE("mgf_reader: Radiance's blinds20c.mgf (xf -rx -20 -a 33)") {
    Warnings w;
    const Scene s = read_mgf(testutil::geometry("radiance_blinds20c.mgf"), w.options());
    CHECK(w.list.empty());
    CHECK(s.face_count() == 66);
    CHECK(s.triangle_count() == 132);
    CHECK(s.total_area() == doctest::Approx(66 * 3.0 * 0.04).epsilon(1e-12));
    const auto per_obj = s.faces_per_object();
    CHECK(per_obj.at("VenetianBlinds.mSlat") == 33);
    CHECK(per_obj.at("VenetianBlinds.gSlat") == 33);
    // A 4 cm slat tilted -20 deg about X, 33 copies 3 cm apart: checkBSDF reports
    // 300 x 97.369 x 3.75911 cm for the published blinds20c.xml.
    const Bounds b = s.bounds();
    const double s20 = std::sin(20 * kPi / 180), c20 = std::cos(20 * kPi / 180);
    CHECK(b.lo.x == doctest::Approx(-1.5));
    CHECK(b.hi.x == doctest::Approx(1.5));
    CHECK(b.lo.y == doctest::Approx(-0.04 * s20));
    CHECK(b.hi.y == doctest::Approx(32 * 0.03 + 1e-5 * c20));
    CHECK(b.lo.z == doctest::Approx(-0.04 * c20));
    CHECK(b.hi.z == doctest::Approx(0.0));  // the slats' front edges stay at z = 0
    CHECK(b.size().y == doctest::Approx(0.97369).epsilon(1e-5));
    CHECK(b.size().z == doctest::Approx(0.0375911).epsilon(1e-5));
    // Materials: magenta plastic, specular green -> metal by mgf2rad's rules.
    const auto mag = s.find_material("MagentaPlastic"), green = s.find_material("SpecularGreen");
    REQUIRE(mag);
    REQUIRE(green);
    CHECK(s.materials[*mag].type() == MaterialType::plastic);
    CHECK(s.materials[*green].type() == MaterialType::metal);
    CHECK(s.materials[*mag].mgf().rd == 0.7);
    CHECK(s.materials[*mag].mgf().rd_c == Chromaticity{0.45, 0.3});
    CHECK(s.materials[*green].mgf().rs_a == 0.03);
    CHECK(s.area_per_material().at("MagentaPlastic") == doctest::Approx(3.96));
    // Two-sided: both sides carry the material.
    CHECK(s.triangles[0].material[0] == s.triangles[0].material[1]);
}

TEST_CASE("mgf_reader: genBSDF's embedded MGF of pyradiance blinds and frads blinds") {
    Warnings w;
    const Scene s = read_mgf(testutil::geometry("pyradiance_blinds_embedded.mgf"), w.options());
    CHECK(s.face_count() == 311);
    CHECK(s.total_area() == doctest::Approx(34.3241).epsilon(1e-5));
    const Bounds b = s.bounds();  // wrapped in xf -t -3.048 -0.75565 0 (centred)
    CHECK(b.lo.x == doctest::Approx(-3.048));
    CHECK(b.hi.x == doctest::Approx(3.048));
    CHECK(b.size().y == doctest::Approx(1.5367));
    CHECK(b.lo.z == doctest::Approx(-0.048591));
    CHECK(b.hi.z == doctest::Approx(0.0).epsilon(1e-12));
    const auto glazing = s.find_material("Glazing");
    REQUIRE(glazing);
    CHECK(s.materials[*glazing].type() == MaterialType::glass);  // ir 1.52, rs .068, ts .5963
    CHECK(s.area_per_material().at("Glazing") == doctest::Approx(6.096 * 1.5367));

    const Scene f = read_mgf(testutil::geometry("frads_blinds30_embedded.mgf"));
    CHECK(f.face_count() == 76);
    CHECK(f.total_area() == doctest::Approx(17.6386).epsilon(1e-5));
    CHECK(f.faces_per_material().at("blindmaterial") == 69);
    const Bounds fb = f.bounds();
    CHECK(fb.lo.x == doctest::Approx(-1.53));
    CHECK(fb.hi.x == doctest::Approx(1.52));
    CHECK(fb.lo.y == doctest::Approx(-1.855));
    CHECK(fb.hi.y == doctest::Approx(0.885));
    CHECK(fb.lo.z == doctest::Approx(-0.131650635));
    CHECK(std::fabs(fb.hi.z) < 1e-12);
}

TEST_CASE("mgf_reader: Radiance examp1.mgf syntax sample (xf -s, cyl, prism, named colours, ed)") {
    Warnings w;
    const Scene s = read_mgf(testutil::geometry("radiance_examp1_luminaire.mgf"), w.options());
    CHECK(w.count("'ed' (emittance) ignored") == 1);  // once, though used twice or more
    // Flat faces and prisms as given, cylinders tessellated to 0.1% area (default).
    CHECK(s.face_count() == 262);
    CHECK(s.triangle_count() == 612);
    CHECK(s.total_area() == doctest::Approx(1.06128496).epsilon(1e-6));
    const Bounds b = s.bounds();  // inches: xf -s .0254
    CHECK(b.lo.x == doctest::Approx(-0.612775));
    CHECK(b.hi.x == doctest::Approx(0.612775));
    CHECK(b.lo.y == doctest::Approx(-0.12854305));
    CHECK(b.hi.y == doctest::Approx(0.12854305));
    CHECK(b.lo.z == doctest::Approx(-0.04445));
    CHECK(b.hi.z == doctest::Approx(0.044454826));
    CHECK(s.faces_per_object().count("reflector.vane") == 1);
}

TEST_CASE("mgf_reader: prism, fh, curved primitives and transforms have the exact areas") {
    const std::string text = R"(# unit cube as a prism of a unit square extruded by 1
v a = 
	p 0 0 0
v b =
	p 1 0 0
v c =
	p 1 1 0
v d =
	p 0 1 0
m white =
	rd .5
o box
prism a b c d 1
o
v h1 =
	p .25 .25 0
v h2 =
	p .75 .25 0
v h3 =
	p .75 .75 0
v h4 =
	p .25 .75 0
xf -t 5 0 0
fh a b c d - h4 h3 h2 h1
xf
v cen =
	p 0 0 10
	n 0 0 1
ring cen 0.5 1
sph cen 2
cyl a 0.5 c
cone a 1 d 0
torus cen 1 3
)";
    Warnings w;
    const Scene s = read_mgf_string(text, "inline.mgf", w.options());
    CHECK(w.list.empty());
    const auto per = s.area_per_material();
    double total = 0;
    for (auto& [k, v] : per) total += v;
    const double expect = 6.0 + 0.75 + kPi * (1 - 0.25) + 4 * kPi * 4 + 2 * kPi * 0.5 * std::sqrt(2.0) +
                          kPi * 1 * std::sqrt(1 + 1) + 4 * kPi * kPi * 2 * 1;
    CHECK(total == doctest::Approx(expect).epsilon(1e-3));
    CHECK(s.faces_per_object().at("box") == 6);
    // Prism: closed, all normals outward (divergence theorem: sum of n*A*x_centroid = volume).
    double vol = 0;
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t) {
        if (s.faces[s.triangles[t].face].object != s.faces[0].object) continue;
        const auto& tri = s.triangles[t];
        const Vec3 c = (s.vertices[tri.v[0]] + s.vertices[tri.v[1]] + s.vertices[tri.v[2]]) / 3.0;
        vol += s.normal(t).x * c.x * s.area(t);
    }
    CHECK(std::fabs(vol) == doctest::Approx(1.0));
    // The prism's given end face points outward: extruded toward -z (opposite its +z normal).
    CHECK(s.bounds().lo.z == doctest::Approx(-1.0));
}

TEST_CASE("mgf_reader: arrays, mirrors and includes relative to the including file") {
    testutil::TempDir dir;
    std::filesystem::create_directories(dir.path / "sub");
    dir.write("sub/slat.mgf", "v p1 =\n\tp 0 0 0\nv p2 =\n\tp 1 0 0\nv p3 =\n\tp 1 0 -.1\nv p4 =\n\tp 0 0 -.1\n"
                              "f p1 p2 p3 p4\ni more.mgf\n");
    dir.write("sub/more.mgf", "# nothing but a comment\n");
    const auto top = dir.write("top.mgf", "m s =\n\trd .5\nxf -a 3 -t 0 .2 0 -a 2 -t 2 0 0\ni sub/slat.mgf\nxf\n"
                                          "i sub/slat.mgf -mx -t 0 0 -1\n");
    const Scene s = read_mgf(top);
    CHECK(s.face_count() == 7);
    CHECK(s.total_area() == doctest::Approx(0.7));
    const Bounds b = s.bounds();
    CHECK(b.hi.y == doctest::Approx(0.4));
    CHECK(b.hi.x == doctest::Approx(3.0));
    CHECK(b.lo.x == doctest::Approx(-1.0));  // mirrored copy
    CHECK(b.lo.z == doctest::Approx(-1.1));
    // Front of the plain slat: right-hand rule of p1 p2 p3 gives +y; the mirrored copy
    // keeps facing +y because mirroring reverses the loop (§4).
    CHECK(s.normal(0).y == doctest::Approx(1.0));
    CHECK(s.normal(std::uint32_t(s.triangle_count() - 1)).y == doctest::Approx(1.0));
}

TEST_CASE("mgf_reader: one-sided materials have an invisible back; dielectrics stay one material") {
    const Scene s = read_mgf_string(
        "m one =\n\tsides 1\n\trd .4\nm die =\n\tsides 1\n\tir 1.5 0\n\trs .04 0\n\tts .9 0\n"
        "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nm one\nf a b c\nm die\nf a b c\n",
        "sides.mgf");
    REQUIRE(s.face_count() == 2);
    CHECK(s.materials[s.faces[0].material[0]].name() == "one");
    CHECK(s.faces[0].material[1] == kInvisibleMaterial);
    CHECK(s.materials[s.faces[1].material[0]].type() == MaterialType::dielectric);
    CHECK(s.faces[1].material[1] == s.faces[1].material[0]);
}

TEST_CASE("mgf_reader: every colour entity gives the RGB mgf2rad gives (mgf-subset.md §7, §9)") {
    // tests/data/geometry/colour_entities.mgf through Radiance's mgf2rad (built
    // from the public NREL/Radiance repository): type, RGB and the first scalars as
    // it prints them (%f). xy colours agree to the printing; spectra to 3e-4
    // relative: mgf2rad dithers each of its 41 spectral samples by up to 1e-4 of
    // their peak (frand() in the parser), which moves a small channel that much.
    struct Expect {
        const char* name;
        MaterialType type;
        Rgb rgb;
        double p0, p1, p2, p3;
        bool spectral;
    };
    const Expect expect[] = {
        {"MagentaPlastic", MaterialType::plastic, {1.677905, 0.344030, 0.600828}, 0.02, 0.05, 0, 0, false},  // cxy
        {"SpecularGreen", MaterialType::metal, {0.138419, 0.898658, 0.171458}, 0.923077, 0.03, 0, 0, false},  // cxy, rd+rs
        {"mSpecA", MaterialType::plastic, {0.609827, 0.495388, 0.098308}, 0, 0, 0, 0, true},        // cspec, 50 nm
        {"mSpecFine", MaterialType::plastic, {0.539578, 0.511966, 0.214284}, 0, 0, 0, 0, true},     // cspec, 5 nm
        {"mSpecWide", MaterialType::plastic, {0.281664, 0.453131, 0.334681}, 0, 0, 0, 0, true},     // cspec, 300-900 nm
        {"mWarm", MaterialType::plastic, {0.870285, 0.534149, 0.175124}, 0, 0, 0, 0, true},         // cct 3000
        {"mMixXY", MaterialType::plastic, {0.307155, 0.011628, 3.253350}, 0, 0, 0, 0, false},       // cmix of cxy
        {"mMixSpec", MaterialType::plastic, {0.340395, 0.527710, 0.866475}, 0, 0, 0, 0, true},      // cmix of cspec
        {"mTrans", MaterialType::trans, {0.782567, 0.125841, 6.300672}, 0, 0, 0.714286, 0.2, false},  // rd, td, ts
        {"mGlass", MaterialType::glass, {0.747207, 0.932909, 0.876132}, 1.52, 0, 0, 0, false},      // ts, rs, ir
        {"mTdOnly", MaterialType::trans, {1.044969, 0.762462, 0.185870}, 0, 0, 0.625, 0, true},      // td cspec, rd cct
    };
    const Scene s = read_mgf(std::string(FASTBSDF_TEST_DATA) + "/geometry/colour_entities.mgf");
    for (const Expect& e : expect) {
        CAPTURE(e.name);
        const auto k = s.find_material(e.name);
        REQUIRE(k);
        const Material& m = s.materials[*k];
        CHECK(m.type() == e.type);
        const double got[3] = {m.colour().r, m.colour().g, m.colour().b}, want[3] = {e.rgb.r, e.rgb.g, e.rgb.b};
        for (int c = 0; c < 3; ++c) {
            INFO("channel " << c << ": " << got[c] << " (mgf2rad " << want[c] << ")");
            if (e.spectral)
                CHECK(std::fabs(got[c] / want[c] - 1) < 3e-4);
            else
                CHECK(std::fabs(got[c] - want[c]) < 3e-6);  // %f rounding and 6-digit matrices
        }
        const double p[4] = {e.p0, e.p1, e.p2, e.p3};
        for (int i = 0; i < 4; ++i) CHECK(std::fabs(m.param(i) - p[i]) < 1e-6);
    }
}

TEST_CASE("mgf_reader: colour entity errors name the line") {
    auto err = [](const std::string& text) { return error_of([&] { (void)read_mgf_string(text, "c.mgf"); }); };
    CHECK(err("c a =\n\tcct 900\n") == "c.mgf:2: colour temperature below 1000 K");
    CHECK(err("c a =\n\tcspec 800 900 1 1\n") == "c.mgf:2: cspec range has no part in 380-780 nm");
    CHECK(err("c a =\n\tcspec 380 780 0 0 0\n") == "c.mgf:2: cspec spectrum has no visible power");
    CHECK(err("c a =\n\tcmix .5 nothere\n") == "c.mgf:2: undefined colour 'nothere'");
}

TEST_CASE("mgf_reader: bad input is reported with file and line") {
    Warnings w;
    // Unknown entities: warned once each, not fatal.
    const Scene s = read_mgf_string("frobnicate 1 2\nfrobnicate 3\nies lamp.ies\nv a =\n\tp 0 0 0\n", "u.mgf", w.options());
    CHECK(w.count("unknown MGF entity 'frobnicate'") == 1);
    CHECK(w.any("u.mgf:1:"));
    CHECK(w.count("'ies'") == 1);
    CHECK(s.face_count() == 0);

    CHECK(error_of([] { read_mgf_string("v a =\n\tp 0 0 x1\n", "n.mgf"); }) == "n.mgf:2: malformed number 'x1'");
    CHECK(error_of([] { read_mgf_string("\n\nf a b c\n", "f.mgf"); }) == "f.mgf:3: undefined vertex 'a'");
    CHECK(error_of([] { read_mgf_string("m nope\n", "m.mgf"); }) == "m.mgf:1: undefined material 'nope'");
    CHECK(error_of([] { read_mgf_string("i missing.mgf\n", "i.mgf", {}, "/nonexistent"); })
              .find("i.mgf:1: include file '/nonexistent/missing.mgf' not found") == 0);
    CHECK(error_of([] { read_mgf_string("v a =\n\tp 0 0 0\nring a 0 1\n", "r.mgf"); }) == "r.mgf:3: ring centre 'a' has no normal");
    CHECK(error_of([] { read_mgf_string("xf -q 3\nxf\n", "x.mgf"); }) == "x.mgf:1: unknown transform option '-q'");
    CHECK(error_of([] { read_mgf_string("m a =\n\trd 1.5\n", "rd.mgf"); }) == "rd.mgf:2: rd out of range: 1.5");
    // Continued lines report the line where the entity starts.
    CHECK(error_of([] { read_mgf_string("v a =\n\tp 0 \\\n 0 zz\n", "c.mgf"); }) == "c.mgf:2: malformed number 'zz'");

    // Degenerate and non-planar faces: warned, then skipped / triangulated.
    Warnings w2;
    const Scene g = read_mgf_string(
        "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 2 0 0\nv d =\n\tp 1 1 0.3\nv e =\n\tp 0 1 0\n"
        "f a b c\nf a b d e\n",
        "g.mgf", w2.options());
    CHECK(w2.any("g.mgf:11: degenerate face (no area) skipped"));
    CHECK(w2.any("g.mgf:12: non-planar face"));
    CHECK(g.face_count() == 1);
    CHECK(g.triangle_count() == 2);
}

TEST_CASE("mgf_reader: nested xf arrays stop at ReadOptions::max_faces with the line that crossed it") {
    // 1000^3 copies of one face in four lines.
    const std::string text = "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\n"
                             "xf -a 1000 -t 0 0 -1\nxf -a 1000 -t 0 2 0\nxf -a 1000 -t 2 0 0\nf a b c\nxf\nxf\nxf\n";
    ReadOptions o;
    o.max_faces = 5000;
    CHECK(error_of([&] { read_mgf_string(text, "deep.mgf", o); }) ==
          "deep.mgf:10: more than 5000 faces: the scene is too large (nested xf arrays multiply their contents)");
    o.max_faces = 1000000000;
    const std::string two = "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\n"
                            "xf -a 30 -t 0 0 -1\nxf -a 40 -t 0 2 0\nf a b c\nxf\nxf\n";
    CHECK(read_mgf_string(two, "two.mgf", o).faces.size() == 1200);
}

TEST_CASE("mgf_reader: objects nested more than 100 deep are refused at the line of the 101st") {
    std::string text;
    for (int k = 0; k < 101; ++k) text += "o n" + std::to_string(k) + "\n";
    CHECK(error_of([&] { read_mgf_string(text, "deep.mgf"); }) ==
          "deep.mgf:101: objects nested deeper than 100 levels (an 'o' end missing?)");
    std::string ok;
    for (int k = 0; k < 100; ++k) ok += "o n" + std::to_string(k) + "\n";
    CHECK_NOTHROW(read_mgf_string(ok + "v a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nf a b c\n", "ok.mgf"));
}

TEST_CASE("mgf_reader: nested arrays of entities that make no faces stop too") {
    // 10^12 colour contexts and no face at all.
    const std::string text = "xf -a 10000\nxf -a 10000\nxf -a 10000\nc\n\tcxy 0.3 0.3\nxf\nxf\nxf\n";
    ReadOptions o;
    o.max_faces = 1000;
    CHECK(error_of([&] { read_mgf_string(text, "spin.mgf", o); }).find("spin.mgf:4: more than 16000 entities to read") == 0);
}
