// Radiance's genblinds as a library call, for `!genblinds ...` lines in a
// Radiance scene when Radiance is not installed (issue 21). Its command line and
// output, from Radiance's genblinds(1):
//     genblinds mat name depth width height N angle [-r|+r rcurv]
// N slats of `depth` (the slat's cross-section chord) and `width` (along Y),
// stacked along Z over `height` (slat n, 1..N, at z = height (n - 1/2) / N), each
// a polygon from (0, 0, 0) and (0, width, 0) to its other edge at
// depth (cos angle, 0, sin angle); with -r rcurv (+r: the other way) a curved
// slat of radius |rcurv|, cut into facets of at most 3 degrees of arc. Surfaces
// are named name.n.k (slat n, facet k), in Radiance's polygon syntax, after a
// comment line holding the command.
#pragma once

#include <string>
#include <vector>

namespace bsdf {

// `args` are the words after "genblinds". Throws UsageError with genblinds'
// usage line for a wrong argument count, and for sizes that give no slat.
std::string radiance_genblinds(const std::vector<std::string>& args);

}  // namespace bsdf
