#include <libgen/colour.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bsdf {

namespace {

// Radiance standard primaries, spec_rgb.c (mgf-subset.md §7).
constexpr double kXyzToRgb[3][3] = {{2.565313, -1.166850, -0.398463},
                                    {-1.022108, 1.978287, 0.043822},
                                    {0.074724, -0.251940, 1.177215}};

// Piecewise Gaussian of Wyman, Sloan and Shirley, "Simple Analytic Approximations to
// the CIE XYZ Color Matching Functions", JCGT 2(2), 2013 (multi-lobe fit).
double lobe(double l, double mu, double s1, double s2) {
    const double t = (l - mu) / (l < mu ? s1 : s2);
    return std::exp(-0.5 * t * t);
}
double cie_x(double l) {
    return 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) -
           0.065 * lobe(l, 501.1, 20.4, 26.2);
}
double cie_y(double l) { return 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1); }
double cie_z(double l) { return 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8); }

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

Chromaticity xy_from_spectrum(double lmin, double lmax, const std::vector<double>& values) {
    if (values.size() < 2) throw std::invalid_argument("cspec needs at least 2 values");
    if (!(lmin < lmax)) throw std::invalid_argument("cspec needs lmin < lmax");
    const double step = (lmax - lmin) / double(values.size() - 1);
    double X = 0, Y = 0, Z = 0;
    for (double l = 380.0; l <= 780.0; l += 1.0) {
        if (l < lmin || l > lmax) continue;
        const double pos = (l - lmin) / step;
        const std::size_t i = std::min<std::size_t>(std::size_t(pos), values.size() - 2);
        const double f = pos - double(i);
        const double v = values[i] * (1 - f) + values[i + 1] * f;
        X += v * cie_x(l);
        Y += v * cie_y(l);
        Z += v * cie_z(l);
    }
    const double s = X + Y + Z;
    if (!(s > 0) || !(Y > 0)) throw std::invalid_argument("cspec spectrum has no visible power");
    return {X / s, Y / s};
}

}  // namespace bsdf
