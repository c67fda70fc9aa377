// Noise-aware tensor-tree reduction (issue 11, item 4): a second merging rule
// beside rttree_reduce's percentile rule (tensor_tree.h, spec/rttree-reduce.md
// §5-6), for grids whose cells come with a known variance (genbsdf knows the
// variance of every full-resolution cell from its replicates).
//
// The rule chooses, bottom up over the same 2^R-ary hierarchy as the percentile
// rule (a node at level l spans 2^l cells per dimension), the tree of least
// expected squared error against the true function, plus a cost lambda per
// stored value. A node of n cells with values v_c and variances s_c, stored as
// one leaf (the plain mean m of its cells), is expected to be off by
//     E_leaf = SS + sum(s_c) / n,    SS = sum (v_c - m)^2 - (1 - 1/n) sum(s_c),
// the first term its bias (SS is an unbiased estimate of the spread of the true
// values about their mean: the observed spread holds (1 - 1/n) sum s_c of noise)
// and the second the noise of the mean. Unmerged, a cell is off by its own s_c;
// a node's cost is min(E_leaf + lambda, sum of its children's costs), and it is
// a leaf when the first is the smaller. Squared error summed over cells is the
// tree error of issue 11 up to a constant (all Shirley-Chiu cells have the same
// projected solid angle), so lambda = 0 gives the tree of least estimated tree
// error, and lambda > 0 trades error for size. Merging never needs all children
// merged, so one outlying block does not keep a flat region from merging.
//
// An unmerged level-1 block is stored as a 2^R-value leaf (log2_res 1), an
// unmerged higher node as a branch; the trees have the form of Radiance's
// reducer output and TensorTree::build's node and value layout, so encode_tree
// prints them in Radiance's syntax. A cell that no photon reached has variance
// 0 and value 0; merging it with its neighbours costs what their spread says,
// unless NoiseReduceConfig::empty_floor gives it its row's one-end variance.
// Rank 3: the dead half of the grid (ix >= N/2, Grid) reads as value 0 with
// variance 0 and merges into zero leaves.
//
// The output does not depend on the thread count: every mean and sum is formed
// in a fixed order, per node.
#pragma once

#include <cstdint>

#include <libreduce/tree/grid.h>
#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

struct NoiseReduceConfig {
    bool reciprocity_average = false;  // as ReduceConfig: values averaged with the reciprocal cell
                                       // (reciprocity_average, grid.h), variances as (va + vb)/4
    int threads = 0;                   // 0: all cores; the output does not depend on it
    // Cost of a stored value, in units of the mean cell variance; below 0: the
    // largest of a ladder (0 .. 100) whose tree's estimated RMS error is at most
    // (1 + tolerance) times the least achievable.
    double size_penalty = -1;
    double tolerance = 0.02;
    // A cell of value 0 and variance 0 is one no photon reached: its BSDF is not
    // known to be 0, only to be small. With empty_floor such a cell is read with
    // the variance one end of a typical weight in its incident row (the cells
    // sharing the first R - 2 coordinates) would have given it: q^2, q the median
    // variance / value of the row's reached cells (a reached cell's variance over
    // its value is about the mean weight of its ends over the photons). That is
    // its uncertainty (its own error unmerged, and its share of a merged leaf's
    // noise), not noise in the observed spread (a 0 did not scatter), so a merge
    // still has to explain the spread of its reached cells: zeros stay where the
    // data supports them, e.g. inside a block with structure (genbsdf and
    // rttree_reduce --variance set it; a row without values stays as it is).
    bool empty_floor = false;
    // With empty_floor: never store a leaf of value 0 over an unreached cell. A
    // node whose subtree would store one merges into one leaf (its mean) as soon as that
    // mean is above 0, so a zero stays only where no photon reached a whole
    // merged region. Radiance's checkBSDF divides by the larger of a reflection
    // pair's two values, and a pair of zeros prints -nan (issue 24); genbsdf sets
    // it for the reflection blocks of a diffusing scene (GenerateResult::diffuse),
    // where every direction sees lit surfaces and an unreached bin is
    // undersampled, never dark.
    bool fill_unreached = false;
};

struct NoiseTree {
    TensorTree tree;
    // Relative RMS error of the tree's leaves: each leaf L of |L| grid cells has
    // value m_L (the mean of its cells) and var_L = sum(var_c)/|L|^2; every value
    // of a 2^R block is a leaf of one cell. leaf_rel_rms =
    // sqrt(sum_L |L| var_L) / sqrt(sum_L |L| m_L^2), 0 when the grid is all zero.
    // With empty_floor the var_c of unreached cells are their floors.
    double leaf_rel_rms = 0;
    std::uint64_t leaves = 0;       // leaf values stored (tree.values().size())
    std::uint64_t zero_values = 0;  // stored leaf values that are exactly 0
    // The tree's expected squared error against the true function (bias of its
    // merges and noise of its leaves, estimated), summed over the cells, relative
    // to the sum of the squared values: an estimate of the tree error. Being
    // unbiased, a region's share can be below 0: a merged region of unreached
    // cells with empty_floor gives about -(1 - 2/n) times its floors' sum.
    double estimated_rel_error = 0;
    double size_penalty = 0;  // the penalty used
};

// The noise-aware reduction of `values`, whose cells have the variances
// `variances` (same rank and resolution). With config.reciprocity_average each
// cell is averaged with its reciprocal as it is read (values as
// reciprocity_average does, variances as (va + vb)/4); the grids are never
// written, so they may be views (Grid::view) of the caller's arrays. Throws std::invalid_argument for grids of
// different shapes or an empty grid, a tolerance below 0, or a value or
// variance that is negative, NaN or infinite (the message gives its 1-based
// position in the stored order, as read_grid counts); UsageError when the tree
// would need more than 2^32 nodes or values (TensorTree's 32-bit offsets).
NoiseTree reduce_noise_aware(const Grid& values, const Grid& variances, const NoiseReduceConfig& config);

// A tree with the structure of `shape` (same nodes, same value positions) whose
// leaf values are the box means of `values`, formed as reduce_noise_aware forms
// them (the mean of the 2^R children's means, down to the cells), so that
// reduce_like(values, reduce_noise_aware(values, ...).tree) gives back that
// tree. For the CIE u/v trees that follow the Y tree. Throws
// std::invalid_argument when the ranks differ or a leaf of `shape` is finer
// than the grid.
TensorTree reduce_like(const Grid& values, const TensorTree& shape);



}  // namespace bsdf
