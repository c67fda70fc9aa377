// Error estimates of a generator result (issue 11): per block F_rms, dh errors,
// and the leaf-level figure a --target-error run tests for trees.
//
// F is a bin's flux fraction (tallies.h); its variance RunTally::trans_var /
// refl_var comes from the cell's independent replicates (generator.h), which,
// unlike per-photon moments, do not count the points' stratification as noise.
// For a block:
//   F_rms   = sqrt(sum_bins var F) / sqrt(sum_bins F^2)
//   dh_rms  = RMS over incident cells of the standard error of dh = sum_j F_bj
// For a tree, each leaf L of |L| grid bins holds their mean m_L with variance
// sum(var)/|L|^2, and every bin of the leaf takes the leaf's value, so
//   leaf F_rms = sqrt(sum_L |L| var_L) / sqrt(sum_L |L| m_L^2),
// which is F_rms itself when every leaf is one bin. A merged leaf also hides the
// spread of the true values about its mean; its expected squared error is
//   E_L = SS_L + sum(var)/|L|,   SS_L = sum (F - m_L)^2 - (1 - 1/|L|) sum(var)
// (SS_L the unbiased estimate of that spread, noise_reduce.h), and
//   tree error = sqrt(max(sum_L E_L, sum_L |L| var_L)) / sqrt(sum_L |L| m_L^2).
// Two runs' trees differ by their leaves' noise and, where their merges differ
// (a spread near the noise), by the spread: their two-seed difference lies
// between leaf F_rms and the tree error, nearer the latter (BENCHMARKS.md).
#pragma once

#include <vector>

#include <libgen/generate/tallies.h>
#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

// The variance of cell b's mean in the block: its bins' variances, summed.
double cell_variance(const RunTally& run, int b, bool transmission);

// The full-resolution estimate of one run's transmission or reflection
// (leaf_f_rms = f_rms, cell_var[b] = sum over cell b's bins of var F).
BlockError grid_block_error(const RunTally& run, bool transmission);
// Every transmission and reflection block of every run.
std::vector<BlockError> grid_block_errors(const GenerateResult& result);

// Sets e.leaf_f_rms, e.tree_error, e.sum_f2 and e.cell_var for the leaves of `tree`, a tree
// over the block's full-resolution grid (tally order: incident cell slowest);
// `averaged`: the tree was built from the reciprocity-averaged grid (+a), whose
// cells hold the mean of a cell and its reciprocal, at a quarter of their summed
// variance.
void set_leaf_errors(BlockError& e, const RunTally& run, const TensorTree& tree, int log2_res,
                     bool averaged = false);


}  // namespace bsdf
