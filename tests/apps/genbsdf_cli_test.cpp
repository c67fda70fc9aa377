// genBSDF's command lines as Radiance users write them (issue 21): -r @FILE,
// options after the inputs, the -dim box, and frads' !genblinds | xform scene.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include <libreduce/bsdf/bsdf.h>

#include "run_tool.h"

using testing::run_tool;

namespace {

std::string model(const std::string& name) { return std::string(FASTBSDF_MODELS) + "/" + name; }

// The first line of a tool's standard error.
std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

TEST_CASE("genbsdf -r @FILE reads rcontrib options from the file, nested files too") {
    testing::TempDir dir;
    testing::write_file(dir / "inner.opt", "-st 0.05 # a comment\n");
    testing::write_file(dir / "rtc.opt", "-ab 2 -ad 700\n-lw 3e-6 @" + (dir / "inner.opt").string() + "\n");
    const std::string out = (dir / "a.xml").string(), out2 = (dir / "b.xml").string();
    const std::string m = model("venetian_blind.mgf");
    const auto a = run_tool("genbsdf", "-c 50 -n 2 -r @'" + (dir / "rtc.opt").string() + "' -o '" + out + "' '" + m + "'");
    REQUIRE_MESSAGE(a.status == 0, a.err);
    CHECK(a.err.find("'-ad 700' is rcontrib-only and ignored") != std::string::npos);
    // The same options given inline give the same bytes but for the command comment.
    const auto b = run_tool("genbsdf", "-c 50 -n 2 -r '-ab 2 -ad 700 -lw 3e-6 -st 0.05' -o '" + out2 + "' '" + m + "'");
    REQUIRE_MESSAGE(b.status == 0, b.err);
    auto data = [](const std::string& p) {
        const std::string t = testing::read_file(p);
        return t.substr(t.find("<WindowElement"));
    };
    CHECK(data(out) == data(out2));
    // -ab 2 against the default -ab 5 changes the data.
    const auto c = run_tool("genbsdf", "-c 50 -n 2 -o '" + out2 + "' '" + m + "'");
    REQUIRE(c.status == 0);
    CHECK(data(out) != data(out2));
}

TEST_CASE("genbsdf -r @FILE: a missing file or an unknown option is a one-line error, nothing written") {
    testing::TempDir dir;
    testing::write_file(dir / "bad.opt", "-ab 3 -foo 2\n");
    const std::string out = (dir / "o.xml").string(), m = model("venetian_blind.mgf");
    const auto a = run_tool("genbsdf", "-c 10 -r @'" + (dir / "missing.opt").string() + "' -o '" + out + "' '" + m + "'");
    CHECK(a.status != 0);
    CHECK(first_line(a.err).find("cannot open") != std::string::npos);
    CHECK(first_line(a.err).find("missing.opt") != std::string::npos);
    const auto b = run_tool("genbsdf", "-c 10 -r @'" + (dir / "bad.opt").string() + "' -o '" + out + "' '" + m + "'");
    CHECK(b.status != 0);
    CHECK(first_line(b.err).find("'-foo' is not an rcontrib option") != std::string::npos);
    const auto c = run_tool("genbsdf", "-c 10 -r '-ab 2 -xyz 1' -o '" + out + "' '" + m + "'");
    CHECK(c.status != 0);
    CHECK(first_line(c.err).find("'-xyz' is not an rcontrib option") != std::string::npos);
    CHECK(!std::filesystem::exists(out));
}

TEST_CASE("genbsdf: an option after the inputs, and a reversed or empty -dim box, are named as such") {
    testing::TempDir dir;
    const std::string out = (dir / "o.xml").string(), m = model("venetian_blind.mgf");
    const auto a = run_tool("genbsdf", "-c 10 '" + m + "' -o '" + out + "'");
    CHECK(a.status != 0);
    CHECK(first_line(a.err).find("option -o comes after the input") != std::string::npos);
    CHECK(first_line(a.err).find("options must come before the inputs, as in genBSDF") != std::string::npos);
    const auto b = run_tool("genbsdf", "-c 10 -o '" + out + "' -dim 1 -1 -1 1 -1 0 '" + m + "'");
    CHECK(b.status != 0);
    CHECK(first_line(b.err).find("-dim: the box is reversed in x (xmin 1, xmax -1)") != std::string::npos);
    const auto c = run_tool("genbsdf", "-c 10 -o '" + out + "' -dim -1 1 0.5 0.5 -1 0 '" + m + "'");
    CHECK(c.status != 0);
    CHECK(first_line(c.err).find("-dim: the box is empty in y") != std::string::npos);
    // genBSDF's -recover: refused, pointing to --checkpoint.
    const auto d = run_tool("genbsdf", "-c 10 -recover '" + (dir / "rec").string() + "' -o '" + out + "' '" + m + "'");
    CHECK(d.status != 0);
    CHECK(first_line(d.err).find("--checkpoint") != std::string::npos);
    CHECK(!std::filesystem::exists(out));
}

TEST_CASE("genbsdf: frads' blinds scene, !genblinds | xform, runs without Radiance installed") {
    testing::TempDir dir;
    testing::write_file(dir / "blinds.rad", "void plastic mat\n0\n0\n5 .5 .5 .5 0 0\n"
                                            "!genblinds mat blinds 0.025 1 1 40 45 | xform -rx 90 -t 0 0 -0.01\n");
    testing::write_file(dir / "opts", "-ab 5 -ad 700 -lw 3e-6\n");
    const std::string out = (dir / "o.xml").string();
    const auto r = run_tool("genbsdf", "-n 2 -f +b -r @'" + (dir / "opts").string() + "' -c 100 -geom meter -o '" +
                                           out + "' '" + (dir / "blinds.rad").string() + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const bsdf::Bsdf b = bsdf::Bsdf::load(out);
    // 40 slats over 1 m at 45 degrees, 25 mm deep: the projected slat height is
    // 17.7 mm of a 25 mm pitch, so about 29 % of normal light passes unhindered.
    const double t = b.direct_hemi(bsdf::Vec3{0, 0, 1}, bsdf::kSampleT | bsdf::kSampleS | bsdf::kSampleD);
    MESSAGE("frads blinds normal T " << t);
    CHECK(t > 0.29);
    CHECK(t < 0.8);
}
