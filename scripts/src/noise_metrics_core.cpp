// The metrics of noise_metrics: F sums of block pairs (Klems, and trees by a walk
// over the boxes on which both are constant) and the subcommands' per-block values.
#include "noise_metrics_core.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>

namespace noise_metrics {

using namespace bsdf;

namespace {

PairSums klems_sums(const KlemsMatrix& a, const KlemsMatrix& b) {
    PairSums s;
    const int ni = b.incident.size(), no = b.exiting.size();
    s.dha.assign(std::size_t(ni), 0.0);
    s.dhb.assign(std::size_t(ni), 0.0);
    for (int o = 0; o < no; ++o) {
        const double lambda = b.exiting.lambda(o);
        for (int i = 0; i < ni; ++i) {
            const double fa = a.at(o, i) * lambda, fb = b.at(o, i) * lambda;
            s.add(fa, fb, 1.0);
            s.dha[std::size_t(i)] += fa;
            s.dhb[std::size_t(i)] += fb;
        }
    }
    return s;
}

// Log2 of the finest cell of a tree (its full resolution).
int tree_log2(const TensorTree& t) {
    return std::max(1, int(std::lround(-std::log2(t.min_cell_edge()))));
}

// The Visible blocks of `a` that `b` has too, each direction once, in a's order.
std::vector<BlockDirection> shared_blocks(const BsdfDocument& a, const BsdfDocument& b) {
    std::vector<BlockDirection> out;
    for (const DataBlock& blk : a.blocks) {
        if (blk.spectrum != Spectrum::Visible || !b.find(blk.direction, Spectrum::Visible)) continue;
        if (std::find(out.begin(), out.end(), blk.direction) == out.end()) out.push_back(blk.direction);
    }
    if (out.empty()) throw InputError(a.source + " and " + b.source + " share no Visible block");
    return out;
}

// F sums of one shared block; `log2` <= 0: the finer file's resolution.
PairSums block_sums(const BsdfDocument& a, const BsdfDocument& b, BlockDirection d, int log2) {
    const DataBlock &x = *a.find(d, Spectrum::Visible), &y = *b.find(d, Spectrum::Visible);
    const std::string name = block_name(d);
    if (x.is_matrix() != y.is_matrix())
        throw InputError(a.source + ": " + name + " is " + (x.is_matrix() ? "a Klems matrix" : "a tree") + ", in " +
                         b.source + " " + (y.is_matrix() ? "a Klems matrix" : "a tree"));
    if (x.is_matrix()) {
        const KlemsMatrix &m = x.matrix(), &r = y.matrix();
        if (!(m.incident == r.incident) || !(m.exiting == r.exiting))
            throw InputError(a.source + ": " + name + " has the basis " + m.incident.name() + " / " +
                             m.exiting.name() + ", " + b.source + " " + r.incident.name() + " / " +
                             r.exiting.name());
        return klems_sums(m, r);
    }
    const TensorTree &t = x.tree(), &u = y.tree();
    if (t.rank() != u.rank())
        throw InputError(a.source + ": " + name + " is a rank-" + std::to_string(t.rank()) + " tree, in " +
                         b.source + " rank " + std::to_string(u.rank()));
    if (t.empty() || u.empty()) throw InputError((t.empty() ? a.source : b.source) + ": " + name + " is empty");
    const int g = log2 > 0 ? log2 : std::max(tree_log2(t), tree_log2(u));
    return TreePairWalk(t, u, g).run();
}

double dh_rms_two_seed(const PairSums& s) {
    double sum = 0;
    for (std::size_t i = 0; i < s.dha.size(); ++i) {
        const double d = s.dha[i] - s.dhb[i];
        sum += d * d / 2;
    }
    return s.dha.empty() ? 0.0 : std::sqrt(sum / double(s.dha.size()));
}

// A direction uniform in projected solid angle on side `side` (+1: z > 0),
// from two uniform numbers (the Shirley-Chiu map preserves area).
Vec3 cosine_direction(Point2 u, int side) {
    const Point2 d = square_to_disk(u);
    const double z = std::sqrt(std::max(0.0, 1 - d.x * d.x - d.y * d.y));
    return {d.x, d.y, side * z};
}

// The average of a tree over the cell of the 2^log2 grid holding p.
double cell_average(const TensorTree& t, const TreePoint& p, int log2) {
    const TreeCell c = t.lookup_cell(p);
    const double edge = std::ldexp(1.0, -log2);
    if (c.edge >= edge) return c.value;
    TreePoint lo{}, hi{};
    for (int d = 0; d < t.rank(); ++d) {
        lo[d] = std::floor(p[d] / edge) * edge;
        hi[d] = lo[d] + edge;
    }
    return t.box_average(lo, hi);
}

}  // namespace

PairSums TreePairWalk::run() const {
    const int fan = 1 << rank_;
    const std::size_t incident = rank_ == 3 ? std::size_t(n_ / 2) : std::size_t(n_) * n_;
    std::vector<PairSums> parts(static_cast<std::size_t>(fan));
    // The root is always split: one task per child, merged in child order so
    // that the sums do not depend on the threads.
    tbb::parallel_for(0, fan, [&](int c) {
        PairSums& s = parts[std::size_t(c)];
        s.dha.assign(incident, 0.0);
        s.dhb.assign(incident, 0.0);
        TreePoint lo{};
        for (int d = 0; d < rank_; ++d) lo[d] = (c >> d) & 1 ? 0.5 : 0.0;
        box(lo, 0.5, s);
    });
    PairSums total = std::move(parts[0]);
    for (int c = 1; c < fan; ++c) total.merge(parts[std::size_t(c)]);
    return total;
}

void TreePairWalk::box(const TreePoint& lo, double edge, PairSums& s) const {
    if (rank_ == 3 && lo[0] >= 0.5) return;  // dead half
    TreePoint p{};
    for (int d = 0; d < rank_; ++d) p[d] = lo[d] + 0.5 * edge;
    const TreeCell ca = a_.lookup_cell(p), cb = b_.lookup_cell(p);
    // Leaf cells are dyadic boxes: one holding the centre and no smaller than
    // this box contains it.
    if (edge > cell_ && (ca.edge < edge || cb.edge < edge)) {
        const double h = 0.5 * edge;
        for (int c = 0; c < (1 << rank_); ++c) {
            TreePoint q = lo;
            for (int d = 0; d < rank_; ++d)
                if ((c >> d) & 1) q[d] += h;
            box(q, h, s);
        }
        return;
    }
    const int k = int(std::lround(edge * n_));  // grid cells per dimension in the box
    // At a grid cell a finer tree is averaged over it.
    TreePoint hi{};
    for (int d = 0; d < rank_; ++d) hi[d] = lo[d] + edge;
    const double va = ca.edge < edge ? a_.box_average(lo, hi) : double(ca.value);
    const double vb = cb.edge < edge ? b_.box_average(lo, hi) : double(cb.value);
    const double fa = va * scale_, fb = vb * scale_;
    s.add(fa, fb, std::pow(double(k), rank_));
    const double out_cells = double(k) * k;
    const int i0 = int(std::lround(lo[0] * n_));
    if (rank_ == 3) {
        for (int i = i0; i < i0 + k; ++i) {
            s.dha[std::size_t(i)] += out_cells * fa;
            s.dhb[std::size_t(i)] += out_cells * fb;
        }
        return;
    }
    const int j0 = int(std::lround(lo[1] * n_));
    for (int i = i0; i < i0 + k; ++i)
        for (int j = j0; j < j0 + k; ++j) {
            const std::size_t x = std::size_t(i) * n_ + j;
            s.dha[x] += out_cells * fa;
            s.dhb[x] += out_cells * fb;
        }
}

std::string block_name(BlockDirection d) { return std::string(direction_name(d)); }

std::vector<Line> two_seed(const BsdfDocument& a, const BsdfDocument& b, int log2) {
    std::vector<Line> out;
    for (BlockDirection d : shared_blocks(a, b)) {
        const PairSums s = block_sums(a, b, d, log2);
        const double f = s.mm > 0 ? std::sqrt(s.dd / 2) / std::sqrt(s.mm) : 0.0;
        out.push_back({d, {f, dh_rms_two_seed(s)}});
    }
    return out;
}

std::vector<Line> against(const BsdfDocument& a, const BsdfDocument& ref, const RefNoise& noise, int log2) {
    std::vector<Line> out;
    for (BlockDirection d : shared_blocks(a, ref)) {
        const PairSums s = block_sums(a, ref, d, log2);
        const double raw = s.bb > 0 ? std::sqrt(s.dd / s.bb) : 0.0;
        Line line{d, {raw}};
        const double x = is_transmission(d) ? noise.f_rms_t : noise.f_rms_r;
        if (noise.scale > 0) {
            line.values.push_back(raw / std::sqrt(1 + 1 / noise.scale));
        } else if (x >= 0) {
            if (x > raw)
                std::fprintf(stderr, "noise_metrics: warning: %s: %s: the reference's F_rms %g exceeds the difference %g\n",
                             a.source.c_str(), block_name(d).c_str(), x, raw);
            line.values.push_back(std::sqrt(std::max(0.0, raw * raw - x * x)));
        }
        out.push_back(line);
    }
    return out;
}

std::vector<Line> tree_error(const BsdfDocument& t, const BsdfDocument& ref, long pairs, std::uint64_t seed,
                             bool common_grid) {
    const std::vector<BlockDirection> blocks = shared_blocks(t, ref);
    std::optional<Bsdf> bt, br;
    if (!common_grid) bt.emplace(t), br.emplace(ref);
    std::vector<Line> out;
    for (BlockDirection d : blocks) {
        const TensorTree *tt = nullptr, *tr = nullptr;
        int g = 0;
        if (common_grid) {
            const DataBlock &x = *t.find(d, Spectrum::Visible), &y = *ref.find(d, Spectrum::Visible);
            if (x.is_matrix() || y.is_matrix() || x.tree().rank() != y.tree().rank() || x.tree().empty() ||
                y.tree().empty())
                throw InputError(t.source + ", " + ref.source + ": " + block_name(d) +
                                 ": --common-grid needs two trees of one rank");
            tt = &x.tree(), tr = &y.tree();
            g = std::min(tree_log2(*tt), tree_log2(*tr));
        }
        // Every block draws the same pairs (mt19937_64's sequence is fixed by the
        // standard; the doubles are made here, not by a distribution).
        std::mt19937_64 rng(seed);
        auto uniform = [&] { return double(rng() >> 11) * 0x1p-53; };
        double num = 0, den = 0;
        for (long k = 0; k < pairs; ++k) {
            const double u0 = uniform(), u1 = uniform(), u2 = uniform(), u3 = uniform();
            const Vec3 in = cosine_direction({u0, u1}, incident_side(d));
            const Vec3 o = cosine_direction({u2, u3}, exiting_side(d));
            double ft, fr;
            if (common_grid) {
                const TreePoint p = tree_coords(tt->rank(), in, o);
                ft = cell_average(*tt, p, g), fr = cell_average(*tr, p, g);
            } else {
                ft = bt->eval(in, o), fr = br->eval(in, o);
            }
            num += (ft - fr) * (ft - fr);
            den += fr * fr;
        }
        out.push_back({d, {den > 0 ? std::sqrt(num / den) : 0.0}});
    }
    return out;
}

std::vector<Line> size_of(const BsdfDocument& t) {
    std::vector<Line> out;
    for (const DataBlock& blk : t.blocks) {
        if (blk.spectrum != Spectrum::Visible) continue;
        std::size_t n = 0, zeros = 0;
        auto count = [&](const auto& values) {
            n = values.size();
            zeros = std::size_t(std::count(values.begin(), values.end(), 0));
        };
        if (blk.is_matrix()) count(blk.matrix().values);
        else count(blk.tree().values());
        out.push_back({blk.direction, {double(n), double(zeros)}});
    }
    return out;
}

}  // namespace noise_metrics
