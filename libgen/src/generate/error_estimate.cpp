#include <libgen/generate/error_estimate.h>

#include <algorithm>
#include <cmath>

namespace bsdf {

namespace {

const std::vector<float>& values_of(const RunTally& run, bool transmission) {
    return transmission ? run.trans : run.refl;
}
const std::vector<float>& variances_of(const RunTally& run, bool transmission) {
    return transmission ? run.trans_var : run.refl_var;
}

// dh errors: the cells' standard errors of T or R (their per-photon moments).
void set_dh(BlockError& e, const RunTally& run) {
    double s2 = 0;
    for (const CellTally& c : run.cells) {
        const double d = e.transmission ? c.transmitted_error : c.reflected_error;
        s2 += d * d;
        e.dh_worst = std::max(e.dh_worst, d);
    }
    e.dh_rms = run.cells.empty() ? 0 : std::sqrt(s2 / double(run.cells.size()));
}

}  // namespace

double cell_variance(const RunTally& run, int b, bool transmission) {
    const std::vector<float>& V = variances_of(run, transmission);
    if (V.empty()) return 0;
    double v = 0;
    for (int j = 0; j < run.n_out; ++j) v += V[run.index(b, j)];
    return v;
}

BlockError grid_block_error(const RunTally& run, bool transmission) {
    BlockError e;
    e.side = run.side;
    e.transmission = transmission;
    const std::vector<float>& F = values_of(run, transmission);
    e.cell_var.assign(std::size_t(run.n_in), 0.0);
    double num = 0;
    for (int b = 0; b < run.n_in; ++b) {
        double f2 = 0;
        for (int j = 0; j < run.n_out; ++j) {
            const std::size_t i = run.index(b, j);
            f2 += double(F[i]) * F[i];
        }
        const double v = cell_variance(run, b, transmission);
        e.cell_var[std::size_t(b)] = v;
        num += v;
        e.sum_f2 += f2;
    }
    e.f_rms = e.leaf_f_rms = e.tree_error = e.sum_f2 > 0 ? std::sqrt(num / e.sum_f2) : 0;
    set_dh(e, run);
    return e;
}

std::vector<BlockError> grid_block_errors(const GenerateResult& result) {
    std::vector<BlockError> out;
    for (const RunTally& run : result.runs)
        for (bool t : {true, false}) out.push_back(grid_block_error(run, t));
    return out;
}

void set_leaf_errors(BlockError& e, const RunTally& run, const TensorTree& tree, int log2_res, bool averaged) {
    const std::vector<float>& Fraw = values_of(run, e.transmission);
    const std::vector<float>& Vraw = variances_of(run, e.transmission);
    const int R = tree.rank();
    const std::size_t N = std::size_t(1) << log2_res;
    // Reciprocity averaging (grid.h, reciprocal_cell): a cell and its partner both
    // take their mean, with a quarter of their summed variance.
    auto partner = [&](std::size_t i) {
        int c[4] = {0, 0, 0, 0}, p[4];
        for (int d = R - 1; d >= 0; --d, i /= N) c[d] = int(i % N);
        reciprocal_cell(R, int(N), c, p);
        std::size_t j = 0;
        for (int d = 0; d < R; ++d) j = j * N + std::size_t(p[d]);
        return j;
    };
    // Bin i's value and variance as the tree saw them (one partner lookup for both).
    auto load = [&](std::size_t i, double& f, double& v) {
        const std::size_t p = averaged ? partner(i) : i;
        const bool has_var = !Vraw.empty();
        if (p == i) {
            f = Fraw[i];
            v = has_var ? double(Vraw[i]) : 0.0;
        } else {
            f = 0.5 * (double(Fraw[i]) + Fraw[p]);
            v = has_var ? 0.25 * (double(Vraw[i]) + Vraw[p]) : 0.0;
        }
    };
    const std::size_t live = R == 3 ? N / 2 : N;  // rank 3: incident x < 1/2 only (grid.h)
    e.cell_var.assign(std::size_t(run.n_in), 0.0);
    e.sum_f2 = 0;
    double num = 0, err = 0;
    tree.for_each_cell([&](const TreeCell& c) {
        std::size_t lo[4] = {0, 0, 0, 0}, n[4] = {1, 1, 1, 1};
        const std::size_t span = std::max<std::size_t>(1, std::size_t(std::llround(c.edge * double(N))));
        for (int d = 0; d < R; ++d) {
            lo[d] = std::min(N - 1, std::size_t(std::llround(c.lo[d] * double(N))));
            n[d] = std::min(span, N - lo[d]);
        }
        if (lo[0] >= live) return;
        n[0] = std::min(n[0], live - lo[0]);
        // The leaf's bins: index ((i0*N + i1)*N + i2)*N + i3 (rank 3: (i0*N + i1)*N + i2).
        auto each = [&](auto&& fn) {
            for (std::size_t a = lo[0]; a < lo[0] + n[0]; ++a)
                for (std::size_t b = lo[1]; b < lo[1] + n[1]; ++b)
                    for (std::size_t c2 = lo[2]; c2 < lo[2] + n[2]; ++c2) {
                        if (R == 3) { fn((a * N + b) * N + c2); continue; }
                        for (std::size_t d = lo[3]; d < lo[3] + n[3]; ++d) fn(((a * N + b) * N + c2) * N + d);
                    }
        };
        double sum = 0, var = 0, count = 0;
        each([&](std::size_t i) {
            double f, v;
            load(i, f, v);
            sum += f;
            var += v;
            count += 1;
        });
        if (count == 0) return;
        const double m = sum / count;
        e.sum_f2 += count * m * m;
        num += var / count;  // |L| var_L
        // Each bin's share of |L| var_L is var_i / |L|, credited to its incident cell;
        // the spread about the mean, summed in the same pass (two passes: no
        // cancellation in a large leaf of small spread).
        double spread = 0;
        each([&](std::size_t i) {
            double f, v;
            load(i, f, v);
            e.cell_var[i / std::size_t(run.n_out)] += v / count;
            spread += (f - m) * (f - m);
        });
        // E_L: the spread estimate (0 for a one-bin leaf) plus the noise of the mean.
        // Under +a a bin and its reciprocal in one leaf hold one averaged value, so
        // they are not independent there; the estimate takes them as if they were.
        if (count > 1) err += spread - (1 - 1 / count) * var;
        err += var / count;
    });
    e.leaf_f_rms = e.sum_f2 > 0 ? std::sqrt(num / e.sum_f2) : 0;
    e.tree_error = e.sum_f2 > 0 ? std::sqrt(std::max(err, num) / e.sum_f2) : 0;
}

}  // namespace bsdf
