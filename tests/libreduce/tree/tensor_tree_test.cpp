#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>

#include "test_util.h"

using namespace bsdf;

namespace {

ReduceConfig pct(double p) {
    ReduceConfig c;
    c.percentile = p;
    return c;
}

std::string seq_text(int n, int start = 1) {
    std::string s;
    for (int k = 0; k < n; ++k) s += std::to_string(start + k) + "\n";
    return s;
}

}  // namespace

TEST_CASE("tensor_tree: Radiance regression case (rttree-reduce.md §8.1)") {
    Grid g = testing::grid_from_text(3, 3, testing::regression_input());
    const TensorTree t = TensorTree::build(g, pct(95));
    CHECK(encode_tree(t) == testing::slurp(testing::data_path("radiance_rttree_reduce_ref_ttree.txt")));
}

TEST_CASE("tensor_tree: small rank-3 case (tensor-tree.md §5.3)") {
    Grid g = testing::grid_from_text(3, 2, seq_text(32));
    const std::string expect =
        "{\n"
        "    { 1.0000000 2.0000000 5.0000000 6.0000000 1.700e+01 1.800e+01 2.100e+01 2.200e+01 }\n"
        "    { 0.000000e+00 }\n"
        "    { 9.0000000 1.000e+01 1.300e+01 1.400e+01 2.500e+01 2.600e+01 2.900e+01 3.000e+01 }\n"
        "    { 0.000000e+00 }\n"
        "    { 3.0000000 4.0000000 7.0000000 8.0000000 1.900e+01 2.000e+01 2.300e+01 2.400e+01 }\n"
        "    { 0.000000e+00 }\n"
        "    { 1.100e+01 1.200e+01 1.500e+01 1.600e+01 2.700e+01 2.800e+01 3.100e+01 3.200e+01 }\n"
        "    { 0.000000e+00 }\n"
        "}\n";
    CHECK(encode_tree(TensorTree::build(g, pct(50))) == expect);
}

TEST_CASE("tensor_tree: small rank-4 case (rttree-reduce.md §8.3)") {
    Grid g(4, 2);
    for (int ix = 0; ix < 4; ++ix)
        for (int iy = 0; iy < 4; ++iy) {
            const int c[4] = {ix, iy, ix, iy};
            g.ref(c) = 5.093f;
        }
    Grid g90 = g;
    const std::string t50 = encode_tree(TensorTree::build(g, pct(50)));
    std::string block_lines[16];
    std::string expect = "{\n";
    for (int c = 0; c < 16; ++c) {
        if (c == 0 || c == 5 || c == 10 || c == 15) {
            expect += "    {";
            for (int k = 0; k < 16; ++k) expect += (k % 5 == 0) ? " 5.0929999" : " 0.000e+00";
            expect += " }\n";
        } else {
            expect += "    { 0.000000e+00 }\n";
        }
    }
    expect += "}\n";
    CHECK(t50 == expect);
    const std::string t90 = encode_tree(TensorTree::build(g90, pct(90)));
    std::string expect90 = "{\n";
    for (int c = 0; c < 16; ++c)
        expect90 += (c % 5 == 0) ? "    { 1.273250e+00 }\n" : "    { 0.000000e+00 }\n";
    expect90 += "}\n";
    CHECK(t90 == expect90);
}

TEST_CASE("tensor_tree: lookup of tensor-tree.md §13 trees") {
    Grid g4(4, 2);
    for (std::size_t k = 0; k < g4.size(); ++k) g4.data()[k] = float(k + 1);
    const TensorTree t4 = TensorTree::from_grid(g4);
    auto d = [](double t, double p) { return direction_from_angles(t * kPi / 180, p * kPi / 180, 1); };
    CHECK(t4.lookup(rank4_coords(d(20, 30), d(50, 120))) == 84.0f);
    CHECK(t4.lookup(rank4_coords(d(70, 200), d(10, 300))) == 234.0f);
    CHECK(t4.lookup(rank4_coords(d(45, 0), d(45, 180))) == 35.0f);
    Grid g3(3, 3);
    for (std::size_t k = 0; k < g3.size(); ++k) g3.data()[k] = float(k + 1);
    const TensorTree t3 = TensorTree::from_grid(g3);
    CHECK(t3.lookup(rank3_coords(d(20, 30), d(50, 120))) == 161.0f);
    CHECK(t3.lookup(rank3_coords(d(70, 200), d(10, 300))) == 36.0f);
    CHECK(t3.lookup(rank3_coords(d(45, 0), d(45, 180))) == 116.0f);
    CHECK(t3.lookup(rank3_coords(d(45, 90), d(45, 270))) == 117.0f);
    // The same through a reduced tree with culling off (every value distinct).
    Grid g4b = g4;
    const TensorTree r4 = TensorTree::build(g4b, pct(0));
    CHECK(r4.lookup(rank4_coords(d(20, 30), d(50, 120))) == 84.0f);
}

TEST_CASE("tensor_tree: a constant grid becomes a single leaf") {
    Grid g(4, 4);
    for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = 0.25f;
    const TensorTree t = TensorTree::build(g, pct(95));
    REQUIRE(t.nodes().size() == 1);
    CHECK_FALSE(t.nodes()[0].is_branch());
    CHECK(t.values() == std::vector<float>{0.25f});
    CHECK(t.lookup(TreePoint{0.3, 0.2, 0.9, 0.1}) == 0.25f);
    // Rank 3: the zero dead half differs from the live half, so the root splits
    // once into constant children: the live ones hold the value, the dead ones 0.
    Grid h(3, 4);
    for (std::size_t k = 0; k < h.size(); ++k) h.data()[k] = 0.25f;
    const TensorTree t3 = TensorTree::build(h, pct(95));
    REQUIRE(t3.nodes().size() == 9);
    for (int c = 0; c < 8; ++c) CHECK(t3.values()[t3.nodes()[1 + c].first] == ((c & 1) ? 0.0f : 0.25f));
    CHECK(t3.lookup(TreePoint{0.3, 0.2, 0.9, 0}) == 0.25f);
    const TensorTree c = TensorTree::constant(4, 0.8f / float(kPi));
    CHECK(encode_tree(c) == "{ 2.546479e-01 }\n");
}

TEST_CASE("tensor_tree: with culling off every cell comes back exactly") {
    std::mt19937 rng(9);
    std::uniform_int_distribution<int> u(0, 4000);
    for (int rank : {3, 4}) {
        Grid g(rank, rank == 4 ? 4 : 5);
        for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = float(u(rng)) / 64.0f;  // dyadic: exact sums
        const Grid orig = g;
        const TensorTree t = TensorTree::build(g, pct(0));
        const TensorTree exact = TensorTree::from_grid(orig);
        const int n = g.res();
        const int n0 = rank == 4 ? n : n / 2;
        for (int a = 0; a < n0; ++a)
            for (int b = 0; b < n; ++b)
                for (int c = 0; c < n; ++c)
                    for (int e = 0; e < (rank == 4 ? n : 1); ++e) {
                        const int cell[4] = {a, b, c, e};
                        const TreePoint p{(a + 0.5) / n, (b + 0.5) / n, (c + 0.5) / n, (e + 0.5) / n};
                        REQUIRE(t.lookup(p) == orig.at(cell));
                        REQUIRE(exact.lookup(p) == orig.at(cell));
                    }
        // to_grid is the inverse of from_grid.
        const Grid back = exact.to_grid(g.log2_res());
        CHECK(std::memcmp(back.data(), orig.data(), orig.size() * 4) == 0);
    }
}

TEST_CASE("tensor_tree: reduction keeps the mean and the peak") {
    // A peaked grid: every merged leaf is the mean of its box, so the total
    // integral is preserved up to float rounding, and the peak cell survives.
    Grid g(4, 4);
    const int n = g.res();
    for (int ix = 0; ix < n; ++ix)
        for (int iy = 0; iy < n; ++iy)
            for (int ox = 0; ox < n; ++ox)
                for (int oy = 0; oy < n; ++oy) {
                    const int c[4] = {ix, iy, ox, oy};
                    g.ref(c) = (ix == ox && iy == oy) ? 40.0f : 0.05f + 0.001f * float((ix + ox + iy + oy) % 7);
                }
    double sum = 0;
    for (std::size_t k = 0; k < g.size(); ++k) sum += g.data()[k];
    const Grid orig = g;
    const TensorTree t = TensorTree::build(g, pct(90));
    double tsum = 0;
    t.for_each_cell([&](const TreeCell& c) { tsum += c.value * std::pow(c.edge, 4); });
    CHECK(tsum == doctest::Approx(sum / double(g.size())).epsilon(1e-5));
    CHECK(t.box_average(TreePoint{0, 0, 0, 0}, TreePoint{1, 1, 1, 1}) == doctest::Approx(tsum).epsilon(1e-9));
    const TreePoint diag{(5 + 0.5) / n, (9 + 0.5) / n, (5 + 0.5) / n, (9 + 0.5) / n};
    CHECK(t.lookup(diag) == 40.0f);
    CHECK(t.cell_edge(diag) == doctest::Approx(1.0 / n));
    CHECK(t.min_cell_edge() == doctest::Approx(1.0 / n));
    CHECK(t.nodes().size() < 4000);  // much smaller than the 65536 cells
}

TEST_CASE("tensor_tree: for_each_cell_at visits the slice of an incident point") {
    Grid g(4, 3);
    for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = float(k % 13);
    Grid gg = g;
    const TensorTree t = TensorTree::build(gg, pct(60));
    const TreePoint fixed{0.3, 0.7, 0, 0};
    double area = 0;
    t.for_each_cell_at(0x3u, fixed, [&](const TreeCell& c) {
        CHECK(c.lo[0] <= fixed[0]);
        CHECK(fixed[0] < c.lo[0] + c.edge);
        CHECK(c.lo[1] <= fixed[1]);
        CHECK(fixed[1] < c.lo[1] + c.edge);
        // the visited cell holds the value that lookup gives at its centre
        const TreePoint mid{fixed[0], fixed[1], c.lo[2] + c.edge / 2, c.lo[3] + c.edge / 2};
        CHECK(t.lookup(mid) == c.value);
        area += c.edge * c.edge;
    });
    CHECK(area == doctest::Approx(1.0));  // the exiting square is covered once
}

TEST_CASE("tensor_tree: 1 and 2 threads build identical trees") {
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(0, 1);
    Grid g(4, 5);
    for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = u(rng) * u(rng) * u(rng) * 10;
    Grid g2 = g;
    ReduceConfig c1 = pct(80), c2 = pct(80);
    c1.threads = 1;
    c2.threads = 2;
    c1.reciprocity_average = c2.reciprocity_average = true;
    CHECK(TensorTree::build(g, c1) == TensorTree::build(g2, c2));
}

TEST_CASE("tensor_tree: impossible settings are refused") {
    Grid g(4, 2);
    CHECK_THROWS_AS(TensorTree::build(g, pct(100)), UsageError);
    CHECK_THROWS_AS(TensorTree::build(g, pct(-1)), UsageError);
}

namespace {

// A literal transcription of spec/rttree-reduce.md §5-7, storing every node and
// printing with printf: the optimised reducer (partial statistics, parallel
// subtrees, direct printing) must write exactly the same text.
struct NaiveNode {
    float vmin = 1e20f, vmax = 0, vavg = 0;
    std::vector<NaiveNode> kid;
};

struct Naive {
    const Grid& g;
    int R, log2g;
    int histo[300] = {};
    double tthresh = 0;

    float val(const int* c) const { return g.at(c); }
    static double measure(const NaiveNode& t) { return std::sqrt(double(t.vmax - t.vmin) / (std::sqrt(double(t.vavg)) + .03)); }

    void build(NaiveNode& t, const int* bmin, int l2s) {
        int bk[4];
        if (l2s <= 1) {
            for (int i = (1 << R); i--;) {
                for (int j = R; j--;) bk[j] = bmin[j] + (i >> j & 1);
                const float v = val(bk);
                if (v < t.vmin) t.vmin = v;
                if (v > t.vmax) t.vmax = v;
                t.vavg += v;
            }
            t.vavg /= float(1 << R);
            int i = int(75.0 * measure(t));
            if (i >= 300) i = 299;
            ++histo[i];
            return;
        }
        --l2s;
        t.kid.resize(std::size_t(1) << R);
        for (int i = (1 << R); i--;) {
            for (int j = R; j--;) bk[j] = bmin[j] + ((i >> j & 1) << l2s);
            build(t.kid[i], bk, l2s);
            if (t.kid[i].vmin < t.vmin) t.vmin = t.kid[i].vmin;
            if (t.kid[i].vmax > t.vmax) t.vmax = t.kid[i].vmax;
            t.vavg += t.kid[i].vavg;
        }
        t.vavg /= float(1 << R);
    }
    void set_threshold(double pct) {
        long hsum = 0;
        for (int i = 300; i--;) hsum += histo[i];
        hsum = long(pct * .01 * double(hsum));
        int i;
        for (i = 0; hsum > 0; i++) hsum -= histo[i];
        tthresh = (4.0 / 300) * i;
    }
    void trim(NaiveNode& t) {
        if (t.kid.empty()) return;
        if (measure(t) > tthresh) {
            for (auto& k : t.kid) trim(k);
            return;
        }
        t.kid.clear();
    }
    void print(const NaiveNode& t, const int* bmin, int l2s, std::string& out) {
        char buf[64];
        int bk[4];
        for (int j = log2g - l2s; j--;) out += "    ";
        out += '{';
        if (l2s <= 1 && measure(t) > tthresh) {
            for (int i = 0; i < 1 << R; i++) {
                for (int j = R; j--;) bk[j] = bmin[j] + (i >> (R - 1 - j) & 1);
                const float v = val(bk);
                std::snprintf(buf, sizeof buf, (v >= 0.001f && v < 10.f) ? " %.7f" : " %.3e", double(v));
                out += buf;
            }
            out += " }\n";
            return;
        }
        if (t.kid.empty()) {
            std::snprintf(buf, sizeof buf, " %.6e }\n", double(t.vavg));
            out += buf;
            return;
        }
        --l2s;
        out += '\n';
        for (int i = 0; i < 1 << R; i++) {
            for (int j = R; j--;) bk[j] = bmin[j] + ((i >> j & 1) << l2s);
            print(t.kid[i], bk, l2s, out);
        }
        ++l2s;
        for (int j = log2g - l2s; j--;) out += "    ";
        out += "}\n";
    }
    std::string run(double pct) {
        NaiveNode root;
        const int b0[4] = {0, 0, 0, 0};
        build(root, b0, log2g);
        set_threshold(pct);
        trim(root);
        std::string out;
        print(root, b0, log2g, out);
        return out;
    }
};

}  // namespace

TEST_CASE("tensor_tree: the optimised reducer writes what the literal rule writes") {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<float> u(0, 1);
    std::uniform_int_distribution<int> small(0, 5);
    int cases = 0;
    for (int rank : {3, 4}) {
        for (int log2 = 2; log2 <= (rank == 4 ? 4 : 6); ++log2) {
            for (int kind = 0; kind < 5; ++kind) {
                Grid g(rank, log2);
                const int n = g.res();
                for (std::size_t k = 0; k < g.size(); ++k) {
                    float v = 0;
                    switch (kind) {
                    case 0: v = u(rng); break;                                    // noise
                    case 1: v = u(rng) < 0.02f ? 100 * u(rng) : 0.03f; break;    // sparse peaks
                    case 2: v = float(small(rng)); break;                         // many ties
                    case 3: v = (k / 64) % 3 == 0 ? 0.5f : 0.5f + 1e-4f * u(rng); break;  // near-constant patches
                    case 4: v = u(rng) * u(rng) * u(rng) * 20; break;            // heavy tail
                    }
                    g.data()[k] = v;
                }
                (void)n;
                for (double p : {0.0, 50.0, 90.0, 95.0, 97.5, 99.9}) {
                    Grid copy = g;
                    ReduceConfig cfg;
                    cfg.percentile = p;
                    const std::string fast = encode_tree(TensorTree::build(copy, cfg));
                    Naive naive{g, rank, log2};
                    REQUIRE_MESSAGE(fast == naive.run(p), "rank " << rank << " g " << log2 << " kind " << kind << " t " << p);
                    ++cases;
                }
            }
        }
    }
    CHECK(cases == (5 + 3) * 5 * 6);
}
