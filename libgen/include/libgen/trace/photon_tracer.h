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
// Splitting (TraceConfig::split = K > 1): at the first hit on a diffusing material
// (plastic, metal, trans) the photon becomes K children, each with 1/K of its
// weight, whose lobe choices and directions are stratified over (u1, u2, u3) by a
// randomly shifted 3-D Kronecker lattice; each child then goes on as an analog
// path. Unbiased (every child is a valid sample of the event), and it replaces
// most of the multinomial noise of the exit bins of diffusely reflected light by
// a smooth estimate, as rcontrib's ambient splitting (-ad) does.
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

struct TraceConfig {
    int max_diffuse = 5;          // -ab
    int max_reflections = 10;     // |-lr|
    double weight_cutoff = 3e-6;  // -lw; <= 0 disables Russian roulette
    unsigned periodic = periodic_none;
    // Track RGB throughput (Radiance multiplies RGB along the path, genbsdf.md §7):
    // generate() turns it on for any scene with a coloured material.
    bool colour = false;
    // Split a photon into this many stratified children at its first diffusing
    // (plastic, metal, trans) surface; 0 or 1: never. Radiance's rcontrib splits
    // at every diffuse event (-ad 700); one split level removes most of the
    // exit-bin noise of diffuse reflection at a fraction of the rays.
    int split = 0;
};

enum class Fate { escaped, absorbed, lost };

struct PhotonResult {
    Fate fate = Fate::lost;
    Vec3 direction;     // final travel direction when escaped
    double weight = 0;  // luminance weight at the end of the path
    Rgb rgb;            // RGB throughput (when TraceConfig::colour); absorbed RGB for Fate::absorbed
    int events = 0;     // scattering events
    int rays = 0;       // ray queries (scene intersections) the path needed (trace without sink)
};

class PhotonTracer {
public:
    // `box` is the aperture box of genbsdf.md §2 (x0..x1, y0..y1, z0..z1); it sets the
    // periods and, with the scene bounds, the depth range that can be hit.
    PhotonTracer(const Scene& scene, const EmbreeScene& rt, Bounds box, TraceConfig config);

    // One photon, never split (the ray queries are counted in the result).
    PhotonResult trace(Vec3 origin, Vec3 direction, Rng& rng) const;
    // One photon, split at its first diffusing surface when TraceConfig::split > 1:
    // `sink` receives every end of the path tree (weights sum to the photon's), and
    // `rays` is increased by the ray queries.
    using PathSink = std::function<void(const PhotonResult&)>;
    void trace(Vec3 origin, Vec3 direction, Rng& rng, std::uint64_t& rays, const PathSink& sink) const;

    const TraceConfig& config() const { return config_; }
    // Distance by which continuation rays are moved off a surface.
    double epsilon() const { return eps_; }

private:
    struct PathState {
        double weight = 1;
        Rgb rgb = Rgb::grey(1);
        int diffuse = 0, reflections = 0, events = 0;
    };
    // The result reported when a path ends in `fate`.
    static PhotonResult end_of(const PathState& st, Fate fate, Vec3 direction = {});
    // A point just off the surface at p on the side direction d points to.
    Vec3 leave(Vec3 p, Vec3 ng, Vec3 d) const { return p + ng * (dot(d, ng) > 0 ? eps_ : -eps_); }
    void run(Vec3 org, Vec3 dir, PathState st, Rng& rng, bool may_split, std::uint64_t& rays,
             const PathSink& sink) const;
    // Samples the event at a hit; false (and the end reported) when the path stops.
    bool scatter(const Material& m, Vec3 d, Vec3 ng, Side side, double u1, double u2, double u3, PathState& st,
                 Vec3& out_dir, Rng& rng, const PathSink& sink) const;
    bool splittable(const Material& m) const;

    const Scene& scene_;
    const EmbreeScene& rt_;
    Bounds box_;
    TraceConfig config_;
    std::vector<Vec3> normals_;  // unit geometric normal per triangle
    double zlo_, zhi_;  // depth range holding all geometry and the box
    double eps_;
};

}  // namespace bsdf
