// End-to-end runs of build/bin/genbsdf as a user's genBSDF script would call it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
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
        CHECK(std::fabs(x.normal - y.normal) < 0.01);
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
    for (const std::string mode : {"-c 300", "-t4 3 -c 300 +C", "-t3 4 -c 300"}) {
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
        CHECK(std::fabs(x.normal - y.normal) < 0.01);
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
        {{"-t4", "4", "+f", "+b", "-c", "1000"}, 512, {30, 300, 490}},  // backward, into forward, near the end
        {{"+f", "+b", "-c", "1500"}, 290, {100}},                       // Klems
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
    // A run whose output cannot be written keeps its checkpoint (all cells).
    const auto failed = run_tool("genbsdf", cmd + " -o '" + (dir / "no/such/dir/x.xml").string() + "' '" + model + "'");
    REQUIRE(failed.status != 0);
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
