#include "colormap.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace bsdfplot {

namespace {

// viridis at t = k/9, k = 0..9, as 8-bit sRGB.
constexpr std::array<std::array<int, 3>, 10> kAnchors{{
    {68, 1, 84},
    {72, 40, 120},
    {62, 74, 137},
    {49, 104, 142},
    {38, 130, 142},
    {31, 158, 137},
    {53, 183, 121},
    {109, 205, 89},
    {180, 222, 44},
    {253, 231, 37},
}};

Rgb anchor(std::size_t k) { return {kAnchors[k][0] / 255.0, kAnchors[k][1] / 255.0, kAnchors[k][2] / 255.0}; }

}  // namespace

Rgb colormap(double t) {
    if (!(t > 0)) t = 0;  // NaN too
    if (t > 1) t = 1;
    const double x = t * double(kAnchors.size() - 1);
    const std::size_t k = std::min(std::size_t(x), kAnchors.size() - 2);
    const double w = x - double(k);
    const Rgb a = anchor(k), b = anchor(k + 1);
    return {a.r + w * (b.r - a.r), a.g + w * (b.g - a.g), a.b + w * (b.b - a.b)};
}

double colormap_position(Rgb c) {
    double best_d2 = INFINITY, best_t = 0;
    for (std::size_t k = 0; k + 1 < kAnchors.size(); ++k) {
        const Rgb a = anchor(k), b = anchor(k + 1);
        const double dr = b.r - a.r, dg = b.g - a.g, db = b.b - a.b;
        const double len2 = dr * dr + dg * dg + db * db;
        double w = ((c.r - a.r) * dr + (c.g - a.g) * dg + (c.b - a.b) * db) / len2;
        w = std::clamp(w, 0.0, 1.0);
        const double er = a.r + w * dr - c.r, eg = a.g + w * dg - c.g, eb = a.b + w * db - c.b;
        const double d2 = er * er + eg * eg + eb * eb;
        if (d2 < best_d2) {
            best_d2 = d2;
            best_t = (double(k) + w) / double(kAnchors.size() - 1);
        }
    }
    return best_t;
}

double lightness(Rgb c) {
    // sRGB decoding (IEC 61966-2-1), luminance Y with the sRGB primaries, then CIE L*.
    auto linear = [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); };
    const double Y = 0.2126 * linear(c.r) + 0.7152 * linear(c.g) + 0.0722 * linear(c.b);
    const double f = Y > 216.0 / 24389.0 ? std::cbrt(Y) : (24389.0 / 27.0 * Y + 16.0) / 116.0;
    return 116.0 * f - 16.0;
}

double ColourScale::position(double f) const {
    if (!(hi > lo)) return f >= lo && hi > 0 ? 1.0 : 0.0;
    if (!(f > lo)) return 0.0;  // NaN too
    if (f >= hi) return 1.0;
    if (log) return std::log(f / lo) / std::log(hi / lo);
    return (f - lo) / (hi - lo);
}

double ColourScale::value(double t) const {
    if (!(hi > lo)) return lo;
    t = std::clamp(t, 0.0, 1.0);
    if (log) return lo * std::pow(hi / lo, t);
    return lo + t * (hi - lo);
}

bool bottom_is_positive_min(double min, double min_positive, bool log) {
    return log && !(min > 0) && min_positive > 0;
}

ColourScale make_scale(double min, double min_positive, double max, bool log) {
    ColourScale s;
    s.log = log && max > 0 && (min > 0 || min_positive > 0);
    s.lo = s.log && !(min > 0) ? min_positive : min;
    s.hi = max;
    // Rounding noise on a constant slice would otherwise spread over the whole map.
    if (s.hi - s.lo <= 1e-9 * std::fabs(s.hi)) s.hi = s.lo;
    return s;
}

}  // namespace bsdfplot
