// End-to-end runs of build/bin/rttree_reduce, as a user or genBSDF would call it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <libreduce/tree/grid.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tree_text.h>

#include "run_tool.h"

using testing::run_tool;

namespace {

std::string data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/" + name; }

std::string regression_input() {
    std::string s;
    for (int k = 1; k <= 256; ++k) s += std::to_string(int(std::floor(40 * std::sin(M_PI * k / 256)))) + "\n";
    return s;
}

// The numbers of a text as native binary floats or doubles (-ff / -fd input).
template <class T>
std::string packed(const std::string& text) {
    std::string out;
    const char* p = text.c_str();
    char* e;
    for (;;) {
        const T v = T(std::strtod(p, &e));
        if (e == p) break;
        out.append(reinterpret_cast<const char*>(&v), sizeof v);
        p = e;
    }
    return out;
}
std::string floats(const std::string& text) { return packed<float>(text); }
std::string doubles(const std::string& text) { return packed<double>(text); }

// Every bad-input case: exit 1, nothing on stdout, one line on stderr.
void check_error(const testing::ToolResult& r, const std::string& needle, int status = 1) {
    CHECK(r.status == status);
    CHECK(r.out.empty());
    CHECK(r.err.rfind("rttree_reduce: error: ", 0) == 0);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_MESSAGE(r.err.find(needle) != std::string::npos, r.err);
}

std::string repeat(const std::string& v, int n) {
    std::string s;
    for (int k = 0; k < n; ++k) s += v + "\n";
    return s;
}

// Poisson-like variances of the regression grid: the value, floored at 0.25.
std::string regression_variances() {
    std::string s;
    for (int k = 1; k <= 256; ++k)
        s += std::to_string(std::max(0.25, std::floor(40 * std::sin(M_PI * k / 256)))) + "\n";
    return s;
}

// The noise-aware tree of two ASCII grids, from the library.
std::string noise_tree(int rank, int log2, const std::string& values, const std::string& variances,
                       double tolerance, bool average = false) {
    bsdf::Grid v(rank, log2), w(rank, log2);
    std::string a = values, b = variances;
    std::FILE* f = fmemopen(a.data(), a.size(), "r");
    bsdf::read_grid(f, "values", bsdf::GridFormat::Ascii, v);
    std::fclose(f);
    f = fmemopen(b.data(), b.size(), "r");
    bsdf::read_grid(f, "variances", bsdf::GridFormat::Ascii, w);
    std::fclose(f);
    bsdf::NoiseReduceConfig c;
    c.tolerance = tolerance;
    c.reciprocity_average = average;
    return bsdf::encode_tree(bsdf::reduce_noise_aware(v, w, c).tree);
}

}  // namespace

TEST_CASE("rttree_reduce: Radiance regression output, byte for byte") {
    const std::string expect = testing::read_file(data("radiance_rttree_reduce_ref_ttree.txt"));
    const auto r = run_tool("rttree_reduce", "-h -g 3 -r 3 -t 95", regression_input());
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    CHECK(r.out == expect);
    // The same grid as binary floats, as doubles, and from a named file.
    CHECK(run_tool("rttree_reduce", "-h -ff -g 3 -r 3 -t 95", floats(regression_input())).out == expect);
    CHECK(run_tool("rttree_reduce", "-h -fd -g 3 -r 3 -t 95", doubles(regression_input())).out == expect);
    testing::TempDir dir;
    testing::write_file(dir / "grid.txt", regression_input());
    CHECK(run_tool("rttree_reduce", "-h -g 3 -r 3 '" + (dir / "grid.txt").string() + "'", "", false).out == expect);
    // Options are recognised by their second character, as in Radiance.
    CHECK(run_tool("rttree_reduce", "-header -g 3 -rank 3", regression_input()).out == expect);
}

TEST_CASE("rttree_reduce: the information header") {
    const auto r = run_tool("rttree_reduce", "-g 3 -r 3", regression_input());
    REQUIRE(r.status == 0);
    CHECK(r.out.rfind("#?RADIANCE\n", 0) == 0);
    const auto l2 = r.out.find('\n', 11);
    CHECK(r.out.substr(11, l2 - 11).find("rttree_reduce -g 3 -r 3") != std::string::npos);
    CHECK(r.out.find("\nCAPDATE= ") != std::string::npos);
    CHECK(r.out.find("\nGMT= ") != std::string::npos);
    CHECK(r.out.find("\nFORMAT=ascii\n\n{\n") != std::string::npos);
    // -h twice turns it back on.
    CHECK(run_tool("rttree_reduce", "-h -h -g 3 -r 3", regression_input()).out.rfind("#?RADIANCE", 0) == 0);
}

TEST_CASE("rttree_reduce: 1 and 2 threads write the same bytes") {
    std::string text;
    for (int k = 0; k < 65536; ++k) text += std::to_string(std::fmod(k * 0.61803, 3.7) * std::fmod(k * 0.1, 1.3)) + "\n";
    const auto a = run_tool("rttree_reduce", "-h -a -g 4 -t 80 --threads 1", text);
    const auto b = run_tool("rttree_reduce", "-h -a -g 4 -t 80 --threads 2", text);
    REQUIRE(a.status == 0);
    CHECK(a.out == b.out);
    CHECK(a.out.size() > 1000);
}

TEST_CASE("rttree_reduce: -a averages before reducing") {
    // Rank 3 mirror symmetry: values v and its mirror partner become equal.
    std::string text;
    for (int ix = 0; ix < 2; ++ix)
        for (int ox = 0; ox < 4; ++ox)
            for (int oy = 0; oy < 4; ++oy) text += std::to_string(oy) + "\n";
    const auto r = run_tool("rttree_reduce", "-h -a -r 3 -g 2 -t 0", text);
    REQUIRE(r.status == 0);
    // Every live value is (oy + 3 - oy)/2 = 1.5, so the live children are constant.
    CHECK(r.out == "{\n" + std::string("    { 1.500000e+00 }\n    { 0.000000e+00 }\n") +
                       "    { 1.500000e+00 }\n    { 0.000000e+00 }\n    { 1.500000e+00 }\n    { 0.000000e+00 }\n" +
                       "    { 1.500000e+00 }\n    { 0.000000e+00 }\n}\n");
    const auto plain = run_tool("rttree_reduce", "-h -r 3 -g 2 -t 0", text);
    CHECK(plain.out.find("3.0000000") != std::string::npos);
}

TEST_CASE("rttree_reduce: too few values") {
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3", repeat("1", 255)), "after 255 values; expected 256");
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3", std::string(255 * 4, '\0')),
                "unexpected end of binary data after 255 values");
}

TEST_CASE("rttree_reduce: too many values") {
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3", repeat("1", 257)),
                "<stdin>:257: more than the 256 values expected for -r 3 -g 3");
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3", std::string(257 * 4, '\0')), "more than the 256 values");
}

TEST_CASE("rttree_reduce: a non-numeric token is reported with its position") {
    std::string t = repeat("1", 100) + "1 2 x3 4\n" + repeat("1", 152);
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3", t), "<stdin>:101: value 103: 'x3' is not a number");
}

TEST_CASE("rttree_reduce: NaN") {
    std::string t = repeat("1", 40) + "nan\n" + repeat("1", 215);
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3", t), "<stdin>:41: value 41 is NaN");
    // --lenient does what Radiance does: NaN becomes 0, with a warning.
    const auto r = run_tool("rttree_reduce", "--lenient -h -g 3 -r 3", t);
    CHECK(r.status == 0);
    CHECK(r.err == "rttree_reduce: warning: 1 NaN values set to 0\n");
    CHECK(r.out.find('{') != std::string::npos);
    // Binary floats from a file (mapped, validated during the reduction) and
    // from a pipe (validated while reading) report the same position.
    std::string bin = floats(repeat("1", 256));
    const float nan = std::nanf("");
    std::memcpy(&bin[4 * 77], &nan, 4);
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3", bin), "<stdin>: value 78 is NaN");
    testing::TempDir dir;
    testing::write_file(dir / "g.flt", bin);
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3 < '" + (dir / "g.flt").string() + "'", "", false),
                "<stdin>: value 78 is NaN");
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3 '" + (dir / "g.flt").string() + "'", "", false),
                "g.flt: value 78 is NaN");
    check_error(run_tool("rttree_reduce", "-h -ff -g 3 -r 3", bin, true, true), "<stdin>: value 78 is NaN");
    const auto lenient = run_tool("rttree_reduce", "--lenient -h -ff -g 3 -r 3", bin);
    CHECK(lenient.status == 0);
    CHECK(lenient.err == "rttree_reduce: warning: 1 NaN values set to 0\n");
}

TEST_CASE("rttree_reduce: negative values") {
    std::string t = repeat("1", 7) + "-0.5\n" + repeat("1", 248);
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3", t), "<stdin>:8: value 8 is negative");
    CHECK(run_tool("rttree_reduce", "--lenient -h -g 3 -r 3", t).status == 0);
}

TEST_CASE("rttree_reduce: -g out of range") {
    check_error(run_tool("rttree_reduce", "-h -g 1 -r 3", repeat("1", 4)), "-g 1 is too small");
    check_error(run_tool("rttree_reduce", "-h -g 40", ""), "-g 40 is out of range for rank 4");
    check_error(run_tool("rttree_reduce", "-h -g x", ""), "bad -g value 'x'");
}

TEST_CASE("rttree_reduce: a grid that would not fit in memory") {
    // A system failure, as Radiance's out-of-memory: exit status 2.
    check_error(run_tool("rttree_reduce", "-h -r 4 -g 10", "1 2 3"), "needs 4 TiB, more than this machine's", 2);
}

TEST_CASE("rttree_reduce: impossible options and missing files") {
    check_error(run_tool("rttree_reduce", "-q", ""), "unknown option -q");
    check_error(run_tool("rttree_reduce", "-r 5", ""), "tensor rank must be 3 or 4");
    check_error(run_tool("rttree_reduce", "-t 100", ""), "culling percentile must be in [0, 100)");
    check_error(run_tool("rttree_reduce", "-fz", ""), "bad format option -fz");
    check_error(run_tool("rttree_reduce", "a b", ""), "more than one input file");
    check_error(run_tool("rttree_reduce", "/nonexistent/grid.txt", ""), "/nonexistent/grid.txt: cannot open", 2);
    check_error(run_tool("rttree_reduce", "''", ""), ": cannot open", 2);  // an empty name is not stdin
    check_error(run_tool("rttree_reduce", "-", ""), "unknown option -");
    const auto h = run_tool("rttree_reduce", "--help", "");
    CHECK(h.status == 0);
    CHECK(h.out.find("Usage: rttree_reduce") != std::string::npos);
}

TEST_CASE("rttree_reduce: Radiance's option forms and header words") {
    const std::string expect = testing::read_file(data("radiance_rttree_reduce_ref_ttree.txt"));
    // -f looks at the third character only.
    CHECK(run_tool("rttree_reduce", "-h -ffloat -g 3 -r 3", floats(regression_input())).out == expect);
    // Header words with white space or quotes are quoted as fputword does.
    testing::TempDir dir;
    testing::write_file(dir / "o nes.txt", regression_input());
    const auto r = run_tool("rttree_reduce", "-g 3 -r 3 '" + (dir / "o nes.txt").string() + "'", "", false);
    REQUIRE(r.status == 0);
    CHECK(r.out.find(" -g 3 -r 3 \"" + (dir / "o nes.txt").string() + "\"\n") != std::string::npos);
}

TEST_CASE("rttree_reduce: -a on a mapped float file checks the values before averaging") {
    // Rank 3, g = 2: v[0] = -1 and its mirror partner v[3] = 3 (review case).
    std::string text = "-1 1 1 3\n" + repeat("1", 28);
    const std::string bin = floats(text);
    testing::TempDir dir;
    testing::write_file(dir / "g.flt", bin);
    const std::string file = "'" + (dir / "g.flt").string() + "'";
    check_error(run_tool("rttree_reduce", "-h -a -ff -r 3 -g 2 -t 0 " + file, "", false), "g.flt: value 1 is negative");
    // Lenient: zeroed first, then averaged once, as Radiance does; the same
    // bytes from a pipe give the same tree.
    const auto mapped = run_tool("rttree_reduce", "--lenient -h -a -ff -r 3 -g 2 -t 0 " + file, "", false);
    const auto piped = run_tool("rttree_reduce", "--lenient -h -a -ff -r 3 -g 2 -t 0", bin, true, true);
    REQUIRE(mapped.status == 0);
    CHECK(mapped.out == piped.out);
    // (0 + 3)/2 at oy = 0 (child 0) and at its mirror oy = 3 (child 4).
    CHECK(mapped.out.find("\n    { 1.5000000 1.0000000 1.0000000 1.0000000 ") != std::string::npos);
    CHECK(mapped.out.find("\n    { 1.0000000 1.5000000 1.0000000 1.0000000 ") != std::string::npos);
}

TEST_CASE("rttree_reduce: problems are reported in input order") {
    std::string t = repeat("1", 1) + "-2\n" + repeat("1", 28) + "nan\n1\n";
    check_error(run_tool("rttree_reduce", "-h -r 3 -g 2", t), "<stdin>:2: value 2 is negative");
    std::string u = repeat("1", 4) + "nan\n" + repeat("1", 15) + "x\n" + repeat("1", 11);
    check_error(run_tool("rttree_reduce", "-h -r 3 -g 2", u), "<stdin>:5: value 5 is NaN");
    // Bad values after the last grid value are just data past the end.
    check_error(run_tool("rttree_reduce", "-h -r 3 -g 2", repeat("1", 32) + "nan\n"),
                "<stdin>:33: more than the 32 values expected");
    const auto lenient = run_tool("rttree_reduce", "--lenient -h -r 3 -g 2", repeat("1", 32) + "nan\n");
    CHECK(lenient.status == 0);
    CHECK(lenient.err.find("NaN") == std::string::npos);
    CHECK(lenient.err.find("data past end of expected input") != std::string::npos);
}

// The number of leaf values of a tree printed without a header.
std::size_t values_of(const std::string& text, int rank) { return bsdf::decode_tree(text, rank).values().size(); }

TEST_CASE("rttree_reduce: --variance reduces by the noise-aware rule") {
    testing::TempDir dir;
    testing::write_file(dir / "var.txt", regression_variances());
    const std::string var = " --variance '" + (dir / "var.txt").string() + "'";
    const auto r = run_tool("rttree_reduce", "-h -g 3 -r 3" + var, regression_input());
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());
    // The default tolerance is the library's, 0.02.
    const std::string expect = noise_tree(3, 3, regression_input(), regression_variances(), 0.02);
    CHECK(r.out == expect);
    CHECK(r.out != testing::read_file(data("radiance_rttree_reduce_ref_ttree.txt")));
    // --tolerance T: the tree of the largest penalty within 1 + T of the least
    // estimated error; a larger tolerance never gives a larger tree, and 10
    // gives a smaller one than 0 here.
    std::size_t last = std::size_t(-1), tight = 0;
    for (const char* t : {"0", "0.05", "0.5", "2", "10"}) {
        CAPTURE(t);
        const auto u = run_tool("rttree_reduce", std::string("-h -g 3 -r 3 --tolerance ") + t + var, regression_input());
        REQUIRE(u.status == 0);
        CHECK(u.err.empty());
        CHECK(u.out == noise_tree(3, 3, regression_input(), regression_variances(), std::stod(t)));
        const std::size_t n = values_of(u.out, 3);
        CHECK(n <= last);
        if (tight == 0) tight = n;
        last = n;
    }
    CHECK(last < tight);
    CHECK(values_of(r.out, 3) <= tight);
    // -a averages values and variances; the same bytes from binary floats and
    // with any thread count; the header as without --variance.
    const auto avg = run_tool("rttree_reduce", "-h -a -g 3 -r 3 --threads 1" + var, regression_input());
    CHECK(avg.out == noise_tree(3, 3, regression_input(), regression_variances(), 0.02, true));
    CHECK(avg.out != r.out);
    CHECK(run_tool("rttree_reduce", "-h -a -g 3 -r 3 --threads 2" + var, regression_input()).out == avg.out);
    CHECK(run_tool("rttree_reduce", "-h -a -g 3 -r 3 --threads 2 --tolerance 2" + var, regression_input()).out ==
          noise_tree(3, 3, regression_input(), regression_variances(), 2, true));
    testing::write_file(dir / "var.flt", floats(regression_variances()));
    CHECK(run_tool("rttree_reduce", "-h -ff -g 3 -r 3 --variance '" + (dir / "var.flt").string() + "'",
                   floats(regression_input()))
              .out == expect);
    const auto h = run_tool("rttree_reduce", "-g 3 -r 3" + var, regression_input());
    CHECK(h.out.rfind("#?RADIANCE\n", 0) == 0);
    CHECK(h.out.find("\nFORMAT=ascii\n\n" + expect) != std::string::npos);
    // --stats reports the size and the leaves' relative error.
    const auto st = run_tool("rttree_reduce", "-h -g 3 -r 3 --stats" + var, regression_input());
    CHECK(st.out == expect);
    CHECK(st.err.find("rttree_reduce: 512 grid values -> ") == 0);
    CHECK(st.err.find("leaf relative RMS error ") != std::string::npos);
}

TEST_CASE("rttree_reduce: bad variance files and tolerances") {
    testing::TempDir dir;
    std::string bad = regression_variances();
    bad.replace(bad.find("\n", 0) + 1, 0, "-3\n");  // value 2 of 257: negative, and one too many
    testing::write_file(dir / "neg.txt", bad);
    testing::write_file(dir / "short.txt", repeat("1", 200));
    testing::write_file(dir / "long.txt", repeat("1", 257));
    testing::write_file(dir / "var.txt", regression_variances());
    auto with = [&](const std::string& file) { return " --variance '" + (dir / file).string() + "'"; };
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3" + with("neg.txt"), regression_input()),
                "neg.txt:2: value 2 is negative");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3" + with("short.txt"), regression_input()),
                "short.txt:201: unexpected end of data after 200 values; expected 256");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3" + with("long.txt"), regression_input()),
                "long.txt:257: more than the 256 values expected for -r 3 -g 3");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3" + with("none.txt"), regression_input()),
                "none.txt: cannot open", 2);
    // --lenient: the negative variance becomes 0 with a warning naming the file.
    const auto lenient = run_tool("rttree_reduce", "--lenient -h -g 3 -r 3" + with("neg.txt"), regression_input());
    CHECK(lenient.status == 0);
    CHECK(lenient.err.find("neg.txt: 1 negative values set to 0") != std::string::npos);
    // Errors in the value grid still name the input.
    const std::string nan_grid = repeat("1", 40) + "nan\n" + repeat("1", 215);
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3" + with("var.txt"), nan_grid), "<stdin>:41: value 41 is NaN");
    for (const char* t : {"-0.01", "-1", "10.5", "1e9", "x", "nan", "inf", "0.5x", ""}) {
        CAPTURE(t);
        check_error(run_tool("rttree_reduce", std::string("-h -g 3 -r 3 --tolerance '") + t + "'" + with("var.txt"),
                             regression_input()),
                    std::string("tolerance must be in [0, 10], not '") + t + "'");
    }
    // The limits themselves are accepted.
    for (const char* t : {"0", "10"})
        CHECK(run_tool("rttree_reduce", std::string("-h -g 3 -r 3 --tolerance ") + t + with("var.txt"),
                       regression_input())
                  .status == 0);
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3 --tolerance 0.1", regression_input()),
                "--tolerance needs --variance");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3 --tolerance", regression_input()),
                "option --tolerance needs a tolerance");
    // --confidence (the former chi-square rule) is no option any more.
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3 --confidence 0.99" + with("var.txt"), regression_input()),
                "unknown option --confidence");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3 -t 90" + with("var.txt"), regression_input()),
                "-t (the percentile rule) and --variance (the noise-aware rule) exclude each other");
    check_error(run_tool("rttree_reduce", "-h -g 3 -r 3 --variance", regression_input()),
                "option --variance needs a file name");
}
