// Colour as the scene readers and materials need it: Radiance RGB (standard
// primaries (0.640,0.330), (0.290,0.600), (0.150,0.060), equal-energy white) and its
// luminance Y. MGF colours (cxy, cspec, cct, cmix) are reduced to RGB at a given Y
// with the matrices and gamut clipping of spec/mgf-subset.md §7, giving the RGB
// that mgf2rad writes.
#pragma once

#include <array>
#include <vector>

namespace bsdf {

struct Rgb {
    double r = 0, g = 0, b = 0;
    constexpr Rgb() = default;
    constexpr Rgb(double r_, double g_, double b_) : r(r_), g(g_), b(b_) {}
    static constexpr Rgb grey(double v) { return {v, v, v}; }
    friend constexpr bool operator==(Rgb, Rgb) = default;
};

constexpr Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
constexpr Rgb operator*(Rgb a, Rgb b) { return {a.r * b.r, a.g * b.g, a.b * b.b}; }
constexpr Rgb operator*(Rgb a, double s) { return {a.r * s, a.g * s, a.b * s}; }
constexpr Rgb operator*(double s, Rgb a) { return a * s; }

// Radiance RGB -> CIE XYZ for its standard primaries and equal-energy white
// (genbsdf.md §9 gives these rows to 4 digits). luminance is the photopic Y.
constexpr double cie_X(Rgb c) { return 0.514145 * c.r + 0.323884 * c.g + 0.161971 * c.b; }
constexpr double luminance(Rgb c) { return 0.265106 * c.r + 0.670106 * c.g + 0.064788 * c.b; }
constexpr double cie_Z(Rgb c) { return 0.024101 * c.r + 0.122853 * c.g + 0.853047 * c.b; }

// CIE 1931 chromaticity; the MGF default is equal-energy white (1/3, 1/3).
struct Chromaticity {
    double x = 1.0 / 3.0, y = 1.0 / 3.0;
    friend constexpr bool operator==(Chromaticity, Chromaticity) = default;
};

// RGB of chromaticity c at luminance Y (mgf-subset.md §7, with cie_rgb's clipping:
// Y < 0 gives black, negative channels are desaturated toward (Y,Y,Y)).
Rgb rgb_from_xy(Chromaticity c, double Y);

// Chromaticity of an RGB colour (grey for black).
Chromaticity xy_from_rgb(Rgb c);

// MGF spectra are held as 41 samples, 380 to 780 nm in 10 nm steps (the MGF
// parser's representation).
inline constexpr int kSpectralSamples = 41;
using SpectralSamples = std::array<double, kSpectralSamples>;

// A cspec spectrum (values sampled evenly from lmin to lmax nm) on the 41 samples,
// resampled as the MGF parser does. Throws std::invalid_argument for fewer than 2
// samples, lmin >= lmax, no samples within 380-780 nm, or no visible power.
SpectralSamples mgf_spectrum(double lmin, double lmax, const std::vector<double>& values);

// Planck's spectrum at `kelvin` (MGF cct, up to a constant). Throws
// std::invalid_argument below 1000 K, as the MGF parser refuses them.
SpectralSamples blackbody_spectrum(double kelvin);

// Chromaticity of a spectrum against the CIE 1931 2-degree observer, tabulated at
// the same 41 wavelengths, each tristimulus sum normalised by its function's sum
// (as the MGF parser does, so that equal energy is 1/3, 1/3). Throws
// std::invalid_argument for a spectrum with no visible power.
Chromaticity xy_from_spectrum(const SpectralSamples& v);
Chromaticity xy_from_spectrum(double lmin, double lmax, const std::vector<double>& values);

}  // namespace bsdf
