// Every tool that writes a file follows one output policy (issue 26,
// libreduce/core/output_file.h): a regular file is replaced atomically, a symlink
// is followed and stays, a character device, FIFO, /dev/stdout or bash's >(...)
// is streamed and never renamed over, a directory or a missing directory is
// refused with one line. Each case runs in its own temporary directory: the
// suite never writes through a system path (it runs as root in CI, where a
// rename over /dev/null would replace the machine's device).
#include <doctest/doctest.h>

#include <functional>
#include <regex>
#include <string>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>
#include <vector>

#include "run_tool.h"

using testing::read_file;
using testing::TempDir;
using testing::write_file;

namespace {

std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Runs a bash script in `dir` (process substitution and job control need bash);
// the exit status, with stdout and stderr in files of `dir`.
testing::ToolResult bash(const TempDir& dir, const std::string& script) {
    write_file(dir / "script.sh", "cd " + q(dir.path) + " || exit 99\n" + script);
    const std::string cmd = "bash " + q(dir / "script.sh") + " > " + q(dir / "bash.out") + " 2> " + q(dir / "bash.err");
    const int st = std::system(cmd.c_str());
    testing::ToolResult r;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    r.out = read_file(dir / "bash.out");
    r.err = read_file(dir / "bash.err");
    return r;
}

// A tool run writing one output: the command line for an output path (in the
// shell's words; it runs in the case's directory), how two outputs compare (a
// run's time is not part of what must agree), and whether the tool prints a
// report on standard output too (then /dev/stdout holds the report and the file).
struct Writer {
    std::string name;
    std::function<std::string(const std::string& out)> command;
    std::function<std::string(const std::string&)> normalise = [](const std::string& s) { return s; };
    bool prints_report = false;
};

std::string models(const std::string& f) { return q(std::string(FASTBSDF_MODELS) + "/" + f); }
std::string data(const std::string& f) { return q(std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + f); }

std::vector<Writer> writers() {
    const std::string b = std::string(FASTBSDF_BIN_DIR) + "/";
    std::vector<Writer> w;
    w.push_back({"genbsdf -o", [b](const std::string& o) {
                     return b + "genbsdf --quiet -c 16 -o " + o + " " + models("venetian_blind.mgf");
                 }});
    w.push_back({"genbsdf --error-report",
                 [b](const std::string& o) {
                     return b + "genbsdf --quiet -c 16 --error-report " + o + " -o bsdf.xml " + models("venetian_blind.mgf");
                 },
                 [](const std::string& s) { return std::regex_replace(s, std::regex("\"seconds\": [0-9.e+-]+"), ""); }});
    w.push_back({"genblinds -o", [b](const std::string& o) { return b + "genblinds -f mgf -n 4 -o " + o; }});
    w.push_back({"sceneinfo --mgf",
                 [b](const std::string& o) { return b + "sceneinfo " + models("corrugated_tile.mgf") + " --mgf " + o; },
                 [](const std::string& s) { return s; }, true});
    w.push_back({"bsdfplot -o", [b](const std::string& o) {
                     return b + "bsdfplot " + data("ignis_simple_tensor_d3_refl_tt4.xml") + " --format png --size 200 -o " + o;
                 }});
    w.push_back({"bsdf2klems -o", [b](const std::string& o) {
                     // -n 4: the bytes, not their accuracy, are what is checked (the default
                     // 1024 samples per patch pair took 3.5 s a run).
                     return b + "bsdf2klems -n 4 " + data("ignis_simple_tensor_trans_tt4.xml") + " -o " + o;
                 },
                 // Its header comment records the command line, -o included.
                 [](const std::string& s) { return std::regex_replace(s, std::regex("produced by: [^\n]*"), ""); }});
    w.push_back({"pkgbsdf -o", [b](const std::string& o) {
                     return b + "pkgbsdf --package " + models("corrugated_tile.mgf") + " " +
                            data("radiance_testBSDF_tt3.xml") + " -o " + o;
                 }});
    return w;
}

// Compared as a bool, so that a failure does not print two whole files.
bool same(const Writer& w, const std::string& got, const std::string& ref) { return w.normalise(got) == ref; }

bool is_link(const std::filesystem::path& p) {
    struct stat st {};
    return ::lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

}  // namespace

TEST_CASE("output policy: every writing tool, against a file, /dev/stdout, a FIFO, a symlink and >(...)") {
    for (const Writer& w : writers()) {
        CAPTURE(w.name);
        TempDir dir;
        // The reference: a regular file, written atomically.
        auto r = bash(dir, "set -e\n" + w.command(q(dir / "ref")) + "\n");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const std::string ref = w.normalise(read_file(dir / "ref"));
        REQUIRE(ref.size() > 100);

        // /dev/stdout is this process's standard output: the same bytes.
        r = bash(dir, w.command("/dev/stdout") + " > " + q(dir / "stdout.bin") + "\n");
        CHECK_MESSAGE(r.status == 0, r.err);
        if (w.prints_report) CHECK(read_file(dir / "stdout.bin").find(ref) != std::string::npos);
        else CHECK_MESSAGE(same(w, read_file(dir / "stdout.bin"), ref), "the bytes differ from the regular file's");

        // A FIFO: the reader receives the bytes; the FIFO stays a FIFO.
        r = bash(dir, "mkfifo " + q(dir / "fifo") + "\ncat " + q(dir / "fifo") + " > " + q(dir / "fifo.got") +
                          " &\nreader=$!\n" + w.command(q(dir / "fifo")) + "\nst=$?\nwait $reader\nexit $st\n");
        CHECK_MESSAGE(r.status == 0, r.err);
        CHECK_MESSAGE(same(w, read_file(dir / "fifo.got"), ref), "the bytes differ from the regular file's");
        struct stat st {};
        REQUIRE(::lstat((dir / "fifo").c_str(), &st) == 0);
        CHECK(S_ISFIFO(st.st_mode));

        // A symlink (relative, into another directory): the file it points to is
        // written, and the link stays a link.
        std::filesystem::create_directory(dir / "elsewhere");
        std::filesystem::create_symlink("elsewhere/target", dir / "link");
        r = bash(dir, w.command(q(dir / "link")) + "\n");
        CHECK_MESSAGE(r.status == 0, r.err);
        CHECK(is_link(dir / "link"));
        CHECK_MESSAGE(same(w, read_file(dir / "elsewhere" / "target"), ref), "the bytes differ from the regular file's");
        // Again through the link, now that its target exists: replaced in place.
        r = bash(dir, w.command(q(dir / "link")) + "\n");
        CHECK(r.status == 0);
        CHECK(is_link(dir / "link"));
        CHECK_MESSAGE(same(w, read_file(dir / "elsewhere" / "target"), ref), "the bytes differ from the regular file's");

        // bash's process substitution, a /dev/fd/N of this process.
        r = bash(dir, w.command(">(cat > " + q(dir / "procsub.got") + ")") + "\nst=$?\nwait $!\nexit $st\n");
        CHECK_MESSAGE(r.status == 0, r.err);
        CHECK_MESSAGE(same(w, read_file(dir / "procsub.got"), ref), "the bytes differ from the regular file's");

        // A directory, and a directory that does not exist: one line, non-zero,
        // nothing written.
        std::filesystem::create_directory(dir / "adir");
        r = bash(dir, w.command(q(dir / "adir")) + "\n");
        CHECK(r.status != 0);
        CHECK(r.err.find("is a directory") != std::string::npos);
        CHECK(std::filesystem::is_empty(dir / "adir"));
        r = bash(dir, w.command(q(dir / "missing" / "out")) + "\n");
        CHECK(r.status != 0);
        CHECK(r.err.find("directory '" + (dir / "missing").string() + "' does not exist") != std::string::npos);
        CHECK(!std::filesystem::exists(dir / "missing"));
    }
}

TEST_CASE("output policy: a character device stays a device (as root)") {
    if (::geteuid() != 0) {
        MESSAGE("skipped: making a device node (mknod 1,3) needs root");
        return;
    }
    for (const Writer& w : writers()) {
        CAPTURE(w.name);
        TempDir dir;
        const auto nul = dir / "null";
        REQUIRE(::mknod(nul.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0);
        const auto r = bash(dir, w.command(q(nul)) + "\n");
        CHECK_MESSAGE(r.status == 0, r.err);
        struct stat st {};
        REQUIRE(::lstat(nul.c_str(), &st) == 0);
        CHECK(S_ISCHR(st.st_mode));
        CHECK(st.st_rdev == makedev(1, 3));
        for (const auto& e : std::filesystem::directory_iterator(dir.path))  // no temporary beside the device
            CHECK(e.path().filename().string().rfind(".null.", 0) != 0);
    }
}

TEST_CASE("output policy: a stream that fails part-way is reported") {
    // /dev/full takes no bytes (ENOSPC): a stream error, with a non-zero exit.
    // It is opened for writing only, never replaced.
    struct stat st {};
    if (::stat("/dev/full", &st) != 0 || !S_ISCHR(st.st_mode)) {
        MESSAGE("skipped: no /dev/full on this machine");
        return;
    }
    TempDir dir;
    const auto r = bash(dir, std::string(FASTBSDF_BIN_DIR) + "/genblinds -f mgf -n 4 -o /dev/full\n");
    CHECK(r.status != 0);
    CHECK(r.err.find("/dev/full: cannot write: No space left on device") != std::string::npos);
    REQUIRE(::stat("/dev/full", &st) == 0);
    CHECK(S_ISCHR(st.st_mode));
    // A reader that goes away: the write error is reported, not a silent SIGPIPE.
    const auto p = bash(dir, std::string(FASTBSDF_BIN_DIR) + "/genbsdf --quiet -c 16 -o /dev/stdout " +
                                 models("venetian_blind.mgf") + " | head -c 10 > /dev/fd/2\nexit ${PIPESTATUS[0]}\n");
    CHECK(p.status == 1);
    CHECK(p.err.find("/dev/stdout: cannot write: Broken pipe") != std::string::npos);
}
