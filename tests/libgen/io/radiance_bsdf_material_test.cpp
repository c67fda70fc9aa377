// Radiance's BSDF and aBSDF materials in the Radiance reader (issue 23): where the
// files are found, what is loaded once, the constant up vector and thickness
// with their function file and transform, the extra diffuse parts, and the
// sampled lobes against the file's own values.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <libgen/io/radiance_reader.h>
#include <libgen/io/radiance_writer.h>
#include <libgen/scene/material.h>

#include "test_util.h"

using namespace bsdf;
using testutil::error_of;

namespace {

namespace fs = std::filesystem;

fs::path bsdf_data(const std::string& name) { return fs::path(FASTBSDF_TEST_DATA) / "bsdf" / name; }

std::string square(const std::string& mod) {
    return mod + " polygon s\n0\n0\n12\n-1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\n";
}

const Material& material_of(const Scene& s, const std::string& name) {
    for (const Material& m : s.materials)
        if (m.name() == name) return m;
    FAIL("no material " << name);
    return s.materials.front();
}

struct TempDir {
    fs::path path;
    TempDir() {
        std::string t = (fs::temp_directory_path() / "fastbsdf-bsdfmat-XXXXXX").string();
        path = mkdtemp(t.data());
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

TEST_CASE("radiance BSDF: the file next to the scene, then on RAYPATH; each file loaded once") {
    TempDir dir;
    fs::create_directory(dir.path / "lib");
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "lib" / "grate.xml");
    const std::string text = "void BSDF a\n6 0 grate.xml 0 1 0 .\n0\n0\n" + square("a") +
                             "void BSDF b\n6 0.01 grate.xml 0 1 0 .\n0\n3 0.1 0.1 0.1\n" + square("b");
    // Not next to the scene, not on RAYPATH: named. (RAYPATH is restored after.)
    const char* was = std::getenv("RAYPATH");
    const std::string saved = was ? was : "";
    struct Restore {
        bool had;
        std::string value;
        ~Restore() {
            if (had) ::setenv("RAYPATH", value.c_str(), 1);
            else ::unsetenv("RAYPATH");
        }
    } restore{was != nullptr, saved};
    ::setenv("RAYPATH", (dir.path / "nowhere").c_str(), 1);
    CHECK(error_of([&] { read_radiance_string(text, "s.rad", {}, dir.path); }) ==
          "s.rad:1: BSDF 'a': BSDF file 'grate.xml' not found (next to the scene or on RAYPATH)");
    ::setenv("RAYPATH", (".:" + (dir.path / "lib").string()).c_str(), 1);
    const Scene s = read_radiance_string(text, "s.rad", {}, dir.path);
    const Material& a = material_of(s, "a");
    const Material& b = material_of(s, "b");
    REQUIRE(a.type() == MaterialType::bsdf);
    REQUIRE(a.layer() != nullptr);
    REQUIRE(b.layer() != nullptr);
    CHECK(&a.layer()->bsdf() == &b.layer()->bsdf());  // one load for both
    CHECK(a.layer()->thickness() == 0);
    CHECK(b.layer()->thickness() == doctest::Approx(0.01));
    // The extra front reflection is added to the file's Lambertian part.
    const Vec3 d{0, 0, -1}, ng{0, 0, 1};
    const double ra = a.albedo(d, ng, Side::front).reflect, rb = b.albedo(d, ng, Side::front).reflect;
    CHECK(rb - ra == doctest::Approx(0.1).epsilon(1e-6));
    // And next to the scene it is found without RAYPATH.
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "grate.xml");
    CHECK(read_radiance_string(text, "s.rad", {}, dir.path).face_count() == 2);
}

TEST_CASE("radiance BSDF: up vector and thickness from constants, the function file and the transform") {
    TempDir dir;
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "grate.xml");
    write(dir.path / "up.cal", "{ the up vector } ux = 0; uy = cos(0)*0 + 2 - 1; t : 0.02 * 2;\nf(x) = x;\n");
    SUBCASE("numbers and expressions") {
        const Scene s = read_radiance_string("void BSDF m\n6 2*0.005 grate.xml 0 -(-1) 0 .\n0\n0\n" + square("m"), "s.rad",
                                             {}, dir.path);
        const BsdfLayer& l = *material_of(s, "m").layer();
        CHECK(l.thickness() == doctest::Approx(0.01));
        CHECK(l.params().up.y == doctest::Approx(1));
    }
    SUBCASE("a function call is refused, naming it") {
        CHECK(error_of([&] {
                  read_radiance_string("void BSDF m\n6 t grate.xml ux uy 0 up.cal\n0\n0\n" + square("m"), "s.rad", {},
                                       dir.path);
              }) == "s.rad:1: BSDF 'm' up vector component 'uy': calls the function cos(); only constant expressions "
                    "are supported");
    }
    SUBCASE("the function file's constants, and -rx 90 after it: the up vector turns, the thickness scales") {
        write(dir.path / "up.cal", "ux = 0; uy = 1; t : 0.02 * 2;\n");
        const Scene s = read_radiance_string("void BSDF m\n10 t grate.xml ux uy 0 up.cal -rx 90 -s 2\n0\n0\n"
                                             "m polygon s\n0\n0\n12\n-1 0 -1\n1 0 -1\n1 0 1\n-1 0 1\n",
                                             "s.rad", {}, dir.path);
        const BsdfLayer& l = *material_of(s, "m").layer();
        CHECK(l.thickness() == doctest::Approx(0.08));
        CHECK(l.params().up.x == doctest::Approx(0).scale(1));
        CHECK(l.params().up.y == doctest::Approx(0).scale(1));
        CHECK(l.params().up.z == doctest::Approx(2));
        // The frame on that face: Z the normal, Y along the up vector.
        Frame f;
        REQUIRE(l.frame({0, -1, 0}, f));
        CHECK(f.t.z == doctest::Approx(1));
    }
    SUBCASE("a function file that is not definitions: its own line") {
        write(dir.path / "bad.cal", "{ comment\n over two lines }\nux = 0;\n\n  uy 1;\n");
        CHECK(error_of([&] {
                  read_radiance_string("void BSDF m\n6 0 grate.xml ux uy 0 bad.cal\n0\n0\n" + square("m"), "s.rad", {},
                                       dir.path);
              }) == "s.rad:1: BSDF 'm': function file " + (dir.path / "bad.cal").string() +
                        ":5: not a definition: 'uy 1'");
    }
    SUBCASE("a thickness within 1e-6 of 0 is 0 (no proxy), as in Radiance") {
        const Scene s = read_radiance_string("void BSDF m\n6 5e-7 grate.xml 0 1 0 .\n0\n0\n" + square("m"), "s.rad", {},
                                             dir.path);
        CHECK(material_of(s, "m").layer()->thickness() == 0);
    }
    SUBCASE("an undefined name is refused, naming it") {
        CHECK(error_of([&] {
                  read_radiance_string("void BSDF m\n6 0 grate.xml Dx 1 0 .\n0\n0\n" + square("m"), "s.rad", {},
                                       dir.path);
              }).find("s.rad:1: BSDF 'm' up vector component 'Dx': Dx is not a constant") == 0);
    }
}

TEST_CASE("radiance BSDF: the sampled lobes are the file's, with probability equal to its dh") {
    TempDir dir;
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "grate.xml");
    const Scene s = read_radiance_string("void BSDF m\n6 0 grate.xml 0 1 0 .\n0\n0\n" + square("m"), "s.rad", {}, dir.path);
    const Material& m = material_of(s, "m");
    const Bsdf& b = m.layer()->bsdf();
    const Vec3 ng{0, 0, 1};
    for (Vec3 d : {Vec3{0, 0, -1}, normalize(Vec3{0.5, 0.2, -0.8}), normalize(Vec3{-0.3, 0.6, 0.7})}) {
        CAPTURE(d.z);
        const Side side = side_of(d, ng);
        const Vec3 in = d * -1.0;
        // Albedo = the file's directional-hemispherical values.
        const Material::Albedo a = m.albedo(d, ng, side);
        CHECK(a.reflect == doctest::Approx(b.direct_hemi(in, kSampleR | kSampleS | kSampleD)).epsilon(1e-9));
        CHECK(a.transmit == doctest::Approx(b.direct_hemi(in, kSampleT | kSampleS | kSampleD)).epsilon(1e-9));
        // Monte Carlo over u1: reflected and transmitted fractions, weight 1.
        const int n = 20000;
        double r = 0, t = 0;
        for (int k = 0; k < n; ++k) {
            const double u1 = (k + 0.5) / n, u2 = std::fmod(k * 0.618034, 1.0), u3 = std::fmod(k * 0.754878, 1.0);
            const ScatterSample x = m.sample(d, ng, side, u1, u2, u3);
            if (x.event == Event::reflect) r += x.weight;
            if (x.event == Event::transmit) t += x.weight;
            if (x.event != Event::absorb) {
                CHECK(x.weight == 1);
                CHECK((dot(x.direction, ng) > 0) == ((x.event == Event::reflect) == (side == Side::front)));
            }
        }
        CHECK(r / n == doctest::Approx(a.reflect).epsilon(1e-3));
        CHECK(t / n == doctest::Approx(a.transmit).epsilon(1e-3));
    }
}

TEST_CASE("radiance aBSDF: the through peak of an unscattered ray goes straight on, unscattered") {
    TempDir dir;
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "grate.xml");
    const Scene s = read_radiance_string("void aBSDF a\n5 grate.xml 0 1 0 .\n0\n0\n" + square("a") +
                                             "void BSDF b\n6 0 grate.xml 0 1 0 .\n0\n0\n" + square("b"),
                                         "s.rad", {}, dir.path);
    const Material& a = material_of(s, "a");
    const Material& b = material_of(s, "b");
    const Vec3 d{0, 0, -1}, ng{0, 0, 1};
    Material::Choice sa, sb, sc;
    const Material::Choice& ca = a.choice(d, ng, Side::front, sa, true);
    CHECK(ca.thru > 0.3);  // the grate's normal-incidence peak (T 0.78)
    CHECK(ca.cone > 0);
    CHECK(a.choice(d, ng, Side::front, sc, false).cone == 0);  // scattered rays: no through part
    CHECK(b.choice(d, ng, Side::front, sb, true).cone == 0);   // BSDF: none either
    // Transmission draws: some go straight through (specular, the arriving
    // direction), the same lobe probability as the BSDF's.
    int straight = 0, transmitted = 0;
    const int n = 4000;
    for (int k = 0; k < n; ++k) {
        const double u1 = (k + 0.5) / n, u2 = std::fmod(k * 0.618034, 1.0), u3 = std::fmod(k * 0.754878, 1.0);
        const ScatterSample x = a.sample(ca, d, ng, Side::front, u1, u2, u3);
        const ScatterSample y = b.sample(sb, d, ng, Side::front, u1, u2, u3);
        CHECK(x.event == y.event);
        if (x.event != Event::transmit) continue;
        ++transmitted;
        if (x.specular) {
            ++straight;
            CHECK(x.direction == d);
        }
    }
    CHECK(straight > transmitted / 2);  // the peak holds most of the grate's normal T
    CHECK(straight < transmitted);
}

TEST_CASE("radiance BSDF: the Radiance writer writes the material back as read") {
    TempDir dir;
    fs::copy_file(bsdf_data("pyradiance_metalGrate_klems.xml"), dir.path / "grate.xml");
    const Scene s = read_radiance_string("void aBSDF m\n5 grate.xml 0 1 0 .\n0\n3 0.1 0.2 0.3\n" + square("m"), "s.rad", {},
                                         dir.path);
    std::ostringstream out;
    write_radiance(out, s, {});
    // The file where it was found, so that the scene reads from anywhere.
    CHECK(out.str().find("void aBSDF m\n5 " + fs::absolute(dir.path / "grate.xml").string() +
                         " 0 1 0 .\n0\n9 0.1 0.2 0.3 0 0 0 0 0 0\n") != std::string::npos);
    const Scene again = read_radiance_string(out.str(), "again.rad", {}, dir.path);
    CHECK(material_of(again, "m").layer()->params().aperture);
    CHECK(material_of(again, "m").layer()->params().front_r.b == doctest::Approx(0.3));
}
