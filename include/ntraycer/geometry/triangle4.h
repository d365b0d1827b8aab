#pragma once
/// Four triangles against one ray in SSE: the watertight test of watertight.h with the same
/// operations in the same order on four lanes, so every lane computes the bits the scalar test
/// computes (builds without FMA contraction, the default x86-64-v2 target). Where a lane's edge
/// function comes out exactly 0 (the scalar test then recomputes it in double), the whole group
/// goes to the scalar test instead, so results stay those of the scalar loop in every case.
#include <immintrin.h>

#include <algorithm>

#include <type_traits>

#include "ntraycer/geometry/triangle.h"

namespace ntraycer {

/// Result of a group test.
struct Hit4 {
    int lane = -1;  ///< the hit's lane, -1 for none
    float t = 0.f, b1 = 0.f, b2 = 0.f;
};

#define NT_ROWS_INLINE __attribute__((always_inline))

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

/// The first slot of a run of n triangles (tested in groups of one block each) placed after
/// slot `next_free` in blocks of four: the next free slot, unless the run would then take more
/// group tests than ceil(n / 4), which it takes from a block's lane 0; else the next block's
/// lane 0. A run of one never pads, a run of n pads by at most n - 1 slots, so the slots never
/// reach twice the triangles (1M-triangle meshes: 4 % padding).
inline size_t triangle_run_start(size_t next_free, size_t n) {
    return (next_free % 4 + n + 3) / 4 > (n + 3) / 4 ? (next_free + 3) / 4 * 4 : next_free;
}

/// The lane mask of the slots [s, next) of one block (1 to 4 slots, s and next - 1 in the same
/// block).
inline int block_lanes(uint32_t s, uint32_t next) { return int(((1u << (next - s)) - 1u) << (s & 3u)); }

/// The scalar test of the lanes in `live` of tri[0..4) one by one, with the group test's
/// result: the fallback for a group with an edge function exactly 0. Out of line: it is rare,
/// and inlined into each of the group test's copies (three axis orders, closest and any hit,
/// per caller) it made them compile slowly.
template <bool AnyHit>
[[gnu::noinline]] Hit4 intersect_triangles4_scalar(const Triangle* const* tri, int live, const ShearedRay& sr,
                                                   const Ray& ray) {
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
[[gnu::noinline]] Hit4 intersect_block_scalar(const TriangleBlock& b, int live, const ShearedRay& sr,
                                              const Ray& ray) {
    Triangle t[4];
    const Triangle* p[4];
    for (int l = 0; l < 4; ++l) {
        t[l] = b.triangle(l);
        p[l] = &t[l];
    }
    return intersect_triangles4_scalar<AnyHit>(p, live, sr, ray);
}

/// Calls fn(KX, KY, KZ) with KZ = sr.kz and KX, KY the next two axes in cyclic order, as
/// compile-time constants (std::integral_constant). With the axes known, a row of a given axis
/// is a register: picked at run time, the twelve transposed rows went through the stack and
/// the ray's origin and axes were reloaded at every group (callgrind, 1M triangles, incoherent
/// rays: 57 of the group test's 224 instructions, with the table of pointers it read them from).
/// Where the ray's sr.kx and sr.ky are these two swapped (a negative direction along kz), the
/// test works in the cyclic order all the same, with the matching shears (sx_cyclic,
/// sy_cyclic): every sheared x becomes the y and back, so each edge function comes out exactly
/// negated (p.y q.x - p.x q.y = -(p.x q.y - p.y q.x) in IEEE arithmetic), and so does det and
/// t's numerator; the sign test is symmetric, and t = tt / det and the barycentrics v / det,
/// w / det are the same bits (the error bound, which is not symmetric, swaps its x and y back).
/// Three cases instead of six, with the scalar fallback out of line, keep the compile time down
/// (clang's sanitizer build of renderer.cpp: 14 s before the dispatch, 42 s with six cases and
/// the fallback inline, 19 s now).
template <typename Fn>
[[gnu::always_inline]] inline auto with_ray_axes(const ShearedRay& sr, Fn&& fn) {
    using I0 = std::integral_constant<int, 0>;
    using I1 = std::integral_constant<int, 1>;
    using I2 = std::integral_constant<int, 2>;
    switch (sr.kz) {
        case 0: return fn(I1{}, I2{}, I0{});
        case 1: return fn(I2{}, I0{}, I1{});
        default: return fn(I0{}, I1{}, I2{});
    }
}

/// The group test from the transposed vertex coordinates: rows(k, a) is the register of vertex
/// k's axis-a coordinates of the four lanes, `live` the mask of lanes to test, and fallback()
/// the scalar test of those lanes (taken when an edge function is exactly 0). KX, KY, KZ are
/// the axes with_ray_axes gives.
template <bool AnyHit, int KX, int KY, int KZ, typename Rows, typename Fallback>
[[gnu::always_inline]] inline Hit4 intersect_triangles4_rows(Rows&& rows, Fallback&& fallback, int live,
                                                             const ShearedRay& sr, const Ray& ray) {
    Hit4 out;
    const __m128 ox = _mm_set1_ps(sr.o[KX]), oy = _mm_set1_ps(sr.o[KY]), oz = _mm_set1_ps(sr.o[KZ]);
    const __m128 sx = _mm_set1_ps(sr.sx_cyclic), sy = _mm_set1_ps(sr.sy_cyclic);
    __m128 X[3], Y[3], Z[3];
    for (int k = 0; k < 3; ++k) {
        // ShearedRay::project: ax - sx * az, ay - sy * az, az.
        const __m128 ax = _mm_sub_ps(rows(k, KX), ox), ay = _mm_sub_ps(rows(k, KY), oy),
                     az = _mm_sub_ps(rows(k, KZ), oz);
        X[k] = _mm_sub_ps(ax, _mm_mul_ps(sx, az));
        Y[k] = _mm_sub_ps(ay, _mm_mul_ps(sy, az));
        Z[k] = az;
    }
    // edge_function(p, q) = p.x * q.y - p.y * q.x; u = e(c, b), v = e(a, c), w = e(b, a).
    auto edge = [](__m128 px, __m128 py, __m128 qx, __m128 qy) {
        return _mm_sub_ps(_mm_mul_ps(px, qy), _mm_mul_ps(py, qx));
    };
    const __m128 u = edge(X[2], Y[2], X[1], Y[1]);
    const __m128 vv = edge(X[0], Y[0], X[2], Y[2]);
    const __m128 w = edge(X[1], Y[1], X[0], Y[0]);
    const __m128 zero = _mm_setzero_ps();
    const int zero_edge = _mm_movemask_ps(_mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(vv, zero)),
                                                    _mm_cmpeq_ps(w, zero))) & live;
    if (zero_edge) return fallback();  // rare: exactly on an edge's line; decided in double
    // The scalar test's sign test (a miss when some edge function is < 0 and another > 0) from
    // the sign bits: with no edge function 0 (handled above), that is the three signs differing.
    // A NaN edge function (which compares neither < 0 nor > 0, so the scalar test lets it
    // through) may fail here instead, where the scalar test rejects it at det: the same miss.
    const int su = _mm_movemask_ps(u), sv = _mm_movemask_ps(vv), sw = _mm_movemask_ps(w);
    int mask = ~((su ^ sv) | (su ^ sw)) & live;
    if (!mask) return out;
    const __m128 det = _mm_add_ps(_mm_add_ps(u, vv), w);
    // det != 0 and finite: |det| < inf (false for NaN).
    const __m128 absdet = _mm_andnot_ps(_mm_set1_ps(-0.f), det);
    mask &= _mm_movemask_ps(_mm_and_ps(_mm_cmpneq_ps(det, zero), _mm_cmplt_ps(absdet, _mm_set1_ps(kInfinity))));
    if (!mask) return out;
    const __m128 tt = _mm_mul_ps(_mm_set1_ps(sr.sz),
                                 _mm_add_ps(_mm_add_ps(_mm_mul_ps(u, Z[0]), _mm_mul_ps(vv, Z[1])),
                                            _mm_mul_ps(w, Z[2])));
    const __m128 inv = _mm_div_ps(_mm_set1_ps(1.f), det);
    const __m128 t = _mm_mul_ps(tt, inv);
    mask &= _mm_movemask_ps(_mm_and_ps(_mm_cmpgt_ps(t, _mm_set1_ps(ray.tmin)),
                                       _mm_cmple_ps(t, _mm_set1_ps(ray.tmax))));
    if (!mask) return out;
    {  // watertight_t_error, the same operations in the same order per lane
        const __m128 sign = _mm_set1_ps(-0.f);
        auto abs = [&](__m128 x) { return _mm_andnot_ps(sign, x); };
        auto max3 = [&](__m128 a, __m128 b, __m128 c) {
            return _mm_max_ps(_mm_max_ps(abs(a), abs(b)), abs(c));
        };
        const __m128 g2 = _mm_set1_ps(gamma_bound(2)), g3 = _mm_set1_ps(gamma_bound(3)),
                     g5 = _mm_set1_ps(gamma_bound(5));
        __m128 mx = max3(X[0], X[1], X[2]), my = max3(Y[0], Y[1], Y[2]);
        // The bound is not symmetric in x and y (its products and sums round in a given
        // order): computed with the ray's own x and y, as the scalar test does.
        if (sr.swapped) std::swap(mx, my);
        const __m128 mz = _mm_mul_ps(max3(Z[0], Z[1], Z[2]), abs(_mm_set1_ps(sr.sz)));
        const __m128 me = max3(u, vv, w);
        const __m128 dz = _mm_mul_ps(g3, mz);
        const __m128 dx = _mm_mul_ps(g5, _mm_add_ps(mx, mz)), dy = _mm_mul_ps(g5, _mm_add_ps(my, mz));
        const __m128 de = _mm_mul_ps(
            _mm_set1_ps(2.f),
            _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(g2, mx), my), _mm_mul_ps(dy, mx)),
                       _mm_mul_ps(dx, my)));
        const __m128 err = _mm_mul_ps(
            _mm_mul_ps(_mm_set1_ps(3.f),
                       _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(g3, me), mz), _mm_mul_ps(de, mz)),
                                  _mm_mul_ps(dz, me))),
            abs(inv));
        mask &= _mm_movemask_ps(_mm_cmpgt_ps(t, err));
        if (!mask) return out;
    }
    alignas(16) float ts[4], b1s[4], b2s[4];
    _mm_store_ps(ts, t);
    _mm_store_ps(b1s, _mm_mul_ps(vv, inv));
    _mm_store_ps(b2s, _mm_mul_ps(w, inv));
    for (int l = 0; l < 4; ++l) {
        if (!((mask >> l) & 1)) continue;
        if (out.lane < 0 || ts[l] <= out.t) out = {l, ts[l], b1s[l], b2s[l]};
        if constexpr (AnyHit) return out;
    }
    return out;
}

/// Closest hit among tri[0..n) (1 <= n <= 4) in (ray.tmin, ray.tmax], with the scalar loop's
/// choice among equal distances (the later triangle wins, as `t <= tmax` accepts it). With
/// AnyHit, any hit is returned. tri(l) gives lane l's triangle.
template <bool AnyHit, typename Tri>
[[gnu::always_inline]] inline Hit4 intersect_triangles4_by(Tri&& tri, int n, const ShearedRay& sr, const Ray& ray) {
    if (!sr.valid) return Hit4{};
    return with_ray_axes(sr, [&](auto KX, auto KY, auto KZ) NT_ROWS_INLINE {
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
        return intersect_triangles4_rows<AnyHit, decltype(KX)::value, decltype(KY)::value, decltype(KZ)::value>(
            [&](int k, int a) NT_ROWS_INLINE { return P[k][a]; },
            [&]() NT_ROWS_INLINE {
                const Triangle* t[4];
                for (int l = 0; l < 4; ++l) t[l] = &tri(l < n ? l : n - 1);
                return intersect_triangles4_scalar<AnyHit>(t, (1 << n) - 1, sr, ray);
            },
            (1 << n) - 1, sr, ray);
    });
}

/// The group test of tri[0..n), any four triangles.
template <bool AnyHit = false>
[[gnu::always_inline]] inline Hit4 intersect_triangles4(const Triangle* const tri[4], int n,
                                                        const ShearedRay& sr, const Ray& ray) {
    return intersect_triangles4_by<AnyHit>([&](int l) NT_ROWS_INLINE -> const Triangle& { return *tri[l]; }, n,
                                           sr, ray);
}

/// The group test of the consecutive triangles first[0..n): as above, without a table of
/// pointers.
template <bool AnyHit = false>
[[gnu::always_inline]] inline Hit4 intersect_triangles4(const Triangle* first, int n, const ShearedRay& sr,
                                                        const Ray& ray) {
    return intersect_triangles4_by<AnyHit>([&](int l) NT_ROWS_INLINE -> const Triangle& { return first[l]; }, n,
                                           sr, ray);
}

/// The same test on the lanes in `live` of a block (lane l of the result is the block's lane).
template <bool AnyHit = false>
[[gnu::always_inline]] inline Hit4 intersect_triangle_block(const TriangleBlock& b, int live, const ShearedRay& sr,
                                                            const Ray& ray) {
    if (!sr.valid) return Hit4{};
    return with_ray_axes(sr, [&](auto KX, auto KY, auto KZ) NT_ROWS_INLINE {
        return intersect_triangles4_rows<AnyHit, decltype(KX)::value, decltype(KY)::value, decltype(KZ)::value>(
            [&](int k, int a) NT_ROWS_INLINE { return _mm_load_ps(b.v[k][a]); },
            [&]() NT_ROWS_INLINE { return intersect_block_scalar<AnyHit>(b, live, sr, ray); }, live, sr, ray);
    });
}

/// The triangles of the consecutive slots [s0, s1) of `blocks` (slot i: lane i % 4 of block
/// i / 4), tested a block at a time: on_hit(h4, base) is called for each block whose test hits
/// (h4 its closest lane, base the block's first slot), so a closest-hit caller shrinks
/// ray.tmax there; with AnyHit, the first hit ends the test. Returns whether any block hit.
template <bool AnyHit = false, typename OnHit>
[[gnu::always_inline]] inline bool intersect_triangle_slots(const TriangleBlock* blocks, uint32_t s0, uint32_t s1,
                                                            const ShearedRay& sr, const Ray& ray, OnHit&& on_hit) {
    bool any = false;
    for (uint32_t s = s0; s < s1;) {
        const uint32_t base = s & ~3u, next = std::min(s1, base + 4);
        const Hit4 h4 = intersect_triangle_block<AnyHit>(blocks[base >> 2], block_lanes(s, next), sr, ray);
        if (h4.lane >= 0) {
            on_hit(h4, base);
            any = true;
            if constexpr (AnyHit) return true;
        }
        s = next;
    }
    return any;
}

#undef NT_ROWS_INLINE

}  // namespace ntraycer
