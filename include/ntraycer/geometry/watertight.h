#pragma once
/// Watertight ray/triangle intersection (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
/// Intersection", JCGT 2(1)): the ray is sheared so it runs along +z, and the 2D edge functions
/// are evaluated in a way that two triangles sharing an edge always agree about it, so a ray
/// aimed exactly at a shared edge or vertex of a closed mesh hits one of the triangles. Edge
/// functions that come out exactly 0 are recomputed in double (as in the paper).
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"

namespace ntraycer {

namespace detail {
/// kz, kz + 1 and kz + 2 (mod 3), two bits for each outcome c of ShearedRay's comparisons
/// (bit 0: |x| > |y|, bit 1: |x| > |z|, bit 2: |y| > |z|), for which = 0, 1, 2.
constexpr unsigned sheared_axis_table(unsigned which) {
    unsigned t = 0;
    for (unsigned c = 0; c < 8; ++c) {
        const bool xy = c & 1u, xz = c & 2u, yz = c & 4u;
        const unsigned z = xy ? (xz ? 0u : 2u) : (yz ? 1u : 2u);
        t |= ((z + which) % 3u) << (2 * c);
    }
    return t;
}
}  // namespace detail

/// A ray sheared so that it runs along +z from the origin (Woop et al.): the largest direction
/// axis becomes z, x and y keep the winding, and points are projected relative to the origin.
struct ShearedRay {
    int kx = 0, ky = 1, kz = 2;  ///< axis permutation
    float sx = 0.f, sy = 0.f, sz = 0.f;  ///< shear constants
    float o[3] = {0.f, 0.f, 0.f};  ///< ray origin
    bool valid = false;  ///< false for a zero direction
    /// The shears of the axes kz + 1 and kz + 2 (mod 3), that is of kx and ky before the swap
    /// (the four-wide test works in that order: see with_ray_axes).
    float sx_cyclic = 0.f, sy_cyclic = 0.f;
    bool swapped = false;  ///< kx and ky are the cyclic order's two axes swapped
    /// The origin in the cyclic order (kz + 1, kz + 2, kz), and the byte offsets of those
    /// axes' rows in a TriangleBlock vertex (axis * 16): the group test picks its rows with them
    /// instead of branching on kz at every group (triangle4.h).
    float o_cyclic[3] = {0.f, 0.f, 0.f};
    uint32_t row_bytes[3] = {0, 16, 32};

    /// A ray no triangle or quad test accepts (valid is false), for scenes that have none:
    /// spheres take the ray itself (the shear was 6 % of the instructions of a render of
    /// spheres.json; without it 1.012x samples/s, ten alternating pinned rounds).
    ShearedRay() = default;
    explicit ShearedRay(const Ray& ray) : o{ray.o.x, ray.o.y, ray.o.z} {
        const float* d = &ray.d.x;  // raw components: a run-time index into glm's vec3 is slow
        const float ax = std::abs(d[0]), ay = std::abs(d[1]), az = std::abs(d[2]);
        // kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2) and the next two axes in cyclic
        // order, read from constant tables by the three comparisons, without branches: a ray's
        // major axis is a coin toss for the branch predictor on incoherent rays (cachegrind, 1M
        // bounce rays: one misprediction per ray here, and 1.3 more at the group tests' switch
        // on kz, which the rows' byte offsets below replace).
        const unsigned c = unsigned(ax > ay) | unsigned(ax > az) << 1 | unsigned(ay > az) << 2;
        kz = int(detail::sheared_axis_table(0) >> (2 * c) & 3u);
        const int cx = int(detail::sheared_axis_table(1) >> (2 * c) & 3u),
                  cy = int(detail::sheared_axis_table(2) >> (2 * c) & 3u);
        const float dz = d[kz];
        swapped = dz < 0.f;
        const int swap = (cx ^ cy) & -int(swapped);
        kx = cx ^ swap;
        ky = cy ^ swap;
        o_cyclic[0] = o[cx];
        o_cyclic[1] = o[cy];
        o_cyclic[2] = o[kz];
        row_bytes[0] = uint32_t(cx) * 16;
        row_bytes[1] = uint32_t(cy) * 16;
        row_bytes[2] = uint32_t(kz) * 16;
        valid = dz != 0.f;
        if (!valid) return;
        // d[cx] / dz, d[cy] / dz and 1 / dz in one division (IEEE per lane: the scalar bits).
        alignas(16) float q[4];
        _mm_store_ps(q, _mm_div_ps(_mm_setr_ps(d[cx], d[cy], 1.f, 1.f), _mm_set1_ps(dz)));
        sx_cyclic = q[0];
        sy_cyclic = q[1];
        sx = swapped ? sy_cyclic : sx_cyclic;
        sy = swapped ? sx_cyclic : sy_cyclic;
        sz = q[2];
    }
    /// p relative to the origin in sheared space: (x, y) in the ray's plane, z along it (unscaled).
    [[gnu::always_inline]] Vec3 project(const Vec3& p) const {
        // Raw component access: glm's operator[] with a run-time index is slow (measured).
        const float* q = &p.x;
        const float ax = q[kx] - o[kx], ay = q[ky] - o[ky], az = q[kz] - o[kz];
        return Vec3(ax - sx * az, ay - sy * az, az);
    }
};

/// 2D edge function P x Q of sheared points, recomputed in double when the float result is 0.
[[gnu::always_inline]] inline float edge_function(const Vec3& p, const Vec3& q) {
    float e = p.x * q.y - p.y * q.x;
    return e != 0.f ? e : float(double(p.x) * double(q.y) - double(p.y) * double(q.x));
}

/// Conservative bound on the rounding error of the t that the sheared test computes from
/// projected vertices whose largest |x|, |y| and |z| (z scaled by |sz|) are max_x, max_y, max_z,
/// edge functions of largest magnitude max_e, and inv = 1 / det (pbrt-v4, section 6.8.4). A t
/// below it may be the surface the ray starts on: a ray leaving a 100-unit axis-aligned floor
/// 1.5e-6 above it was reported hitting it at t = 7.8e-7 (the spawn offset covers the point's
/// error, not the test's rounding over the whole primitive). Written with the four-wide test's
/// operations in the same order.
[[gnu::always_inline]] inline float watertight_t_error(float max_x, float max_y, float max_z,
                                                       float max_e, float inv) {
    constexpr float g2 = gamma_bound(2), g3 = gamma_bound(3), g5 = gamma_bound(5);
    const float dz = g3 * max_z;
    const float dx = g5 * (max_x + max_z), dy = g5 * (max_y + max_z);
    const float de = 2.f * ((g2 * max_x * max_y + dy * max_x) + dx * max_y);
    return 3.f * ((g3 * max_e * max_z + de * max_z) + dz * max_e) * std::abs(inv);
}

/// Largest magnitude of three floats.
[[gnu::always_inline]] inline float max_abs3(float a, float b, float c) {
    return std::max(std::max(std::abs(a), std::abs(b)), std::abs(c));
}

/// Hit of ray with triangle (p0, p1, p2) in (ray.tmin, ray.tmax]: t and barycentrics of p1, p2.
[[gnu::always_inline]] inline bool intersect_watertight(const Vec3& p0, const Vec3& p1, const Vec3& p2,
                                                       const ShearedRay& sr, const Ray& ray,
                                                       float& t_out, float& b1_out, float& b2_out) {
    if (!sr.valid) return false;
    const Vec3 a = sr.project(p0), b = sr.project(p1), c = sr.project(p2);
    const float u = edge_function(c, b), v = edge_function(a, c), w = edge_function(b, a);
    if ((u < 0.f || v < 0.f || w < 0.f) && (u > 0.f || v > 0.f || w > 0.f)) return false;
    const float det = u + v + w;
    if (det == 0.f || !std::isfinite(det)) return false;
    const float tt = sr.sz * (u * a.z + v * b.z + w * c.z);
    const float inv = 1.f / det;
    const float t = tt * inv;
    if (!(t > ray.tmin && t <= ray.tmax)) return false;
    if (t <= watertight_t_error(max_abs3(a.x, b.x, c.x), max_abs3(a.y, b.y, c.y),
                                max_abs3(a.z, b.z, c.z) * std::abs(sr.sz), max_abs3(u, v, w), inv))
        return false;
    t_out = t;
    b1_out = v * inv;
    b2_out = w * inv;
    return true;
}

}  // namespace ntraycer
