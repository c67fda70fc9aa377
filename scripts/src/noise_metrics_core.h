// The metrics of noise_metrics (scripts/src/noise_metrics.cpp): F sums over the
// bins of two blocks, and the per-block values of its subcommands two-seed,
// against, tree-error and size (the formulas are in noise_metrics.cpp's header).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <libreduce/basis/tensor_coords.h>
#include <libreduce/basis/vec.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/xml/bsdf_document.h>

namespace noise_metrics {

// Sums over the bins of a pair of blocks (a, b), F values.
struct PairSums {
    double dd = 0;  // sum (a-b)^2
    double aa = 0, bb = 0;
    double mm = 0;  // sum ((a+b)/2)^2
    std::vector<double> dha, dhb;  // per incident cell
    void add(double fa, double fb, double count) {
        const double d = fa - fb, m = 0.5 * (fa + fb);
        dd += count * d * d;
        aa += count * fa * fa;
        bb += count * fb * fb;
        mm += count * m * m;
    }
    void merge(const PairSums& o) {
        dd += o.dd, aa += o.aa, bb += o.bb, mm += o.mm;
        for (std::size_t i = 0; i < dha.size(); ++i) dha[i] += o.dha[i], dhb[i] += o.dhb[i];
    }
};

// Walks the boxes of [0,1)^R on which both trees are constant, down to the cells
// of the 2^log2 grid (where a finer tree is read at the cell centre, as
// TensorTree::to_grid reads it). Rank 3: only the live half x_in < 0.5.
class TreePairWalk {
public:
    TreePairWalk(const bsdf::TensorTree& a, const bsdf::TensorTree& b, int log2)
        : a_(a), b_(b), rank_(a.rank()), n_(1 << log2), cell_(1.0 / n_), scale_(bsdf::kPi / (double(n_) * n_)) {}

    PairSums run() const;

private:
    void box(const bsdf::TreePoint& lo, double edge, PairSums& s) const;

    const bsdf::TensorTree &a_, &b_;
    int rank_, n_;
    double cell_, scale_;
};

std::string block_name(bsdf::BlockDirection d);

struct Line {
    bsdf::BlockDirection direction;
    std::vector<double> values;
};

// two-seed: F_rms and dh_rms per shared block; `log2` <= 0: the finer file's resolution.
std::vector<Line> two_seed(const bsdf::BsdfDocument& a, const bsdf::BsdfDocument& b, int log2);

// The reference's own noise: its one-run F_rms per kind (negative: not given),
// or the ratio K of its samples to A's (0: not given).
struct RefNoise {
    double f_rms_t = -1, f_rms_r = -1;
    double scale = 0;
};

// against: raw, and with the reference's noise given, the difference less it.
std::vector<Line> against(const bsdf::BsdfDocument& a, const bsdf::BsdfDocument& ref, const RefNoise& noise, int log2);

// tree-error: the relative RMS of f over `pairs` random direction pairs.
std::vector<Line> tree_error(const bsdf::BsdfDocument& t, const bsdf::BsdfDocument& ref, long pairs, std::uint64_t seed,
                             bool common_grid);

// size: stored values and zero values per Visible block.
std::vector<Line> size_of(const bsdf::BsdfDocument& t);

}  // namespace noise_metrics
