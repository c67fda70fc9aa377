#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include <libgen/trace/rng.h>

using namespace bsdf;

TEST_CASE("rng: a stream is a pure function of its key") {
    Rng a = Rng::for_item(7, 0, 12, 345), b = Rng::for_item(7, 0, 12, 345);
    for (int i = 0; i < 100; ++i) CHECK(a.next_u64() == b.next_u64());
    // Any word of the key changes the stream.
    std::set<std::uint64_t> first;
    first.insert(Rng::for_item(7, 0, 12, 345).next_u64());
    first.insert(Rng::for_item(8, 0, 12, 345).next_u64());
    first.insert(Rng::for_item(7, 1, 12, 345).next_u64());
    first.insert(Rng::for_item(7, 0, 13, 345).next_u64());
    first.insert(Rng::for_item(7, 0, 12, 346).next_u64());
    CHECK(first.size() == 5);
}

TEST_CASE("rng: uniform numbers lie in [0,1) with the right mean and variance") {
    // Consecutive photon streams (the way the sampler uses them), 4 numbers each.
    double sum = 0, sum2 = 0;
    const int n = 200000;
    for (int k = 0; k < n / 4; ++k) {
        Rng r = Rng::for_item(1, 0, 0, std::uint64_t(k));
        for (int i = 0; i < 4; ++i) {
            const double u = r.uniform();
            REQUIRE(u >= 0.0);
            REQUIRE(u < 1.0);
            sum += u;
            sum2 += u * u;
        }
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    CHECK(std::fabs(mean - 0.5) < 4 * std::sqrt(1.0 / 12 / n));
    CHECK(std::fabs(var - 1.0 / 12) < 1e-3);
}

TEST_CASE("rng: below(n) is uniform over [0,n)") {
    Rng r(42);
    int counts[7] = {};
    const int n = 70000;
    for (int i = 0; i < n; ++i) {
        const auto v = r.below(7);
        REQUIRE(v < 7);
        ++counts[v];
    }
    double chi2 = 0;
    for (int c : counts) chi2 += (c - n / 7.0) * (c - n / 7.0) / (n / 7.0);
    CHECK(chi2 < 22.5);  // 6 degrees of freedom, p = 0.001
}
