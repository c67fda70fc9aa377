// Per-photon random numbers. Every photon owns a stream derived from
// (seed, run, incident cell, photon index) alone, never from the thread that traces
// it, so that 1 and N threads trace the same paths (style.md "Deterministic parallel
// work"; pbrt-v4 IndependentSampler::StartPixelSample).
//
// The generator is SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom
// number generators", OOPSLA 2014): a Weyl sequence passed through a 64-bit
// finaliser. The key is hashed through the same finaliser, one word at a time, so
// neighbouring keys give unrelated streams.
#pragma once

#include <cstdint>

namespace bsdf {

inline constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// Hash of a key of up to four words (order matters).
inline constexpr std::uint64_t hash_key(std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
                                        std::uint64_t d = 0) {
    std::uint64_t h = splitmix64_mix(a + 0x9e3779b97f4a7c15ull);
    h = splitmix64_mix(h ^ (b + 0x632be59bd9b4e019ull));
    h = splitmix64_mix(h ^ (c + 0x85157af5ull));
    h = splitmix64_mix(h ^ (d + 0x2545f4914f6cdd1dull));
    return h;
}

// The top 53 bits of a 64-bit word as a double in [0, 1) (never 1).
inline constexpr double u64_to_unit(std::uint64_t x) { return double(x >> 11) * 0x1.0p-53; }

// Steps of the R2 low-discrepancy sequence (Roberts 2018: a Kronecker sequence
// with the plastic number g, steps 1/g and 1/g^2) in 64-bit fixed point, where
// frac(k*a + s) is exact modular arithmetic.
inline constexpr std::uint64_t kR2Step1 = 0xc13fa9a902a6328full;  // 2^64 / g
inline constexpr std::uint64_t kR2Step2 = 0x91e10da5c79e7b1cull;  // 2^64 / g^2

class Rng {
public:
    constexpr explicit Rng(std::uint64_t state = 0) : state_(state) {}
    // The stream of one photon (or of any other work item).
    static constexpr Rng for_item(std::uint64_t seed, std::uint64_t run, std::uint64_t cell, std::uint64_t index) {
        return Rng(hash_key(seed, run, cell, index));
    }

    constexpr std::uint64_t next_u64() {
        state_ += 0x9e3779b97f4a7c15ull;
        return splitmix64_mix(state_);
    }
    // Uniform in [0, 1) with 53 random bits (never 1).
    constexpr double uniform() { return u64_to_unit(next_u64()); }
    // Uniform integer in [0, n) (Lemire's multiply-shift; the tiny bias of 2^-32
    // for n < 2^32 is irrelevant for shuffling strata).
    constexpr std::uint32_t below(std::uint32_t n) {
        return std::uint32_t(((next_u64() >> 32) * std::uint64_t(n)) >> 32);
    }

private:
    std::uint64_t state_;
};

}  // namespace bsdf
