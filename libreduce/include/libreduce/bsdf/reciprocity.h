// Helmholtz reciprocity of a BSDF, measured as Radiance's checkBSDF measures it,
// so that checkbsdf's three numbers can be read against checkBSDF's.
//
// Per pair of directions the figure is checkBSDF's relative difference
// rdiff(a, b) = |a - b| / max(a, b) of f(v0 -> v1) and f(v1 -> v0), both
// evaluated as libBSDF does (Bsdf::eval_radiance, Lambertian parts included);
// the result is its minimum, mean and maximum over checkBSDF's pairs:
//   * Klems matrices: every (incident patch i, exiting patch o) of the
//     component, at the patch vectors; the forward value is the stored entry
//     plus the component's Lambertian part; pairs whose forward or reversed
//     value is at most 1e-4 are skipped. For "Transmission" checkBSDF uses the
//     tf ("Transmission Back") matrix with the Lambertian part of light arriving
//     from the back, and we do the same.
//   * Tensor trees: checkBSDF's quadtree sampling of the Shirley-Chiu square,
//     subdivided (at least 16 x 16) until each square's projected solid angle is
//     no larger than the data cell there, one random point per square; over
//     incident directions too for rank 4, along x at the finest cell pitch for
//     rank 3. The random points are ours (a fixed seed), so a tree's figures
//     agree with checkBSDF's within sampling noise.
// checkBSDF adds 0/0 = NaN for pairs whose two values are both 0 (a cell no
// photon reached), which turns its mean into "-nan"; here such pairs are left
// out of min, mean and max, and counted in `skipped`.
//
// A check whose components are missing (a reflection block absent; for
// Transmission either direction absent) reports checked = false, as checkBSDF
// prints 0 0 0.
#pragma once

#include <cstdint>

#include <libreduce/bsdf/bsdf.h>

namespace bsdf {

struct ReciprocityStats {
    bool checked = false;        // false: nothing to check (checkBSDF prints 0 0 0)
    double min = 0, mean = 0, max = 0;  // relative differences (0.083 = 8.3 %)
    std::uint64_t pairs = 0;     // pairs counted in min, mean and max
    std::uint64_t skipped = 0;   // pairs left out: both values 0 (trees), or below 1e-4 (matrices)
};

// checkBSDF's three checks.
enum class ReciprocityCheck { InteriorReflection, ExteriorReflection, Transmission };

ReciprocityStats reciprocity(const Bsdf& bsdf, ReciprocityCheck check, std::uint64_t seed = 1);

}  // namespace bsdf
