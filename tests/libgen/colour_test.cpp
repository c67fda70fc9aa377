#include <doctest/doctest.h>

#include <libgen/colour.h>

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
    const Chromaticity e = xy_from_spectrum(380, 780, {1, 1, 1});
    CHECK(e.x == doctest::Approx(1.0 / 3).epsilon(0.01));
    CHECK(e.y == doctest::Approx(1.0 / 3).epsilon(0.01));
    // A narrow band near 600 nm is orange-red: x about 0.63 (CIE 1931 locus 0.627, 0.373).
    const Chromaticity o = xy_from_spectrum(595, 605, {1, 1});
    CHECK(o.x == doctest::Approx(0.627).epsilon(0.02));
    CHECK(o.y == doctest::Approx(0.373).epsilon(0.03));
    CHECK_THROWS(xy_from_spectrum(380, 780, {1}));
    CHECK_THROWS(xy_from_spectrum(800, 900, {1, 1}));
}
