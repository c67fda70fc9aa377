#include <libreduce/basis/klems_patch_table.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace bsdf {

namespace {

constexpr double kDeg = kPi / 180.0;

// The nearest and farthest distances from the origin of [x0, x1] x [y0, y1].
void radius_range(double x0, double x1, double y0, double y1, double& rmin, double& rmax) {
    const double nx = x0 > 0 ? x0 : x1 < 0 ? -x1 : 0.0, ny = y0 > 0 ? y0 : y1 < 0 ? -y1 : 0.0;
    const double fx = std::max(std::fabs(x0), std::fabs(x1)), fy = std::max(std::fabs(y0), std::fabs(y1));
    rmin = std::sqrt(nx * nx + ny * ny);
    rmax = std::sqrt(fx * fx + fy * fy);
}

}  // namespace

KlemsPatchTable::KlemsPatchTable(const KlemsBasis& basis)
    : basis_(basis), cells_(std::size_t(kCells) * kCells, kNone) {
    constexpr double kRingMargin = 1e-9, kLineMargin = 2e-9;
    const double step = 2.0 / kCells;
    const int nb = basis.band_count();
    if (basis.size() >= kNone) {  // a byte per square: larger bases go to patch_of
        cells_.clear();
        return;
    }
    for (int iy = 0; iy < kCells; ++iy)
        for (int ix = 0; ix < kCells; ++ix) {
            const double x0 = -1 + ix * step, x1 = x0 + step, y0 = -1 + iy * step, y1 = y0 + step;
            double rmin, rmax;
            radius_range(x0, x1, y0, y1, rmin, rmax);
            if (rmin >= 1) continue;
            // The band whose ring holds the square (the last reaches beyond r = 1).
            int b = -1;
            for (int i = 0; i < nb && b < 0; ++i) {
                const KlemsBand& band = basis.band(i);
                const double lo = band.theta_lo > 0 ? std::sin(band.theta_lo * kDeg) : -1.0;
                const double hi = band.theta_hi < 90 ? std::sin(band.theta_hi * kDeg) : 2.0;
                if (rmin > lo + kRingMargin && rmax < hi - kRingMargin) b = i;
            }
            if (b < 0) continue;
            const KlemsBand& band = basis.band(b);
            if (band.nphi == 1) {
                cells_[std::size_t(iy) * kCells + ix] = std::uint8_t(band.first);
                continue;
            }
            // On one side of every boundary line, clear of it by the margin: the
            // distance to a line through the origin is least at a corner.
            const Point2 corner[4] = {{x0, y0}, {x1, y0}, {x0, y1}, {x1, y1}};
            const double scale = rmax;
            bool clear = true;
            for (int k = 0; k < band.nphi && clear; ++k) {
                const Point2 e = basis.boundary(band.first + k);
                int sign = 0;
                for (const Point2& c : corner) {
                    const double cr = e.x * c.y - e.y * c.x;
                    if (std::fabs(cr) < kLineMargin * scale) { clear = false; break; }
                    const int s = cr > 0 ? 1 : -1;
                    if (sign != 0 && s != sign) { clear = false; break; }
                    sign = s;
                }
            }
            if (!clear) continue;
            // The patch of the square's centre, lifted onto the sphere inside the band.
            const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
            const double theta = 0.5 * (band.theta_lo + band.theta_hi) * kDeg;
            const double r = std::hypot(cx, cy);
            const Vec3 v{cx / r * std::sin(theta), cy / r * std::sin(theta), std::cos(theta)};
            const int p = basis.patch_of_exact(v);
            if (p >= band.first && p < band.first + band.nphi) cells_[std::size_t(iy) * kCells + ix] = std::uint8_t(p);
        }
}

double KlemsPatchTable::resolved_share() const {
    if (cells_.empty()) return 0.0;
    long inside = 0, resolved = 0;
    const double step = 2.0 / kCells;
    for (int iy = 0; iy < kCells; ++iy)
        for (int ix = 0; ix < kCells; ++ix) {
            const double x = -1 + (ix + 0.5) * step, y = -1 + (iy + 0.5) * step;
            if (x * x + y * y >= 1) continue;
            ++inside;
            resolved += cells_[std::size_t(iy) * kCells + ix] != kNone;
        }
    return inside ? double(resolved) / double(inside) : 0.0;
}

}  // namespace bsdf
