// Direction <-> tensor-tree coordinates, spec/tensor-tree.md §3 (rank 4) and §4
// (rank 3), cell centres as Radiance's bsdf2ttree samples them.
#include <libreduce/basis/tensor_coords.h>

#include <algorithm>
#include <cmath>

#include <libreduce/basis/shirley_chiu.h>

namespace bsdf {

Point2 rank4_incident_coords(Vec3 in) { return disk_to_square({-in.x, -in.y}); }

double rank3_incident_coord(Vec3 in) { return (0.5 - 1e-6) - 0.5 * std::sqrt(in.x * in.x + in.y * in.y); }

TreePoint rank4_coords(Vec3 in, Vec3 out) {
    const Point2 a = rank4_incident_coords(in);
    const Point2 b = disk_to_square({out.x, out.y});
    return {a.x, a.y, b.x, b.y};
}

TreePoint rank3_coords(Vec3 in, Vec3 out) {
    const double p0 = rank3_incident_coord(in);
    // Rotate about +Z so the horizontal propagation direction points along +X.
    const double ang = -std::atan2(-in.y, -in.x);
    const double c = std::cos(ang), s = std::sin(ang);
    const Point2 b = disk_to_square({out.x * c - out.y * s, out.x * s + out.y * c});
    return {p0, b.x, b.y, 0.0};
}

int coord_to_index(double p, int n) {
    const double f = std::trunc(p * n);  // trunc toward zero, then clamp
    if (!(f >= 0)) return 0;
    if (f >= n) return n - 1;
    return int(f);
}

GridCell rank4_cell(Vec3 in, Vec3 out, int n) {
    const TreePoint p = rank4_coords(in, out);
    return {coord_to_index(p[0], n), coord_to_index(p[1], n), coord_to_index(p[2], n), coord_to_index(p[3], n)};
}

GridCell rank3_cell(Vec3 in, Vec3 out, int n) {
    const TreePoint p = rank3_coords(in, out);
    return {coord_to_index(p[0], n), coord_to_index(p[1], n), coord_to_index(p[2], n), 0};
}

static Vec3 lift(Point2 d, int side) {
    const double z2 = 1.0 - d.x * d.x - d.y * d.y;
    return {d.x, d.y, side * std::sqrt(std::max(0.0, z2))};
}

Vec3 incident_from_square(Point2 s, int in_side) {
    const Point2 d = square_to_disk(s);
    return lift({-d.x, -d.y}, in_side);
}

Vec3 exiting_from_square(Point2 s, int out_side) { return lift(square_to_disk(s), out_side); }

Vec3 rank4_incident_center(int ix, int iy, int n, int in_side) {
    // S2D(1-u, 1-v) = -S2D(u, v): the incident sign flip (tensor-tree.md §3.3).
    return lift(square_to_disk({1.0 - (ix + 0.5) / n, 1.0 - (iy + 0.5) / n}), in_side);
}

Vec3 rank3_incident_center(int ix, int n, int in_side) {
    const double x = 2.0 * (ix + 0.5) / n - 1.0;
    const double y = (ix % 2 == 0) ? -0.5 / n : 0.5 / n;  // the alternating "zipper" offset
    return {x, y, in_side * std::sqrt(std::max(0.0, 1.0 - x * x - y * y))};
}

Vec3 exiting_center(int ox, int oy, int n, int out_side) {
    return lift(square_to_disk({(ox + 0.5) / n, (oy + 0.5) / n}), out_side);
}

}  // namespace bsdf
