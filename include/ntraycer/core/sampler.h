#pragma once
/// Sample generators for the path tracer. Both give a stream of floats in [0, 1) determined by
/// (seed, pixel, sample index) alone, so images do not depend on the thread count.
///  - IndependentSampler: PCG32, every number independent.
///  - SobolSampler (the default): the 4D Sobol sequence with hash-based nested uniform (Owen)
///    scrambling of both the index and the values, padded: dimensions 0-3, 4-7, ... use
///    independently scrambled copies (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT
///    9(4)); even and odd sample indices come from two independent scrambles.
#include <array>
#include <cstdint>

#include "ntraycer/core/rng.h"

namespace ntraycer {

/// Independent random samples (PCG32).
class IndependentSampler {
public:
    /// Stream of sample `index` of `pixel`.
    IndependentSampler(uint64_t seed, uint64_t pixel, uint32_t index)
        : rng_(hash3(seed, pixel, index)) {}
    /// Next number in [0, 1).
    float next_float() { return rng_.next_float(); }

private:
    Rng rng_;
};

namespace sobol_detail {

/// 32-bit bit reversal.
constexpr uint32_t reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
    x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
    return (x >> 16) | (x << 16);
}

/// Direction numbers of the first four Sobol dimensions (van der Corput, then Joe-Kuo's
/// new-joe-kuo-6.21201 entries d = 2, 3, 4), 32 bits each.
struct Directions {
    uint32_t v[4][32];
    uint32_t rv[4][32];  ///< bit-reversed, so a value comes out already reversed for scrambling
    constexpr Directions() : v{}, rv{} {
        for (int i = 0; i < 32; ++i) v[0][i] = 1u << (31 - i);
        const int s[3] = {1, 2, 3}, a[3] = {0, 1, 1};
        const uint32_t m[3][3] = {{1, 0, 0}, {1, 3, 0}, {1, 3, 1}};
        for (int d = 0; d < 3; ++d) {
            uint32_t* dv = v[d + 1];
            for (int i = 0; i < s[d]; ++i) dv[i] = m[d][i] << (31 - i);
            for (int i = s[d]; i < 32; ++i) {
                uint32_t x = dv[i - s[d]] ^ (dv[i - s[d]] >> s[d]);
                for (int k = 1; k < s[d]; ++k)
                    if ((a[d] >> (s[d] - 1 - k)) & 1) x ^= dv[i - k];
                dv[i] = x;
            }
        }
        for (int d = 0; d < 4; ++d)
            for (int i = 0; i < 32; ++i) rv[d][i] = reverse_bits(v[d][i]);
    }
};
inline constexpr Directions kDirections{};

/// Burley's Laine-Karras-style hash: a random permutation that only mixes bits upward.
inline uint32_t laine_karras(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

/// Nested uniform scrambling (Owen) of a 32-bit fixed-point value.
inline uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
    return reverse_bits(laine_karras(reverse_bits(x), seed));
}

/// Sobol value of `index` in dimension d (0..3).
inline uint32_t sobol(uint32_t index, int d) {
    uint32_t x = 0;
    for (; index; index &= index - 1) x ^= kDirections.v[d][__builtin_ctz(index)];
    return x;
}

/// For each dimension and byte position, the XOR of the reversed direction numbers selected by
/// every byte value, so a 32-bit index costs four lookups (16 KiB in all).
struct ByteTables {
    uint32_t t[4][4][256];
    constexpr ByteTables() : t{} {
        Directions dirs;
        for (int d = 0; d < 4; ++d)
            for (int b = 0; b < 4; ++b)
                for (int v = 0; v < 256; ++v) {
                    uint32_t x = 0;
                    for (int bit = 0; bit < 8; ++bit)
                        if (v & (1 << bit)) x ^= dirs.rv[d][8 * b + bit];
                    t[d][b][v] = x;
                }
    }
};
inline constexpr ByteTables kByteTables{};

/// reverse_bits(sobol(index, d)), computed directly.
inline uint32_t sobol_reversed(uint32_t index, int d) {
    const auto& t = kByteTables.t[d];
    return t[0][index & 0xFFu] ^ t[1][(index >> 8) & 0xFFu] ^ t[2][(index >> 16) & 0xFFu] ^
           t[3][index >> 24];
}

}  // namespace sobol_detail

/// Owen-scrambled, padded 4D Sobol samples, in two independently scrambled halves: the even
/// sample indices 0, 2, 4, ... of a pixel are points 0, 1, 2, ... of one scrambled sequence, the
/// odd ones of another. A film's half-buffers (even and odd samples) are then two independent
/// randomised quasi-Monte Carlo estimates, so their difference estimates the error honestly
/// (one sequence split by parity would give correlated halves).
class SobolSampler {
public:
    /// Stream of sample `index` of `pixel`.
    SobolSampler(uint64_t seed, uint64_t pixel, uint32_t index)
        : pixel_seed_(mix64(seed ^ mix64(pixel + 0x632be59bd9b4e019ull) ^
                            (index & 1u ? 0xd1b54a32d192ed03ull : 0ull))),
          index_(index >> 1) {}
    /// Next dimension's value in [0, 1).
    float next_float() {
        using namespace sobol_detail;
        const uint32_t group = dim_ >> 2, d = dim_ & 3u;
        if (d == 0) {
            // One 64-bit hash per group of four dimensions: low half shuffles the index, high
            // half seeds the four value scrambles.
            const uint64_t h = mix64(pixel_seed_ + group);
            shuffled_ = nested_uniform_scramble(index_, uint32_t(h));
            value_seed_ = uint32_t(h >> 32);
        }
        ++dim_;
        const uint32_t dim_seed =
            value_seed_ ^ (0x9e3779b9u * (d + 1));  // mixed by the scramble itself
        // nested_uniform_scramble(sobol(i, d)) without the first bit reversal.
        uint32_t v = reverse_bits(laine_karras(sobol_reversed(shuffled_, int(d)), dim_seed));
        return float(v >> 8) * 0x1p-24f;
    }

private:
    uint64_t pixel_seed_;
    uint32_t index_;
    uint32_t dim_ = 0;
    uint32_t shuffled_ = 0;
    uint32_t value_seed_ = 0;
};

}  // namespace ntraycer
