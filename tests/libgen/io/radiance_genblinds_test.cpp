// The built-in genblinds (issue 21): Radiance's output, and `!genblinds ... |
// xform ...` in a scene without Radiance installed.
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <libgen/io/radiance_genblinds.h>
#include <libgen/io/radiance_reader.h>
#include <libreduce/core/error.h>

using namespace bsdf;

namespace {

std::vector<std::string> words(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> w;
    for (std::string t; in >> t;) w.push_back(t);
    return w;
}

// The output after its first line (the command comment, which names the program).
std::string body(const std::string& text) { return text.substr(text.find('\n') + 1); }

}  // namespace

TEST_CASE("radiance_genblinds: byte for byte Radiance's genblinds output, flat and curved") {
    // Radiance's genblinds m b 0.05 2 1.5 3 30 -r 0.1 (2fcca99), its comment line removed.
    std::ifstream f(std::string(FASTBSDF_TEST_DATA) + "/geometry/radiance_genblinds_curved.txt");
    REQUIRE(f);
    std::stringstream ref;
    ref << f.rdbuf();
    const std::string curved = radiance_genblinds(words("m b 0.05 2 1.5 3 30 -r 0.1"));
    CHECK(curved.rfind("# genblinds m b 0.05 2 1.5 3 30 -r 0.1\n", 0) == 0);
    CHECK(body(curved) == ref.str());
    // Flat: slat 2 of 2, 0.1 deep at 30 degrees, 1 wide, at z = 0.75 of 1.
    const std::string flat = body(radiance_genblinds(words("mat s 0.1 1 1 2 30")));
    char expect[512];
    std::snprintf(expect, sizeof expect,
                  "\nmat polygon s.2.0\n0\n0\n12\n\t%18.12g\t%18.12g\t%18.12g\n\t%18.12g\t%18.12g\t%18.12g\n"
                  "\t%18.12g\t%18.12g\t%18.12g\n\t%18.12g\t%18.12g\t%18.12g\n",
                  0.0, 0.0, 0.75, 0.0, 1.0, 0.75, 0.1 * std::cos(M_PI / 6), 1.0, 0.75 + 0.1 * std::sin(M_PI / 6),
                  0.1 * std::cos(M_PI / 6), 0.0, 0.75 + 0.1 * std::sin(M_PI / 6));
    CHECK(flat.substr(flat.find("\nmat polygon s.2.0")) == expect);
}

TEST_CASE("radiance_genblinds: wrong arguments give genblinds' usage") {
    CHECK_THROWS_WITH_AS(radiance_genblinds(words("m b 0.05 2 1.5 3")),
                         doctest::Contains("Usage: genblinds mat name depth width height nslats angle"), UsageError);
    CHECK_THROWS_WITH_AS(radiance_genblinds(words("m b 0.05 2 1.5 3 30 -x 0.1")), doctest::Contains("Usage"),
                         UsageError);
    CHECK_THROWS_WITH_AS(radiance_genblinds(words("m b 0.3 2 1.5 3 30 -r 0.1")), doctest::Contains("half the depth"),
                         UsageError);
    CHECK_THROWS_AS(radiance_genblinds(words("m b abc 2 1.5 3 30")), UsageError);
}

TEST_CASE("Radiance reader: !genblinds | xform runs built in when Radiance is not installed") {
    // An empty PATH: neither genblinds nor xform can be found.
    const char* old = std::getenv("PATH");
    const std::string saved = old ? old : "";
    setenv("PATH", "/nonexistent", 1);
    std::vector<std::string> warnings;
    ReadOptions ro;
    ro.warn = [&](const std::string& m) { warnings.push_back(m); };
    Scene s;
    try {
        s = read_radiance_string("void plastic mat 0 0 5 .5 .5 .5 0 0\n"
                                 "!genblinds mat blinds 0.025 1 1 4 45 | xform -rx 90 -t 0 0 -0.01\n",
                                 "blinds.rad", ro);
    } catch (...) {
        setenv("PATH", saved.c_str(), 1);
        throw;
    }
    setenv("PATH", saved.c_str(), 1);
    CHECK(s.faces.size() == 4);
    REQUIRE(!warnings.empty());
    CHECK(warnings.front().find("genblinds") != std::string::npos);
    // xform -rx 90 maps (x, y, z) to (x, -z, y), then -t 0 0 -0.01: the slats'
    // width (0..1 along y) now runs along z from -0.01 to 0.99, and slat 1's
    // height offset 1/8 is at y = -0.125.
    const Bounds b = s.bounds();
    CHECK(b.lo.z == doctest::Approx(-0.01));
    CHECK(b.hi.z == doctest::Approx(0.99));
    CHECK(b.hi.y == doctest::Approx(-0.125));
}
