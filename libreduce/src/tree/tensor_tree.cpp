// Tensor trees: rttree_reduce's statistical reduction (spec/rttree-reduce.md
// §5-6), lookup (spec/tensor-tree.md §6) and box averages (§8).
//
// Memory: the reference keeps a statistics node for every 2^R block (about a
// fifth of the grid's bytes for rank 4). Here only nodes at level >= 2 keep their
// statistics (1/256 of the cells for rank 4); the 2^R blocks at the bottom are
// recomputed from the grid when the tree is assembled, which is cheap. The
// float accumulation order of the reference is kept exactly, so the output is
// the same text.
#include <libreduce/tree/tensor_tree.h>

#include "level2_sweep.h"

#include <algorithm>
#include <cassert>
#include <array>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

namespace {

constexpr int kHistLen = 300;
constexpr double kHistMax = 4.0;

struct Stats {
    float vmin, vmax, vavg;
};

inline double measure(const Stats& s) {
    const float diff = s.vmax - s.vmin;  // single precision, as the reference
    return std::sqrt(double(diff) / (std::sqrt(double(s.vavg)) + 0.03));
}

// NaN (an unchecked grid with bad values, see Reduction::has_invalid_values)
// must not index outside the histogram.
inline int hist_bin(double m) { return m >= 0 ? int(std::min(double(kHistLen - 1), 75.0 * m)) : 0; }

// Statistics of the upper levels: for level l >= 2, a row-major array (dimension
// 0 slowest) of the (N >> l)^R nodes. The measure is recomputed from these when
// needed, in the same double arithmetic.
using LevelStats = std::vector<Stats>;

class Builder {
public:
    Builder(const Grid& g) : grid_(g), R_(g.rank()), K_(1 << g.rank()), g_(g.log2_res()), levels_(g.log2_res() + 1) {
        for (int k = 0; k < K_; ++k) {
            offset_[k] = 0;
            for (int d = 0; d < R_; ++d) offset_[k] += ((k >> d) & 1) * g.stride(d);
        }
        for (int l = 2; l <= g_; ++l) levels_[l].resize(std::size_t(1) << (std::size_t(g_ - l) * R_));
    }

    // `bad` collects values that are not finite and >= 0 (NaN, negative,
    // infinite), so a grid read unchecked is validated in this same pass.
    Stats bottom(const int* b) const {
        unsigned bad = 0;
        return bottom(b, bad);
    }
    Stats bottom(const int* b, unsigned& bad) const {
        Stats s{1e20f, 0.0f, 0.0f};
        float sum = 0.0f;
        if (R_ == 3 && b[0] >= grid_.res() / 2) {  // the rank-3 dead half is all zeros
            s.vmin = 0.0f;
            return s;
        }
        std::size_t base = 0;
        for (int d = 0; d < R_; ++d) base += std::size_t(b[d]) * grid_.stride(d);
        const float* v = grid_.data() + base;
        for (int k = K_ - 1; k >= 0; --k) {  // the reference's order, for identical float sums
            const float x = v[offset_[k]];
            bad |= unsigned(!(x >= 0.0f && x <= std::numeric_limits<float>::max()));
            s.vmin = std::min(s.vmin, x);
            s.vmax = std::max(s.vmax, x);
            sum += x;
        }
        s.vavg = sum / float(K_);
        return s;
    }

    std::size_t index(const int* b, int l) const {
        std::size_t idx = 0;
        const int n = grid_.res() >> l;
        for (int d = 0; d < R_; ++d) idx = idx * n + std::size_t(b[d] >> l);
        return idx;
    }

    // Combines the 2^R children of node (b, l), l >= 3, from level l-1, in the
    // reference's order (child k = 2^R-1 down to 0, float sums).
    Stats combine(const int* b, int l) const {
        Stats s{1e20f, 0.0f, 0.0f};
        float sum = 0.0f;
        int cb[4];
        for (int k = K_ - 1; k >= 0; --k) {
            for (int d = 0; d < R_; ++d) cb[d] = b[d] + (((k >> d) & 1) << (l - 1));
            const Stats& cs = levels_[l - 1][index(cb, l - 1)];
            s.vmin = std::min(s.vmin, cs.vmin);
            s.vmax = std::max(s.vmax, cs.vmax);
            sum += cs.vavg;
        }
        s.vavg = sum / float(K_);
        return s;
    }

    // A level-2 node from its 2^R bottom children. The children are computed
    // together, value k of every child before value k-1 (each child still sums
    // its own values in the reference's order k = 2^R-1 .. 0), so that the
    // independent chains of float additions overlap; then the node combines its
    // children in the reference's order.
    Stats level2(const int* b, std::array<std::uint32_t, kHistLen>& hist, unsigned& bad) const {
        float mn[16], mx[16], sm[16];
        const int half = grid_.res() / 2;
        if (R_ == 3 && b[0] < half && b[0] + 4 > half) {
            // Only for g = 2, where the level-2 node is the root and spans the
            // dead half: child by child.
            int cb[4];
            for (int c = 0; c < K_; ++c) {
                for (int d = 0; d < R_; ++d) cb[d] = b[d] + (((c >> d) & 1) << 1);
                const Stats cs = bottom(cb, bad);
                mn[c] = cs.vmin, mx[c] = cs.vmax, sm[c] = cs.vavg * float(K_);
            }
        } else if (R_ == 3 && b[0] >= half) {
            for (int c = 0; c < K_; ++c) mn[c] = mx[c] = sm[c] = 0.0f;  // the dead half
        } else {
            const float* base[16];
            for (int c = 0; c < K_; ++c) {
                std::size_t off = 0;
                for (int d = 0; d < R_; ++d) off += std::size_t(b[d] + (((c >> d) & 1) << 1)) * grid_.stride(d);
                base[c] = grid_.data() + off;
                mn[c] = 1e20f, mx[c] = 0.0f, sm[c] = 0.0f;
            }
            unsigned badv = 0;
            for (int k = K_ - 1; k >= 0; --k) {
                const std::size_t o = offset_[k];
                for (int c = 0; c < K_; ++c) {
                    const float x = base[c][o];
                    badv |= unsigned(!(x >= 0.0f && x <= std::numeric_limits<float>::max()));
                    mn[c] = std::min(mn[c], x);
                    mx[c] = std::max(mx[c], x);
                    sm[c] += x;
                }
            }
            bad |= badv;
        }
        Stats s{1e20f, 0.0f, 0.0f};
        float sum = 0.0f;
        for (int k = K_ - 1; k >= 0; --k) {
            const Stats cs{mn[k], mx[k], sm[k] / float(K_)};
            ++hist[std::size_t(hist_bin(measure(cs)))];
            s.vmin = std::min(s.vmin, cs.vmin);
            s.vmax = std::max(s.vmax, cs.vmax);
            sum += cs.vavg;
        }
        s.vavg = sum / float(K_);
        return s;
    }

    // The statistics of every node. The reference builds them depth first; any
    // order gives the same numbers as long as each node combines its children in
    // the reference's order, so the order is chosen for memory access:
    //  1. level-2 nodes from the grid, one task per level-2 cell of the first
    //     R-2 (incident) dimensions, sweeping the exiting dimensions in memory
    //     order: every page of the grid is visited once, by one task (this pass
    //     is bound by TLB misses on a mapped file otherwise);
    //  2. levels 3..g from the level below, in parallel over the nodes.
    // Bottom-node histograms are integer counts, summed in any order.
    void compute_all() {
        hist_.assign(kHistLen, 0);
        if (g_ < 2) {  // the root is a bottom node
            const int b0[4] = {0, 0, 0, 0};
            unsigned bad = 0;
            ++hist_[hist_bin(measure(bottom(b0, bad)))];
            invalid_ = bad != 0;
            return;
        }
        const int n2 = grid_.res() >> 2;  // level-2 nodes per dimension
        const std::size_t ntask = level2_tasks(R_, n2);
        std::vector<std::array<std::uint32_t, kHistLen>> hists(ntask);
        std::vector<unsigned> bad(ntask, 0);
        tbb::parallel_for(std::size_t(0), ntask, [&](std::size_t t) {
            auto& hist = hists[t];
            hist.fill(0);
            for_each_level2_box(t, R_, n2, [&](const int* b) { levels_[2][index(b, 2)] = level2(b, hist, bad[t]); });
        });
        for (const auto& h : hists)
            for (int j = 0; j < kHistLen; ++j) hist_[j] += h[j];
        for (unsigned x : bad) invalid_ = invalid_ || x != 0;
        for (int l = 3; l <= g_; ++l) {
            const int n = grid_.res() >> l;
            tbb::parallel_for(std::size_t(0), levels_[l].size(), [&](std::size_t idx) {
                int b[4] = {0, 0, 0, 0};
                std::size_t rest = idx;
                for (int d = R_ - 1; d >= 0; --d) {
                    b[d] = int(rest % std::size_t(n)) << l;
                    rest /= std::size_t(n);
                }
                levels_[l][idx] = combine(b, l);
            });
        }
    }

    double threshold(double percentile) const {
        std::uint64_t total = 0;
        for (auto h : hist_) total += h;
        // The reference computes pctcull*.01*(double)hsum, in that order.
        long long target = (long long)(percentile * .01 * double(total));
        int j = 0;
        while (target > 0 && j < kHistLen) target -= (long long)hist_[j++];
        return j * (kHistMax / kHistLen);
    }

    // Accessors for Reduction.
    int rank() const { return R_; }
    bool invalid() const { return invalid_; }
    const Grid& grid() const { return grid_; }
    const Stats& node(const int* b, int l) const { return levels_[l][index(b, l)]; }
    void block(const int* b, float* out) const {
        int c[4] = {0, 0, 0, 0};
        for (int k = 0; k < K_; ++k) {
            for (int d = 0; d < R_; ++d) c[d] = b[d] + ((k >> (R_ - 1 - d)) & 1);
            out[k] = grid_.at(c);
        }
    }

private:
    const Grid& grid_;
    int R_, K_, g_;
    std::vector<LevelStats> levels_;
    std::vector<std::uint64_t> hist_;  // per-task histograms are 32-bit, the sum is not
    std::size_t offset_[16] = {};
    bool invalid_ = false;
};

}  // namespace

struct Reduction::Impl {
    Builder builder;
    double tau = 0;
    explicit Impl(const Grid& g) : builder(g) {}
};

Reduction::Reduction(Grid& grid, const ReduceConfig& config) {
    if (!(config.percentile >= 0 && config.percentile < 100))
        throw UsageError("culling percentile must be in [0, 100)");
    if (grid.log2_res() < 1) throw UsageError("grid resolution must be at least 2");
    tbb::task_arena arena(config.threads > 0 ? config.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        if (config.reciprocity_average) reciprocity_average(grid);
        impl_ = std::make_unique<Impl>(grid);
        impl_->builder.compute_all();
        impl_->tau = impl_->builder.threshold(config.percentile);
    });
}

Reduction::~Reduction() = default;

int Reduction::rank() const { return impl_->builder.rank(); }
bool Reduction::has_invalid_values() const { return impl_->builder.invalid(); }
double Reduction::threshold() const { return impl_->tau; }

Reduction::Box Reduction::root() const { return Box{{0, 0, 0, 0}, impl_->builder.grid().log2_res()}; }

Reduction::Box Reduction::child(const Box& b, int c) const {
    Box r = b;
    r.level = b.level - 1;
    for (int d = 0; d < rank(); ++d) r.lo[d] = b.lo[d] + (((c >> d) & 1) << r.level);
    return r;
}

Reduction::Kind Reduction::kind(const Box& b) const {
    const Builder& bd = impl_->builder;
    if (b.level <= 1) return measure(bd.bottom(b.lo.data())) > impl_->tau ? Kind::block : Kind::leaf;
    return measure(bd.node(b.lo.data(), b.level)) > impl_->tau ? Kind::branch : Kind::leaf;
}

float Reduction::mean(const Box& b) const {
    const Builder& bd = impl_->builder;
    if (b.level <= 1) return bd.bottom(b.lo.data()).vavg;
    return bd.node(b.lo.data(), b.level).vavg;
}

void Reduction::block(const Box& b, float* out) const { impl_->builder.block(b.lo.data(), out); }

namespace {

void assemble(const Reduction& r, TensorTree& tree, std::uint32_t slot, const Reduction::Box& b) {
    auto& nodes = tree.nodes();
    auto& values = tree.values();
    const int K = tree.fanout();
    switch (r.kind(b)) {
    case Reduction::Kind::block: {
        nodes[slot] = {std::uint32_t(values.size()), 1};
        values.resize(values.size() + K);
        r.block(b, values.data() + values.size() - K);
        break;
    }
    case Reduction::Kind::leaf:
        nodes[slot] = {std::uint32_t(values.size()), 0};
        values.push_back(r.mean(b));
        break;
    case Reduction::Kind::branch: {
        const std::uint32_t first = std::uint32_t(nodes.size());
        nodes.resize(nodes.size() + K);
        nodes[slot] = {first, -1};
        for (int c = 0; c < K; ++c) assemble(r, tree, first + c, r.child(b, c));
        break;
    }
    }
}

}  // namespace

TensorTree TensorTree::build(Grid& grid, const ReduceConfig& config) {
    const Reduction r(grid, config);
    TensorTree tree(grid.rank());
    tree.nodes().resize(1);
    assemble(r, tree, 0, r.root());
    return tree;
}

TensorTree TensorTree::from_grid(const Grid& grid) {
    TensorTree t(grid.rank());
    const int n = grid.res();
    t.nodes_.push_back({0, std::int8_t(grid.log2_res())});
    if (grid.rank() == 4) {
        t.values_.assign(grid.data(), grid.data() + grid.size());
    } else {
        t.values_.assign(std::size_t(n) * n * n, 0.0f);
        std::copy(grid.data(), grid.data() + grid.size(), t.values_.begin());
    }
    return t;
}

TensorTree TensorTree::constant(int rank, float value) {
    TensorTree t(rank);
    t.nodes_.push_back({0, 0});
    t.values_.push_back(value);
    return t;
}

namespace {

// Descends to the leaf containing p; p becomes the position within the leaf box.
const TensorTree::Node& descend(const TensorTree& t, TreePoint& p) {
    const auto& nodes = t.nodes();
    const TensorTree::Node* node = &nodes[0];
    const int R = t.rank();
    while (node->is_branch()) {
        unsigned c = 0;
        for (int d = 0; d < R; ++d) {
            const double q = 2.0 * p[d];
            const bool bit = q >= 1.0;
            c |= unsigned(bit) << d;
            p[d] = q - double(bit);
        }
        node = &nodes[node->first + c];
    }
    return *node;
}

}  // namespace

float TensorTree::lookup(const TreePoint& p_in) const {
    assert(!nodes_.empty());
    TreePoint p = p_in;
    const Node& leaf = descend(*this, p);
    const int n = 1 << leaf.log2_res;
    std::size_t idx = 0;
    for (int d = 0; d < rank_; ++d) idx = idx * n + std::size_t(coord_to_index(p[d], n));
    return values_[leaf.first + idx];
}

TreeCell TensorTree::lookup_cell(const TreePoint& p_in) const {
    assert(!nodes_.empty());
    // The descent of descend(), keeping the lower corner of the box (dyadic, so exact).
    TreeCell cell;
    TreePoint p = p_in;
    const Node* node = &nodes_[0];
    while (node->is_branch()) {
        unsigned c = 0;
        cell.edge *= 0.5;
        for (int d = 0; d < rank_; ++d) {
            const double q = 2.0 * p[d];
            const bool bit = q >= 1.0;
            c |= unsigned(bit) << d;
            p[d] = q - double(bit);
            if (bit) cell.lo[d] += cell.edge;
        }
        node = &nodes_[node->first + c];
    }
    const int n = 1 << node->log2_res;
    cell.edge /= double(n);
    std::size_t idx = 0;
    for (int d = 0; d < rank_; ++d) {
        const int k = coord_to_index(p[d], n);
        idx = idx * n + std::size_t(k);
        cell.lo[d] += double(k) * cell.edge;
    }
    cell.value = values_[node->first + idx];
    return cell;
}

double TensorTree::cell_edge(const TreePoint& p) const { return lookup_cell(p).edge; }

namespace {

struct Walker {
    const TensorTree& t;
    unsigned mask;
    TreePoint fixed;
    const std::function<void(const TreeCell&)>& fn;

    // Index range of a resolution-n grid along d that the fixed coordinate selects.
    void walk(const TensorTree::Node& node, const TreePoint& lo, double edge) const {
        const int R = t.rank();
        const auto& nodes = t.nodes();
        if (node.is_branch()) {
            const double h = edge * 0.5;
            for (unsigned c = 0; c < (1u << R); ++c) {
                TreePoint clo = lo;
                bool ok = true;
                for (int d = 0; d < R; ++d) {
                    const bool bit = (c >> d) & 1;
                    clo[d] = lo[d] + (bit ? h : 0.0);
                    if (mask >> d & 1) {
                        // Same rule as lookup: relative position doubled against 1.
                        const double q = 2.0 * (fixed[d] - lo[d]) / edge;
                        if ((q >= 1.0) != bit) ok = false;
                    }
                }
                if (ok) walk(nodes[node.first + c], clo, h);
            }
            return;
        }
        const int n = 1 << node.log2_res;
        const double ce = edge / n;
        int jlo[4] = {0, 0, 0, 0}, jhi[4] = {0, 0, 0, 0};
        for (int d = 0; d < R; ++d) {
            if (mask >> d & 1) {
                jlo[d] = jhi[d] = coord_to_index((fixed[d] - lo[d]) / edge, n);
            } else {
                jlo[d] = 0;
                jhi[d] = n - 1;
            }
        }
        int j[4];
        TreeCell cell;
        cell.edge = ce;
        for (j[0] = jlo[0]; j[0] <= jhi[0]; ++j[0])
            for (j[1] = jlo[1]; j[1] <= jhi[1]; ++j[1])
                for (j[2] = jlo[2]; j[2] <= jhi[2]; ++j[2])
                    for (j[3] = (R == 4 ? jlo[3] : 0); j[3] <= (R == 4 ? jhi[3] : 0); ++j[3]) {
                        std::size_t idx = 0;
                        for (int d = 0; d < R; ++d) {
                            idx = idx * n + j[d];
                            cell.lo[d] = lo[d] + j[d] * ce;
                        }
                        cell.value = t.values()[node.first + idx];
                        fn(cell);
                    }
    }
};

}  // namespace

void TensorTree::for_each_cell(const std::function<void(const TreeCell&)>& fn) const {
    if (nodes_.empty()) return;
    Walker w{*this, 0u, TreePoint{}, fn};
    w.walk(nodes_[0], TreePoint{}, 1.0);
}

void TensorTree::for_each_cell_at(unsigned fixed_mask, const TreePoint& fixed,
                                  const std::function<void(const TreeCell&)>& fn) const {
    if (nodes_.empty()) return;
    Walker w{*this, fixed_mask, fixed, fn};
    w.walk(nodes_[0], TreePoint{}, 1.0);
}

namespace {

// Average over the box [lo, hi) given in the node's local unit coordinates.
double box_avg(const TensorTree& t, const TensorTree::Node& node, const TreePoint& lo, const TreePoint& hi) {
    const int R = t.rank();
    if (node.is_branch()) {
        double wsum = 0, sum = 0;
        for (unsigned c = 0; c < (1u << R); ++c) {
            TreePoint clo{}, chi{};
            double w = 1;
            for (int d = 0; d < R; ++d) {
                const double off = ((c >> d) & 1) ? 0.5 : 0.0;
                const double a = std::max(lo[d], off), b = std::min(hi[d], off + 0.5);
                if (b <= a) { w = 0; break; }
                w *= (b - a);
                clo[d] = (a - off) * 2.0;
                chi[d] = (b - off) * 2.0;
            }
            if (w <= 0) continue;
            sum += w * box_avg(t, t.nodes()[node.first + c], clo, chi);
            wsum += w;
        }
        return wsum > 0 ? sum / wsum : 0.0;
    }
    const int n = 1 << node.log2_res;
    if (n == 1) return t.values()[node.first];
    int jlo[4] = {0, 0, 0, 0}, jhi[4] = {0, 0, 0, 0};
    for (int d = 0; d < R; ++d) {
        jlo[d] = std::clamp(int(std::floor(n * lo[d])), 0, n - 1);
        jhi[d] = std::clamp(int(std::ceil(n * hi[d])) - 1, jlo[d], n - 1);
    }
    double sum = 0;
    std::size_t cnt = 0;
    int j[4];
    for (j[0] = jlo[0]; j[0] <= jhi[0]; ++j[0])
        for (j[1] = jlo[1]; j[1] <= jhi[1]; ++j[1])
            for (j[2] = jlo[2]; j[2] <= jhi[2]; ++j[2])
                for (j[3] = (R == 4 ? jlo[3] : 0); j[3] <= (R == 4 ? jhi[3] : 0); ++j[3]) {
                    std::size_t idx = 0;
                    for (int d = 0; d < R; ++d) idx = idx * n + j[d];
                    sum += t.values()[node.first + idx];
                    ++cnt;
                }
    return sum / double(cnt);
}

}  // namespace

double TensorTree::box_average(const TreePoint& lo, const TreePoint& hi) const {
    if (nodes_.empty()) return 0.0;
    return box_avg(*this, nodes_[0], lo, hi);
}

double TensorTree::min_cell_edge() const {
    double best = 1.0;
    // Iterative depth-first walk tracking the edge of each node.
    std::vector<std::pair<std::uint32_t, double>> stack{{0u, 1.0}};
    while (!stack.empty()) {
        auto [i, e] = stack.back();
        stack.pop_back();
        const Node& nd = nodes_[i];
        if (nd.is_branch()) {
            for (int c = 0; c < fanout(); ++c) stack.push_back({nd.first + c, e * 0.5});
        } else {
            best = std::min(best, e / double(1 << nd.log2_res));
        }
    }
    return best;
}

Grid TensorTree::to_grid(int log2_res) const {
    Grid g(rank_, log2_res);
    const int n = g.res();
    const double inv = 1.0 / n;
    const int n0 = rank_ == 3 ? n / 2 : n;
    tbb::parallel_for(0, n0, [&](int i0) {
        int c[4] = {0, 0, 0, 0};
        c[0] = i0;
        TreePoint p{};
        p[0] = (i0 + 0.5) * inv;
        for (c[1] = 0; c[1] < n; ++c[1])
            for (c[2] = 0; c[2] < n; ++c[2]) {
                p[1] = (c[1] + 0.5) * inv;
                p[2] = (c[2] + 0.5) * inv;
                if (rank_ == 3) {
                    g.ref(c) = lookup(p);
                    continue;
                }
                for (c[3] = 0; c[3] < n; ++c[3]) {
                    p[3] = (c[3] + 0.5) * inv;
                    g.ref(c) = lookup(p);
                }
            }
    });
    return g;
}

}  // namespace bsdf
