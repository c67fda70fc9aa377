// noise_reduce: the least-cost tree of the rule, and the size penalty (fixed, automatic, threads).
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

TEST_CASE("noise_reduce: the tree is the rule's least-cost tree") {
    // The rule written out in the test (Reference) against the reducer, on
    // noisy grids of both ranks, for fixed and automatic penalties: the same
    // leaf boxes, values and estimated error.
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 4 : 5;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 21);
        for (const double penalty : {0.0, 0.5, 2.0, 20.0, -1.0}) {
            CAPTURE(rank);
            CAPTURE(penalty);
            Grid v = v0, var = var0;
            const NoiseTree t = reduce_noise_aware(v, var, conf(penalty));
            if (penalty >= 0) CHECK(t.size_penalty == penalty);
            double err = 0;
            const std::vector<Box> want = Reference(v0, var0, t.size_penalty).solve(err);
            const std::vector<Box> got = boxes_of(t.tree, v0.res());
            REQUIRE(got.size() == want.size());
            int wrong = 0;
            for (std::size_t i = 0; i < got.size(); ++i)
                wrong += got[i].lo != want[i].lo || got[i].size != want[i].size ||
                         std::fabs(got[i].value - want[i].value) > 1e-6 * (1 + std::fabs(want[i].value));
            CHECK(wrong == 0);
            CHECK(t.estimated_rel_error == doctest::Approx(rel_error(err, v0)).epsilon(1e-6));
            CHECK(t.leaves == t.tree.values().size());
            // Some merging and some detail at every penalty tried.
            CHECK(t.leaves < v0.size() / 2);
            CHECK(count_leaves(t.tree, 0) > 10);
        }
    }
}

TEST_CASE("noise_reduce: a larger size penalty never gives a larger tree or a smaller error") {
    Grid v0(4, 4), var0(4, 4);
    noisy_peak(v0, var0, 13);
    std::uint64_t last_leaves = std::numeric_limits<std::uint64_t>::max();
    double last_err = 0;
    std::uint64_t first_leaves = 0;
    for (const double penalty : {0.0, 0.05, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0, 1000.0}) {
        CAPTURE(penalty);
        Grid v = v0, var = var0;
        const NoiseTree t = reduce_noise_aware(v, var, conf(penalty));
        CHECK(t.size_penalty == penalty);
        CHECK(t.leaves <= last_leaves);
        CHECK(t.estimated_rel_error >= last_err);
        if (penalty == 0) first_leaves = t.leaves;
        if (penalty == 1000) {
            // The penalty does trade error for size.
            CHECK(t.leaves * 4 < first_leaves);
        }
        last_leaves = t.leaves;
        last_err = t.estimated_rel_error;
    }
    Grid v = v0, var = var0;
    const NoiseTree t0 = reduce_noise_aware(v, var, conf(0));
    CHECK(last_err > 1.5 * t0.estimated_rel_error);
}

TEST_CASE("noise_reduce: the automatic penalty is the largest of the ladder within the tolerance") {
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 4 : 5;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 17);
        Grid v = v0, var = var0;
        const NoiseTree t0 = reduce_noise_aware(v, var, conf(0));
        std::uint64_t last_leaves = t0.leaves;
        double last_penalty = -1;
        for (const double tol : {0.0, 0.01, 0.05, 0.2, 1.0, 10.0}) {
            CAPTURE(rank);
            CAPTURE(tol);
            v = v0, var = var0;
            const NoiseTree t = reduce_noise_aware(v, var, automatic(tol));
            CHECK(std::count(std::begin(kLadder), std::end(kLadder), t.size_penalty) == 1);
            CHECK(t.estimated_rel_error <= (1 + tol) * t0.estimated_rel_error * (1 + 1e-12));
            // The largest: the next penalty of the ladder is beyond the tolerance.
            const double* next = std::upper_bound(std::begin(kLadder), std::end(kLadder), t.size_penalty);
            if (next != std::end(kLadder)) {
                v = v0, var = var0;
                const NoiseTree u = reduce_noise_aware(v, var, conf(*next));
                CHECK(u.estimated_rel_error > (1 + tol) * t0.estimated_rel_error);
            }
            // The tree is the one of that penalty given explicitly.
            v = v0, var = var0;
            CHECK(reduce_noise_aware(v, var, conf(t.size_penalty)).tree == t.tree);
            // A larger tolerance: a penalty at least as large, a tree at most as large.
            CHECK(t.size_penalty >= last_penalty);
            CHECK(t.leaves <= last_leaves);
            last_penalty = t.size_penalty;
            last_leaves = t.leaves;
        }
        // The default tolerance (0.02) does shrink the tree of these grids.
        v = v0, var = var0;
        const NoiseTree d = reduce_noise_aware(v, var, NoiseReduceConfig{});
        CHECK(d.size_penalty > 0);
        CHECK(d.leaves < t0.leaves);
        CHECK(d.estimated_rel_error > t0.estimated_rel_error);
    }
}

TEST_CASE("noise_reduce: 1 and 2 threads give the same tree") {
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 5 : 6;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 3);
        for (const double penalty : {0.0, 3.0, -1.0}) {
            CAPTURE(rank);
            CAPTURE(penalty);
            Grid v = v0, var = var0, v2 = v0, var2 = var0;
            const NoiseTree a = reduce_noise_aware(v, var, conf(penalty, 1));
            const NoiseTree b = reduce_noise_aware(v2, var2, conf(penalty, 2));
            CHECK(encode_tree(a.tree) == encode_tree(b.tree));
            CHECK(a.tree == b.tree);
            CHECK(a.leaf_rel_rms == b.leaf_rel_rms);
            CHECK(a.estimated_rel_error == b.estimated_rel_error);
            CHECK(a.size_penalty == b.size_penalty);
            CHECK(a.zero_values == b.zero_values);
            // Both kinds of leaf and branches occur, so the layout is exercised.
            CHECK(count_leaves(a.tree, 0) > 100);
            CHECK(count_leaves(a.tree, 1) > 10);
            CHECK(a.leaves == a.tree.values().size());
            CHECK(a.leaves < v0.size() / 2);
        }
    }
}

