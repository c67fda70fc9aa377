// The colour map of the hemisphere pictures and the scale that puts BSDF values
// on it.
//
// The map is viridis (Smith and van der Walt, matplotlib 2.0, 2015; CC0), a
// perceptually uniform map whose lightness rises monotonically from dark violet
// to yellow, here as the piecewise-linear sRGB curve through ten colours taken at
// even steps along it. A position t in [0, 1] is a colour; the inverse takes a
// colour back to the position of the nearest point of the curve, so a decoded
// picture's pixels can be ordered by value.
#pragma once

namespace bsdfplot {

// sRGB components in [0, 1].
struct Rgb {
    double r = 0, g = 0, b = 0;
};

// The colour at position t (clamped to [0, 1]); 0 is the lowest value.
Rgb colormap(double t);
// The position whose colour is nearest to c (Euclidean in sRGB).
double colormap_position(Rgb c);
// CIE L* of an sRGB colour (D65): the map's lightness is increasing in t.
double lightness(Rgb c);

// BSDF value (1/sr) <-> position on the map. Logarithmic or linear between the
// bar's end values lo and hi (lo > 0 when logarithmic); values below lo (zeros
// on a log scale) get the bottom colour, values above hi the top. When lo == hi
// (a constant slice, or one positive value and zeros) values >= lo take the top
// colour, unless they are all 0.
struct ColourScale {
    double lo = 0, hi = 1;
    bool log = true;
    double position(double f) const;
    // Value at position t: the inverse of position() on [lo, hi].
    double value(double t) const;
};

// The scale of a slice with minimum `min`, smallest positive value
// `min_positive` (0 if none) and maximum `max`: on a log scale a minimum of 0
// is replaced by the smallest positive value (bottom_is_positive_min() says so);
// if nothing is positive the scale is linear.
ColourScale make_scale(double min, double min_positive, double max, bool log);
// Whether make_scale() replaced a zero minimum by the smallest positive value.
bool bottom_is_positive_min(double min, double min_positive, bool log);

}  // namespace bsdfplot
