// Shirley-Chiu square <-> disk, following Radiance's disk2square.c conventions
// as written down in spec/tensor-tree.md §2 (regions, the 0.9999999999999 radius
// scale, the b == 0 case of the bottom region).
#include <libreduce/basis/shirley_chiu.h>

#include <cmath>

namespace bsdf {

Point2 square_to_disk(Point2 s) {
    const double a = 2.0 * s.x - 1.0;
    const double b = 2.0 * s.y - 1.0;
    double r, phi;
    if (a > -b) {
        if (a > b) {
            r = a;
            phi = (kPi / 4) * (b / a);
        } else {
            r = b;
            phi = (kPi / 4) * (2.0 - a / b);
        }
    } else {
        if (a < b) {
            r = -a;
            phi = (kPi / 4) * (4.0 + b / a);
        } else {
            r = -b;
            phi = (b != 0.0) ? (kPi / 4) * (6.0 - a / b) : 0.0;
        }
    }
    r *= kShirleyChiuRadiusScale;
    return {r * std::cos(phi), r * std::sin(phi)};
}

Point2 disk_to_square(Point2 d) {
    const double r = std::sqrt(d.x * d.x + d.y * d.y);
    double phi = std::atan2(d.y, d.x);
    double a, b;
    if (phi < -kPi / 4) phi += 2 * kPi;
    if (phi < kPi / 4) {
        a = r;
        b = phi * a / (kPi / 4);
    } else if (phi < 3 * kPi / 4) {
        b = r;
        a = -(phi - kPi / 2) * b / (kPi / 4);
    } else if (phi < 5 * kPi / 4) {
        a = -r;
        b = (phi - kPi) * a / (kPi / 4);
    } else {
        b = -r;
        a = -(phi - 3 * kPi / 2) * b / (kPi / 4);
    }
    return {a * (0.5 / kShirleyChiuRadiusScale) + 0.5, b * (0.5 / kShirleyChiuRadiusScale) + 0.5};
}

}  // namespace bsdf
