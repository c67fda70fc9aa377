// Directional-hemispherical transmittance and reflectance against the incident
// polar angle (Bsdf::direct_hemi, Radiance's SDdirectHemi; xml-format.md §5.2),
// for light arriving on either side at the four principal azimuths.
//
// The incident vector points toward the light (bsdf.h): side +1 is light
// arriving on +Z (Radiance's front, WINDOW's back or room side), side -1 on -Z.
// Where a side's transmission block is missing the library answers from the
// other one by reciprocity; a TensorTree3 cannot be integrated from its
// non-native side and gives 0 there (xml-format.md §5.2).
#pragma once

#include <vector>

#include <libreduce/bsdf/bsdf.h>

namespace bsdfplot {

struct DirectionalCurve {
    int side = 1;               // +1: light arriving on +Z
    bool transmission = true;   // T, else R
    double phi = 0;             // azimuth of the incident vector, degrees
    std::vector<double> theta;  // degrees
    std::vector<double> value;
};

inline constexpr double kPrincipalAzimuths[4] = {0, 90, 180, 270};

// Curves in the order side (+1, -1), quantity (T, R), azimuth (0, 90, 180, 270),
// each at theta = 0, step, 2 step, ... below 90 degrees, and at 89.9.
std::vector<DirectionalCurve> directional_curves(const bsdf::Bsdf& bsdf, double step_degrees = 0.5);

}  // namespace bsdfplot
