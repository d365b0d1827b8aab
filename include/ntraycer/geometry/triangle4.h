#pragma once
/// Four triangles against one ray in SSE, or eight (two blocks) in AVX2: the watertight test of
/// watertight.h with the same operations in the same order on every lane, so every lane computes
/// the bits the scalar test computes (builds without FMA contraction, the default x86-64-v2
/// target). Where a lane's edge function comes out exactly 0 (the scalar test then recomputes it
/// in double), the whole group goes to the scalar test instead, so results stay those of the
/// scalar loop in every case.
#include <immintrin.h>

#include <algorithm>
#include <type_traits>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/simd.h"
#include "ntraycer/geometry/triangle.h"

namespace ntraycer {

/// Result of a group test.
struct Hit4 {
    int lane = -1;  ///< the hit's lane (0-3; 0-7 from the eight-wide test), -1 for none
    float t = 0.f, b1 = 0.f, b2 = 0.f;
};

/// Four triangles in one 192-byte block, three cache lines: the vertex coordinates
/// pre-transposed, v[vertex][axis][lane], so the group test loads its twelve rows without
/// shuffles, then the renderer's per-triangle indices (Triangle's material, light, shading).
/// Lanes a leaf does not use are padding (copies of a used lane, never reported).
struct alignas(64) TriangleBlock {
    float v[3][3][4];
    uint32_t material[4];
    int32_t light[4];
    int32_t shading[4];

    /// Lane l as a Triangle.
    Triangle triangle(int l) const {
        Triangle t;
        t.p0 = Vec3(v[0][0][l], v[0][1][l], v[0][2][l]);
        t.p1 = Vec3(v[1][0][l], v[1][1][l], v[1][2][l]);
        t.p2 = Vec3(v[2][0][l], v[2][1][l], v[2][2][l]);
        t.material = material[l];
        t.light = light[l];
        t.shading = shading[l];
        return t;
    }
    /// Stores t in lane l.
    void set(int l, const Triangle& t) {
        const Vec3* p[3] = {&t.p0, &t.p1, &t.p2};
        for (int k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a) v[k][a][l] = (&p[k]->x)[a];
        material[l] = t.material;
        light[l] = t.light;
        shading[l] = t.shading;
    }
    /// Fills the lanes outside `used` (a non-empty lane mask) with copies of its first lane:
    /// padding with finite coordinates, which the group test never reports.
    void pad(int used) {
        const int src = __builtin_ctz(unsigned(used));
        for (int l = 0; l < 4; ++l)
            if (!((used >> l) & 1)) set(l, triangle(src));
    }
};
static_assert(sizeof(TriangleBlock) == 192, "TriangleBlock is three cache lines");

/// Vertex k's row of the axis at byte offset `axis_bytes` (axis * 16) of block b.
NT_ALWAYS_INLINE inline const float* block_row(const TriangleBlock& b, int k, uint32_t axis_bytes) {
    return reinterpret_cast<const float*>(reinterpret_cast<const char*>(b.v[k]) + axis_bytes);
}

/// The first slot of a run of n triangles (tested in groups of one block each) placed after
/// slot `next_free` in blocks of four: the next free slot, unless the run would then take more
/// group tests than ceil(n / 4), which it takes from a block's lane 0; else the next block's
/// lane 0. A run of one never pads, a run of n pads by at most n - 1 slots, so the slots never
/// reach twice the triangles.
inline size_t triangle_run_start(size_t next_free, size_t n) {
    return (next_free % 4 + n + 3) / 4 > (n + 3) / 4 ? (next_free + 3) / 4 * 4 : next_free;
}

/// The lane mask of the slots [s, next) of one block (1 to 4 slots, s and next - 1 in the same
/// block), or of two consecutive blocks (up to 8 slots; bits 4-7 are the second block's lanes).
inline int block_lanes(uint32_t s, uint32_t next) {
    return int(((1u << (next - s)) - 1u) << (s & 3u));
}

/// The scalar test of the lanes in `live` of tri[0..4) one by one, with the group test's
/// result: the fallback for a group with an edge function exactly 0. Out of line: it is rare,
/// and inlined into each of the group test's copies (three axis orders, closest and any hit,
/// per caller) it made them compile slowly.
template <bool AnyHit>
[[gnu::noinline]] Hit4 intersect_triangles4_scalar(const Triangle* const* tri, int live,
                                                   const ShearedRay& sr, const Ray& ray) {
    Hit4 out;
    for (int l = 0; l < 4; ++l) {
        if (!((live >> l) & 1)) continue;
        float t, b1, b2;
        if (intersect_watertight(tri[l]->p0, tri[l]->p1, tri[l]->p2, sr, ray, t, b1, b2) &&
            (out.lane < 0 || t <= out.t)) {
            out = {l, t, b1, b2};
            if constexpr (AnyHit) return out;
        }
    }
    return out;
}

/// The same fallback for the lanes in `live` of a block.
template <bool AnyHit>
[[gnu::noinline]] Hit4 intersect_block_scalar(const TriangleBlock& b, int live,
                                              const ShearedRay& sr, const Ray& ray) {
    Triangle t[4];
    const Triangle* p[4];
    for (int l = 0; l < 4; ++l) {
        t[l] = b.triangle(l);
        p[l] = &t[l];
    }
    return intersect_triangles4_scalar<AnyHit>(p, live, sr, ray);
}

/// Calls fn(KX, KY, KZ) with KZ = sr.kz() and KX, KY the next two axes in cyclic order, as
/// compile-time constants (std::integral_constant). With the axes known, a row of a given axis
/// is a register; picked at run time, the twelve transposed rows would go through the stack and
/// the ray's origin and axes be reloaded at every group.
/// Where the ray's sr.kx() and sr.ky() are these two swapped (a negative direction along kz), the
/// test works in the cyclic order all the same, with the matching shears (sx_cyclic,
/// sy_cyclic): every sheared x becomes the y and back, so each edge function comes out exactly
/// negated (p.y q.x - p.x q.y = -(p.x q.y - p.y q.x) in IEEE arithmetic), and so does det and
/// t's numerator; the sign test is symmetric, and t = tt / det and the barycentrics v / det,
/// w / det are the same bits (the error bound, which is not symmetric, swaps its x and y back).
/// Three cases instead of six, with the scalar fallback out of line, keep the compile time down.
/// Only the test of Triangle records (intersect_triangles4_by), whose rows are registers after
/// the transpose, dispatches here: blocks, whose rows are in memory, load them at the ray's byte
/// offsets (ShearedRay::row_bytes) in the same cyclic order, with no branch on kz (a coin toss
/// on incoherent rays).
template <typename Fn>
NT_ALWAYS_INLINE inline auto with_ray_axes(const ShearedRay& sr, Fn&& fn) {
    using I0 = std::integral_constant<int, 0>;
    using I1 = std::integral_constant<int, 1>;
    using I2 = std::integral_constant<int, 2>;
    switch (sr.kz()) {
        case 0:
            return fn(I1{}, I2{}, I0{});
        case 1:
            return fn(I2{}, I0{}, I1{});
        default:
            return fn(I0{}, I1{}, I2{});
    }
}

// The group test from transposed vertex rows: intersect_triangles4_rows (SSE, four lanes) and
// intersect_triangles8_rows (AVX2, eight lanes), one body (triangle_rows.inc) instantiated twice
// with the register type and intrinsic prefix as macro parameters. This is the one body written
// so: it is vector code from end to end, and GCC and clang compile AVX2 intrinsics only inside a
// function that carries the AVX2 target attribute, which a template cannot take from its
// parameters; wrappers per instruction set would pass vector values across functions compiled
// for different sets, whose calling conventions differ. (The traversal's instruction-set part
// is small enough to be a function of its own, so the traversal is a template: bvh_traverse.h.)
#define NT_ROWS_FN intersect_triangles4_rows
#define NT_ROWS_ATTR NT_ALWAYS_INLINE inline
#define NT_ROWS_LAMBDA NT_ALWAYS_INLINE
#define NT_ROWS_W 4
#define NT_V __m128
#define NT_OP(name) _mm_##name
#define NT_CMP_EQ(a, b) _mm_cmpeq_ps(a, b)
#define NT_CMP_NEQ(a, b) _mm_cmpneq_ps(a, b)
#define NT_CMP_LT(a, b) _mm_cmplt_ps(a, b)
#define NT_CMP_LE(a, b) _mm_cmple_ps(a, b)
#define NT_CMP_GT(a, b) _mm_cmpgt_ps(a, b)
#include "ntraycer/geometry/triangle_rows.inc"
#define NT_ROWS_FN intersect_triangles8_rows
#define NT_ROWS_ATTR NT_ALWAYS_INLINE NT_TARGET_AVX2 inline
#define NT_ROWS_LAMBDA NT_ALWAYS_INLINE NT_TARGET_AVX2
#define NT_ROWS_W 8
#define NT_V __m256
#define NT_OP(name) _mm256_##name
#define NT_CMP_EQ(a, b) _mm256_cmp_ps(a, b, _CMP_EQ_OQ)
#define NT_CMP_NEQ(a, b) _mm256_cmp_ps(a, b, _CMP_NEQ_UQ)
#define NT_CMP_LT(a, b) _mm256_cmp_ps(a, b, _CMP_LT_OQ)
#define NT_CMP_LE(a, b) _mm256_cmp_ps(a, b, _CMP_LE_OQ)
#define NT_CMP_GT(a, b) _mm256_cmp_ps(a, b, _CMP_GT_OQ)
#include "ntraycer/geometry/triangle_rows.inc"

/// Closest hit among tri[0..n) (1 <= n <= 4) in (ray.tmin, ray.tmax], with the scalar loop's
/// choice among equal distances (the later triangle wins, as `t <= tmax` accepts it). With
/// AnyHit, any hit is returned. tri(l) gives lane l's triangle.
template <bool AnyHit, typename Tri>
NT_ALWAYS_INLINE inline Hit4 intersect_triangles4_by(Tri&& tri, int n, const ShearedRay& sr,
                                                     const Ray& ray) {
    if (!sr.valid) return Hit4{};
    return with_ray_axes(sr, [&](auto KX, auto KY, auto KZ) NT_ALWAYS_INLINE {
        // Rows (x, y, z, next float) of each vertex, transposed to x, y, z registers; missing
        // lanes repeat the last triangle and are masked off.
        __m128 v[3][4];
        for (int l = 0; l < 4; ++l) {
            const Triangle& t = tri(l < n ? l : n - 1);
            v[0][l] = _mm_loadu_ps(&t.p0.x);
            v[1][l] = _mm_loadu_ps(&t.p1.x);
            v[2][l] = _mm_loadu_ps(&t.p2.x);
        }
        __m128 P[3][4];  // P[vertex][axis]
        for (int k = 0; k < 3; ++k) {
            __m128 r0 = v[k][0], r1 = v[k][1], r2 = v[k][2], r3 = v[k][3];
            _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
            P[k][0] = r0;
            P[k][1] = r1;
            P[k][2] = r2;
        }
        return intersect_triangles4_rows<AnyHit, decltype(KX)::value, decltype(KY)::value,
                                         decltype(KZ)::value>(
            [&](int k, int a) NT_ALWAYS_INLINE { return P[k][a]; },
            [&]() NT_ALWAYS_INLINE {
                const Triangle* t[4];
                for (int l = 0; l < 4; ++l) t[l] = &tri(l < n ? l : n - 1);
                return intersect_triangles4_scalar<AnyHit>(t, (1 << n) - 1, sr, ray);
            },
            (1 << n) - 1, sr, ray);
    });
}

/// The group test of tri[0..n), any four triangles.
template <bool AnyHit = false>
NT_ALWAYS_INLINE inline Hit4 intersect_triangles4(const Triangle* const tri[4], int n,
                                                  const ShearedRay& sr, const Ray& ray) {
    return intersect_triangles4_by<AnyHit>(
        [&](int l) NT_ALWAYS_INLINE -> const Triangle& { return *tri[l]; }, n, sr, ray);
}

/// The group test of the consecutive triangles first[0..n): as above, without a table of
/// pointers.
template <bool AnyHit = false>
NT_ALWAYS_INLINE inline Hit4 intersect_triangles4(const Triangle* first, int n,
                                                  const ShearedRay& sr, const Ray& ray) {
    return intersect_triangles4_by<AnyHit>(
        [&](int l) NT_ALWAYS_INLINE -> const Triangle& { return first[l]; }, n, sr, ray);
}

/// The same test on the lanes in `live` of a block (lane l of the result is the block's lane).
template <bool AnyHit = false>
NT_ALWAYS_INLINE inline Hit4 intersect_triangle_block(const TriangleBlock& b, int live,
                                                      const ShearedRay& sr, const Ray& ray) {
    if (!sr.valid) return Hit4{};
    // The rows of the ray's axes at their byte offsets (sr.row_bytes): no branch on sr.kz().
    return intersect_triangles4_rows<AnyHit, -1, -1, -1>(
        [&](int k, int a)
            NT_ALWAYS_INLINE { return _mm_load_ps(block_row(b, k, sr.row_bytes[a])); },
        [&]() NT_ALWAYS_INLINE { return intersect_block_scalar<AnyHit>(b, live, sr, ray); }, live,
        sr, ray);
}

/// The triangles of the consecutive slots [s0, s1) of `blocks` (slot i: lane i % 4 of block
/// i / 4), tested a block at a time: on_hit(h4, base) is called for each block whose test hits
/// (h4 its closest lane, base the block's first slot), so a closest-hit caller shrinks
/// ray.tmax there; with AnyHit, the first hit ends the test. Returns whether any block hit.
/// This is the baseline's loop; the AVX2 overload below takes runs over two blocks at once.
template <bool AnyHit = false, typename OnHit>
NT_ALWAYS_INLINE inline bool intersect_triangle_slots(SimdSse, const TriangleBlock* blocks,
                                                      uint32_t s0, uint32_t s1,
                                                      const ShearedRay& sr, const Ray& ray,
                                                      OnHit&& on_hit) {
    bool any = false;
    for (uint32_t s = s0; s < s1;) {
        const uint32_t base = s & ~3u, next = std::min(s1, base + 4);
        const Hit4 h4 =
            intersect_triangle_block<AnyHit>(blocks[base >> 2], block_lanes(s, next), sr, ray);
        if (h4.lane >= 0) {
            on_hit(h4, base);
            any = true;
            if constexpr (AnyHit) return true;
        }
        s = next;
    }
    return any;
}

/// The eight-wide test of the lanes in `live` (bit l: lane l % 4 of block b[l / 4]) of the two
/// consecutive blocks b[0], b[1]: the same result as testing b[0], then b[1] with the four-wide
/// test (lane l of the result is bit l of `live`; equal distances: the later lane wins). Where an
/// edge function is exactly 0 in a live lane, both blocks go to the scalar test.
template <bool AnyHit = false>
NT_ALWAYS_INLINE NT_TARGET_AVX2 inline Hit4 intersect_triangle_blocks8(const TriangleBlock* b,
                                                                       int live,
                                                                       const ShearedRay& sr,
                                                                       const Ray& ray) {
    if (!sr.valid) return Hit4{};
    // Each row: lanes 0-3 from b[0], 4-7 from b[1] (a load and a load-insert), at the ray's
    // axes' byte offsets.
    auto rows = [b, &sr](int k, int a) NT_ALWAYS_INLINE NT_TARGET_AVX2 {
        const uint32_t off = sr.row_bytes[a];
        return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(block_row(b[0], k, off))),
                                    _mm_load_ps(block_row(b[1], k, off)), 1);
    };
    auto fallback = [&]() NT_ALWAYS_INLINE {
        const Hit4 h0 =
            (live & 15) ? intersect_block_scalar<AnyHit>(b[0], live & 15, sr, ray) : Hit4{};
        if (AnyHit && h0.lane >= 0) return h0;
        Hit4 h1 = (live >> 4) ? intersect_block_scalar<AnyHit>(b[1], live >> 4, sr, ray) : Hit4{};
        if (h1.lane < 0 || (h0.lane >= 0 && h1.t > h0.t)) return h0;
        h1.lane += 4;
        return h1;
    };
    return intersect_triangles8_rows<AnyHit, -1, -1, -1>(rows, fallback, live, sr, ray);
}

/// intersect_triangle_slots with AVX2: a run that reaches into the next block takes both blocks
/// in one eight-wide test (on_hit's h4.lane is then 0-7 from base), a run within one block the
/// four-wide test. The same hits as the four-wide loop. Not always_inline: a caller compiled
/// without AVX2 (a leaf callback) could not inline it; Bvh::traverse_avx2, which is flattened,
/// inlines it.
template <bool AnyHit = false, typename OnHit>
NT_TARGET_AVX2 inline bool intersect_triangle_slots(SimdAvx2, const TriangleBlock* blocks,
                                                    uint32_t s0, uint32_t s1, const ShearedRay& sr,
                                                    const Ray& ray, OnHit&& on_hit) {
    bool any = false;
    for (uint32_t s = s0; s < s1;) {
        const uint32_t base = s & ~3u;
        uint32_t next;
        Hit4 h4;
        if (s1 > base + 4) {
            next = std::min(s1, base + 8);
            h4 = intersect_triangle_blocks8<AnyHit>(blocks + (base >> 2), block_lanes(s, next), sr,
                                                    ray);
        } else {
            next = s1;
            h4 = intersect_triangle_block<AnyHit>(blocks[base >> 2], block_lanes(s, next), sr, ray);
        }
        if (h4.lane >= 0) {
            on_hit(h4, base);
            any = true;
            if constexpr (AnyHit) return true;
        }
        s = next;
    }
    return any;
}

}  // namespace ntraycer
