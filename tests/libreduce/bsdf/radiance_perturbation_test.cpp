#include <doctest/doctest.h>

#include <cmath>

#include <libreduce/bsdf/radiance_perturbation.h>

using namespace bsdf;

TEST_CASE("radiance_perturbation: matrix factor at known patches") {
    // d = frac(290/0.22545 + 580/0.70281) = frac(2111.57486...) for Klems full.
    const double d = 290 / 0.22545 + 580 / 0.70281;
    CHECK(radiance_matrix_factor(145, 145, 0, 0) == doctest::Approx(1 + 6e-4 * (d - std::floor(d) - 0.5)).epsilon(1e-15));
    CHECK(radiance_matrix_factor(145, 145, 0, 0) == doctest::Approx(1.0000449167).epsilon(1e-10));
    // The roles of i and o differ.
    CHECK(radiance_matrix_factor(145, 145, 3, 40) != radiance_matrix_factor(145, 145, 40, 3));
    // radbsdf's published query of the stored 3.465e+01 at normal incidence.
    CHECK(std::fabs(radiance_perturb(34.65, radiance_matrix_factor(145, 145, 0, 0)) - 34.6515) < 5e-4);
}

TEST_CASE("radiance_perturbation: factors stay within their bounds over whole bases") {
    for (int n : {41, 73, 145}) {
        double lo = 2, hi = 0;
        for (int i = 0; i < n; ++i)
            for (int o = 0; o < n; ++o) {
                const double k = radiance_matrix_factor(n, n, i, o);
                lo = std::min(lo, k);
                hi = std::max(hi, k);
            }
        CAPTURE(n);
        CHECK(lo >= 1 - 3e-4);
        CHECK(hi < 1 + 3e-4);
        CHECK(hi - lo > 5e-4);  // it does vary: not a constant
    }
    for (int rank : {3, 4}) {
        double lo = 2, hi = 0;
        const int n = 32;
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b)
                for (int c = 0; c < n; ++c) {
                    const TreePoint p{a / double(n), b / double(n), c / double(n), (a + b + c) % n / double(n)};
                    const double k = radiance_tree_factor(rank, p);
                    lo = std::min(lo, k);
                    hi = std::max(hi, k);
                }
        CAPTURE(rank);
        CHECK(lo >= 1 - 0.5e-4 * rank);
        CHECK(hi < 1 + 0.5e-4 * rank);
        CHECK(hi - lo > 0.5e-4 * rank);
    }
}

TEST_CASE("radiance_perturbation: tree factor depends on the corner only through each axis") {
    // The origin corner: frac(2^(k+1)/0.01687) per axis.
    const TreePoint o{0, 0, 0, 0};
    double d = 0;
    for (int k = 0; k < 4; ++k) {
        const double x = double(2 << k) / 0.01687;
        d += x - std::floor(x) - 0.5;
    }
    CHECK(radiance_tree_factor(4, o) == doctest::Approx(1 + 1e-4 * d).epsilon(1e-15));
    // Rank 3 ignores the fourth coordinate.
    CHECK(radiance_tree_factor(3, {0.25, 0.5, 0.125, 0.0}) == radiance_tree_factor(3, {0.25, 0.5, 0.125, 0.75}));
    CHECK(radiance_tree_factor(3, {0.25, 0.5, 0.125, 0}) != radiance_tree_factor(3, {0.25, 0.5, 0.25, 0}));
}

TEST_CASE("radiance_perturbation: single-precision product") {
    CHECK(radiance_perturb(1.0, 1.0) == 1.0);
    CHECK(radiance_perturb(0.1, 1.0) == double(0.1f));
    // Rounded once to single precision after the product.
    const double k = 1.0 + 6e-4 * 0.3;
    CHECK(radiance_perturb(34.65, k) == double(float(double(34.65f) * k)));
    CHECK(radiance_perturb(34.65, k) != double(34.65f) * k);
}
