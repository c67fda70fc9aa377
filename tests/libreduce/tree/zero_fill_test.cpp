#include <doctest/doctest.h>

#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/zero_fill.h>

using namespace bsdf;

namespace {

// A rank-4 tree of a 4^4 grid: a root branch over 16 level-1 blocks (2^4 values each).
TensorTree blocks_tree(const std::vector<float>& values) {
    TensorTree t(4);
    t.nodes().push_back({1, -1});
    for (int c = 0; c < 16; ++c) t.nodes().push_back({std::uint32_t(16 * c), 1});
    t.values() = values;
    return t;
}

}  // namespace

TEST_CASE("fill_zero_leaves: a block holding a 0 becomes its mean; the rest stays as it is") {
    std::vector<float> v(256);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 1.0f + float(i % 7);
    v[16 * 3 + 5] = 0;  // block 3 holds one zero
    const TensorTree t = blocks_tree(v);
    const ZeroFill f = fill_zero_leaves(t);
    CHECK(f.filled == 1);
    CHECK(f.zeros_left == 0);
    double mean = 0;
    for (int k = 0; k < 16; ++k) mean += v[16 * 3 + k];
    mean /= 16;
    const auto& n = f.tree.nodes();
    REQUIRE(n.size() == 17);
    CHECK(n[4].log2_res == 0);
    CHECK(f.tree.values()[n[4].first] == doctest::Approx(mean).epsilon(1e-6));
    // The other blocks keep their values, in place order.
    for (int c : {0, 2, 15}) {
        REQUIRE(n[1 + c].log2_res == 1);
        for (int k = 0; k < 16; ++k) CHECK(f.tree.values()[n[1 + c].first + k] == v[16 * c + k]);
    }
    // The function is unchanged wherever there was no zero, and its integral too.
    const Grid a = t.to_grid(2), b = f.tree.to_grid(2);
    double sa = 0, sb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sa += a.data()[i], sb += b.data()[i];
    CHECK(sb == doctest::Approx(sa).epsilon(1e-6));
    CHECK(tree_floor(f.tree).zeros == 0);
    CHECK(tree_floor(t).zeros == 1);
    CHECK(tree_floor(t).least == 0);
}

TEST_CASE("fill_zero_leaves: an all-zero block merges with its siblings at the next level; an all-zero tree stays") {
    std::vector<float> v(256, 2.0f);
    for (int k = 0; k < 16; ++k) v[16 * 7 + k] = 0;  // block 7 is all zeros (its mean is 0)
    const ZeroFill f = fill_zero_leaves(blocks_tree(v));
    REQUIRE(f.tree.nodes().size() == 1);  // the root became one leaf
    CHECK(f.tree.values()[0] == doctest::Approx(2.0 * 15 / 16));
    CHECK(f.filled == 1);

    const ZeroFill z = fill_zero_leaves(blocks_tree(std::vector<float>(256, 0.0f)));
    CHECK(z.filled == 0);
    CHECK(z.zeros_left == 256);
    CHECK(z.tree == blocks_tree(std::vector<float>(256, 0.0f)));
}

TEST_CASE("fill_zero_leaves: rank 3 never averages the dead half in") {
    // A rank-3 root over 8 level-1 blocks; children with bit 0 set are the dead half.
    TensorTree t(3);
    t.nodes().push_back({1, -1});
    std::vector<float> v(64, 0.0f);
    for (int c = 0; c < 8; ++c) {
        t.nodes().push_back({std::uint32_t(8 * c), 1});
        if ((c & 1) == 0)
            for (int k = 0; k < 8; ++k) v[8 * c + k] = 3.0f;
    }
    v[8 * 2 + 1] = 0;
    t.values() = v;
    const ZeroFill f = fill_zero_leaves(t);
    CHECK(f.filled == 1);
    CHECK(f.zeros_left == 0);  // the dead half's zeros are not counted
    const auto& n = f.tree.nodes();
    REQUIRE(n[0].is_branch());
    CHECK(n[3].log2_res == 0);
    CHECK(f.tree.values()[n[3].first] == doctest::Approx(3.0 * 7 / 8));
    CHECK(n[2].log2_res == 1);  // a dead block keeps its zeros
    CHECK(tree_floor(f.tree).least == doctest::Approx(3.0 * 7 / 8));
}

TEST_CASE("noise rule: fill_unreached stores no 0 over an unreached cell; without it the 0 stays") {
    // A grid with structure (a ramp, which the rule keeps unmerged) and one
    // unreached cell (value 0, variance 0).
    Grid values(4, 2), vars(4, 2);
    for (std::size_t i = 0; i < values.size(); ++i) {
        values.data()[i] = 1.0f + 10.0f * float(i % 16);
        vars.data()[i] = 1e-4f;
    }
    values.data()[37] = 0;
    vars.data()[37] = 0;
    NoiseReduceConfig c;
    c.empty_floor = true;
    const NoiseTree kept = reduce_noise_aware(values, vars, c);
    CHECK(kept.zero_values == 1);
    c.fill_unreached = true;
    const NoiseTree filled = reduce_noise_aware(values, vars, c);
    CHECK(filled.zero_values == 0);
    CHECK(tree_floor(filled.tree).least > 0);
    // A cell of value 0 with a variance (reached, its paths cancelled to 0) is data.
    vars.data()[37] = 1e-4f;
    CHECK(reduce_noise_aware(values, vars, c).zero_values == 1);
}
