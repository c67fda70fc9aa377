// genbsdf --part K/N --checkpoint DIR (issue 22, parts for batch schedulers): each
// part traces its cells into DIR/part-K-of-N and writes nothing; the same command
// without --part assembles the file, byte-identical to an ordinary run; a missing
// part or a part of another command is refused.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "run_tool.h"

using testing::quote;
using testing::run_tool;
using testing::TempDir;

namespace {

std::string blinds() { return quote(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf"); }

}  // namespace

TEST_CASE("genbsdf: three --part runs, then the command without --part, give the ordinary run's bytes") {
    for (const std::string opts : {"-c 100 +f +b", "-t4 3 -c 100 +f +b"}) {
        CAPTURE(opts);
        TempDir dir;
        const auto ref = dir / "ref.xml", out = dir / "out.xml", ck = dir / "ck";
        REQUIRE(run_tool("genbsdf", opts + " -n 2 -o " + quote(ref) + " " + blinds()).status == 0);
        // The parts run at once, as a job array would run them (each its own folder).
        // (wait PID reports a child that has already ended; wait -n does not.)
        const std::string cmd = "bash -c \"st=0; pids=; for k in 1 2 3; do '" + testing::bin("genbsdf") + "' --quiet " +
                                opts + " -n 1 --checkpoint " + quote(ck) + " --part \\$k/3 -o " + quote(out) + " " + blinds() +
                                " & pids=\\\"\\$pids \\$!\\\"; done; for p in \\$pids; do wait \\$p || st=1; done; exit \\$st\"";
        CHECK(std::system(cmd.c_str()) == 0);
        CHECK(!std::filesystem::exists(out));  // a part writes no file
        for (int k = 1; k <= 3; ++k)
            CHECK(std::filesystem::exists(ck / ("part-" + std::to_string(k) + "-of-3") / "manifest"));
        const auto a = run_tool("genbsdf", opts + " -n 2 --checkpoint " + quote(ck) + " -o " + quote(out) + " " + blinds());
        REQUIRE_MESSAGE(a.status == 0, a.err);
        CHECK(a.err.find("assembling 3 parts from checkpoint") != std::string::npos);
        CHECK(testing::read_file(out) == testing::read_file(ref));
        CHECK(!std::filesystem::exists(ck));  // removed once the file is written
    }
}

TEST_CASE("genbsdf: a missing part, a part of another command and bad --part values are refused") {
    TempDir dir;
    const auto out = dir / "out.xml", ck = dir / "ck";
    for (int k : {1, 3})
        REQUIRE(run_tool("genbsdf", "-c 50 -n 2 --checkpoint " + quote(ck) + " --part " + std::to_string(k) + "/3 " + blinds())
                    .status == 0);
    auto r = run_tool("genbsdf", "-c 50 -n 2 --checkpoint " + quote(ck) + " -o " + quote(out) + " " + blinds());
    CHECK(r.status != 0);
    CHECK_MESSAGE(r.err.find("part 2 of 3 not done: run the command with --part K/3 for each first") != std::string::npos,
                  r.err);
    CHECK(!std::filesystem::exists(out));
    // Part 2 made with another -c: refused as a checkpoint of another command is.
    REQUIRE(run_tool("genbsdf", "-c 60 -n 2 --checkpoint " + quote(ck) + " --part 2/3 " + blinds()).status == 0);
    r = run_tool("genbsdf", "-c 50 -n 2 --checkpoint " + quote(ck) + " -o " + quote(out) + " " + blinds());
    CHECK(r.status != 0);
    CHECK_MESSAGE(r.err.find("part-2-of-3: made by another command") != std::string::npos, r.err);
    CHECK(!std::filesystem::exists(out));
    // Usage errors.
    CHECK(run_tool("genbsdf", "--part 2/3 " + blinds()).err.find("--part needs --checkpoint DIR") != std::string::npos);
    for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0"})
        CHECK(run_tool("genbsdf", std::string("--checkpoint ") + quote(ck) + " --part " + bad + " " + blinds())
                  .err.find(std::string("bad --part '") + bad + "'") != std::string::npos);
}
