// One incident slice of a BSDF block as the hemisphere view draws it: f(in, out)
// sampled at the page's pixels over the block's exiting hemisphere, the marked
// directions, and the outlines of the data's cells in the slice.
//
// Conventions (libreduce/bsdf/bsdf.h, spec/xml-format.md §5.1): blocks are named
// by Radiance's slots, tf = XML "Transmission Back" (light arriving on +Z), tb =
// "Transmission Front" (arriving on -Z), rf = "Reflection Back" (+Z side), rb =
// "Reflection Front" (-Z side). Both vectors point away from the surface: the
// incident vector points toward the light, so straight-through light leaves
// along o = -in and a mirror reflects to o = (-in.x, -in.y, in.z).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <libreduce/bsdf/bsdf.h>

#include "projection.h"

namespace bsdfplot {

// A direction as the user gives it, in degrees: polar angle from the normal of
// the side it lies on, azimuth counter-clockwise from +X.
struct Angles {
    double theta = 0, phi = 0;
};

// "tf", "tb", "rf", "rb" <-> blocks.
std::optional<bsdf::BlockDirection> parse_block(std::string_view radiance_name);
std::string_view block_name(bsdf::BlockDirection d);

// The incident vector of `block` for angles on its incident side.
bsdf::Vec3 incident_vector(bsdf::BlockDirection block, Angles a);

// f at the centre of every page pixel whose centre lies strictly inside the
// disk (|p| < 1 after page_to_disk), the exiting vector being
// disk_to_direction(p) on the block's exiting side. Values are row-major over the
// pixel box [x0, x0 + width) x [y0, y0 + height); pixels outside the disk hold NaN
// and take no part in the extremes.
struct SliceRaster {
    int x0 = 0, y0 = 0, width = 0, height = 0;
    std::vector<double> f;
    double min = 0, max = 0;
    double min_positive = 0;  // smallest value > 0; 0 when there is none
};

SliceRaster sample_slice(const bsdf::Bsdf& bsdf, bsdf::BlockDirection block, bsdf::Vec3 in, const DiskLayout& disk);

// The marked directions that lie in the drawn (exiting) hemisphere, as disk
// points: the mirror direction and the retro direction (o = in, back toward the
// light) for reflection blocks, the straight-through direction for transmission
// blocks. Mirror and straight-through share their (x, y), so one of them is
// always in the other hemisphere.
struct Marks {
    std::optional<bsdf::Point2> mirror, straight, retro;
};
Marks marks_of(bsdf::BlockDirection block, bsdf::Vec3 in);

// Outlines of the stored data's cells in the slice, as polylines of disk points:
// the exiting basis's patches for a Klems matrix (band rings and patch
// boundaries, klems.md §1-2), the leaf cells whose incident extent holds `in`
// for a tensor tree (TensorTree::for_each_cell_at, tensor-tree.md §3-6).
using Polyline = std::vector<bsdf::Point2>;
std::vector<Polyline> cell_outlines(const bsdf::Bsdf& bsdf, bsdf::BlockDirection block, bsdf::Vec3 in);

}  // namespace bsdfplot
