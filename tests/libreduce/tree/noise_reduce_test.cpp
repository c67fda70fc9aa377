#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

#include "noise_reduce_helpers.h"

using namespace bsdf;
using namespace noise_reduce_test;

TEST_CASE("noise_reduce: a constant with noise becomes one leaf at the mean") {
    const double c = 2.0;
    Grid v(4, 3), var(4, 3);
    Gauss gauss(7);
    double sum = 0, sum_var = 0;
    std::size_t k = 0;
    for_each_cell(v, [&](const int* cell) {
        const double sd = 0.05 * double(1 + k++ % 3);
        v.ref(cell) = float(c + sd * gauss());
        var.ref(cell) = float(sd * sd);
        sum += v.at(cell);
        sum_var += var.at(cell);
    });
    const double N = double(v.size()), mean = sum / N;
    const Grid v0 = v, var0 = var;
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    REQUIRE(t.tree.nodes().size() == 1);
    CHECK(t.tree.nodes()[0].log2_res == 0);
    CHECK(t.leaves == 1);
    CHECK(t.zero_values == 0);
    CHECK(t.size_penalty == 0.0);
    const double sd_mean = std::sqrt(sum_var) / N;
    CHECK(std::fabs(t.tree.values()[0] - c) < 4 * sd_mean);
    CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-6));
    // One leaf of N cells: sqrt(N var_L) / sqrt(N m^2) with var_L = sum var / N^2.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(sum_var) / N / mean).epsilon(1e-9));
    // The estimated error of one leaf is E_leaf over the sum of squares; its
    // spread term estimates 0 (the true function is flat), so it is far below
    // the noise of the unmerged grid, sum var.
    const int lo[4] = {0, 0, 0, 0};
    const double e = leaf_error(v0, var0, lo, v0.res());
    CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e, v0)).epsilon(1e-9));
    CHECK(std::fabs(e - sum_var / N) < 0.1 * sum_var);
    CHECK(t.estimated_rel_error < 0.3 * std::sqrt(sum_var / sum_squares(v0)));
}

TEST_CASE("noise_reduce: noise of exactly its variance leaves only the noise of the mean") {
    // A checkerboard c +- d with cell variances s = d^2 N / (N - 1): the
    // observed spread N d^2 is exactly the (1 - 1/N) sum s that noise makes,
    // so E_leaf = sum s / N and estimated_rel_error = sqrt(s / sum v^2).
    const double c = 3.0, d = 0.0625;
    Grid v(4, 3), var(4, 3);
    const double N = double(v.size()), s = d * d * N / (N - 1);
    for_each_cell(v, [&](const int* cell) {
        v.ref(cell) = float((cell[0] + cell[1] + cell[2] + cell[3]) % 2 ? c + d : c - d);
        var.ref(cell) = float(s);
    });
    const double sv2 = sum_squares(v);
    CHECK(sv2 == N * (c * c + d * d));
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    REQUIRE(t.leaves == 1);
    CHECK(t.tree.values()[0] == float(c));
    CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(s / sv2)).epsilon(1e-5));
    // ... which is about leaf_rel_rms = sqrt(N s / N^2) / c = sqrt(s / N) / c.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(s / N) / c).epsilon(1e-6));
    CHECK(t.estimated_rel_error == doctest::Approx(t.leaf_rel_rms).epsilon(1e-3));
}

TEST_CASE("noise_reduce: a block merges exactly when E_leaf <= sum s") {
    // One 2^4 block (g = 1, the root) of hand-made values with unequal
    // variances t * w_c: E_leaf(t) = SS - (15/16) t W + t W / 16 against the
    // cells' t W, so it merges for t >= t* = 16 SS / (30 W), SS = sum (v - m)^2.
    const float vals[16] = {1.0f, 1.5f, 0.75f, 1.25f, 1.0f, 0.5f, 1.5f, 1.0f,
                            1.25f, 0.75f, 1.0f, 1.0f, 1.5f, 0.5f, 1.25f, 1.0f};
    double mean = 0, W = 0;
    for (float x : vals) mean += x / 16.0;
    double ss = 0;
    for (float x : vals) ss += (x - mean) * (x - mean);
    auto weight = [](int k) { return 1.0 + k / 8.0; };
    for (int k = 0; k < 16; ++k) W += weight(k);
    const double tstar = 16 * ss / (30 * W);
    for (const double penalty : {0.0, 1.0}) {
        // With a penalty lambda = penalty * mean variance (= t W / 16 here) the
        // merge saves 15 lambda: E_leaf + lambda <= t W + 16 lambda.
        const double ts = penalty == 0 ? tstar : 16 * ss / ((30 + 15 * penalty) * W);
        for (const double f : {0.999, 1.001}) {
            CAPTURE(penalty);
            CAPTURE(f);
            Grid g(4, 1), var(4, 1);
            for (int k = 0; k < 16; ++k) g.data()[k] = vals[k], var.data()[k] = float(f * ts * weight(k));
            const int lo[4] = {0, 0, 0, 0};
            const double e = leaf_error(g, var, lo, 2), cells = sum_of(var), lambda = penalty * cells / 16;
            CHECK((e + lambda <= cells + 16 * lambda) == (f > 1));  // both sides, from the definition
            const Grid g0 = g, var0 = var;
            const NoiseTree t = reduce_noise_aware(g, var, conf(penalty));
            CHECK(t.size_penalty == penalty);
            REQUIRE(t.tree.nodes().size() == 1);
            if (f > 1) {
                CHECK(t.tree.nodes()[0].log2_res == 0);
                CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-7));
                CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e, g0)).epsilon(1e-6));
            } else {
                CHECK(t.tree.nodes()[0].log2_res == 1);
                CHECK(t.leaves == 16);
                CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(cells / sum_squares(g0))).epsilon(1e-6));
            }
        }
    }
    // The same block inside a grid of noise-free zeros (g = 2): the block
    // decides as alone (its mean is far from the zeros, so the root stays a
    // branch); the penalty's unit is the mean variance of the whole grid.
    for (const double f : {0.999, 1.001}) {
        CAPTURE(f);
        Grid g(4, 2), var(4, 2);
        const int at[4] = {2, 0, 2, 2};  // root child 1 + 4 + 8 = 13
        int k = 0;
        for_each_in_box(4, at, 2, [&](const int* c) {
            // leaf order (dimension 0 slowest) = stored order within the block
            g.ref(c) = vals[k];
            var.ref(c) = float(f * tstar * weight(k));
            ++k;
        });
        const NoiseTree t = reduce_noise_aware(g, var, conf(0));
        REQUIRE(t.tree.nodes()[0].is_branch());
        const auto& node = t.tree.nodes()[t.tree.nodes()[0].first + 13];
        CHECK(node.log2_res == (f > 1 ? 0 : 1));
        CHECK(t.leaves == (f > 1 ? 16 : 15 + 16));
        CHECK(t.zero_values == 15);
    }
}

TEST_CASE("noise_reduce: a node of flat blocks merges exactly when its E_leaf <= its children's") {
    // g = 2, rank 4: 16 blocks, each a constant a_k, variance t per cell. Each
    // block has E = -(15/16) 16 t + t = -14 t < 16 t and merges; the root's
    // E_leaf = 16 sum (a_k - a)^2 - (255/256) 256 t + t against 16 (-14 t):
    // it merges for t >= 16 sum (a_k - a)^2 / 30.
    double a[16], mean = 0;
    for (int k = 0; k < 16; ++k) mean += (a[k] = 1 + 0.125 * ((k * 7) % 5)) / 16;
    double between = 0;
    for (double x : a) between += 16 * (x - mean) * (x - mean);
    const double tstar = between / 30;
    for (const double f : {0.999, 1.001}) {
        CAPTURE(f);
        Grid g(4, 2), var(4, 2);
        for (int k = 0; k < 16; ++k) {
            int lo[4];
            for (int d = 0; d < 4; ++d) lo[d] = ((k >> d) & 1) * 2;
            for_each_in_box(4, lo, 2, [&](const int* c) {
                g.ref(c) = float(a[k]);
                var.ref(c) = float(f * tstar);
            });
        }
        // Both sides of the decision from the definition.
        const int root[4] = {0, 0, 0, 0};
        double children = 0;
        for (int k = 0; k < 16; ++k) {
            int lo[4];
            for (int d = 0; d < 4; ++d) lo[d] = ((k >> d) & 1) * 2;
            const double e = leaf_error(g, var, lo, 2);
            CHECK(e == doctest::Approx(-14 * f * tstar).epsilon(1e-6));
            children += e;
        }
        const double e_root = leaf_error(g, var, root, 4);
        CHECK((e_root <= children) == (f > 1));
        const Grid g0 = g;
        const NoiseTree t = reduce_noise_aware(g, var, conf(0));
        if (f > 1) {
            REQUIRE(t.leaves == 1);
            CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-7));
            CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e_root, g0)).epsilon(1e-6));
        } else {
            // The root is a branch of 16 one-value leaves; its error, the sum of
            // the blocks' (negative: their spread is below the noise), reads 0.
            REQUIRE(t.tree.nodes()[0].is_branch());
            CHECK(t.leaves == 16);
            CHECK(count_leaves(t.tree, 0) == 16);
            CHECK(t.tree.values()[5] == float(a[5]));
            CHECK(t.estimated_rel_error == 0.0);
        }
    }
}

TEST_CASE("noise_reduce: never merges across a step of 100 sigma") {
    Grid v(4, 3), var(4, 3);
    Gauss gauss(11);
    const double sd = 0.01;
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = float((c[2] < 3 ? 1.0 : 2.0) + sd * gauss());  // the step inside a level-1 block
        var.ref(c) = float(sd * sd);
    });
    const Grid orig = v, vorig = var;
    for (const NoiseReduceConfig& k : {conf(0), conf(100), automatic(10)}) {
        Grid w = orig, wv = vorig;
        const NoiseTree t = reduce_noise_aware(w, wv, k);
        CAPTURE(t.size_penalty);
        int straddling = 0;
        t.tree.for_each_cell([&](const TreeCell& cell) {
            const double a = cell.lo[2] * 8, b = (cell.lo[2] + cell.edge) * 8;
            straddling += a < 3 && b > 3;
        });
        CHECK(straddling == 0);
        // The flat parts do merge: far fewer values than cells.
        CHECK(t.leaves < orig.size() / 2);
        for_each_cell(orig, [&](const int* c) {
            const double side = c[2] < 3 ? 1.0 : 2.0;
            CHECK(std::fabs(at_cell(t.tree, c, 8) - side) < 5 * sd);
        });
    }
}

TEST_CASE("noise_reduce: noise-free zeros and floored zeros are one zero leaf") {
    for (const float floor : {0.0f, 1e-6f})
        for (const NoiseReduceConfig& k : {conf(0), conf(5), automatic()}) {
            CAPTURE(floor);
            Grid v(4, 3), var(4, 3);
            for (std::size_t i = 0; i < var.size(); ++i) var.data()[i] = floor;
            const NoiseTree t = reduce_noise_aware(v, var, k);
            CHECK(encode_tree(t.tree) == "{ 0.000000e+00 }\n");
            CHECK(t.leaves == 1);
            CHECK(t.zero_values == 1);
            CHECK(t.leaf_rel_rms == 0.0);
            CHECK(t.estimated_rel_error == 0.0);
        }
}

TEST_CASE("noise_reduce: an isolated cell merges with noise-free zeros while x^2 <= 2 s") {
    // g = 1: one cell of value x and variance s, 15 zeros of variance 0:
    // E_leaf = (15/16)(x^2 - s) + s/16 against s, so the block merges for
    // x^2 <= 2 s; at x^2 = s, E_leaf = s/16 = x^2/16.
    const double s = 0.25;
    for (const double r : {1.0, 1.99, 2.01, 100.0}) {  // x^2 / s
        CAPTURE(r);
        Grid v(4, 1), var(4, 1);
        const double x = std::sqrt(r * s);
        v.data()[6] = float(x);
        var.data()[6] = float(s);
        const int lo[4] = {0, 0, 0, 0};
        const double e = leaf_error(v, var, lo, 2);
        const double x2 = double(float(x)) * float(x);
        CHECK(e == doctest::Approx(15.0 / 16 * (x2 - s) + s / 16).epsilon(1e-9));
        CHECK((e <= s) == (r < 2));
        const NoiseTree t = reduce_noise_aware(v, var, conf(0));
        REQUIRE(t.tree.nodes().size() == 1);
        if (r < 2) {
            CHECK(t.tree.nodes()[0].log2_res == 0);
            CHECK(t.tree.values()[0] == doctest::Approx(x / 16).epsilon(1e-7));
            CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(e / x2)).epsilon(1e-6));
            CHECK(t.zero_values == 0);
        } else {
            CHECK(t.tree.nodes()[0].log2_res == 1);
            CHECK(t.tree.values()[6] == float(x));
            CHECK(t.zero_values == 15);
            CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(s / x2)).epsilon(1e-6));
        }
        if (r == 1.0) CHECK(e == doctest::Approx(x2 / 16).epsilon(1e-6));
    }
    // g = 2: every level has the same boundary, so at x^2 = s all 256 cells are
    // one leaf of x / 256; far above it the zero blocks still merge around the
    // cell's own block.
    for (const double r : {1.0, 100.0}) {
        Grid v(4, 2), var(4, 2);
        const int c[4] = {1, 2, 3, 0};
        const double x = std::sqrt(r * s);
        v.ref(c) = float(x);
        var.ref(c) = float(s);
        const NoiseTree t = reduce_noise_aware(v, var, conf(0));
        if (r == 1.0) {
            REQUIRE(t.leaves == 1);
            CHECK(t.tree.values()[0] == doctest::Approx(x / 256).epsilon(1e-7));
        } else {
            CHECK(t.leaves == 15 + 16);
            CHECK(t.zero_values == 15 + 15);
            CHECK(at_cell(t.tree, c, 4) == float(x));
        }
    }
}

TEST_CASE("noise_reduce: empty_floor reads unreached cells with their row's one-end variance") {
    // g = 1, rank 4: rows are the 4 incident cells (c0, c1), 4 exiting cells each.
    // One cell holds one end of weight w (value w, variance w^2: var / value = w,
    // the row's median); the 3 empty cells of its row read variance w^2 with the
    // floor, the 12 of the
    // empty rows stay noise-free. The block merges either way (x^2 <= 2 s); its
    // leaf's noise is sqrt(sum var) / 16 against the mean w / 16: leaf_rel_rms 1
    // without the floor, sqrt(4) = 2 with it.
    const double w = 0.01;
    Grid v(4, 1), var(4, 1);
    const int c[4] = {0, 0, 1, 1};
    v.ref(c) = float(w);
    var.ref(c) = float(w * w);
    NoiseReduceConfig off = conf(0), on = conf(0);
    on.empty_floor = true;
    const NoiseTree without = reduce_noise_aware(v, var, off), with = reduce_noise_aware(v, var, on);
    REQUIRE(without.leaves == 1);
    REQUIRE(with.leaves == 1);
    CHECK(without.leaf_rel_rms == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(with.leaf_rel_rms == doctest::Approx(2.0).epsilon(1e-6));
    // The floors are the empty cells' uncertainty, not noise in the observed
    // spread: E_leaf = [(15/16) w^2 - (15/16) w^2] + sum(var) / 16, so the
    // estimated error is sqrt(1/16) = 0.25 without them and sqrt(4/16) = 0.5 with
    // them (taken as noise in the spread it would go below 0).
    CHECK(without.estimated_rel_error == doctest::Approx(0.25).epsilon(1e-6));
    CHECK(with.estimated_rel_error == doctest::Approx(0.5).epsilon(1e-6));
    // The floor never touches reached cells: a grid without empty cells gives the
    // same tree and estimates either way.
    std::mt19937 rng(5);
    Grid full(4, 2), fvar(4, 2);
    for (std::size_t i = 0; i < full.size(); ++i) {
        const int k = 1 + int(rng() % 6);
        full.data()[i] = float(k * w);
        fvar.data()[i] = float(k * w * w);
    }
    const NoiseTree a = reduce_noise_aware(full, fvar, automatic()), b2 = reduce_noise_aware(full, fvar, [] {
        NoiseReduceConfig k = automatic();
        k.empty_floor = true;
        return k;
    }());
    CHECK(encode_tree(a.tree) == encode_tree(b2.tree));
    CHECK(a.leaf_rel_rms == b2.leaf_rel_rms);
    // Dense rows (40 ends of weight w a cell) with one empty cell each: a 0 that
    // far below its neighbours' noise is structure, and stays.
    Grid dense(4, 2), dvar(4, 2);
    for (std::size_t i = 0; i < dense.size(); ++i) {
        const bool empty = i % 16 == 5;
        dense.data()[i] = empty ? 0.0f : float(40 * w);
        dvar.data()[i] = empty ? 0.0f : float(40 * w * w);
    }
    CHECK(reduce_noise_aware(dense, dvar, on).zero_values == 16);
}

TEST_CASE("noise_reduce: checkerboard counts around their mean are one leaf") {
    // Counts of 0 or 2 photons around a mean of 1, variance 4 each.
    Grid v(4, 2), var(4, 2);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = (c[0] + c[1] + c[2] + c[3]) % 2 ? 2.0f : 0.0f;
        var.ref(c) = 4.0f;
    });
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    CHECK(encode_tree(t.tree) == "{ 1.000000e+00 }\n");
    CHECK(t.zero_values == 0);
    // One leaf of 256 cells: sqrt(256 * 4 / 256) / sqrt(256 * 1).
    CHECK(t.leaf_rel_rms == doctest::Approx(2.0 / 16));
    // E_leaf = 256 - (255/256) 1024 + 1024/256 < 0: the estimate reads 0.
    CHECK(t.estimated_rel_error == 0.0);
}

TEST_CASE("noise_reduce: noise-free distinct values are kept") {
    // Variance 0 everywhere: every merge of unequal values costs its spread,
    // so the tree is the grid itself, and its estimated error 0.
    Grid v(4, 3), var(4, 3);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> uni(1.0f, 2.0f);
    for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = uni(rng);
    const Grid v0 = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    CHECK(t.leaves == v.size());
    CHECK(t.estimated_rel_error == 0.0);
    CHECK(t.leaf_rel_rms == 0.0);
    const Grid back = t.tree.to_grid(3);
    int differ = 0;
    for (std::size_t i = 0; i < v0.size(); ++i) differ += back.data()[i] != v0.data()[i];
    CHECK(differ == 0);
}
