// generate()'s steps 4b to 6 (round_plan.h).
#include "round_plan.h"

#include <algorithm>
#include <cmath>

#include <libgen/generate/error_estimate.h>

#include "cell_tracer.h"  // kReplicates

namespace bsdf::detail {

namespace {

// Per-photon variance of the mean of a cell's T (or R) account.
double account_variance(double mean, double mean_sq, std::uint64_t n) {
    return n > 1 ? std::max(0.0, mean_sq - mean * mean) / double(n - 1) : 0.0;
}

}  // namespace

// Step 4b, the cells' dh errors: per-photon variances scaled by the run's ratio of
// the replicates' variance to the per-photon one (after every round; idempotent).
void calibrate_errors(RunTally& run) {
    for (int k = 0; k < 2; ++k) {
        const bool t = k == 0;
        double rep = 0, pp = 0;
        for (const CellTally& c : run.cells) {
            if (c.photons == 0) continue;
            const double n = double(c.photons);
            rep += (t ? c.dh_t_rep : c.dh_r_rep) / (n * n);
            pp += account_variance(t ? c.account.transmitted : c.account.reflected, t ? c.t2 : c.r2, c.photons);
        }
        const double scale = rep > 0 && pp > 0 ? rep / pp : 1.0;
        for (CellTally& c : run.cells) {
            const double v =
                scale * account_variance(t ? c.account.transmitted : c.account.reflected, t ? c.t2 : c.r2, c.photons);
            (t ? c.transmitted_error : c.reflected_error) = std::sqrt(v);
        }
    }
}

// Step 5 (target runs), the next round: photons per cell of every run, or all zero
// when the estimates meet the target or the cap leaves nothing.
//
// Cell b of run r has, per block k of its run, the variance of its current mean
// cv_kb (BlockError::cell_var) over n_b photons, and its future photons a
// per-photon variance s_kb and a cost c_b (Future). With n'_b photons the block's
// numerator becomes sum_b (n_b^2 cv_kb + (n'_b - n_b) s_kb) / n'_b^2. The counts
// are n'_b = max(n_b, lambda a_b), a_b = sqrt(sum_k s_kb / (t^2 sum_f2_k) / c_b)
// (Neyman allocation with costs, across all cells of all runs), lambda the least
// value for which every block's predicted estimate is at most kSafety t. A round at
// most multiplies the photons by kGrowth (the estimates of a small first round
// are noisy), and never passes the cap.
constexpr double kGrowth = 8;
// The planned estimate's margin below the target: the last round's estimate
// lands within about 0.5 % of its plan on the grey blinds (0.0148 for 0.01478),
// and a miss costs a small extra round. 0.97 spent 3 % more photons.
constexpr double kSafety = 0.985;

// Forgets a cell's tallies (its means, variances and account), as if it had not
// been traced.
void reset_cell(RunTally& run, int b) {
    for (std::vector<float>* a : {&run.trans, &run.refl, &run.trans_x, &run.trans_z, &run.refl_x, &run.refl_z,
                                  &run.trans_var, &run.refl_var})
        if (!a->empty()) std::fill(a->begin() + std::ptrdiff_t(run.index(b, 0)), a->begin() + std::ptrdiff_t(run.index(b + 1, 0)), 0.0f);
    run.cells[b] = CellTally{};
}

std::vector<std::vector<std::uint64_t>> next_round(const std::vector<BlockError>& errors,
                                                   const std::vector<RunTally>& runs,
                                                   const std::vector<std::vector<Future>>& future, double target,
                                                   std::uint64_t done, std::uint64_t cap) {
    std::vector<std::vector<std::uint64_t>> add(runs.size());
    std::vector<std::vector<double>> share(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
        add[r].assign(runs[r].cells.size(), 0);
        share[r].assign(runs[r].cells.size(), 0.0);
    }
    auto run_of = [&](const BlockError& e) {
        for (std::size_t r = 0; r < runs.size(); ++r)
            if (runs[r].side == e.side) return r;
        return runs.size();
    };
    // The blocks' multipliers (KKT of: least cost with every block within the
    // target): a block well below the target must not draw photons, so each
    // starts at 1 / (t^2 sum_f2) and is scaled by (its predicted ratio / kSafety)^2
    // after each solve, which leaves the binding blocks and fades the others.
    std::vector<double> mu(errors.size(), 0.0);
    for (std::size_t k = 0; k < errors.size(); ++k)
        if (errors[k].sum_f2 > 0) mu[k] = 1 / (target * target * errors[k].sum_f2);
    auto set_shares = [&] {
        for (auto& v : share) std::fill(v.begin(), v.end(), 0.0);
        for (std::size_t k = 0; k < errors.size(); ++k) {
            const BlockError& e = errors[k];
            const std::size_t r = run_of(e);
            if (r == runs.size() || !(mu[k] > 0)) continue;
            for (std::size_t b = 0; b < share[r].size(); ++b)
                share[r][b] += mu[k] * future[r][b].var[e.transmission ? 0 : 1];
        }
        for (std::size_t r = 0; r < runs.size(); ++r)
            for (std::size_t b = 0; b < share[r].size(); ++b)
                share[r][b] = std::sqrt(share[r][b] / future[r][b].cost);
    };
    auto counts = [&](double lambda, std::size_t r, std::size_t b) {
        const double n = double(runs[r].cells[b].photons);
        return std::max(n, std::ceil(lambda * share[r][b]));
    };
    auto ratio = [&](double lambda, const BlockError& e) {
        const std::size_t r = run_of(e);
        if (r == runs.size() || !(e.sum_f2 > 0)) return 0.0;
        double num = 0;
        for (std::size_t b = 0; b < e.cell_var.size() && b < share[r].size(); ++b) {
            if (!future[r][b].traced) continue;
            const double n = double(runs[r].cells[b].photons), m = counts(lambda, r, b);
            const double sv = future[r][b].var[e.transmission ? 0 : 1];
            if (m == 0) {  // a cell started afresh and given nothing: unknown
                if (sv > 0) return 1e30;
                continue;
            }
            num += (n * n * (n > 0 ? e.cell_var[b] : 0.0) + (m - n) * sv) / (m * m);
        }
        return std::sqrt(num / e.sum_f2) / target;
    };
    auto worst = [&](double lambda) {
        double w = 0;
        for (const BlockError& e : errors) w = std::max(w, ratio(lambda, e));
        return w;
    };
    auto total = [&](double lambda) {
        double t = 0;
        for (std::size_t r = 0; r < runs.size(); ++r)
            for (std::size_t b = 0; b < share[r].size(); ++b) t += counts(lambda, r, b);
        return t;
    };
    auto solve = [&] {  // the least lambda that meets every block
        double hi = 1;
        while (worst(hi) > kSafety && hi < 1e30) hi *= 2;
        double lo = 0;
        for (int it = 0; it < 100; ++it) {
            const double mid = (lo + hi) / 2;
            (worst(mid) > kSafety ? lo : hi) = mid;
        }
        return hi;
    };
    double lambda = 0;
    for (int it = 0; it < 8; ++it) {
        set_shares();
        lambda = solve();
        for (std::size_t k = 0; k < errors.size(); ++k) {
            const double q = ratio(lambda, errors[k]) / kSafety;
            mu[k] *= q * q;
        }
    }
    // Growth and cap: the largest lambda whose total stays within both.
    const double limit = std::min(kGrowth * double(done), cap > 0 ? double(done) + double(cap) : 1e300);
    if (total(lambda) > limit) {
        double a = 0, z = lambda;
        for (int it = 0; it < 100; ++it) {
            const double mid = (a + z) / 2;
            (total(mid) > limit ? z : a) = mid;
        }
        lambda = a;
    }
    for (std::size_t r = 0; r < runs.size(); ++r)
        for (std::size_t b = 0; b < share[r].size(); ++b) {
            if (!future[r][b].traced) continue;  // not traced (only_cells)
            // At most 10^9 photons per cell and round (the permutation is 32-bit);
            // whole multiples of the replicates (rounded down: the cap holds), so
            // that each gets its share.
            std::uint64_t a = std::uint64_t(counts(lambda, r, b)) - runs[r].cells[b].photons;
            a = a / kReplicates * kReplicates;
            add[r][b] = std::min<std::uint64_t>(a, 1000000000);
        }
    return add;
}

// Step 6 (target runs, after round 0), each cell's split count for the rounds to
// come. A photon's per-photon variance in a block is its children's share W (the
// variance among a photon's own children, BatchTally::within_t) plus the rest B,
// which more children do not lower: with K' children instead of K it is B + W K/K'.
// Its cost in ray queries is 2 + (rays - 2) K'/K (a photon's own ray and overhead,
// then about one ray per child). The count of the ladder that minimises
// sum_k (variance / (t^2 sum_f2_k)) x cost over the blocks above the target, the
// cost of the cell's share of the target under Neyman allocation, is chosen; the
// Future it gives feeds next_round.
constexpr int kSplitLadder[] = {4, 8, 16, 32, 64, 128, 256};

void choose_splits(const std::vector<BlockError>& errors, const std::vector<RunTally>& runs,
                   const std::vector<std::vector<RoundZero>>& zero, int base, double target,
                   std::vector<std::vector<int>>& split, std::vector<std::vector<Future>>& future) {
    for (std::size_t r = 0; r < runs.size(); ++r)
        for (std::size_t b = 0; b < runs[r].cells.size(); ++b) {
            const CellTally& c = runs[r].cells[b];
            if (c.photons == 0) continue;
            const double n = double(c.photons);
            const double rays = double(zero[r][b].rays) / n;
            // Per block of this run: its weight, the per-photon variance and its
            // children's share (the share measured on the full grid).
            double weight[2] = {0, 0}, var[2] = {0, 0}, share[2] = {0, 0};
            for (const BlockError& e : errors) {
                if (e.side != runs[r].side || !(e.sum_f2 > 0) || b >= e.cell_var.size()) continue;
                const int k = e.transmission ? 0 : 1;
                // Only the blocks above the target will draw photons (next_round).
                weight[k] = e.leaf_f_rms > target ? 1 / (target * target * e.sum_f2) : 0.0;
                var[k] = e.cell_var[b] * n;
                const double grid = cell_variance(runs[r], int(b), e.transmission) * n;  // per photon, all bins
                share[k] = grid > 0 ? std::clamp(zero[r][b].within[k] / n / grid, 0.0, 1.0) : 0.0;
            }
            // The cell's round-0 count: the configured one, or the coverage count
            // (coverage_split), which also stays the least it may take.
            const int k0 = split[r][b];
            double best = -1;
            int chosen = k0;
            for (int K : kSplitLadder) {
                if (k0 > base && K < k0) continue;
                const double f = double(k0) / K;
                double v = 0;
                for (int k = 0; k < 2; ++k) v += weight[k] * var[k] * ((1 - share[k]) + share[k] * f);
                const double cost = 2 + std::max(0.0, rays - 2) / f;
                if (best < 0 || v * cost < best) { best = v * cost; chosen = K; }
            }
            split[r][b] = chosen;
            const double f = double(k0) / chosen;
            Future& fu = future[r][b];
            fu.cost = 2 + std::max(0.0, rays - 2) / f;
            for (int k = 0; k < 2; ++k) fu.var[k] = var[k] * ((1 - share[k]) + share[k] * f);
        }
}

}  // namespace bsdf::detail
