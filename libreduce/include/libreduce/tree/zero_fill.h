// Zero leaves of a reflection tree (issue 24). Radiance's checkBSDF divides by
// the larger of a reflection pair's two values (checkBSDF.c's rdiff), so a pair
// that is 0 on both sides prints -nan as the average reciprocity error, and
// libBSDF takes a tree's minimum as its Lambertian part, which a single 0
// leaf sets to 0. In the reflection of a scene with a Lambertian part every
// direction sees lit surfaces: a bin of value 0 is one that no path reached,
// undersampled, not dark (genbsdf fills those blocks only; a mirror keeps its
// zeros). fill_zero_leaves replaces the smallest node that stores such a 0 and
// has a mean above 0 by one leaf of that mean (the merge the reducer would
// make for a flat region), and leaves every other node as it is; a region of
// zeros only, with no value around it, stays. Rank 3: the dead half of the
// root (tensor-tree.md §5) is left alone and never averaged in.
#pragma once

#include <cstdint>

#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

struct ZeroFill {
    TensorTree tree;
    std::uint64_t filled = 0;     // nodes replaced by their mean
    std::uint64_t zeros_left = 0; // zero values the result still stores (live part)
};

ZeroFill fill_zero_leaves(const TensorTree& tree);

// A tree's least stored value and its count of 0 values, over its live cells
// (rank 3: the half tensor-tree.md §5 uses). libBSDF takes the least value as
// the Lambertian part (times pi).
struct TreeFloor {
    float least = 0;
    std::uint64_t zeros = 0;
};
TreeFloor tree_floor(const TensorTree& tree);

}  // namespace bsdf
