#include <libgen/photon_tracer.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace bsdf {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Guards against paths that never end (grazing rays wrapping around a period,
// stacks of invisible faces).
constexpr int kMaxCrossings = 100000;

// Parameter at which the ray leaves the slab [lo, hi] along one axis (inf when
// parallel); `upper` tells which plane.
double slab_exit(double o, double d, double lo, double hi, bool& upper) {
    if (d > 0) { upper = true; return (hi - o) / d; }
    if (d < 0) { upper = false; return (lo - o) / d; }
    return kInf;
}

}  // namespace

PhotonTracer::PhotonTracer(const Scene& scene, const EmbreeScene& rt, Bounds box, TraceConfig config)
    : scene_(scene), rt_(rt), box_(box), config_(config) {
    Bounds all = box;
    const Bounds sb = scene.bounds();
    if (!sb.empty()) {
        all.extend(sb.lo);
        all.extend(sb.hi);
    }
    zlo_ = all.lo.z - 1e-4;
    zhi_ = all.hi.z + 1e-4;
    // Embree works in float: continuation rays start this far off the surface, well
    // above float rounding at the scene's coordinates and far below any feature.
    double scale = 0;
    for (int k = 0; k < 3; ++k) scale = std::max({scale, std::fabs(all.lo[k]), std::fabs(all.hi[k])});
    eps_ = std::max(scale, 1e-3) * 2e-6;
    normals_.resize(scene.triangles.size());
    for (std::size_t t = 0; t < normals_.size(); ++t) normals_[t] = scene.normal(std::uint32_t(t));
}

PhotonResult PhotonTracer::trace(Vec3 org, Vec3 dir, Rng& rng) const {
    PhotonResult r;
    r.weight = 1;
    r.rgb = Rgb::grey(1);
    int diffuse = 0, reflections = 0;
    const double px = box_.hi.x - box_.lo.x, py = box_.hi.y - box_.lo.y;
    const bool wrap_x = (config_.periodic & periodic_x) && px > 0;
    const bool wrap_y = (config_.periodic & periodic_y) && py > 0;
    double tnear = 0;
    for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
        // In periodic mode the ray is traced only to the first side plane it crosses.
        double tside = kInf;
        int axis = -1;
        bool upper = false;
        if (wrap_x) {
            bool u = false;
            const double t = slab_exit(org.x, dir.x, box_.lo.x, box_.hi.x, u);
            if (t < tside) { tside = t; axis = 0; upper = u; }
        }
        if (wrap_y) {
            bool u = false;
            const double t = slab_exit(org.y, dir.y, box_.lo.y, box_.hi.y, u);
            if (t < tside) { tside = t; axis = 1; upper = u; }
        }
        const RayHit h = rt_.intersect(org, dir, tnear, std::max(tside, tnear));
        ++r.rays;
        if (!h.hit) {
            bool zu = false;
            const double tz = slab_exit(org.z, dir.z, zlo_, zhi_, zu);
            if (axis >= 0 && tside < tz) {
                // Re-enter through the opposite side plane of the period.
                org = org + dir * tside;
                if (axis == 0) org.x = upper ? box_.lo.x : box_.hi.x;
                else org.y = upper ? box_.lo.y : box_.hi.y;
                tnear = 0;
                continue;
            }
            if (dir.z == 0) return r;  // horizontal: no receiver (lost)
            r.fate = Fate::escaped;
            r.direction = dir;
            return r;
        }
        const Vec3 p = org + dir * h.t;
        const Vec3 ng = normals_[h.triangle];
        const Side side = side_of(dir, ng);
        const Material& m = scene_.material(h.triangle, side);
        if (m.is_invisible()) {
            // Step across the surface along its normal, keep the direction.
            const Vec3 off = ng * (dot(dir, ng) > 0 ? eps_ : -eps_);
            org = p + off;
            tnear = 0;
            continue;
        }
        const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
        const ScatterSample s = m.sample(dir, ng, side, u1, u2, u3);
        ++r.events;
        if (s.event == Event::absorb || !(s.weight > 0)) {
            r.fate = Fate::absorbed;
            return r;
        }
        if (!s.specular && ++diffuse > config_.max_diffuse) return r;
        if ((s.event == Event::reflect || !s.specular) && ++reflections > config_.max_reflections) return r;
        r.weight *= s.weight;
        if (config_.colour) r.rgb = r.rgb * s.tint;
        if (config_.weight_cutoff > 0 && r.weight < config_.weight_cutoff) {
            const double keep = r.weight / config_.weight_cutoff;
            if (rng.uniform() >= keep) {
                r.fate = Fate::absorbed;  // ended by roulette: its expectation lives on in the survivors
                r.weight = 0;
                return r;
            }
            if (config_.colour) r.rgb = r.rgb * (1 / keep);
            r.weight = config_.weight_cutoff;
        }
        dir = s.direction;
        // Leave the surface on the side the new direction points to.
        org = p + ng * (dot(dir, ng) > 0 ? eps_ : -eps_);
        tnear = 0;
    }
    return r;  // lost: too many crossings
}

}  // namespace bsdf
