#include <libgen/scene/geometry_checks.h>

#include <cstdio>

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

std::string first_geometry_difference(const Scene& a, const Scene& b) {
    if (a.faces.size() != b.faces.size())
        return std::to_string(a.faces.size()) + " faces against " + std::to_string(b.faces.size());
    auto point = [](Vec3 p) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "(%.9g %.9g %.9g)", p.x, p.y, p.z);
        return std::string(buf);
    };
    for (std::size_t f = 0; f < a.faces.size(); ++f) {
        const auto &la = a.faces[f].loop, &lb = b.faces[f].loop;
        const std::string which = "face " + std::to_string(f + 1) + " (object '" + a.objects[a.faces[f].object] + "')";
        if (la.size() != lb.size())
            return which + " has " + std::to_string(la.size()) + " vertices against " + std::to_string(lb.size());
        for (std::size_t k = 0; k < la.size(); ++k) {
            const Vec3 p = a.vertices[la[k]], q = b.vertices[lb[k]];
            if (!(p.x == q.x && p.y == q.y && p.z == q.z))
                return which + " vertex " + std::to_string(k + 1) + " is " + point(p) + " against " + point(q);
        }
    }
    return {};
}

}  // namespace bsdf
