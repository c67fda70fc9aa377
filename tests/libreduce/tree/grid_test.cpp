#include <doctest/doctest.h>

#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <libreduce/tree/grid.h>

#include "test_util.h"

using namespace bsdf;
using testing::MemFile;

TEST_CASE("grid: index order follows rttree-reduce.md §3") {
    Grid g(4, 2);
    CHECK(g.size() == 256);
    const int c[4] = {1, 2, 3, 0};
    g.ref(c) = 7;
    CHECK(g.data()[((1 * 4 + 2) * 4 + 3) * 4 + 0] == 7.0f);
    Grid h(3, 3);
    CHECK(h.size() == 8 * 8 * 8 / 2);  // rank 3 stores the live half
    const int d[4] = {5, 0, 0, 0};
    CHECK(h.at(d) == 0.0f);  // dead half reads as zero
    CHECK(g.stride(0) == 64);
    CHECK(g.stride(3) == 1);
}

TEST_CASE("grid: shapes that cannot exist or fit are refused before allocating") {
    CHECK_THROWS_AS(Grid(5, 3), UsageError);
    CHECK_THROWS_AS(Grid(4, 0), UsageError);
    CHECK_THROWS_AS(Grid(4, 13), UsageError);
    CHECK_THROWS_AS(Grid(4, 10), UsageError);  // 4 TiB
    CHECK(Grid::bytes_needed(4, 6) == 64ull << 20);
    CHECK(Grid::bytes_needed(3, 7) == 4ull << 20);
}

TEST_CASE("grid: ASCII, float and double input give the same values") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 20);
    Grid ref(4, 3);
    for (std::size_t k = 0; k < ref.size(); ++k) ref.data()[k] = u(rng);
    for (GridFormat fmt : {GridFormat::Ascii, GridFormat::Float, GridFormat::Double}) {
        char* buf = nullptr;
        std::size_t len = 0;
        std::FILE* w = open_memstream(&buf, &len);
        write_grid(w, fmt, ref);
        std::fclose(w);
        MemFile in(std::string(buf, len));
        std::free(buf);
        Grid g(4, 3);
        const GridReadReport rep = read_grid(in, "mem", fmt, g);
        CHECK(rep.nan_count == 0);
        CHECK_FALSE(rep.data_past_end);
        CHECK(std::memcmp(g.data(), ref.data(), ref.size() * 4) == 0);
    }
}

TEST_CASE("grid: ASCII syntax: any white space, leading plus, exponents") {
    Grid g(3, 2);  // 32 values
    std::string text = "1\t+2\n\n3e0 4.0E+00\r\n 5.  0.6e1 ";
    for (int k = 7; k <= 32; ++k) text += std::to_string(k) + (k % 5 ? " " : "\n");
    MemFile f(text);
    read_grid(f, "mem", GridFormat::Ascii, g);
    for (int k = 0; k < 32; ++k) CHECK(g.data()[k] == float(k + 1));
    // Forms scanf("%f") takes: bare fractions, trailing dots, denormals, many digits.
    Grid h(3, 2);
    std::string t2 = ".5 5. +.25e1 1e-40 0.1000000000000000055511151231257827 1E+2 007 -0 ";
    for (int k = 8; k < 32; ++k) t2 += "1 ";
    MemFile f2(t2);
    read_grid(f2, "mem", GridFormat::Ascii, h);
    const float want[8] = {0.5f, 5.0f, 2.5f, std::strtof("1e-40", nullptr), 0.1f, 100.0f, 7.0f, -0.0f};
    for (int k = 0; k < 8; ++k) CHECK(h.data()[k] == want[k]);
}

TEST_CASE("grid: ASCII parsing rounds like strtof") {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-12, 3);
    std::string text;
    std::vector<float> expect;
    Grid g(4, 4);
    for (std::size_t k = 0; k < g.size(); ++k) {
        char buf[64];
        // Varied forms: many digits, exponents, near-halfway decimal strings.
        const double v = std::pow(10.0, u(rng));
        std::snprintf(buf, sizeof buf, k % 3 == 0 ? "%.17g" : (k % 3 == 1 ? "%.9e" : "%.12f"), v);
        text += buf;
        text += ' ';
        expect.push_back(std::strtof(buf, nullptr));
    }
    MemFile f(text);
    read_grid(f, "mem", GridFormat::Ascii, g);
    for (std::size_t k = 0; k < g.size(); ++k) CHECK(g.data()[k] == expect[k]);
}

TEST_CASE("grid: errors name the source, the line and the value") {
    Grid g(3, 2);
    {
        MemFile f("1 2 3\n4 5\n");
        try {
            read_grid(f, "in.txt", GridFormat::Ascii, g);
            FAIL("no error for too few values");
        } catch (const InputError& e) {
            CHECK(std::string(e.what()).find("in.txt") != std::string::npos);
            CHECK(std::string(e.what()).find("after 5 values; expected 32") != std::string::npos);
        }
    }
    {
        std::string t;
        for (int k = 0; k < 20; ++k) t += "1\n";
        t += "1 abc 2\n";
        MemFile f(t);
        try {
            read_grid(f, "in.txt", GridFormat::Ascii, g);
            FAIL("no error for a word");
        } catch (const InputError& e) {
            CHECK(std::string(e.what()) == "in.txt:21: value 22: 'abc' is not a number");
        }
    }
    {
        MemFile f("1 2 inf");
        CHECK_THROWS_WITH_AS(read_grid(f, "x", GridFormat::Ascii, g),
                             "x:1: value 3: 'inf' is infinite or too large for a float", InputError);
    }
    {
        const float v[3] = {1, 2, 3};
        MemFile f(std::string(reinterpret_cast<const char*>(v), sizeof v));
        CHECK_THROWS_WITH_AS(read_grid(f, "x", GridFormat::Float, g),
                             "x: unexpected end of binary data after 3 values (12 bytes); expected 32 values of 4 bytes",
                             InputError);
    }
}

TEST_CASE("grid: NaN, negative and surplus values are reported with their position") {
    Grid g(3, 2);
    std::string t;
    for (int k = 0; k < 32; ++k) t += (k == 9 ? "nan" : (k == 17 ? "-4" : "1")) + std::string(k % 4 == 3 ? "\n" : " ");
    t += "99\n";
    MemFile f(t);
    const GridReadReport r = read_grid(f, "x", GridFormat::Ascii, g);
    CHECK(r.nan_count == 1);
    CHECK(r.first_nan_index == 10);
    CHECK(r.first_nan_line == 3);
    CHECK(r.negative_count == 1);
    CHECK(r.first_negative_index == 18);
    CHECK(r.first_negative_line == 5);
    CHECK(r.data_past_end);
    CHECK(r.past_end_line == 9);
    CHECK(g.data()[9] == 0.0f);
    CHECK(g.data()[17] == 0.0f);

    float b[33];
    for (float& x : b) x = 1;
    b[4] = std::nanf("");
    b[6] = -1;
    MemFile fb(std::string(reinterpret_cast<const char*>(b), sizeof b));
    const GridReadReport rb = read_grid(fb, "x", GridFormat::Float, g);
    CHECK(rb.nan_count == 1);
    CHECK(rb.first_nan_index == 5);
    CHECK(rb.first_negative_index == 7);
    CHECK(rb.data_past_end);
    CHECK(g.data()[4] == 0.0f);
}

TEST_CASE("grid: a mapped float file reads like a stream") {
    Grid ref(4, 4);
    for (std::size_t k = 0; k < ref.size(); ++k) ref.data()[k] = float(k % 97) * 0.25f;
    std::FILE* tmp = std::tmpfile();
    write_grid(tmp, GridFormat::Float, ref);
    std::fflush(tmp);
    std::rewind(tmp);
    Grid g(4, 4);
    const GridReadReport rep = read_grid(tmp, "tmp", GridFormat::Float, g);
    std::fclose(tmp);
    CHECK_FALSE(rep.data_past_end);
    CHECK(std::memcmp(g.data(), ref.data(), ref.size() * 4) == 0);
    g.data()[3] = 42;  // copy-on-write, never the file
    CHECK(g.data()[3] == 42.0f);
}

TEST_CASE("grid: the thread count does not change what is read") {
    std::string t;
    for (int k = 0; k < 4096 * 16; ++k) t += std::to_string(k * 0.37f) + (k % 7 ? " " : "\n");
    Grid a(4, 4), b(4, 4);
    MemFile fa(t), fb(t);
    GridReadOptions one, two;
    one.threads = 1;
    two.threads = 2;
    read_grid(fa, "a", GridFormat::Ascii, a, one);
    read_grid(fb, "b", GridFormat::Ascii, b, two);
    CHECK(std::memcmp(a.data(), b.data(), a.size() * 4) == 0);
}

TEST_CASE("grid: reciprocity averaging (rttree-reduce.md §4)") {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0, 1);
    Grid g(4, 3);
    for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = u(rng);
    const Grid before = g;
    reciprocity_average(g);
    const int S = g.res();
    double total_before = 0, total_after = 0;
    for (int ix = 0; ix < S; ++ix)
        for (int iy = 0; iy < S; ++iy)
            for (int ox = 0; ox < S; ++ox)
                for (int oy = 0; oy < S; ++oy) {
                    const int a[4] = {ix, iy, ox, oy}, b[4] = {S - 1 - ox, S - 1 - oy, S - 1 - ix, S - 1 - iy};
                    CHECK(g.at(a) == g.at(b));  // f(I,O) = f(rev O, rev I)
                    total_before += before.at(a);
                    total_after += g.at(a);
                }
    CHECK(total_after == doctest::Approx(total_before).epsilon(1e-6));
    // Averaging twice changes nothing.
    const Grid once = g;
    reciprocity_average(g);
    CHECK(std::memcmp(g.data(), once.data(), g.size() * 4) == 0);

    Grid h(3, 3);
    for (std::size_t k = 0; k < h.size(); ++k) h.data()[k] = u(rng);
    reciprocity_average(h);
    for (int ix = 0; ix < 4; ++ix)
        for (int ox = 0; ox < 8; ++ox)
            for (int oy = 0; oy < 8; ++oy) {
                const int a[4] = {ix, ox, oy, 0}, b[4] = {ix, ox, 7 - oy, 0};
                CHECK(h.at(a) == h.at(b));  // mirror symmetry about the incidence plane
            }
}

TEST_CASE("grid: strict reading stops at the first problem in input order") {
    GridReadOptions strict;
    strict.strict = true;
    auto message = [&](const std::string& text, GridFormat fmt = GridFormat::Ascii) -> std::string {
        Grid g(3, 2);
        MemFile f(text);
        try {
            read_grid(f, "x", fmt, g, strict);
        } catch (const InputError& e) {
            return e.what();
        }
        return "no error";
    };
    std::vector<std::string> w(32, "1");
    w[1] = "-2";
    w[30] = "nan";
    auto join = [](const std::vector<std::string>& v) {
        std::string s;
        for (std::size_t k = 0; k < v.size(); ++k) s += v[k] + (k % 8 == 7 ? "\n" : " ");
        return s;
    };
    CHECK(message(join(w)) == "x:1: value 2 is negative");
    w[1] = "1";
    CHECK(message(join(w)) == "x:4: value 31 is NaN");
    w[4] = "nan";
    w[20] = "abc";
    CHECK(message(join(w)) == "x:1: value 5 is NaN");  // before the bad word
    // Binary: the first of NaN / negative / infinite.
    float b[32];
    for (float& v : b) v = 1;
    b[9] = -1;
    b[3] = std::numeric_limits<float>::infinity();
    CHECK(message(std::string(reinterpret_cast<const char*>(b), sizeof b), GridFormat::Float) ==
          "x: value 4 is infinite or too large for a float");
    b[3] = 1;
    CHECK(message(std::string(reinterpret_cast<const char*>(b), sizeof b), GridFormat::Float) == "x: value 10 is negative");
}

TEST_CASE("grid: values past the end of the grid are neither counted nor errors") {
    std::string t;
    for (int k = 0; k < 32; ++k) t += "1\n";
    t += "nan -5 abc\n";
    Grid g(3, 2);
    MemFile f(t);
    GridReadOptions strict;
    strict.strict = true;
    const GridReadReport r = read_grid(f, "x", GridFormat::Ascii, g, strict);
    CHECK(r.nan_count == 0);
    CHECK(r.negative_count == 0);
    CHECK(r.data_past_end);
    CHECK(r.past_end_line == 33);
}

TEST_CASE("grid: doubles are converted to float before they are checked") {
    Grid g(3, 2);
    double d[32];
    for (double& v : d) v = 1;
    d[5] = -1e-50;  // becomes -0: not negative
    {
        MemFile f(std::string(reinterpret_cast<const char*>(d), sizeof d));
        const GridReadReport r = read_grid(f, "x", GridFormat::Double, g);
        CHECK(r.negative_count == 0);
        CHECK(g.data()[5] == 0.0f);
        CHECK(std::signbit(g.data()[5]));
    }
    d[7] = 1e39;  // beyond float range: infinite
    MemFile f(std::string(reinterpret_cast<const char*>(d), sizeof d));
    CHECK_THROWS_WITH_AS(read_grid(f, "x", GridFormat::Double, g), "x: value 8 is infinite or too large for a float",
                         InputError);
}

TEST_CASE("grid: a word longer than 4096 characters is refused wherever it stands") {
    Grid g(3, 2);
    MemFile f("1 " + std::string(5000, '7') + " 2");
    CHECK_THROWS_WITH_AS(read_grid(f, "x", GridFormat::Ascii, g), "x:1: value 2: a word longer than 4096 characters",
                         InputError);
}
