// Direction pairs <-> tensor-tree coordinates and full-resolution grid cells,
// for rank 4 (anisotropic) and rank 3 (isotropic); spec/tensor-tree.md §3-4.
//
// Vectors are unit length and point away from the surface. The incident
// coordinates describe the propagation direction -i, so straight-through
// transmission (o = -i) and mirror reflection (o = (-i.x,-i.y,i.z)) land on the
// diagonal. Which hemisphere each vector lies in is implied by the component
// (tensor-tree.md §3.1); only x and y enter the maps.
//
// Rank 4: (p0,p1) = D2S(-i.x,-i.y), (p2,p3) = D2S(o.x,o.y).
// Rank 3: p0 = (0.5-1e-6) - 0.5*|i.xy|, (p1,p2) = D2S of o rotated so that the
//         horizontal propagation direction points along +X. Only p0 < 0.5 is live.
#pragma once

#include <array>
#include <cstdint>

#include <libreduce/basis/vec.h>

namespace bsdf {

// A point of the tensor-tree hypercube [0,1)^R; only the first `rank` entries used.
using TreePoint = std::array<double, 4>;

// The incident coordinates alone: rank 4 (x_in, y_in) = disk_to_square(-in.x,
// -in.y); rank 3 x_in = (0.5 - FTINY) - sin(theta)/2 with Radiance's FTINY 1e-6.
Point2 rank4_incident_coords(Vec3 in);
double rank3_incident_coord(Vec3 in);
// Rank-4 coordinates of a direction pair.
TreePoint rank4_coords(Vec3 in, Vec3 out);
// Rank-3 coordinates of a direction pair.
TreePoint rank3_coords(Vec3 in, Vec3 out);
inline TreePoint tree_coords(int rank, Vec3 in, Vec3 out) {
    return rank == 3 ? rank3_coords(in, out) : rank4_coords(in, out);
}

// Index of the cell of a resolution-n axis that contains coordinate p, clamped
// to [0, n-1] (Radiance does not clamp; spec/tensor-tree.md §2).
int coord_to_index(double p, int n);

// A cell of the full-resolution grid: (ix, iy, ox, oy) for rank 4, (ix, ox, oy)
// for rank 3 (the fourth entry unused).
using GridCell = std::array<int, 4>;

GridCell rank4_cell(Vec3 in, Vec3 out, int n);
GridCell rank3_cell(Vec3 in, Vec3 out, int n);

// Cell centres as bsdf2ttree samples them (tensor-tree.md §3.3, §4.2). `in_side`
// and `out_side` (+1 or -1) give the sign of z of the incident and exiting vector.
// The returned incident vector points away from the surface.
Vec3 rank4_incident_center(int ix, int iy, int n, int in_side);
Vec3 rank3_incident_center(int ix, int n, int in_side);
Vec3 exiting_center(int ox, int oy, int n, int out_side);

// Incident direction (pointing away from the surface) whose propagation
// direction projects to square point s: the inverse of the rank-4 incident map.
Vec3 incident_from_square(Point2 s, int in_side);
// Exiting direction whose projection is square point s: the inverse of the
// exiting map.
Vec3 exiting_from_square(Point2 s, int out_side);

}  // namespace bsdf
