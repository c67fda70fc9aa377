#include <libgen/trace/photon_tracer.h>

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
    PhotonResult out;
    PathState st;
    std::uint64_t rays = 0;
    run(org, dir, st, rng, false, rays, [&](const PhotonResult& r) { out = r; });
    out.rays = int(rays);
    return out;
}

void PhotonTracer::trace(Vec3 org, Vec3 dir, Rng& rng, std::uint64_t& rays, const PathSink& sink) const {
    PathState st;
    run(org, dir, st, rng, config_.split > 1, rays, sink);
}

void PhotonTracer::run(Vec3 org, Vec3 dir, PathState st, Rng& rng, bool may_split, std::uint64_t& rays,
                       const PathSink& sink) const {
    const double px = box_.hi.x - box_.lo.x, py = box_.hi.y - box_.lo.y;
    const bool wrap_x = (config_.periodic & periodic_x) && px > 0;
    const bool wrap_y = (config_.periodic & periodic_y) && py > 0;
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
        const RayHit h = rt_.intersect(org, dir, 0, tside);
        ++rays;
        if (!h.hit) {
            bool zu = false;
            const double tz = slab_exit(org.z, dir.z, zlo_, zhi_, zu);
            if (axis >= 0 && tside < tz) {
                // Re-enter through the opposite side plane of the period.
                org = org + dir * tside;
                if (axis == 0) org.x = upper ? box_.lo.x : box_.hi.x;
                else org.y = upper ? box_.lo.y : box_.hi.y;
                continue;
            }
            // A horizontal escape has no receiver: lost.
            sink(dir.z != 0 ? end_of(st, Fate::escaped, dir) : end_of(st, Fate::lost));
            return;
        }
        const Vec3 p = org + dir * h.t;
        const Vec3 ng = normals_[h.triangle];
        const Side side = side_of(dir, ng);
        const Material& m = scene_.material(h.triangle, side);
        if (m.is_invisible()) {
            // Step across the surface along its normal, keep the direction.
            org = leave(p, ng, dir);
            continue;
        }
        if (may_split && splittable(m)) {
            // Radiance-style splitting at the first diffusing surface (genbsdf.md §7:
            // rcontrib's ambient sampling): K children with stratified lobe choice and
            // directions (a 3-D Kronecker lattice, randomly shifted), weight 1/K each.
            const int K = config_.split;
            const std::uint64_t s1 = rng.next_u64(), s2 = rng.next_u64(), s3 = rng.next_u64();
            const std::uint64_t step1 = ~std::uint64_t(0) / std::uint64_t(K) + 1;
            for (int k = 0; k < K; ++k) {
                const auto kk = std::uint64_t(k);
                const double u1 = u64_to_unit(kk * step1 + s1);
                const double u2 = u64_to_unit(kk * kR2Step1 + s2);
                const double u3 = u64_to_unit(kk * kR2Step2 + s3);
                PathState child{st.weight / K, st.rgb * (1.0 / K), st.diffuse, st.reflections, st.events};
                Vec3 cdir;
                if (!scatter(m, dir, ng, side, u1, u2, u3, child, cdir, rng, sink)) continue;
                run(leave(p, ng, cdir), cdir, child, rng, false, rays, sink);
            }
            return;
        }
        const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
        if (!scatter(m, dir, ng, side, u1, u2, u3, st, dir, rng, sink)) return;
        // Leave the surface on the side the new direction points to.
        org = leave(p, ng, dir);
    }
    sink(end_of(st, Fate::lost));  // too many crossings
}

PhotonResult PhotonTracer::end_of(const PathState& st, Fate fate, Vec3 direction) {
    PhotonResult r;
    r.fate = fate;
    r.direction = direction;
    r.weight = st.weight;
    r.rgb = st.rgb;
    r.events = st.events;
    return r;
}

bool PhotonTracer::splittable(const Material& m) const {
    switch (m.type()) {
    case MaterialType::plastic:
    case MaterialType::metal:
    case MaterialType::trans: return true;
    default: return false;
    }
}

bool PhotonTracer::scatter(const Material& m, Vec3 d, Vec3 ng, Side side, double u1, double u2, double u3,
                           PathState& st, Vec3& out_dir, Rng& rng, const PathSink& sink) const {
    ScatterSample s = m.sample(d, ng, side, u1, u2, u3);
    for (int tries = 1; s.rejected && tries < kSpecularTries; ++tries) {
        const double v2 = rng.uniform(), v3 = rng.uniform();
        s = m.sample(d, ng, side, u1, v2, v3);
    }
    ++st.events;
    if (s.event == Event::absorb || !(s.weight > 0)) {
        PhotonResult end = end_of(st, Fate::absorbed);
        if (config_.colour) end.rgb = st.rgb * s.tint;  // the absorbed RGB (material.h)
        sink(end);
        return false;
    }
    // -ab counts ambient (Lambertian) bounces only: Radiance traces rough specular
    // samples as SPECULAR rays, outside the ambient depth (genbsdf.md §7).
    if ((s.lambertian && ++st.diffuse > config_.max_diffuse) ||
        ((s.event == Event::reflect || !s.specular) && ++st.reflections > config_.max_reflections)) {
        // Lost is what this event would have carried on.
        PhotonResult end = end_of(st, Fate::lost);
        end.weight *= s.weight;
        if (config_.colour) end.rgb = st.rgb * s.tint;
        sink(end);
        return false;
    }
    st.weight *= s.weight;
    if (config_.colour) st.rgb = st.rgb * s.tint;
    if (config_.weight_cutoff > 0 && st.weight < config_.weight_cutoff) {
        const double keep = st.weight / config_.weight_cutoff;
        if (rng.uniform() >= keep) {
            // Ended by roulette: its expectation lives on in the survivors.
            PhotonResult end = end_of(st, Fate::absorbed);
            end.weight = 0;
            end.rgb = {};
            sink(end);
            return false;
        }
        if (config_.colour) st.rgb = st.rgb * (1 / keep);
        st.weight = config_.weight_cutoff;
    }
    out_dir = s.direction;
    return true;
}

}  // namespace bsdf
