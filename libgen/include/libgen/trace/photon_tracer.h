// One photon's path through the fenestration system (spec/genbsdf.md §7).
//
// A photon starts with luminance weight 1 and RGB throughput (1,1,1). At each hit
// the material of the side it hits (material.h: front when dot(D, ng) < 0) samples
// one event analogously to its lobe coefficients, so a photon is either absorbed or
// carries on with weight ~1; this is an unbiased estimator of the flux fractions
// rcontrib computes with ray splitting (§7 last paragraph). Invisible (void) sides
// let the photon through without counting an event.
//
// Path limits as genBSDF's rcontrib call has them (§7): at most `max_diffuse`
// Lambertian (ambient) events (-ab 5; rough specular lobes are not ambient
// bounces in Radiance) and at most `max_reflections` reflection-type events
// (everything except straight-through/refracted transmission; -lr -10); a path
// beyond a limit is "lost". Below `weight_cutoff` (-lw 3e-6) Russian roulette keeps
// the photon with probability weight/cutoff and promotes it to the cutoff weight,
// which leaves the expectation unchanged.
//
// Splitting (TraceConfig::split = K > 1): at a hit on a diffusing material
// (plastic, metal, trans) the photon becomes K children, each with 1/K of its
// weight, whose lobe choices are stratified over u1 (exact 1/K steps, randomly
// shifted) and whose directions come from a randomly shifted R2 lattice over
// (u2, u3). Unbiased (every child is a valid sample of the event), and it replaces
// most of the multinomial noise of the exit bins of diffusely reflected light by
// a smooth estimate, as rcontrib's ambient splitting (-ad) does. Two rules
// (TraceConfig::split_rule):
//  * first_surface: every child is traced, and only the photon's first diffusing
//    surface splits.
//  * lambertian (the default): like rcontrib, which splits ambient (Lambertian)
//    samples only and traces one ray per specular event, the Lambertian children
//    are traced and the others are thinned to at most `split_specular` (a
//    systematic sample, weights scaled by the kept fraction); absorbed children
//    end as one absorbed end. A specular child of a rough lobe barely differs
//    from its siblings (roughness 0.03 spreads less than a Klems patch), so K of
//    them retrace nearly one path; thinned, each carries several children's
//    worth, and a path carrying w of its photon splits again, into round(K w)
//    children, at its next diffusing surface (rcontrib's count also grows with
//    the ray weight): a Lambertian child (w about 1/K) never does, a specular
//    child that goes on to a diffuser does. The lobe of each child is found by
//    bisection over the sorted u1, so a split costs O(log K) lobe evaluations
//    rather than K: Material::sample gives each lobe one interval of u1, in the
//    order diffuse R, diffuse T, specular R and T, absorption (a test checks it).
// The children are correlated with each other only: all are drawn from the
// photon's own Rng, so photons stay independent, which the generator's
// per-photon variance estimates need.
//
// Specular branches (TraceConfig::specular_branch): at a smooth specular event
// (glass, dielectric, mirror, unroughened specular parts) each delta lobe that
// carries enough of the photon is traced as a branch with its weight, as
// rcontrib traces both the reflected and the transmitted ray, and the rest is
// drawn as one branch; a pane then adds no coin toss to a photon's estimate.
// A photon's first split can take its points from the generator's per-cell set
// (SplitPoints) instead of its own stream.
//
// BSDF files (Radiance's BSDF and aBSDF materials, bsdf_layer.h): the file's
// lobes are Material lobes (its Lambertian parts split like any other), a proxy
// with a thickness is passed by unscattered paths and offsets what it
// transmits, and an aBSDF's through part goes straight on for unscattered ones.
//
// Periodic mode (an addition to genBSDF): the box [x0,x1] (and/or [y0,y1]) is one
// period of an infinite array; a photon that crosses a side plane re-enters through
// the opposite one with the same direction, so one slat stands for the whole blind.
// A photon whose travel direction is exactly horizontal cannot be binned and is
// lost (§7: measure zero).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <libgen/scene/colour.h>
#include <libgen/trace/embree_scene.h>
#include <libgen/trace/rng.h>
#include <libgen/scene/scene.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

// Bit mask of the periodic axes.
enum Periodic : unsigned { periodic_none = 0, periodic_x = 1, periodic_y = 2, periodic_xy = 3 };

// How a split treats the lobes of the event (header comment).
enum class SplitRule { first_surface, lambertian };

struct TraceConfig {
    int max_diffuse = 5;          // -ab
    int max_reflections = 10;     // |-lr|
    double weight_cutoff = 3e-6;  // -lw; <= 0 disables Russian roulette
    unsigned periodic = periodic_none;
    // Track RGB throughput (Radiance multiplies RGB along the path, genbsdf.md §7):
    // generate() turns it on for any scene with a coloured material.
    bool colour = false;
    // Split a photon into this many stratified children at a diffusing (plastic,
    // metal, trans) surface; 0 or 1: never. Radiance's rcontrib splits at every
    // diffuse event (-ad 700); one split level removes most of the exit-bin noise
    // of diffuse reflection at a fraction of the rays.
    int split = 0;
    SplitRule split_rule = SplitRule::lambertian;
    // SplitRule::lambertian: specular children kept per split (at least 1).
    int split_specular = 4;
    // Smooth specular events (glass, dielectric, mirror, and the unroughened
    // specular parts of plastic, metal and trans): each delta lobe whose share of
    // the photon, path weight x lobe probability, is at least this is traced as a
    // branch of its own with that weight, as rcontrib traces both the reflected
    // and the transmitted ray; the other lobes and absorption are drawn as one
    // branch (the analog choice among them, which for small weights is Russian
    // roulette). Unbiased: every branch carries its lobe's expectation. 0: the
    // analog choice everywhere (one branch per event).
    double specular_branch = 0.01;
};

// The points of a photon's first split, drawn from one set per incident cell,
// replicate and round instead of the photon's own (generator.h): child j of
// photon i (of the n photons of the replicate's round) takes lobe choice
// u1 = (j + f_i)/K with f_i = frac(s1 + i/phi) and direction point i + j n of
// the R2 set shifted by (s2, s3). Each child stays uniformly distributed (the
// shifts are uniform), so the estimate is unbiased. The children j of all the
// photons are one run of n consecutive R2 points, so every lobe's children
// (the kinds take runs of j) form a low-discrepancy set, and all the children
// of the round together are the first K n points: the exit bins of first
// diffuse events receive their share with little count noise (issue 24).
struct SplitPoints {
    std::uint64_t s1 = 0, s2 = 0, s3 = 0;
    std::uint64_t index = 0;   // the photon's index i in its replicate's round, 0 .. n-1
    std::uint64_t stride = 1;  // n
};

enum class Fate { escaped, absorbed, lost };

struct PhotonResult {
    Fate fate = Fate::lost;
    Vec3 direction;     // final travel direction when escaped
    double weight = 0;  // luminance weight at the end of the path
    Rgb rgb;            // RGB throughput (when TraceConfig::colour); absorbed RGB for Fate::absorbed
    int events = 0;     // scattering events
    int diffuse = 0;    // Lambertian (ambient) events among them
    int rays = 0;       // ray queries (scene intersections) the path needed (trace without sink)
};

class PhotonTracer {
public:
    // `box` is the aperture box of genbsdf.md §2 (x0..x1, y0..y1, z0..z1); it sets the
    // periods and, with the scene bounds, the depth range that can be hit.
    PhotonTracer(const Scene& scene, const EmbreeScene& rt, Bounds box, TraceConfig config);

    // One photon, never split (the ray queries are counted in the result).
    PhotonResult trace(Vec3 origin, Vec3 direction, Rng& rng) const;
    // One photon, split at diffusing surfaces when TraceConfig::split > 1 (header
    // comment): `sink` receives every end of the path tree (weights sum to the
    // photon's in expectation), and `rays` is increased by the ray queries.
    using PathSink = std::function<void(const PhotonResult&)>;
    void trace(Vec3 origin, Vec3 direction, Rng& rng, std::uint64_t& rays, const PathSink& sink) const;
    // The same with split count `split` for this photon instead of TraceConfig::split
    // (genbsdf's target runs choose it per incident cell).
    void trace(Vec3 origin, Vec3 direction, Rng& rng, std::uint64_t& rays, const PathSink& sink, int split) const;
    // The same with the first split's points from `points` (SplitPoints).
    void trace(Vec3 origin, Vec3 direction, Rng& rng, std::uint64_t& rays, const PathSink& sink, int split,
               const SplitPoints& points) const;

    const TraceConfig& config() const { return config_; }
    // Distance by which continuation rays are moved off a surface.
    double epsilon() const { return eps_; }

private:
    struct PathState {
        double weight = 1;
        Rgb rgb = Rgb::grey(1);
        int diffuse = 0, reflections = 0, events = 0;
        int split = 0;  // the photon's split count K (TraceConfig::split, or trace()'s)
        const SplitPoints* points = nullptr;  // for the photon's first split (then cleared)
        // Scattered: the path has had a Lambertian, rough or BSDF-file event
        // (Radiance's AMBIENT or SPECULAR rays); until then a BSDF proxy with a
        // thickness lets it through (bsdf_layer.h).
        bool scattered = false;
    };
    // The result reported when a path ends in `fate`.
    static PhotonResult end_of(const PathState& st, Fate fate, Vec3 direction = {});
    // A point just off the surface at p on the side direction d points to.
    Vec3 leave(Vec3 p, Vec3 ng, Vec3 d) const { return p + ng * (dot(d, ng) > 0 ? eps_ : -eps_); }
    // Follows a path from org along dir; `first`, when given, is the hit of its
    // first ray, already traced (a split's children go as packets).
    void run(Vec3 org, Vec3 dir, PathState st, Rng& rng, bool may_split, std::uint64_t& rays,
             const PathSink& sink, const RayHit* first = nullptr) const;
    // In periodic mode, the parameter at which a ray from org along dir reaches the
    // first side plane of the period (axis 0 or 1, `upper` which of its two), or
    // infinity and axis -1; the ray is traced only that far.
    double side_exit(Vec3 org, Vec3 dir, int& axis, bool& upper) const;
    // The event at a hit for (u1, u2, u3), with Radiance's redraws of a rough
    // reflection below the surface.
    static ScatterSample draw(const Material& m, Vec3 d, Vec3 ng, Side side, double u1, double u2, double u3,
                              Rng& rng);
    // The same with the lobe choice at this incidence made (Material::choice).
    static ScatterSample draw(const Material& m, const Material::Choice& c, Vec3 d, Vec3 ng, Side side, double u1,
                              double u2, double u3, Rng& rng);
    // Applies a drawn event to the path (limits, roulette); false (and the end
    // reported) when the path stops.
    bool apply(const ScatterSample& s, PathState& st, Rng& rng, const PathSink& sink) const;
    // Whether apply's limits let the path go on after s (its tests that do not
    // draw: absorption, -ab, -lr); the roulette may still end it.
    bool passes_limits(const ScatterSample& s, const PathState& st) const;
    // Children a path splits into at a diffusing surface (1: none).
    int split_count(const PathState& st) const;
    // The two split rules (header comment): K children of the event at p.
    void split_first_surface(const Material& m, Vec3 p, Vec3 d, Vec3 ng, Side side, const PathState& st, int K,
                             Rng& rng, std::uint64_t& rays, const PathSink& sink) const;
    void split_lambertian(const Material& m, Vec3 p, Vec3 d, Vec3 ng, Side side, const PathState& st, int K,
                          Rng& rng, std::uint64_t& rays, const PathSink& sink) const;
    bool splittable(const Material& m) const;
    // Where a path leaves the surface at p after event s on material m: just off
    // it, on the side s's direction points to, and for a transmission through a
    // BSDF proxy with a thickness t, from p - t ng (past the proxied geometry).
    Vec3 next_origin(const Material& m, Vec3 p, Vec3 ng, const ScatterSample& s) const;
    // The delta lobes of choice C traced as branches for a path of weight w
    // (TraceConfig::specular_branch): lobes lo..hi (2 specular reflection, 3
    // specular transmission, contiguous in u1), or false for none.
    bool delta_branches(const Material::Choice& C, double w, int& lo, int& hi) const;

    const Scene& scene_;
    const EmbreeScene& rt_;
    Bounds box_;
    TraceConfig config_;
    std::vector<Vec3> normals_;  // unit geometric normal per triangle
    double zlo_, zhi_;  // depth range holding all geometry and the box
    double eps_;
};

}  // namespace bsdf
