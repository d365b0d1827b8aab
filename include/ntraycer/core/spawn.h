#pragma once
/// Spawning secondary rays without self-intersection, independent of scene scale: every
/// surface point carries a conservative bound on its floating-point error, and new ray origins
/// are pushed off the surface by that bound projected on the normal, then rounded one ULP
/// further away (pbrt-v4's OffsetRayOrigin; Pharr, Jakob, Humphreys, PBR 4th ed., 6.8.6).
/// No fixed epsilon is tuned to the scene size.
#include <bit>
#include <cmath>
#include <cstdint>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/ray.h"

namespace ntraycer {

/// Bound on the relative error of n chained float operations: n*eps / (1 - n*eps).
inline constexpr float gamma_bound(int n) {
    constexpr float eps = 0x1p-24f;
    return float(n) * eps / (1.f - float(n) * eps);
}

/// The next float above v (std::nextafter(v, +inf) for every non-NaN v), as a bit increment
/// instead of a libm call on the hot path.
NT_ALWAYS_INLINE inline float next_float_up(float v) {
    if (std::isinf(v) && v > 0.f) return v;
    if (v == 0.f) v = 0.f;  // -0 -> +0, whose successor is the smallest denormal
    uint32_t b = std::bit_cast<uint32_t>(v);
    b = v >= 0.f ? b + 1 : b - 1;
    return std::bit_cast<float>(b);
}
/// The next float below v (std::nextafter(v, -inf) for every non-NaN v).
NT_ALWAYS_INLINE inline float next_float_down(float v) {
    if (std::isinf(v) && v < 0.f) return v;
    if (v == 0.f) v = -0.f;
    uint32_t b = std::bit_cast<uint32_t>(v);
    b = v > 0.f ? b - 1 : b + 1;
    return std::bit_cast<float>(b);
}

/// p (with per-axis absolute error bound err) moved off its surface (unit normal n) to the side
/// that direction w points to. Always inlined, as are the two spawns below: as a call, its Vec3
/// result comes back in two registers, is stored in two pieces into the new Ray, and the Ray
/// is then read back 16 bytes at a time, which a store cannot forward to.
NT_ALWAYS_INLINE inline Vec3 offset_ray_origin(const Vec3& p, const Vec3& err, const Vec3& n,
                                               const Vec3& w) {
    // The bound covers the point; the floor of a few ULPs of |p| also covers the rounding of the
    // intersection routines themselves (a point that lies exactly on an axis-aligned plane has a
    // zero bound, yet a ray leaving it could still report a tiny positive t).
    float d = std::max(glm::dot(abs3(n), err), gamma_bound(8) * max_component(abs3(p)) + 1e-30f);
    Vec3 off = d * n;
    if (glm::dot(w, n) < 0.f) off = -off;
    Vec3 po = p + off;
    for (int i = 0; i < 3; ++i) {
        if (off[i] > 0.f)
            po[i] = next_float_up(po[i]);
        else if (off[i] < 0.f)
            po[i] = next_float_down(po[i]);
    }
    return po;
}

/// Ray leaving surface point p (error bound err, geometric normal ng) in direction d.
NT_ALWAYS_INLINE inline Ray spawn_ray(const Vec3& p, const Vec3& err, const Vec3& ng,
                                      const Vec3& d) {
    return Ray{offset_ray_origin(p, err, ng, d), d, 0.f, kInfinity};
}

/// Shadow segment from surface point p to point q on a light; both ends are moved off their
/// surfaces toward each other by their error bounds, and the segment is t in (0, 1 - 1e-4].
NT_ALWAYS_INLINE inline Ray spawn_segment(const Vec3& p, const Vec3& perr, const Vec3& ng,
                                          const Vec3& q, const Vec3& qerr, const Vec3& nq) {
    Vec3 o = offset_ray_origin(p, perr, ng, q - p);
    Vec3 e = offset_ray_origin(q, qerr, nq, o - q);
    // Stop a little short of the moved end as well (pbrt's ShadowEpsilon, relative to the
    // segment, so it does not depend on scene scale).
    return Ray{o, e - o, 0.f, 1.f - 1e-4f};
}

}  // namespace ntraycer
