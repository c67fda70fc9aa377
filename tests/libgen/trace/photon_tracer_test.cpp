#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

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

namespace {

// The ends of one photon's path tree, by what they did.
struct Tree {
    int lambert_up = 0, diffuse_down = 0, straight_down = 0, absorbed_ends = 0, other = 0;
    double up = 0, down_diffuse = 0, down_straight = 0, absorbed = 0;  // weights
    std::uint64_t rays = 0;
};

Tree trace_tree(const PhotonTracer& tracer, Vec3 org, Vec3 d, Rng& rng) {
    Tree t;
    tracer.trace(org, d, rng, t.rays, [&](const PhotonResult& r) {
        if (r.fate == Fate::absorbed) {
            ++t.absorbed_ends;
            t.absorbed += r.weight;
        } else if (r.fate != Fate::escaped) {
            ++t.other;
        } else if (r.direction.z > 0) {
            ++t.lambert_up;
            t.up += r.weight;
        } else if (length(r.direction - d) < 1e-12) {
            ++t.straight_down;
            t.down_straight += r.weight;
        } else {
            ++t.diffuse_down;
            t.down_diffuse += r.weight;
        }
    });
    return t;
}

}  // namespace

TEST_CASE("photon_tracer: a Lambertian split traces every Lambertian child, merges the absorbed, thins the specular") {
    // A Radiance trans sheet: diffuse R 0.32, diffuse T 0.24, straight T 0.24, the
    // rest (0.2) absorbed, at any incidence.
    const Material sheet = Material::trans("t", Rgb::grey(0.8), 0, 0, 0.6, 0.5);
    TraceConfig cfg;
    cfg.split = 64;
    cfg.split_specular = 2;
    const WidePlate plate(sheet, cfg);
    const Vec3 d = normalize(Vec3{0.3, -0.2, -1});
    Rng rng(11);
    double up = 0, down_diffuse = 0, down_straight = 0, absorbed = 0;
    const int n = 400;
    for (int i = 0; i < n; ++i) {
        const Tree t = trace_tree(plate.tracer, {0, 0, 1e-5}, d, rng);
        // K u1 strata of 1/64: 0.32 * 64 = 20.48, 0.24 * 64 = 15.36, 0.2 * 64 = 12.8 children.
        CHECK((t.lambert_up == 20 || t.lambert_up == 21));
        CHECK((t.diffuse_down >= 15 && t.diffuse_down <= 16));
        CHECK(t.straight_down == 2);  // thinned from 15 or 16
        CHECK(t.absorbed_ends == 1);  // all absorbed children in one end
        CHECK(t.other == 0);
        CHECK(t.rays == std::uint64_t(1 + t.lambert_up + t.diffuse_down + t.straight_down));
        up += t.up;
        down_diffuse += t.down_diffuse;
        down_straight += t.down_straight;
        absorbed += t.absorbed;
    }
    // Every photon carries its weight: the sums are the lobes to the u1 strata's
    // resolution (1/64 per photon, averaged over random shifts).
    CHECK(up / n == doctest::Approx(0.32).epsilon(0.01));
    CHECK(down_diffuse / n == doctest::Approx(0.24).epsilon(0.01));
    CHECK(down_straight / n == doctest::Approx(0.24).epsilon(0.02));
    CHECK(absorbed / n == doctest::Approx(0.2).epsilon(0.01));
    CHECK((up + down_diffuse + down_straight + absorbed) / n == doctest::Approx(1.0).epsilon(1e-3));
}

TEST_CASE("photon_tracer: a thinned specular child splits again at the next diffusing surface") {
    // A clear sheet (everything passes straight through) over a white floor: the
    // photon's K specular children at the sheet are thinned to 2, each carrying
    // half the photon, and each splits into K/2 children at the floor. (The
    // first_surface rule traces all K at the sheet, and none splits again.)
    Scene scene;
    const auto clear = scene.add_material(Material::trans("clear", Rgb::grey(1), 0, 0, 1, 1));
    const auto white = scene.add_material(Material::lambertian("white", 1));
    add_plate(scene, -50, 50, -50, 50, 0, clear, clear);
    add_plate(scene, -50, 50, -50, 50, -0.1, white, white);
    EmbreeDevice dev;
    EmbreeScene rt(dev, scene);
    for (SplitRule rule : {SplitRule::lambertian, SplitRule::first_surface}) {
        TraceConfig cfg;
        cfg.split = 32;
        cfg.split_rule = rule;
        cfg.split_specular = 2;
        const PhotonTracer tracer(scene, rt, box(-50, 50, -50, 50, -0.2, 0), cfg);
        Rng rng(5);
        std::uint64_t rays = 0;
        int up = 0, diffuse_events = 0;
        double weight = 0;
        tracer.trace({0, 0, 1e-5}, normalize(Vec3{0.1, 0.2, -1}), rng, rays, [&](const PhotonResult& r) {
            if (r.fate == Fate::escaped && r.direction.z > 0) ++up;
            weight += r.weight;
            diffuse_events += r.diffuse;
        });
        CAPTURE(int(rule));
        // Nothing is absorbed: the floor's light goes up through the sheet.
        CHECK(weight == doctest::Approx(1.0).epsilon(1e-12));
        // Either way 32 paths leave, each after one Lambertian event at the floor:
        // 2 x 16 children there, or 32 straight children at the sheet.
        CHECK(up == 32);
        CHECK(diffuse_events == 32);
        // Rays: the photon's, then per path up to the floor and out; the thinned
        // tree shares the 2 paths down to the floor.
        CHECK(rays == (rule == SplitRule::lambertian ? 1u + 2u + 32u * 2u : 1u + 32u * 3u));
    }
}

TEST_CASE("photon_tracer: a photon's path tree depends on its Rng alone") {
    const Material gloss = Material::plastic("g", Rgb::grey(0.7), 0.2, 0.05);
    for (SplitRule rule : {SplitRule::lambertian, SplitRule::first_surface}) {
        TraceConfig cfg;
        cfg.split = 24;
        cfg.split_rule = rule;
        const WidePlate plate(gloss, cfg);
        std::vector<PhotonResult> first, second;
        for (std::vector<PhotonResult>* out : {&first, &second}) {
            Rng rng = Rng::for_item(3, 0, 7, 42);
            std::uint64_t rays = 0;
            plate.tracer.trace({0, 0, 1e-5}, normalize(Vec3{-0.4, 0.1, -1}), rng, rays,
                               [&](const PhotonResult& r) { out->push_back(r); });
        }
        CAPTURE(int(rule));
        REQUIRE(first.size() == second.size());
        for (std::size_t i = 0; i < first.size(); ++i) {
            CHECK(first[i].weight == second[i].weight);
            CHECK(first[i].direction == second[i].direction);
        }
    }
}

TEST_CASE("photon_tracer: lobes take u1 in the order the split's bisection assumes") {
    // split_lambertian classifies K sorted u1 by bisection: it needs every lobe of
    // a diffusing material to hold one interval of u1, in the order Lambertian
    // reflection, Lambertian transmission, specular (rough or not), absorption.
    const auto kind = [](const ScatterSample& s) {
        if (s.rejected) return 2;
        if (s.event == Event::absorb || !(s.weight > 0)) return 3;
        if (s.lambertian) return s.event == Event::reflect ? 0 : 1;
        return 2;
    };
    const Material materials[] = {
        Material::plastic("p", Rgb{0.5, 0.3, 0.2}, 0.015, 0.1),  // rough lobe merged (below the threshold)
        Material::plastic("q", Rgb{0.5, 0.3, 0.2}, 0.05, 0.1),   // the same lobe sampled (above it)
        Material::plastic("g", Rgb::grey(0.05), 0.6, 0.03),      // a rough specular lobe of its own
        Material::plastic("s", Rgb::grey(0.4), 0.04, 0),         // pure specular with Fresnel
        Material::metal("m", Rgb{0.9, 0.8, 0.5}, 0.9, 0.2),
        Material::trans("t", Rgb::grey(0.8), 0.03, 0.05, 0.6, 0.3),
        Material::trans("f", Rgb::grey(0.7), 0, 0.2, 0.5, 0.5),  // rough transmission
        Material::lambertian("l", 0.6, 0.3),
    };
    const Vec3 ng{0, 0, 1};
    for (const Material& m : materials) {
        for (double theta : {0.0, 40.0, 80.0, 89.0}) {
            for (Side side : {Side::front, Side::back}) {
                const double t = theta * kPi / 180;
                const Vec3 d{std::sin(t), 0, side == Side::front ? -std::cos(t) : std::cos(t)};
                int last = 0, disagree = 0;
                bool ordered = true;
                Material::Choice scratch;
                const Material::Choice& c = m.choice(d, ng, side, scratch);
                for (int i = 0; i < 4096; ++i) {
                    const double u1 = (i + 0.5) / 4096;
                    const int k = kind(m.sample(d, ng, side, u1, 0.5, 0.5));
                    ordered = ordered && k >= last;
                    last = std::max(last, k);
                    // The bisection reads the kind from the choice's lobe, not a sample.
                    const int l = c.lobe(u1);
                    disagree += (l == 0 ? 0 : l == 1 ? 1 : l == 4 ? 3 : 2) != k;
                }
                CAPTURE(m.name());
                CAPTURE(theta);
                CHECK(ordered);
                CHECK(disagree == 0);
            }
        }
    }
}
