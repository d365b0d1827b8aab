#pragma once
/// Quad (parallelogram origin + s*u + t*v, s,t in [0,1]): intersection, surface point, sampling.
#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/hit.h"

namespace ntraycer {

/// World-space parallelogram; front side is normalize(u x v).
struct Quad {
    Vec3 origin, u, v;      ///< corner and edge vectors
    uint32_t material = 0;  ///< material index
    int32_t light = -1;     ///< light index, -1 if not emissive

    /// Bounding box.
    Aabb bounds() const {
        Aabb b;
        b.extend(origin);
        b.extend(origin + u);
        b.extend(origin + v);
        b.extend(origin + u + v);
        return b;
    }
    /// Surface area |u x v|.
    float area() const { return glm::length(glm::cross(u, v)); }
    /// Unit geometric normal.
    Vec3 normal() const { return glm::normalize(glm::cross(u, v)); }

    /// Hit in (ray.tmin, ray.tmax] with (hit.u, hit.v) = (s, t): solved as two triangles' worth of
    /// edge tests on the parallelogram's own coordinates (Moeller-Trumbore generalised).
    bool intersect(const Ray& ray, Hit& hit) const {
        Vec3 pv = glm::cross(ray.d, v);
        float det = glm::dot(u, pv);
        if (det == 0.f || !std::isfinite(det)) return false;
        float inv = 1.f / det;
        Vec3 tv = ray.o - origin;
        float s = glm::dot(tv, pv) * inv;
        if (s < 0.f || s > 1.f) return false;
        Vec3 qv = glm::cross(tv, u);
        float t2 = glm::dot(ray.d, qv) * inv;
        if (t2 < 0.f || t2 > 1.f) return false;
        float t = glm::dot(v, qv) * inv;
        if (!(t > ray.tmin && t <= ray.tmax)) return false;
        hit.t = t;
        hit.u = s;
        hit.v = t2;
        return true;
    }
    /// Position at (s, t).
    Vec3 point(float s, float t) const { return origin + s * u + t * v; }
    /// Error bound of point(s, t).
    Vec3 point_error(float s, float t) const {
        return gamma_bound(5) * (glm::abs(origin) + glm::abs(s * u) + glm::abs(t * v));
    }
    /// Uniformly distributed point (and its error bound); pdf per area = 1/area.
    Vec3 sample_area(Vec2 s, Vec3* err = nullptr) const {
        if (err) *err = point_error(s.x, s.y);
        return point(s.x, s.y);
    }
};

}  // namespace ntraycer
