// Planar polygons: the checks the readers report (degenerate, non-planar) and the
// triangulation the scene stores. A polygon is a closed loop of points; its front is
// the side from which the loop runs counter-clockwise (right-hand rule), the normal
// is Newell's (robust for concave and slightly non-planar loops).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <libreduce/basis/vec.h>

namespace bsdf {

struct PolygonInfo {
    Vec3 normal;              // unit Newell normal (zero vector when degenerate)
    double area = 0;          // area of the projection on the Newell plane
    double max_deviation = 0; // largest distance of a point from the mean plane
    double extent = 0;        // largest distance of a point from the first point
    bool degenerate() const { return !(area > 0); }
    // Non-planar when a point leaves the plane by more than `rel` of the extent.
    bool nonplanar(double rel = 1e-3) const { return max_deviation > rel * extent; }
};

PolygonInfo analyse_polygon(std::span<const Vec3> pts);

// Triangles (indices into pts) covering the polygon, each counter-clockwise about
// the polygon's normal; ear clipping in the Newell plane, so concave loops and the
// seams of faces with holes (mgf-subset.md §5) work. Zero-area triangles are left
// out; the result is empty for a degenerate polygon.
std::vector<std::array<std::uint32_t, 3>> triangulate_polygon(std::span<const Vec3> pts);

}  // namespace bsdf
