// Radiance libBSDF's position-specific value perturbation (radiance_perturbation.h).
#include <libreduce/bsdf/radiance_perturbation.h>

namespace bsdf {

namespace {

double frac(double x) { return x - double(static_cast<long long>(x)); }

}  // namespace

double radiance_matrix_factor(int ninc, int nout, int i, int o) {
    const double d = frac(2 * ninc / (i + 0.22545) + 4 * nout / (o + 0.70281));
    return 1.0 + 6e-4 * (d - 0.5);
}

double radiance_tree_factor(int rank, const TreePoint& lo) {
    double d = 0;
    for (int k = rank; k-- > 0;) d += frac(double(2 << k) / (lo[k] + 0.01687)) - 0.5;
    return 1.0 + 1e-4 * d;
}

}  // namespace bsdf
