// Radiance reader against the real models of ../shared/data/geometry.
#include <doctest/doctest.h>

#include <filesystem>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/radiance_reader.h>

#include <cmath>
#include <cstdlib>

#include "test_util.h"

using namespace bsdf;
using testutil::error_of;
using testutil::Warnings;

TEST_CASE("radiance_reader: pyradiance blinds.rad and its genBSDF MGF give the same scene") {
    Warnings w;
    const Scene r = read_radiance(testutil::geometry("pyradiance_blinds.rad"), w.options());
    CHECK(w.list.empty());
    CHECK(r.face_count() == 311);  // 310 Blinds polygons + 1 Glazing
    CHECK(r.faces_per_material().at("Blinds") == 310);
    CHECK(r.faces_per_material().at("Glazing") == 1);
    const Bounds b = r.bounds();  // MANIFEST: x 0..6.096, y -0.0127..1.524, z -0.048591..0
    CHECK(b.lo.x == doctest::Approx(0.0));
    CHECK(b.hi.x == doctest::Approx(6.096));
    CHECK(b.lo.y == doctest::Approx(-0.0127));
    CHECK(b.hi.y == doctest::Approx(1.524));
    CHECK(b.lo.z == doctest::Approx(-0.048591));
    CHECK(b.hi.z == doctest::Approx(0.0));
    const Scene m = read_mgf(testutil::geometry("pyradiance_blinds_embedded.mgf"));
    CHECK(m.face_count() == r.face_count());
    CHECK(std::fabs(m.total_area() - r.total_area()) <= 1e-3 * r.total_area());
    CHECK(r.total_area() == doctest::Approx(34.3241).epsilon(1e-5));
    // Same size; the embedded copy is centred by genBSDF (xf -t -3.048 -0.75565 0).
    const Bounds mb = m.bounds();
    CHECK(mb.size().x == doctest::Approx(b.size().x));
    CHECK(mb.size().y == doctest::Approx(b.size().y));
    CHECK(mb.size().z == doctest::Approx(b.size().z));
    const auto& glass = r.materials[*r.find_material("Glazing")];
    CHECK(glass.type() == MaterialType::glass);
    CHECK(glass.colour() == Rgb::grey(0.65));
}

TEST_CASE("radiance_reader: pyradiance metal grate and genblinds reference") {
    const Scene g = read_radiance(testutil::geometry("pyradiance_metalGrateSection.rad"));
    CHECK(g.face_count() == 128);
    const Bounds b = g.bounds();  // 1.2319 x 0.9144 x 0.0381 m
    CHECK(b.size().x == doctest::Approx(1.2319));
    CHECK(b.size().y == doctest::Approx(0.9144));
    CHECK(b.size().z == doctest::Approx(0.0381));
    CHECK(b.lo.x == doctest::Approx(0.0));
    CHECK(b.hi.y == doctest::Approx(-0.000462));
    CHECK(b.hi.z == doctest::Approx(0.0));
    CHECK(g.total_area() == doctest::Approx(1.97478).epsilon(1e-5));
    const auto& metal = g.materials[*g.find_material("aluminium_metal_grate")];
    CHECK(metal.type() == MaterialType::metal);
    CHECK(metal.param(0) == doctest::Approx(0.01));

    // genblinds.rad uses the undefined material "mat": supply one first, as the
    // MANIFEST suggests; files are read as one stream.
    testutil::TempDir dir;
    const auto mat = dir.write("mat.rad", "void plastic mat 0 0 5 .5 .5 .5 0 0\n");
    const Scene s = read_radiance(std::vector<std::filesystem::path>{mat, testutil::geometry("radiance_genblinds_ref.rad")});
    CHECK(s.face_count() == 120);  // 8 slats x 15 facets
    // genblinds mat blind 1.5 10 5 8 37 +r 2: slats 1.5 deep (chord) and 10 long,
    // curved with radius 2: arc length 2*2*asin(0.75/2) per slat; 15 facets per slat.
    const double chord = 1.5, R = 2, half = std::asin(chord / 2 / R);
    const double facets = 15 * 2 * R * std::sin(half / 15);  // inscribed polyline
    CHECK(s.total_area() == doctest::Approx(8 * 10 * facets).epsilon(1e-3));
    // Radiance's genblinds frame: slats along Y (10 long), stacked along Z (height 5),
    // depth 1.5 at 37 degrees: x extent 1.5 cos 37.
    const Bounds gb = s.bounds();
    CHECK(gb.lo.x == doctest::Approx(0.0));
    CHECK(gb.hi.x == doctest::Approx(1.5 * std::cos(37 * kPi / 180)).epsilon(1e-6));
    CHECK(gb.lo.y == doctest::Approx(0.0));
    CHECK(gb.hi.y == doctest::Approx(10.0));
    CHECK(gb.lo.z == doctest::Approx(0.3125));
    CHECK(gb.hi.z == doctest::Approx(5.59022253));
    CHECK(error_of([] { read_radiance(testutil::geometry("radiance_genblinds_ref.rad")); })
              .find("radiance_genblinds_ref.rad:3: undefined modifier 'mat'") != std::string::npos);
}

TEST_CASE("radiance_reader: sawtooth.rad needs genprism; missing commands are named") {
    const std::string e = error_of([] { read_radiance(testutil::geometry("sawtooth.rad")); });
    CHECK(e.find("sawtooth.rad:10: command not found: genprism") != std::string::npos);
}

TEST_CASE("radiance_reader: sawtooth.rad runs genprism and xform when they are installed") {
    // Stand-ins on PATH for Radiance's genprism and xform: genprism must be called
    // with sawtooth.pts next to the file (the command runs in the file's directory).
    testutil::TempDir dir;
    std::filesystem::copy_file(testutil::geometry("sawtooth.rad"), dir.path / "sawtooth.rad");
    std::filesystem::copy_file(testutil::geometry("sawtooth.pts"), dir.path / "sawtooth.pts");
    std::filesystem::create_directories(dir.path / "bin");
    const auto gp = dir.write("bin/genprism", "#!/bin/sh\n[ -f \"$3\" ] || exit 2\n"
                                              "echo \"$1 polygon $2.1 0 0 12 0 0 0 300 0 0 300 0 300 0 0 300\"\n");
    const auto xf = dir.write("bin/xform", "#!/bin/sh\ncat\n");
    std::filesystem::permissions(gp, std::filesystem::perms::owner_all);
    std::filesystem::permissions(xf, std::filesystem::perms::owner_all);
    const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
    setenv("PATH", ((dir.path / "bin").string() + ":" + old_path).c_str(), 1);
    std::string err;
    Scene s;
    try {
        s = read_radiance(dir.path / "sawtooth.rad");
    } catch (const InputError& e) {
        err = e.what();
    }
    setenv("PATH", old_path.c_str(), 1);
    CHECK(err == "");
    CHECK(s.face_count() == 1);
    CHECK(s.total_area() == doctest::Approx(300.0 * 300.0));
    CHECK(s.materials[s.faces[0].material[0]].name() == "alum");
    CHECK(s.materials[s.faces[0].material[0]].type() == MaterialType::metal);
}

TEST_CASE("radiance_reader: !commands run through /bin/sh in the file's directory") {
    testutil::TempDir dir;
    dir.write("part.rad", "m polygon p1 0 0 12 0 0 0  1 0 0  1 1 0  0 1 0\n");
    const auto top = dir.write("top.rad", "void plastic m 0 0 5 .5 .5 .5 0 0\n!cat part.rad\n"
                                          "!printf 'm ring r1 0 0 8 0 0 -1  0 0 1  0 2\\n'\n"
                                          "m alias m2 m\nm2 polygon p2 0 0 9 0 0 -1 2 0 -1 0 2 -1\n");
    const Scene s = read_radiance(top);
    CHECK(s.faces_per_object().at("p1") == 1);
    CHECK(s.total_area() == doctest::Approx(1 + 4 * kPi + 2).epsilon(1e-3));
    const auto failing = dir.write("fail.rad", "!exit 3\n");
    CHECK(error_of([&] { read_radiance(failing); }).find("fail.rad:1: command '!exit 3' failed with status 3") != std::string::npos);
}

TEST_CASE("radiance_reader: with commands disabled a '!' line is an error naming it; faces are limited") {
    ReadOptions o;
    o.allow_commands = false;
    const std::string text = "void plastic m 0 0 5 .5 .5 .5 0 0\n!touch should-not-exist\n";
    CHECK(error_of([&] { read_radiance_string(text, "x.rad", o); }) ==
          "x.rad:2: commands are disabled here: '!touch should-not-exist'");
    ReadOptions few;
    few.max_faces = 2;
    const std::string three = "void plastic m 0 0 5 .5 .5 .5 0 0\n"
                              "m polygon a 0 0 9 0 0 0 1 0 0 0 1 0\nm polygon b 0 0 9 0 0 1 1 0 1 0 1 1\n"
                              "m polygon c 0 0 9 0 0 2 1 0 2 0 1 2\n";
    CHECK(error_of([&] { read_radiance_string(three, "x.rad", few); }) ==
          "x.rad:4: more than 2 faces: the scene is too large");
    few.max_faces = 3;
    CHECK(read_radiance_string(three, "x.rad", few).faces.size() == 3);
}

TEST_CASE("radiance_reader: primitives, sidedness and materials") {
    const Scene s = read_radiance_string(
        "void mirror mir 0 0 3 .9 .9 .9\n"
        "void trans tr 0 0 7 .8 .8 .8 .04 0 .5 .3\n"
        "void dielectric die 0 0 5 1 1 1 1.5 0\n"
        "void plastic2 p2 4 1 0 0 . 0 6 .5 .5 .5 .05 .1 .2\n"
        "mir sphere s 0 0 4 0 0 0 1\n"
        "tr bubble b 0 0 4 5 0 0 1\n"
        "die cylinder c 0 0 7 0 0 0 0 0 1 1\n"
        "p2 cup k 0 0 8 0 0 0 0 0 2 1 0\n"
        "void polygon invisible 0 0 9 0 0 0 1 0 0 0 1 0\n",
        "prims.rad");
    const auto mat = [&](const std::string& obj) {
        for (const Face& f : s.faces)
            if (s.objects[f.object] == obj) return f.material;
        return std::array<std::uint32_t, 2>{~0u, ~0u};
    };
    CHECK(s.materials[mat("s")[0]].type() == MaterialType::mirror);
    CHECK(mat("s")[1] == mat("s")[0]);  // Radiance surfaces are two-sided; the model decides
    CHECK(s.materials[mat("k")[0]].param(1) == doctest::Approx(0.15));  // mean roughness
    CHECK(mat("invisible")[0] == kInvisibleMaterial);
    // Orientation: sphere outward, bubble inward (normal toward the centre).
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t) {
        const Face& f = s.faces[s.triangles[t].face];
        const auto& tri = s.triangles[t];
        const Vec3 c = (s.vertices[tri.v[0]] + s.vertices[tri.v[1]] + s.vertices[tri.v[2]]) / 3.0;
        if (s.objects[f.object] == "s") CHECK(dot(s.normal(t), c) > 0);
        if (s.objects[f.object] == "b") CHECK(dot(s.normal(t), c - Vec3{5, 0, 0}) < 0);
    }
    const auto area = [&](const std::string& obj) {
        double a = 0;
        for (std::uint32_t t = 0; t < s.triangles.size(); ++t)
            if (s.objects[s.faces[s.triangles[t].face].object] == obj) a += s.area(t);
        return a;
    };
    CHECK(area("s") == doctest::Approx(4 * kPi).epsilon(1e-3));
    CHECK(area("c") == doctest::Approx(2 * kPi).epsilon(1e-3));
    CHECK(area("k") == doctest::Approx(kPi * std::sqrt(5.0)).epsilon(1e-3));
    CHECK(area("s") <= 4 * kPi);
}

TEST_CASE("radiance_reader: bad input is reported with file and line") {
    CHECK(error_of([] { read_radiance_string("\nvoid plastic m 0 0 5 1 1 1 0 0\nm blob x 0 0 0\n", "a.rad"); }) ==
          "a.rad:3: unknown primitive type 'blob' (identifier 'x')");
    CHECK(error_of([] { read_radiance_string("void frobnium m 0 0 0\n", "b.rad"); }) ==
          "b.rad:1: unknown primitive type 'frobnium' (identifier 'm')");
    CHECK(error_of([] { read_radiance_string("nomat polygon p 0 0 9 0 0 0 1 0 0 0 1 0\n", "c.rad"); }) ==
          "c.rad:1: undefined modifier 'nomat'");
    CHECK(error_of([] { read_radiance_string("void plastic m 0 0 5 1 1 1 0 0\nm polygon p 0 0 9\n0 0 0 1 0 0 0 1e 0\n", "d.rad"); }) ==
          "d.rad:3: malformed real argument '1e'");
    CHECK(error_of([] { read_radiance_string("void plastic m 0 0 4 1 1 1 0\n", "e.rad"); }) ==
          "e.rad:1: plastic needs 5 real arguments, got 4");
    CHECK(error_of([] { read_radiance_string("void plastic m 0 0 5 1 1 1 0 0\nm polygon p 0 0 8 0 0 0 1 0 0 0 1\n", "f.rad"); }) ==
          "f.rad:2: polygon 'p' needs 3n >= 9 real arguments, got 8");
    CHECK(error_of([] { read_radiance_string("void plastic m 0 0 5 1 1 1 0 0\nm polygon p 0 0 9 0 0 0 1 0", "g.rad"); })
              .find("g.rad:2: unexpected end of file") == 0);
    Warnings w;
    const Scene s = read_radiance_string(
        "void plastic m 0 0 5 1 1 1 0 0\n"
        "m polygon deg 0 0 9 0 0 0 1 0 0 2 0 0\n"
        "m polygon bent 0 0 12 0 0 0 1 0 0 1 1 .2 0 1 0\n"
        "void light lamp 0 0 3 100 100 100\n"
        "lamp polygon l 0 0 9 0 0 0 1 0 0 0 1 0\n"
        "void texfunc wavy 4 dx dy dz tex.cal 0 0\nwavy plastic w 0 0 5 .5 .5 .5 0 0\n",
        "h.rad", w.options());
    CHECK(w.any("h.rad:2: degenerate polygon 'deg' (no area) skipped"));
    CHECK(w.any("h.rad:3: non-planar polygon 'bent'"));
    CHECK(w.any("h.rad:4: material type light of 'lamp' is not supported; it absorbs"));
    CHECK(w.any("h.rad:6: texfunc 'wavy' ignored"));
    CHECK(s.face_count() == 2);
}

TEST_CASE("radiance_reader: built-in xform for !xform lines when Radiance is not installed") {
    testutil::TempDir dir;
    std::filesystem::create_directories(dir.path / "parts");
    // A unit square facing +Z at the origin, and a disc.
    dir.write("parts/square.rad", "m polygon sq 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0\n");
    dir.write("parts/disc.rad", "m ring d 0 0 8 0 0 0 0 0 1 0 1\n");
    const auto top = dir.write("top.rad",
                               "void plastic m 0 0 5 .5 .5 .5 0 0\nvoid metal m2 0 0 5 .8 .8 .8 .9 0\n"
                               "!xform -rx 90 -t 0 0 -2 parts/square.rad\n"
                               "!xform -n copy -a 3 -t 0 2 0 -m m2 parts/square.rad\n"
                               "!xform -mx -t 5 0 0 parts/square.rad\n"
                               "!xform -I -s 2 parts/disc.rad\n");
    Warnings w;
    const Scene s = read_radiance(top, w.options());
    // The reader's own test for Radiance's xform (radiance_reader.cpp).
    const bool have_xform = std::system("command -v xform >/dev/null 2>&1") == 0;
    CHECK(w.count("expanded by the built-in xform") == (have_xform ? 0u : 1u));
    if (!have_xform)
        CHECK(w.any("top.rad:3: Radiance's xform is not installed; '!xform -rx 90 -t 0 0 -2 parts/square.rad' "
                    "and later xform commands expanded by the built-in xform"));
    REQUIRE(s.face_count() >= 6);
    // 1: rotated +90 about X, the +Z normal becomes -Y; then moved to z in [-2, -1].
    CHECK(s.normal(0).y == doctest::Approx(-1.0));
    CHECK(s.vertices[s.triangles[0].v[0]].z == doctest::Approx(-2.0));
    // 2: three copies 2 apart in y with modifier m2 and prefixed names.
    CHECK(s.faces_per_object().at("copy.sq.0") == 1);  // xform: -n prefixes, arrays append ".k"
    CHECK(s.faces_per_object().at("copy.sq.2") == 1);
    CHECK(s.faces_per_material().at("m2") == 3);
    // 3: mirrored: still facing +Z (vertex order reversed), x in [4, 5].
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t)
        if (s.triangles[t].face == 4) CHECK(s.normal(t).z == doctest::Approx(1.0));
    for (auto v : s.faces[4].loop) CHECK(s.vertices[v].x >= 4.0 - 1e-12);
    // 4: inverted, scaled disc: area 4 pi, facing -Z.
    double disc = 0;
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t)
        if (s.objects[s.faces[s.triangles[t].face].object] == "d") {
            disc += s.area(t);
            CHECK(s.normal(t).z == doctest::Approx(-1.0));
        }
    CHECK(disc == doctest::Approx(4 * kPi).epsilon(1e-3));
    // Shell syntax is not expanded internally: it goes to /bin/sh.
    const auto piped = dir.write("piped.rad", "void plastic m 0 0 5 .5 .5 .5 0 0\n!cat parts/square.rad | xform -rx 90\n");
    const std::string e = error_of([&] { read_radiance(piped); });
    if (have_xform) CHECK(e.empty());
    else
        CHECK(e.find("piped.rad:2: command not found: xform (in '!cat parts/square.rad | xform -rx 90'; "
                     "install Radiance or expand the command's output into the file)") != std::string::npos);
}

TEST_CASE("radiance_reader: mgf2rad's one-sided mixfunc and illum") {
    const Scene s = read_radiance_string(
        "void trans film\n0\n0\n7 0.5 0.5 0.5 0 0 0.6 0\n"
        "void mixfunc film\n4 film void if(Rdot,1,0) .\n0\n0\n"
        "film polygon f1 0 0 9 0 0 0 1 0 0 0 1 0\n"
        "void plastic white 0 0 5 .5 .5 .5 0 0\n"
        "void illum port 1 white 0 3 1 1 1\n"
        "void illum hole 0 0 3 1 1 1\n"
        "port polygon f2 0 0 9 0 0 1 1 0 1 0 1 1\n"
        "hole polygon f3 0 0 9 0 0 2 1 0 2 0 1 2\n",
        "mgf2rad.rad");
    REQUIRE(s.face_count() == 3);
    CHECK(s.materials[s.faces[0].material[0]].type() == MaterialType::trans);
    CHECK(s.faces[0].material[1] == kInvisibleMaterial);
    CHECK(s.materials[s.faces[1].material[0]].name() == "white");
    CHECK(s.faces[1].material[1] == s.faces[1].material[0]);
    CHECK(s.faces[2].material[0] == kInvisibleMaterial);
    const Scene v = read_radiance_string("void alias gone void\ngone polygon p 0 0 9 0 0 0 1 0 0 0 1 0\n", "a.rad");
    CHECK(v.faces[0].material[0] == kInvisibleMaterial);
    CHECK(testutil::error_of([] { read_radiance_string("void alias x nothing\n", "b.rad"); }) ==
          "b.rad:1: undefined modifier 'nothing' in alias 'x'");
}
