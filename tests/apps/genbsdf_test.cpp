// End-to-end runs of build/bin/genbsdf as a user's genBSDF script would call it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <sstream>
#include <filesystem>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/reciprocity.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;

namespace {

// Files from ../shared/data, copied into tests/data (xml/ is tests/data/bsdf/)
// so the suite runs without the shared folder.
std::string shared(const std::string& name) {
    const std::string local = name.rfind("xml/", 0) == 0 ? "bsdf/" + name.substr(4) : name;
    return std::string(FASTBSDF_TEST_DATA) + "/" + local;
}

// A Lambertian plate (rd 0.5, both sides) filling [-0.5,0.5]^2 at depth z.
std::string plate_mgf(double z = -0.001) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "m white =\n\tc\n\trd 0.5\n\tsides 2\n"
                  "v a =\n\tp -0.5 -0.5 %g\nv b =\n\tp 0.5 -0.5 %g\nv c =\n\tp 0.5 0.5 %g\nv d =\n\tp -0.5 0.5 %g\n"
                  "f a b c d\n",
                  z, z, z, z);
    return buf;
}

// Klems normal-incidence (patch 0) and hemispherical values of a block (klems.md §4).
struct KlemsTotals {
    double normal = 0, hemi = 0;
};
KlemsTotals klems_totals(const BsdfDocument& doc, BlockDirection d) {
    const DataBlock* b = doc.find(d, Spectrum::Visible);
    REQUIRE(b != nullptr);
    REQUIRE(b->is_matrix());
    const KlemsMatrix& m = b->matrix();
    KlemsTotals t;
    for (int o = 0; o < m.exiting.size(); ++o) {
        t.normal += m.exiting.lambda(o) * m.at(o, 0);
        for (int i = 0; i < m.incident.size(); ++i) t.hemi += m.incident.lambda(i) * m.exiting.lambda(o) * m.at(o, i);
    }
    t.hemi /= kPi;
    return t;
}

void compare_with_radiance(const std::string& ours, const std::string& reference, bool both) {
    const BsdfDocument a = read_bsdf_document(ours), r = read_bsdf_document(reference);
    std::vector<BlockDirection> dirs{BlockDirection::TransmissionBack, BlockDirection::ReflectionBack};
    if (both) {
        dirs.push_back(BlockDirection::TransmissionFront);
        dirs.push_back(BlockDirection::ReflectionFront);
    }
    for (BlockDirection d : dirs) {
        const KlemsTotals x = klems_totals(a, d), y = klems_totals(r, d);
        MESSAGE(reference << " " << direction_name(d) << ": normal " << x.normal << " vs Radiance " << y.normal
                          << ", hemispherical " << x.hemi << " vs " << y.hemi);
        // Normal incidence is one Klems patch: the metal grate's T there is 0.7894
        // +- 0.0008 over 6 seeds of ours against Radiance's single file's 0.7807
        // (its own noise unknown), so the bound for it is 0.012.
        CHECK(std::fabs(x.normal - y.normal) < 0.012);
        CHECK(std::fabs(x.hemi - y.hemi) < 0.01);
    }
}

// Reads the file back through the BSDF library and checks what checkBSDF checks:
// it loads, T + R <= 1 (passive device, up to noise) at a set of incidences. For
// reduced trees the bound is looser: rttree_reduce's merging averages over
// neighbouring incident cells as well, so a coarse tree's T + R for one incidence
// can exceed the traced cell's (the hemispherical averages cannot).
void check_readback(const std::string& path, double tolerance = 0.02) {
    const Bsdf bsdf = Bsdf::load(path);
    if (bsdf.is_tree()) tolerance = std::max(tolerance, 0.2);
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack,
                             BlockDirection::TransmissionFront, BlockDirection::ReflectionFront})
        if (bsdf.has_block(d)) CHECK(bsdf.hemi_hemi(d) <= 1.0 + 0.02);
    for (int side : {+1, -1})
        for (double theta : {0.0, 20.0, 45.0, 70.0})
            for (double phi : {0.0, 90.0, 200.0}) {
                const Vec3 in = direction_from_angles(theta * kPi / 180, phi * kPi / 180, side);
                const double total = bsdf.direct_hemi(in);
                CHECK(total >= 0.0);
                CHECK(total <= 1.0 + tolerance);
            }
    if (std::filesystem::exists(testing::bin("checkbsdf"))) {
        const auto r = run_tool("checkbsdf", "'" + path + "'");
        CHECK(r.status == 0);
    }
}

}  // namespace

TEST_CASE("genbsdf: Klems against Radiance's frads blinds (normal and hemispherical T, R within 0.01)") {
    testing::TempDir dir;
    const std::string out = (dir / "blinds30.xml").string();
    // -dim and the unit of the reference's header; more samples than the
    // reference's -c 500 so that our own noise at normal incidence is small.
    const auto r = run_tool("genbsdf", "--quiet -o '" + out +
                                           "' -c 8000 +geom meter -dim -1.355 1.355 -0.855 0.855 "
                                           "-0.03165063509461097 0 '" +
                                           shared("geometry/frads_blinds30_embedded.mgf") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    compare_with_radiance(out, shared("xml/frads_blinds30_klems.xml"), false);
    check_readback(out);
}

TEST_CASE("genbsdf: Klems against Radiance's metal grate, both directions") {
    testing::TempDir dir;
    const std::string out = (dir / "grate.xml").string();
    const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' +f +b -geom meter -c 10000 '" +
                                           shared("geometry/pyradiance_metalGrateSection.rad") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    compare_with_radiance(out, shared("xml/pyradiance_metalGrate_klems.xml"), true);
    check_readback(out);
    // -geom: no geometry embedded; t/w/h from the bounding box.
    const std::string xml = testing::read_file(out);
    CHECK(xml.find("<Geometry></Geometry>") != std::string::npos);
    CHECK(xml.find("<Thickness unit=\"meter\">0.0381</Thickness>") != std::string::npos);
    CHECK(xml.find("<!-- Created by: genBSDF +f +b -geom meter -c 10000 ") != std::string::npos);  // no --quiet
}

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

TEST_CASE("genbsdf: --target-error meets the target, reports it in the summary, the XML and --error-report") {
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    const std::string out = (dir / "t.xml").string(), report = (dir / "t.json").string();
    auto r = run_tool("genbsdf", "-o '" + out + "' --error-report '" + report + "' -c 100 --target-error 5 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK_MESSAGE(r.err.find("genbsdf: target error 5% met in ") != std::string::npos, r.err);
    CHECK(r.err.find("genbsdf: estimated error, Transmission Back  F_rms 0.0") != std::string::npos);
    const std::string xml = testing::read_file(out), json = testing::read_file(report);
    CHECK(xml.find("Estimated errors, ") != std::string::npos);
    CHECK(xml.find("target 5% met after ") != std::string::npos);
    CHECK(json.find("\"target_error\": 0.05, \"target_met\": true") != std::string::npos);
    CHECK(json.find("{\"name\": \"Reflection Back\", \"F_rms\": 0.0") != std::string::npos);
    CHECK(json.find("{\"cell\": 144, \"photons\": ") != std::string::npos);
    // The estimate in the report is at most the target.
    const std::string key = "\"Reflection Back\", \"F_rms\": ";
    const std::size_t at = json.find(key);
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(json.substr(at + key.size())) <= 0.05);

    // A cap that cannot reach the target: the file is written, and the message
    // says what was reached, block by block.
    const std::string capped = (dir / "c.xml").string();
    r = run_tool("genbsdf", "-o '" + capped + "' -c 100 --target-error 0.5 --max-photons 100000 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(std::filesystem::exists(capped));
    CHECK_MESSAGE(r.err.find("genbsdf: warning: --max-photons 100000 stopped the run before the target error 0.5%: "
                             "Transmission Back ") != std::string::npos, r.err);
    CHECK(r.err.find("(not met)") != std::string::npos);
    CHECK(r.err.find("target error 0.5% NOT met: --max-photons stopped the run") != std::string::npos);
    CHECK(testing::read_file(capped).find("target 0.5% not met") != std::string::npos);
}

TEST_CASE("genbsdf: a tree with --target-error is reduced by its noise and written compactly, unless -t says") {
    // No --reduce and no -t: the noise rule, its tree text without indentation,
    // and the tree error in the report. --reduce percentile or -t: Radiance's rule
    // and layout (indented).
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    const std::string a = (dir / "a.xml").string(), b = (dir / "b.xml").string(), c = (dir / "c.xml").string();
    const std::string report = (dir / "a.json").string();
    auto r = run_tool("genbsdf", "-o '" + a + "' --error-report '" + report + "' -t4 3 -c 64 --target-error 20 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const std::string xa = testing::read_file(a);
    const std::size_t data = xa.find("<ScatteringData>");
    REQUIRE(data != std::string::npos);
    CHECK(xa.find("\n    {", data) == std::string::npos);
    CHECK(xa.find("\n{\n{", data) != std::string::npos);
    CHECK(r.err.find(", tree error 0.") != std::string::npos);
    CHECK(r.err.find(", tree F_rms 0.") != std::string::npos);
    CHECK(testing::read_file(report).find("\"tree_error\": ") != std::string::npos);
    CHECK(testing::read_file(report).find("\"tree_F_rms\": ") != std::string::npos);
    for (const auto& [path, opt] : {std::pair{b, std::string("--reduce percentile")}, std::pair{c, std::string("-t 90")}}) {
        CAPTURE(opt);
        r = run_tool("genbsdf", "-o '" + path + "' -t4 3 -c 64 --target-error 20 " + opt + " '" + model + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const std::string x = testing::read_file(path);
        CHECK(x.find("\n    {", x.find("<ScatteringData>")) != std::string::npos);
    }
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

namespace {

// genbsdf started without a shell (so that the pid is genbsdf's own).
pid_t spawn_genbsdf(const std::vector<std::string>& args, const std::string& err_file) {
    const std::string exe = testing::bin("genbsdf");
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) ::dup2(fd, 2);
        ::execv(exe.c_str(), argv.data());
        _exit(127);
    }
    return pid;
}

int saved_cells(const std::filesystem::path& dir) {
    int n = 0;
    std::error_code ec;
    for (const char* run : {"backward", "forward"})
        for (std::filesystem::directory_iterator it(dir / run, ec), end; !ec && it != end; it.increment(ec))
            n += it->path().filename().string()[0] != '.';
    return n;
}

std::string quoted_args(const std::vector<std::string>& args) {
    std::string s;
    for (const std::string& a : args) s += " '" + a + "'";
    return s;
}

}  // namespace

TEST_CASE("genbsdf: a run killed with SIGKILL resumes from --checkpoint to the uninterrupted run's bytes") {
    testing::TempDir dir;
    const std::string model = std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf";
    struct Case {
        std::vector<std::string> mode;
        int cells;
        std::vector<int> kill_at;  // saved cells at which the run is killed
    };
    const Case cases[] = {
        // backward, into forward, near the end (at 400: since cells reuse their
        // tallies, the last 22 of 512 could be saved while a 490th was polled)
        {{"-t4", "4", "+f", "+b", "-c", "1000"}, 512, {30, 300, 400}},
        {{"+f", "+b", "-c", "1500"}, 290, {100}},                       // Klems
        {{"-t3", "7", "-c", "4000"}, 64, {20}},                         // -t3 (N/2 incident cells), one side
    };
    for (const Case& k : cases) {
        INFO(quoted_args(k.mode));
        std::vector<std::string> base{"--quiet", "-n", "2"};
        base.insert(base.end(), k.mode.begin(), k.mode.end());
        const std::string ref = (dir / "ref.xml").string();
        const auto r = run_tool("genbsdf", quoted_args(base) + " -o '" + ref + "' '" + model + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const std::string expected = testing::read_file(ref);

        for (int at : k.kill_at) {
            CAPTURE(at);
            const std::filesystem::path ck = dir / "ck";
            const std::string out = (dir / "out.xml").string();
            std::filesystem::remove(out);
            std::vector<std::string> args = base;
            for (const std::string& a : std::vector<std::string>{"--checkpoint", ck.string(), "-o", out, model})
                args.push_back(a);
            const pid_t pid = spawn_genbsdf(args, (dir / "killed.err").string());
            REQUIRE(pid > 0);
            bool killed = false;
            for (int spin = 0; spin < 600000; ++spin) {  // at most ~10 min, however slow the build
                if (saved_cells(ck) >= at) {
                    ::kill(pid, SIGKILL);
                    killed = true;
                    break;
                }
                int st = 0;
                if (::waitpid(pid, &st, WNOHANG) == pid) break;  // finished before the kill point
                ::usleep(1000);
            }
            int st = 0;
            ::waitpid(pid, &st, 0);
            REQUIRE(killed);
            REQUIRE(WIFSIGNALED(st));
            CHECK_FALSE(std::filesystem::exists(out));
            const int saved = saved_cells(ck);
            CHECK(saved >= at);
            CHECK(saved < k.cells);

            // The same command resumes: says so, traces the rest, removes DIR.
            std::vector<std::string> loud(args.begin() + 1, args.end());  // without --quiet
            const auto res = run_tool("genbsdf", quoted_args(loud));
            REQUIRE_MESSAGE(res.status == 0, res.err);
            CHECK_MESSAGE(res.err.find("resuming from checkpoint " + ck.string() + ": " + std::to_string(saved) +
                                       " of " + std::to_string(k.cells) + " incident cells done") != std::string::npos,
                          res.err);
            CHECK(testing::read_file(out) == expected);
            CHECK_FALSE(std::filesystem::exists(ck));
        }
    }
}

TEST_CASE("genbsdf: bad checkpoints are refused before tracing, each with its own message") {
    testing::TempDir dir;
    const std::string model = std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf";
    const std::string ck = (dir / "ck").string(), out = (dir / "out.xml").string();
    const std::string cmd = "--quiet -t4 2 +f +b -c 200 --checkpoint '" + ck + "'";
    // A run whose output cannot be written keeps its checkpoint (all cells). A
    // missing directory is refused before tracing (issue 26), so the output is
    // a descriptor open for reading only: it fails only when the XML is written.
    testing::write_file(dir / "readonly", "");
    const auto failed = run_tool("genbsdf", cmd + " -o /dev/fd/3 '" + model + "' 3< '" + (dir / "readonly").string() + "'");
    REQUIRE(failed.status != 0);
    CHECK(failed.err.find("/dev/fd/3: cannot write: Bad file descriptor") != std::string::npos);
    // A missing directory: refused before anything is traced or saved.
    const auto early = run_tool("genbsdf", cmd + " -o '" + (dir / "no/such/dir/x.xml").string() + "' '" + model + "'");
    CHECK(early.status != 0);
    CHECK(early.err.find("directory '" + (dir / "no/such/dir").string() + "' does not exist") != std::string::npos);
    REQUIRE(saved_cells(ck) == 32);
    const std::filesystem::path cell = std::filesystem::path(ck) / "forward" / "cell-000009";
    const std::string good = testing::read_file(cell);

    auto refused = [&](const std::string& args, const std::string& message) {
        const auto r = run_tool("genbsdf", args + " -o '" + out + "' '" + model + "'");
        CHECK(r.status == 1);
        CHECK_MESSAGE(r.err.find(message) != std::string::npos, r.err);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK_FALSE(std::filesystem::exists(out));
    };
    SUBCASE("another command") {
        refused("--quiet -t4 2 +f +b -c 300 --checkpoint '" + ck + "'",
                "checkpoint " + ck + ": made by another command ('-t4 2 +f +b -c 200 " + model +
                    "'; this run is '-t4 2 +f +b -c 300 " + model + "')");
    }
    SUBCASE("other geometry") {
        const std::string moved = (dir / "moved.mgf").string();
        testing::write_file(moved, "xf -t 0 0 -0.001\ni " + model + "\nxf\n");
        const auto r = run_tool("genbsdf", cmd + " -o '" + out + "' '" + moved + "'");
        CHECK(r.status == 1);  // another input name is another command already; the fingerprint decides too
    }
    SUBCASE("a truncated cell file") {
        testing::write_file(cell, good.substr(0, good.size() / 2));
        refused(cmd, "checkpoint " + cell.string() + ": truncated (" + std::to_string(good.size() / 2) + " of " +
                         std::to_string(good.size()) + " bytes)");
    }
    SUBCASE("a flipped byte") {
        std::string bad = good;
        bad[bad.size() / 3] ^= 1;
        testing::write_file(cell, bad);
        refused(cmd, "checkpoint " + cell.string() + ": damaged (checksum mismatch)");
    }
    SUBCASE("DIR is a file") {
        const std::string file = (dir / "file").string();
        testing::write_file(file, "x");
        refused("--quiet -t4 2 +f +b -c 200 --checkpoint '" + file + "'",
                "checkpoint " + file + ": exists and is not a directory");
    }
    SUBCASE("the intact checkpoint resumes whatever -o and -n say") {
        const auto r = run_tool("genbsdf", "-n 1 " + cmd + " -o '" + out + "' '" + model + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const auto fresh = run_tool("genbsdf", "--quiet -t4 2 +f +b -c 200 -o '" + (dir / "fresh.xml").string() +
                                                   "' '" + model + "'");
        REQUIRE(fresh.status == 0);
        CHECK(testing::read_file(out) == testing::read_file(dir / "fresh.xml"));
        CHECK_FALSE(std::filesystem::exists(ck));
    }
}

TEST_CASE("genbsdf: two runs writing the same -o at once leave one complete file, never a mix") {
    testing::TempDir dir;
    const std::string model = std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf";
    const std::string a = (dir / "a.xml").string(), b = (dir / "b.xml").string(), out = (dir / "out.xml").string();
    const std::string opts = " --quiet -n 1 -c 400 ";
    REQUIRE(run_tool("genbsdf", opts + "--seed 1 -o '" + a + "' '" + model + "'").status == 0);
    REQUIRE(run_tool("genbsdf", opts + "--seed 2 -o '" + b + "' '" + model + "'").status == 0);
    const std::string xa = testing::read_file(a), xb = testing::read_file(b);
    REQUIRE(xa != xb);
    const std::string exe = "'" + testing::bin("genbsdf") + "'";
    int got_a = 0, got_b = 0;
    for (int round = 0; round < 20; ++round) {
        CAPTURE(round);
        std::filesystem::remove(out);
        const std::string both = exe + opts + "--seed 1 -o '" + out + "' '" + model + "' & " + exe + opts +
                                 "--seed 2 -o '" + out + "' '" + model + "' & wait";
        REQUIRE(std::system(both.c_str()) == 0);
        const std::string x = testing::read_file(out);
        const bool is_a = x == xa, is_b = x == xb;
        CHECK((is_a || is_b));
        got_a += is_a;
        got_b += is_b;
        CHECK_NOTHROW(read_bsdf_document(out));
        int files = 0;
        for (const auto& e : std::filesystem::directory_iterator(dir.path)) files += bool(e.is_regular_file());
        CHECK(files == 3);  // a, b and out: no temporary file left behind
    }
    MESSAGE("last writer: seed 1 in " << got_a << " rounds, seed 2 in " << got_b);
}

namespace {

// The distinct element paths of an XML text in order of first appearance (a tag
// scanner: comments and the declaration skipped; enough for BSDF files).
std::vector<std::string> element_paths(const std::string& xml) {
    std::vector<std::string> stack, out;
    std::size_t i = 0;
    while ((i = xml.find('<', i)) != std::string::npos) {
        if (xml.compare(i, 4, "<!--") == 0) { i = xml.find("-->", i); continue; }
        if (xml.compare(i, 2, "<?") == 0 || xml.compare(i, 2, "<!") == 0) { i = xml.find('>', i); continue; }
        const std::size_t end = xml.find('>', i);
        if (end == std::string::npos) break;
        const bool close = xml[i + 1] == '/', self = xml[end - 1] == '/';
        std::size_t n0 = i + (close ? 2 : 1), n1 = n0;
        while (n1 < end && !std::isspace((unsigned char)xml[n1]) && xml[n1] != '/' && xml[n1] != '>') ++n1;
        const std::string name = xml.substr(n0, n1 - n0);
        if (close) {
            if (!stack.empty()) stack.pop_back();
        } else {
            stack.push_back(name);
            std::string p;
            for (const std::string& s : stack) p += (p.empty() ? "" : "/") + s;
            if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
            if (self) stack.pop_back();
        }
        i = end;
    }
    return out;
}

// "band / direction" of every block, in file order.
std::vector<std::string> block_order(const std::string& xml) {
    std::vector<std::string> out;
    for (std::size_t i = 0; (i = xml.find("<WavelengthData>", i)) != std::string::npos; ++i) {
        const std::size_t w = xml.find('>', xml.find("<Wavelength", i + 16)) + 1;
        const std::size_t d = xml.find("<WavelengthDataDirection>", i) + 25;
        out.push_back(xml.substr(w, xml.find('<', w) - w) + " / " + xml.substr(d, xml.find('<', d) - d));
    }
    return out;
}

// The ScatteringData texts of the blocks of one band, in file order.
std::vector<std::string> band_data(const std::string& xml, const std::string& band) {
    std::vector<std::string> out;
    for (std::size_t i = 0; (i = xml.find("<WavelengthData>", i)) != std::string::npos; ++i) {
        const std::size_t w = xml.find('>', xml.find("<Wavelength", i + 16)) + 1;
        if (xml.substr(w, xml.find('<', w) - w) != band) continue;
        const std::size_t s = xml.find("<ScatteringData>", i), e = xml.find("</ScatteringData>", s);
        out.push_back(xml.substr(s, e - s));
    }
    return out;
}

// The blind with its slat reflectance changed (a band's materials).
std::string blind_with_rd(const testing::TempDir& dir, const std::string& name, const std::string& rd) {
    std::string text = testing::read_file(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf");
    const std::size_t at = text.find("rd 0.7");
    REQUIRE(at != std::string::npos);
    text.replace(at, 6, "rd " + rd);
    const std::string path = (dir / name).string();
    testing::write_file(path, text);
    return path;
}

// The thermal-IR figures genbsdf --band IR prints, with their standard errors.
struct IrFigures {
    double tir = 0, s_tir = 0, front = 0, s_front = 0, back = 0, s_back = 0;
};
IrFigures ir_figures(const std::string& err) {
    IrFigures f;
    auto value = [&](const std::string& key, double& v, double& sigma) {
        const std::size_t at = err.find(key + " ");
        REQUIRE_MESSAGE(at != std::string::npos, err);
        REQUIRE(std::sscanf(err.c_str() + at + key.size(), " %lf +- %lf", &v, &sigma) == 2);
    };
    value("TIR", f.tir, f.s_tir);
    value("EmissivityFront", f.front, f.s_front);
    value("EmissivityBack", f.back, f.s_back);
    return f;
}

}  // namespace

TEST_CASE("genbsdf: --band Solar --band Visible gives the two single-band runs' blocks in WINDOW's layout") {
    testing::TempDir dir;
    const std::string solar = blind_with_rd(dir, "solar.mgf", "0.5"), visible = blind_with_rd(dir, "visible.mgf", "0.7");
    for (const std::string mode : {"+f +b -c 300", "-t4 3 +f +b -c 200"}) {
        CAPTURE(mode);
        const std::string two = (dir / "two.xml").string(), s = (dir / "s.xml").string(), v = (dir / "v.xml").string();
        const auto r2 = run_tool("genbsdf", "--quiet " + mode + " -o '" + two + "' --band Solar '" + solar +
                                                "' --band Visible '" + visible + "'");
        REQUIRE_MESSAGE(r2.status == 0, r2.err);
        REQUIRE(run_tool("genbsdf", "--quiet " + mode + " -o '" + s + "' --band Solar '" + solar + "'").status == 0);
        REQUIRE(run_tool("genbsdf", "--quiet " + mode + " -o '" + v + "' --band Visible '" + visible + "'").status == 0);
        const std::string x2 = testing::read_file(two), xs = testing::read_file(s), xv = testing::read_file(v);
        const std::vector<std::string> solar_blocks = band_data(x2, "Solar"), visible_blocks = band_data(x2, "Visible");
        CHECK(solar_blocks.size() == (mode[0] == '+' ? 4u : 3u));  // TT4 leaves out one transmission (§10.1)
        CHECK(solar_blocks == band_data(xs, "Solar"));
        CHECK(visible_blocks == band_data(xv, "Visible"));
        CHECK(solar_blocks != visible_blocks);
        CHECK(std::count(x2.begin(), x2.end(), '\n') > 0);
        CHECK(x2.find("<MGFblock") == x2.rfind("<MGFblock"));  // the geometry once

        // Both bands read back; the brighter slats reflect more.
        const BsdfDocument doc = read_bsdf_document(two);
        const Bsdf fs(doc, Spectrum::Solar), fv(doc, Spectrum::Visible);
        const Vec3 in{0, 0.5, 0.8660254};
        CHECK(fv.direct_hemi(in, kSampleR | kSampleS | kSampleD) > fs.direct_hemi(in, kSampleR | kSampleS | kSampleD) + 0.02);
    }
    // Klems: WINDOW's block order and element layout, as WinCalc's genBSDF file has them.
    const std::string two = (dir / "two.xml").string();
    REQUIRE(run_tool("genbsdf", "--quiet +f +b -c 200 -o '" + two + "' --band Visible '" + visible + "' --band Solar '" +
                                    solar + "'").status == 0);
    const std::string ours = testing::read_file(two);
    std::vector<std::string> paths, blocks;
    std::istringstream layout(testing::read_file(std::string(FASTBSDF_TEST_DATA) + "/bsdf/wincalc_SquareSlat_layout.txt"));
    for (std::string line; std::getline(layout, line);) {
        if (line.rfind("path ", 0) == 0) paths.push_back(line.substr(5));
        if (line.rfind("block ", 0) == 0) blocks.push_back(line.substr(6));
    }
    const std::string wincalc = std::string(FASTBSDF_SHARED_DATA) + "/xml/wincalc_SquareSlat_genBSDF_klems.xml";
    if (std::filesystem::exists(wincalc)) {  // the committed layout is the real file's
        const std::string w = testing::read_file(wincalc);
        CHECK(element_paths(w) == paths);
        CHECK(block_order(w) == blocks);
    }
    CHECK(block_order(ours) == blocks);  // Solar first whatever the command's order
    const std::vector<std::string> mine = element_paths(ours);
    for (const std::string& p : paths) {
        // WinCalc describes louvres in Geometry (Width, Height, Angle, Spacing);
        // genBSDF embeds MGF there.
        if (p.rfind("WindowElement/Optical/Layer/Geometry/", 0) == 0) continue;
        // The thermal-IR fields come with --band IR (below).
        if (p.find("Thermal") != std::string::npos || p.find("Emissivity") != std::string::npos || p.find("TIR") != std::string::npos)
            continue;
        CHECK_MESSAGE(std::find(mine.begin(), mine.end(), p) != mine.end(), p);
    }
    const std::vector<std::string> extras = {
        "WindowElement/FileType", "WindowElement/Optical/Layer/Material/Width",
        "WindowElement/Optical/Layer/Material/Height", "WindowElement/Optical/Layer/Geometry/MGFblock",
        "WindowElement/Optical/Layer/WavelengthData/SourceSpectrum",
        "WindowElement/Optical/Layer/WavelengthData/DetectorSpectrum"};  // wrapBSDF's, as genBSDF writes them
    for (const std::string& p : mine)
        CHECK_MESSAGE((std::find(paths.begin(), paths.end(), p) != paths.end() ||
                       std::find(extras.begin(), extras.end(), p) != extras.end()), p);
}

TEST_CASE("genbsdf: bands whose geometry differs are refused before any tracing, naming the first difference") {
    testing::TempDir dir;
    const std::string solar = blind_with_rd(dir, "solar.mgf", "0.5");
    std::string text = testing::read_file(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf");
    // Move one vertex of the third slat by 0.1 mm.
    std::size_t at = 0;
    for (int k = 0; k < 3; ++k) at = text.find("\tp ", at + 1);
    const std::size_t eol = text.find('\n', at);
    std::istringstream in(text.substr(at + 3, eol - at - 3));
    double x, y, z;
    in >> x >> y >> z;
    char moved[96];
    std::snprintf(moved, sizeof moved, "\tp %.9g %.9g %.9g", x + 1e-4, y, z);
    text.replace(at, eol - at, moved);
    const std::string visible = (dir / "visible.mgf").string();
    testing::write_file(visible, text);
    const std::string out = (dir / "out.xml").string(), ck = (dir / "ck").string();
    const auto r = run_tool("genbsdf", "-c 2000 --checkpoint '" + ck + "' -o '" + out + "' --band Solar '" + solar +
                                           "' --band Visible '" + visible + "'");
    CHECK(r.status == 1);
    CHECK_MESSAGE(r.err.find("genbsdf: error: band Visible (" + visible + "): its geometry is not band Solar's (" + solar +
                             "): face ") == 0,
                  r.err);
    CHECK(r.err.find(" vertex ") != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(std::filesystem::exists(out));
    CHECK_FALSE(std::filesystem::exists(ck));  // made just before tracing starts: nothing was traced
    // A Solar band of coloured materials is weighted by CIE Y, with a warning.
    std::string coloured = testing::read_file(solar);
    coloured.replace(coloured.find("rd 0.5"), 6, "cxy 0.45 0.3\n\trd 0.5");
    testing::write_file(solar, coloured);
    const auto c = run_tool("genbsdf", "--quiet -c 50 -o '" + out + "' --band Solar '" + solar + "'");
    CHECK(c.status == 0);
    CHECK(c.err.find("warning: band Solar (" + solar + ") has coloured materials") != std::string::npos);
    // A band without a band to hold blocks, and an unknown band, are usage errors.
    CHECK(run_tool("genbsdf", "--band IR '" + solar + "'").status == 2);
    CHECK(run_tool("genbsdf", "--band UV '" + solar + "'").err.find("--band takes Visible, Solar, NIR or IR, not 'UV'") !=
          std::string::npos);
}

TEST_CASE("genbsdf: --band IR writes TIR and the emissivities 1 - T - R (an opaque sheet, a perforated black screen)") {
    testing::TempDir dir;
    const std::string vis = (dir / "vis.mgf").string();
    testing::write_file(vis, plate_mgf());
    SUBCASE("an opaque Lambertian sheet of emissivity 0.84: EmissivityFront = 0.84, TIR = 0") {
        std::string ir = plate_mgf();
        ir.replace(ir.find("rd 0.5"), 6, "rd 0.16");
        const std::string irf = (dir / "ir.mgf").string();
        testing::write_file(irf, ir);
        const std::string out = (dir / "out.xml").string();
        // --periodic xy: the sample stands for an infinite sheet (without it, photons
        // near grazing slip past the aperture's edges: TIR 2e-5 here).
        const auto r = run_tool("genbsdf", "-c 400 --periodic xy --conductivity 0.16 -o '" + out + "' --band Visible '" + vis +
                                               "' --band IR '" + irf + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const IrFigures f = ir_figures(r.err);
        const double tir = f.tir, ef = f.front, s_f = f.s_front, eb = f.back, s_b = f.s_back;
        INFO(r.err);
        CHECK(tir == 0);
        CHECK(f.s_tir == 0);
        CHECK(s_f > 0);
        CHECK(std::fabs(ef - 0.84) < 3 * s_f);
        CHECK(std::fabs(eb - 0.84) < 3 * s_b);
        const std::string x = testing::read_file(out);
        CHECK(x.find("<TIR>0.000000</TIR>") != std::string::npos);
        CHECK(x.find("<ThermalConductivity>0.16</ThermalConductivity>") != std::string::npos);
        char want[64];
        std::snprintf(want, sizeof want, "<EmissivityFront>%.6f</EmissivityFront>", ef);
        CHECK(x.find(want) != std::string::npos);
        CHECK(x.find("<Wavelength unit=\"Integral\">Visible</Wavelength>") != std::string::npos);
        CHECK(x.find(">IR<") == std::string::npos);  // no IR blocks
    }
    SUBCASE("a thin black screen with one hole, open fraction 0.25: TIR = 0.25, emissivity 0.75") {
        // The frame around a 0.5 x 0.5 hole in a 1 x 1 sheet, black (no reflection).
        auto screen = [](const std::string& material) {
            std::string t = material;
            const double z = -0.001;
            const double xs[4] = {-0.5, -0.25, 0.25, 0.5};
            int n = 0;
            auto quad = [&](double x0, double y0, double x1, double y1) {
                const std::string k = std::to_string(n++);
                char buf[512];
                std::snprintf(buf, sizeof buf,
                              "v a%s =\n\tp %g %g %g\nv b%s =\n\tp %g %g %g\nv c%s =\n\tp %g %g %g\nv d%s =\n\tp %g %g %g\n"
                              "f a%s b%s c%s d%s\n",
                              k.c_str(), x0, y0, z, k.c_str(), x1, y0, z, k.c_str(), x1, y1, z, k.c_str(), x0, y1, z,
                              k.c_str(), k.c_str(), k.c_str(), k.c_str());
                t += buf;
            };
            quad(xs[0], xs[0], xs[3], xs[1]);  // bottom
            quad(xs[0], xs[2], xs[3], xs[3]);  // top
            quad(xs[0], xs[1], xs[1], xs[2]);  // left
            quad(xs[2], xs[1], xs[3], xs[2]);  // right
            return t;
        };
        const std::string visf = (dir / "screen_vis.mgf").string(), irf = (dir / "screen_ir.mgf").string();
        testing::write_file(visf, screen("m grey =\n\tc\n\trd 0.5\n\tsides 2\n"));
        testing::write_file(irf, screen("m grey =\n\tc\n\tsides 2\n"));  // black: emissivity 1
        const std::string out = (dir / "out.xml").string();
        const auto r = run_tool("genbsdf", "-c 1000 --periodic xy -o '" + out + "' --band Visible '" + visf +
                                               "' --band IR '" + irf + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const IrFigures f = ir_figures(r.err);
        const double tir = f.tir, s_t = f.s_tir, ef = f.front, s_f = f.s_front, eb = f.back, s_b = f.s_back;
        INFO(r.err);
        CHECK(s_t > 0);
        CHECK(std::fabs(tir - 0.25) < 3 * s_t);
        CHECK(std::fabs(ef - 0.75) < 3 * s_f);
        CHECK(std::fabs(eb - 0.75) < 3 * s_b);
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

namespace {
// F_rms of block d of a against b (bsdf::klems_relative_rms, as scripts/klems_rms prints it).
double klems_f_rms(const BsdfDocument& a, const BsdfDocument& b, BlockDirection d) {
    return klems_relative_rms(a.find(d, Spectrum::Visible)->matrix(), b.find(d, Spectrum::Visible)->matrix());
}
}  // namespace

TEST_CASE("genbsdf: glossy blinds and a trans fabric as Radiance's genBSDF traces them (-st 0.02; issue 27)") {
    // Radiance genBSDF files (../shared/data/reference, MANIFEST.md): the glossy
    // blinds (plastic 0.6, specular 0.03, roughness 0.05) at -c 2000 with
    // rcontrib's threshold 0.02, and at -c 500 with -r "-st 0.15". Ours at
    // -c 8000: with 0.02 the reflection matrix is within 0.05 of the first and
    // 0.24 from the second; -st 0.15 gives the reverse.
    testing::TempDir dir;
    const std::string blinds = shared("geometry/glossy_blinds_genblinds.rad");
    const BsdfDocument r02 = read_bsdf_document(shared("reference/radiance_genbsdf_glossy_blinds_c2000.xml"));
    const BsdfDocument r15 = read_bsdf_document(shared("reference/radiance_genbsdf_glossy_blinds_st015_c500.xml"));
    for (const char* st : {"", "-st 0.15"}) {
        CAPTURE(st);
        const std::string out = (dir / "glossy.xml").string();
        const std::string ropt = *st ? std::string(" -r '") + st + "'" : "";
        const auto r = run_tool("genbsdf", "--quiet -c 8000" + ropt + " -geom meter -dim -0.15 0.15 -0.15 0.15 -0.031 0 -o '" +
                                               out + "' '" + blinds + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const BsdfDocument ours = read_bsdf_document(out);
        const BsdfDocument& same = *st ? r15 : r02;
        const BsdfDocument& other = *st ? r02 : r15;
        for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack})
            CHECK(std::fabs(klems_totals(ours, d).hemi - klems_totals(same, d).hemi) < 0.002);
        const double f_same = klems_f_rms(ours, same, BlockDirection::ReflectionBack);
        const double f_other = klems_f_rms(ours, other, BlockDirection::ReflectionBack);
        MESSAGE("-st " << (*st ? "0.15" : "0.02") << ": F_rms of R " << f_same << " against its Radiance file, "
                       << f_other << " against the other threshold's");
        CHECK(f_same < (*st ? 0.10 : 0.08));  // Radiance's -c 500 file has noise of its own
        CHECK(f_other > 0.15);
        // The "Created by" comment records the -r string (the threshold).
        const std::string text = testing::read_file(out);
        const std::string created = text.substr(0, text.find("-->"));
        CHECK((created.find("-r -st 0.15") != std::string::npos) == bool(*st));
    }
    // trans 0.6 0.6 0.6 0.04 0.08 0.3 0.4: its transmitted rough part (Ts 0.115)
    // and its reflected one (0.04) are sampled lobes at 0.02. With the old
    // threshold the matrices were 0.758 (T) and 0.445 (R) from Radiance's.
    const std::string out = (dir / "fabric.xml").string();
    const auto f = run_tool("genbsdf", "--quiet -c 2000 -geom meter -dim -0.5 0.5 -0.5 0.5 -0.01 0 -o '" + out + "' '" +
                                           shared("geometry/trans_fabric_sheet.rad") + "'");
    REQUIRE_MESSAGE(f.status == 0, f.err);
    const BsdfDocument ours = read_bsdf_document(out);
    const BsdfDocument ref = read_bsdf_document(shared("reference/radiance_genbsdf_trans_fabric_c2000.xml"));
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack}) {
        CAPTURE(direction_name(d));
        CHECK(std::fabs(klems_totals(ours, d).hemi - klems_totals(ref, d).hemi) < 0.002);
        CHECK(klems_f_rms(ours, ref, d) < 0.15);
    }
}

TEST_CASE("genbsdf: a bad -st is refused before tracing, nothing written") {
    testing::TempDir dir;
    const std::string out = (dir / "x.xml").string();
    for (const char* bad : {"-st -1", "-st x", "-st nan", "-st"}) {
        CAPTURE(bad);
        const auto r = run_tool("genbsdf", std::string("--quiet -c 10 -r '") + bad + "' -o '" + out + "' '" +
                                               std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf'");
        CHECK(r.status != 0);
        CHECK(r.err.rfind("genbsdf: error: -r option -st", 0) == 0);
        CHECK(!std::filesystem::exists(out));
    }
}

TEST_CASE("genbsdf: models/clear_glass.rad at -c 200 gives every patch Radiance's Fresnel T and R (issue 24)") {
    // Radiance's glass of transmissivity 0.96 (mgf-subset.md §12.4), averaged over
    // each Klems patch uniformly in projected solid angle (cos^2 theta), as the
    // patch's photons sample it. Both branches of every glass event are traced
    // with their weights, so no photon tosses a coin; what is left is the
    // average over 210 directions of T(theta) across the patch.
    const auto fresnel = [](double c1, double& T, double& R) {
        const double n = 1.52, c2 = std::sqrt(1 - 1 / (n * n) + c1 * c1 / (n * n));
        const double rs = (c1 - n * c2) / (c1 + n * c2), rp = (1 / c1 - n / c2) / (1 / c1 + n / c2);
        const double Rs = rs * rs, Rp = rp * rp, t = std::pow(0.96, 1 / c2);
        T = 0.5 * (1 - Rs) * (1 - Rs) * t / (1 - Rs * Rs * t * t) + 0.5 * (1 - Rp) * (1 - Rp) * t / (1 - Rp * Rp * t * t);
        R = 0.5 * Rs * (1 + (1 - 2 * Rs) * t * t) / (1 - Rs * Rs * t * t) +
            0.5 * Rp * (1 + (1 - 2 * Rp) * t * t) / (1 - Rp * Rp * t * t);
    };
    testing::TempDir dir;
    const std::string out = (dir / "glass.xml").string();
    const auto r = run_tool("genbsdf", "--quiet -c 200 -o '" + out + "' '" + std::string(FASTBSDF_MODELS) + "/clear_glass.rad'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const BsdfDocument doc = read_bsdf_document(out);
    const KlemsMatrix& T = doc.find(BlockDirection::TransmissionBack, Spectrum::Visible)->matrix();
    const KlemsMatrix& R = doc.find(BlockDirection::ReflectionBack, Spectrum::Visible)->matrix();
    const KlemsBasis& kb = T.incident;
    double worst = 0;
    for (int i = 0; i < kb.size(); ++i) {
        double t = 0, rr = 0;
        for (int o = 0; o < kb.size(); ++o) {
            t += T.at(o, i) * T.exiting.lambda(o);
            rr += R.at(o, i) * R.exiting.lambda(o);
        }
        const KlemsBand& band = kb.band(kb.band_of(i));
        const double a = std::cos(band.theta_hi * kPi / 180), b = std::cos(band.theta_lo * kPi / 180);
        double ft = 0, fr = 0;
        const int n = 4000;
        for (int k = 0; k < n; ++k) {
            double x, y;
            fresnel(std::max(0.001, std::sqrt(a * a + (b * b - a * a) * (k + 0.5) / n)), x, y);
            ft += x / n;
            fr += y / n;
        }
        CAPTURE(i);
        // The last band (75-90 degrees): T falls from 0.57 to 0 across it, like
        // cos theta, a square root of the sampled cos^2 theta, which the
        // photons' 26-point lattices per replicate average to about 0.0008
        // (the estimated sigma; 0.0018 at worst).
        const double tol = band.theta_hi > 89 ? 0.0025 : 0.001;
        CHECK(std::fabs(t - ft) < tol);
        CHECK(std::fabs(rr - fr) < tol);
        worst = std::max({worst, std::fabs(t - ft), std::fabs(rr - fr)});
        if (i == 0) {
            CHECK(std::fabs(t - 0.8814) < 2e-4);  // 0.8814 at 0 degrees, 0.88127 over the 5-degree cap
            CHECK(std::fabs(rr - 0.0786) < 2e-4);
        }
    }
    MESSAGE("clear glass -c 200: worst patch difference from Fresnel " << worst);
}
