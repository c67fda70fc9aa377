// Runs a built tool as a user would: command line, optional stdin text, and
// captures exit status, stdout and stderr through temporary files.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace testing {

struct ToolResult {
    int status = -1;
    std::string out, err;
};

inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
}

// A fresh, empty directory for one test case, removed with the object.
struct TempDir {
    std::filesystem::path path;
    TempDir() {
        std::string tmpl = (std::filesystem::temp_directory_path() / "fastbsdf-XXXXXX").string();
        path = mkdtemp(tmpl.data());
    }
    ~TempDir() { std::error_code ec; std::filesystem::remove_all(path, ec); }
    std::filesystem::path operator/(const std::string& name) const { return path / name; }
};

// A path as one word of the shell command run_tool runs ('...', no expansions;
// the test folders' names have no quote in them).
inline std::string quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

inline std::string bin(const std::string& tool) { return std::string(FASTBSDF_BIN_DIR) + "/" + tool; }

// `args` is passed to /bin/sh after the tool path, so quote as in a shell.
// The input comes from a regular file, or through a pipe when `pipe` is set.
inline ToolResult run_tool(const std::string& tool, const std::string& args, const std::string& input = {},
                           bool use_stdin = true, bool pipe = false) {
    TempDir dir;
    const auto in = dir / "stdin", out = dir / "stdout", err = dir / "stderr";
    write_file(in, input);
    std::string cmd = "'" + bin(tool) + "' " + args;
    if (pipe) cmd = "cat '" + in.string() + "' | " + cmd;
    else if (use_stdin) cmd += " < '" + in.string() + "'";
    cmd += " > '" + out.string() + "' 2> '" + err.string() + "'";
    ToolResult r;
    const int st = std::system(cmd.c_str());
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    r.out = read_file(out);
    r.err = read_file(err);
    return r;
}

}  // namespace testing
