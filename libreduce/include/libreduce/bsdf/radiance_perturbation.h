// The position-specific perturbation that Radiance's BSDF library applies to
// every point value it returns (SDevalBSDF), so that a Radiance-compatible
// query can reproduce its numbers to the last digit.
//
// Radiance scales each non-diffuse value by a factor just off 1 that depends
// only on where the value sits in the data, never on the direction within it:
//   Klems matrix entry (incident patch i, exiting patch o) of an ninc x nout
//   matrix:  d = frac(2 ninc / (i + 0.22545) + 4 nout / (o + 0.70281)),
//            factor = 1 + 6e-4 (d - 1/2)          (within +-0.03 %);
//   tensor-tree leaf whose box has lower corner lo (rank R, dimensions in the
//   order of tensor-tree.md §3):
//            d = sum_k [frac(2^(k+1) / (lo_k + 0.01687)) - 1/2],
//            factor = 1 + 1e-4 d       (within +-0.005 % x R).
// frac(x) = x - trunc(x). The factor multiplies the value in single precision,
// after the Lambertian part has been extracted, and is not applied to
// integrals or sampling tables. For matrices libBSDF takes that Lambertian
// minimum over the perturbed values; for trees lo is libBSDF's unclamped
// corner, floor(n p) cells (below 0 for a rank-3 x_in < 0 at grazing incidence). Observed in published libBSDF outputs: radbsdf's
// Klems query 34.6515 of the stored 3.465e+01 at normal incidence (i = o = 0 in
// a 145 x 145 matrix) and pyradiance's TT3 query 4.9971852 of the stored leaf
// 4.9967117. The spec is silent on it; README.md says when to use which.
//
// bsdf::Bsdf::eval() returns the stored values; Bsdf::eval_radiance() applies
// these factors.
#pragma once

#include <libreduce/basis/tensor_coords.h>

namespace bsdf {

// Factor for the entry of a Klems matrix at incident patch i, exiting patch o.
double radiance_matrix_factor(int ninc, int nout, int i, int o);

// Factor for a tensor-tree leaf of rank `rank` whose box starts at `lo`.
double radiance_tree_factor(int rank, const TreePoint& lo);

// value * factor rounded to single precision, as Radiance stores it.
inline double radiance_perturb(double value, double factor) {
    return double(float(double(float(value)) * factor));
}

}  // namespace bsdf
