// The ray-tracing view of a Scene: an Embree 3 device and a scene holding one
// triangle mesh whose primitive ids are Scene::triangles indices.
//
// Ownership: EmbreeDevice and EmbreeScene own their RTCDevice / RTCScene and
// release them in their destructors (move-only). Embree reports errors through a
// callback; the callback only records the error, and every wrapper call that can
// fail checks the record afterwards and throws EmbreeError outside the callback
// (Embree tutorials/minimal/minimal.cpp registers the callback the same way).
//
// The scene is built with high build quality, in Embree's robust mode
// (RTC_SCENE_FLAG_ROBUST: watertight triangle tests, conservative traversal) unless
// the fast mode's estimated leak is at most kFastLeakLimit of the rays that hit
// it. The fast mode's triangle test is not watertight: a ray can pass between two
// triangles through their shared edge. scripts/embree_leak measures it on a 3 m x
// 4 cm slat of n x n quads, 2e7 rays per row, with Debian's Embree 3.13: fast mode
// lets through 0, 7.5e-7, 3.1e-6 and 1.2e-5 of the rays for n = 1, 4, 16 and 64,
// robust mode none; fast_mode_leak estimates 4x that (7.6e-7 .. 4.8e-5). The fast
// mode traces the blinds (one quad per slat) about 1.3x faster. Coordinates are
// converted to float as Embree requires; callers keep positions in double and
// offset continuation rays (photon_tracer.h).
#pragma once

#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

#include <libreduce/basis/vec.h>

struct RTCDeviceTy;
struct RTCSceneTy;

namespace bsdf {

class Scene;

class EmbreeError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class EmbreeDevice {
public:
    // `config` is Embree's device configuration string ("" = defaults).
    explicit EmbreeDevice(const std::string& config = "");
    ~EmbreeDevice();
    EmbreeDevice(const EmbreeDevice&) = delete;
    EmbreeDevice& operator=(const EmbreeDevice&) = delete;
    EmbreeDevice(EmbreeDevice&& o) noexcept;
    EmbreeDevice& operator=(EmbreeDevice&&) = delete;

    RTCDeviceTy* get() const { return device_; }
    // Throws EmbreeError if the callback recorded an error since the last check
    // (the record is cleared). `what` names the operation.
    void check(const char* what) const;

    struct ErrorRecord {
        std::mutex mutex;
        int code = 0;
        std::string message;
    };

private:
    RTCDeviceTy* device_ = nullptr;
    ErrorRecord* errors_ = nullptr;  // owned; stable address for the callback
};

// The result of one ray query.
struct RayHit {
    bool hit = false;
    double t = std::numeric_limits<double>::infinity();
    std::uint32_t triangle = 0;
};

// The bound on fast mode's estimated leak, per hit, above which the scene is
// built robust: 1e-5 of the light that meets a surface, a hundredth of the
// standard error of a directional-hemispherical value from 10^6 photons.
inline constexpr double kFastLeakLimit = 1e-5;

// The leak per hit estimated for a triangle mesh in Embree's fast mode (see above):
// 1e-8 x its largest |coordinate| x its edge length per area, the edges counted
// as half the triangles' perimeters (an inner edge is shared by two; outer edges
// make the estimate larger, never smaller). Infinite for a mesh without area.
double fast_mode_leak(const Scene& scene);

// How the scene is built: robust or fast as fast_mode_leak decides, or forced
// (for measurements and tests).
enum class EmbreeMode { automatic, robust, fast };

class EmbreeScene {
public:
    EmbreeScene(const EmbreeDevice& device, const Scene& scene, EmbreeMode mode = EmbreeMode::automatic);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    // Closest hit of the ray org + t*dir with tnear <= t <= tfar. Thread safe.
    RayHit intersect(Vec3 org, Vec3 dir, double tnear, double tfar) const;
    // Closest hits of n rays with tnear 0, traced as Embree packets of up to 16
    // (rtcIntersect16). For the children of a split, which start at one point
    // and share much of their traversal: about 1.4x the single-ray throughput on
    // the blinds (scripts/bench-genbsdf). out[i] is the hit intersect(org[i],
    // dir[i], 0, tfar[i]) finds: the same triangle and, with the Debian Embree
    // 3.13 on this project's machines, the same t to the bit (embree_scene_test;
    // Embree does not promise bit identity across its ISA kernels, so elsewhere
    // a path may differ from the single-ray one by rounding). Thread safe.
    void intersect(const Vec3* org, const Vec3* dir, const double* tfar, int n, RayHit* out) const;

    // Whether the scene was built in robust mode (fast_mode_leak above the limit).
    bool robust() const { return robust_; }

private:
    RTCSceneTy* scene_ = nullptr;
    std::size_t triangles_ = 0;
    bool robust_ = true;
};

}  // namespace bsdf
