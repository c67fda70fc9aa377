// The device checks of genBSDF (spec/genbsdf.md §2) on a bounding box
// x0 x1 y0 y1 z0 z1 (the scene's, or -dim's): +Z points into the room and the
// device must lie at z <= 0 with its interior face at z = 0.
#pragma once

#include <string>
#include <vector>

#include <libgen/scene/scene.h>

namespace bsdf {

struct DeviceCheck {
    Bounds box;
    std::vector<std::string> warnings;  // "Device extends into room", "Device far behind Z==0 plane"
    double thickness() const { return -box.lo.z; }   // t = -z0, as written to the XML
    double width() const { return box.hi.x - box.lo.x; }
    double height() const { return box.hi.y - box.lo.y; }
};

// Throws InputError("Device entirely inside room!") when z0 >= 0, and for an empty box.
DeviceCheck check_device(const Bounds& box);

// The first difference between the geometry of two scenes (genbsdf --band: the
// bands' scenes may differ in their materials only): the face count, or the first
// face whose vertex count or positions (exactly, in order) differ, described for
// a message; empty when the faces are the same.
std::string first_geometry_difference(const Scene& a, const Scene& b);

}  // namespace bsdf
