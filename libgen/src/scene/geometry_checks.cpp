#include <libgen/scene/geometry_checks.h>

#include <libreduce/core/error.h>

namespace bsdf {

DeviceCheck check_device(const Bounds& box) {
    if (box.empty()) throw InputError("scene has no surfaces");
    DeviceCheck c;
    c.box = box;
    const double x0 = box.lo.x, x1 = box.hi.x, y0 = box.lo.y, y1 = box.hi.y, z0 = box.lo.z, z1 = box.hi.z;
    if (z0 >= 0) throw InputError("Device entirely inside room!");
    if (z1 > 1e-5)
        c.warnings.push_back("Device extends into room");
    else if (z1 * z1 > 0.01 * (x1 - x0) * (y1 - y0))
        c.warnings.push_back("Device far behind Z==0 plane");
    return c;
}

}  // namespace bsdf
