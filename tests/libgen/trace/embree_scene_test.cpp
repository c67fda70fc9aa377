#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <libgen/io/mgf_reader.h>
#include <libgen/scene/scene.h>
#include <libgen/trace/embree_scene.h>
#include <libgen/trace/leak_probe.h>
#include <libgen/trace/rng.h>

#include "../test_util.h"

using namespace bsdf;

TEST_CASE("embree_scene: packets of rays find the hits single rays find") {
    // The children of a split go as packets (photon_tracer.cpp): for rays from
    // points on the slats of the blinds, in cosine-distributed directions, with
    // finite and infinite tfar, and counts that leave lanes of the last packet
    // empty, the array intersect must report what intersect() reports per ray.
    testutil::Warnings w;
    const Scene scene = read_mgf(testutil::geometry("radiance_blinds20c.mgf"), w.options());
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    const Bounds b = scene.bounds();
    Rng rng(5);
    int rays = 0, hits = 0, differ = 0;
    for (int group = 0; group < 400; ++group) {
        // A start point: where a ray from above meets the device, lifted off it.
        Vec3 o{b.lo.x + rng.uniform() * (b.hi.x - b.lo.x), b.lo.y + rng.uniform() * (b.hi.y - b.lo.y), b.hi.z + 1e-4};
        const RayHit first = rt.intersect(o, normalize(Vec3{0.1, 0.3, -1}), 0, 1e30);
        if (first.hit) o = o + normalize(Vec3{0.1, 0.3, -1}) * (first.t * 0.999);
        const int n = 1 + group % 70;  // 1 .. 70 rays: full and partial packets
        const auto m = static_cast<std::size_t>(n);
        std::vector<Vec3> org(m, o), dir(m);
        std::vector<double> tfar(m);
        for (int i = 0; i < n; ++i) {
            const double r = std::sqrt(rng.uniform()), phi = 2 * kPi * rng.uniform();
            const double s = rng.uniform() < 0.5 ? 1 : -1;
            dir[std::size_t(i)] = {r * std::cos(phi), r * std::sin(phi), s * std::sqrt(std::max(0.0, 1 - r * r))};
            tfar[std::size_t(i)] = i % 3 == 0 ? std::numeric_limits<double>::infinity() : 0.02 + 0.5 * rng.uniform();
        }
        std::vector<RayHit> packet(m);
        rt.intersect(org.data(), dir.data(), tfar.data(), n, packet.data());
        for (int i = 0; i < n; ++i) {
            const RayHit one = rt.intersect(org[std::size_t(i)], dir[std::size_t(i)], 0, tfar[std::size_t(i)]);
            const RayHit& p = packet[std::size_t(i)];
            ++rays;
            hits += one.hit;
            const bool same = p.hit == one.hit && (!one.hit || (p.triangle == one.triangle && p.t == one.t));
            differ += !same;
        }
    }
    CHECK(rays > 10000);
    CHECK(hits > rays / 10);  // the test sees hits and misses
    CHECK(hits < rays);
    CHECK(differ == 0);
}

TEST_CASE("embree_scene: fast mode only where its estimated leak is below the limit, and the estimate holds") {
    testutil::Warnings w;
    EmbreeDevice dev;
    // The blinds (one quad per slat) are traced in fast mode, a finely tessellated
    // slat in robust mode.
    const Scene blinds = read_mgf(testutil::geometry("radiance_blinds20c.mgf"), w.options());
    CHECK(fast_mode_leak(blinds) < kFastLeakLimit);
    CHECK_FALSE(EmbreeScene(dev, blinds).robust());
    const Scene fine = tessellated_slat(64);
    CHECK(fast_mode_leak(fine) > kFastLeakLimit);
    CHECK(EmbreeScene(dev, fine).robust());
    CHECK(fast_mode_leak(Scene{}) == std::numeric_limits<double>::infinity());
    // The estimate bounds what fast mode lets through (it is about 4x the measured
    // leak, scripts/embree_leak); robust mode lets nothing through.
    const Scene mid = tessellated_slat(16);
    const long rays = 1000000;
    const long fast = leaked_rays(EmbreeScene(dev, mid, EmbreeMode::fast), rays, 11);
    const long robust = leaked_rays(EmbreeScene(dev, mid, EmbreeMode::robust), rays, 11);
    CAPTURE(fast);
    CHECK(double(fast) <= fast_mode_leak(mid) * double(rays));
    CHECK(robust == 0);
}
