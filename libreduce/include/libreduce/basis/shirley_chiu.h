// The Shirley-Chiu concentric map between the unit square and the unit disk,
// exactly as Radiance implements it (spec/tensor-tree.md §2; Shirley & Chiu,
// "A low distortion map between disk and square", JGT 1997).
//
// The square's first coordinate runs along the local +X axis, the second along
// +Y; no axis swap or flip. The map is area preserving: a square region of area A
// maps to a disk region of area pi*A, its projected solid angle. Radiance scales
// the radius by 0.9999999999999, so unit horizontal vectors map to square
// coordinates about 5e-14 outside [0,1]: callers clamp grid indices.
#pragma once

#include <libreduce/basis/vec.h>

namespace bsdf {

inline constexpr double kShirleyChiuRadiusScale = 0.9999999999999;

// Square [0,1]^2 -> disk of radius (almost) 1.
Point2 square_to_disk(Point2 s);
// Disk -> square; the exact inverse of square_to_disk.
Point2 disk_to_square(Point2 d);

}  // namespace bsdf
