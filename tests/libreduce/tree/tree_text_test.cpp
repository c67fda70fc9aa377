#include <doctest/doctest.h>

#include <cstdio>
#include <random>

#include <libreduce/tree/tree_text.h>

#include "test_util.h"

using namespace bsdf;

namespace {

std::string print(const char* fmt, double v) {
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return b;
}

}  // namespace

TEST_CASE("tree_text: number formats are printf's (rttree-reduce.md §7)") {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> e(-6, 3);
    for (int k = 0; k < 20000; ++k) {
        const float v = float(std::pow(10.0, e(rng)));
        TensorTree leaf(4);
        leaf.nodes().push_back({0, 1});
        leaf.values().assign(16, v);
        const std::string s = encode_tree(leaf);
        const std::string want = (v >= 0.001 && v < 10) ? print("%.7f", v) : print("%.3e", v);
        REQUIRE(s.substr(2, want.size()) == want);
        REQUIRE(encode_tree(TensorTree::constant(4, v)) == "{ " + print("%.6e", v) + " }\n");
    }
    // Boundaries of the two formats.
    TensorTree leaf(3);
    leaf.nodes().push_back({0, 1});
    leaf.values() = {0.001f, 0.000999f, 9.9999999f, 10.0f, 0.0f, 5.093f, 1e-30f, 3e30f};
    CHECK(encode_tree(leaf) ==
          "{ 0.0010000 9.990e-04 1.000e+01 1.000e+01 0.000e+00 5.0929999 1.000e-30 3.000e+30 }\n");
}

TEST_CASE("tree_text: decode(encode(tree)) gives the printed values everywhere") {
    Grid g = testing::grid_from_text(3, 3, testing::regression_input());
    ReduceConfig cfg;
    const TensorTree t = TensorTree::build(g, cfg);
    const std::string text = encode_tree(t);
    const TensorTree d = decode_tree(text, 3);
    CHECK(d.nodes() == t.nodes());
    for (std::size_t k = 0; k < t.values().size(); ++k)  // "%.6e" of 25.078125 is 2.507812e+01
        CHECK(d.values()[k] == doctest::Approx(t.values()[k]).epsilon(5e-7));
    CHECK(encode_tree(d) == text);

    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 30);
    Grid h(4, 4);
    for (std::size_t k = 0; k < h.size(); ++k) h.data()[k] = u(rng) * u(rng) / 30;
    const TensorTree th = TensorTree::build(h, cfg);
    const std::string th_text = encode_tree(th);
    const TensorTree dh = decode_tree(th_text, 4);
    CHECK(encode_tree(dh) == th_text);  // idempotent
    REQUIRE(dh.nodes() == th.nodes());
    for (std::size_t k = 0; k < th.values().size(); ++k) {
        const float a = th.values()[k], b = dh.values()[k];
        // %.7f keeps 5e-8 absolute; %.3e and %.6e keep 5e-4 and 5e-7 relative.
        CHECK(std::abs(a - b) <= std::max(6e-8, 5.1e-4 * a));
    }
}

TEST_CASE("tree_text: decodes other tools' encodings") {
    // Commas, compact spacing, a 256-value leaf (resolution 4) beside branches.
    std::string text = "{{1,2,3,4,5,6,7,8},{0.5}, {1e0 2E0 3 4 5 6 7 8},\n{0},{0},{0},{0},{\n";
    for (int k = 0; k < 512; ++k) text += std::to_string(k) + (k % 2 ? "," : " ");
    text += "}},";
    const TensorTree t = decode_tree(text, 3);
    CHECK(t.nodes().size() == 9);
    CHECK(t.lookup(TreePoint{0.1, 0.1, 0.1}) == 1.0f);
    CHECK(t.lookup(TreePoint{0.1, 0.1, 0.3}) == 2.0f);   // dimension 2 fastest inside a leaf
    CHECK(t.lookup(TreePoint{0.3, 0.1, 0.1}) == 5.0f);   // dimension 0 slowest
    CHECK(t.lookup(TreePoint{0.7, 0.2, 0.2}) == 0.5f);   // child 1: upper half of dimension 0
    CHECK(t.lookup(TreePoint{0.2, 0.7, 0.2}) == 1.0f);   // child 2: dimension 1
    // child 7 = upper half in every dimension, an 8^3 leaf
    CHECK(t.lookup(TreePoint{0.5 + 0.5 / 16, 0.5 + 0.5 / 16, 0.5 + 3.5 / 16}) == 3.0f);
    CHECK(t.lookup(TreePoint{0.5 + 1.5 / 16, 0.5 + 0.5 / 16, 0.5 + 0.5 / 16}) == 64.0f);
    CHECK(t.min_cell_edge() == doctest::Approx(1.0 / 16));
    CHECK(decode_tree("{ -0 }", 4).values()[0] == 0.0f);
}

TEST_CASE("tree_text: malformed trees are errors with the line") {
    auto err = [](const std::string& text, int rank) -> std::string {
        try {
            decode_tree(text, rank, FileLoc{"f.xml", 10});
        } catch (const InputError& e) {
            return e.what();
        }
        return "no error";
    };
    CHECK(err("{ 1 2 3 }", 4) == "f.xml:10: leaf has 3 values; a rank-4 leaf needs 2^(4k) values (1, 16, 256, ...)");
    CHECK(err("{\n{1}\n{2}\n}", 3) == "f.xml:13: branch has 2 children; rank 3 needs 8");
    CHECK(err("{ {1} {1} {1} {1} {1} {1} {1} {1} {1} }", 3) == "f.xml:10: branch has more than 8 children");
    CHECK(err("{ 1 2 ", 4) == "f.xml:10: unexpected end of tensor tree (missing '}')");
    CHECK(err("{ 1 } }", 4) == "f.xml:10: extra characters after the tensor tree");
    CHECK(err("{ 1 x2 }", 4) == "f.xml:10: 'x2' is not a number");
    CHECK(err("", 4) == "f.xml:10: empty tensor tree data");
    CHECK(err("{ 1 {2} }", 4) == "f.xml:10: child node mixed with values in a leaf");
    CHECK(err("{ nan }", 4) == "f.xml:10: value 'nan' is not finite");
    CHECK(err("{\n1 2 3 4\n5 -6 7 8 9 1 2 3 4 5 6 7 }", 4) == "f.xml:12: negative value -6 in tree");
    CHECK(err("{ 1e39 }", 4) == "f.xml:10: value '1e39' is not finite");  // beyond float range
}

TEST_CASE("tree_text: printing a reduction equals printing the stored tree") {
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(0, 1);
    for (int rank : {3, 4}) {
        for (double p : {0.0, 50.0, 90.0, 99.0}) {
            Grid g(rank, rank == 4 ? 4 : 5);
            for (std::size_t k = 0; k < g.size(); ++k) g.data()[k] = u(rng) < 0.1f ? 20 * u(rng) : 0.05f * u(rng);
            ReduceConfig cfg;
            cfg.percentile = p;
            Grid copy = g;
            const std::string stored = encode_tree(TensorTree::build(copy, cfg));
            const Reduction r(g, cfg);
            char* buf = nullptr;
            std::size_t len = 0;
            std::FILE* f = open_memstream(&buf, &len);
            write_reduced_tree(f, r);
            std::fclose(f);
            CHECK(std::string(buf, len) == stored);
            std::free(buf);
        }
    }
}
