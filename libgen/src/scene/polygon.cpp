#include <libgen/scene/polygon.h>

#include <algorithm>
#include <cmath>

namespace bsdf {

namespace {

Vec3 newell(std::span<const Vec3> p) {
    Vec3 n;
    for (std::size_t i = 0, m = p.size(); i < m; ++i) {
        const Vec3 a = p[i], b = p[(i + 1) % m];
        n.x += (a.y - b.y) * (a.z + b.z);
        n.y += (a.z - b.z) * (a.x + b.x);
        n.z += (a.x - b.x) * (a.y + b.y);
    }
    return n;  // length = 2 * projected area
}

double cross2(Point2 a, Point2 b, Point2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

}  // namespace

PolygonInfo analyse_polygon(std::span<const Vec3> pts) {
    PolygonInfo info;
    if (pts.size() < 3) return info;
    const Vec3 n = newell(pts);
    const double len = length(n);
    Vec3 centre;
    for (Vec3 p : pts) {
        centre += p;
        info.extent = std::max(info.extent, length(p - pts[0]));
    }
    centre = centre / double(pts.size());
    if (!(len > 1e-12 * info.extent * info.extent) || !std::isfinite(len)) return info;
    info.normal = n / len;
    info.area = 0.5 * len;
    for (Vec3 p : pts) info.max_deviation = std::max(info.max_deviation, std::fabs(dot(p - centre, info.normal)));
    return info;
}

namespace {

// Ear clipping of the projected loop q (counter-clockwise), appending the
// triangles; eps is the area below which three points count as collinear.
void clip_ears(const std::vector<Point2>& q, double eps, std::vector<std::array<std::uint32_t, 3>>& tris) {
    const std::size_t m = q.size();
    std::vector<std::uint32_t> ring(m);
    for (std::size_t i = 0; i < m; ++i) ring[i] = std::uint32_t(i);
    // Inclusive: a reflex vertex touching the candidate's edge blocks it too.
    auto inside = [&](Point2 p, Point2 a, Point2 b, Point2 c) {
        return cross2(a, b, p) >= -eps && cross2(b, c, p) >= -eps && cross2(c, a, p) >= -eps;
    };
    while (ring.size() > 3) {
        const std::size_t r = ring.size();
        bool clipped = false;
        for (std::size_t i = 0; i < r && !clipped; ++i) {
            const std::uint32_t a = ring[(i + r - 1) % r], b = ring[i], c = ring[(i + 1) % r];
            const double c2 = cross2(q[a], q[b], q[c]);
            if (c2 <= eps) {
                // Collinear or coincident middle point (seams, repeated vertices):
                // drop it without a triangle; a reflex vertex stays.
                if (c2 >= -eps) {
                    ring.erase(ring.begin() + std::ptrdiff_t(i));
                    clipped = true;
                }
                continue;
            }
            bool ear = true;
            for (std::uint32_t v : ring) {
                if (v == a || v == b || v == c) continue;
                const Point2 p = q[v];
                if ((p.x == q[a].x && p.y == q[a].y) || (p.x == q[b].x && p.y == q[b].y) ||
                    (p.x == q[c].x && p.y == q[c].y))
                    continue;  // seam duplicate of a corner
                if (inside(p, q[a], q[b], q[c])) { ear = false; break; }
            }
            if (!ear) continue;
            tris.push_back({a, b, c});
            ring.erase(ring.begin() + std::ptrdiff_t(i));
            clipped = true;
        }
        if (!clipped) {
            // Self-intersecting or numerically awkward loop: fan the rest from its
            // most convex corner so the area is still covered.
            std::size_t best = 0;
            double best_c = -1e300;
            for (std::size_t i = 0; i < r; ++i) {
                const double c2 = cross2(q[ring[(i + r - 1) % r]], q[ring[i]], q[ring[(i + 1) % r]]);
                if (c2 > best_c) { best_c = c2; best = i; }
            }
            std::rotate(ring.begin(), ring.begin() + std::ptrdiff_t(best), ring.end());
            for (std::size_t i = 1; i + 1 < ring.size(); ++i)
                if (cross2(q[ring[0]], q[ring[i]], q[ring[i + 1]]) > eps) tris.push_back({ring[0], ring[i], ring[i + 1]});
            ring.clear();
            break;
        }
    }
    if (ring.size() == 3 && cross2(q[ring[0]], q[ring[1]], q[ring[2]]) > eps) tris.push_back({ring[0], ring[1], ring[2]});
}

}  // namespace

std::vector<std::array<std::uint32_t, 3>> triangulate_polygon(std::span<const Vec3> pts) {
    std::vector<std::array<std::uint32_t, 3>> tris;
    const std::size_t m = pts.size();
    if (m < 3) return tris;
    const Vec3 nn = newell(pts);
    const double len = length(nn);
    if (!(len > 0) || !std::isfinite(len)) return tris;
    const Vec3 n = nn / len;
    auto tri_area2 = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        return dot(cross(pts[b] - pts[a], pts[c] - pts[a]), n);
    };
    if (m == 3) {
        if (tri_area2(0, 1, 2) > 0) tris.push_back({0, 1, 2});
        return tris;
    }
    // Project onto the plane: (s, t) such that (s, t, n) is right-handed.
    const Frame f = Frame::from_normal(n);
    std::vector<Point2> q(m);
    for (std::size_t i = 0; i < m; ++i) q[i] = {dot(pts[i], f.s), dot(pts[i], f.t)};
    double scale = 0;
    for (std::size_t i = 1; i < m; ++i) scale = std::max(scale, std::fabs(q[i].x - q[0].x) + std::fabs(q[i].y - q[0].y));
    const double eps = 1e-12 * scale * scale;

    if (m == 4) {  // fast path for convex quads, the common case
        bool convex = true;
        for (std::size_t i = 0; i < 4 && convex; ++i)
            convex = cross2(q[i], q[(i + 1) % 4], q[(i + 2) % 4]) > eps;
        if (convex) {
            tris.push_back({0, 1, 2});
            tris.push_back({0, 2, 3});
            return tris;
        }
    }

    clip_ears(q, eps, tris);
    return tris;
}

}  // namespace bsdf
