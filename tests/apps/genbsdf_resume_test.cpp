// genbsdf end to end: --checkpoint resume after SIGKILL, bad checkpoints, two runs writing one -o at once.
#include <doctest/doctest.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;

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
