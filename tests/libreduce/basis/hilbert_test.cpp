#include <doctest/doctest.h>

#include <random>
#include <vector>

#include <libreduce/basis/hilbert.h>

using namespace bsdf;

TEST_CASE("hilbert: Moore's order for 1 and 2 bits (tensor-tree.md 9.1)") {
    const std::vector<std::pair<int, int>> b1 = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (std::uint64_t h = 0; h < 4; ++h) {
        std::uint32_t x, y;
        hilbert_point(h, 1, x, y);
        CHECK(int(x) == b1[h].first);
        CHECK(int(y) == b1[h].second);
    }
    const std::vector<std::pair<int, int>> b2 = {{0, 0}, {0, 1}, {1, 1}, {1, 0}, {2, 0}, {3, 0}, {3, 1}, {2, 1},
                                                 {2, 2}, {3, 2}, {3, 3}, {2, 3}, {1, 3}, {1, 2}, {0, 2}, {0, 3}};
    for (std::uint64_t h = 0; h < 16; ++h) {
        std::uint32_t x, y;
        hilbert_point(h, 2, x, y);
        CHECK(int(x) == b2[h].first);
        CHECK(int(y) == b2[h].second);
        CHECK(hilbert_index(x, y, 2) == h);
    }
}

TEST_CASE("hilbert: round trip and nesting across depths") {
    std::mt19937_64 rng(3);
    for (int k = 0; k < 2000; ++k) {
        const std::uint32_t x = std::uint32_t(rng()), y = std::uint32_t(rng());
        const std::uint64_t h = hilbert_index(x, y, 32);
        std::uint32_t X, Y;
        hilbert_point(h, 32, X, Y);
        CHECK(X == x);
        CHECK(Y == y);
        // 16-bit index of the coarse cell = the top 32 bits of the 32-bit one.
        CHECK(hilbert_index(x >> 16, y >> 16, 16) == (h >> 32));
    }
}
