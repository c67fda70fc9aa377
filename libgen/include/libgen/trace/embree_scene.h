// The ray-tracing view of a Scene: an Embree 3 device and a scene holding one
// triangle mesh whose primitive ids are Scene::triangles indices.
//
// Ownership: EmbreeDevice and EmbreeScene own their RTCDevice / RTCScene and
// release them in their destructors (move-only). Embree reports errors through a
// callback; the callback only records the error, and every wrapper call that can
// fail checks the record afterwards and throws EmbreeError outside the callback
// (Embree tutorials/minimal/minimal.cpp registers the callback the same way).
//
// The scene is built in robust mode (RTC_SCENE_FLAG_ROBUST: no cracks between
// adjacent triangles, which matters for blinds made of many thin strips) with high
// build quality. Coordinates are converted to float as Embree requires; callers
// keep positions in double and offset continuation rays (photon_tracer.h).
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

class EmbreeScene {
public:
    EmbreeScene(const EmbreeDevice& device, const Scene& scene);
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

private:
    RTCSceneTy* scene_ = nullptr;
    std::size_t triangles_ = 0;
};

}  // namespace bsdf
