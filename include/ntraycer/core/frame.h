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

}  // namespace ntraycer
