// The 2-D Hilbert curve used by Radiance's tensor-tree sampling
// (spec/tensor-tree.md §9.1): Doug Moore's Butz-style curve, which for two
// dimensions is the textbook d2xy/xy2d curve with the coordinates swapped
// (Moore index of (X, Y) = textbook index of (Y, X)). It starts at (0, 0), ends at
// (0, 2^b - 1), and visits the top-level quadrants in the order (0,0), (1,0),
// (1,1), (0,1).
//
// The curve nests across bit depths: hilbert_index(X, Y, b) >> 2 equals
// hilbert_index(X >> 1, Y >> 1, b - 1), so every dyadically aligned square cell
// occupies one contiguous index range at any depth.
#pragma once

#include <cstdint>

namespace bsdf {

// Index of grid point (x, y) on the curve of 2^bits x 2^bits points, bits in 1..32.
std::uint64_t hilbert_index(std::uint32_t x, std::uint32_t y, int bits);
// The inverse: the point at index h.
void hilbert_point(std::uint64_t h, int bits, std::uint32_t& x, std::uint32_t& y);

}  // namespace bsdf
