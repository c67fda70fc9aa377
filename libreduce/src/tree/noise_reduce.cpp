// The noise-aware reduction (noise_reduce.h).
//
// Passes, as TensorTree::build's Builder (tensor_tree.cpp) makes them:
//  1. both grids are validated (and averaged for reciprocity when asked);
//  2. statistics bottom up: the level-1 blocks are decided straight from the
//     grids while their level-2 parent is formed (only a merged flag per block
//     is kept: 1/2^R byte per cell), levels 2..g keep their sums and a flag per
//     node (1/4^R of the cells); with an automatic size penalty this pass runs
//     once per penalty tried (a bisection over the ladder: 4 or 5 passes);
//  3. the tree: the nodes at a fixed depth D (K^D of them) are the parallel
//     jobs. Each job first counts the nodes and values of its subtree; the top
//     of the tree is then laid out depth first, exactly as TensorTree::build's
//     assemble() lays it out, which gives every job the offsets where its
//     subtree goes; the jobs then write their subtrees there in parallel. The
//     tree is allocated once, at its final size.
// Every mean is the double sum of its 2^R children in child order divided by
// 2^R, whatever the thread count; the error sums are per job, added in layout
// order.
#include <libreduce/tree/noise_reduce.h>

#include "level2_sweep.h"
#include "noise_blocks.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

namespace {

// A node's statistics: the mean of its cells, the variance of that mean, the
// sums the merge decision needs, and the least expected squared error of its
// subtree (best).
struct Stat {
    double mean = 0;
    double var = 0;   // variance of the mean
    double sv2 = 0;   // sum of the cells' squared values
    double svar = 0;  // sum of the cells' variances (unreached cells: their floors, empty_floor)
    double sreal = 0; // the same without the floors (the noise in the observed spread)
    double best = 0;  // cost of the subtree as built: its expected squared error (summed over
                      // the cells) plus lambda per stored value
    double err = 0;   // its expected squared error alone
    // NoiseReduceConfig::fill_unreached: unreached cells (value and variance 0,
    // floored) in the subtree, and the leaves of value 0 over such cells that
    // the subtree as built stores (holes).
    std::uint32_t unreached = 0, holes = 0;
};

// The statistics of K children (cells or nodes, each of `cells` cells) and
// whether they merge: the node as one leaf has expected squared error
//     E_leaf = SS + svar / n,  SS = sum v^2 - n m^2 - (1 - 1/n) sreal
// (SS estimates the true spread of the cells about their mean without bias:
// sum (v - m)^2 holds (1 - 1/n) sreal of noise), against the children's own best.
// An unreached cell's floor (empty_floor) is its uncertainty, in svar, but not
// noise in the observed spread (its 0 did not scatter), so not in sreal: a
// region of unreached cells merges at a positive expected error, never a
// negative one that would hide structure elsewhere.
//
// With `fill` (NoiseReduceConfig::fill_unreached), children that store a hole
// merge whenever the merged leaf's mean is above 0: the node's holes are then
// gone, and a hole propagates up only from a region that no photon reached.
bool combine(const Stat* c, int K, double cells, double lambda, bool fill, Stat& out) {
    out = Stat{};
    double s = 0, children = 0, children_err = 0;
    std::uint32_t holes = 0;
    for (int k = 0; k < K; ++k) {
        out.unreached += c[k].unreached;
        holes += c[k].holes;
        s += c[k].mean;
        out.var += c[k].var;
        out.sv2 += c[k].sv2;
        out.svar += c[k].svar;
        out.sreal += c[k].sreal;
        children += c[k].best;
        children_err += c[k].err;
    }
    out.mean = s / K;
    out.var /= double(K) * K;
    const double n = cells * K;
    const double leaf = out.sv2 - n * out.mean * out.mean - (1 - 1 / n) * out.sreal + out.svar / n;
    const std::uint32_t leaf_holes = out.mean == 0 && out.unreached > 0 ? 1 : 0;
    const bool merge = (fill && holes > 0 && leaf_holes == 0) || leaf + lambda <= children;
    out.best = merge ? leaf + lambda : children;
    out.err = merge ? leaf : children_err;
    out.holes = merge ? leaf_holes : holes;
    return merge;
}

// A cell as a Stat: its own value, error var (floored), real variance vr.
Stat cell_stat(double x, double v, double vr, double lambda) {
    Stat c;
    c.mean = x;
    c.var = v;
    c.sv2 = x * x;
    c.svar = v;
    c.sreal = vr;
    c.best = v + lambda;
    c.err = v;
    c.unreached = c.holes = x == 0 && vr == 0 && v > 0 ? 1 : 0;
    return c;
}

// The level-1 decision from the K cells of a block.
bool test_group(const double* x, const double* v, const double* vr, int K, double lambda, bool fill, Stat& out) {
    Stat c[16];
    for (int k = 0; k < K; ++k) c[k] = cell_stat(x[k], v[k], vr[k], lambda);
    return combine(c, K, 1.0, lambda, fill, out);
}

// Cell access by level-1 blocks (noise_blocks.h).
using tree_internal::Blocks;

// Sums of leaf_rel_rms and the zero count, per job.
struct ErrorSums {
    double err2 = 0;  // sum_L |L| var_L
    double sig2 = 0;  // sum_L |L| m_L^2
    std::uint64_t zeros = 0;
    void add(double cells, double mean, double var, float stored) {
        err2 += cells * var;
        sig2 += cells * mean * mean;
        zeros += stored == 0.0f;
    }
    void add(const ErrorSums& o) {
        err2 += o.err2;
        sig2 += o.sig2;
        zeros += o.zeros;
    }
};

class NoiseBuilder {
public:
    NoiseBuilder(const Grid& values, const Grid& variances, bool average, std::vector<float> floor = {},
                 bool fill = false)
        : val_(values), var_(variances), cells_(values), average_(average), R_(values.rank()), K_(1 << values.rank()),
          g_(values.log2_res()), stats_(std::size_t(g_) + 1), merged_(std::size_t(g_) + 1), floor_(std::move(floor)),
          fill_(fill && !floor_.empty()) {
        for (int l = 1; l <= g_; ++l) {
            const std::size_t count = std::size_t(1) << (std::size_t(g_ - l) * std::size_t(R_));
            merged_[l].assign(count, 0);
            if (l >= 2) stats_[l].resize(count);
        }
    }

    // Pass 2: the merge decisions of every level.
    void compute() {
        if (g_ == 1) {  // the root is a level-1 block
            const int b[4] = {0, 0, 0, 0};
            Stat s;
            merged_[1][0] = block_stat(b, s);
            root_ = s;
            if (R_ == 3) {  // the block holds dead cells: never one leaf
                merged_[1][0] = 0;
                root_.err = s.svar;
                root_.best = s.svar + lambda_ * K_;
            }
            return;
        }
        // Level 2 from the grids, one task per level-2 cell of the first R-2
        // (incident) dimensions, sweeping the exiting dimensions in memory
        // order (as tensor_tree.cpp's Builder::compute_all).
        const int n2 = cells_.res() >> 2;
        tbb::parallel_for(std::size_t(0), level2_tasks(R_, n2),
                          [&](std::size_t t) { for_each_level2_box(t, R_, n2, [&](const int* b) { level2(b); }); });
        for (int l = 3; l <= g_; ++l) {
            tbb::parallel_for(std::size_t(0), stats_[l].size(), [&](std::size_t idx) {
                int b[4];
                cells_.box(idx, l, b);
                Stat c[16];
                for (int k = 0; k < K_; ++k) {
                    int cb[4];
                    cells_.child(b, l, k, cb);
                    c[k] = stats_[l - 1][cells_.index(cb, l - 1)];
                }
                merged_[l][idx] = combine(c, K_, std::ldexp(1.0, R_ * (l - 1)), lambda_, fill_, stats_[l][idx]);
            });
        }
        root_ = stats_[g_][0];
        if (R_ == 3) {
            // Rank 3: only the root spans the live and the dead half (dimension 0
            // splits at N/2 there); it stays a branch.
            merged_[g_][0] = 0;
            root_.err = root_.best = 0;
            const int b[4] = {0, 0, 0, 0};
            for (int k = 0; k < K_; ++k) {
                int cb[4];
                cells_.child(b, g_, k, cb);
                Stat c;
                if (g_ - 1 >= 2) c = stats_[g_ - 1][cells_.index(cb, g_ - 1)];
                else block_stat(cb, c);
                root_.err += c.err;
                root_.best += c.best;
            }
        }
    }

    // Pass 3: the tree and its error sums.
    const Stat& root() const { return root_; }
    void set_lambda(double l) { lambda_ = l; }

    NoiseTree assemble() const {
        const int D = std::min(g_ - 1, R_ == 4 ? 2 : 3);  // K^D jobs: 256 (rank 4) or 512 (rank 3)
        const int L = g_ - D;                              // the jobs' level
        const std::size_t njobs = std::size_t(1) << (std::size_t(D) * std::size_t(R_));
        std::vector<Job> jobs(njobs);
        tbb::parallel_for(std::size_t(0), njobs, [&](std::size_t j) {
            int b[4];
            cells_.box(j, L, b);
            count(b, L, jobs[j].nodes, jobs[j].values);
        });
        // The top of the tree, twice: once to give the jobs their offsets and
        // the tree its size, once to write the top nodes into it.
        std::vector<std::size_t> order;  // the jobs reached, in layout order
        std::uint64_t nnodes = 1, nvalues = 0;
        ErrorSums top;
        const int root[4] = {0, 0, 0, 0};
        plan(nullptr, jobs, order, 0, root, g_, D, nnodes, nvalues, top);
        if (nnodes > std::numeric_limits<std::uint32_t>::max() || nvalues > std::numeric_limits<std::uint32_t>::max())
            throw UsageError("noise-aware reduction: the tree has more than 2^32 nodes or values");
        NoiseTree out;
        out.tree = TensorTree(R_);
        out.tree.nodes().resize(nnodes);
        out.tree.values().resize(nvalues);
        order.clear();
        nnodes = 1, nvalues = 0;
        top = ErrorSums{};
        plan(&out.tree, jobs, order, 0, root, g_, D, nnodes, nvalues, top);
        tbb::parallel_for(std::size_t(0), order.size(), [&](std::size_t i) {
            Job& job = jobs[order[i]];
            int b[4];
            cells_.box(order[i], L, b);
            std::uint64_t ncur = job.node_offset, vcur = job.value_offset;
            write(out.tree, job.slot, b, L, ncur, vcur, job.sums);
        });
        ErrorSums total = top;
        for (std::size_t j : order) total.add(jobs[j].sums);
        out.leaves = nvalues;
        out.zero_values = total.zeros;
        out.leaf_rel_rms = total.sig2 > 0 ? std::sqrt(total.err2) / std::sqrt(total.sig2) : 0.0;
        return out;
    }

private:
    struct Job {
        std::uint64_t nodes = 0, values = 0;  // of the subtree below the job's own node
        std::uint32_t slot = 0;
        std::uint64_t node_offset = 0, value_offset = 0;
        ErrorSums sums;
    };

    // The variance of cell c as read with the floor: a cell of value 0 and
    // variance 0 takes its row's.
    float floored_var(const int* c) const {
        const float v = var_.at(c);
        if (v > 0 || val_.at(c) != 0) return v;
        const std::size_t row = R_ == 4 ? std::size_t(c[0]) * std::size_t(cells_.res()) + std::size_t(c[1])
                                        : std::size_t(c[0]);
        return floor_[row];
    }
    // The variances v of the level-1 block at b (child or leaf order, as loaded,
    // averaged or not) with NoiseReduceConfig::empty_floor applied.
    template <class T>
    void apply_floor(const int* b, T* v, bool leaf) const {
        if (floor_.empty()) return;
        const int N = cells_.res();
        for (int k = 0; k < K_; ++k) {
            if (!average_ && v[k] > 0) continue;
            int c[4] = {0, 0, 0, 0};
            for (int d = 0; d < R_; ++d) c[d] = b[d] + cells_.bit(k, d, leaf);
            if (R_ == 3 && c[0] >= N / 2) continue;  // dead: stays 0
            if (!average_) {
                v[k] = T(floored_var(c));
                continue;
            }
            int p[4];
            reciprocal_cell(R_, N, c, p);
            if (p[0] == c[0] && p[1] == c[1] && p[2] == c[2] && p[3] == c[3]) v[k] = T(floored_var(c));
            else v[k] = T(0.25f * (floored_var(c) + floored_var(p)));
        }
    }

    // The level-1 block at b: its statistics and whether it merges.
    bool block_stat(const int* b, Stat& s) const {
        double x[16], v[16];
        if (average_) {
            cells_.load_averaged(val_, b, x, false, 0.5f);
            cells_.load_averaged(var_, b, v, false, 0.25f);
        } else {
            cells_.load(val_, b, x);
            cells_.load(var_, b, v);
        }
        double vf[16];
        std::copy(v, v + K_, vf);
        apply_floor(b, vf, false);
        return test_group(x, vf, v, K_, lambda_, fill_, s);
    }

    void level2(const int* b) {
        Stat c[16];
        for (int k = 0; k < K_; ++k) {
            int cb[4];
            cells_.child(b, 2, k, cb);
            merged_[1][cells_.index(cb, 1)] = block_stat(cb, c[k]);
        }
        const std::size_t idx = cells_.index(b, 2);
        merged_[2][idx] = combine(c, K_, double(K_), lambda_, fill_, stats_[2][idx]);
    }

    bool merged(const int* b, int l) const { return merged_[l][cells_.index(b, l)] != 0; }
    Stat stat(const int* b, int l) const {
        if (l >= 2) return stats_[l][cells_.index(b, l)];
        Stat s;
        block_stat(b, s);
        return s;
    }

    void count(const int* b, int l, std::uint64_t& nodes, std::uint64_t& values) const {
        if (merged(b, l)) {
            ++values;
        } else if (l == 1) {
            values += std::uint64_t(K_);
        } else {
            nodes += std::uint64_t(K_);
            for (int c = 0; c < K_; ++c) {
                int cb[4];
                cells_.child(b, l, c, cb);
                count(cb, l - 1, nodes, values);
            }
        }
    }

    // A merged node as a one-value leaf, or an unmerged level-1 block as a 2^R
    // block, into `slot`; the values at vcur.
    void write_leaf(TensorTree& t, std::uint32_t slot, const int* b, int l, std::uint64_t& vcur,
                    ErrorSums& sums) const {
        auto& nodes = t.nodes();
        auto& values = t.values();
        if (merged(b, l)) {
            const Stat s = stat(b, l);
            const float f = float(s.mean);
            nodes[slot] = {std::uint32_t(vcur), 0};
            values[vcur++] = f;
            sums.add(std::ldexp(1.0, R_ * l), s.mean, s.var, f);
            return;
        }
        float x[16], v[16];
        if (average_) {
            cells_.load_averaged(val_, b, x, true, 0.5f);
            cells_.load_averaged(var_, b, v, true, 0.25f);
        } else {
            cells_.load(val_, b, x, true);
            cells_.load(var_, b, v, true);
        }
        apply_floor(b, v, true);
        nodes[slot] = {std::uint32_t(vcur), 1};
        for (int k = 0; k < K_; ++k) {
            values[vcur + std::uint64_t(k)] = x[k];
            sums.add(1.0, double(x[k]), double(v[k]), x[k]);
        }
        vcur += std::uint64_t(K_);
    }

    // TensorTree::build's assemble(): a branch's children are allocated
    // together, then filled depth first.
    void write(TensorTree& t, std::uint32_t slot, const int* b, int l, std::uint64_t& ncur, std::uint64_t& vcur,
               ErrorSums& sums) const {
        if (l == 1 || merged(b, l)) {
            write_leaf(t, slot, b, l, vcur, sums);
            return;
        }
        const std::uint64_t first = ncur;
        ncur += std::uint64_t(K_);
        t.nodes()[slot] = {std::uint32_t(first), -1};
        for (int c = 0; c < K_; ++c) {
            int cb[4];
            cells_.child(b, l, c, cb);
            write(t, std::uint32_t(first + std::uint64_t(c)), cb, l - 1, ncur, vcur, sums);
        }
    }

    // The same walk above depth D; a node at depth D is a job, which takes its
    // counted share of the nodes and values. With t == nullptr only the
    // offsets are computed.
    void plan(TensorTree* t, std::vector<Job>& jobs, std::vector<std::size_t>& order, std::uint32_t slot,
              const int* b, int l, int depth, std::uint64_t& ncur, std::uint64_t& vcur, ErrorSums& sums) const {
        if (depth == 0) {
            const std::size_t j = cells_.index(b, l);
            Job& job = jobs[j];
            job.slot = slot;
            job.node_offset = ncur;
            job.value_offset = vcur;
            ncur += job.nodes;
            vcur += job.values;
            order.push_back(j);
            return;
        }
        if (merged(b, l)) {  // l >= 2 here
            if (t) write_leaf(*t, slot, b, l, vcur, sums);
            else ++vcur;
            return;
        }
        const std::uint64_t first = ncur;
        ncur += std::uint64_t(K_);
        if (t) t->nodes()[slot] = {std::uint32_t(first), -1};
        for (int c = 0; c < K_; ++c) {
            int cb[4];
            cells_.child(b, l, c, cb);
            plan(t, jobs, order, std::uint32_t(first + std::uint64_t(c)), cb, l - 1, depth - 1, ncur, vcur, sums);
        }
    }

    const Grid& val_;
    const Grid& var_;
    Blocks cells_;
    bool average_;  // reciprocity averaging, on the fly
    int R_, K_, g_;
    double lambda_ = 0;      // cost of one stored value, in squared error
    Stat root_;
    std::vector<std::vector<Stat>> stats_;            // levels 2..g
    std::vector<std::vector<std::uint8_t>> merged_;   // levels 1..g
    std::vector<float> floor_;  // per incident row (empty_floor), or empty
    bool fill_ = false;         // NoiseReduceConfig::fill_unreached
};

// The first stored value that is negative, NaN or infinite, or size() if none.
std::size_t first_invalid(const Grid& g) {
    constexpr std::size_t kChunk = std::size_t(1) << 16;
    const std::size_t n = g.size();
    const std::size_t nchunk = (n + kChunk - 1) / kChunk;
    std::vector<std::size_t> first(nchunk, n);
    const float* p = g.data();
    tbb::parallel_for(std::size_t(0), nchunk, [&](std::size_t c) {
        const std::size_t end = std::min(n, (c + 1) * kChunk);
        for (std::size_t i = c * kChunk; i < end; ++i)
            if (!(p[i] >= 0.0f && p[i] <= std::numeric_limits<float>::max())) {
                first[c] = i;
                return;
            }
    });
    for (std::size_t f : first)
        if (f < n) return f;
    return n;
}

void check_values(const Grid& g, const char* what) {
    const std::size_t i = first_invalid(g);
    if (i == g.size()) return;
    char v[32];
    std::snprintf(v, sizeof v, "%g", double(g.data()[i]));
    throw std::invalid_argument(std::string("noise-aware reduction: ") + what + " " + std::to_string(i + 1) + " is " +
                                v + " (must be finite and >= 0)");
}


}  // namespace

namespace {

// NoiseReduceConfig::empty_floor's variance per incident row: q^2, q the median
// over the row's reached cells of variance / value (about the mean weight of a
// cell's ends over the photons: the median is a typical reached cell's), 0 for a
// row without values. A row is a run of N^2 cells in memory (the last two
// dimensions vary fastest). Tried on the grey blinds, -t4 6 -c 2000 (BENCHMARKS.md):
// the least q keeps 17,501 zeros in R, the median 11,485, 100 x the least's
// square 124 at 2 % more tree error.
std::vector<float> empty_floors(const Grid& values, const Grid& variances) {
    const std::size_t n = std::size_t(values.res()), cells = n * n;
    const std::size_t rows = values.size() / cells;
    std::vector<float> floor(rows, 0.0f);
    tbb::parallel_for(std::size_t(0), rows, [&](std::size_t r) {
        const float* x = values.data() + r * cells;
        const float* v = variances.data() + r * cells;
        std::vector<float> qs;
        for (std::size_t i = 0; i < cells; ++i)
            if (x[i] > 0 && v[i] > 0) qs.push_back(v[i] / x[i]);
        if (qs.empty()) return;
        const auto mid = qs.begin() + std::ptrdiff_t((qs.size() - 1) / 2);
        std::nth_element(qs.begin(), mid, qs.end());
        floor[r] = float(double(*mid) * *mid);
    });
    return floor;
}

}  // namespace

NoiseTree reduce_noise_aware(const Grid& values, const Grid& variances, const NoiseReduceConfig& config) {
    if (values.size() == 0 || variances.size() == 0)
        throw std::invalid_argument("noise-aware reduction: empty grid");
    if (values.rank() != variances.rank() || values.log2_res() != variances.log2_res())
        throw std::invalid_argument("noise-aware reduction: the variance grid (rank " +
                                    std::to_string(variances.rank()) + ", log2 " +
                                    std::to_string(variances.log2_res()) + ") does not match the value grid (rank " +
                                    std::to_string(values.rank()) + ", log2 " + std::to_string(values.log2_res()) +
                                    ")");
    if (!(config.tolerance >= 0) || !std::isfinite(config.tolerance))
        throw std::invalid_argument("noise-aware reduction: the tolerance must be a finite number >= 0, not " +
                                    std::to_string(config.tolerance));
    if (std::isnan(config.size_penalty) || std::isinf(config.size_penalty))
        throw std::invalid_argument("noise-aware reduction: the size penalty must be finite, not " +
                                    std::to_string(config.size_penalty));
    tbb::task_arena arena(config.threads > 0 ? config.threads : tbb::task_arena::automatic);
    NoiseTree out;
    arena.execute([&] {
        // The grids are only read (averaging happens as cells are loaded), so
        // they may be views of the caller's data.
        const Grid& vals = values;
        const Grid& vars = variances;
        check_values(vals, "value");
        check_values(vars, "variance");
        // The mean cell variance (after averaging: each pair keeps half its sum, a
        // cell that is its own reciprocal all of its variance).
        double mean_var = 0;
        {
            const float* v = vars.data();
            for (std::size_t i = 0; i < vars.size(); ++i) mean_var += v[i];
            if (config.reciprocity_average) {
                mean_var *= 0.5;
                const int S = vars.res();
                if (vars.rank() == 4)
                    for (int ix = 0; ix < S; ++ix)
                        for (int iy = 0; iy < S; ++iy) {
                            const int c[4] = {ix, iy, S - 1 - ix, S - 1 - iy};
                            mean_var += 0.5 * vars.at(c);
                        }
            }
            mean_var /= double(vars.size());
        }
        NoiseBuilder builder(vals, vars, config.reciprocity_average,
                             config.empty_floor ? empty_floors(vals, vars) : std::vector<float>{},
                             config.fill_unreached);
        auto error_at = [&](double alpha) {
            builder.set_lambda(alpha * mean_var);
            builder.compute();
            return builder.root().err;
        };
        double alpha = config.size_penalty;
        if (alpha < 0) {
            // The largest penalty of the ladder whose tree's estimated squared error is
            // within (1 + tolerance)^2 of the least achievable (penalty 0); the
            // estimate grows with the penalty, so a bisection over the ladder finds it.
            // The estimate is unbiased, so it can be 0 or below for a grid its tree
            // explains within the noise: the base is then one cell's mean variance.
            static constexpr double kLadder[] = {0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100};
            const double limit =
                std::max(error_at(0), mean_var) * (1 + config.tolerance) * (1 + config.tolerance);
            int lo = 0, hi = int(std::size(kLadder)) - 1;  // kLadder[lo] passes
            if (error_at(kLadder[hi]) <= limit) {
                lo = hi;
            } else {
                while (hi - lo > 1) {
                    const int mid = (lo + hi) / 2;
                    (error_at(kLadder[mid]) <= limit ? lo : hi) = mid;
                }
            }
            alpha = kLadder[lo];
        }
        error_at(alpha);
        out = builder.assemble();
        const Stat& root = builder.root();
        out.size_penalty = alpha;
        out.estimated_rel_error = root.sv2 > 0 ? std::sqrt(std::max(0.0, root.err) / root.sv2) : 0.0;
    });
    return out;
}

}  // namespace bsdf
