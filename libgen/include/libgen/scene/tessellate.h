// Curved primitives as planar polygons (MGF sph/cyl/cone/ring/torus, Radiance
// sphere/bubble/cylinder/tube/cone/cup/ring; spec/mgf-subset.md §3 and §11).
//
// Every function returns counter-clockwise loops seen from the front side; the
// front is outward unless `inward` (Radiance bubble/tube/cup, negative MGF radii).
// A ring faces along its normal. The number of segments is the smallest (from 8 up)
// whose total area is within `area_tolerance` (relative) of the exact surface area;
// the default 1e-3 is the "area error below 0.1%". Exact Embree user
// geometry is not provided: curved surfaces are always tessellated.
#pragma once

#include <vector>

#include <libreduce/basis/vec.h>

namespace bsdf {

inline constexpr double kDefaultAreaTolerance = 1e-3;

using Loop = std::vector<Vec3>;

// Open frustum from p0 (radius r0) to p1 (radius r1), r0, r1 >= 0, not both 0.
std::vector<Loop> tessellate_cone(Vec3 p0, Vec3 p1, double r0, double r1, bool inward,
                                  double area_tolerance = kDefaultAreaTolerance);
std::vector<Loop> tessellate_sphere(Vec3 centre, double r, bool inward, double area_tolerance = kDefaultAreaTolerance);
// Flat annulus (disc when rmin = 0), 0 <= rmin < rmax, facing along `normal`.
std::vector<Loop> tessellate_ring(Vec3 centre, Vec3 normal, double rmin, double rmax,
                                  double area_tolerance = kDefaultAreaTolerance);
// Torus about `axis` through `centre`, tube between distances rmin and rmax from the axis.
std::vector<Loop> tessellate_torus(Vec3 centre, Vec3 axis, double rmin, double rmax, bool inward,
                                   double area_tolerance = kDefaultAreaTolerance);

// Exact areas, for the tolerance and for tests.
double cone_area(double length, double r0, double r1);
double sphere_area(double r);
double ring_area(double rmin, double rmax);
double torus_area(double rmin, double rmax);

double loops_area(const std::vector<Loop>& loops);

}  // namespace bsdf
