#pragma once
/// Watertight ray/triangle intersection (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
/// Intersection", JCGT 2(1)): the ray is sheared so it runs along +z, and the 2D edge functions
/// are evaluated in a way that two triangles sharing an edge always agree about it, so a ray
/// aimed exactly at a shared edge or vertex of a closed mesh hits one of the triangles. Edge
/// functions that come out exactly 0 are recomputed in double (as in the paper).
#include <algorithm>
#include <cmath>

#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"

namespace ntraycer {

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

    explicit ShearedRay(const Ray& ray) : o{ray.o.x, ray.o.y, ray.o.z} {
        const Vec3& d = ray.d;
        Vec3 ad = glm::abs(d);
        kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
        kx = kz == 2 ? 0 : kz + 1;
        ky = kx == 2 ? 0 : kx + 1;
        swapped = d[kz] < 0.f;
        if (swapped) std::swap(kx, ky);
        valid = d[kz] != 0.f;
        if (!valid) return;
        sx = d[kx] / d[kz];
        sy = d[ky] / d[kz];
        sx_cyclic = swapped ? sy : sx;
        sy_cyclic = swapped ? sx : sy;
        sz = 1.f / d[kz];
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
