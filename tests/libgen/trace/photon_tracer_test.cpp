#include <doctest/doctest.h>

#include <cmath>

#include <libgen/trace/photon_tracer.h>

#include "sampler_scenes.h"

using namespace bsdf;
using namespace testscenes;

TEST_CASE("photon_tracer: nothing in the way, the photon leaves unchanged") {
    Scene scene;
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    PhotonTracer tracer(scene, rt, box(0, 1, 0, 1, -0.1, 0), TraceConfig{});
    Rng rng(1);
    const Vec3 d = normalize(Vec3{0.3, -0.2, -1});
    const PhotonResult r = tracer.trace({0.5, 0.5, 1e-5}, d, rng);
    CHECK(r.fate == Fate::escaped);
    CHECK(r.direction == d);
    CHECK(r.weight == 1.0);
    CHECK(r.events == 0);
}

TEST_CASE("photon_tracer: a mirror reflects, its black back absorbs, void passes") {
    Scene scene;
    const auto mirror = scene.add_material(Material::mirror("m", Rgb::grey(1)));
    add_plate(scene, 0, 1, 0, 1, 0, mirror, kInvisibleMaterial);
    add_plate(scene, 0, 1, 0, 1, -0.5, kInvisibleMaterial, kInvisibleMaterial);
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    PhotonTracer tracer(scene, rt, box(0, 1, 0, 1, -0.5, 0), TraceConfig{});
    Rng rng(2);
    const Vec3 d = normalize(Vec3{0.2, 0.1, -1});
    PhotonResult r = tracer.trace({0.5, 0.5, 1e-5}, d, rng);
    REQUIRE(r.fate == Fate::escaped);
    CHECK(r.direction.x == doctest::Approx(d.x));
    CHECK(r.direction.y == doctest::Approx(d.y));
    CHECK(r.direction.z == doctest::Approx(-d.z));
    CHECK(r.events == 1);
    // From below: the mirror's back is invisible here, so the photon passes both.
    r = tracer.trace({0.5, 0.5, -0.6}, -d, rng);
    CHECK(r.fate == Fate::escaped);
    CHECK(r.events == 0);
}

TEST_CASE("photon_tracer: Mirror::back is black (absorbed), and the bounce limits lose photons") {
    Scene scene;
    const auto mirror = scene.add_material(Material::mirror("m", Rgb::grey(1)));
    // Two facing mirrors: a photon between them bounces until the limit.
    add_plate(scene, -10, 10, -10, 10, -1, mirror, mirror);
    add_quad(scene, {-10, -10, 0}, {-10, 10, 0}, {10, 10, 0}, {10, -10, 0}, mirror, mirror);  // front toward -Z
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    TraceConfig cfg;
    cfg.max_reflections = 10;
    PhotonTracer tracer(scene, rt, box(-10, 10, -10, 10, -1, 0), cfg);
    Rng rng(3);
    const PhotonResult r = tracer.trace({0, 0, -0.5}, normalize(Vec3{0.01, 0, 1}), rng);
    CHECK(r.fate == Fate::lost);
    CHECK(r.events == 11);
}

TEST_CASE("photon_tracer: periodic wrapping keeps the photon inside the array") {
    // A vertical mirror wall at x = 0.5 spanning y; with x periodic, a photon going
    // sideways past x = 1 re-enters at x = 0 and meets the wall again.
    Scene scene;
    const auto mirror = scene.add_material(Material::mirror("m", Rgb::grey(0.5)));
    add_quad(scene, {0.5, 0, -1}, {0.5, 1, -1}, {0.5, 1, 0}, {0.5, 0, 0}, mirror, mirror);  // front toward +X
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    TraceConfig cfg;
    cfg.periodic = periodic_x;
    PhotonTracer tracer(scene, rt, box(0, 1, 0, 1, -1, 0), cfg);
    // Start right of the wall, travel right and slightly down: wraps to x = 0 and
    // hits the back of the wall (black for a mirror: absorbed).
    Rng rng(4);
    PhotonResult r = tracer.trace({0.6, 0.5, -0.01}, normalize(Vec3{1, 0, -0.05}), rng);
    CHECK(r.fate == Fate::absorbed);
    // Without wrapping it escapes.
    cfg.periodic = periodic_none;
    PhotonTracer plain(scene, rt, box(0, 1, 0, 1, -1, 0), cfg);
    r = plain.trace({0.6, 0.5, -0.01}, normalize(Vec3{1, 0, -0.05}), rng);
    CHECK(r.fate == Fate::escaped);
}

namespace {

// A plate of one material at z = 0, far wider than any photon travels, with its
// tracer (box z in [-0.1, 0]).
struct WidePlate {
    Scene scene;
    EmbreeDevice dev;
    EmbreeScene rt;
    PhotonTracer tracer;
    WidePlate(const Material& m, const TraceConfig& cfg)
        : scene(with_plate(m)), rt(dev, scene), tracer(scene, rt, box(-50, 50, -50, 50, -0.1, 0), cfg) {}
    static Scene with_plate(const Material& m) {
        Scene s;
        const auto k = s.add_material(m);
        add_plate(s, -50, 50, -50, 50, 0, k, k);
        return s;
    }
};

}  // namespace

TEST_CASE("photon_tracer: a rough reflection below the surface is drawn again, up to 10 times (normal.c)") {
    // A white rough metal (Cs = 1, roughness 0.3) lit at 85 degrees: one
    // half-vector draw lands above the surface with probability q ~ 0.58, so
    // without redraws R would be q; Radiance's 10 tries keep 1 - (1 - q)^10.
    const Material metal = Material::metal("m", Rgb::grey(1), 1.0, 0.3);
    const WidePlate plate(metal, TraceConfig{});
    const PhotonTracer& tracer = plate.tracer;
    const double th = 85 * kPi / 180;
    const Vec3 d{std::sin(th), 0, -std::cos(th)};
    const double expect = metal.albedo(d, {0, 0, 1}, Side::front).reflect;
    REQUIRE(expect > 0.999);
    Rng rng(9);
    const int n = 20000;
    int reflected = 0, absorbed = 0;
    for (int i = 0; i < n; ++i) {
        const PhotonResult r = tracer.trace({0, 0, 1e-5}, d, rng);
        if (r.fate == Fate::escaped && r.direction.z > 0) ++reflected;
        if (r.fate == Fate::absorbed) ++absorbed;
    }
    INFO("R " << double(reflected) / n << ", expected " << expect);
    CHECK(std::fabs(double(reflected) / n - expect) < 4 * std::sqrt(expect * (1 - expect) / n) + 1.0 / n);
    CHECK(absorbed < 30);  // expected (1 - q)^10 n = 4
}

TEST_CASE("photon_tracer: -ab limits Lambertian bounces only; rough specular ones pass") {
    // -ab 0: a rough mirror still reflects every photon, a Lambertian plate loses them.
    for (bool lambert : {false, true}) {
        TraceConfig cfg;
        cfg.max_diffuse = 0;
        const WidePlate plate(lambert ? Material::lambertian("l", 0.8) : Material::metal("r", Rgb::grey(1), 1.0, 0.05),
                              cfg);
        const PhotonTracer& tracer = plate.tracer;
        Rng rng(4);
        int escaped = 0, lost = 0;
        for (int i = 0; i < 2000; ++i) {
            const PhotonResult r = tracer.trace({0, 0, 1e-5}, normalize(Vec3{0.2, 0.1, -1}), rng);
            escaped += r.fate == Fate::escaped;
            lost += r.fate == Fate::lost;
        }
        CAPTURE(lambert);
        if (lambert) {
            CHECK(escaped == 0);
            CHECK(lost > 1500);  // 0.8 of 2000 choose the lobe, all over the limit
        } else {
            CHECK(escaped == 2000);
        }
    }
}
