#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

using namespace bsdf;

namespace {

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
NoiseReduceConfig conf(double penalty, int threads = 0) {
    NoiseReduceConfig k;
    k.size_penalty = penalty;
    k.threads = threads;
    return k;
}

// The automatic penalty with the given tolerance.
NoiseReduceConfig automatic(double tolerance = 0.02, int threads = 0) {
    NoiseReduceConfig k;
    k.tolerance = tolerance;
    k.threads = threads;
    return k;
}

// The penalties the automatic choice tries (noise_reduce.cpp).
constexpr double kLadder[] = {0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100};

// Visits every cell of a grid (rank 3: the live half) with its coordinates.
void for_each_cell(const Grid& g, const std::function<void(const int*)>& fn) {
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
void for_each_in_box(int rank, const int* lo, int size, const std::function<void(const int*)>& fn) {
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
float at_cell(const TensorTree& t, const int* c, int n) {
    TreePoint p{};
    for (int d = 0; d < t.rank(); ++d) p[d] = (c[d] + 0.5) / n;
    return t.lookup(p);
}

// A smooth distribution with a peak, Gaussian noise of a known, cell-dependent
// variance, and a band of exact zeros (with floored variances).
void noisy_peak(Grid& v, Grid& var, unsigned seed) {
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

std::size_t count_leaves(const TensorTree& t, int log2_res) {
    std::size_t k = 0;
    for (const auto& nd : t.nodes()) k += nd.log2_res == log2_res;
    return k;
}

double sum_squares(const Grid& v) {
    double s = 0;
    for (std::size_t i = 0; i < v.size(); ++i) s += double(v.data()[i]) * v.data()[i];
    return s;
}

double sum_of(const Grid& g) {
    double s = 0;
    for (std::size_t i = 0; i < g.size(); ++i) s += g.data()[i];
    return s;
}

// The expected squared error of the box [lo, lo + size)^R as one leaf, from
// its definition (noise_reduce.h), with a two-pass spread:
//     E_leaf = sum (v - m)^2 - (1 - 1/n) sum s + sum s / n.
double leaf_error(const Grid& v, const Grid& var, const int* lo, int size) {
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

std::vector<Box> boxes_of(const TensorTree& t, int n) {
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
double rel_error(double err, const Grid& v) { return std::sqrt(std::max(0.0, err) / sum_squares(v)); }

}  // namespace

TEST_CASE("noise_reduce: a constant with noise becomes one leaf at the mean") {
    const double c = 2.0;
    Grid v(4, 3), var(4, 3);
    Gauss gauss(7);
    double sum = 0, sum_var = 0;
    std::size_t k = 0;
    for_each_cell(v, [&](const int* cell) {
        const double sd = 0.05 * double(1 + k++ % 3);
        v.ref(cell) = float(c + sd * gauss());
        var.ref(cell) = float(sd * sd);
        sum += v.at(cell);
        sum_var += var.at(cell);
    });
    const double N = double(v.size()), mean = sum / N;
    const Grid v0 = v, var0 = var;
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    REQUIRE(t.tree.nodes().size() == 1);
    CHECK(t.tree.nodes()[0].log2_res == 0);
    CHECK(t.leaves == 1);
    CHECK(t.zero_values == 0);
    CHECK(t.size_penalty == 0.0);
    const double sd_mean = std::sqrt(sum_var) / N;
    CHECK(std::fabs(t.tree.values()[0] - c) < 4 * sd_mean);
    CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-6));
    // One leaf of N cells: sqrt(N var_L) / sqrt(N m^2) with var_L = sum var / N^2.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(sum_var) / N / mean).epsilon(1e-9));
    // The estimated error of one leaf is E_leaf over the sum of squares; its
    // spread term estimates 0 (the true function is flat), so it is far below
    // the noise of the unmerged grid, sum var.
    const int lo[4] = {0, 0, 0, 0};
    const double e = leaf_error(v0, var0, lo, v0.res());
    CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e, v0)).epsilon(1e-9));
    CHECK(std::fabs(e - sum_var / N) < 0.1 * sum_var);
    CHECK(t.estimated_rel_error < 0.3 * std::sqrt(sum_var / sum_squares(v0)));
}

TEST_CASE("noise_reduce: noise of exactly its variance leaves only the noise of the mean") {
    // A checkerboard c +- d with cell variances s = d^2 N / (N - 1): the
    // observed spread N d^2 is exactly the (1 - 1/N) sum s that noise makes,
    // so E_leaf = sum s / N and estimated_rel_error = sqrt(s / sum v^2).
    const double c = 3.0, d = 0.0625;
    Grid v(4, 3), var(4, 3);
    const double N = double(v.size()), s = d * d * N / (N - 1);
    for_each_cell(v, [&](const int* cell) {
        v.ref(cell) = float((cell[0] + cell[1] + cell[2] + cell[3]) % 2 ? c + d : c - d);
        var.ref(cell) = float(s);
    });
    const double sv2 = sum_squares(v);
    CHECK(sv2 == N * (c * c + d * d));
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    REQUIRE(t.leaves == 1);
    CHECK(t.tree.values()[0] == float(c));
    CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(s / sv2)).epsilon(1e-5));
    // ... which is about leaf_rel_rms = sqrt(N s / N^2) / c = sqrt(s / N) / c.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(s / N) / c).epsilon(1e-6));
    CHECK(t.estimated_rel_error == doctest::Approx(t.leaf_rel_rms).epsilon(1e-3));
}

TEST_CASE("noise_reduce: a block merges exactly when E_leaf <= sum s") {
    // One 2^4 block (g = 1, the root) of hand-made values with unequal
    // variances t * w_c: E_leaf(t) = SS - (15/16) t W + t W / 16 against the
    // cells' t W, so it merges for t >= t* = 16 SS / (30 W), SS = sum (v - m)^2.
    const float vals[16] = {1.0f, 1.5f, 0.75f, 1.25f, 1.0f, 0.5f, 1.5f, 1.0f,
                            1.25f, 0.75f, 1.0f, 1.0f, 1.5f, 0.5f, 1.25f, 1.0f};
    double mean = 0, W = 0;
    for (float x : vals) mean += x / 16.0;
    double ss = 0;
    for (float x : vals) ss += (x - mean) * (x - mean);
    auto weight = [](int k) { return 1.0 + k / 8.0; };
    for (int k = 0; k < 16; ++k) W += weight(k);
    const double tstar = 16 * ss / (30 * W);
    for (const double penalty : {0.0, 1.0}) {
        // With a penalty lambda = penalty * mean variance (= t W / 16 here) the
        // merge saves 15 lambda: E_leaf + lambda <= t W + 16 lambda.
        const double ts = penalty == 0 ? tstar : 16 * ss / ((30 + 15 * penalty) * W);
        for (const double f : {0.999, 1.001}) {
            CAPTURE(penalty);
            CAPTURE(f);
            Grid g(4, 1), var(4, 1);
            for (int k = 0; k < 16; ++k) g.data()[k] = vals[k], var.data()[k] = float(f * ts * weight(k));
            const int lo[4] = {0, 0, 0, 0};
            const double e = leaf_error(g, var, lo, 2), cells = sum_of(var), lambda = penalty * cells / 16;
            CHECK((e + lambda <= cells + 16 * lambda) == (f > 1));  // both sides, from the definition
            const Grid g0 = g, var0 = var;
            const NoiseTree t = reduce_noise_aware(g, var, conf(penalty));
            CHECK(t.size_penalty == penalty);
            REQUIRE(t.tree.nodes().size() == 1);
            if (f > 1) {
                CHECK(t.tree.nodes()[0].log2_res == 0);
                CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-7));
                CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e, g0)).epsilon(1e-6));
            } else {
                CHECK(t.tree.nodes()[0].log2_res == 1);
                CHECK(t.leaves == 16);
                CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(cells / sum_squares(g0))).epsilon(1e-6));
            }
        }
    }
    // The same block inside a grid of noise-free zeros (g = 2): the block
    // decides as alone (its mean is far from the zeros, so the root stays a
    // branch); the penalty's unit is the mean variance of the whole grid.
    for (const double f : {0.999, 1.001}) {
        CAPTURE(f);
        Grid g(4, 2), var(4, 2);
        const int at[4] = {2, 0, 2, 2};  // root child 1 + 4 + 8 = 13
        int k = 0;
        for_each_in_box(4, at, 2, [&](const int* c) {
            // leaf order (dimension 0 slowest) = stored order within the block
            g.ref(c) = vals[k];
            var.ref(c) = float(f * tstar * weight(k));
            ++k;
        });
        const NoiseTree t = reduce_noise_aware(g, var, conf(0));
        REQUIRE(t.tree.nodes()[0].is_branch());
        const auto& node = t.tree.nodes()[t.tree.nodes()[0].first + 13];
        CHECK(node.log2_res == (f > 1 ? 0 : 1));
        CHECK(t.leaves == (f > 1 ? 16 : 15 + 16));
        CHECK(t.zero_values == 15);
    }
}

TEST_CASE("noise_reduce: a node of flat blocks merges exactly when its E_leaf <= its children's") {
    // g = 2, rank 4: 16 blocks, each a constant a_k, variance t per cell. Each
    // block has E = -(15/16) 16 t + t = -14 t < 16 t and merges; the root's
    // E_leaf = 16 sum (a_k - a)^2 - (255/256) 256 t + t against 16 (-14 t):
    // it merges for t >= 16 sum (a_k - a)^2 / 30.
    double a[16], mean = 0;
    for (int k = 0; k < 16; ++k) mean += (a[k] = 1 + 0.125 * ((k * 7) % 5)) / 16;
    double between = 0;
    for (double x : a) between += 16 * (x - mean) * (x - mean);
    const double tstar = between / 30;
    for (const double f : {0.999, 1.001}) {
        CAPTURE(f);
        Grid g(4, 2), var(4, 2);
        for (int k = 0; k < 16; ++k) {
            int lo[4];
            for (int d = 0; d < 4; ++d) lo[d] = ((k >> d) & 1) * 2;
            for_each_in_box(4, lo, 2, [&](const int* c) {
                g.ref(c) = float(a[k]);
                var.ref(c) = float(f * tstar);
            });
        }
        // Both sides of the decision from the definition.
        const int root[4] = {0, 0, 0, 0};
        double children = 0;
        for (int k = 0; k < 16; ++k) {
            int lo[4];
            for (int d = 0; d < 4; ++d) lo[d] = ((k >> d) & 1) * 2;
            const double e = leaf_error(g, var, lo, 2);
            CHECK(e == doctest::Approx(-14 * f * tstar).epsilon(1e-6));
            children += e;
        }
        const double e_root = leaf_error(g, var, root, 4);
        CHECK((e_root <= children) == (f > 1));
        const Grid g0 = g;
        const NoiseTree t = reduce_noise_aware(g, var, conf(0));
        if (f > 1) {
            REQUIRE(t.leaves == 1);
            CHECK(t.tree.values()[0] == doctest::Approx(mean).epsilon(1e-7));
            CHECK(t.estimated_rel_error == doctest::Approx(rel_error(e_root, g0)).epsilon(1e-6));
        } else {
            // The root is a branch of 16 one-value leaves; its error, the sum of
            // the blocks' (negative: their spread is below the noise), reads 0.
            REQUIRE(t.tree.nodes()[0].is_branch());
            CHECK(t.leaves == 16);
            CHECK(count_leaves(t.tree, 0) == 16);
            CHECK(t.tree.values()[5] == float(a[5]));
            CHECK(t.estimated_rel_error == 0.0);
        }
    }
}

TEST_CASE("noise_reduce: never merges across a step of 100 sigma") {
    Grid v(4, 3), var(4, 3);
    Gauss gauss(11);
    const double sd = 0.01;
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = float((c[2] < 3 ? 1.0 : 2.0) + sd * gauss());  // the step inside a level-1 block
        var.ref(c) = float(sd * sd);
    });
    const Grid orig = v, vorig = var;
    for (const NoiseReduceConfig& k : {conf(0), conf(100), automatic(10)}) {
        Grid w = orig, wv = vorig;
        const NoiseTree t = reduce_noise_aware(w, wv, k);
        CAPTURE(t.size_penalty);
        int straddling = 0;
        t.tree.for_each_cell([&](const TreeCell& cell) {
            const double a = cell.lo[2] * 8, b = (cell.lo[2] + cell.edge) * 8;
            straddling += a < 3 && b > 3;
        });
        CHECK(straddling == 0);
        // The flat parts do merge: far fewer values than cells.
        CHECK(t.leaves < orig.size() / 2);
        for_each_cell(orig, [&](const int* c) {
            const double side = c[2] < 3 ? 1.0 : 2.0;
            CHECK(std::fabs(at_cell(t.tree, c, 8) - side) < 5 * sd);
        });
    }
}

TEST_CASE("noise_reduce: noise-free zeros and floored zeros are one zero leaf") {
    for (const float floor : {0.0f, 1e-6f})
        for (const NoiseReduceConfig& k : {conf(0), conf(5), automatic()}) {
            CAPTURE(floor);
            Grid v(4, 3), var(4, 3);
            for (std::size_t i = 0; i < var.size(); ++i) var.data()[i] = floor;
            const NoiseTree t = reduce_noise_aware(v, var, k);
            CHECK(encode_tree(t.tree) == "{ 0.000000e+00 }\n");
            CHECK(t.leaves == 1);
            CHECK(t.zero_values == 1);
            CHECK(t.leaf_rel_rms == 0.0);
            CHECK(t.estimated_rel_error == 0.0);
        }
}

TEST_CASE("noise_reduce: an isolated cell merges with noise-free zeros while x^2 <= 2 s") {
    // g = 1: one cell of value x and variance s, 15 zeros of variance 0:
    // E_leaf = (15/16)(x^2 - s) + s/16 against s, so the block merges for
    // x^2 <= 2 s; at x^2 = s, E_leaf = s/16 = x^2/16.
    const double s = 0.25;
    for (const double r : {1.0, 1.99, 2.01, 100.0}) {  // x^2 / s
        CAPTURE(r);
        Grid v(4, 1), var(4, 1);
        const double x = std::sqrt(r * s);
        v.data()[6] = float(x);
        var.data()[6] = float(s);
        const int lo[4] = {0, 0, 0, 0};
        const double e = leaf_error(v, var, lo, 2);
        const double x2 = double(float(x)) * float(x);
        CHECK(e == doctest::Approx(15.0 / 16 * (x2 - s) + s / 16).epsilon(1e-9));
        CHECK((e <= s) == (r < 2));
        const NoiseTree t = reduce_noise_aware(v, var, conf(0));
        REQUIRE(t.tree.nodes().size() == 1);
        if (r < 2) {
            CHECK(t.tree.nodes()[0].log2_res == 0);
            CHECK(t.tree.values()[0] == doctest::Approx(x / 16).epsilon(1e-7));
            CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(e / x2)).epsilon(1e-6));
            CHECK(t.zero_values == 0);
        } else {
            CHECK(t.tree.nodes()[0].log2_res == 1);
            CHECK(t.tree.values()[6] == float(x));
            CHECK(t.zero_values == 15);
            CHECK(t.estimated_rel_error == doctest::Approx(std::sqrt(s / x2)).epsilon(1e-6));
        }
        if (r == 1.0) CHECK(e == doctest::Approx(x2 / 16).epsilon(1e-6));
    }
    // g = 2: every level has the same boundary, so at x^2 = s all 256 cells are
    // one leaf of x / 256; far above it the zero blocks still merge around the
    // cell's own block.
    for (const double r : {1.0, 100.0}) {
        Grid v(4, 2), var(4, 2);
        const int c[4] = {1, 2, 3, 0};
        const double x = std::sqrt(r * s);
        v.ref(c) = float(x);
        var.ref(c) = float(s);
        const NoiseTree t = reduce_noise_aware(v, var, conf(0));
        if (r == 1.0) {
            REQUIRE(t.leaves == 1);
            CHECK(t.tree.values()[0] == doctest::Approx(x / 256).epsilon(1e-7));
        } else {
            CHECK(t.leaves == 15 + 16);
            CHECK(t.zero_values == 15 + 15);
            CHECK(at_cell(t.tree, c, 4) == float(x));
        }
    }
}

TEST_CASE("noise_reduce: empty_floor reads unreached cells with their row's one-end variance") {
    // g = 1, rank 4: rows are the 4 incident cells (c0, c1), 4 exiting cells each.
    // One cell holds one end of weight w (value w, variance w^2: var / value = w,
    // the row's median); the 3 empty cells of its row read variance w^2 with the
    // floor, the 12 of the
    // empty rows stay noise-free. The block merges either way (x^2 <= 2 s); its
    // leaf's noise is sqrt(sum var) / 16 against the mean w / 16: leaf_rel_rms 1
    // without the floor, sqrt(4) = 2 with it.
    const double w = 0.01;
    Grid v(4, 1), var(4, 1);
    const int c[4] = {0, 0, 1, 1};
    v.ref(c) = float(w);
    var.ref(c) = float(w * w);
    NoiseReduceConfig off = conf(0), on = conf(0);
    on.empty_floor = true;
    const NoiseTree without = reduce_noise_aware(v, var, off), with = reduce_noise_aware(v, var, on);
    REQUIRE(without.leaves == 1);
    REQUIRE(with.leaves == 1);
    CHECK(without.leaf_rel_rms == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(with.leaf_rel_rms == doctest::Approx(2.0).epsilon(1e-6));
    // The floors are the empty cells' uncertainty, not noise in the observed
    // spread: E_leaf = [(15/16) w^2 - (15/16) w^2] + sum(var) / 16, so the
    // estimated error is sqrt(1/16) = 0.25 without them and sqrt(4/16) = 0.5 with
    // them (taken as noise in the spread it would go below 0).
    CHECK(without.estimated_rel_error == doctest::Approx(0.25).epsilon(1e-6));
    CHECK(with.estimated_rel_error == doctest::Approx(0.5).epsilon(1e-6));
    // The floor never touches reached cells: a grid without empty cells gives the
    // same tree and estimates either way.
    std::mt19937 rng(5);
    Grid full(4, 2), fvar(4, 2);
    for (std::size_t i = 0; i < full.size(); ++i) {
        const int k = 1 + int(rng() % 6);
        full.data()[i] = float(k * w);
        fvar.data()[i] = float(k * w * w);
    }
    const NoiseTree a = reduce_noise_aware(full, fvar, automatic()), b2 = reduce_noise_aware(full, fvar, [] {
        NoiseReduceConfig k = automatic();
        k.empty_floor = true;
        return k;
    }());
    CHECK(encode_tree(a.tree) == encode_tree(b2.tree));
    CHECK(a.leaf_rel_rms == b2.leaf_rel_rms);
    // Dense rows (40 ends of weight w a cell) with one empty cell each: a 0 that
    // far below its neighbours' noise is structure, and stays.
    Grid dense(4, 2), dvar(4, 2);
    for (std::size_t i = 0; i < dense.size(); ++i) {
        const bool empty = i % 16 == 5;
        dense.data()[i] = empty ? 0.0f : float(40 * w);
        dvar.data()[i] = empty ? 0.0f : float(40 * w * w);
    }
    CHECK(reduce_noise_aware(dense, dvar, on).zero_values == 16);
}

TEST_CASE("noise_reduce: checkerboard counts around their mean are one leaf") {
    // Counts of 0 or 2 photons around a mean of 1, variance 4 each.
    Grid v(4, 2), var(4, 2);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = (c[0] + c[1] + c[2] + c[3]) % 2 ? 2.0f : 0.0f;
        var.ref(c) = 4.0f;
    });
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    CHECK(encode_tree(t.tree) == "{ 1.000000e+00 }\n");
    CHECK(t.zero_values == 0);
    // One leaf of 256 cells: sqrt(256 * 4 / 256) / sqrt(256 * 1).
    CHECK(t.leaf_rel_rms == doctest::Approx(2.0 / 16));
    // E_leaf = 256 - (255/256) 1024 + 1024/256 < 0: the estimate reads 0.
    CHECK(t.estimated_rel_error == 0.0);
}

TEST_CASE("noise_reduce: noise-free distinct values are kept") {
    // Variance 0 everywhere: every merge of unequal values costs its spread,
    // so the tree is the grid itself, and its estimated error 0.
    Grid v(4, 3), var(4, 3);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> uni(1.0f, 2.0f);
    for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = uni(rng);
    const Grid v0 = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    CHECK(t.leaves == v.size());
    CHECK(t.estimated_rel_error == 0.0);
    CHECK(t.leaf_rel_rms == 0.0);
    const Grid back = t.tree.to_grid(3);
    int differ = 0;
    for (std::size_t i = 0; i < v0.size(); ++i) differ += back.data()[i] != v0.data()[i];
    CHECK(differ == 0);
}

TEST_CASE("noise_reduce: the tree is the rule's least-cost tree") {
    // The rule written out in the test (Reference) against the reducer, on
    // noisy grids of both ranks, for fixed and automatic penalties: the same
    // leaf boxes, values and estimated error.
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 4 : 5;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 21);
        for (const double penalty : {0.0, 0.5, 2.0, 20.0, -1.0}) {
            CAPTURE(rank);
            CAPTURE(penalty);
            Grid v = v0, var = var0;
            const NoiseTree t = reduce_noise_aware(v, var, conf(penalty));
            if (penalty >= 0) CHECK(t.size_penalty == penalty);
            double err = 0;
            const std::vector<Box> want = Reference(v0, var0, t.size_penalty).solve(err);
            const std::vector<Box> got = boxes_of(t.tree, v0.res());
            REQUIRE(got.size() == want.size());
            int wrong = 0;
            for (std::size_t i = 0; i < got.size(); ++i)
                wrong += got[i].lo != want[i].lo || got[i].size != want[i].size ||
                         std::fabs(got[i].value - want[i].value) > 1e-6 * (1 + std::fabs(want[i].value));
            CHECK(wrong == 0);
            CHECK(t.estimated_rel_error == doctest::Approx(rel_error(err, v0)).epsilon(1e-6));
            CHECK(t.leaves == t.tree.values().size());
            // Some merging and some detail at every penalty tried.
            CHECK(t.leaves < v0.size() / 2);
            CHECK(count_leaves(t.tree, 0) > 10);
        }
    }
}

TEST_CASE("noise_reduce: a larger size penalty never gives a larger tree or a smaller error") {
    Grid v0(4, 4), var0(4, 4);
    noisy_peak(v0, var0, 13);
    std::uint64_t last_leaves = std::numeric_limits<std::uint64_t>::max();
    double last_err = 0;
    std::uint64_t first_leaves = 0;
    for (const double penalty : {0.0, 0.05, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0, 1000.0}) {
        CAPTURE(penalty);
        Grid v = v0, var = var0;
        const NoiseTree t = reduce_noise_aware(v, var, conf(penalty));
        CHECK(t.size_penalty == penalty);
        CHECK(t.leaves <= last_leaves);
        CHECK(t.estimated_rel_error >= last_err);
        if (penalty == 0) first_leaves = t.leaves;
        if (penalty == 1000) {
            // The penalty does trade error for size.
            CHECK(t.leaves * 4 < first_leaves);
        }
        last_leaves = t.leaves;
        last_err = t.estimated_rel_error;
    }
    Grid v = v0, var = var0;
    const NoiseTree t0 = reduce_noise_aware(v, var, conf(0));
    CHECK(last_err > 1.5 * t0.estimated_rel_error);
}

TEST_CASE("noise_reduce: the automatic penalty is the largest of the ladder within the tolerance") {
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 4 : 5;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 17);
        Grid v = v0, var = var0;
        const NoiseTree t0 = reduce_noise_aware(v, var, conf(0));
        std::uint64_t last_leaves = t0.leaves;
        double last_penalty = -1;
        for (const double tol : {0.0, 0.01, 0.05, 0.2, 1.0, 10.0}) {
            CAPTURE(rank);
            CAPTURE(tol);
            v = v0, var = var0;
            const NoiseTree t = reduce_noise_aware(v, var, automatic(tol));
            CHECK(std::count(std::begin(kLadder), std::end(kLadder), t.size_penalty) == 1);
            CHECK(t.estimated_rel_error <= (1 + tol) * t0.estimated_rel_error * (1 + 1e-12));
            // The largest: the next penalty of the ladder is beyond the tolerance.
            const double* next = std::upper_bound(std::begin(kLadder), std::end(kLadder), t.size_penalty);
            if (next != std::end(kLadder)) {
                v = v0, var = var0;
                const NoiseTree u = reduce_noise_aware(v, var, conf(*next));
                CHECK(u.estimated_rel_error > (1 + tol) * t0.estimated_rel_error);
            }
            // The tree is the one of that penalty given explicitly.
            v = v0, var = var0;
            CHECK(reduce_noise_aware(v, var, conf(t.size_penalty)).tree == t.tree);
            // A larger tolerance: a penalty at least as large, a tree at most as large.
            CHECK(t.size_penalty >= last_penalty);
            CHECK(t.leaves <= last_leaves);
            last_penalty = t.size_penalty;
            last_leaves = t.leaves;
        }
        // The default tolerance (0.02) does shrink the tree of these grids.
        v = v0, var = var0;
        const NoiseTree d = reduce_noise_aware(v, var, NoiseReduceConfig{});
        CHECK(d.size_penalty > 0);
        CHECK(d.leaves < t0.leaves);
        CHECK(d.estimated_rel_error > t0.estimated_rel_error);
    }
}

TEST_CASE("noise_reduce: 1 and 2 threads give the same tree") {
    for (int rank : {3, 4}) {
        const int g = rank == 4 ? 5 : 6;
        Grid v0(rank, g), var0(rank, g);
        noisy_peak(v0, var0, 3);
        for (const double penalty : {0.0, 3.0, -1.0}) {
            CAPTURE(rank);
            CAPTURE(penalty);
            Grid v = v0, var = var0, v2 = v0, var2 = var0;
            const NoiseTree a = reduce_noise_aware(v, var, conf(penalty, 1));
            const NoiseTree b = reduce_noise_aware(v2, var2, conf(penalty, 2));
            CHECK(encode_tree(a.tree) == encode_tree(b.tree));
            CHECK(a.tree == b.tree);
            CHECK(a.leaf_rel_rms == b.leaf_rel_rms);
            CHECK(a.estimated_rel_error == b.estimated_rel_error);
            CHECK(a.size_penalty == b.size_penalty);
            CHECK(a.zero_values == b.zero_values);
            // Both kinds of leaf and branches occur, so the layout is exercised.
            CHECK(count_leaves(a.tree, 0) > 100);
            CHECK(count_leaves(a.tree, 1) > 10);
            CHECK(a.leaves == a.tree.values().size());
            CHECK(a.leaves < v0.size() / 2);
        }
    }
}

TEST_CASE("noise_reduce: leaves are the means of their cells; the text and XML round trip") {
    Grid v(4, 4), var(4, 4);
    noisy_peak(v, var, 5);
    const Grid orig = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    REQUIRE(count_leaves(t.tree, 0) > 10);
    REQUIRE(count_leaves(t.tree, 1) > 10);
    // Every leaf cell's value is the mean of the grid cells it covers; the leaf
    // layout (child order of branches, dimension 0 slowest in blocks) is what
    // makes each cell land in the right box.
    std::uint64_t zeros = 0;
    t.tree.for_each_cell([&](const TreeCell& cell) {
        const int n = 16, s = int(std::lround(cell.edge * n));
        int lo[4];
        for (int d = 0; d < 4; ++d) lo[d] = int(std::lround(cell.lo[d] * n));
        double sum = 0;
        for_each_in_box(4, lo, s, [&](const int* c) { sum += orig.at(c); });
        CHECK(cell.value == doctest::Approx(sum / std::pow(s, 4)).epsilon(1e-6));
        zeros += cell.value == 0.0f;
    });
    CHECK(zeros == t.zero_values);
    CHECK(zeros > 0);

    // Text: the same nodes back, values as printed.
    const std::string text = encode_tree(t.tree);
    const TensorTree back = decode_tree(text, 4);
    CHECK(back.nodes() == t.tree.nodes());
    CHECK(encode_tree(back) == text);
    for_each_cell(orig, [&](const int* c) {
        const float a = at_cell(t.tree, c, 16), b = at_cell(back, c, 16);
        CHECK(b == doctest::Approx(a).epsilon(5e-4));
    });

    // XML: written, read, and evaluated by the BSDF library at cell centres.
    BsdfDocument doc;
    doc.structure = DataStructure::TensorTree4;
    DataBlock blk;
    blk.direction = BlockDirection::TransmissionFront;
    blk.spectrum = Spectrum::Visible;
    blk.data = t.tree;
    doc.blocks = {blk};
    const BsdfDocument read = parse_bsdf_document(bsdf_document_to_string(doc, WriteConfig{}), "noise.xml");
    REQUIRE(read.blocks.size() == 1);
    CHECK(read.blocks[0].tree().nodes() == t.tree.nodes());
    const Bsdf b(read);
    CHECK(b.lambertian(BlockDirection::TransmissionFront) == 0.0);  // the zero band: nothing is extracted
    int checked = 0;
    for (int ix = 0; ix < 16; ix += 3)
        for (int iy = 0; iy < 16; iy += 5)
            for (int ox = 0; ox < 16; ++ox)
                for (int oy = 0; oy < 16; ++oy) {
                    const Vec3 in = rank4_incident_center(ix, iy, 16, incident_side(blk.direction));
                    const Vec3 out = exiting_center(ox, oy, 16, exiting_side(blk.direction));
                    const GridCell cell = rank4_cell(in, out, 16);
                    REQUIRE(cell == GridCell{ix, iy, ox, oy});
                    const int c[4] = {ix, iy, ox, oy};
                    CHECK(b.eval(in, out) == doctest::Approx(at_cell(back, c, 16)).epsilon(1e-6));
                    ++checked;
                }
    CHECK(checked == 6 * 4 * 256);
}

TEST_CASE("noise_reduce: reduce_like gives box means in the shape of another tree") {
    Grid v(4, 4), var(4, 4);
    noisy_peak(v, var, 9);
    Grid u(4, 4);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> uni(0.1f, 0.4f);
    for (std::size_t i = 0; i < u.size(); ++i) u.data()[i] = uni(rng);
    const Grid vcopy = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    REQUIRE(count_leaves(t.tree, 0) > 10);
    REQUIRE(count_leaves(t.tree, 1) > 10);
    // The reducer's own grid gives back its tree exactly.
    CHECK(reduce_like(vcopy, t.tree) == t.tree);
    const TensorTree like = reduce_like(u, t.tree);
    CHECK(like.nodes() == t.tree.nodes());
    REQUIRE(like.values().size() == t.tree.values().size());
    like.for_each_cell([&](const TreeCell& cell) {
        const int n = 16, s = int(std::lround(cell.edge * n));
        int lo[4];
        for (int d = 0; d < 4; ++d) lo[d] = int(std::lround(cell.lo[d] * n));
        double sum = 0;
        for_each_in_box(4, lo, s, [&](const int* c) { sum += u.at(c); });
        CHECK(cell.value == doctest::Approx(sum / std::pow(s, 4)).epsilon(1e-6));
    });
    // A leaf of several values is split into one box per value.
    TensorTree four(4);
    four.nodes().push_back({0, 1});
    four.values().assign(16, 0.0f);
    const TensorTree quarters = reduce_like(u, four);
    const int c[4] = {8, 0, 8, 0};  // value (1, 0, 1, 0) of the 2^4 leaf: index 8 + 2
    double sum = 0;
    for_each_in_box(4, c, 8, [&](const int* k) { sum += u.at(k); });
    CHECK(quarters.values()[10] == doctest::Approx(sum / 4096).epsilon(1e-6));
    CHECK_THROWS_AS(reduce_like(Grid(3, 4), t.tree), std::invalid_argument);
    CHECK_THROWS_AS(reduce_like(Grid(4, 2), TensorTree::from_grid(Grid(4, 3))), std::invalid_argument);
    CHECK_THROWS_AS(reduce_like(u, TensorTree(4)), std::invalid_argument);
}

TEST_CASE("noise_reduce: rank 3 keeps the dead half as zero leaves") {
    Grid v(3, 3), var(3, 3);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = c[1] < 4 ? 1.0f : 3.0f;  // constant in each half of dimension 1
        var.ref(c) = 1e-4f;
    });
    NoiseTree t = reduce_noise_aware(v, var, conf(0));
    // Root children: bit 0 = ix >= 4 (dead), bit 1 = ox >= 4.
    const std::string quad = "    { 1.000000e+00 }\n    { 0.000000e+00 }\n    { 3.000000e+00 }\n    { 0.000000e+00 }\n";
    const std::string expect = "{\n" + quad + quad + "}\n";
    CHECK(encode_tree(t.tree) == expect);
    CHECK(t.zero_values == 4);
    // Four live leaves of 64 cells, |L| var_L = 64 * 1e-4 / 64 each, over 128 cells of 1 and 128 of 3.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(4 * 1e-4) / std::sqrt(128 * 1.0 + 128 * 9.0)).epsilon(1e-6));
    CHECK(decode_tree(encode_tree(t.tree), 3).nodes() == t.tree.nodes());
    // A constant live half does not merge with the dead half here: the root's
    // E_leaf = 512 (2 - 1)^2 - (511/512) 256 + 256/512 = 257 against
    // 4 (-(63/64) 64 + 1) = -248 for the live children (and 0 for the dead ones).
    Grid w(3, 3), wvar(3, 3);
    for (std::size_t i = 0; i < w.size(); ++i) w.data()[i] = 2.0f, wvar.data()[i] = 1.0f;
    const std::string split = "{\n" + std::string("    { 2.000000e+00 }\n    { 0.000000e+00 }\n") +
                              "    { 2.000000e+00 }\n    { 0.000000e+00 }\n    { 2.000000e+00 }\n" +
                              "    { 0.000000e+00 }\n    { 2.000000e+00 }\n    { 0.000000e+00 }\n}\n";
    t = reduce_noise_aware(w, wvar, conf(0));
    CHECK(encode_tree(t.tree) == split);
    // g = 1: one block straddling the dead half.
    Grid s(3, 1), svar(3, 1);
    s.data()[0] = 1, s.data()[1] = 2, s.data()[2] = 3, s.data()[3] = 4;
    for (int i = 0; i < 4; ++i) svar.data()[i] = 1e-6f;
    t = reduce_noise_aware(s, svar, conf(0));
    CHECK(encode_tree(t.tree) ==
          "{ 1.0000000 2.0000000 3.0000000 4.0000000 0.000e+00 0.000e+00 0.000e+00 0.000e+00 }\n");
}

TEST_CASE("noise_reduce: reciprocity averaging of values and variances") {
    // Rank 3: mirror pairs (oy, 3 - oy) are averaged, variances (va + vb)/4, as
    // the cells are read: the grids themselves are left as they are.
    Grid v(3, 2), var(3, 2);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = float(10 + 4 * c[2]);
        var.ref(c) = float(1 + c[2]);
    });
    const Grid v0 = v, var0 = var;
    NoiseReduceConfig k = conf(0);
    k.reciprocity_average = true;
    const NoiseTree t = reduce_noise_aware(v, var, k);
    for (std::size_t i = 0; i < v.size(); ++i) {
        CHECK(v.data()[i] == v0.data()[i]);
        CHECK(var.data()[i] == var0.data()[i]);
    }
    // All live cells average to 16 (e.g. (10 + 22)/2): one value per root child.
    CHECK(encode_tree(t.tree).find("1.600000e+01") != std::string::npos);
    CHECK(t.tree.values().size() == 8);
    // Without averaging: a block of oy 0-1 (values 10 and 14, variances 1 and
    // 2) has E_leaf = 32 - (7/8) 12 + 12/8 = 23 > 12 and keeps its cells; one
    // of oy 2-3 (18 and 22, 3 and 4) has 32 - (7/8) 28 + 28/8 = 11 <= 28 and
    // merges: 2 blocks of 8 values, 2 of one, 4 dead zero leaves.
    CHECK(reduce_noise_aware(v, var, conf(0)).tree.values().size() == 2 * 8 + 2 + 4);
    // Rank 4: the pair (I, O) ~ (rev O, rev I); the self-paired cells stay. The
    // tree equals the tree of grids averaged beforehand (values by
    // reciprocity_average, variances by hand), without averaging.
    Grid r(4, 2), rvar(4, 2);
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> uni(1, 2);
    for (std::size_t i = 0; i < r.size(); ++i) r.data()[i] = uni(rng), rvar.data()[i] = uni(rng);
    Grid ra = r, rva = rvar;
    reciprocity_average(ra);
    const int S = 4;
    for_each_cell(rvar, [&](const int* c) {
        const int p[4] = {S - 1 - c[2], S - 1 - c[3], S - 1 - c[0], S - 1 - c[1]};
        if (p[0] != c[0] || p[1] != c[1] || p[2] != c[2] || p[3] != c[3])
            rva.ref(c) = 0.25f * (rvar.at(c) + rvar.at(p));
    });
    const int self[4] = {3, 2, 0, 1};  // I = (0, 1) = O: (rev I, O) is its own partner
    CHECK(ra.at(self) == r.at(self));
    for (double pen : {0.0, 1.0, -1.0}) {
        NoiseReduceConfig a = conf(0), b = conf(0);
        a.size_penalty = b.size_penalty = pen;
        a.reciprocity_average = true;
        const NoiseTree x = reduce_noise_aware(r, rvar, a), y = reduce_noise_aware(ra, rva, b);
        CHECK(x.tree == y.tree);
        CHECK(x.estimated_rel_error == doctest::Approx(y.estimated_rel_error).epsilon(1e-9));
        CHECK(x.size_penalty == y.size_penalty);
    }
}

TEST_CASE("noise_reduce: bad shapes, tolerances, penalties and values are refused") {
    Grid v(4, 2), var3(3, 2), var4(4, 3), var(4, 2);
    CHECK_THROWS_AS(reduce_noise_aware(v, var3, conf(0)), std::invalid_argument);
    CHECK_THROWS_AS(reduce_noise_aware(v, var4, conf(0)), std::invalid_argument);
    Grid empty;
    CHECK_THROWS_AS(reduce_noise_aware(empty, empty, conf(0)), std::invalid_argument);
    for (double tol : {-0.01, -1.0, std::nan("")}) {
        CAPTURE(tol);
        CHECK_THROWS_AS(reduce_noise_aware(v, var, automatic(tol)), std::invalid_argument);
        NoiseReduceConfig k = conf(1);
        k.tolerance = tol;
        CHECK_THROWS_AS(reduce_noise_aware(v, var, k), std::invalid_argument);
    }
    CHECK_THROWS_AS(reduce_noise_aware(v, var, conf(std::nan(""))), std::invalid_argument);
    // The limits themselves are accepted.
    CHECK_NOTHROW(reduce_noise_aware(v, var, automatic(0)));
    CHECK_NOTHROW(reduce_noise_aware(v, var, conf(0)));
    var.data()[37] = -1.0f;
    try {
        reduce_noise_aware(v, var, conf(0));
        FAIL("no exception");
    } catch (const std::invalid_argument& e) {
        CHECK(std::string(e.what()) == "noise-aware reduction: variance 38 is -1 (must be finite and >= 0)");
    }
    var.data()[37] = std::numeric_limits<float>::infinity();
    CHECK_THROWS_WITH(reduce_noise_aware(v, var, automatic()),
                      "noise-aware reduction: variance 38 is inf (must be finite and >= 0)");
    var.data()[37] = 0.0f;
    v.data()[5] = std::nanf("");
    CHECK_THROWS_WITH(reduce_noise_aware(v, var, conf(0)),
                      "noise-aware reduction: value 6 is nan (must be finite and >= 0)");
}

TEST_CASE("noise_reduce: leaf_rel_rms and estimated_rel_error of an unmerged grid") {
    // Spread far above the noise: no merge at penalty 0; every value is a leaf
    // of one cell, so both errors are sqrt(sum var / sum v^2).
    Grid v(4, 3), var(4, 3);
    std::mt19937 rng(6);
    std::uniform_real_distribution<float> uni(1.0f, 2.0f), small(1e-7f, 1e-6f);
    for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = uni(rng), var.data()[i] = small(rng);
    const double want = std::sqrt(sum_of(var) / sum_squares(v));
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    CHECK(t.leaves == v.size());
    CHECK(count_leaves(t.tree, 1) == v.size() / 16);
    CHECK(t.leaf_rel_rms == doctest::Approx(want).epsilon(1e-9));
    CHECK(t.estimated_rel_error == doctest::Approx(want).epsilon(1e-9));
}

// The root (the one node that spans both halves; at g = 1 the one level-1
// block) never merges: a noisy live half merged with the dead half's zeros
// would read half its value.
TEST_CASE("noise_reduce: rank 3 never merges the live half into the dead half") {
    for (int g : {1, 2, 3}) {
        for (const double s : {1.0, 4.0}) {
            for (const NoiseReduceConfig& k : {conf(0), automatic()}) {
                CAPTURE(g);
                CAPTURE(s);
                CAPTURE(k.size_penalty);
                Grid v(3, g), var(3, g);
                for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = 1.0f, var.data()[i] = float(s);
                const Grid v0 = v;
                const NoiseTree t = reduce_noise_aware(v, var, k);
                int wrong = 0;
                for_each_cell(v0, [&](const int* c) { wrong += at_cell(t.tree, c, v0.res()) != 1.0f; });
                CHECK(wrong == 0);
            }
        }
    }
}
