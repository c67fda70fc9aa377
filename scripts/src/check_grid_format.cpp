// Compares format_grid_value (tree_text.h) with printf for every float in
// [lo, hi) - by default every float of [0.001, 10), the range printed as "%.7f" -
// and a sample of the "%.3e" range. Prints the count checked and the mismatches
// (none expected); exit status 1 on any mismatch. Run by scripts/check-number-format.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <tbb/parallel_reduce.h>
#include <tbb/blocked_range.h>

#include <libreduce/tree/tree_text.h>

namespace {

std::uint32_t bits(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}
float from_bits(std::uint32_t u) {
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

// Mismatches among the floats with bit patterns [a, b).
long check(std::uint32_t a, std::uint32_t b) {
    long bad = 0;
    char mine[64], ref[64];
    for (std::uint32_t u = a; u < b; ++u) {
        const float v = from_bits(u);
        char* e = bsdf::format_grid_value(mine, mine + sizeof mine, v);
        *e = '\0';
        std::snprintf(ref, sizeof ref, (double(v) >= 0.001 && double(v) < 10.0) ? "%.7f" : "%.3e", double(v));
        if (std::strcmp(mine, ref) != 0) {
            if (bad < 5) std::printf("mismatch: %.9g -> '%s', printf '%s'\n", double(v), mine, ref);
            ++bad;
        }
    }
    return bad;
}

}  // namespace

int main(int argc, char** argv) {
    const float lo = argc > 1 ? std::strtof(argv[1], nullptr) : 0.001f;
    const float hi = argc > 2 ? std::strtof(argv[2], nullptr) : 10.0f;
    const std::uint32_t a = bits(lo), b = bits(hi);
    const long bad = tbb::parallel_reduce(
        tbb::blocked_range<std::uint32_t>(a, b, 1 << 16), 0L,
        [](const tbb::blocked_range<std::uint32_t>& r, long n) { return n + check(r.begin(), r.end()); },
        [](long x, long y) { return x + y; });
    // "%.3e" range: every 4099th float of [1e-30, 0.001) and [10, 1e30).
    long bad_e = 0, n_e = 0;
    for (const auto& [x, y] : {std::pair<float, float>{1e-30f, 0.001f}, {10.0f, 1e30f}})
        for (std::uint32_t u = bits(x); u < bits(y); u += 4099, ++n_e) bad_e += check(u, u + 1);
    std::printf("%%.7f range [%g, %g): %u floats, %ld mismatches\n", double(lo), double(hi), b - a, bad);
    std::printf("%%.3e range sample: %ld floats, %ld mismatches\n", n_e, bad_e);
    return bad + bad_e ? 1 : 0;
}
