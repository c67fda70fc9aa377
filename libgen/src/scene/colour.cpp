#include <libgen/scene/colour.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bsdf {

namespace {

// Radiance standard primaries, spec_rgb.c (mgf-subset.md §7).
constexpr double kXyzToRgb[3][3] = {{2.565313, -1.166850, -0.398463},
                                    {-1.022108, 1.978287, 0.043822},
                                    {0.074724, -0.251940, 1.177215}};

// CIE 1931 2-degree colour-matching functions at 380, 390, .. 780 nm (CIE 15,
// the 10 nm table): the samples MGF colours are reduced to (mgf-subset.md §3).
constexpr double kCieX[kSpectralSamples] = {
    0.001368, 0.004243, 0.014310, 0.043510, 0.134380, 0.283900, 0.348280, 0.336200, 0.290800, 0.195360, 0.095640,
    0.032010, 0.004900, 0.009300, 0.063270, 0.165500, 0.290400, 0.433450, 0.594500, 0.762100, 0.916300, 1.026300,
    1.062200, 1.002600, 0.854450, 0.642400, 0.447900, 0.283500, 0.164900, 0.087400, 0.046770, 0.022700, 0.011359,
    0.005790, 0.002899, 0.001440, 0.000690, 0.000332, 0.000166, 0.000083, 0.000042};
constexpr double kCieY[kSpectralSamples] = {
    0.000039, 0.000120, 0.000396, 0.001210, 0.004000, 0.011600, 0.023000, 0.038000, 0.060000, 0.090980, 0.139020,
    0.208020, 0.323000, 0.503000, 0.710000, 0.862000, 0.954000, 0.994950, 0.995000, 0.952000, 0.870000, 0.757000,
    0.631000, 0.503000, 0.381000, 0.265000, 0.175000, 0.107000, 0.061000, 0.032000, 0.017000, 0.008210, 0.004102,
    0.002091, 0.001047, 0.000520, 0.000249, 0.000120, 0.000060, 0.000030, 0.000015};
constexpr double kCieZ[kSpectralSamples] = {
    0.006450, 0.020050, 0.067850, 0.207400, 0.645600, 1.385600, 1.747060, 1.772110, 1.669200, 1.287640, 0.812950,
    0.465180, 0.272000, 0.158200, 0.078250, 0.042160, 0.020300, 0.008750, 0.003900, 0.002100, 0.001650, 0.001100,
    0.000800, 0.000340, 0.000190, 0.000050, 0.000020, 0,        0,        0,        0,        0,        0,
    0,        0,        0,        0,        0,        0,        0,        0};

constexpr double kMinWl = 380, kMaxWl = 780, kWlStep = 10;

constexpr double sum(const double* v) {
    double s = 0;
    for (int i = 0; i < kSpectralSamples; ++i) s += v[i];
    return s;
}
// Each matching function's sum, by which its tristimulus value is normalised.
constexpr double kSumX = sum(kCieX), kSumY = sum(kCieY), kSumZ = sum(kCieZ);

}  // namespace

Rgb rgb_from_xy(Chromaticity c, double Y) {
    if (Y <= 0 || c.y <= 0) return {};
    const double X = c.x / c.y * Y;
    const double Z = Y * (1.0 / c.y - 1.0) - X;
    double v[3];
    for (int i = 0; i < 3; ++i) v[i] = kXyzToRgb[i][0] * X + kXyzToRgb[i][1] * Y + kXyzToRgb[i][2] * Z;
    const double lo = std::min({v[0], v[1], v[2]});
    if (lo < 0) {  // desaturate toward (Y,Y,Y) until the smallest channel is 0
        const double f = Y / (Y - lo);
        for (double& x : v) x = Y + f * (x - Y);
    }
    return {std::max(v[0], 0.0), std::max(v[1], 0.0), std::max(v[2], 0.0)};
}

Chromaticity xy_from_rgb(Rgb c) {
    const double X = cie_X(c), Y = luminance(c), s = X + Y + cie_Z(c);
    if (!(s > 1e-30)) return {};
    return {X / s, Y / s};
}

// The resampling of the MGF parser (mgf-subset.md §3): samples outside 380-780
// nm are dropped; a spectrum finer than 10 nm is first box-filtered to 10 nm
// steps, counted from 380 nm whatever its first wavelength (the parser's
// placement, kept for identical colours); the 41 samples are then read off
// linearly, zero outside the given range.
SpectralSamples mgf_spectrum(double lmin, double lmax, const std::vector<double>& values) {
    if (values.size() < 2) throw std::invalid_argument("cspec needs at least 2 values");
    if (!(lmin < lmax)) throw std::invalid_argument("cspec needs lmin < lmax");
    if (lmin >= kMaxWl || lmax <= kMinWl) throw std::invalid_argument("cspec range has no part in 380-780 nm");
    double step = (lmax - lmin) / double(values.size() - 1);
    std::size_t first = 0, n = values.size();
    while (lmin < kMinWl) { lmin += step; --n; ++first; }
    while (lmax > kMaxWl) { lmax -= step; --n; }
    if (n <= 1 || lmin >= lmax) throw std::invalid_argument("cspec has fewer than 2 samples in 380-780 nm");
    std::size_t imax = n;
    double boxpos = 0, boxstep = 1;
    if (step < kWlStep) {
        imax = std::size_t((lmax - lmin) / kWlStep + 1e-7);
        boxpos = (lmin - kMinWl) / kWlStep;
        boxstep = step / kWlStep;
        step = kWlStep;
    }
    std::vector<double> va(imax + 1, 0.0);
    double peak = 0;
    for (std::size_t i = 0, pos = 0; i < imax; ++i) {
        int count = 0;
        while (boxpos < double(i) + 0.5 && pos < n) {
            va[i] += values[first + pos++];
            ++count;
            boxpos += boxstep;
        }
        if (count > 1) va[i] /= count;
        peak = std::max(peak, std::fabs(va[i]));
    }
    if (peak <= 1e-7) throw std::invalid_argument("cspec spectrum has no visible power");
    SpectralSamples out{};
    double wl0 = lmin;
    std::size_t pos = 0;
    auto at = [&](std::size_t k) { return k < imax ? va[k] : 0.0; };
    for (int i = 0; i < kSpectralSamples; ++i) {
        const double wl = kMinWl + kWlStep * i;
        if (wl < lmin || wl > lmax) continue;
        while (wl0 + step < wl + 1e-7) { wl0 += step; ++pos; }
        out[i] = std::fabs(wl - wl0) <= 1e-7 ? at(pos) : (at(pos) * (wl0 + step - wl) + at(pos + 1) * (wl - wl0)) / step;
    }
    return out;
}

SpectralSamples blackbody_spectrum(double kelvin) {
    if (!(kelvin >= 1000)) throw std::invalid_argument("colour temperature below 1000 K");
    SpectralSamples out{};
    for (int i = 0; i < kSpectralSamples; ++i) {
        const double l = (kMinWl + kWlStep * i) * 1e-9;
        out[i] = 1.0 / (std::pow(l, 5) * (std::exp(1.4388e-2 / (l * kelvin)) - 1));  // Planck, up to a constant
    }
    return out;
}

// Each tristimulus sum is normalised by its matching function's own sum, so an
// equal-energy spectrum is x = y = 1/3 (mgf-subset.md §2: the MGF default white).
Chromaticity xy_from_spectrum(const SpectralSamples& v) {
    double X = 0, Y = 0, Z = 0;
    for (int i = 0; i < kSpectralSamples; ++i) {
        X += v[i] * kCieX[i];
        Y += v[i] * kCieY[i];
        Z += v[i] * kCieZ[i];
    }
    X /= kSumX;
    Y /= kSumY;
    Z /= kSumZ;
    const double s = X + Y + Z;
    if (!(s > 1e-12) || !(Y > 0)) throw std::invalid_argument("cspec spectrum has no visible power");
    return {X / s, Y / s};
}

Chromaticity xy_from_spectrum(double lmin, double lmax, const std::vector<double>& values) {
    return xy_from_spectrum(mgf_spectrum(lmin, lmax, values));
}

}  // namespace bsdf
