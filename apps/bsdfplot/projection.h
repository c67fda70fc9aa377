// The hemisphere pictures' projection: Lambert's azimuthal equal-area map of
// a hemisphere onto the unit disk, and the disk's place on the page.
//
// Conventions (libreduce/basis/vec.h, spec/xml-format.md §5.1): directions point
// away from the surface; theta is measured from the normal of the hemisphere the
// direction lies in (+Z for z > 0, -Z for z < 0). Both hemispheres are drawn as
// seen from the front (+Z): +X to the right, +Y up, azimuth phi = atan2(y, x)
// counter-clockwise from +X, so a back (-Z) direction is drawn where its (x, y)
// points and straight-through light (o = -i) lands opposite the source's
// azimuth.
//
// Lambert azimuthal equal-area (Snyder, "Map Projections: A Working Manual",
// USGS 1987, §24), scaled so that the horizon is the unit circle:
//   r = sqrt(2) sin(theta / 2) = sqrt(1 - |z|),   (x, y) scaled by r / sin(theta).
// Equal area: a region of the disk of area A holds the solid angle 2A (the
// hemisphere's 2 pi sr fill the disk's pi).
#pragma once

#include <libreduce/basis/vec.h>

namespace bsdfplot {

// Unit direction (either hemisphere) -> point of the unit disk.
bsdf::Point2 direction_to_disk(bsdf::Vec3 d);
// Point of the unit disk -> unit direction on `side` (+1: z >= 0, -1: z <= 0);
// the inverse of direction_to_disk. Points outside the disk are pulled onto the
// horizon.
bsdf::Vec3 disk_to_direction(bsdf::Point2 p, int side);

// Radius of the ring of polar angle theta (radians, 0..pi/2), and its inverse.
double theta_to_radius(double theta);
double radius_to_theta(double r);

// A point of the page in pixels (PNG) or points (SVG, PDF): x to the right, y
// down, the page's top-left corner at (0, 0); pixel (i, j) covers
// [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5).
struct PagePoint {
    double x = 0, y = 0;
};

// Where the unit disk lies on the page.
struct DiskLayout {
    double cx = 0, cy = 0;  // centre
    double radius = 1;      // horizon radius
};

// Disk point -> page point (disk +Y is page up), and its inverse.
PagePoint disk_to_page(bsdf::Point2 p, const DiskLayout& layout);
bsdf::Point2 page_to_disk(PagePoint q, const DiskLayout& layout);

}  // namespace bsdfplot
