#pragma once
/// Watertight ray/triangle intersection (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
/// Intersection", JCGT 2(1)): the ray is sheared so it runs along +z, and the 2D edge functions
/// are evaluated in a way that two triangles sharing an edge always agree about it, so a ray
/// aimed exactly at a shared edge or vertex of a closed mesh hits one of the triangles. Edge
/// functions that come out exactly 0 are recomputed in double (as in the paper).
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"

namespace ntraycer {

namespace detail {
/// What ShearedRay's constructor reads for each outcome c of its three comparisons (bit 0:
/// |x| > |y|, bit 1: |x| > |z|, bit 2: |y| > |z|): with kz the major axis (kz = |x| > |y| ?
/// (|x| > |z| ? 0 : 2) : (|y| > |z| ? 1 : 2)) and cx, cy the next two in cyclic order, the
/// byte shuffle that gathers lanes cx, cy, kz, kz of a vector of x, y, z (SSSE3 pshufb), and
/// the rows' byte offsets cx * 16, cy * 16, kz * 16 (the fourth repeats kz's).
struct ShearedAxes {
    alignas(16) uint8_t gather[16];
    alignas(16) uint32_t row_bytes[4];
};
constexpr ShearedAxes sheared_axes(unsigned c) {
    const bool xy = c & 1u, xz = c & 2u, yz = c & 4u;
    const unsigned z = xy ? (xz ? 0u : 2u) : (yz ? 1u : 2u);
    const unsigned lane_axis[4] = {(z + 1) % 3, (z + 2) % 3, z, z};
    ShearedAxes a{};
    for (int l = 0; l < 4; ++l) {
        for (int byte = 0; byte < 4; ++byte)
            a.gather[4 * l + byte] = uint8_t(4 * lane_axis[l] + unsigned(byte));
        a.row_bytes[l] = lane_axis[l] * 16;
    }
    return a;
}
inline constexpr ShearedAxes kShearedAxes[8] = {sheared_axes(0), sheared_axes(1), sheared_axes(2),
                                                sheared_axes(3), sheared_axes(4), sheared_axes(5),
                                                sheared_axes(6), sheared_axes(7)};
}  // namespace detail

/// A ray sheared so that it runs along +z from the origin (Woop et al.): the largest direction
/// axis becomes z, x and y keep the winding, and points are projected relative to the origin.
///
/// Only the cyclic form is stored: the axes kz + 1, kz + 2, kz (mod 3), which the group tests
/// work in (see with_ray_axes). The ray's own x and y axes (kx, ky) are those two, swapped
/// where the direction along kz is negative (`swapped`), and so are their shears and origin
/// components; the accessors derive them. The constructor builds the cyclic form in SSE lanes:
/// it runs twice per bounce, and storing both forms would double its work.
struct ShearedRay {
    alignas(16) float o_cyclic[4] = {0.f, 0.f, 0.f,
                                     0.f};  ///< origin along kz + 1, kz + 2, kz (lane 3 unused)
    /// d[kz + 1] / dz, d[kz + 2] / dz and 1 / dz, with dz = d[kz] (lane 3 unused)
    alignas(16) float shear[4] = {0.f, 0.f, 0.f, 0.f};
    /// The byte offsets of the axes kz + 1, kz + 2, kz in a TriangleBlock vertex or a
    /// QuadCorners (axis * 16): the group tests pick their rows with them instead of branching
    /// on kz (triangle4.h). Lane 3 repeats kz's.
    alignas(16) uint32_t row_bytes[4] = {0, 16, 32, 32};
    bool swapped = false;  ///< kx and ky are the cyclic order's two axes swapped (d[kz] < 0)
    bool valid = false;    ///< false for a direction whose major component is 0

    /// A ray no triangle or quad test accepts (valid is false), for scenes that have none:
    /// spheres take the ray itself, and the shear is not computed.
    ShearedRay() = default;
    explicit ShearedRay(const Ray& ray) {
        // Lanes x, y, z of the direction and the origin, gathered from the components: a
        // 16-byte load of a ray just written in pieces (spawn_ray) cannot be forwarded from
        // those stores and waits for them.
        const __m128 d = _mm_setr_ps(ray.d.x, ray.d.y, ray.d.z, 0.f),
                     o = _mm_setr_ps(ray.o.x, ray.o.y, ray.o.z, 0.f);
        const __m128 a = _mm_andnot_ps(_mm_set1_ps(-0.f), d);
        // c = (|x| > |y|) | (|x| > |z|) << 1 | (|y| > |z|) << 2, in one comparison of lanes
        // (x, x, y) against (y, z, z); the tables then give the axes without a branch (a ray's
        // major axis is a coin toss for the branch predictor on incoherent rays).
        const __m128 xxy = _mm_shuffle_ps(a, a, _MM_SHUFFLE(3, 1, 0, 0)),
                     yzz = _mm_shuffle_ps(a, a, _MM_SHUFFLE(3, 2, 2, 1));
        const unsigned c = unsigned(_mm_movemask_ps(_mm_cmpgt_ps(xxy, yzz))) & 7u;
        const detail::ShearedAxes& axes = detail::kShearedAxes[c];
        const __m128i gather = _mm_load_si128(reinterpret_cast<const __m128i*>(axes.gather));
        // (d[cx], d[cy], dz, dz) and the origin in the same order.
        const __m128 dc = _mm_castsi128_ps(_mm_shuffle_epi8(_mm_castps_si128(d), gather));
        _mm_store_ps(o_cyclic, _mm_castsi128_ps(_mm_shuffle_epi8(_mm_castps_si128(o), gather)));
        _mm_store_si128(reinterpret_cast<__m128i*>(row_bytes),
                        _mm_load_si128(reinterpret_cast<const __m128i*>(axes.row_bytes)));
        const float dz = _mm_cvtss_f32(_mm_shuffle_ps(dc, dc, _MM_SHUFFLE(2, 2, 2, 2)));
        swapped = dz < 0.f;
        valid = dz != 0.f;
        // d[cx] / dz, d[cy] / dz and 1 / dz in one division (IEEE per lane: the scalar bits;
        // with dz = 0 the quotients are never read).
        _mm_store_ps(shear, _mm_div_ps(_mm_blend_ps(dc, _mm_set1_ps(1.f), 0b1100),
                                       _mm_shuffle_ps(dc, dc, _MM_SHUFFLE(2, 2, 2, 2))));
    }
    int kz() const { return int(row_bytes[2] >> 4); }                ///< the major axis
    int kx() const { return int(row_bytes[swapped ? 1 : 0] >> 4); }  ///< the sheared x axis
    int ky() const { return int(row_bytes[swapped ? 0 : 1] >> 4); }  ///< the sheared y axis
    float sx() const { return shear[swapped ? 1 : 0]; }              ///< d[kx] / d[kz]
    float sy() const { return shear[swapped ? 0 : 1]; }              ///< d[ky] / d[kz]
    float sz() const { return shear[2]; }                            ///< 1 / d[kz]
    float sx_cyclic() const { return shear[0]; }                     ///< d[kz + 1] / d[kz]
    float sy_cyclic() const { return shear[1]; }                     ///< d[kz + 2] / d[kz]
    /// p relative to the origin in sheared space: (x, y) in the ray's plane, z along it (unscaled).
    NT_ALWAYS_INLINE Vec3 project(const Vec3& p) const {
        // Raw component access: glm's operator[] with a run-time index compiles to a branch.
        const float* q = &p.x;
        const int i = swapped ? 1 : 0, j = 1 - i;  // the cyclic lanes of x and y
        const float ax = q[row_bytes[i] >> 4] - o_cyclic[i],
                    ay = q[row_bytes[j] >> 4] - o_cyclic[j],
                    az = q[row_bytes[2] >> 4] - o_cyclic[2];
        return Vec3(ax - shear[i] * az, ay - shear[j] * az, az);
    }
};

/// The 2D edge function P x Q of sheared points (px, py), (qx, qy) computed in double and rounded
/// to float: the value where the float computation gives exactly 0 (edge_function, and the
/// four-lane quad test's lanes).
NT_ALWAYS_INLINE inline float edge_function_double(float px, float py, float qx, float qy) {
    return float(double(px) * double(qy) - double(py) * double(qx));
}

/// 2D edge function P x Q of sheared points, recomputed in double when the float result is 0.
NT_ALWAYS_INLINE inline float edge_function(const Vec3& p, const Vec3& q) {
    float e = p.x * q.y - p.y * q.x;
    return e != 0.f ? e : edge_function_double(p.x, p.y, q.x, q.y);
}

/// Conservative bound on the rounding error of the t that the sheared test computes from
/// projected vertices whose largest |x|, |y| and |z| (z scaled by |sz|) are max_x, max_y, max_z,
/// edge functions of largest magnitude max_e, and inv = 1 / det (pbrt-v4, section 6.8.4). A t
/// below it may be the surface the ray starts on: a ray leaving a 100-unit axis-aligned floor
/// 1.5e-6 above it was reported hitting it at t = 7.8e-7 (the spawn offset covers the point's
/// error, not the test's rounding over the whole primitive). Written with the four-wide test's
/// operations in the same order.
NT_ALWAYS_INLINE inline float watertight_t_error(float max_x, float max_y, float max_z, float max_e,
                                                 float inv) {
    constexpr float g2 = gamma_bound(2), g3 = gamma_bound(3), g5 = gamma_bound(5);
    const float dz = g3 * max_z;
    const float dx = g5 * (max_x + max_z), dy = g5 * (max_y + max_z);
    const float de = 2.f * ((g2 * max_x * max_y + dy * max_x) + dx * max_y);
    return 3.f * ((g3 * max_e * max_z + de * max_z) + dz * max_e) * std::abs(inv);
}

/// Largest magnitude of three floats.
NT_ALWAYS_INLINE inline float max_abs3(float a, float b, float c) {
    return std::max(std::max(std::abs(a), std::abs(b)), std::abs(c));
}

/// Hit of ray with triangle (p0, p1, p2) in (ray.tmin, ray.tmax]: t and barycentrics of p1, p2.
NT_ALWAYS_INLINE inline bool intersect_watertight(const Vec3& p0, const Vec3& p1, const Vec3& p2,
                                                  const ShearedRay& sr, const Ray& ray,
                                                  float& t_out, float& b1_out, float& b2_out) {
    if (!sr.valid) return false;
    const Vec3 a = sr.project(p0), b = sr.project(p1), c = sr.project(p2);
    const float u = edge_function(c, b), v = edge_function(a, c), w = edge_function(b, a);
    if ((u < 0.f || v < 0.f || w < 0.f) && (u > 0.f || v > 0.f || w > 0.f)) return false;
    const float det = u + v + w;
    if (det == 0.f || !std::isfinite(det)) return false;
    const float tt = sr.sz() * (u * a.z + v * b.z + w * c.z);
    const float inv = 1.f / det;
    const float t = tt * inv;
    if (!(t > ray.tmin && t <= ray.tmax)) return false;
    if (t <= watertight_t_error(max_abs3(a.x, b.x, c.x), max_abs3(a.y, b.y, c.y),
                                max_abs3(a.z, b.z, c.z) * std::abs(sr.sz()), max_abs3(u, v, w),
                                inv))
        return false;
    t_out = t;
    b1_out = v * inv;
    b2_out = w * inv;
    return true;
}

}  // namespace ntraycer
