#pragma once
/// Spawning secondary rays without self-intersection, independent of scene scale:
/// the origin is moved off the surface by a fixed number of float ULPs along the geometric
/// normal (Waechter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection",
/// Ray Tracing Gems, ch. 6), with an absolute floor near the origin where ULPs vanish.
#include <bit>
#include <cstdint>

#include "ntraycer/core/ray.h"

namespace ntraycer {

/// p moved off its surface along n (unit geometric normal, on the side the new ray leaves).
inline Vec3 offset_ray_origin(const Vec3& p, const Vec3& n) {
    constexpr float kOrigin = 1.f / 32.f;
    constexpr float kFloatScale = 1.f / 65536.f;
    constexpr float kIntScale = 256.f;
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
        int32_t of = int32_t(kIntScale * n[i]);
        int32_t bits = std::bit_cast<int32_t>(p[i]);
        float pi = std::bit_cast<float>(bits + (p[i] < 0.f ? -of : of));
        r[i] = std::abs(p[i]) < kOrigin ? p[i] + kFloatScale * n[i] : pi;
    }
    return r;
}

/// Ray leaving the surface point p (geometric normal ng) in direction d.
inline Ray spawn_ray(const Vec3& p, const Vec3& ng, const Vec3& d) {
    Vec3 n = glm::dot(ng, d) >= 0.f ? ng : -ng;
    return Ray{offset_ray_origin(p, n), d, 0.f, kInfinity};
}

/// Shadow segment from surface point p (normal ng) to point q on a light (normal nq); both ends
/// are offset off their surfaces toward each other, and the segment is t in (0, 1).
inline Ray spawn_segment(const Vec3& p, const Vec3& ng, const Vec3& q, const Vec3& nq) {
    Vec3 d = q - p;
    Vec3 o = offset_ray_origin(p, glm::dot(ng, d) >= 0.f ? ng : -ng);
    Vec3 e = offset_ray_origin(q, glm::dot(nq, d) <= 0.f ? nq : -nq);
    return Ray{o, e - o, 0.f, 1.f};
}

}  // namespace ntraycer
