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
    bool intersect(const Ray& ray, Hit& hit) const {
        const Vec3& d = ray.d;
        Vec3 ad = glm::abs(d);
        int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
        int kx = kz == 2 ? 0 : kz + 1;
        int ky = kx == 2 ? 0 : kx + 1;
        if (d[kz] < 0.f) std::swap(kx, ky);
        if (d[kz] == 0.f) return false;
        const float sx = d[kx] / d[kz], sy = d[ky] / d[kz], sz = 1.f / d[kz];
        const Vec3 pa = origin - ray.o, pb = origin + u - ray.o, pc = origin + u + v - ray.o, pd = origin + v - ray.o;
        const float ax = pa[kx] - sx * pa[kz], ay = pa[ky] - sy * pa[kz];
        const float bx = pb[kx] - sx * pb[kz], by = pb[ky] - sy * pb[kz];
        const float cx = pc[kx] - sx * pc[kz], cy = pc[ky] - sy * pc[kz];
        const float dx = pd[kx] - sx * pd[kz], dy = pd[ky] - sy * pd[kz];
        // e(P, Q) = Px Qy - Py Qx for the edges A-B, B-C, C-D, D-A and the diagonal A-C.
        float e1 = bx * ay - by * ax, e2 = cx * by - cy * bx, e3 = dx * cy - dy * cx, e4 = ax * dy - ay * dx;
        float diag = ax * cy - ay * cx;
        if (e1 == 0.f || e2 == 0.f || e3 == 0.f || e4 == 0.f || diag == 0.f) {
            auto e = [](float px, float py, float qx, float qy) {
                return float(double(px) * double(qy) - double(py) * double(qx));
            };
            e1 = e(bx, by, ax, ay);
            e2 = e(cx, cy, bx, by);
            e3 = e(dx, dy, cx, cy);
            e4 = e(ax, ay, dx, dy);
            diag = e(ax, ay, cx, cy);
        }
        if ((e1 < 0.f || e2 < 0.f || e3 < 0.f || e4 < 0.f) && (e1 > 0.f || e2 > 0.f || e3 > 0.f || e4 > 0.f))
            return false;
        const float az = sz * pa[kz], bz = sz * pb[kz], cz = sz * pc[kz], dz = sz * pd[kz];
        const bool pos = e1 > 0.f || e2 > 0.f || e3 > 0.f || e4 > 0.f;
        float t, s_out, t_out;
        if (pos ? diag >= 0.f : diag <= 0.f) {  // half A, B, C: weights e2 (A), diag (B), e1 (C)
            float det = e1 + e2 + diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = (e2 * az + diag * bz + e1 * cz) * inv;
            s_out = (diag + e1) * inv;
            t_out = e1 * inv;
        } else {  // half A, C, D: weights e3 (A), e4 (C), -diag (D)
            float det = e3 + e4 - diag;
            if (det == 0.f || !std::isfinite(det)) return false;
            float inv = 1.f / det;
            t = (e3 * az + e4 * cz - diag * dz) * inv;
            s_out = e4 * inv;
            t_out = (e4 - diag) * inv;
        }
        if (!(t > ray.tmin && t <= ray.tmax)) return false;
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
