#pragma once
/// Quad (parallelogram origin + s*u + t*v, s,t in [0,1]): intersection, surface point, sampling.
#include <immintrin.h>

#include <algorithm>
#include <array>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/hit.h"
#include "ntraycer/geometry/watertight.h"

namespace ntraycer {

/// World-space parallelogram; front side is normalize(u x v).
struct Quad {
    Vec3 origin, u, v;      ///< corner and edge vectors
    uint32_t material = 0;  ///< material index
    int32_t light = -1;     ///< light index, -1 if not emissive

    /// The corners A = origin, B = origin + u, C = origin + u + v, D = origin + v, as every
    /// test forms them (the same sums, so the scalar and four-lane tests, and neighbouring
    /// quads, see the same floats).
    std::array<Vec3, 4> corners() const { return {origin, origin + u, origin + u + v, origin + v}; }
    /// Bounding box.
    Aabb bounds() const {
        Aabb b;
        for (const Vec3& p : corners()) b.extend(p);
        return b;
    }
    /// Surface area |u x v|.
    float area() const { return glm::length(glm::cross(u, v)); }
    /// Unit geometric normal.
    Vec3 normal() const { return glm::normalize(glm::cross(u, v)); }

    /// Hit in (ray.tmin, ray.tmax] with (hit.u, hit.v) = (s, t). Watertight: the sheared-ray
    /// edge functions of Woop et al. are evaluated for the four edges (each edge is computed from
    /// its two corners only, so neighbouring quads agree), then t and (s, t) come from the half
    /// (o, o+u, o+u+v) or (o, o+u+v, o+v) that holds the point.
    bool intersect(const Ray& ray, Hit& hit) const { return intersect(ShearedRay(ray), ray, hit); }
    /// The same with the ray's shear computed once per ray (traversal).
    NT_ALWAYS_INLINE bool intersect(const ShearedRay& sr, const Ray& ray, Hit& hit) const {
        if (!sr.valid) return false;
        const std::array<Vec3, 4> p = corners();
        const Vec3 a = sr.project(p[0]), b = sr.project(p[1]), c = sr.project(p[2]),
                   d = sr.project(p[3]);
        // Edge functions of A-B, B-C, C-D, D-A.
        const float e1 = edge_function(b, a), e2 = edge_function(c, b), e3 = edge_function(d, c),
                    e4 = edge_function(a, d);
        // The sign test without short-circuit branches (| and & on the comparisons): with them
        // it is the largest source of mispredictions in renders of scenes made of quads.
        const bool neg = (e1 < 0.f) | (e2 < 0.f) | (e3 < 0.f) | (e4 < 0.f);
        const bool pos = (e1 > 0.f) | (e2 > 0.f) | (e3 > 0.f) | (e4 > 0.f);
        if (neg & pos) return false;
        return hit_inside(a, b, c, d, e1, e2, e3, e4, pos, sr, ray, hit);
    }

    /// The rest of the test for a ray inside all four edges (or on them): the diagonal A-C's
    /// edge function picks the half (o, o+u, o+u+v) or (o, o+u+v, o+v) that holds the point, and
    /// t and (s, t) come from it. Shared by intersect and the four-lane intersect_quad.
    NT_ALWAYS_INLINE static bool hit_inside(const Vec3& a, const Vec3& b, const Vec3& c,
                                            const Vec3& d, float e1, float e2, float e3, float e4,
                                            bool pos, const ShearedRay& sr, const Ray& ray,
                                            Hit& hit) {
        const float diag = edge_function(a, c);
        float t, s_out, t_out, t_err;
        const float sz = std::abs(sr.sz());
        if (pos ? diag >= 0.f : diag <= 0.f) {  // half A, B, C: weights e2 (A), diag (B), e1 (C)
            float det = e1 + e2 + diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = sr.sz() * (e2 * a.z + diag * b.z + e1 * c.z) * inv;
            s_out = (diag + e1) * inv;
            t_out = e1 * inv;
            t_err = watertight_t_error(max_abs3(a.x, b.x, c.x), max_abs3(a.y, b.y, c.y),
                                       max_abs3(a.z, b.z, c.z) * sz, max_abs3(e2, diag, e1), inv);
        } else {  // half A, C, D: weights e3 (A), e4 (C), -diag (D)
            float det = e3 + e4 - diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = sr.sz() * (e3 * a.z + e4 * c.z - diag * d.z) * inv;
            s_out = e4 * inv;
            t_out = (e4 - diag) * inv;
            t_err = watertight_t_error(max_abs3(a.x, c.x, d.x), max_abs3(a.y, c.y, d.y),
                                       max_abs3(a.z, c.z, d.z) * sz, max_abs3(e3, e4, diag), inv);
        }
        // t_err: a t this close to 0 may be the surface the ray starts on (watertight.h).
        if (!(t > ray.tmin && t <= ray.tmax) || t <= t_err) return false;
        hit.t = t;
        hit.u = std::clamp(s_out, 0.f, 1.f);
        hit.v = std::clamp(t_out, 0.f, 1.f);
        return true;
    }

    /// Position at (s, t).
    Vec3 point(float s, float t) const { return origin + s * u + t * v; }
    /// Error bound of point(s, t).
    Vec3 point_error(float s, float t) const {
        return gamma_bound(5) * (abs3(origin) + abs3(s * u) + abs3(t * v));
    }
    /// Uniformly distributed point (and its error bound); pdf per area = 1/area.
    Vec3 sample_area(Vec2 s, Vec3* err = nullptr) const {
        if (err) *err = point_error(s.x, s.y);
        return point(s.x, s.y);
    }
};

/// A quad's corners (Quad::corners) as rows of x, y and z over the four corners: the four-lane
/// test projects them at once.
struct alignas(16) QuadCorners {
    float row[3][4];  ///< row[axis][corner], corners A, B, C, D (axis a at byte a * 16:
                      ///< ShearedRay::row_bytes)
    explicit QuadCorners(const Quad& q) {
        const std::array<Vec3, 4> p = q.corners();
        for (int axis = 0; axis < 3; ++axis)
            for (int k = 0; k < 4; ++k) row[axis][k] = p[k][axis];
    }
};

/// Quad::intersect with the four corners projected and the four edge functions computed in
/// SSE lanes: the same operations per lane, so the same bits (test_geometry.cpp compares them).
/// In renders of scenes made of quads the scalar test is the largest cost after the traversal,
/// and most quads a ray meets fail the sign test, which this version reaches in a few
/// instructions.
NT_ALWAYS_INLINE inline bool intersect_quad(const QuadCorners& qc, const ShearedRay& sr,
                                            const Ray& ray, Hit& hit) {
    if (!sr.valid) return false;
    // Projection: (q[kx] - o[kx]) - sx * (q[kz] - o[kz]), and so on, per corner, computed in
    // the cyclic order (rows at the ray's byte offsets, no branch on its axes) and then swapped
    // into the ray's x and y where they are swapped: the same values.
    auto row = [&](int a) NT_ALWAYS_INLINE {
        const char* base = reinterpret_cast<const char*>(qc.row);
        return _mm_load_ps(reinterpret_cast<const float*>(base + sr.row_bytes[a]));
    };
    const __m128 z = _mm_sub_ps(row(2), _mm_set1_ps(sr.o_cyclic[2]));
    const __m128 xc = _mm_sub_ps(_mm_sub_ps(row(0), _mm_set1_ps(sr.o_cyclic[0])),
                                 _mm_mul_ps(_mm_set1_ps(sr.sx_cyclic()), z));
    const __m128 yc = _mm_sub_ps(_mm_sub_ps(row(1), _mm_set1_ps(sr.o_cyclic[1])),
                                 _mm_mul_ps(_mm_set1_ps(sr.sy_cyclic()), z));
    const __m128 swap = _mm_castsi128_ps(_mm_set1_epi32(-int(sr.swapped)));
    const __m128 x = _mm_blendv_ps(xc, yc, swap), y = _mm_blendv_ps(yc, xc, swap);
    // Lane k: edge_function(corner k + 1, corner k), that is e1 (A-B), e2, e3, e4 (D-A).
    const __m128 xn = _mm_shuffle_ps(x, x, _MM_SHUFFLE(0, 3, 2, 1));
    const __m128 yn = _mm_shuffle_ps(y, y, _MM_SHUFFLE(0, 3, 2, 1));
    const __m128 e = _mm_sub_ps(_mm_mul_ps(xn, y), _mm_mul_ps(yn, x));
    const __m128 zero = _mm_setzero_ps();
    const int zeros = _mm_movemask_ps(_mm_cmpeq_ps(e, zero));
    alignas(16) float px[4], py[4], pz[4], ek[4];
    _mm_store_ps(ek, e);
    int neg = _mm_movemask_ps(_mm_cmplt_ps(e, zero)), pos = _mm_movemask_ps(_mm_cmpgt_ps(e, zero));
    if (zeros) [[unlikely]] {  // exactly 0: recomputed in double, as edge_function does
        _mm_store_ps(px, x);
        _mm_store_ps(py, y);
        for (int k = 0; k < 4; ++k)
            if (zeros >> k & 1) {
                const int n = (k + 1) & 3;
                ek[k] = edge_function_double(px[n], py[n], px[k], py[k]);
                neg |= int(ek[k] < 0.f) << k;
                pos |= int(ek[k] > 0.f) << k;
            }
    }
    if (neg && pos) return false;
    _mm_store_ps(px, x);
    _mm_store_ps(py, y);
    _mm_store_ps(pz, z);
    const Vec3 a(px[0], py[0], pz[0]), b(px[1], py[1], pz[1]), c(px[2], py[2], pz[2]),
        d(px[3], py[3], pz[3]);
    return Quad::hit_inside(a, b, c, d, ek[0], ek[1], ek[2], ek[3], pos != 0, sr, ray, hit);
}

}  // namespace ntraycer
