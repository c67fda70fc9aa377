// Bsdf::sample against eval: chi-square tests on Klems and tensor-tree files (acceptance 3).
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/radiance_perturbation.h>
#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/xml/xml_reader.h>

#include "bsdf_test_data.h"
#include "bsdf_helpers.h"

using namespace bsdf;
using namespace bsdf_test;

namespace {

// Upper regularised incomplete gamma Q(a, x) (series / continued fraction).
double gamma_q(double a, double x) {
    if (x <= 0) return 1.0;
    const double gln = std::lgamma(a);
    if (x < a + 1) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 1000; ++n) {
            ap += 1;
            del *= x / ap;
            sum += del;
            if (std::fabs(del) < std::fabs(sum) * 1e-15) break;
        }
        return 1.0 - sum * std::exp(-x + a * std::log(x) - gln);
    }
    double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
    for (int i = 1; i < 1000; ++i) {
        const double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::fabs(d) < 1e-300) d = 1e-300;
        c = b + an / c;
        if (std::fabs(c) < 1e-300) c = 1e-300;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::fabs(del - 1) < 1e-15) break;
    }
    return std::exp(-x + a * std::log(x) - gln) * h;
}

// Chi-square p-value of observed counts against expected probabilities;
// bins expecting fewer than 5 samples are pooled.
double chi_square_p(const std::vector<double>& expected_p, const std::vector<double>& observed, double n) {
    double chi2 = 0, pool_e = 0, pool_o = 0;
    int dof = -1;
    for (std::size_t k = 0; k < expected_p.size(); ++k) {
        const double e = expected_p[k] * n;
        if (e < 5) {
            pool_e += e;
            pool_o += observed[k];
            continue;
        }
        chi2 += (observed[k] - e) * (observed[k] - e) / e;
        ++dof;
    }
    if (pool_e >= 5) {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        ++dof;
    } else {
        CHECK(pool_o <= pool_e + 10);
    }
    REQUIRE(dof > 0);
    return gamma_q(0.5 * dof, 0.5 * chi2);
}

}  // namespace

// ------------------------------------------------------------ acceptance 3

namespace {

// Sampling from a Klems document, binned into the exiting patches of the side
// reached; expected probabilities from the matrix itself.
void klems_chi_square(const Bsdf& b, Vec3 in, int n, std::uint64_t seed) {
    const KlemsBasis& B = KlemsBasis::full();
    const double S = b.direct_hemi(in);
    REQUIRE(S > 0);
    std::vector<double> expect(2 * B.size()), seen(2 * B.size(), 0.0);
    for (int side = 0; side < 2; ++side) {
        const KlemsForm f = klems_exiting_form(side == 0 ? 1 : -1);
        for (int p = 0; p < B.size(); ++p)
            expect[side * B.size() + p] = b.eval(in, B.patch_center(f, p)) * B.lambda(p) / S;
    }
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u01(0, 1);
    for (int k = 0; k < n; ++k) {
        const BsdfSample s = b.sample(in, u01(rng), {u01(rng), u01(rng)});
        REQUIRE(length(s.direction) == doctest::Approx(1.0));
        CHECK(s.weight == doctest::Approx(S));
        const int side = s.direction.z > 0 ? 0 : 1;
        const int p = B.patch_of(klems_exiting_form(side == 0 ? 1 : -1), s.direction);
        REQUIRE(p >= 0);
        seen[side * B.size() + p] += 1;
    }
    const double pv = chi_square_p(expect, seen, n);
    CAPTURE(in);
    MESSAGE("chi-square p = " << pv << " at in = (" << in.x << ", " << in.y << ", " << in.z << ")");
    CHECK(pv > 0.01);
}

// Sampling a tensor-tree document, binned into an 8x8 grid of the Shirley-Chiu
// square of each side; expected probabilities by exact integration of eval
// over each bin (the tree is constant on dyadic cells of at least 1/256).
void tree_chi_square(const Bsdf& b, Vec3 in, int n, std::uint64_t seed) {
    const int G = 8, sub = 32;
    const double S = b.direct_hemi(in);
    REQUIRE(S > 0);
    std::vector<double> expect(2 * G * G, 0.0), seen(2 * G * G, 0.0);
    double total = 0;
    for (int side = 0; side < 2; ++side)
        for (int bx = 0; bx < G; ++bx)
            for (int by = 0; by < G; ++by) {
                double sum = 0;
                for (int i = 0; i < sub; ++i)
                    for (int j = 0; j < sub; ++j) {
                        const Point2 s{(bx + (i + 0.5) / sub) / G, (by + (j + 0.5) / sub) / G};
                        sum += b.eval(in, exiting_from_square(s, side == 0 ? 1 : -1));
                    }
                const double e = sum / (sub * sub) * kPi / (G * G);
                expect[(side * G + bx) * G + by] = e;
                total += e;
            }
    CHECK(total == doctest::Approx(S).epsilon(1e-6));
    for (double& e : expect) e /= total;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u01(0, 1);
    for (int k = 0; k < n; ++k) {
        const BsdfSample s = b.sample(in, u01(rng), {u01(rng), u01(rng)});
        REQUIRE(length(s.direction) == doctest::Approx(1.0));
        const int side = s.direction.z > 0 ? 0 : 1;
        const Point2 sq = disk_to_square({s.direction.x, s.direction.y});
        seen[(side * G + coord_to_index(sq.x, G)) * G + coord_to_index(sq.y, G)] += 1;
    }
    const double pv = chi_square_p(expect, seen, n);
    CAPTURE(in);
    MESSAGE("chi-square p = " << pv << " at in = (" << in.x << ", " << in.y << ", " << in.z << ")");
    CHECK(pv > 0.01);
}

}  // namespace

TEST_CASE("bsdf: sampling a Klems file passes chi-square at three incidences") {
    const Bsdf b = Bsdf::load(testdata::local("radiance_sawtooth_klems.xml"));
    klems_chi_square(b, vec(0, 0, 1), 200000, 11);
    klems_chi_square(b, vec(37, 120, 1), 200000, 12);
    klems_chi_square(b, vec(70, 250, 1), 200000, 13);
    BsdfDocument doc;
    if (load("xml/pyradiance_metalGrate_klems.xml", doc)) {  // transmission and reflection, both sides
        const Bsdf g(doc);
        klems_chi_square(g, vec(0, 0, 1), 200000, 21);
        klems_chi_square(g, vec(50, 30, -1), 200000, 22);
        klems_chi_square(g, vec(80, 300, 1), 200000, 23);
    }
}

TEST_CASE("bsdf: sampling a TT4 file passes chi-square at three incidences") {
    const Bsdf small = Bsdf::load(testdata::local("ignis_simple_tensor_d3_refl_tt4.xml"));
    tree_chi_square(small, vec(10, 0, 1), 100000, 31);
    tree_chi_square(small, vec(60, 200, -1), 100000, 32);
    tree_chi_square(small, vec(35, 290, 1), 100000, 33);
    BsdfDocument doc;
    if (!load("xml/ignis_blinds_20deg_t45_tt4.xml", doc)) return;
    const Bsdf b(doc);
    tree_chi_square(b, vec(0, 0, 1), 200000, 41);
    tree_chi_square(b, vec(40, 135, 1), 200000, 42);
    tree_chi_square(b, vec(65, 300, -1), 200000, 43);  // back side: reflection and reversed transmission
}
