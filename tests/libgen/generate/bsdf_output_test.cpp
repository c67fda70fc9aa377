#include <doctest/doctest.h>

#include <cmath>

#include <libgen/generate/bsdf_output.h>

#include "sampler_scenes.h"

using namespace bsdf;
using namespace testscenes;

TEST_CASE("bsdf_output: tree grids are Y * N^2/pi, Klems matrices Y / lambda_j with rows = exiting patches") {
    Scene empty;
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.1, 0), 16);
    c.basis = BasisKind::tree4;
    c.log2_res = 2;
    GenerateResult r = generate(empty, c);
    const int n = 4;
    Grid g = tally_grid(r, r.runs[0], true, 'Y');
    REQUIRE(g.rank() == 4);
    REQUIRE(g.size() == std::size_t(n * n * n * n));
    for (int b = 0; b < n * n; ++b)
        for (int j = 0; j < n * n; ++j) {
            const int cell[4] = {b / n, b % n, j / n, j % n};
            CHECK(g.at(cell) == doctest::Approx(b == j ? n * n / kPi : 0.0).epsilon(1e-6));
        }
    // Rank 3: the live half only, row k's straight-through column N-1-k.
    c.basis = BasisKind::tree3;
    c.log2_res = 3;
    r = generate(empty, c);
    g = tally_grid(r, r.runs[0], true, 'Y');
    CHECK(g.rank() == 3);
    CHECK(g.size() == std::size_t(8 * 8 * 8 / 2));
    double total = 0;
    for (std::size_t i = 0; i < g.size(); ++i) total += g.data()[i];
    CHECK(total * kPi / 64 == doctest::Approx(4.0).epsilon(1e-6));  // 4 rows, each transmitting 1

    c.basis = BasisKind::klems;
    r = generate(empty, c);
    const std::vector<double> m = tally_matrix(r, r.runs[0], true, 'Y');
    const KlemsBasis& kb = KlemsBasis::full();
    for (int j = 0; j < kb.size(); j += 7)
        for (int b = 0; b < kb.size(); b += 5)
            CHECK(m[std::size_t(j) * kb.size() + b] == doctest::Approx(j == b ? 1 / kb.lambda(j) : 0.0));
}

TEST_CASE("bsdf_output: colour (+C) carries CIE X and Z of RGB materials, and u'v' trees") {
    const Rgb colour{0.8, 0.4, 0.2};
    Scene scene;
    const auto m = scene.add_material(Material::plastic("red", colour, 0, 0));
    add_plate(scene, 0, 1, 0, 1, 0, m, m);
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.01, 0), 500);
    c.chroma = true;
    const GenerateResult r = generate(scene, c);
    const RunTally& run = r.runs[0];
    REQUIRE(run.has_colour());
    // genbsdf.md §9 rows, to Radiance's 6 digits (the spec rounds them to 4);
    // every photon reflected by this material has the same chromaticity.
    const double X = 0.514145 * colour.r + 0.323884 * colour.g + 0.161971 * colour.b;
    const double Y = 0.265106 * colour.r + 0.670106 * colour.g + 0.064788 * colour.b;
    const double Z = 0.024101 * colour.r + 0.122853 * colour.g + 0.853047 * colour.b;
    double sx = 0, sy = 0, sz = 0;
    for (std::size_t i = 0; i < run.refl.size(); ++i) {
        sx += run.refl_x[i];
        sy += run.refl[i];
        sz += run.refl_z[i];
    }
    CHECK(sx / sy == doctest::Approx(X / Y).epsilon(1e-5));
    CHECK(sz / sy == doctest::Approx(Z / Y).epsilon(1e-5));
    // Hemispherical reflectance = Y: every photon is reflected with probability Y at
    // weight 1 (no specular lobe), so the mean over all photons is binomial, held to
    // 4 sigma.
    const double photons = double(run.n_in) * double(r.photons_per_cell);
    CHECK(std::fabs(sy / run.n_in - Y) < 4 * std::sqrt(Y * (1 - Y) / photons));

    // u', v' of the tree grids: the colour's chromaticity wherever light arrived,
    // neutral (4/19, 9/19) elsewhere.
    GenerateConfig t = c;
    t.basis = BasisKind::tree4;
    t.log2_res = 2;
    const GenerateResult rt = generate(scene, t);
    const Grid u = tally_grid(rt, rt.runs[0], false, 'u'), v = tally_grid(rt, rt.runs[0], false, 'v');
    const Grid ty = tally_grid(rt, rt.runs[0], true, 'Y'), tu = tally_grid(rt, rt.runs[0], true, 'u');
    const double den = X + 15 * Y + 3 * Z;
    for (std::size_t i = 0; i < u.size(); ++i) {
        CHECK(u.data()[i] == doctest::Approx(4 * X / den).epsilon(1e-4));
        CHECK(v.data()[i] == doctest::Approx(9 * Y / den).epsilon(1e-4));
        if (ty.data()[i] == 0) CHECK(tu.data()[i] == doctest::Approx(4.0 / 19));
    }
}
