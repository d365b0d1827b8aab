#pragma once
/// Triangle: intersection, surface point and uniform area sampling, all in one place.
#include <optional>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/hit.h"
#include "ntraycer/geometry/watertight.h"

namespace ntraycer {

/// World-space triangle; its front side follows counter-clockwise winding (p1-p0) x (p2-p0).
struct Triangle {
    Vec3 p0, p1, p2;        ///< vertices
    uint32_t material = 0;  ///< material index
    int32_t light = -1;     ///< light index, -1 if not emissive
    int32_t shading = -1;   ///< index of per-vertex shading data, -1 for flat

    /// Bounding box.
    Aabb bounds() const {
        Aabb b;
        b.extend(p0);
        b.extend(p1);
        b.extend(p2);
        return b;
    }
    /// Unnormalised (p1-p0) x (p2-p0), length = 2 * area.
    Vec3 cross_normal() const { return glm::cross(p1 - p0, p2 - p0); }
    /// Surface area.
    float area() const { return 0.5f * glm::length(cross_normal()); }
    /// Unit geometric normal.
    Vec3 normal() const { return glm::normalize(cross_normal()); }

    /// Ray parameter and barycentrics (u = b1, v = b2) of a hit in (ray.tmin, ray.tmax];
    /// watertight along shared edges and vertices.
    bool intersect(const Ray& ray, Hit& hit) const { return intersect(ShearedRay(ray), ray, hit); }
    /// The same with the ray's shear computed once per ray (traversal).
    NT_ALWAYS_INLINE bool intersect(const ShearedRay& sr, const Ray& ray, Hit& hit) const {
        float t, b1, b2;
        if (!intersect_watertight(p0, p1, p2, sr, ray, t, b1, b2)) return false;
        hit.t = t;
        hit.u = b1;
        hit.v = b2;
        return true;
    }
    /// Position at barycentrics (b1, b2).
    Vec3 point(float b1, float b2) const { return (1.f - b1 - b2) * p0 + b1 * p1 + b2 * p2; }
    /// Error bound of point(b1, b2).
    Vec3 point_error(float b1, float b2) const {
        return gamma_bound(7) * (abs3((1.f - b1 - b2) * p0) + abs3(b1 * p1) + abs3(b2 * p2));
    }
    /// Uniformly distributed point on the triangle (and its error bound); pdf per area = 1/area.
    Vec3 sample_area(Vec2 u, Vec3* err = nullptr) const {
        Vec2 b = sample_uniform_triangle(u);
        if (err) *err = point_error(b.x, b.y);
        return point(b.x, b.y);
    }
};

}  // namespace ntraycer
