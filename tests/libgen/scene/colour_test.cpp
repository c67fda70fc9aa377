#include <doctest/doctest.h>

#include <libgen/scene/colour.h>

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

TEST_CASE("colour: spectra (cspec) to chromaticity on the MGF parser's 41 samples") {
    // Equal energy is the MGF white exactly: each tristimulus sum is normalised by
    // its matching function's own sum.
    const Chromaticity e = xy_from_spectrum(380, 780, {1, 1, 1});
    CHECK(e.x == doctest::Approx(1.0 / 3).epsilon(1e-12));
    CHECK(e.y == doctest::Approx(1.0 / 3).epsilon(1e-12));
    // A line at 600 nm: CIE 1931 x-bar, y-bar, z-bar there are 1.0622, 0.631, 0.0008,
    // each over its sum at the 41 wavelengths (10.6837, 10.6859, 10.6770).
    const Chromaticity o = xy_from_spectrum(595, 605, {1, 1});
    const double X = 1.0622 / 10.68366, Y = 0.631 / 10.685894, Z = 0.0008 / 10.67699;
    CHECK(o.x == doctest::Approx(X / (X + Y + Z)).epsilon(1e-5));
    CHECK(o.y == doctest::Approx(Y / (X + Y + Z)).epsilon(1e-5));
    // Samples outside 380-780 nm are dropped; a 10 nm spectrum lands on the grid as is.
    const SpectralSamples w = mgf_spectrum(360, 800, std::vector<double>(45, 0.5));
    for (double v : w) CHECK(v == 0.5);
    // Finer than 10 nm: box-filtered to 10 nm first.
    std::vector<double> fine(81);
    for (int i = 0; i < 81; ++i) fine[i] = i;  // 380, 385, .. 780 nm
    const SpectralSamples f = mgf_spectrum(380, 780, fine);
    CHECK(f[0] == 0);       // 380 alone
    CHECK(f[1] == 1.5);     // 385 and 390
    CHECK(f[10] == 19.5);   // 475 and 480
    CHECK(f[40] == 0);      // past the last full box
    CHECK_THROWS_WITH(xy_from_spectrum(380, 780, {1}), "cspec needs at least 2 values");
    CHECK_THROWS_WITH(xy_from_spectrum(800, 900, {1, 1}), "cspec range has no part in 380-780 nm");
    CHECK_THROWS_WITH(blackbody_spectrum(999), "colour temperature below 1000 K");
    // Planck at 6500 K is close to daylight white (CIE D65: 0.3127, 0.3290).
    const Chromaticity d = xy_from_spectrum(blackbody_spectrum(6500));
    CHECK(std::fabs(d.x - 0.3135) < 0.002);
    CHECK(std::fabs(d.y - 0.3237) < 0.002);
}
