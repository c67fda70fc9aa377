// The cumulative tables of the BSDF library's samplers (klems.md §10,
// tensor-tree.md §9.3): 32-bit cumulative sums and the draw from them. Not
// installed; only src/bsdf/ includes it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace bsdf::bsdf_internal {

inline constexpr double kU32Max = 4294967295.0;  // 2^32 - 1, the cumulative tables' scale

// A cumulative table over K bins (klems.md §10, tensor-tree.md §9.3 step 4):
// cuml[0] = 0, cuml[k] = round(S_k * (2^32-1)/T), cuml[K] = 2^32-1.
inline std::vector<std::uint32_t> cumulate(const std::vector<double>& w, double total) {
    std::vector<std::uint32_t> c(w.size() + 1);
    double s = 0;
    c[0] = 0;
    for (std::size_t k = 1; k < w.size(); ++k) {
        s += w[k - 1];
        c[k] = std::uint32_t(std::min(kU32Max, s * (kU32Max / total) + 0.5));
    }
    c[w.size()] = 0xffffffffu;
    return c;
}

// Largest k in [0, K) with cuml[k] <= t, and the fraction of the way to cuml[k+1].
inline std::size_t draw(const std::vector<std::uint32_t>& cuml, double r, double& f) {
    const double rt = std::clamp(r, 0.0, 1.0) * kU32Max;
    const std::uint32_t t = std::uint32_t(rt);
    const std::size_t K = cuml.size() - 1;
    std::size_t k = std::size_t(std::upper_bound(cuml.begin(), cuml.begin() + K, t) - cuml.begin());
    k = k == 0 ? 0 : k - 1;
    const double den = double(cuml[k + 1]) - double(cuml[k]);
    f = den > 0 ? std::clamp((rt - cuml[k]) / den, 0.0, 1.0) : 0.0;
    return k;
}

}  // namespace bsdf::bsdf_internal
