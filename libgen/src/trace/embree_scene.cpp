#include <libgen/trace/embree_scene.h>

#include <embree3/rtcore.h>

#include <algorithm>

#include <libgen/scene/scene.h>

namespace bsdf {

namespace {

const char* error_name(RTCError e) {
    switch (e) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    }
    return "error";
}

// Records the first error; never throws (it runs inside Embree).
void record_error(void* user, RTCError code, const char* str) {
    auto* rec = static_cast<EmbreeDevice::ErrorRecord*>(user);
    std::lock_guard<std::mutex> lock(rec->mutex);
    if (rec->code != 0) return;
    rec->code = int(code);
    rec->message = std::string(error_name(code)) + (str ? std::string(": ") + str : std::string());
}

}  // namespace

EmbreeDevice::EmbreeDevice(const std::string& config) : errors_(new ErrorRecord) {
    device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!device_) {
        const RTCError e = rtcGetDeviceError(nullptr);
        delete errors_;
        throw EmbreeError(std::string("cannot create the Embree device: ") + error_name(e));
    }
    rtcSetDeviceErrorFunction(device_, record_error, errors_);
}

EmbreeDevice::EmbreeDevice(EmbreeDevice&& o) noexcept : device_(o.device_), errors_(o.errors_) {
    o.device_ = nullptr;
    o.errors_ = nullptr;
}

EmbreeDevice::~EmbreeDevice() {
    if (device_) rtcReleaseDevice(device_);
    delete errors_;
}

void EmbreeDevice::check(const char* what) const {
    std::string msg;
    {
        std::lock_guard<std::mutex> lock(errors_->mutex);
        if (errors_->code == 0) return;
        msg = errors_->message;
        errors_->code = 0;
        errors_->message.clear();
    }
    throw EmbreeError(std::string("Embree: ") + what + ": " + msg);
}

double fast_mode_leak(const Scene& scene) {
    double area = 0, edges = 0, extent = 0;
    for (const Vec3& v : scene.vertices)
        extent = std::max({extent, std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
    for (const Triangle& t : scene.triangles) {
        const Vec3 a = scene.vertices[t.v[0]], b = scene.vertices[t.v[1]], c = scene.vertices[t.v[2]];
        area += length(cross(b - a, c - a)) / 2;
        edges += (length(b - a) + length(c - b) + length(a - c)) / 2;
    }
    if (!(area > 0)) return std::numeric_limits<double>::infinity();
    return 1e-8 * extent * edges / area;
}

EmbreeScene::EmbreeScene(const EmbreeDevice& device, const Scene& scene, EmbreeMode mode) {
    scene_ = rtcNewScene(device.get());
    device.check("creating the scene");
    robust_ = mode == EmbreeMode::automatic ? !(fast_mode_leak(scene) <= kFastLeakLimit) : mode == EmbreeMode::robust;
    if (robust_) rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    triangles_ = scene.triangles.size();
    if (triangles_ > 0) {
        RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), scene.vertices.size()));
        auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(unsigned), triangles_));
        if (!v || !idx) {
            rtcReleaseGeometry(geom);
            rtcReleaseScene(scene_);
            scene_ = nullptr;
            device.check("allocating geometry buffers");
            throw EmbreeError("Embree: cannot allocate geometry buffers");
        }
        for (std::size_t i = 0; i < scene.vertices.size(); ++i) {
            v[3 * i + 0] = float(scene.vertices[i].x);
            v[3 * i + 1] = float(scene.vertices[i].y);
            v[3 * i + 2] = float(scene.vertices[i].z);
        }
        for (std::size_t i = 0; i < triangles_; ++i)
            for (int k = 0; k < 3; ++k) idx[3 * i + k] = scene.triangles[i].v[k];
        rtcCommitGeometry(geom);
        rtcAttachGeometry(scene_, geom);
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(scene_);
    try {
        device.check("building the scene");
    } catch (...) {
        rtcReleaseScene(scene_);
        scene_ = nullptr;
        throw;
    }
}

EmbreeScene::~EmbreeScene() {
    if (scene_) rtcReleaseScene(scene_);
}

RayHit EmbreeScene::intersect(Vec3 org, Vec3 dir, double tnear, double tfar) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = float(org.x);
    rh.ray.org_y = float(org.y);
    rh.ray.org_z = float(org.z);
    rh.ray.dir_x = float(dir.x);
    rh.ray.dir_y = float(dir.y);
    rh.ray.dir_z = float(dir.z);
    rh.ray.tnear = float(tnear);
    rh.ray.tfar = tfar >= double(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                     : float(tfar);
    rh.ray.time = 0;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &ctx, &rh);
    RayHit r;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        r.hit = true;
        r.t = rh.ray.tfar;
        r.triangle = rh.hit.primID;
    }
    return r;
}

void EmbreeScene::intersect(const Vec3* org, const Vec3* dir, const double* tfar, int n, RayHit* out) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    constexpr float kFloatMax = std::numeric_limits<float>::max();
    for (int i0 = 0; i0 < n; i0 += 16) {
        const int m = std::min(16, n - i0);
        alignas(64) RTCRayHit16 rh;
        alignas(64) int valid[16];
        for (int k = 0; k < 16; ++k) {
            const int i = i0 + std::min(k, m - 1);  // inactive lanes repeat a ray
            valid[k] = k < m ? -1 : 0;
            rh.ray.org_x[k] = float(org[i].x);
            rh.ray.org_y[k] = float(org[i].y);
            rh.ray.org_z[k] = float(org[i].z);
            rh.ray.dir_x[k] = float(dir[i].x);
            rh.ray.dir_y[k] = float(dir[i].y);
            rh.ray.dir_z[k] = float(dir[i].z);
            rh.ray.tnear[k] = 0;
            rh.ray.tfar[k] = tfar[i] >= double(kFloatMax) ? std::numeric_limits<float>::infinity() : float(tfar[i]);
            rh.ray.time[k] = 0;
            rh.ray.mask[k] = 0xFFFFFFFFu;
            rh.ray.id[k] = 0;
            rh.ray.flags[k] = 0;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, scene_, &ctx, &rh);
        for (int k = 0; k < m; ++k) {
            RayHit& r = out[i0 + k];
            r = RayHit{};
            if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
                r.hit = true;
                r.t = rh.ray.tfar[k];
                r.triangle = rh.hit.primID[k];
            }
        }
    }
}

}  // namespace bsdf
