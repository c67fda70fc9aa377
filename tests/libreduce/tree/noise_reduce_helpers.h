// Helpers shared by the noise_reduce tests (noise_reduce_*_test.cpp): noisy grids,
// box visits, leaf errors, and the rule of noise_reduce.h written out (Reference).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <tuple>
#include <vector>

#include <libreduce/tree/grid.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>

namespace noise_reduce_test {

using namespace bsdf;

// Standard normal deviates from mt19937 alone (Box-Muller): the fixed-seed
// cases draw the same numbers with every standard library.
class Gauss {
public:
    explicit Gauss(unsigned seed) : rng_(seed) {}
    double operator()() {
        const double u1 = (double(rng_()) + 0.5) / 4294967296.0, u2 = (double(rng_()) + 0.5) / 4294967296.0;
        return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
    }

private:
    std::mt19937 rng_;
};

// A fixed size penalty (below 0: the automatic choice).
inline NoiseReduceConfig conf(double penalty, int threads = 0) {
    NoiseReduceConfig k;
    k.size_penalty = penalty;
    k.threads = threads;
    return k;
}

// The automatic penalty with the given tolerance.
inline NoiseReduceConfig automatic(double tolerance = 0.02, int threads = 0) {
    NoiseReduceConfig k;
    k.tolerance = tolerance;
    k.threads = threads;
    return k;
}

// The penalties the automatic choice tries (noise_reduce.cpp).
inline constexpr double kLadder[] = {0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100};

// Visits every cell of a grid (rank 3: the live half) with its coordinates.
inline void for_each_cell(const Grid& g, const std::function<void(const int*)>& fn) {
    const int n = g.res();
    int c[4] = {0, 0, 0, 0};
    for (c[0] = 0; c[0] < (g.rank() == 3 ? n / 2 : n); ++c[0])
        for (c[1] = 0; c[1] < n; ++c[1])
            for (c[2] = 0; c[2] < n; ++c[2]) {
                if (g.rank() == 3) {
                    fn(c);
                    continue;
                }
                for (c[3] = 0; c[3] < n; ++c[3]) fn(c);
            }
}

// Visits the cells of the box [lo, lo + size)^R (rank 3: dead cells included).
inline void for_each_in_box(int rank, const int* lo, int size, const std::function<void(const int*)>& fn) {
    int c[4] = {0, 0, 0, 0};
    for (c[0] = lo[0]; c[0] < lo[0] + size; ++c[0])
        for (c[1] = lo[1]; c[1] < lo[1] + size; ++c[1])
            for (c[2] = lo[2]; c[2] < lo[2] + size; ++c[2]) {
                if (rank == 3) {
                    fn(c);
                    continue;
                }
                for (c[3] = lo[3]; c[3] < lo[3] + size; ++c[3]) fn(c);
            }
}

// The tree's value at the centre of grid cell c.
inline float at_cell(const TensorTree& t, const int* c, int n) {
    TreePoint p{};
    for (int d = 0; d < t.rank(); ++d) p[d] = (c[d] + 0.5) / n;
    return t.lookup(p);
}

// A smooth distribution with a peak, Gaussian noise of a known, cell-dependent
// variance, and a band of exact zeros (with floored variances).
inline void noisy_peak(Grid& v, Grid& var, unsigned seed) {
    Gauss gauss(seed);
    const int n = v.res();
    for_each_cell(v, [&](const int* c) {
        double r2 = 0;
        for (int d = 0; d < v.rank(); ++d) r2 += std::pow((c[d] + 0.5) / n - 0.4, 2);
        const double f = 0.2 + 5 * std::exp(-r2 / 0.02);
        const double sd = 0.02 * std::sqrt(f);
        const bool zero = c[v.rank() - 1] == 0;
        v.ref(c) = zero ? 0.0f : float(std::max(0.0, f + sd * gauss()));
        var.ref(c) = zero ? 1e-6f : float(sd * sd);
    });
}

inline std::size_t count_leaves(const TensorTree& t, int log2_res) {
    std::size_t k = 0;
    for (const auto& nd : t.nodes()) k += nd.log2_res == log2_res;
    return k;
}

inline double sum_squares(const Grid& v) {
    double s = 0;
    for (std::size_t i = 0; i < v.size(); ++i) s += double(v.data()[i]) * v.data()[i];
    return s;
}

inline double sum_of(const Grid& g) {
    double s = 0;
    for (std::size_t i = 0; i < g.size(); ++i) s += g.data()[i];
    return s;
}

// The expected squared error of the box [lo, lo + size)^R as one leaf, from
// its definition (noise_reduce.h), with a two-pass spread:
//     E_leaf = sum (v - m)^2 - (1 - 1/n) sum s + sum s / n.
inline double leaf_error(const Grid& v, const Grid& var, const int* lo, int size) {
    double sum = 0, svar = 0, n = 0;
    for_each_in_box(v.rank(), lo, size, [&](const int* c) {
        sum += v.at(c);
        svar += var.at(c);
        n += 1;
    });
    const double m = sum / n;
    double ss = 0;
    for_each_in_box(v.rank(), lo, size, [&](const int* c) { ss += std::pow(v.at(c) - m, 2); });
    return ss - (1 - 1 / n) * svar + svar / n;
}

// A leaf cell of a tree in grid units: its corner, edge and value.
struct Box {
    std::array<int, 4> lo{};
    int size = 0;
    double value = 0;
    bool operator<(const Box& o) const { return std::tie(lo, size) < std::tie(o.lo, o.size); }
};

inline std::vector<Box> boxes_of(const TensorTree& t, int n) {
    std::vector<Box> out;
    t.for_each_cell([&](const TreeCell& cell) {
        Box b;
        for (int d = 0; d < t.rank(); ++d) b.lo[d] = int(std::lround(cell.lo[d] * n));
        b.size = int(std::lround(cell.edge * n));
        b.value = cell.value;
        out.push_back(b);
    });
    std::sort(out.begin(), out.end());
    return out;
}

// The rule of noise_reduce.h written out directly, for comparison: bottom up
// over the 2^R-ary hierarchy, a node's cost is min(E_leaf + lambda, the sum of
// its children's costs), a cell's s + lambda, and an unmerged level-1 block
// keeps its cells. lambda = penalty * (mean stored variance).
class Reference {
public:
    Reference(const Grid& v, const Grid& var, double penalty) : v_(v), var_(var) {
        lambda_ = penalty * sum_of(var) / double(var.size());
    }
    // The tree's leaf boxes (sorted) and its expected squared error.
    std::vector<Box> solve(double& err) {
        std::vector<Box> out;
        const int lo[4] = {0, 0, 0, 0};
        double cost;
        node(lo, v_.log2_res(), out, cost, err);
        std::sort(out.begin(), out.end());
        return out;
    }

private:
    void node(const int* lo, int l, std::vector<Box>& out, double& cost, double& err) const {
        const int R = v_.rank(), size = 1 << l;
        std::vector<Box> kids;
        double kcost = 0, kerr = 0;
        if (l == 1) {
            for_each_in_box(R, lo, 2, [&](const int* c) {
                Box b;
                std::copy(c, c + 4, b.lo.begin());
                b.size = 1;
                b.value = v_.at(c);
                kids.push_back(b);
                kcost += var_.at(c) + lambda_;
                kerr += var_.at(c);
            });
        } else {
            for (int k = 0; k < (1 << R); ++k) {
                int clo[4] = {0, 0, 0, 0};
                for (int d = 0; d < R; ++d) clo[d] = lo[d] + (((k >> d) & 1) << (l - 1));
                double c, e;
                node(clo, l - 1, kids, c, e);
                kcost += c;
                kerr += e;
            }
        }
        const double leaf = leaf_error(v_, var_, lo, size);
        if (leaf + lambda_ <= kcost) {
            Box b;
            std::copy(lo, lo + 4, b.lo.begin());
            b.size = size;
            double sum = 0, n = 0;
            for_each_in_box(R, lo, size, [&](const int* c) {
                sum += v_.at(c);
                n += 1;
            });
            b.value = sum / n;
            out.push_back(b);
            cost = leaf + lambda_;
            err = leaf;
        } else {
            out.insert(out.end(), kids.begin(), kids.end());
            cost = kcost;
            err = kerr;
        }
    }

    const Grid& v_;
    const Grid& var_;
    double lambda_ = 0;
};

// estimated_rel_error from an expected squared error and the grid.
inline double rel_error(double err, const Grid& v) { return std::sqrt(std::max(0.0, err) / sum_squares(v)); }

}  // namespace noise_reduce_test
