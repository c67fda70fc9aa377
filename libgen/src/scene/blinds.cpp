#include <libgen/scene/blinds.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <libreduce/core/error.h>

namespace bsdf {

namespace {

void validate(const BlindSpec& s) {
    if (!(s.slat_width > 0) || !(s.pitch > 0) || !(s.length > 0)) throw UsageError("slat width, pitch and length must be positive");
    if (s.slats < 1) throw UsageError("at least one slat is needed");
    if (s.curvature_radius != 0 && !(s.curvature_radius >= s.slat_width / 2))
        throw UsageError("curvature radius must be 0 (flat) or at least half the slat width");
    if (s.curvature_radius != 0 && s.facets < 1) throw UsageError("a curved slat needs at least 1 facet");
    if (!(std::fabs(s.tilt_deg) <= 90)) throw UsageError("tilt must be within [-90, 90] degrees");
}

// Cross-section of one slat centred at the origin, in (y, z).
std::vector<Point2> profile(const BlindSpec& s) {
    const double t = s.tilt_deg * kPi / 180;
    const Point2 u{-std::sin(t), std::cos(t)}, n{std::cos(t), std::sin(t)};
    std::vector<Point2> p;
    if (s.curvature_radius == 0) {
        const double h = s.slat_width / 2;
        p = {{-h * u.x, -h * u.y}, {h * u.x, h * u.y}};
        return p;
    }
    const double R = s.curvature_radius, a = std::asin(s.slat_width / (2 * R));
    for (int i = 0; i <= s.facets; ++i) {
        const double phi = -a + 2 * a * i / s.facets;
        const double along = R * std::sin(phi), up = R * std::cos(phi) - R * std::cos(a);
        p.push_back({along * u.x + up * n.x, along * u.y + up * n.y});
    }
    return p;
}

// Extent of a slat profile: its lowest and highest y (across the blind) and
// its highest z.
struct Extent {
    double ylo = 1e300, yhi = -1e300, zhi = -1e300;
};
Extent extent(const std::vector<Point2>& prof) {
    Extent e;
    for (const Point2& q : prof) {
        e.ylo = std::min(e.ylo, q.x);
        e.yhi = std::max(e.yhi, q.x);
        e.zhi = std::max(e.zhi, q.y);
    }
    return e;
}

}  // namespace

Scene make_blinds(const BlindSpec& s) {
    validate(s);
    const std::vector<Point2> prof = profile(s);
    const Extent ext = extent(prof);
    const double ymin = ext.ylo, zmax = ext.zhi;
    Scene scene;
    scene.meters_per_unit = s.meters_per_unit;
    Material m = Material::from_mgf(s.material_name, s.material);
    const bool one_sided = s.material.sides == 1 && m.type() != MaterialType::dielectric;
    const std::uint32_t mi = scene.add_material(std::move(m));
    const std::uint32_t back = one_sided ? kInvisibleMaterial : mi;
    const double x0 = -s.length / 2, x1 = s.length / 2;
    for (int k = 0; k < s.slats; ++k) {
        const std::uint32_t obj = scene.object_index("slat" + std::to_string(k + 1));
        const double dy = k * s.pitch - ymin, dz = -zmax;
        for (std::size_t i = 0; i + 1 < prof.size(); ++i) {
            const Point2 a = prof[i], b = prof[i + 1];
            // Loop order makes the upper side n the front (see the header).
            const std::uint32_t v[4] = {scene.add_vertex({x0, a.x + dy, a.y + dz}), scene.add_vertex({x0, b.x + dy, b.y + dz}),
                                        scene.add_vertex({x1, b.x + dy, b.y + dz}), scene.add_vertex({x1, a.x + dy, a.y + dz})};
            scene.add_face(v, mi, back, obj);
        }
    }
    return scene;
}

double blind_open_fraction(const BlindSpec& s) {
    validate(s);
    const Extent e = extent(profile(s));
    const double lo = e.ylo, hi = e.yhi;
    const double h = hi - lo;  // projected height of one slat
    const double total = (s.slats - 1) * s.pitch + h;
    const double blocked = h >= s.pitch ? total : s.slats * h;
    return std::max(0.0, 1 - blocked / total);
}

double blind_open_fraction_infinite(const BlindSpec& s) {
    validate(s);
    const Extent e = extent(profile(s));
    const double lo = e.ylo, hi = e.yhi;
    return std::max(0.0, 1 - (hi - lo) / s.pitch);
}

}  // namespace bsdf
