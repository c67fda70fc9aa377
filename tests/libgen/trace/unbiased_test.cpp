// Unbiasedness of the split estimators (photon_tracer.h), bin by bin: scenes whose
// every Klems bin is known in closed form, traced with 20 seeds; the mean of each
// bin over the seeds must lie within 3 sigma of its closed form (sigma = the
// spread of the 20 per-seed values / sqrt(20)) in at least 99% of the bins, and
// every bin whose closed form is 0 must be exactly 0.
//
// The scenes are zero-thickness sheets at z = 0 under photons that start 1e-5
// above them, so that every incidence sees the same thing:
//  * a Lambertian sheet of reflectance rho, wider than any photon travels:
//    R(b -> j) = rho lambda_j / pi, T = 0;
//  * the same sheet with a square hole, periodic in x and y: a photon passes the
//    hole with probability equal to the open fraction a at any incidence (a
//    uniform start position, shifted by the same amount, is still uniform over
//    the period) and keeps its direction: T(b -> b) = a, and the rest reflects
//    once, upward, never to meet the sheet again: R(b -> j) = rho (1 - a) lambda_j / pi;
//  * a Radiance trans sheet (no specular reflection; diffuse reflection r,
//    diffuse transmission td, straight-through transmission ts, the rest
//    absorbed, the same at every incidence from either side) over a Lambertian
//    floor of reflectance f, periodic: everything leaving upward except the first
//    reflection has met the Lambertian floor, and straight or diffuse
//    transmission keeps a Lambertian distribution Lambertian, so
//    R(b -> j) = [r + (td + ts)^2 f / (1 - r f)] lambda_j / pi, T = 0 (with the
//    -ab and -lr limits lifted). Its splits have every kind of child, and the
//    thinned straight-through children split again at the floor.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <libgen/generate/generator.h>

#include "sampler_scenes.h"

using namespace bsdf;
using namespace testscenes;

namespace {

constexpr int kSeeds = 20;

// Closed form of F(b -> j) for transmission (t) or reflection.
using ClosedForm = std::function<double(int b, int j, bool t)>;

struct Verdict {
    int bins = 0, within = 0;  // bins with a positive closed form, and those within 3 sigma
    int zero_bins = 0, nonzero = 0;  // bins whose closed form is 0, and those that are not
    double mean_z2 = 0;       // mean squared t statistic of the positive bins
    double worst_z = 0;
    std::string worst;
};

// The closed form must hold for every run of `c` (backward and, with +f, forward).
Verdict check_bins(const Scene& scene, GenerateConfig c, const ClosedForm& exact) {
    std::vector<std::vector<double>> t, r;  // per seed, the bins of all runs, run after run
    int n_in = 0, n_out = 0;
    for (int s = 0; s < kSeeds; ++s) {
        c.seed = 101 + std::uint64_t(s);
        const GenerateResult res = generate(scene, c);
        t.emplace_back();
        r.emplace_back();
        for (const RunTally& run : res.runs) {
            n_in = run.n_in;
            n_out = run.n_out;
            t.back().insert(t.back().end(), run.trans.begin(), run.trans.end());
            r.back().insert(r.back().end(), run.refl.begin(), run.refl.end());
        }
    }
    Verdict v;
    for (std::size_t i = 0; i < t[0].size(); ++i) {
        const int b = int(i / n_out % n_in), j = int(i % n_out);
        for (bool trans : {true, false}) {
            double sum = 0, sum2 = 0;
            for (int s = 0; s < kSeeds; ++s) {
                const double x = trans ? t[s][i] : r[s][i];
                sum += x;
                sum2 += x * x;
            }
            const double f = exact(b, j, trans);
            if (f == 0) {
                ++v.zero_bins;
                v.nonzero += sum2 != 0;
                continue;
            }
            const double mean = sum / kSeeds;
            const double var = std::max(0.0, (sum2 - sum * mean) / (kSeeds - 1));
            const double sigma = std::sqrt(var / kSeeds);
            // Floats hold the tallies: allow their rounding on top of sigma.
            const double z = (mean - f) / std::max(sigma, 1e-6 * f);
            ++v.bins;
            v.within += std::fabs(z) <= 3;
            v.mean_z2 += z * z;
            if (std::fabs(z) > std::fabs(v.worst_z)) {
                v.worst_z = z;
                v.worst = std::string(trans ? "T" : "R") + "(" + std::to_string(b) + " -> " + std::to_string(j) +
                          ") mean " + std::to_string(mean) + " expected " + std::to_string(f) + " sigma " +
                          std::to_string(sigma);
            }
        }
    }
    if (v.bins > 0) v.mean_z2 /= v.bins;
    return v;
}

void require_unbiased(const Verdict& v) {
    INFO("bins " << v.bins << ", within 3 sigma " << v.within << ", mean z^2 " << v.mean_z2 << "; worst z "
                 << v.worst_z << ": " << v.worst << "; zero bins " << v.zero_bins << " (" << v.nonzero
                 << " not zero)");
    MESSAGE("bins within 3 sigma: " << v.within << " of " << v.bins << ", mean z^2 " << v.mean_z2 << ", worst z "
                                    << v.worst_z);
    CHECK(v.bins > 0);
    CHECK(v.within >= 0.99 * v.bins);
    // t with 19 degrees of freedom has E[t^2] = 19/17; a biased bin set drifts far above.
    CHECK(v.mean_z2 < 1.6);
    CHECK(v.nonzero == 0);
}

// With 20 seeds the t statistic of an unbiased bin exceeds 3 with probability
// 0.73% (19 degrees of freedom), and bins of one incident cell share photons, so
// the count of such bins varies more than a binomial one: the 1% allowance is
// safe from chance only with many bins. The sheets use Klems full (21025 bins a
// block: about 160 beyond 3 sigma for an unbiased estimator, 210 allowed), the
// costlier trans scene Klems half (5329; about 40, 53 allowed).
GenerateConfig config(KlemsKind kind, Bounds b, std::uint64_t samples, int split, SplitRule rule) {
    GenerateConfig c = klems_config(b, samples);
    c.klems = kind;
    c.bin_variance = false;
    c.trace.split = split;
    c.trace.split_rule = rule;
    // Watertight: in Embree's fast mode a ray can slip through the edge two
    // triangles share (about 1e-7 of the hits here), and one such path puts
    // light into a bin whose closed form is exactly 0.
    c.embree_mode = EmbreeMode::robust;
    return c;
}

double lambda_over_pi(KlemsKind kind, int j) { return KlemsBasis::of(kind).lambda(j) / kPi; }

}  // namespace

TEST_CASE("unbiased: a Lambertian sheet, R = rho lambda / pi in every bin") {
    const double rho = 0.6;
    Scene scene;
    const auto white = scene.add_material(Material::lambertian("white", rho));
    add_plate(scene, -50, 50, -50, 50, 0, white, white);
    const KlemsKind kind = KlemsKind::Full;
    const ClosedForm exact = [&](int, int j, bool t) { return t ? 0.0 : rho * lambda_over_pi(kind, j); };
    // Both rules: the default, and the one before it.
    for (SplitRule rule : {SplitRule::lambertian, SplitRule::first_surface}) {
        CAPTURE(int(rule));
        require_unbiased(check_bins(scene, config(kind, box(0, 1, 0, 1, -0.01, 0), 144, 32, rule), exact));
    }
}

TEST_CASE("unbiased: a periodic sheet with a square hole, T = open fraction on the diagonal") {
    // Period [0,1]^2, hole [0.25, 0.75]^2: open fraction 1/4.
    const double rho = 0.8, open = 0.25;
    Scene scene;
    const auto white = scene.add_material(Material::lambertian("white", rho));
    add_plate(scene, 0, 1, 0, 0.25, 0, white, white);
    add_plate(scene, 0, 1, 0.75, 1, 0, white, white);
    add_plate(scene, 0, 0.25, 0.25, 0.75, 0, white, white);
    add_plate(scene, 0.75, 1, 0.25, 0.75, 0, white, white);
    const KlemsKind kind = KlemsKind::Full;
    const ClosedForm exact = [&](int b, int j, bool t) {
        if (t) return b == j ? open : 0.0;
        return rho * (1 - open) * lambda_over_pi(kind, j);
    };
    GenerateConfig c = config(kind, box(0, 1, 0, 1, -0.01, 0), 144, 32, SplitRule::lambertian);
    c.trace.periodic = periodic_xy;
    require_unbiased(check_bins(scene, c, exact));
}

TEST_CASE("unbiased: a trans sheet over a Lambertian floor, every kind of child and a second split") {
    const double colour = 0.8, trans = 0.6, tspec = 0.5, floor_rho = 0.5;
    const double r = colour * (1 - trans), td = colour * trans * (1 - tspec), ts = colour * trans * tspec;
    const double total = r + (td + ts) * (td + ts) * floor_rho / (1 - r * floor_rho);
    Scene scene;
    const auto sheet = scene.add_material(Material::trans("sheet", Rgb::grey(colour), 0, 0, trans, tspec));
    const auto floor = scene.add_material(Material::lambertian("floor", floor_rho));
    add_plate(scene, 0, 1, 0, 1, 0, sheet, sheet);
    add_plate(scene, 0, 1, 0, 1, -1, floor, floor);
    // The lobes are what the closed form assumes, at any incidence.
    const Material::Albedo a = scene.materials[sheet].albedo(normalize(Vec3{0.3, 0.2, -1}), {0, 0, 1}, Side::front);
    REQUIRE(a.reflect == doctest::Approx(r));
    REQUIRE(a.transmit == doctest::Approx(td + ts));
    const KlemsKind kind = KlemsKind::Half;
    const ClosedForm exact = [&](int, int j, bool t) { return t ? 0.0 : total * lambda_over_pi(kind, j); };
    GenerateConfig c = config(kind, box(0, 1, 0, 1, -1.01, 0), 72, 32, SplitRule::lambertian);
    c.trace.periodic = periodic_xy;
    c.trace.max_diffuse = c.trace.max_reflections = 200;  // the closed form sums the whole series
    require_unbiased(check_bins(scene, c, exact));
}
