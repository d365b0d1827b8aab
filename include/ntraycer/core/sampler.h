#pragma once
/// Sample generators for the path tracer. Both give a stream of floats in [0, 1) determined by
/// (seed, pixel, sample index) alone, so images do not depend on the thread count.
///  - IndependentSampler: PCG32, every number independent.
///  - SobolSampler (the default): the 4D Sobol sequence with hash-based nested uniform (Owen)
///    scrambling of both the index and the values, padded: dimensions 0-3, 4-7, ... use
///    independently scrambled copies (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT
///    9(4)); even and odd sample indices come from two independent scrambles.
#include <immintrin.h>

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

/// Tables for an index given bit-reversed, with the four dimensions side by side:
/// lanes[b][v][d] is the XOR of the reversed direction numbers rv[d][31 - j] of every bit j =
/// 8 b + k set in v, so four 16-byte loads, one per byte of reverse_bits(index), give the four
/// dimensions' reverse_bits(sobol(index, d)) at once (16 KiB). Taking the index reversed saves the
/// bit reversal that ends the index's nested uniform scramble.
struct LaneTables {
    alignas(16) uint32_t lanes[4][256][4];
    constexpr LaneTables() : lanes{} {
        Directions dirs;
        for (int b = 0; b < 4; ++b)
            for (int v = 0; v < 256; ++v)
                for (int d = 0; d < 4; ++d) {
                    uint32_t x = 0;
                    for (int k = 0; k < 8; ++k)
                        if (v & (1 << k)) x ^= dirs.rv[d][31 - (8 * b + k)];
                    lanes[b][v][d] = x;
                }
    }
};
inline constexpr LaneTables kLaneTables{};

/// The four values of a padded group: for dimension d, reverse_bits(laine_karras(
/// reverse_bits(sobol(index, d)), seed ^ 0x9e3779b9 (d + 1))) >> 8, scaled to [0, 1), from
/// reversed_index = reverse_bits(index), computed in four SIMD lanes (the same integer
/// operations, so the same bits as one at a time).
inline void sobol_group(uint32_t reversed_index, uint32_t seed, float out[4]) {
    const auto& t = kLaneTables.lanes;
    auto row = [&](int b) {
        return _mm_load_si128(
            reinterpret_cast<const __m128i*>(t[b][(reversed_index >> (8 * b)) & 0xFFu]));
    };
    __m128i x = _mm_xor_si128(_mm_xor_si128(row(0), row(1)), _mm_xor_si128(row(2), row(3)));
    // laine_karras per lane
    const __m128i k = _mm_setr_epi32(int(0x9e3779b9u), int(0x9e3779b9u * 2u), int(0x9e3779b9u * 3u),
                                     int(0x9e3779b9u * 4u));
    x = _mm_add_epi32(x, _mm_xor_si128(_mm_set1_epi32(int(seed)), k));
    x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(int(0x6c50b47cu))));
    x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(int(0xb82f1e52u))));
    x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(int(0xc7afe638u))));
    x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(int(0x8d22f6e6u))));
    // reverse_bits per lane: each byte's bits through two nibble tables, then the bytes
    const __m128i nib = _mm_set1_epi8(0x0F);
    const __m128i rev_lo =
        _mm_setr_epi8(0x00, char(0x80), 0x40, char(0xC0), 0x20, char(0xA0), 0x60, char(0xE0), 0x10,
                      char(0x90), 0x50, char(0xD0), 0x30, char(0xB0), 0x70, char(0xF0));
    const __m128i rev_hi = _mm_setr_epi8(0x0, 0x8, 0x4, 0xC, 0x2, 0xA, 0x6, 0xE, 0x1, 0x9, 0x5, 0xD,
                                         0x3, 0xB, 0x7, 0xF);
    x = _mm_or_si128(_mm_shuffle_epi8(rev_lo, _mm_and_si128(x, nib)),
                     _mm_shuffle_epi8(rev_hi, _mm_and_si128(_mm_srli_epi16(x, 4), nib)));
    x = _mm_shuffle_epi8(x, _mm_setr_epi8(3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12));
    // 24 bits to a float in [0, 1): exact
    _mm_storeu_ps(out, _mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(x, 8)), _mm_set1_ps(0x1p-24f)));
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
          reversed_index_(sobol_detail::reverse_bits(index >> 1)) {}
    /// Next dimension's value in [0, 1).
    float next_float() {
        using namespace sobol_detail;
        const uint32_t d = dim_ & 3u;
        if (d == 0) {
            // One 64-bit hash per group of four dimensions: low half shuffles the index, high
            // half seeds the four value scrambles (dimension d's seed is the high half ^
            // 0x9e3779b9 (d + 1), mixed by the scramble itself). The four values are computed
            // together: nested_uniform_scramble(sobol(i, d)) without the first bit reversal.
            // nested_uniform_scramble(index) = reverse_bits(laine_karras(reversed index)): the
            // tables take it reversed.
            const uint64_t h = mix64(pixel_seed_ + (dim_ >> 2));
            sobol_group(laine_karras(reversed_index_, uint32_t(h)), uint32_t(h >> 32), group_);
        }
        ++dim_;
        return group_[d];
    }

private:
    uint64_t pixel_seed_;
    uint32_t reversed_index_;  ///< reverse_bits of the index within its half
    uint32_t dim_ = 0;
    float group_[4] = {};
};

}  // namespace ntraycer
