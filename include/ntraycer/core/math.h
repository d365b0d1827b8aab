#pragma once
/// Vector math on GLM: the float types the renderer computes with and small helpers.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <limits>
#include <ostream>

namespace ntraycer {

using Vec2 = glm::vec2;   ///< 2D float vector
using Vec3 = glm::vec3;   ///< 3D float vector (points, directions)
using Vec4 = glm::vec4;   ///< 4D float vector (RGBA, tangents with their sign)
using Color = glm::vec3;  ///< linear RGB radiance or reflectance
using Mat4 = glm::mat4;   ///< 4x4 float matrix (column-major, GLM convention)

inline constexpr float kPi = 3.14159265358979323846f;                       ///< pi
inline constexpr float kInvPi = 0.31830988618379067154f;                    ///< 1/pi
inline constexpr float kInfinity = std::numeric_limits<float>::infinity();  ///< +inf

/// Largest component of v.
inline float max_component(const Vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }
/// |v| per component by clearing the sign bits (std::fabs). glm::abs computes x >= 0 ? x : -x,
/// which keeps -0 and flips a NaN's sign, so GCC cannot make it one AND: it compiles to a
/// compare and a blend per vector, on the hot path of error bounds and ray spawning. Only the
/// sign of a zero differs, which no error bound changes by (a -0 term adds as +0 to positive
/// ones).
inline Vec3 abs3(const Vec3& v) { return Vec3(std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)); }
/// Rec. 709 luminance of a linear RGB colour.
inline float luminance(const Color& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
/// True when all components are finite.
inline bool is_finite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
/// True when all components are zero.
inline bool is_black(const Color& c) { return c.x == 0.f && c.y == 0.f && c.z == 0.f; }
/// x squared.
template <typename T>
constexpr T sqr(T x) {
    return x * x;
}
/// sqrt clamped at zero, so tiny negative rounding errors give 0 instead of NaN.
inline float safe_sqrt(float x) { return std::sqrt(std::max(x, 0.f)); }

/// True if the linear part of m is a rotation times a uniform scale (within 1e-4 relative), so it
/// maps spheres to spheres.
inline bool is_similarity(const Mat4& m) {
    Vec3 a(m[0]), b(m[1]), c(m[2]);
    float la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    float tol = 1e-4f * std::max(la, std::max(lb, lc));
    return std::abs(la - lb) <= tol && std::abs(la - lc) <= tol &&
           std::abs(glm::dot(a, b)) <= tol * la && std::abs(glm::dot(a, c)) <= tol * la &&
           std::abs(glm::dot(b, c)) <= tol * lb;
}

/// Prints a vector as (x, y, z) so failing tests show values.
inline std::ostream& operator<<(std::ostream& os, const Vec3& v) {
    return os << '(' << v.x << ", " << v.y << ", " << v.z << ')';
}

}  // namespace ntraycer
