#include <doctest/doctest.h>

#include <libgen/colour.h>

#include <cmath>

using namespace bsdf;

TEST_CASE("colour: chromaticity <-> RGB at a luminance (mgf-subset.md §7)") {
    const Rgb grey = rgb_from_xy({1.0 / 3, 1.0 / 3}, 0.5);
    CHECK(grey.r == doctest::Approx(0.5).epsilon(1e-4));
    CHECK(grey.g == doctest::Approx(0.5).epsilon(1e-4));
    CHECK(grey.b == doctest::Approx(0.5).epsilon(1e-4));
    for (Chromaticity c : {Chromaticity{0.45, 0.3}, Chromaticity{0.3, 0.5}, Chromaticity{0.35, 0.35}}) {
        const Rgb v = rgb_from_xy(c, 0.7);
        CHECK(luminance(v) == doctest::Approx(0.7).epsilon(1e-4));
        const Chromaticity back = xy_from_rgb(v);
        CHECK(back.x == doctest::Approx(c.x).epsilon(1e-4));
        CHECK(back.y == doctest::Approx(c.y).epsilon(1e-4));
    }
    // Out of gamut (spectral green): clipped to non-negative channels.
    const Rgb g = rgb_from_xy({0.1, 0.8}, 1);
    CHECK(g.r >= 0);
    CHECK(g.b >= 0);
    CHECK(rgb_from_xy({0.3, 0.3}, -1) == Rgb{});
    // Radiance's primaries are their own chromaticities.
    const Chromaticity red = xy_from_rgb({1, 0, 0});
    CHECK(red.x == doctest::Approx(0.640).epsilon(1e-3));
    CHECK(red.y == doctest::Approx(0.330).epsilon(1e-3));
}

TEST_CASE("colour: spectra (cspec) to chromaticity") {
    // Each value twice: against CIE 1931 within 4 times the Wyman-Sloan-Shirley fit's
    // deviation from it, and against the fit's own result (6 digits, to 2e-6).
    const Chromaticity e = xy_from_spectrum(380, 780, {1, 1, 1});
    CHECK(std::fabs(e.x - 1.0 / 3) < 9e-4);  // fit: -2.3e-4
    CHECK(std::fabs(e.y - 1.0 / 3) < 1e-3);  // fit: +2.6e-4
    CHECK(std::fabs(e.x - 0.333106) < 2e-6);
    CHECK(std::fabs(e.y - 0.333589) < 2e-6);
    // A narrow band around 600 nm is orange-red (CIE 1931 locus at 600 nm: 0.627, 0.373).
    const Chromaticity o = xy_from_spectrum(595, 605, {1, 1});
    CHECK(std::fabs(o.x - 0.627) < 0.013);  // fit: -3.3e-3
    CHECK(std::fabs(o.y - 0.373) < 0.013);  // fit: +3.3e-3
    CHECK(std::fabs(o.x - 0.623717) < 2e-6);
    CHECK(std::fabs(o.y - 0.376255) < 2e-6);
    CHECK_THROWS(xy_from_spectrum(380, 780, {1}));
    CHECK_THROWS(xy_from_spectrum(800, 900, {1, 1}));
}
