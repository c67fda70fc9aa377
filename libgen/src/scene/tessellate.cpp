#include <libgen/scene/tessellate.h>

#include <libgen/scene/polygon.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace bsdf {

namespace {

// Removes consecutive repeated points (the poles of a sphere, a cone's apex).
Loop clean(Loop l) {
    Loop out;
    for (std::size_t i = 0; i < l.size(); ++i)
        if (out.empty() || !(l[i] == out.back())) out.push_back(l[i]);
    while (out.size() > 1 && out.front() == out.back()) out.pop_back();
    return out;
}

void add(std::vector<Loop>& loops, Loop l, bool inward) {
    l = clean(std::move(l));
    if (l.size() < 3) return;
    if (inward) std::reverse(l.begin(), l.end());
    loops.push_back(std::move(l));
}

// Refines the segment count until the area is within tolerance of `exact`. Counts
// stay multiples of 4 so that axis-aligned primitives keep their exact bounding box
// (the frames put a vertex on each tangent axis).
std::vector<Loop> refine(const std::function<std::vector<Loop>(int)>& make, double exact, double tol) {
    for (int n = 8;; n += 4 * std::max(1, n / 16)) {
        auto loops = make(n);
        if (std::fabs(loops_area(loops) - exact) <= tol * exact || n > 100000) return loops;
    }
}

void check_tolerance(double tol) {
    if (!(tol > 0 && tol < 1)) throw std::invalid_argument("area tolerance must be in (0, 1)");
}

// The unit vector at angle a around the frame's normal, in its s-t plane.
Vec3 on_circle(const Frame& f, double a) { return f.s * std::cos(a) + f.t * std::sin(a); }

// n quadrilaterals between the circle of radius r0 about p0 and the one of
// radius r1 about p1, both in the plane of frame f: a cone's side, or a ring
// when p0 = p1.
std::vector<Loop> band(const Frame& f, Vec3 p0, double r0, Vec3 p1, double r1, int n, bool inward) {
    std::vector<Loop> loops;
    for (int k = 0; k < n; ++k) {
        const double a = 2 * kPi * k / n, b = 2 * kPi * (k + 1) / n;
        const Vec3 ua = on_circle(f, a), ub = on_circle(f, b);
        add(loops, {p0 + ua * r0, p0 + ub * r0, p1 + ub * r1, p1 + ua * r1}, inward);
    }
    return loops;
}

}  // namespace

double cone_area(double length, double r0, double r1) {
    return kPi * (r0 + r1) * std::sqrt(length * length + (r1 - r0) * (r1 - r0));
}
double sphere_area(double r) { return 4 * kPi * r * r; }
double ring_area(double rmin, double rmax) { return kPi * (rmax * rmax - rmin * rmin); }
double torus_area(double rmin, double rmax) {
    const double R = 0.5 * (rmax + rmin), rho = 0.5 * (rmax - rmin);
    return 4 * kPi * kPi * R * rho;
}

double loops_area(const std::vector<Loop>& loops) {
    double a = 0;
    for (const Loop& l : loops) a += analyse_polygon(l).area;
    return a;
}

std::vector<Loop> tessellate_cone(Vec3 p0, Vec3 p1, double r0, double r1, bool inward, double tol) {
    check_tolerance(tol);
    const Vec3 axis = p1 - p0;
    const double len = length(axis);
    const Frame f = Frame::from_normal(axis / len);
    auto make = [&](int n) { return band(f, p0, r0, p1, r1, n, inward); };
    return refine(make, cone_area(len, r0, r1), tol);
}

std::vector<Loop> tessellate_sphere(Vec3 c, double r, bool inward, double tol) {
    check_tolerance(tol);
    auto make = [&](int n) {
        const int nlat = std::max(4, n / 2);
        std::vector<Loop> loops;
        auto pt = [&](int i, int j) {
            if (i == 0) return c + Vec3{0, 0, -r};
            if (i == nlat) return c + Vec3{0, 0, r};
            const double lat = -kPi / 2 + kPi * i / nlat, lon = 2 * kPi * j / n;
            return c + Vec3{std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat)} * r;
        };
        for (int i = 0; i < nlat; ++i)
            for (int j = 0; j < n; ++j) add(loops, {pt(i, j), pt(i, j + 1), pt(i + 1, j + 1), pt(i + 1, j)}, inward);
        return loops;
    };
    return refine(make, sphere_area(r), tol);
}

std::vector<Loop> tessellate_ring(Vec3 c, Vec3 normal, double rmin, double rmax, double tol) {
    check_tolerance(tol);
    const Frame f = Frame::from_normal(normalize(normal));
    auto make = [&](int n) { return band(f, c, rmax, c, rmin, n, false); };
    return refine(make, ring_area(rmin, rmax), tol);
}

std::vector<Loop> tessellate_torus(Vec3 c, Vec3 axis, double rmin, double rmax, bool inward, double tol) {
    check_tolerance(tol);
    const Frame f = Frame::from_normal(normalize(axis));
    const double R = 0.5 * (rmax + rmin), rho = 0.5 * (rmax - rmin);
    auto make = [&](int n) {
        const int nv = std::max(6, n / 2);
        std::vector<Loop> loops;
        auto pt = [&](int i, int j) {
            const double u = 2 * kPi * i / n, v = 2 * kPi * j / nv;
            const Vec3 radial = on_circle(f, u);
            return c + radial * (R + rho * std::cos(v)) + f.n * (rho * std::sin(v));
        };
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < nv; ++j) add(loops, {pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1)}, inward);
        return loops;
    };
    return refine(make, torus_area(rmin, rmax), tol);
}

}  // namespace bsdf
