#pragma once
/// PCG32 random numbers and hashing, so every sample's stream depends only on
/// (pixel, sample index, seed) and never on the thread that draws it.
#include <cstdint>

namespace ntraycer {

/// 64-bit mix (splitmix64 finaliser); good avalanche, used to derive stream seeds.
inline constexpr uint64_t mix64(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
}

/// Hash of three integers into one 64-bit value.
inline constexpr uint64_t hash3(uint64_t a, uint64_t b, uint64_t c) {
    return mix64(a ^ mix64(b ^ mix64(c + 0x9e3779b97f4a7c15ull)));
}

/// PCG32 (O'Neill 2014), XSH-RR output; state and stream are 64-bit.
class Rng {
public:
    /// Stream determined by (seed, stream); different streams are independent.
    explicit Rng(uint64_t seed = 0, uint64_t stream = 0) {
        inc_ = (stream << 1u) | 1u;
        state_ = 0;
        next_u32();
        state_ += seed;
        next_u32();
    }
    /// Uniform 32-bit integer.
    uint32_t next_u32() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
    }
    /// Uniform float in [0, 1): 24 random mantissa bits.
    float next_float() { return float(next_u32() >> 8) * 0x1p-24f; }

private:
    uint64_t state_;
    uint64_t inc_;
};

}  // namespace ntraycer
