#include <doctest/doctest.h>

#include <cmath>

#include <libgen/generate/error_estimate.h>
#include <libgen/trace/incident.h>

using namespace bsdf;

namespace {

// A run of n_in incident x n_out exiting bins, to be given values and variances.
RunTally small_run(int n_in, int n_out, std::uint64_t photons) {
    RunTally r;
    r.n_in = n_in;
    r.n_out = n_out;
    r.trans.assign(std::size_t(n_in) * n_out, 0.0f);
    r.refl = r.trans;
    r.trans_var = r.trans;
    r.refl_var = r.trans;
    r.cells.assign(std::size_t(n_in), CellTally{});
    for (CellTally& c : r.cells) c.photons = photons;
    return r;
}

}  // namespace

TEST_CASE("error_estimate: F_rms is sqrt(sum var) / sqrt(sum F^2) over the bins") {
    RunTally r = small_run(2, 4, 100);
    const float F[8] = {0.1f, 0.2f, 0.0f, 0.3f, 0.4f, 0.0f, 0.1f, 0.2f};
    double f2 = 0, v = 0;
    for (int i = 0; i < 8; ++i) {
        r.trans[i] = F[i];
        r.trans_var[i] = 1e-4f * float(i + 1);
        f2 += double(F[i]) * F[i];
        v += double(r.trans_var[i]);
    }
    r.cells[0].transmitted_error = 0.03;
    r.cells[1].transmitted_error = 0.04;
    const BlockError e = grid_block_error(r, true);
    CHECK(e.f_rms == doctest::Approx(std::sqrt(v / f2)).epsilon(1e-6));
    CHECK(e.leaf_f_rms == e.f_rms);
    CHECK(e.sum_f2 == doctest::Approx(f2).epsilon(1e-6));
    CHECK(e.cell_var[0] == doctest::Approx(1e-4 * (1 + 2 + 3 + 4)).epsilon(1e-5));
    CHECK(e.dh_rms == doctest::Approx(std::sqrt((0.03 * 0.03 + 0.04 * 0.04) / 2)));
    CHECK(e.dh_worst == doctest::Approx(0.04));
    // The bins' variances set the level: halving them halves the variance.
    for (float& x : r.trans_var) x /= 2;
    CHECK(grid_block_error(r, true).f_rms == doctest::Approx(std::sqrt(v / 2 / f2)).epsilon(1e-6));
    CHECK(cell_variance(r, 1, true) == doctest::Approx(1e-4 * (5 + 6 + 7 + 8) / 2).epsilon(1e-5));
}

TEST_CASE("error_estimate: tree leaves average their bins; one-bin leaves give the grid figure") {
    // Rank 4 at 2 x 2 per hemisphere: 4 incident x 4 exiting bins, tally order =
    // grid order.
    RunTally r = small_run(4, 4, 50);
    double f2 = 0, v = 0, sum = 0;
    for (int i = 0; i < 16; ++i) {
        r.trans[i] = 0.05f * float(1 + i % 3);
        r.trans_var[i] = 2e-5f * float(1 + i % 5);
        f2 += double(r.trans[i]) * r.trans[i];
        v += r.trans_var[i];
        sum += r.trans[i];
    }
    BlockError e = grid_block_error(r, true);
    Grid g(4, 1);
    for (std::size_t i = 0; i < g.size(); ++i) g.data()[i] = r.trans[i];
    set_leaf_errors(e, r, TensorTree::from_grid(g), 1);
    CHECK(e.leaf_f_rms == doctest::Approx(e.f_rms).epsilon(1e-6));
    // One leaf for everything: m = mean, var_L = sum var / 16^2, and
    // leaf F_rms = sqrt(16 var_L) / sqrt(16 m^2).
    set_leaf_errors(e, r, TensorTree::constant(4, float(sum / 16)), 1);
    const double m = sum / 16, varl = v / 256;
    CHECK(e.leaf_f_rms == doctest::Approx(std::sqrt(varl) / m).epsilon(1e-6));
    double cv = 0;
    for (double x : e.cell_var) cv += x;
    CHECK(cv == doctest::Approx(16 * varl).epsilon(1e-6));
    // Its tree error adds the spread it hides, unbiased:
    // E = sum (F - m)^2 - (15/16) sum var + sum var / 16.
    double ss = 0;
    for (int i = 0; i < 16; ++i) ss += std::pow(r.trans[i] - m, 2);
    const double err = ss - (1 - 1.0 / 16) * v + v / 16;
    CHECK(e.tree_error == doctest::Approx(std::sqrt(err / (16 * m * m))).epsilon(1e-6));
    CHECK(e.tree_error > e.leaf_f_rms);
    // What a second run's tree differs by: the leaves' noise and half the spread.
    CHECK(e.tree_f_rms() ==
          doctest::Approx(std::sqrt((e.leaf_f_rms * e.leaf_f_rms + err / (16 * m * m)) / 2)).epsilon(1e-6));
    CHECK(e.tree_f_rms() > e.leaf_f_rms);
    CHECK(e.tree_f_rms() < e.tree_error);
    // One-bin leaves: no spread, the tree error is the grid figure.
    set_leaf_errors(e, r, TensorTree::from_grid(g), 1);
    CHECK(e.tree_error == doctest::Approx(e.f_rms).epsilon(1e-6));
    // A flat grid: the spread estimate is below 0 by the noise; the tree error is
    // then the leaves' noise alone (never below it).
    for (int i = 0; i < 16; ++i) r.trans[i] = 0.1f;
    set_leaf_errors(e, r, TensorTree::constant(4, 0.1f), 1);
    CHECK(e.tree_error == doctest::Approx(e.leaf_f_rms).epsilon(1e-9));
}


TEST_CASE("error_estimate: a reciprocity-averaged tree's leaves hold a quarter of each pair's variance") {
    // Rank 4 at 2 x 2: cell (i0, i1, i2, i3) pairs with (1-i2, 1-i3, 1-i0, 1-i1).
    RunTally r = small_run(4, 4, 50);
    for (int i = 0; i < 16; ++i) {
        r.trans[i] = 0.1f * float(1 + i);
        r.trans_var[i] = 1e-4f * float(1 + (i * 7) % 5);
    }
    BlockError e = grid_block_error(r, true);
    Grid g(4, 1);
    for (std::size_t i = 0; i < g.size(); ++i) g.data()[i] = r.trans[i];
    set_leaf_errors(e, r, TensorTree::from_grid(g), 1, true);
    double num = 0, den = 0;
    for (int i = 0; i < 16; ++i) {
        const int c0 = i >> 3, c1 = (i >> 2) & 1, c2 = (i >> 1) & 1, c3 = i & 1;
        const int p = ((1 - c2) << 3) | ((1 - c3) << 2) | ((1 - c0) << 1) | (1 - c1);
        const double f = p == i ? r.trans[i] : 0.5 * (double(r.trans[i]) + r.trans[p]);
        const double v = p == i ? r.trans_var[i] : 0.25 * (double(r.trans_var[i]) + r.trans_var[p]);
        num += v;
        den += f * f;
    }
    CHECK(e.leaf_f_rms == doctest::Approx(std::sqrt(num / den)).epsilon(1e-6));
    set_leaf_errors(e, r, TensorTree::from_grid(g), 1, false);
    CHECK(e.leaf_f_rms == doctest::Approx(grid_block_error(r, true).f_rms).epsilon(1e-6));
}
