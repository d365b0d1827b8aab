#pragma once
/// Quad (parallelogram origin + s*u + t*v, s,t in [0,1]): intersection, surface point, sampling.
#include "ntraycer/core/ray.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/hit.h"
#include "ntraycer/geometry/watertight.h"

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

    /// Hit in (ray.tmin, ray.tmax] with (hit.u, hit.v) = (s, t). Watertight: the sheared-ray
    /// edge functions of Woop et al. are evaluated for the four edges (each edge is computed from
    /// its two corners only, so neighbouring quads agree), then t and (s, t) come from the half
    /// (o, o+u, o+u+v) or (o, o+u+v, o+v) that holds the point.
    bool intersect(const Ray& ray, Hit& hit) const { return intersect(ShearedRay(ray), ray, hit); }
    /// The same with the ray's shear computed once per ray (traversal).
    [[gnu::always_inline]] bool intersect(const ShearedRay& sr, const Ray& ray, Hit& hit) const {
        if (!sr.valid) return false;
        const Vec3 a = sr.project(origin), b = sr.project(origin + u), c = sr.project(origin + u + v),
                   d = sr.project(origin + v);
        // Edge functions of A-B, B-C, C-D, D-A and of the diagonal A-C.
        const float e1 = edge_function(b, a), e2 = edge_function(c, b), e3 = edge_function(d, c),
                    e4 = edge_function(a, d), diag = edge_function(a, c);
        // The sign test without short-circuit branches (| and & on the comparisons): with them it
        // was the largest source of mispredictions in renders of scenes made of quads (cachegrind,
        // a Cornell box around a 128k-triangle mesh: 1.65M of the render's 15.1M; 0.79M now).
        const bool neg = (e1 < 0.f) | (e2 < 0.f) | (e3 < 0.f) | (e4 < 0.f);
        const bool pos = (e1 > 0.f) | (e2 > 0.f) | (e3 > 0.f) | (e4 > 0.f);
        if (neg & pos) return false;
        float t, s_out, t_out, t_err;
        const float sz = std::abs(sr.sz);
        if (pos ? diag >= 0.f : diag <= 0.f) {  // half A, B, C: weights e2 (A), diag (B), e1 (C)
            float det = e1 + e2 + diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = sr.sz * (e2 * a.z + diag * b.z + e1 * c.z) * inv;
            s_out = (diag + e1) * inv;
            t_out = e1 * inv;
            t_err = watertight_t_error(max_abs3(a.x, b.x, c.x), max_abs3(a.y, b.y, c.y),
                                       max_abs3(a.z, b.z, c.z) * sz, max_abs3(e2, diag, e1), inv);
        } else {  // half A, C, D: weights e3 (A), e4 (C), -diag (D)
            float det = e3 + e4 - diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = sr.sz * (e3 * a.z + e4 * c.z - diag * d.z) * inv;
            s_out = e4 * inv;
            t_out = (e4 - diag) * inv;
            t_err = watertight_t_error(max_abs3(a.x, c.x, d.x), max_abs3(a.y, c.y, d.y),
                                       max_abs3(a.z, c.z, d.z) * sz, max_abs3(e3, e4, diag), inv);
        }
        // t_err: a t this close to 0 may be the surface the ray starts on (watertight.h).
        if (!(t > ray.tmin && t <= ray.tmax) || t <= t_err) return false;
        hit.t = t;
        hit.u = std::clamp(s_out, 0.f, 1.f);
        hit.v = std::clamp(t_out, 0.f, 1.f);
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
