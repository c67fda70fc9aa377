#include "projection.h"

#include <algorithm>
#include <cmath>

namespace bsdfplot {

using bsdf::Point2;
using bsdf::Vec3;

Point2 direction_to_disk(Vec3 d) {
    // r / sin(theta) = sqrt(1 - |z|) / sqrt(1 - z^2) = 1 / sqrt(1 + |z|): no
    // division by a vanishing sin(theta) near the pole.
    const double s = 1.0 / std::sqrt(1.0 + std::fabs(d.z));
    return {d.x * s, d.y * s};
}

Vec3 disk_to_direction(Point2 p, int side) {
    double r2 = p.x * p.x + p.y * p.y;
    double scale = 1.0;
    if (r2 > 1.0) {
        scale = 1.0 / std::sqrt(r2);
        r2 = 1.0;
    }
    // |z| = 1 - r^2 and sin(theta) = r sqrt(2 - r^2).
    const double h = scale * std::sqrt(2.0 - r2);
    return {p.x * h, p.y * h, (side > 0 ? 1.0 : -1.0) * (1.0 - r2)};
}

double theta_to_radius(double theta) { return std::sqrt(2.0) * std::sin(0.5 * theta); }

double radius_to_theta(double r) { return 2.0 * std::asin(std::clamp(r / std::sqrt(2.0), 0.0, 1.0)); }

PagePoint disk_to_page(Point2 p, const DiskLayout& l) { return {l.cx + l.radius * p.x, l.cy - l.radius * p.y}; }

Point2 page_to_disk(PagePoint q, const DiskLayout& l) { return {(q.x - l.cx) / l.radius, (l.cy - q.y) / l.radius}; }

}  // namespace bsdfplot
