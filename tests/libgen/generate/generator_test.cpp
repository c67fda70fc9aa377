#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <libgen/generate/error_estimate.h>
#include <libgen/generate/generator.h>
#include <libreduce/core/error.h>

#include "sampler_scenes.h"

using namespace bsdf;
using namespace testscenes;

namespace {

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
    double m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, double(std::fabs(a[i] - b[i])));
    return m;
}

bool same_bytes(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE("generator: sample counts follow genBSDF") {
    std::uint64_t nx, ny;
    aperture_strata(2000, 1, 1, nx, ny);
    CHECK(nx == 45);
    CHECK(ny == 45);
    aperture_strata(2000, 2, 1, nx, ny);
    CHECK(nx == 64);
    CHECK(ny == 32);
}

TEST_CASE("generator: tally sizes; tree resolutions outside 1..12 are refused") {
    GenerateConfig c;
    c.basis = BasisKind::tree4;
    c.log2_res = 5;
    c.backward = true;
    c.forward = false;
    // 1024 incident x 1024 exiting cells, T and R and their variances, as floats.
    CHECK(tally_bytes(c) == 4u * 1024u * 1024u * 4u);
    c.bin_variance = false;
    CHECK(tally_bytes(c) == 2u * 1024u * 1024u * 4u);
    c.forward = true;
    c.chroma = true;  // X and Z for T and R as well
    CHECK(tally_bytes(c) == 2u * 6u * 1024u * 1024u * 4u);
    for (int g : {0, 13}) {
        c.log2_res = g;
        try {
            (void)tally_bytes(c);
            FAIL("no error for 2^" << g);
        } catch (const UsageError& e) {
            CHECK(std::string(e.what()) == "tensor-tree resolution 2^" + std::to_string(g) + " is out of range (1..12)");
        }
    }
}

TEST_CASE("generator: an empty aperture transmits 1 straight through, on the diagonal") {
    Scene empty;
    for (BasisKind kind : {BasisKind::klems, BasisKind::tree4, BasisKind::tree3}) {
        GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.1, 0), 64);
        c.basis = kind;
        c.log2_res = 3;
        c.forward = true;
        const GenerateResult r = generate(empty, c);
        REQUIRE(r.runs.size() == 2);
        const int n = r.basis.res();
        for (const RunTally& run : r.runs) {
            for (int b = 0; b < run.n_in; ++b) {
                CHECK(run.cells[b].account.transmitted == doctest::Approx(1.0).epsilon(1e-12));
                double off = 0;
                for (int j = 0; j < run.n_out; ++j) off += run.refl[run.index(b, j)];
                CHECK(off == 0.0);
                int diag = b;
                if (kind == BasisKind::tree3) diag = -1;  // checked below
                if (diag >= 0) CHECK(run.trans[run.index(b, diag)] == doctest::Approx(1.0).epsilon(1e-6));
                if (kind == BasisKind::tree3) {
                    // Row b: column N-1-b, zipper row N/2 (even b) or N/2-1 (odd b).
                    // genBSDF's zipper D.y (up to 1/N) moves a few photons of the
                    // row's edge into the next column toward grazing (§6.3).
                    const int oy = b % 2 == 0 ? n / 2 : n / 2 - 1;
                    const double main = run.trans[run.index(b, (n - 1 - b) * n + oy)];
                    const double leak = b > 0 ? run.trans[run.index(b, (n - b) * n + oy)] : 0.0;
                    CHECK(main > 0.9);
                    CHECK(main + leak == doctest::Approx(1.0).epsilon(1e-6));
                }
            }
        }
    }
}

TEST_CASE("generator: a thin Lambertian diffuser gives f = 0.5/pi, within 3 sigma in every cell") {
    Scene scene;
    const auto white = scene.add_material(Material::lambertian("white", 0.5));
    add_plate(scene, 0, 1, 0, 1, 0, white, white);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.01, 0), 2000);
    c.bin_variance = true;
    const GenerateResult r = generate(scene, c);
    const RunTally& run = r.runs.at(0);
    const KlemsBasis& kb = KlemsBasis::full();
    const double f0 = 0.5 / kPi;
    int worst_b = -1, beyond3 = 0;
    double worst_z = 0;
    std::vector<double> pooled(run.n_out, 0.0), pooled_var(run.n_out, 0.0);
    for (int b = 0; b < run.n_in; ++b) {
        const CellTally& cell = run.cells[b];
        // Energy account: every photon is reflected, absorbed or (a grazing one
        // starting within 1e-5*tan(theta) of the plate's edge, §5.1) misses it.
        CHECK(cell.account.sum() == doctest::Approx(1.0).epsilon(1e-12));
        CHECK(cell.account.transmitted < 1e-3);
        CHECK(cell.account.lost == 0.0);
        // The cell's mean BSDF over the hemisphere, R/pi, within 3 sigma of 0.5/pi.
        const double z = (cell.account.reflected - 0.5) / cell.reflected_error;
        beyond3 += std::fabs(z) > 3;
        if (std::fabs(z) > std::fabs(worst_z)) { worst_z = z; worst_b = b; }
        for (int j = 0; j < run.n_out; ++j) {
            pooled[j] += run.refl[run.index(b, j)] / run.n_in;
            pooled_var[j] += run.refl_var[run.index(b, j)] / (double(run.n_in) * run.n_in);
        }
    }
    // 145 cells: the largest of 145 normal deviates exceeds 3 sigma about one time
    // in three, so the bound per cell is 3 sigma for 99% of the cells and 4 sigma
    // (family-wise p = 0.01) for all; the hemispherical mean is held to 3 sigma.
    INFO("worst incident cell " << worst_b << " z = " << worst_z << ", beyond 3 sigma: " << beyond3);
    CHECK(std::fabs(worst_z) < 4.0);
    CHECK(beyond3 <= 2);
    const RunSummary sum = r.summary(run);
    CHECK(std::fabs(sum.hemi_r - 0.5) < 3 * sum.hemi_r_error);
    // Every exiting cell, pooled over the incident cells (about 1500 photons each):
    // f_j = F_j / lambda_j within 3 sigma of 0.5/pi.
    double worst_j = 0;
    int beyond3_j = 0;
    for (int j = 0; j < run.n_out; ++j) {
        const double f = pooled[j] / kb.lambda(j), sigma = std::sqrt(pooled_var[j]) / kb.lambda(j);
        worst_j = std::max(worst_j, std::fabs(f - f0) / sigma);
        beyond3_j += std::fabs(f - f0) > 3 * sigma;
    }
    INFO("worst exiting cell z = " << worst_j << ", beyond 3 sigma: " << beyond3_j);
    CHECK(worst_j < 4.0);
    CHECK(beyond3_j <= 2);
}

TEST_CASE("generator: a tilted mirror puts the peak in the predicted cell") {
    // Mirror plane z = -tan(a)*y, normal (0, sin a, cos a): normal incidence from the
    // room reflects to (0, sin 2a, cos 2a): theta 40 deg, phi 90 deg for a = 20 deg,
    // Klems band 4 (35-45 deg, 24 patches), k = 6: patch 51.
    const double a = 20 * kPi / 180, t = std::tan(a);
    Scene scene;
    const auto mirror = scene.add_material(Material::mirror("m", Rgb::grey(0.9)));
    add_quad(scene, {0, 0, 0}, {1, 0, 0}, {1, 1, -t}, {0, 1, -t}, mirror, mirror);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -t, 0), 2000);
    c.only_cells = {0};
    const GenerateResult r = generate(scene, c);
    const RunTally& run = r.runs.at(0);
    int peak = 0;
    for (int j = 1; j < run.n_out; ++j)
        if (run.refl[run.index(0, j)] > run.refl[run.index(0, peak)]) peak = j;
    CHECK(peak == 51);
    CHECK(KlemsBasis::full().patch_of(Vec3{0, std::sin(2 * a), std::cos(2 * a)}) == 51);
    CHECK(run.refl[run.index(0, 51)] > 0.5);
    // Transmitted photons are those that miss the mirror past its x edges (cell 0
    // reaches 5 deg off normal): at most tan(20 deg) tan(5 deg) = 0.032 of them. Each
    // photon that hits it is reflected with probability 0.9 at weight 1: binomial,
    // held to 4 sigma.
    const EnergyAccount& acc = run.cells[0].account;
    const double hit = 1 - acc.transmitted, n_hit = hit * double(r.photons_per_cell);
    CHECK(acc.lost == 0);
    CHECK(acc.transmitted < std::tan(a) * std::tan(5 * kPi / 180));
    CHECK(std::fabs(acc.reflected / hit - 0.9) < 4 * std::sqrt(0.9 * 0.1 / n_hit));
}

TEST_CASE("generator: a 6 mm pane of n = 1.52 transmits the thin-slab Fresnel value at normal incidence") {
    const double n = 1.52, R = (n - 1) * (n - 1) / ((n + 1) * (n + 1));
    const double T = (1 - R) * (1 - R) / (1 - R * R);  // = (1-R)/(1+R), all internal reflections
    // Dielectric slab: one-sided faces whose fronts point out of the glass.
    Scene scene;
    const auto glass = scene.add_material(Material::dielectric("glass", Rgb::grey(1), n));
    add_plate(scene, 0, 1, 0, 1, 0, glass, glass);
    add_quad(scene, {0, 0, -0.006}, {0, 1, -0.006}, {1, 1, -0.006}, {1, 0, -0.006}, glass, glass);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.006, 0), 200000);
    c.only_cells = {0};
    const GenerateResult r = generate(scene, c);
    const CellTally& cell = r.runs.at(0).cells[0];
    MESSAGE("6 mm pane: T = " << cell.account.transmitted << " +- " << cell.transmitted_error << ", thin slab " << T);
    INFO("T = " << cell.account.transmitted << " +- " << cell.transmitted_error << ", thin slab " << T);
    CHECK(std::fabs(cell.account.transmitted / T - 1) < 0.003);
    CHECK(cell.account.sum() == doctest::Approx(1.0).epsilon(1e-12));
    // Radiance's glass material (one surface standing for the pane) gives the same.
    Scene thin;
    const auto g = thin.add_material(Material::glass("pane", Rgb::grey(1), n));
    add_plate(thin, 0, 1, 0, 1, 0, g, g);
    const GenerateResult r2 = generate(thin, c);
    CHECK(std::fabs(r2.runs.at(0).cells[0].account.transmitted / T - 1) < 0.003);
}

TEST_CASE("generator: a clear pane at -c 200 gives every patch its Fresnel T and R, without noise (issue 24)") {
    // Radiance's glass (mgf-subset.md §12.4), transmissivity 0.96, as
    // models/clear_glass.rad. Both branches of every glass event are traced with
    // their weights (TraceConfig::specular_branch), so a photon carries T(theta)
    // and R(theta) exactly, and a patch's value is the mean of T over its photons'
    // directions: within 0.001 of its average over the patch (uniform in projected
    // solid angle, i.e. in cos^2 theta), azimuthally symmetric.
    Scene scene;
    const Material glass = Material::glass("clear_glass", Rgb::grey(0.96));
    const auto g = scene.add_material(glass);
    add_plate(scene, 0, 1, 0, 1, -1e-6, g, g);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -2e-6, 0), 200);
    // Periodic: a photon entering near an edge at 89.9 degrees would otherwise
    // slip past the pane (1.2e-5 m of depth moves it 7 mm sideways).
    c.trace.periodic = periodic_xy;
    const GenerateResult r = generate(scene, c);
    const RunTally& run = r.runs.at(0);
    const KlemsBasis& kb = r.basis.klems_basis();
    double worst_t = 0, worst_r = 0;
    for (int b = 0; b < run.n_in; ++b) {
        const KlemsBand& band = kb.band(kb.band_of(b));
        const double c_hi = std::cos(band.theta_lo * kPi / 180), c_lo = std::cos(band.theta_hi * kPi / 180);
        double t = 0, rr = 0;
        const int n = 20000;
        for (int i = 0; i < n; ++i) {
            const double c2 = c_lo * c_lo + (c_hi * c_hi - c_lo * c_lo) * (i + 0.5) / n;
            const double ct = std::sqrt(c2), st = std::sqrt(1 - c2);
            Material::Choice scratch;
            const Material::Choice& ch = glass.choice({st, 0, -ct}, {0, 0, 1}, Side::front, scratch);
            t += ch.L.spec_t.g;
            rr += ch.L.spec_r.g;
        }
        t /= n;
        rr /= n;
        const EnergyAccount& a = run.cells[b].account;
        CAPTURE(b);
        CHECK(std::fabs(a.transmitted - t) < 0.001);
        CHECK(std::fabs(a.reflected - rr) < 0.001);
        worst_t = std::max(worst_t, std::fabs(a.transmitted - t));
        worst_r = std::max(worst_r, std::fabs(a.reflected - rr));
        if (b == 0) {
            CHECK(a.transmitted == doctest::Approx(0.8814).epsilon(1e-4));
            CHECK(a.reflected == doctest::Approx(0.0786).epsilon(1e-3));
        }
    }
    MESSAGE("clear pane, -c 200: worst patch |T - Fresnel| " << worst_t << ", |R - Fresnel| " << worst_r);
}

TEST_CASE("generator: a perforated screen with open fraction q transmits q directly at normal incidence") {
    // 10 x 10 square holes of side 0.05 on a pitch of 0.1: q = 0.25. Black plate.
    Scene scene;
    const auto black = scene.add_material(Material::lambertian("black", 0.0));
    const double p = 0.1, h = 0.05, q = h * h / (p * p);
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j) {
            const double x = i * p, y = j * p, a = (p - h) / 2;
            add_plate(scene, x, x + p, y, y + a, 0, black, black);                  // below the hole
            add_plate(scene, x, x + p, y + a + h, y + p, 0, black, black);          // above
            add_plate(scene, x, x + a, y + a, y + a + h, 0, black, black);          // left
            add_plate(scene, x + a + h, x + p, y + a, y + a + h, 0, black, black);  // right
        }
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.001, 0), 40000);
    c.only_cells = {0};
    const GenerateResult r = generate(scene, c);
    const RunTally& run = r.runs.at(0);
    const double direct = run.trans[run.index(0, 0)];
    const double sigma = std::sqrt(q * (1 - q) / double(r.photons_per_cell));  // binomial bound
    MESSAGE("perforated screen: direct T = " << direct << ", q = " << q << ", sigma " << sigma);
    INFO("direct T = " << direct << ", q = " << q << ", sigma " << sigma);
    CHECK(std::fabs(direct - q) < 3 * sigma);
    CHECK(run.cells[0].account.transmitted == doctest::Approx(direct));
}

TEST_CASE("generator: 1 and N threads give identical tallies; the seed changes them") {
    Scene scene;
    const auto m = scene.add_material(Material::trans("t", Rgb::grey(0.8), 0.04, 0.05, 0.5, 0.3));
    add_quad(scene, {0, 0, 0}, {1, 0, -0.2}, {1, 1, -0.2}, {0, 1, 0}, m, m);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.2, 0), 5000);  // > 1 batch per cell
    c.forward = true;
    c.threads = 1;
    const GenerateResult a = generate(scene, c);
    c.threads = 2;
    const GenerateResult b = generate(scene, c);
    c.threads = 7;
    const GenerateResult d = generate(scene, c);
    REQUIRE(a.runs.size() == 2);  // forward and backward
    REQUIRE(b.runs.size() == 2);
    REQUIRE(d.runs.size() == 2);
    for (std::size_t k = 0; k < a.runs.size(); ++k) {
        CHECK(same_bytes(a.runs[k].trans, b.runs[k].trans));
        CHECK(same_bytes(a.runs[k].refl, b.runs[k].refl));
        CHECK(same_bytes(a.runs[k].trans, d.runs[k].trans));
        CHECK(same_bytes(a.runs[k].refl, d.runs[k].refl));
    }
    c.seed = 2;
    const GenerateResult e = generate(scene, c);
    CHECK(max_abs_diff(a.runs[0].refl, e.runs[0].refl) > 0);
}

TEST_CASE("generator: periodic mode, one slat stands for a 100-slat blind") {
    // Flat Lambertian slats (rd 0.5 both sides), depth 1.2, pitch 1, horizontal.
    auto slat = [](Scene& s, std::uint32_t m, double y) {
        add_quad(s, {0, y, 0}, {1, y, 0}, {1, y, -1.2}, {0, y, -1.2}, m, m);
    };
    Scene one, many;
    const auto m1 = one.add_material(Material::lambertian("slat", 0.5));
    slat(one, m1, 0.5);
    const auto m2 = many.add_material(Material::lambertian("slat", 0.5));
    for (int i = 0; i < 100; ++i) slat(many, m2, 0.5 + i);
    GenerateConfig c1 = klems_config(box(0, 1, 0, 1, -1.2, 0), 4000);
    c1.trace.periodic = periodic_y;
    c1.trace.max_diffuse = 100;
    c1.trace.max_reflections = 100;
    GenerateConfig c2 = c1;
    c2.trace.periodic = periodic_none;
    c2.box = box(0, 1, 0, 100, -1.2, 0);
    const GenerateResult r1 = generate(one, c1), r2 = generate(many, c2);
    const RunSummary s1 = r1.summary(r1.runs[0]), s2 = r2.summary(r2.runs[0]);
    const double n1 = r1.runs[0].cells[0].transmitted_error, n2 = r2.runs[0].cells[0].transmitted_error;
    MESSAGE("periodic slat vs 100 slats: normal T " << s1.normal_t << " vs " << s2.normal_t << "; hemi T " << s1.hemi_t
            << " vs " << s2.hemi_t << "; hemi R " << s1.hemi_r << " vs " << s2.hemi_r << "; sigma(hemi T) "
            << s1.hemi_t_error);
    INFO("normal T " << s1.normal_t << " vs " << s2.normal_t << "; hemi T " << s1.hemi_t << " vs " << s2.hemi_t
                     << "; hemi R " << s1.hemi_r << " vs " << s2.hemi_r);
    CHECK(std::fabs(s1.normal_t - s2.normal_t) < 3 * std::hypot(n1, n2));
    // Edge slats of the finite blind differ by O(1/100); the rest is noise.
    CHECK(std::fabs(s1.hemi_t - s2.hemi_t) < 3 * std::hypot(s1.hemi_t_error, s2.hemi_t_error) + 0.005);
    CHECK(std::fabs(s1.hemi_r - s2.hemi_r) < 3 * std::hypot(s1.hemi_r_error, s2.hemi_r_error) + 0.005);
}

TEST_CASE("generator: splitting at the first diffusing surface is unbiased and less noisy") {
    // Tilted Lambertian-plus-gloss plate (plastic, Ward roughness 0.1) and a black
    // sill under it, so that paths can be interreflected or absorbed.
    Scene scene;
    const auto gloss = scene.add_material(Material::plastic("gloss", Rgb::grey(0.6), 0.1, 0.1));
    const auto white = scene.add_material(Material::lambertian("white", 0.8));
    add_quad(scene, {0, 0, 0}, {1, 0, -0.3}, {1, 1, -0.3}, {0, 1, 0}, gloss, gloss);
    add_plate(scene, 0, 1, 0, 1, -0.3, white, white);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.3, 0), 1000);
    const GenerateResult analog = generate(scene, c);
    c.trace.split = 16;
    const GenerateResult split = generate(scene, c);
    c.samples = 16000;
    c.trace.split = 0;
    const GenerateResult fine = generate(scene, c);  // the reference: 16 times the photons
    const RunSummary a = analog.summary(analog.runs[0]), s = split.summary(split.runs[0]),
                     f = fine.summary(fine.runs[0]);
    MESSAGE("hemispherical R: analog " << a.hemi_r << " +- " << a.hemi_r_error << ", split " << s.hemi_r << " +- "
                                       << s.hemi_r_error << ", reference " << f.hemi_r << " +- " << f.hemi_r_error);
    CHECK(std::fabs(s.hemi_r - f.hemi_r) < 3 * std::hypot(s.hemi_r_error, f.hemi_r_error));
    CHECK(std::fabs(s.normal_r - f.normal_r) < 0.02);
    CHECK(s.hemi_r_error < a.hemi_r_error);
    // Per-bin noise against the reference: the split run is closer than the analog one.
    auto rms = [&](const GenerateResult& r) {
        double num = 0, den = 0;
        const RunTally &x = r.runs[0], &y = fine.runs[0];
        for (std::size_t i = 0; i < x.refl.size(); ++i) {
            num += double(x.refl[i] - y.refl[i]) * (x.refl[i] - y.refl[i]);
            den += double(y.refl[i]) * y.refl[i];
        }
        return std::sqrt(num / den);
    };
    MESSAGE("relative RMS of the reflection bins: analog " << rms(analog) << ", split " << rms(split));
    CHECK(rms(split) < 0.6 * rms(analog));
    REQUIRE(split.runs[0].cells.size() == 145);
    for (const CellTally& cell : split.runs[0].cells) CHECK(std::fabs(cell.account.sum() - 1) < 1e-9);
}

TEST_CASE("generator: coloured filters multiply RGB, and Visible is the Y of the product (genbsdf.md §7, §9)") {
    // Two clear-specular trans sheets (spec 0, trans 1, tspec 1: all light passes
    // straight on with coefficient C per channel), a red and a green filter. At
    // normal incidence T = C1 * C2 per channel: Y(C1 C2) = 0.0848, while the product
    // of the luminances is 0.1986, 2.3 times as much.
    const Rgb red{0.9, 0.1, 0.1}, green{0.1, 0.9, 0.1};
    const double y_rgb = luminance(red * green), y_prod = luminance(red) * luminance(green);
    REQUIRE(std::fabs(y_rgb / y_prod - 1) > 0.2);
    Scene scene;
    const auto m1 = scene.add_material(Material::trans("red", red, 0, 0, 1, 1));
    const auto m2 = scene.add_material(Material::trans("green", green, 0, 0, 1, 1));
    add_plate(scene, 0, 1, 0, 1, 0, m1, m1);
    add_plate(scene, -1, 2, -1, 2, -0.01, m2, m2);  // wider: oblique photons cannot miss it
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.01, 0), 20000);
    c.only_cells = {0};
    c.chroma = true;
    const GenerateResult r = generate(scene, c);
    CHECK(r.rgb_transport);
    const RunTally& run = r.runs.at(0);
    const CellTally& cell = run.cells[0];
    // Each photon that passes both sheets carries Y = y_rgb / y_prod; it passes with
    // probability y_prod. 4 sigma of that binomial estimate:
    const double ns = double(r.photons_per_cell);
    const double sigma = std::sqrt(y_prod * (1 - y_prod) / ns) * (y_rgb / y_prod);
    INFO("T = " << cell.account.transmitted << ", Y(C1 C2) = " << y_rgb << ", Y(C1) Y(C2) = " << y_prod);
    CHECK(std::fabs(cell.account.transmitted - y_rgb) < 4 * sigma);
    // All of it in the straight-through patch, with its X and Z from the same tally.
    const std::size_t i = run.index(0, 0);
    CHECK(double(run.trans[i]) == doctest::Approx(cell.account.transmitted).epsilon(1e-6));
    const double xr = cie_X(red * green) / y_rgb, zr = cie_Z(red * green) / y_rgb;
    CHECK(double(run.trans_x[i]) / double(run.trans[i]) == doctest::Approx(xr).epsilon(1e-6));
    CHECK(double(run.trans_z[i]) / double(run.trans[i]) == doctest::Approx(zr).epsilon(1e-6));
    // The energy account is in Y of RGB too: the absorbed RGB, 1 - C1 C2 per channel
    // in expectation, brings the sum to 1 (absorption events carry 1 - C over the
    // absorption probability, material.h).
    // A photon is absorbed at the red sheet (p 0.688, Y 1.0) or at the green one
    // (p 0.114, Y 2.0): per-photon SD 0.55.
    const double absorbed_sigma = 0.55 / std::sqrt(ns);
    CHECK(std::fabs(cell.account.absorbed - (1 - y_rgb)) < 4 * absorbed_sigma);
    CHECK(cell.account.lost == 0);
}

TEST_CASE("generator: a grey scene keeps the scalar path; a coloured one switches to RGB without +C") {
    Scene grey;
    const auto g = grey.add_material(Material::lambertian("grey", 0.5, 0.3));
    add_plate(grey, 0, 1, 0, 1, 0, g, g);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.01, 0), 500);
    c.only_cells = {0};
    CHECK_FALSE(generate(grey, c).rgb_transport);
    // A coloured material that no face uses, and a coloured dielectric (whose
    // lobes ignore colour), leave the scene grey.
    (void)grey.add_material(Material::plastic("unused", Rgb{0.9, 0.1, 0.1}, 0, 0));
    const auto glass = grey.add_material(Material::dielectric("tinted", Rgb{0.9, 0.5, 0.5}, 1.5));
    add_plate(grey, 0, 1, 0, 1, -0.005, glass, glass);
    CHECK_FALSE(generate(grey, c).rgb_transport);
    Scene col;
    const auto m = col.add_material(Material::plastic("magenta", Rgb{1.678, 0.344, 0.601}, 0.02, 0.05));
    add_plate(col, 0, 1, 0, 1, 0, m, m);
    const GenerateResult r = generate(col, c);
    CHECK(r.rgb_transport);
    CHECK_FALSE(r.runs.at(0).has_colour());  // no chroma blocks without +C
}

TEST_CASE("generator: in colour, a path stopped by -ab accounts for the RGB it would have carried on") {
    // A red clear filter over a green Lambertian plate, -ab 0: every photon that
    // reaches the plate and picks its lobe is lost there. Lost is then
    // Y(red * green) = 0.0848, not the Y of the light arriving at the plate, and
    // the account sums to 1.
    const Rgb red{0.9, 0.1, 0.1}, green{0.1, 0.9, 0.1};
    Scene scene;
    const auto f = scene.add_material(Material::trans("red", red, 0, 0, 1, 1));
    const auto g = scene.add_material(Material::plastic("green", green, 0, 0));
    add_plate(scene, 0, 1, 0, 1, 0, f, f);
    add_plate(scene, -1, 2, -1, 2, -0.01, g, g);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.01, 0), 20000);
    c.only_cells = {0};
    c.trace.max_diffuse = 0;
    const GenerateResult r = generate(scene, c);
    REQUIRE(r.rgb_transport);
    const EnergyAccount& a = r.runs.at(0).cells[0].account;
    const double y_rgb = luminance(red * green), p = luminance(red) * luminance(green);
    const double ns = double(r.photons_per_cell);
    const double sigma = std::sqrt(p * (1 - p) / ns) * (y_rgb / p);  // a lost photon carries y_rgb / p
    INFO("lost " << a.lost << ", expected " << y_rgb << "; sum " << a.sum());
    CHECK(std::fabs(a.lost - y_rgb) < 4 * sigma);
    CHECK(a.transmitted == 0);
    CHECK(a.reflected == 0);
    CHECK(std::fabs(a.sum() - 1) < 4 * (sigma + 0.55 / std::sqrt(ns)));
}

namespace {

// A perforated black screen (open fraction 0.25) over a white Lambertian back:
// direct transmission depends on where a photon enters (stratified points make
// it far less noisy than per-photon moments say), reflection on the diffuser.
Scene screen_scene() {
    Scene scene;
    const auto black = scene.add_material(Material::lambertian("black", 0.0));
    const auto white = scene.add_material(Material::lambertian("white", 0.6));
    const double p = 0.25, h = 0.125;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const double x = i * p, y = j * p, a = (p - h) / 2;
            add_plate(scene, x, x + p, y, y + a, 0, white, black);
            add_plate(scene, x, x + p, y + a + h, y + p, 0, white, black);
            add_plate(scene, x, x + a, y + a, y + a + h, 0, white, black);
            add_plate(scene, x + a + h, x + p, y + a, y + a + h, 0, white, black);
        }
    return scene;
}

// Sum over a block's bins of the variance across seeds (unbiased), and the mean
// over seeds of the estimate sum(cell_var).
struct Spread {
    double empirical = 0, estimated = 0, dh_empirical = 0, dh_estimated = 0;
};
Spread spread_over_seeds(const Scene& scene, GenerateConfig c, int seeds, bool transmission) {
    std::vector<GenerateResult> rs;
    for (int s = 1; s <= seeds; ++s) {
        c.seed = std::uint64_t(s);
        rs.push_back(generate(scene, c));
    }
    Spread out;
    const RunTally& r0 = rs[0].runs[0];
    for (std::size_t i = 0; i < r0.trans.size(); ++i) {
        double m = 0, m2 = 0;
        for (const GenerateResult& r : rs) {
            const double v = transmission ? r.runs[0].trans[i] : r.runs[0].refl[i];
            m += v;
            m2 += v * v;
        }
        m /= seeds;
        out.empirical += (m2 / seeds - m * m) * seeds / (seeds - 1);
    }
    for (int b = 0; b < r0.n_in; ++b) {
        double m = 0, m2 = 0;
        for (const GenerateResult& r : rs) {
            const double v = transmission ? r.runs[0].cells[b].account.transmitted : r.runs[0].cells[b].account.reflected;
            m += v;
            m2 += v * v;
        }
        m /= seeds;
        out.dh_empirical += (m2 / seeds - m * m) * seeds / (seeds - 1);
    }
    for (const GenerateResult& r : rs) {
        const BlockError e = grid_block_error(r.runs[0], transmission);
        for (double v : e.cell_var) out.estimated += v / seeds;
        for (const CellTally& cell : r.runs[0].cells) {
            const double d = transmission ? cell.transmitted_error : cell.reflected_error;
            out.dh_estimated += d * d / seeds;
        }
    }
    return out;
}

}  // namespace

TEST_CASE("generator: the error estimates match the spread over seeds, stratified points included") {
    const Scene scene = screen_scene();
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.001, 0), 400);
    c.klems = KlemsKind::Quarter;
    for (bool t : {true, false}) {
        const Spread s = spread_over_seeds(scene, c, 24, t);
        // 24 seeds: the empirical sums have about 30% / sqrt(bins) scatter; the
        // per-photon moments alone overstate T's variance several times here.
        MESSAGE((t ? "T" : "R") << ": across seeds " << s.empirical << ", estimated " << s.estimated << "; dh " << s.dh_empirical << " vs " << s.dh_estimated);
        CHECK(s.estimated / s.empirical == doctest::Approx(1.0).epsilon(0.25));
        CHECK(s.dh_estimated / s.dh_empirical == doctest::Approx(1.0).epsilon(0.35));
    }
}

TEST_CASE("generator: a target error is met in rounds, deterministically, with photons where the error is") {
    const Scene scene = screen_scene();
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.001, 0), 100);
    c.klems = KlemsKind::Quarter;
    c.target_error = 0.03;
    std::vector<GenerateConfig::RoundReport> rounds;
    c.on_round = [&](const GenerateConfig::RoundReport& r) { rounds.push_back(r); };
    c.threads = 1;
    const GenerateResult a = generate(scene, c);
    REQUIRE(a.target.rounds >= 2);
    CHECK(a.target.met);
    CHECK(!a.target.capped);
    CHECK(int(rounds.size()) == a.target.rounds);
    CHECK(rounds.back().next_photons == 0);
    for (const BlockError& e : a.errors) CHECK(e.leaf_f_rms <= 0.03);
    CHECK(a.target.worst <= 0.03);
    // The grazing cells, whose light the black screen mostly stops, need fewer
    // photons than the normal one: allocation is not uniform.
    const RunTally& run = a.runs[0];
    std::uint64_t lo = ~std::uint64_t(0), hi = 0;
    for (const CellTally& cell : run.cells) {
        lo = std::min(lo, cell.photons);
        hi = std::max(hi, cell.photons);
    }
    CHECK(hi > lo);
    CHECK(a.photons == [&] { std::uint64_t s = 0; for (const CellTally& x : run.cells) s += x.photons; return s; }());
    c.threads = 2;
    c.on_round = nullptr;
    const GenerateResult b = generate(scene, c);
    CHECK(same_bytes(a.runs[0].trans, b.runs[0].trans));
    CHECK(same_bytes(a.runs[0].refl, b.runs[0].refl));
    CHECK(same_bytes(a.runs[0].refl_var, b.runs[0].refl_var));
    CHECK(a.photons == b.photons);
    // A cap the target cannot be met within stops the run and says so.
    c.max_photons = a.photons / 3;
    const GenerateResult capped = generate(scene, c);
    CHECK(!capped.target.met);
    INFO("capped: photons " << capped.photons << " of " << c.max_photons << ", rounds " << capped.target.rounds << ", worst " << capped.target.worst);
    CHECK(capped.target.capped);
    CHECK(capped.photons <= c.max_photons);
    CHECK(capped.target.worst > 0.03);
}

TEST_CASE("generator: impossible target errors are refused") {
    const Scene scene = screen_scene();
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.001, 0), 100);
    for (double t : {-0.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
        c.target_error = t;
        CHECK_THROWS_WITH_AS(generate(scene, c), "the target error must be a positive number", UsageError);
    }
}
