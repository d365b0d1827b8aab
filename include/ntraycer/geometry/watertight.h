#pragma once
/// Watertight ray/triangle intersection (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
/// Intersection", JCGT 2(1)): the ray is sheared so it runs along +z, and the 2D edge functions
/// are evaluated in a way that two triangles sharing an edge always agree about it, so a ray
/// aimed exactly at a shared edge or vertex of a closed mesh hits one of the triangles. Edge
/// functions that come out exactly 0 are recomputed in double (as in the paper).
#include <cmath>

#include "ntraycer/core/ray.h"

namespace ntraycer {

/// Hit of ray with triangle (p0, p1, p2) in (ray.tmin, ray.tmax]: t and barycentrics of p1, p2.
[[gnu::always_inline]] inline bool intersect_watertight(const Vec3& p0, const Vec3& p1, const Vec3& p2,
                                                       const Ray& ray, float& t_out, float& b1_out,
                                                       float& b2_out) {
    const Vec3& d = ray.d;
    // Dimension where the ray direction is largest becomes z; keep the winding by swapping x, y.
    Vec3 ad = glm::abs(d);
    int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
    int kx = kz == 2 ? 0 : kz + 1;
    int ky = kx == 2 ? 0 : kx + 1;
    if (d[kz] < 0.f) std::swap(kx, ky);
    if (d[kz] == 0.f) return false;
    const float sx = d[kx] / d[kz], sy = d[ky] / d[kz], sz = 1.f / d[kz];
    const Vec3 a = p0 - ray.o, b = p1 - ray.o, c = p2 - ray.o;
    const float ax = a[kx] - sx * a[kz], ay = a[ky] - sy * a[kz];
    const float bx = b[kx] - sx * b[kz], by = b[ky] - sy * b[kz];
    const float cx = c[kx] - sx * c[kz], cy = c[ky] - sy * c[kz];
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    if (u == 0.f || v == 0.f || w == 0.f) {
        u = float(double(cx) * double(by) - double(cy) * double(bx));
        v = float(double(ax) * double(cy) - double(ay) * double(cx));
        w = float(double(bx) * double(ay) - double(by) * double(ax));
    }
    if ((u < 0.f || v < 0.f || w < 0.f) && (u > 0.f || v > 0.f || w > 0.f)) return false;
    const float det = u + v + w;
    if (det == 0.f || !std::isfinite(det)) return false;
    const float az = sz * a[kz], bz = sz * b[kz], cz = sz * c[kz];
    const float tt = u * az + v * bz + w * cz;
    const float inv = 1.f / det;
    const float t = tt * inv;
    if (!(t > ray.tmin && t <= ray.tmax)) return false;
    t_out = t;
    b1_out = v * inv;
    b2_out = w * inv;
    return true;
}

}  // namespace ntraycer
