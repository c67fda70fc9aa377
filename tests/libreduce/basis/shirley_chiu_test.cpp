#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include <libreduce/basis/shirley_chiu.h>

using namespace bsdf;

// Test vectors of the reference build, spec/tensor-tree.md §2.
TEST_CASE("shirley_chiu: reference test vectors") {
    struct Case { Point2 in, out; };
    const Case s2d[] = {{{0.1, 0.7}, {-0.7391036260, 0.3061467459}},
                        {{0.9, 0.2}, {0.6651756898, -0.4444561864}},
                        {{0.25, 0.25}, {-0.3535533906, -0.3535533906}},
                        {{0.75, 0.6}, {0.4755282581, 0.1545084972}}};
    for (const Case& c : s2d) {
        const Point2 d = square_to_disk(c.in);
        CHECK(d.x == doctest::Approx(c.out.x).epsilon(1e-9));
        CHECK(d.y == doctest::Approx(c.out.y).epsilon(1e-9));
    }
    const Case d2s[] = {{{0.3, -0.4}, {0.7048327647, 0.2500000000}},
                        {{-0.5, 0.1}, {0.2450490243, 0.5640772960}},
                        {{0, 0.9}, {0.5, 0.95}},
                        {{-0.2, -0.7}, {0.3710175173, 0.1359945055}}};
    for (const Case& c : d2s) {
        const Point2 s = disk_to_square(c.in);
        CHECK(s.x == doctest::Approx(c.out.x).epsilon(1e-9));
        CHECK(s.y == doctest::Approx(c.out.y).epsilon(1e-9));
    }
}

TEST_CASE("shirley_chiu: round trip on random points and grid corners") {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 20000; ++k) {
        const Point2 s{u(rng), u(rng)};
        const Point2 b = disk_to_square(square_to_disk(s));
        CHECK(std::abs(b.x - s.x) < 1e-12);
        CHECK(std::abs(b.y - s.y) < 1e-12);
    }
    for (int i = 0; i <= 16; ++i)
        for (int j = 0; j <= 16; ++j) {
            const Point2 s{i / 16.0, j / 16.0};
            const Point2 b = disk_to_square(square_to_disk(s));
            CHECK(std::abs(b.x - s.x) < 1e-12);
            CHECK(std::abs(b.y - s.y) < 1e-12);
        }
}

TEST_CASE("shirley_chiu: orientation and symmetries") {
    // +sx runs along +X, +sy along +Y; no swap.
    CHECK(square_to_disk({1.0, 0.5}).x == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(square_to_disk({0.5, 1.0}).y == doctest::Approx(1.0).epsilon(1e-12));
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(-0.7, 0.7);
    for (int k = 0; k < 1000; ++k) {
        const Point2 d{u(rng), u(rng)};
        const Point2 s = disk_to_square(d), r = disk_to_square({-d.x, -d.y}), m = disk_to_square({d.x, -d.y});
        CHECK(r.x == doctest::Approx(1 - s.x).epsilon(1e-12));
        CHECK(r.y == doctest::Approx(1 - s.y).epsilon(1e-12));
        CHECK(m.x == doctest::Approx(s.x).epsilon(1e-12));
        CHECK(m.y == doctest::Approx(1 - s.y).epsilon(1e-12));
    }
    // A unit horizontal vector lands just outside [0,1] (the radius scale).
    const Point2 edge = disk_to_square({1.0, 0.0});
    CHECK(edge.x > 1.0);
    CHECK(edge.x < 1.0 + 1e-12);
}

TEST_CASE("shirley_chiu: area preservation (equal projected solid angle of cells)") {
    // The Jacobian determinant of square -> disk is pi (times the radius scale
    // squared) everywhere: a cell of an n x n grid covers pi/n^2 of the disk.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.001, 0.999);
    const double h = 1e-6;
    for (int k = 0; k < 2000; ++k) {
        const Point2 s{u(rng), u(rng)};
        // Skip points on the region diagonals where the map is not differentiable.
        if (std::abs(std::abs(2 * s.x - 1) - std::abs(2 * s.y - 1)) < 1e-4) continue;
        const Point2 a = square_to_disk({s.x + h, s.y}), b = square_to_disk({s.x - h, s.y});
        const Point2 c = square_to_disk({s.x, s.y + h}), d = square_to_disk({s.x, s.y - h});
        const double j = ((a.x - b.x) * (c.y - d.y) - (a.y - b.y) * (c.x - d.x)) / (4 * h * h);
        CHECK(j == doctest::Approx(kPi).epsilon(1e-5));
    }
    // Monte Carlo over the disk: uniform disk points fall equally into the cells.
    const int n = 8;
    std::vector<int> count(n * n, 0);
    std::uniform_real_distribution<double> v(-1, 1);
    int total = 0;
    while (total < 256000) {
        const Point2 d{v(rng), v(rng)};
        if (d.x * d.x + d.y * d.y >= 1) continue;
        const Point2 s = disk_to_square(d);
        const int i = std::min(n - 1, int(s.x * n)), jj = std::min(n - 1, int(s.y * n));
        ++count[i * n + jj];
        ++total;
    }
    double chi2 = 0;
    const double expect = total / double(n * n);
    for (int c : count) chi2 += (c - expect) * (c - expect) / expect;
    CHECK(chi2 < 120.0);  // 63 degrees of freedom: p < 1e-5 beyond this
}
