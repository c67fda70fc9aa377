// Internals of the BSDF library shared by its parts (bsdf.h): the Lambertian
// thresholds, side and slot helpers, colour shares, and the deterministic
// numbers of the Klems conversion. Not installed; only src/bsdf/ includes it.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>

namespace bsdf::bsdf_internal {

// A vector on a side; a vector in the surface plane belongs to both.
inline bool on_side(Vec3 v, int side) { return side > 0 ? v.z >= 0 : v.z <= 0; }

// Lambertian extraction thresholds (xml-format.md §9).
constexpr double kTreeMinDiffuse = 0.01 / kPi, kTreeMaxDiffuse = 1.5 / kPi;
constexpr double kMatrixMinDiffuse = 0.01 / kPi;
constexpr double kDropBelow = 0.001;

// Luminance shares of a colour in Radiance's sharp RGB space (tensor-tree.md
// §7.2, klems.md §8): c_ch = RGB_ch * g_ch with g the luminance of each unit
// sharp primary, so that c_R + c_G + c_B = Y.
inline std::array<double, 3> sharp_shares(double X, double Y, double Z) {
    const double R = 1.2694 * X - 0.0988 * Y - 0.1706 * Z;
    const double G = -0.8364 * X + 1.8006 * Y + 0.0357 * Z;
    const double B = 0.0297 * X - 0.0315 * Y + 1.0018 * Z;
    return {R * 0.3791, G * 0.5769, B * 0.0440};
}

// CIE XYZ of luminance Y at CIE 1976 (u', v') (tensor-tree.md §7.2); neutral
// (equal-energy white) where (u', v') is not a chromaticity.
inline Xyz xyz_from_uv(double u, double v, double Y) {
    const double den = 6 * u - 16 * v + 12;
    if (!(den > 0) || !(v > 0)) return {Y, Y, Y};
    const double x = 9 * u / den, y = 4 * v / den;
    return {x / y * Y, Y, (1 - x - y) / y * Y};
}

// Cosine-weighted direction on a side (tensor-tree.md §11: S2D of a uniform
// square point, lifted).
inline Vec3 cosine_direction(Point2 u, int side) { return exiting_from_square(u, side); }

constexpr BlockDirection kOrder[] = {BlockDirection::TransmissionFront, BlockDirection::TransmissionBack,
                                     BlockDirection::ReflectionFront, BlockDirection::ReflectionBack};
inline int idx(BlockDirection d) { return int(d); }

// SplitMix64: seeds per work item (deterministic, thread independent).
struct SplitMix {
    std::uint64_t s;
    std::uint64_t next() {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

inline double radical_inverse2(std::uint32_t n) {
    n = (n << 16) | (n >> 16);
    n = ((n & 0x00ff00ffu) << 8) | ((n & 0xff00ff00u) >> 8);
    n = ((n & 0x0f0f0f0fu) << 4) | ((n & 0xf0f0f0f0u) >> 4);
    n = ((n & 0x33333333u) << 2) | ((n & 0xccccccccu) >> 2);
    n = ((n & 0x55555555u) << 1) | ((n & 0xaaaaaaaau) >> 1);
    return double(n) * (1.0 / 4294967296.0);
}

inline double frac(double x) { return x - std::floor(x); }

}  // namespace bsdf::bsdf_internal
