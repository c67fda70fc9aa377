#include <libgen/trace/photon_tracer.h>

#include <algorithm>
#include <cassert>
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

// What a child of a split does, in the order in which Material::sample gives the
// lobes their intervals of u1 (diffuse R, diffuse T, specular R and T, then
// absorption), so the kind never falls as u1 rises; photon_tracer_test checks it
// for every diffusing material type.
// Where a transmission at p on material m leaves from: p, or for a BSDF proxy
// with a thickness t, p - t ng, past the proxied geometry (bsdf_layer.h).
Vec3 transmitted_from(const Material& m, Vec3 p, Vec3 ng) {
    const BsdfLayer* l = m.layer();
    return l && l->thickness() != 0 ? p - ng * l->thickness() : p;
}

enum Kind : int { lambert_r = 0, lambert_t = 1, specular = 2, absorbed = 3 };
// The kind of Material::Choice::lobe's lobe k: its diffuse lobes are the
// Lambertian ones (a rough reflection drawn below the surface is still lobe 2,
// specular), 4 is absorption.
Kind kind_of_lobe(int k) {
    return k == 0 ? lambert_r : k == 1 ? lambert_t : k == 4 ? absorbed : specular;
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
    trace(org, dir, rng, rays, sink, config_.split);
}

void PhotonTracer::trace(Vec3 org, Vec3 dir, Rng& rng, std::uint64_t& rays, const PathSink& sink, int split) const {
    PathState st;
    st.split = split;
    run(org, dir, st, rng, split > 1, rays, sink);
}

void PhotonTracer::trace(Vec3 org, Vec3 dir, Rng& rng, std::uint64_t& rays, const PathSink& sink, int split,
                         const SplitPoints& points) const {
    PathState st;
    st.split = split;
    st.points = &points;
    run(org, dir, st, rng, split > 1, rays, sink);
}

double PhotonTracer::side_exit(Vec3 org, Vec3 dir, int& axis, bool& upper) const {
    double tside = kInf;
    axis = -1;
    upper = false;
    if ((config_.periodic & periodic_x) && box_.hi.x > box_.lo.x) {
        bool u = false;
        const double t = slab_exit(org.x, dir.x, box_.lo.x, box_.hi.x, u);
        if (t < tside) { tside = t; axis = 0; upper = u; }
    }
    if ((config_.periodic & periodic_y) && box_.hi.y > box_.lo.y) {
        bool u = false;
        const double t = slab_exit(org.y, dir.y, box_.lo.y, box_.hi.y, u);
        if (t < tside) { tside = t; axis = 1; upper = u; }
    }
    return tside;
}

void PhotonTracer::run(Vec3 org, Vec3 dir, PathState st, Rng& rng, bool may_split, std::uint64_t& rays,
                       const PathSink& sink, const RayHit* first) const {
    for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
        // In periodic mode the ray is traced only to the first side plane it crosses.
        int axis = -1;
        bool upper = false;
        const double tside = side_exit(org, dir, axis, upper);
        const RayHit h = crossing == 0 && first ? *first : rt_.intersect(org, dir, 0, tside);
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
        if (m.is_invisible() || (m.layer() && m.layer()->passes(side == Side::front, st.scattered))) {
            // Step across the surface along its normal, keep the direction (a
            // BSDF proxy hides nothing from an unscattered path).
            org = leave(p, ng, dir);
            continue;
        }
        if (may_split && splittable(m)) {
            // Radiance-style splitting (genbsdf.md §7: rcontrib's ambient sampling).
            const int k = split_count(st);
            if (k > 1) {
                if (config_.split_rule == SplitRule::first_surface)
                    split_first_surface(m, p, dir, ng, side, st, k, rng, rays, sink);
                else
                    split_lambertian(m, p, dir, ng, side, st, k, rng, rays, sink);
                return;
            }
        }
        const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
        Material::Choice scratch;
        const Material::Choice& C = m.choice(dir, ng, side, scratch, !st.scattered);
        int lo = 0, hi = -1;
        if (delta_branches(C, st.weight, lo, hi)) {
            // Branches (TraceConfig::specular_branch): the delta lobes lo..hi, each
            // with its probability's share of the path, and the rest of u1 (the
            // other lobes and absorption) drawn as one branch with the remainder.
            const double a = C.acc[lo - 1], b = C.acc[hi];
            // The rest: the other lobes, and absorption unless the lobes take
            // everything up to rounding (Choice::last), when none is left.
            const double end = C.last == -1 ? 1.0 : C.acc[3];
            const double rest = a + (end - b);
            if (rest > 1e-12) {
                // u1 uniform over the rest, [0, a) and [b, end).
                double v = u1 * rest;
                if (v >= a) v += b - a;
                PathState child = st;
                child.weight *= rest;
                child.rgb = child.rgb * rest;
                const ScatterSample s = draw(m, C, dir, ng, side, v, u2, u3, rng);
                if (apply(s, child, rng, sink)) run(next_origin(m, p, ng, s), s.direction, child, rng, may_split, rays, sink);
            }
            bool goes_on = false;
            for (int k = lo; k <= hi; ++k) {
                const double share = C.acc[k] - C.acc[k - 1];
                PathState child = st;
                child.weight *= share;
                child.rgb = child.rgb * share;
                const ScatterSample s = m.sample(C, dir, ng, side, C.acc[k - 1] + share / 2, 0.5, 0.5);
                if (!apply(s, child, rng, sink)) continue;
                if (k < hi) {
                    run(next_origin(m, p, ng, s), s.direction, child, rng, may_split, rays, sink);
                } else {  // the last branch goes on in this loop
                    st = child;
                    dir = s.direction;
                    org = next_origin(m, p, ng, s);
                    goes_on = true;
                }
            }
            if (!goes_on) return;
            continue;
        }
        const ScatterSample s = draw(m, C, dir, ng, side, u1, u2, u3, rng);
        if (!apply(s, st, rng, sink)) return;
        // Leave the surface on the side the new direction points to.
        dir = s.direction;
        org = next_origin(m, p, ng, s);
    }
    sink(end_of(st, Fate::lost));  // too many crossings
}

int PhotonTracer::split_count(const PathState& st) const {
    if (config_.split_rule == SplitRule::first_surface) return st.split;  // its children never split
    // Linear in the weight, as rcontrib's count grows with the ray weight: a
    // Lambertian child (w about 1/K) never splits again, a thinned specular child
    // carrying several children's worth does.
    return int(std::lround(st.split * st.weight));
}

void PhotonTracer::split_first_surface(const Material& m, Vec3 p, Vec3 d, Vec3 ng, Side side, const PathState& st,
                                       int K, Rng& rng, std::uint64_t& rays, const PathSink& sink) const {
    // K children with stratified lobe choice and directions (a 3-D Kronecker
    // lattice, randomly shifted), weight 1/K each, every one traced.
    const std::uint64_t s1 = rng.next_u64(), s2 = rng.next_u64(), s3 = rng.next_u64();
    const std::uint64_t step1 = ~std::uint64_t(0) / std::uint64_t(K) + 1;
    Material::Choice scratch;
    const Material::Choice& C = m.choice(d, ng, side, scratch, !st.scattered);
    for (int k = 0; k < K; ++k) {
        const auto kk = std::uint64_t(k);
        const double u1 = u64_to_unit(kk * step1 + s1);
        const double u2 = u64_to_unit(kk * kR2Step1 + s2);
        const double u3 = u64_to_unit(kk * kR2Step2 + s3);
        PathState child{st.weight / K, st.rgb * (1.0 / K), st.diffuse, st.reflections, st.events, st.split,
                        nullptr, st.scattered};
        const ScatterSample s = draw(m, C, d, ng, side, u1, u2, u3, rng);
        if (!apply(s, child, rng, sink)) continue;
        run(next_origin(m, p, ng, s), s.direction, child, rng, false, rays, sink);
    }
}

void PhotonTracer::split_lambertian(const Material& m, Vec3 p, Vec3 d, Vec3 ng, Side side, const PathState& st,
                                    int K, Rng& rng, std::uint64_t& rays, const PathSink& sink) const {
    // Child j has u1 = (j + f)/K (sorted, so the children of one kind form one
    // run of j) and (u2, u3) = point j of the R2 lattice, both randomly shifted.
    double f = rng.uniform();
    std::uint64_t s2 = rng.next_u64(), s3 = rng.next_u64();
    std::uint64_t d2 = kR2Step1, d3 = kR2Step2;  // the step from child j to j + 1
    if (const SplitPoints* q = st.points) {
        // The photon's first split: its points of the round's set (SplitPoints),
        // child j at R2 index i + j n. (Blocks of consecutive points, i K + j,
        // were tried: for fixed j they step by K times R2's steps, which for K =
        // 16 is nearly the rational slope 3/2, and each lobe's children left
        // empty stripes.)
        const std::uint64_t i = q->index;
        f = u64_to_unit(q->s1 + i * 0x9e3779b97f4a7c15ull);
        s2 = q->s2 + i * kR2Step1;
        s3 = q->s3 + i * kR2Step2;
        d2 = q->stride * kR2Step1;
        d3 = q->stride * kR2Step2;
    }
    const auto u1_of = [&](int j) { return (j + f) / K; };
    const auto u2_of = [&](int j) { return u64_to_unit(std::uint64_t(j) * d2 + s2); };
    const auto u3_of = [&](int j) { return u64_to_unit(std::uint64_t(j) * d3 + s3); };
    // One lobe choice for all the children (they share the incidence).
    Material::Choice scratch;
    const Material::Choice& C = m.choice(d, ng, side, scratch, !st.scattered);
    const auto event_at = [&](int j) { return m.sample(C, d, ng, side, u1_of(j), 0.5, 0.5); };
    // start[x]: the first child of kind x or above (kinds rise with j).
    int start[5] = {0, 0, 0, 0, K};
    for (int x = 0; x < 3; ++x) {
        int lo = start[x], hi = K;  // kind <= x below lo, > x from hi on
        while (lo < hi) {
            const int mid = lo + (hi - lo) / 2;
            if (kind_of_lobe(C.lobe(u1_of(mid))) > x) hi = mid;
            else lo = mid + 1;
        }
        start[x + 1] = lo;
    }
    const PathState base{st.weight / K, st.rgb * (1.0 / K), st.diffuse, st.reflections, st.events, st.split,
                         nullptr, st.scattered};
    // Absorbed children: one end carrying all of them (a lobe's tint is the same
    // for every u1 in it).
    if (const int n = K - start[absorbed]; n > 0) {
        const ScatterSample s = event_at(start[absorbed]);
        PathState all = base;
        ++all.events;
        PhotonResult end = end_of(all, Fate::absorbed);
        end.weight = base.weight * n;
        end.rgb = (config_.colour ? base.rgb * s.tint : base.rgb) * double(n);
        sink(end);
    }
    // Lambertian children: every one traced (the lobe's weight and tint are the
    // same for every u1 in it; the direction is Material::sample's map of (u2, u3)).
    // Their first rays go as packets (EmbreeScene's array intersect), 64 children
    // at a time; each child's path then goes on as before, in the order of j, so
    // the random streams are used as when the children were traced one by one.
    const Vec3 N = side == Side::front ? ng : -ng;
    // A BSDF proxy's transmitted children leave from behind its geometry.
    const Vec3 pt = transmitted_from(m, p, ng);
    constexpr int kChunk = 64;
    Vec3 org[kChunk], dir[kChunk];
    double tfar[kChunk];
    RayHit hit[kChunk];
    for (int x : {int(lambert_r), int(lambert_t)}) {
        if (start[x + 1] == start[x]) continue;
        ScatterSample s = event_at(start[x]);
        const Frame frame = Frame::from_normal(x == lambert_r ? N : -N);
        // A limit that ends every child of this kind (apply: the same test for each,
        // none of it on the direction) needs no directions and no rays.
        if (!passes_limits(s, base)) {
            for (int j = start[x]; j < start[x + 1]; ++j) {
                PathState child = base;
                [[maybe_unused]] const bool goes_on = apply(s, child, rng, sink);
                assert(!goes_on);
            }
            continue;
        }
        // Every child of this kind leaves the event in the same state (apply does
        // not read the direction), unless the roulette below the weight cutoff
        // draws: then each child is applied on its own.
        PathState after = base;
        const bool same = !(config_.weight_cutoff > 0 && base.weight * s.weight < config_.weight_cutoff);
        if (same) apply(s, after, rng, sink);  // passes_limits: no end, no draw
        for (int j0 = start[x]; j0 < start[x + 1]; j0 += kChunk) {
            const int cnt = std::min(kChunk, start[x + 1] - j0);
            for (int i = 0; i < cnt; ++i) {
                dir[i] = cosine_direction(frame, u2_of(j0 + i), u3_of(j0 + i));
                org[i] = leave(x == lambert_t ? pt : p, ng, dir[i]);
                int axis;
                bool upper;
                tfar[i] = side_exit(org[i], dir[i], axis, upper);
            }
            rt_.intersect(org, dir, tfar, cnt, hit);
            for (int i = 0; i < cnt; ++i) {
                s.direction = dir[i];
                PathState child = after;
                if (!same && !apply(s, child, rng, sink)) continue;
                run(org[i], dir[i], child, rng, true, rays, sink, &hit[i]);
            }
        }
    }
    // Specular children: a systematic sample of `keep` of the n, each standing for
    // n/keep of them (every one is kept with probability keep/n).
    const int n = start[absorbed] - start[specular];
    if (n == 0) return;
    const int keep = std::min(n, std::max(1, config_.split_specular));
    const double stride = double(n) / keep, offset = rng.uniform() * stride;
    for (int i = 0; i < keep; ++i) {
        const int j = start[specular] + std::min(n - 1, int(offset + i * stride));
        PathState child = base;
        child.weight *= stride;
        child.rgb = child.rgb * stride;
        const ScatterSample s = draw(m, C, d, ng, side, u1_of(j), u2_of(j), u3_of(j), rng);
        if (!apply(s, child, rng, sink)) continue;
        run(next_origin(m, p, ng, s), s.direction, child, rng, true, rays, sink);
    }
}

Vec3 PhotonTracer::next_origin(const Material& m, Vec3 p, Vec3 ng, const ScatterSample& s) const {
    if (s.event == Event::transmit) p = transmitted_from(m, p, ng);
    return leave(p, ng, s.direction);
}

PhotonResult PhotonTracer::end_of(const PathState& st, Fate fate, Vec3 direction) {
    PhotonResult r;
    r.fate = fate;
    r.direction = direction;
    r.weight = st.weight;
    r.rgb = st.rgb;
    r.events = st.events;
    r.diffuse = st.diffuse;
    return r;
}

bool PhotonTracer::delta_branches(const Material::Choice& C, double w, int& lo, int& hi) const {
    const double floor = config_.specular_branch;
    if (!(floor > 0)) return false;
    const bool delta[2] = {C.L.rough_r == 0, C.L.refract || C.L.rough_t == 0};
    // Lobes 2 and 3 are adjacent in u1, so the lobes taken are one interval.
    lo = 4;
    hi = 1;
    for (int k = 2; k <= 3; ++k) {
        if (!delta[k - 2] || !(w * (C.acc[k] - C.acc[k - 1]) >= floor)) continue;
        lo = std::min(lo, k);
        hi = k;
    }
    return lo <= hi;
}

bool PhotonTracer::splittable(const Material& m) const {
    switch (m.type()) {
    case MaterialType::plastic:
    case MaterialType::metal:
    case MaterialType::trans:
    case MaterialType::bsdf: return true;
    default: return false;
    }
}

namespace {

// Radiance's redraws of a rough reflection drawn below the surface: sample(u2, u3),
// then fresh (u2, u3) up to kSpecularTries draws in all.
template <class Sample>
ScatterSample redrawn(const Sample& sample, double u2, double u3, Rng& rng) {
    ScatterSample s = sample(u2, u3);
    for (int tries = 1; s.rejected && tries < kSpecularTries; ++tries) {
        const double v2 = rng.uniform(), v3 = rng.uniform();
        s = sample(v2, v3);
    }
    return s;
}

}  // namespace

ScatterSample PhotonTracer::draw(const Material& m, Vec3 d, Vec3 ng, Side side, double u1, double u2, double u3,
                                 Rng& rng) {
    return redrawn([&](double a, double b) { return m.sample(d, ng, side, u1, a, b); }, u2, u3, rng);
}

ScatterSample PhotonTracer::draw(const Material& m, const Material::Choice& c, Vec3 d, Vec3 ng, Side side,
                                 double u1, double u2, double u3, Rng& rng) {
    return redrawn([&](double a, double b) { return m.sample(c, d, ng, side, u1, a, b); }, u2, u3, rng);
}

bool PhotonTracer::passes_limits(const ScatterSample& s, const PathState& st) const {
    if (s.event == Event::absorb || !(s.weight > 0)) return false;
    if (s.lambertian && st.diffuse + 1 > config_.max_diffuse) return false;
    if ((s.event == Event::reflect || !s.specular) && st.reflections + 1 > config_.max_reflections) return false;
    return true;
}

bool PhotonTracer::apply(const ScatterSample& s, PathState& st, Rng& rng, const PathSink& sink) const {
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
    if (!s.specular) st.scattered = true;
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
    return true;
}

}  // namespace bsdf
