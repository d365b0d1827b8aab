#pragma once
/// The stages of the binary BVH build, each testable on its own (Bvh::build runs them per node):
///  1. binning: every primitive of a node into one of kBins bins per axis by its centroid (Bins);
///  2. split search: the cheapest SAH split between bins (find_split);
///  3. partition: the primitives reordered to the split's sides, each side's bounds gathered on
///     the way (partition), or a median split where no SAH split is usable (median_split);
///  4. the recursion over the two children (bvh_build.cpp), and then the collapse into the
///     8-wide tree traversal uses (bvh_collapse.cpp).
/// Boxes are two SSE registers; every operation on them is ordered so that a bound comes out
/// with the same bits as Aabb::extend gives it.
#include <immintrin.h>

#include <cstdint>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/math.h"
#include "ntraycer/core/ray.h"

namespace ntraycer::bvh_build {

inline constexpr int kBins = 32;  ///< bins per axis

/// A primitive's box: two SSE registers (lane 3 unused), so a box is two aligned loads and its
/// centroid one add and one multiply.
struct alignas(32) BuildBox {
    __m128 lo, hi;
};

/// Centroid as Aabb::center computes it: 0.5 * (lo + hi).
NT_ALWAYS_INLINE inline __m128 centroid(const BuildBox& b) {
    return _mm_mul_ps(_mm_set1_ps(0.5f), _mm_add_ps(b.lo, b.hi));
}

/// Lanes 0-2 of v.
inline Vec3 to_vec3(__m128 v) {
    alignas(16) float f[4];
    _mm_store_ps(f, v);
    return Vec3(f[0], f[1], f[2]);
}

/// Aabb::half_area of (lo, hi) with the same operations in the same order (so the same bits).
NT_ALWAYS_INLINE inline float half_area(__m128 lo, __m128 hi) {
    // max(0, d) as glm::max(d, 0): returns d unless d < 0.
    const __m128 e = _mm_max_ps(_mm_setzero_ps(), _mm_sub_ps(hi, lo));
    const float ex = _mm_cvtss_f32(e), ey = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 0x55)),
                ez = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 0xAA));
    return ex * ey + ey * ez + ez * ex;
}

/// Box and centroid bounds of a set of primitives.
struct Bounds {
    __m128 lo = _mm_set1_ps(kInfinity), hi = _mm_set1_ps(-kInfinity);
    __m128 clo = _mm_set1_ps(kInfinity), chi = _mm_set1_ps(-kInfinity);
    /// Adds a box and its centroid. Operand order as glm::min(lo, p) / glm::max(hi, p): the same
    /// bits as Aabb::extend.
    NT_ALWAYS_INLINE void add(const BuildBox& b, __m128 c) {
        lo = _mm_min_ps(b.lo, lo);
        hi = _mm_max_ps(b.hi, hi);
        clo = _mm_min_ps(c, clo);
        chi = _mm_max_ps(c, chi);
    }
    /// add(b, c) where `skip` is all zeros, nothing where it is all ones, without a branch: a
    /// value OR all-ones bits is NaN, and min / max return their second operand (the bound) on
    /// NaN; the operand order is add's, so the same bits.
    NT_ALWAYS_INLINE void add_unless(const BuildBox& b, __m128 c, __m128 skip) {
        lo = _mm_min_ps(_mm_or_ps(b.lo, skip), lo);
        hi = _mm_max_ps(_mm_or_ps(b.hi, skip), hi);
        clo = _mm_min_ps(_mm_or_ps(c, skip), clo);
        chi = _mm_max_ps(_mm_or_ps(c, skip), chi);
    }
    /// Adds bounds gathered over primitives that come after these.
    void merge(const Bounds& later) {
        lo = _mm_min_ps(later.lo, lo);
        hi = _mm_max_ps(later.hi, hi);
        clo = _mm_min_ps(later.clo, clo);
        chi = _mm_max_ps(later.chi, chi);
    }
};

/// How a node's centroids map to bins: bin = (c - lo) x scale per axis, clamped to the bins.
/// An axis whose centroid extent is zero, or so small (denormal) that its scale is infinite,
/// is binned (bin_of is safe for inf and NaN) but never split (axis_ok).
struct BinFrame {
    __m128 lo;        ///< the centroid bounds' low corner
    __m128 scale;     ///< kBins / extent per axis, 0 on an axis that is not ok
    bool axis_ok[3];  ///< the axis can be split
    /// The frame of centroid bounds [clo, clo + ext].
    static BinFrame of(const Vec3& clo, const Vec3& ext);
};

/// A centroid's bin on each axis: (c - lo) x scale, clamped to [0, kBins - 1] by max(f, 0) (which
/// maps NaN and negatives to 0: _mm_max_ps returns its second operand on NaN) and min(., 31),
/// then truncated. The binning and the partition both use it, so they agree on every primitive.
NT_ALWAYS_INLINE inline __m128i bin_of(__m128 c, const BinFrame& f) {
    const __m128 x = _mm_mul_ps(_mm_sub_ps(c, f.lo), f.scale);
    return _mm_cvttps_epi32(
        _mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), _mm_set1_ps(float(kBins - 1))));
}

/// Stage 1. The bins of one node on all three axes: per bin the bounds of the boxes whose
/// centroids fall in it, and their count. Every bin is initialised (clear), then each primitive
/// updated in its bin on each axis without a branch (add); which bins are used comes from the
/// counts after.
struct alignas(32) Bins {
    BuildBox box[3 * kBins];                ///< bin (axis, b) is box[axis * kBins + b]
    alignas(16) uint32_t count[3 * kBins];  ///< primitives per bin

    /// Every bin empty.
    void clear();
    /// Bins cleared.
    static Bins empty() {
        Bins b;
        b.clear();
        return b;
    }
    /// Bins primitives ord[begin, end) (boxes pb), each into its bin on every axis.
    NT_ALWAYS_INLINE void add(const BuildBox* pb, const uint32_t* ord, uint32_t begin, uint32_t end,
                              const BinFrame& f) {
        const __m128i axis_base = _mm_setr_epi32(0, kBins, 2 * kBins, 0);
        for (uint32_t i = begin; i < end; ++i) {
            const BuildBox& b = pb[ord[i]];
            const __m128i k = _mm_add_epi32(bin_of(centroid(b), f), axis_base);
            const int j[3] = {_mm_cvtsi128_si32(k), _mm_extract_epi32(k, 1),
                              _mm_extract_epi32(k, 2)};
            for (int a = 0; a < 3; ++a) {
                box[j[a]].lo = _mm_min_ps(b.lo, box[j[a]].lo);
                box[j[a]].hi = _mm_max_ps(b.hi, box[j[a]].hi);
                count[j[a]]++;
            }
        }
    }
    /// Adds the bins of the primitives that come after these (the same bits as binning them
    /// here in order: on equal values, +0 against -0, min and max keep this side's, as add
    /// keeps the bin's earlier value).
    void merge(const Bins& later);
};

/// The SAH cost of a leaf of n primitives: its number of leaf-test groups, ceil(n / block), with
/// a shift instead of the division when block is a power of two (the split search evaluates it
/// at every candidate).
struct LeafCost {
    uint32_t block = 1;  ///< primitives tested together
    int shift = 0;       ///< log2(block) if a power of two, else -1
    explicit LeafCost(uint32_t b)
        : block(b), shift(b > 0 && (b & (b - 1)) == 0 ? __builtin_ctz(b) : -1) {}
    float operator()(uint32_t n) const {
        return shift >= 0 ? float((n + block - 1) >> shift) : float((n + block - 1) / block);
    }
};

/// A split between bins: primitives in bins 0..bin of `axis` go left.
struct Split {
    float cost = kInfinity;  ///< sum over both sides of half area x leaf cost (not normalised)
    int axis = -1;           ///< -1: no split (every axis has at most one used bin, or none is ok)
    int bin = -1;            ///< last bin of the left side
};

/// Stage 2. The cheapest split between used bins on the ok axes; on equal costs the first in
/// (axis, bin) order. A candidate after an empty bin has the same sides as the one after the
/// last used bin before it, so only used bins are candidates.
Split find_split(const Bins& bins, const BinFrame& f, const LeafCost& leaf_cost);

/// Stage 3. Reorders ord[begin, end) so that the primitives left of `split` come first, in
/// std::partition's order (libstdc++'s bidirectional one), and gathers each side's box and
/// centroid bounds on the way. Returns mid, the first primitive of the right side; the left
/// side's size comes from the bins.
uint32_t partition(const BuildBox* pb, uint32_t* ord, uint32_t begin, uint32_t end,
                   const Bins& bins, const BinFrame& f, const Split& split, Bounds& left,
                   Bounds& right);

/// Stage 3, the fallback: ord[begin, end) split at its middle along the largest centroid axis
/// (std::nth_element), each side's bounds gathered. Returns mid.
uint32_t median_split(const BuildBox* pb, uint32_t* ord, uint32_t begin, uint32_t end,
                      const Vec3& clo, const Vec3& ext, Bounds& left, Bounds& right);

}  // namespace ntraycer::bvh_build
