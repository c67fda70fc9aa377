// Venetian blinds as a scene: flat or curved slats of any width, pitch, tilt and
// material (the generator behind apps/genblinds and models/venetian_blind.mgf).
//
// Conventions (genbsdf.md §2): slats run along X; they are stacked along Y (up) at
// `pitch`; the device lies at z <= 0 with its room-side extreme at z = 0 and its
// lowest point at y = 0, centred in x. A slat's cross-section runs from its exterior
// edge to its room-side edge along u = (0, -sin(tilt), cos(tilt)): tilt 0 is open
// (horizontal slats), tilt 90 closed, positive tilt lowers the room-side edge. The
// front of a slat is its upper side, n = (0, cos(tilt), sin(tilt)); a curved slat is
// an arc of the given radius through both edges, bulging toward n (crown up).
#pragma once

#include <iosfwd>
#include <string>

#include <libgen/scene/material.h>
#include <libgen/scene/scene.h>

namespace bsdf {

struct BlindSpec {
    double slat_width = 0.025;    // chord of the slat cross-section (scene units)
    double pitch = 0.02;          // distance between slats along Y
    double tilt_deg = 30;
    double curvature_radius = 0;  // 0: flat; otherwise the arc radius (>= slat_width / 2)
    int facets = 8;               // planar facets per curved slat (1 when flat)
    int slats = 20;
    double length = 0.4;          // along X
    std::string material_name = "slat";
    MgfMaterial material = [] { MgfMaterial m; m.rd = 0.7; return m; }();
    double meters_per_unit = 1;
};

// Throws UsageError for impossible values (non-positive sizes, radius below half the
// width, fewer than 1 slat).
Scene make_blinds(const BlindSpec& spec);

// Fraction of the bounding-box aperture (x0..x1, y0..y1) through which light
// travelling along -Z passes without touching a slat (union of the slats' projections
// on Y), and the same for an infinite array (1 - projected height / pitch, >= 0).
double blind_open_fraction(const BlindSpec& spec);
double blind_open_fraction_infinite(const BlindSpec& spec);

}  // namespace bsdf
