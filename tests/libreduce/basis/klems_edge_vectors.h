// Vectors where a Klems index is hardest to get right, for the tests that compare
// a fast index with KlemsBasis::patch_of_exact (klems_basis_test,
// klems_patch_table_test).
#pragma once

#include <vector>

#include <libreduce/basis/klems_basis.h>
#include <libreduce/basis/vec.h>

namespace bsdf::testing {

// The built-in bases and one with odd azimuth counts (a boundary at 180 degrees).
inline std::vector<const KlemsBasis*> edge_test_bases() {
    static const KlemsBasis custom("custom", {7, 30, 61, 89}, {1, 5, 9, 7});
    return {&KlemsBasis::full(), &KlemsBasis::half(), &KlemsBasis::quarter(), &custom};
}

// f(v) for unit vectors on, and a few ulps to a micro-degree either side of, every
// band edge of `b` (64 azimuths) and every azimuth boundary (mid-band and 0.01
// degree inside each band edge), where the exact path's rounding decides; then
// axis-aligned and in-plane vectors with signed zeros.
template <class F>
void for_each_edge_vector(const KlemsBasis& b, F&& f) {
    const auto vec = [](double t, double p) { return direction_from_angles(t * kPi / 180, p * kPi / 180, 1); };
    for (const double d : {0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6}) {
        double lo = 0;
        for (const KlemsBand& band : b.bands()) {
            for (const double t : {lo, band.theta_hi})
                for (int k = 0; k < 64; ++k) f(vec(t + d, 360.0 * k / 64 + 0.37));
            const double tm = 0.5 * (lo + band.theta_hi);
            for (int k = 0; k < band.nphi; ++k)
                for (double t : {tm, lo + 0.01, band.theta_hi - 0.01}) f(vec(t, (k + 0.5) * 360.0 / band.nphi + d));
            lo = band.theta_hi;
        }
    }
    for (const Vec3 v : {Vec3{0, 0, 1}, Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0},
                         Vec3{-1, -0.0, 0}, Vec3{1, -0.0, 0.5}, Vec3{-0.6, -0.0, 0.8}, Vec3{0.6, 1e-300, 0.8}})
        f(v);
}

}  // namespace bsdf::testing
