#include <libreduce/basis/hilbert.h>

#include <utility>

namespace bsdf {

namespace {

// One quadrant step of the textbook curve: rotate/flip the sub-square.
inline void rotate(std::uint64_t n, std::uint64_t& x, std::uint64_t& y, std::uint64_t rx, std::uint64_t ry) {
    if (ry == 0) {
        if (rx == 1) {
            x = n - 1 - x;
            y = n - 1 - y;
        }
        std::swap(x, y);
    }
}

}  // namespace

std::uint64_t hilbert_index(std::uint32_t px, std::uint32_t py, int bits) {
    // Textbook xy2d on the swapped point (Moore's convention).
    std::uint64_t x = py, y = px;
    const std::uint64_t mask = bits >= 32 ? 0xffffffffull : ((1ull << bits) - 1);
    std::uint64_t d = 0;
    for (std::uint64_t s = 1ull << (bits - 1); s > 0; s >>= 1) {
        const std::uint64_t rx = (x & s) ? 1 : 0;
        const std::uint64_t ry = (y & s) ? 1 : 0;
        d += s * s * ((3 * rx) ^ ry);
        rotate(s, x, y, rx, ry);
        x &= mask;
        y &= mask;
    }
    return d;
}

void hilbert_point(std::uint64_t h, int bits, std::uint32_t& px, std::uint32_t& py) {
    std::uint64_t x = 0, y = 0, t = h;
    const std::uint64_t n = 1ull << bits;  // bits <= 32
    for (std::uint64_t s = 1; s < n; s <<= 1) {
        const std::uint64_t rx = 1 & (t / 2);
        const std::uint64_t ry = 1 & (t ^ rx);
        rotate(s, x, y, rx, ry);
        x += s * rx;
        y += s * ry;
        t /= 4;
    }
    px = std::uint32_t(y);
    py = std::uint32_t(x);
}

}  // namespace bsdf
