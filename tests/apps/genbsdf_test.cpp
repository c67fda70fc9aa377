// End-to-end runs of build/bin/genbsdf as a user's genBSDF script would call it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/reciprocity.h>
#include <libreduce/xml/xml_reader.h>

#include "genbsdf_helpers.h"
#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;
using namespace genbsdf_test;

TEST_CASE("genbsdf: -n 1 and -n 2 give byte-identical XML; --seed changes it") {
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    for (const std::string mode : {"-c 300", "-t4 3 -c 300 +C", "-t3 4 -c 300", "-c 100 --target-error 6",
                                   "-t4 3 -c 100 --target-error 8 --reduce noise +C"}) {
        const std::string a = (dir / "a.xml").string(), b = (dir / "b.xml").string();
        const auto ra = run_tool("genbsdf", "--quiet -n 1 -o '" + a + "' " + mode + " +f +b '" + model + "'");
        const auto rb = run_tool("genbsdf", "--quiet -n 2 -o '" + b + "' " + mode + " +f +b '" + model + "'");
        REQUIRE_MESSAGE(ra.status == 0, ra.err);
        REQUIRE_MESSAGE(rb.status == 0, rb.err);
        // The whole file, the comment with the command line included (it leaves
        // out -n and -o).
        const std::string xa = testing::read_file(a), xb = testing::read_file(b);
        CHECK_MESSAGE(xa == xb, mode);
        CHECK(xa.find("-n 1") == std::string::npos);
        INFO(mode);
        check_readback(a, 0.03);
        if (mode == "-c 300") {
            const auto rc = run_tool("genbsdf", "--quiet --seed 7 -n 2 -o '" + b + "' " + mode + " +f +b '" + model + "'");
            REQUIRE(rc.status == 0);
            const std::string xc = testing::read_file(b);
            CHECK(xc.substr(xc.find("-->")) != xa.substr(xa.find("-->")));
        }
    }
}

TEST_CASE("genbsdf: components and blocks as genBSDF writes them") {
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    auto blocks = [&](const std::string& opts) {
        const std::string out = (dir / "x.xml").string();
        const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' " + opts + " '" + model + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const BsdfDocument d = read_bsdf_document(out);
        std::string s;
        for (const DataBlock& b : d.blocks)
            s += std::string(direction_name(b.direction)) + "/" + std::string(spectrum_keyword(b.spectrum)) + ";";
        return s;
    };
    CHECK(blocks("-c 100") == "Transmission Back/Visible;Reflection Back/Visible;");
    CHECK(blocks("-c 100 +f -b") == "Transmission Front/Visible;Reflection Front/Visible;");
    CHECK(blocks("-c 100 +f +C") ==
          "Transmission Back/Visible;Transmission Back/CIE-X;Transmission Back/CIE-Z;"
          "Reflection Back/Visible;Reflection Back/CIE-X;Reflection Back/CIE-Z;"
          "Transmission Front/Visible;Transmission Front/CIE-X;Transmission Front/CIE-Z;"
          "Reflection Front/Visible;Reflection Front/CIE-X;Reflection Front/CIE-Z;");
    // TT4 with both runs: no forward transmission (reciprocity), §10.1.
    CHECK(blocks("-t4 3 -c 100 +f") == "Transmission Back/Visible;Reflection Back/Visible;Reflection Front/Visible;");
    CHECK(blocks("-t4 3 -c 100 +f -b") == "Transmission Front/Visible;Reflection Front/Visible;");
    CHECK(blocks("-t3 4 -c 100 +f") ==
          "Transmission Back/Visible;Reflection Back/Visible;Transmission Front/Visible;Reflection Front/Visible;");
}

TEST_CASE("genbsdf: the Lambertian plate through the app: 0.5/pi, read back as Lambertian") {
    testing::TempDir dir;
    testing::write_file(dir / "plate.mgf", plate_mgf());
    const std::string out = (dir / "plate.xml").string();
    const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' -t4 2 -c 20000 -dim -0.5 0.5 -0.5 0.5 -0.01 0 '" +
                                           (dir / "plate.mgf").string() + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const Bsdf bsdf = Bsdf::load(out);
    // genbsdf.md §16: the reflection is extracted as a front Lambertian reflectance
    // on load: the tree's minimum, 0.5/pi less a few sigma of noise (1250 photons
    // per cell: 3%).
    CHECK(std::fabs(bsdf.lambertian_reflectance(+1) - 0.5) < 0.03);  // 0.4943
    CHECK(std::fabs(bsdf.direct_hemi(Vec3{0, 0, 1}) - 0.5) < 0.01);  // 0.5011
}

TEST_CASE("genbsdf: bad input gives a clear error, a non-zero exit and no output file") {
    testing::TempDir dir;
    testing::write_file(dir / "empty.rad", "# nothing here\n");
    testing::write_file(dir / "inside.mgf", plate_mgf(0.2));
    testing::write_file(dir / "plate.mgf", plate_mgf());
    const std::string out = (dir / "out.xml").string();
    const std::string plate = "'" + (dir / "plate.mgf").string() + "'";
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {"'" + (dir / "empty.rad").string() + "'", "no geometry"},
        {"", "no geometry"},
        {"'" + (dir / "inside.mgf").string() + "'", "Device entirely inside room"},
        {"-b " + plate, "Must have at least one of +forward or +backward"},
        {"-t4 11 " + plate, "memory"},
        {"-zap " + plate, "unknown option -zap"},
        {"'" + (dir / "missing.rad").string() + "'", "missing.rad"},
        {"-t 100 " + plate, "percentile"},
        {"+geom furlong " + plate, "unknown unit"},
        {"--target-error 0 " + plate, "bad target error '0': it must be above 0"},
        {"--target-error -2 " + plate, "bad target error '-2': it must be above 0"},
        {"--target-error nan " + plate, "bad target error 'nan': not a number"},
        {"--target-error 1.5x " + plate, "bad target error '1.5x': not a number"},
        {"--max-photons 1000 " + plate, "--max-photons caps a --target-error run"},
        {"--target-error 2 --max-photons 0 " + plate, "bad photon count '0'"},
        {"--target-error 2 --checkpoint '" + (dir / "ck").string() + "' " + plate, "--checkpoint cannot be combined"},
        {"--reduce fast -t4 2 " + plate, "--reduce takes percentile or noise, not 'fast'"},
        {"--reduce noise -t -1 -t4 2 " + plate, "contradict"},
    };
    for (const Case& c : cases) {
        const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' " + c.args);
        CHECK_MESSAGE(r.status != 0, c.args);
        CHECK_MESSAGE(r.err.find("genbsdf: error:") != std::string::npos, c.args << ": " << r.err);
        CHECK_MESSAGE(r.err.find(c.message) != std::string::npos, c.args << ": " << r.err);
        CHECK_MESSAGE(!std::filesystem::exists(out), c.args);
        CHECK(r.out.empty());
    }
    // -r: supported options are taken, rcontrib-only ones ignored with a warning.
    const auto r = run_tool("genbsdf", "-o '" + out + "' -c 50 -r '-ab 3 -lw 1e-4 -ad 1000 -as 50' " + plate);
    CHECK(r.status == 0);
    CHECK(r.err.find("'-ad 1000' is rcontrib-only and ignored") != std::string::npos);
    CHECK(r.err.find("'-as 50' is rcontrib-only and ignored") != std::string::npos);
    CHECK(r.err.find("hemispherical T") != std::string::npos);  // the summary
    CHECK(std::filesystem::exists(out));
}

TEST_CASE("genbsdf: +a trees are reciprocal as checkBSDF measures it; -a trees are not") {
    // A symmetric model: a glossy plate (Radiance plastic, Ward roughness 0.2)
    // filling the aperture, so the reflection is a smooth lobe on a diffuse floor.
    testing::TempDir dir;
    testing::write_file(dir / "gloss.rad",
                        "void plastic gloss\n0\n0\n5 0.4 0.4 0.4 0.2 0.2\n"
                        "gloss polygon plate\n0\n0\n12\n-0.5 -0.5 -0.001\n0.5 -0.5 -0.001\n0.5 0.5 -0.001\n"
                        "-0.5 0.5 -0.001\n");
    const std::string model = "'" + (dir / "gloss.rad").string() + "'";
    auto run = [&](const std::string& opts, const std::string& name) {
        const std::string out = (dir / name).string();
        const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' -t4 4 -c 2000 " + opts + " " + model);
        REQUIRE_MESSAGE(r.status == 0, r.err);
        return Bsdf::load(out);
    };
    const ReciprocityStats avg = reciprocity(run("+a", "a.xml"), ReciprocityCheck::InteriorReflection);
    const ReciprocityStats raw = reciprocity(run("-a", "b.xml"), ReciprocityCheck::InteriorReflection);
    REQUIRE(avg.checked);
    REQUIRE(raw.checked);
    MESSAGE("checkBSDF reciprocity error, +a: " << avg.mean << " (max " << avg.max << "), -a: " << raw.mean
                                                << " (max " << raw.max << ")");
    CHECK(avg.mean < 0.001);  // issue 10: an average below 0.1 %
    CHECK(avg.max < 0.001);
    CHECK(raw.mean > 0.01);  // noise without the averaging (measured 0.028)
}

TEST_CASE("genbsdf: Klems half and quarter bases, OBJ input by extension, XML on stdout") {
    testing::TempDir dir;
    testing::write_file(dir / "plate.obj",
                        "v -0.5 -0.5 -0.001\nv 0.5 -0.5 -0.001\nv 0.5 0.5 -0.001\nv -0.5 0.5 -0.001\nf 1 2 3 4\n");
    const std::string obj = "'" + (dir / "plate.obj").string() + "'";
    for (const auto& [opt, patches] : {std::pair<std::string, int>{"--klems half", 73}, {"--klems quarter", 41}}) {
        const auto r = run_tool("genbsdf", "--quiet -c 200 " + opt + " " + obj);
        REQUIRE_MESSAGE(r.status == 0, r.err);
        CHECK(r.out.find("<WindowElement") != std::string::npos);
        const BsdfDocument d = parse_bsdf_document(r.out, "stdout");
        REQUIRE(!d.blocks.empty());
        CHECK(d.blocks[0].matrix().incident.size() == patches);
        // The OBJ default material is opaque: nothing is transmitted, the plate
        // reflects something (or nothing if black), never more than it receives.
        const KlemsTotals t = klems_totals(d, BlockDirection::TransmissionBack);
        CHECK(t.hemi < 0.01);
        // Its reflectance is 0.5 (mgf-subset.md's default grey), every photon
        // reflected with that weight.
        const KlemsTotals rr = klems_totals(d, BlockDirection::ReflectionBack);
        MESSAGE(opt << ": R normal " << rr.normal << " hemispherical " << rr.hemi);
        CHECK(rr.hemi == doctest::Approx(0.5).epsilon(1e-3).scale(0));
    }
}

TEST_CASE("genbsdf: --periodic y, one slat of a blind against the whole blind") {
    // One flat Lambertian slat (rd 0.5, depth 12 mm) in a 10 mm period, against 60 of them.
    testing::TempDir dir;
    auto slats = [](int n) {
        std::string s = "m slat =\n\tc\n\trd 0.5\n\tsides 2\n";
        for (int i = 0; i < n; ++i) {
            const double y = 0.005 + 0.01 * i;
            char buf[400];
            std::snprintf(buf, sizeof buf,
                          "v a%d =\n\tp 0 %g -0.012\nv b%d =\n\tp 0.1 %g -0.012\nv c%d =\n\tp 0.1 %g 0\nv d%d =\n\tp 0 %g 0\n"
                          "f a%d b%d c%d d%d\n",
                          i, y, i, y, i, y, i, y, i, i, i, i);
            s += buf;
        }
        return s;
    };
    testing::write_file(dir / "one.mgf", slats(1));
    testing::write_file(dir / "many.mgf", slats(60));
    const std::string one = (dir / "one.xml").string(), many = (dir / "many.xml").string();
    auto r = run_tool("genbsdf", "--quiet -o '" + one + "' -c 4000 --periodic y -dim 0 0.1 0 0.01 -0.012 0 '" +
                                     (dir / "one.mgf").string() + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    r = run_tool("genbsdf", "--quiet -o '" + many + "' -c 4000 -dim 0 0.1 0 0.6 -0.012 0 '" +
                                (dir / "many.mgf").string() + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const BsdfDocument a = read_bsdf_document(one), b = read_bsdf_document(many);
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack}) {
        const KlemsTotals x = klems_totals(a, d), y = klems_totals(b, d);
        MESSAGE(direction_name(d) << ": periodic normal " << x.normal << " hemi " << x.hemi << "; 60 slats normal "
                                  << y.normal << " hemi " << y.hemi);
        // Normal incidence is one Klems patch: the metal grate's T there is 0.7894
        // +- 0.0008 over 6 seeds of ours against Radiance's single file's 0.7807
        // (its own noise unknown), so the bound for it is 0.012.
        CHECK(std::fabs(x.normal - y.normal) < 0.012);
        CHECK(std::fabs(x.hemi - y.hemi) < 0.01);
    }
}

TEST_CASE("genbsdf: --help gives every option a line with its default, genBSDF's first") {
    const auto h = run_tool("genbsdf", "--help");
    CHECK(h.status == 0);
    CHECK(h.err.empty());
    const std::string& t = h.out;
    std::size_t last = 0;
    for (const char* opt : {"  -c N", "  -n N", "  -t3 G", "  -t P", "  {+|-}forward", "  {+|-}backward", "  {+|-}C",
                            "  {+|-}a", "  {+|-}mgf", "  {+|-}geom UNIT", "  -dim ", "  -r ", "  -s ", "  -W",
                            "Additions:", "  -o, --output", "  --band", "  --conductivity", "  --checkpoint",
                            "  --periodic", "  --split", "  --seed", "  --klems", "  --quiet", "  --help"}) {
        const std::size_t at = t.find(std::string("\n") + opt);
        CHECK_MESSAGE(at != std::string::npos, opt);
        CHECK_MESSAGE(at > last, opt);  // in this order: genBSDF's options, then ours
        last = at;
        const std::string line = t.substr(at + 1, t.find('\n', at + 1) - at - 1);
        // Each option's entry (its line, or the next for a long one) states its default.
        const std::string entry = t.substr(at + 1, t.find("\n  -", at + 2) - at - 1);
        if (std::string(opt) != "Additions:" && std::string(opt) != "  --help")
            CHECK_MESSAGE(entry.find("default") != std::string::npos, line);
    }
}
