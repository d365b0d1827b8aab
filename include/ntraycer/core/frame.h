#pragma once
/// Orthonormal frame around a unit normal (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited").
#include "ntraycer/core/math.h"

namespace ntraycer {

/// Orthonormal basis (s, t, n); local coordinates have n = +z.
struct Frame {
    Vec3 s, t, n;  ///< tangent, bitangent, normal
    /// Frame whose z axis is the unit vector n.
    static Frame from_z(const Vec3& n) {
        float sign = std::copysign(1.f, n.z);
        float a = -1.f / (sign + n.z);
        float b = n.x * n.y * a;
        return {Vec3(1.f + sign * n.x * n.x * a, sign * b, -sign * n.x),
                Vec3(b, sign + n.y * n.y * a, -n.y), n};
    }
    /// World -> local.
    Vec3 to_local(const Vec3& v) const { return {glm::dot(v, s), glm::dot(v, t), glm::dot(v, n)}; }
    /// Local -> world.
    Vec3 to_world(const Vec3& v) const { return v.x * s + v.y * t + v.z * n; }
};

/// A shading normal n (unit, on the viewer's side of the geometric normal ng) bent toward ng
/// just enough that the mirror reflection of the view direction wo (unit, toward the viewer)
/// stays above the geometric surface, by at least min(0.9 (wo . ng), 0.01) in cosine, as
/// Cycles does for its shading normals: without it a bumped or interpolated normal reflects
/// grazing views into the surface, where the reflection is absorbed (black rims). n itself
/// where its reflection is already above.
inline Vec3 valid_reflection_normal(const Vec3& ng, const Vec3& wo, const Vec3& n) {
    const float threshold = std::min(0.9f * glm::dot(wo, ng), 0.01f);
    auto above = [&](const Vec3& m) {
        return glm::dot(ng, 2.f * glm::dot(m, wo) * m - wo) >= threshold;
    };
    if (above(n)) return n;
    // Bisection on the blend toward ng, whose reflection of wo is wo mirrored about ng: above.
    float lo = 0.f, hi = 1.f;
    for (int i = 0; i < 12; ++i) {
        const float mid = 0.5f * (lo + hi);
        (above(glm::normalize(glm::mix(n, ng, mid))) ? hi : lo) = mid;
    }
    return glm::normalize(glm::mix(n, ng, hi));
}

}  // namespace ntraycer
