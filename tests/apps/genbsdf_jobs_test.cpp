// genbsdf --jobs FILE, the task farm without MPI (issue 22, item 4), and
// genblinds --sweep ... --jobs FILE, which writes one for a slat-angle sweep.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "run_tool.h"

using testing::quote;
using testing::run_tool;
using testing::TempDir;
using testing::write_file;

namespace {

std::string blinds() { return quote(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf"); }

}  // namespace

TEST_CASE("genbsdf --jobs: every line runs as it would alone, the longest first; a bad line is reported, the others go on") {
    TempDir dir;
    const auto a = dir / "a.xml", b = dir / "b b.xml", c = dir / "c.xml", jobs = dir / "jobs.txt";
    write_file(jobs, "# three jobs and a bad one\n"
                     "genbsdf -c 50 -o " + quote(a) + " " + blinds() + "\n"
                     "\n"
                     "genbsdf -c 50 -o " + quote(dir / "bad.xml") + " " + quote(dir / "missing.mgf") + "\n"
                     "-c 200 +f +b -o " + quote(b) + " " + blinds() + "\n"
                     "genbsdf -t4 3 -c 20 -o " + quote(c) + " " + blinds() + "\n");
    const auto r = run_tool("genbsdf", "--jobs " + quote(jobs));
    CHECK(r.status == 1);
    CHECK_MESSAGE(r.err.find(jobs.string() + ":4: error: " + (dir / "missing.mgf").string() + ": cannot open") !=
                      std::string::npos,
                  r.err);
    CHECK(r.err.find("--jobs " + jobs.string() + ": 4 jobs, 1 failed (line 4)") != std::string::npos);
    CHECK(!std::filesystem::exists(dir / "bad.xml"));
    // The longest (Klems +f +b -c 200) ran first.
    CHECK(r.err.find(":5: done") < r.err.find(":2: done"));
    // Each file is what the line alone writes.
    const auto solo = dir / "solo.xml";
    for (auto [file, opts] : {std::pair{a, std::string("-c 50")}, std::pair{b, std::string("-c 200 +f +b")},
                              std::pair{c, std::string("-t4 3 -c 20")}}) {
        CAPTURE(opts);
        REQUIRE(run_tool("genbsdf", opts + " -o " + quote(solo) + " " + blinds()).status == 0);
        CHECK(testing::read_file(file) == testing::read_file(solo));
    }
}

TEST_CASE("genbsdf --jobs: lines that cannot run, and bad uses of --jobs") {
    TempDir dir;
    const auto jobs = dir / "jobs.txt";
    write_file(jobs, "-c 20 " + blinds() + "\n-c 20 -o " + quote(dir / "x.xml") + " " + blinds() + "\n-c 20 -o " +
                         quote(dir / "x.xml") + " " + blinds() + "\n-c 20 --bogus -o " + quote(dir / "y.xml") + " " + blinds() +
                         "\n-c 20 -o 'unterminated " + blinds() + "\n");
    auto r = run_tool("genbsdf", "--jobs " + quote(jobs));
    CHECK(r.status == 1);
    CHECK(r.err.find(":1: error: each job needs its own -o FILE") != std::string::npos);
    CHECK(r.err.find(":3: error: -o " + (dir / "x.xml").string() + " is line 2's file too") != std::string::npos);
    CHECK(r.err.find(":4: error: unknown option --bogus") != std::string::npos);
    CHECK(r.err.find(":5: error: unterminated ' quote") != std::string::npos);
    CHECK(r.err.find("5 jobs, 4 failed (lines 1, 3, 4, 5)") != std::string::npos);
    CHECK(std::filesystem::exists(dir / "x.xml"));  // line 2 ran
    r = run_tool("genbsdf", "--jobs " + quote(jobs) + " -c 10");
    CHECK(r.status == 2);
    CHECK(r.err.find("--jobs FILE takes no other options ('-c')") != std::string::npos);
    r = run_tool("genbsdf", "--jobs " + quote(dir / "none.txt"));
    CHECK(r.status == 1);
    CHECK(r.err.find("none.txt: cannot open the jobs file") != std::string::npos);
}

TEST_CASE("genblinds --sweep writes a model per tilt and genbsdf's jobs file; genbsdf --jobs runs it") {
    TempDir dir;
    const auto jobs = dir / "sweep.jobs";
    const auto g = run_tool("genblinds", "--sweep 0:60:30 -n 4 -o " + quote(dir / "b.mgf") + " --jobs " + quote(jobs) +
                                             " --genbsdf='-c 20'");
    REQUIRE_MESSAGE(g.status == 0, g.err);
    const std::string text = testing::read_file(jobs);
    for (const char* t : {"0", "30", "60"}) {
        const std::string stem = (dir / ("b_t" + std::string(t))).string();
        CHECK(std::filesystem::exists(stem + ".mgf"));
        CHECK(text.find("genbsdf -c 20 -o '" + stem + ".xml' '" + stem + ".mgf'\n") != std::string::npos);
    }
    const auto r = run_tool("genbsdf", "--jobs " + quote(jobs));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(r.err.find("3 jobs, 0 failed") != std::string::npos);
    // Closed slats (60 degrees here: 25 mm at 60 degrees spans 12.5 mm of the 20 mm
    // pitch) let less through at normal incidence than open ones.
    const std::string open = testing::read_file(dir / "b_t0.xml"), tilted = testing::read_file(dir / "b_t60.xml");
    CHECK(open != tilted);
    CHECK(run_tool("genblinds", "--sweep 0:-10:5 -o " + quote(dir / "c.mgf")).err.find("--sweep takes FIRST:LAST:STEP") !=
          std::string::npos);
    CHECK(run_tool("genblinds", "--jobs " + quote(jobs)).err.find("--jobs needs --sweep") != std::string::npos);
}
