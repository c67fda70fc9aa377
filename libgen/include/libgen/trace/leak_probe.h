// The measurement behind EmbreeScene's choice of mode (kFastLeakLimit,
// embree_scene.h): a slat of many shared edges, and the rays aimed inside it that
// find no hit. scripts/embree_leak prints it; embree_scene_test checks the bound.
#pragma once

#include <cstdint>

#include <libgen/scene/scene.h>
#include <libgen/trace/embree_scene.h>

namespace bsdf {

// A 3 m x 4 cm slat (x in [-1.5, 1.5], 4 cm across), tilted 20 degrees about x,
// as n x n quads (2 n^2 triangles, each quad split along one diagonal).
Scene tessellated_slat(int n);

// Of `rays` rays aimed at points at least 1 % of the slat's width inside
// tessellated_slat's slat, from directions uniform in solid angle within 80
// degrees of its normal (no grazing ray), those `rt` finds no hit for: each one
// went through an edge. The rays are a fixed function of `seed`.
long leaked_rays(const EmbreeScene& rt, long rays, std::uint64_t seed);

}  // namespace bsdf
