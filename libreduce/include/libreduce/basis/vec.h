// Small value types for directions and points, passed by value.
//
// Conventions (spec/README.md "Global conventions"): right-handed frame, X to the
// right and Y up when looking at the front, Z = front normal (+Z into the room for
// genbsdf). Direction vectors point away from the surface, both incident and
// exiting. Points on the unit square / disk (Point2) are kept apart from
// directions (Vec3).
#pragma once

#include <algorithm>
#include <cmath>
#include <ostream>
#include <utility>

namespace bsdf {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInvPi = 1.0 / kPi;

struct Vec3 {
    double x = 0, y = 0, z = 0;
    constexpr Vec3() = default;
    constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
    constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr Vec3 operator-() const { return {-x, -y, -z}; }
    constexpr Vec3& operator+=(Vec3 b) { x += b.x; y += b.y; z += b.z; return *this; }
    constexpr Vec3& operator-=(Vec3 b) { x -= b.x; y -= b.y; z -= b.z; return *this; }
    constexpr Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
    friend constexpr bool operator==(Vec3 a, Vec3 b) = default;
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3 operator*(double s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3 operator/(Vec3 a, double s) { return {a.x / s, a.y / s, a.z / s}; }
constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) { return a / length(a); }
inline Vec3 min(Vec3 a, Vec3 b) { return {std::fmin(a.x, b.x), std::fmin(a.y, b.y), std::fmin(a.z, b.z)}; }
inline Vec3 max(Vec3 a, Vec3 b) { return {std::fmax(a.x, b.x), std::fmax(a.y, b.y), std::fmax(a.z, b.z)}; }

inline std::ostream& operator<<(std::ostream& os, Vec3 v) {
    return os << '(' << v.x << ", " << v.y << ", " << v.z << ')';
}

// A point on the unit square or the unit disk (not a direction).
struct Point2 {
    double x = 0, y = 0;
    constexpr Point2() = default;
    constexpr Point2(double x_, double y_) : x(x_), y(y_) {}
    constexpr double operator[](int i) const { return i == 0 ? x : y; }
    constexpr double& operator[](int i) { return i == 0 ? x : y; }
    friend constexpr bool operator==(Point2 a, Point2 b) = default;
};

inline std::ostream& operator<<(std::ostream& os, Point2 p) {
    return os << '(' << p.x << ", " << p.y << ')';
}

// Orthonormal frame; to_local/to_world are inverses of each other.
struct Frame {
    Vec3 s{1, 0, 0}, t{0, 1, 0}, n{0, 0, 1};
    constexpr Frame() = default;
    constexpr Frame(Vec3 s_, Vec3 t_, Vec3 n_) : s(s_), t(t_), n(n_) {}
    // Builds a frame around a unit normal (Duff et al. 2017, branchless ONB).
    static Frame from_normal(Vec3 n) {
        const double sign = std::copysign(1.0, n.z);
        const double a = -1.0 / (sign + n.z);
        const double b = n.x * n.y * a;
        return {Vec3{1 + sign * n.x * n.x * a, sign * b, -sign * n.x}, Vec3{b, sign + n.y * n.y * a, -n.y}, n};
    }
    constexpr Vec3 to_local(Vec3 v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
    constexpr Vec3 to_world(Vec3 v) const { return s * v.x + t * v.y + n * v.z; }
};

// sin and cos of the angle 2 pi v, v in [0, 1) (a fraction of a turn, as the
// samplers draw azimuths): the quadrant from 4v, the angle within it folded to
// [0, pi/4], and Taylor series to x^15 and x^16 there (truncation below 5e-17),
// so within about 2e-16 (absolute) of std::sin / std::cos (vec_test sweeps it)
// at a fraction of their cost. For v outside [0, 1) the result is that of v - floor(v); a NaN
// or infinite v gives NaN.
inline void sincos_turn(double v, double& sin_out, double& cos_out) {
    const double t = 4 * (v - std::floor(v));
    const int q = t >= 3 ? 3 : t >= 2 ? 2 : t >= 1 ? 1 : 0;  // NaN: 0 (and NaN out)
    double x = (t - q) * (kPi / 2);  // [0, pi/2)
    const bool fold = x > kPi / 4;
    if (fold) x = kPi / 2 - x;
    const double x2 = x * x;
    double s = 1.0 / 1307674368000;  // 1/15!
    s = s * -x2 + 1.0 / 6227020800;  // 1/13!
    s = s * -x2 + 1.0 / 39916800;
    s = s * -x2 + 1.0 / 362880;
    s = s * -x2 + 1.0 / 5040;
    s = s * -x2 + 1.0 / 120;
    s = s * -x2 + 1.0 / 6;
    s = x - x * x2 * s;
    double c = 1.0 / 20922789888000;  // 1/16!
    c = c * -x2 + 1.0 / 87178291200;  // 1/14!
    c = c * -x2 + 1.0 / 479001600;
    c = c * -x2 + 1.0 / 3628800;
    c = c * -x2 + 1.0 / 40320;
    c = c * -x2 + 1.0 / 720;
    c = c * -x2 + 1.0 / 24;
    c = c * -x2 + 0.5;
    c = 1 - x2 * c;
    if (fold) std::swap(s, c);
    switch (q) {
        case 0: sin_out = s; cos_out = c; break;
        case 1: sin_out = c; cos_out = -s; break;
        case 2: sin_out = -s; cos_out = -c; break;
        default: sin_out = -c; cos_out = s; break;
    }
}

// Direction from polar angle theta and azimuth phi (radians), on side +1 (front,
// z > 0) or -1 (back): (sin t cos p, sin t sin p, side cos t), tensor-tree.md §13.
inline Vec3 direction_from_angles(double theta, double phi, int side = 1) {
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), side * std::cos(theta)};
}

}  // namespace bsdf
