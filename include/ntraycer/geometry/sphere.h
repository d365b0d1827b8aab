#pragma once
/// Sphere: numerically careful intersection, surface point, and light sampling (cone of the
/// visible cap from outside, uniform area from inside).
#include "ntraycer/core/frame.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/hit.h"

namespace ntraycer {

/// World-space sphere; front side is outside (normal points away from the centre).
struct Sphere {
    Vec3 center;            ///< centre
    float radius = 1.f;     ///< radius > 0
    uint32_t material = 0;  ///< material index
    int32_t light = -1;     ///< light index, -1 if not emissive

    /// Bounding box, rounded outward: the intersection works in double on the exact centre +-
    /// radius, and center -+ radius in float, rounded to nearest, can lie half an ulp inside it
    /// (a ray ending just past the sphere's extreme point then missed the box: test_accel.cpp).
    Aabb bounds() const {
        Aabb b;
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = next_float_down(center[a] - radius);
            b.hi[a] = next_float_up(center[a] + radius);
        }
        return b;
    }
    /// Surface area.
    float area() const { return 4.f * kPi * radius * radius; }

    /// Nearest hit in (ray.tmin, ray.tmax]. The discriminant is formed from the distance of the
    /// centre to the ray line and the roots with the stable q formula (Haines et al., "Precision
    /// Improvements for Ray/Sphere Intersection", Ray Tracing Gems ch. 7).
    bool intersect(const Ray& ray, Hit& hit) const {
        // Double precision: o - c and |f|^2 - r^2 cancel badly in float for large spheres seen
        // from close by (a planet used as ground).
        glm::dvec3 f = glm::dvec3(ray.o) - glm::dvec3(center);
        glm::dvec3 d(ray.d);
        double a = glm::dot(d, d);
        double b = glm::dot(f, d);  // half of the usual b
        glm::dvec3 l = f - (b / a) * d;
        double r = radius;
        double disc = r * r - glm::dot(l, l);
        if (disc < 0.0) return false;
        double c = glm::dot(f, f) - r * r;
        double q = -b - std::copysign(std::sqrt(a * disc), b);
        double t0 = q != 0.0 ? c / q : 0.0;
        double t1 = q / a;
        if (t0 > t1) std::swap(t0, t1);
        float t = float(t0);
        if (!(t > ray.tmin && t <= ray.tmax)) {
            t = float(t1);
            if (!(t > ray.tmin && t <= ray.tmax)) return false;
        }
        hit.t = t;
        return true;
    }
    /// Error bound of a point produced by surface_point() or sample(): the re-projection is
    /// accurate to a few ULPs of the radius, plus the rounding of adding the centre.
    Vec3 point_error(const Vec3& p) const {
        return gamma_bound(6) * (abs3(center) + abs3(p - center)) + gamma_bound(2) * abs3(p);
    }
    /// Hit position re-projected onto the surface (removes most of the error in o + t*d).
    Vec3 surface_point(const Vec3& p_approx) const {
        Vec3 d = p_approx - center;
        float len = glm::length(d);
        return len > 0.f ? center + d * (radius / len) : center + Vec3(0.f, radius, 0.f);
    }

    /// 1 - cos(theta_max) of the cone subtended from ref, computed without cancellation;
    /// negative when ref is inside or on the sphere (within rounding), where the cone would be a
    /// hemisphere whose apex lies on the surface; those points use area sampling instead.
    float one_minus_cos_max(const Vec3& ref) const {
        float dc2 = glm::dot(ref - center, ref - center);
        float r2 = radius * radius;
        if (dc2 <= r2 * 1.0001f) return -1.f;
        float sin2 = r2 / dc2;
        if (sin2 < 0.00068523f) return 0.5f * sin2 + 0.125f * sin2 * sin2;
        return 1.f - std::sqrt(1.f - sin2);
    }

    /// Samples a point on the sphere as seen from ref; pdf in solid angle at ref.
    LightSample sample(const Vec3& ref, Vec2 u) const {
        LightSample ls;
        float omc_max = one_minus_cos_max(ref);
        if (omc_max < 0.f) {
            // Inside: uniform on the whole surface, converted to solid angle.
            Vec3 n = sample_uniform_sphere(u);
            ls.p = center + radius * n;
            ls.err = point_error(ls.p);
            ls.n = n;
            Vec3 d = ls.p - ref;
            ls.dist = glm::length(d);
            if (ls.dist == 0.f) return ls;
            ls.wi = d / ls.dist;
            float cosl = std::abs(glm::dot(n, ls.wi));
            ls.pdf = cosl > 0.f ? ls.dist * ls.dist / (cosl * area()) : 0.f;
            return ls;
        }
        // Outside: uniform in the cone of directions that see the sphere (pbrt-v4's construction).
        Vec3 wc = center - ref;
        float dc = glm::length(wc);
        wc /= dc;
        float sin2_max = radius * radius / (dc * dc);
        float sin_max = std::sqrt(sin2_max);
        float omc = u.x * omc_max;
        float cos_theta = 1.f - omc;
        float sin2_theta = omc * (2.f - omc);
        float cos_alpha = sin2_theta / sin_max + cos_theta * safe_sqrt(1.f - sin2_theta / sin2_max);
        float sin_alpha = safe_sqrt(1.f - cos_alpha * cos_alpha);
        const SinCos phi = sincos_turn(u.y);
        Frame fr = Frame::from_z(wc);
        Vec3 n = -fr.to_world(Vec3(sin_alpha * phi.c, sin_alpha * phi.s, cos_alpha));
        ls.p = center + radius * n;
        ls.err = point_error(ls.p);
        ls.n = n;
        Vec3 d = ls.p - ref;
        ls.dist = glm::length(d);
        if (!(ls.dist > 0.f)) return ls;
        ls.wi = d / ls.dist;
        ls.pdf = 1.f / (2.f * kPi * omc_max);
        return ls;
    }
    /// Solid-angle pdf that sample() would produce the surface point p (normal n) from ref.
    float pdf(const Vec3& ref, const Vec3& p, const Vec3& n) const {
        float omc_max = one_minus_cos_max(ref);
        if (omc_max >= 0.f) return 1.f / (2.f * kPi * omc_max);
        Vec3 d = p - ref;
        float dist2 = glm::dot(d, d);
        float cosl = std::abs(glm::dot(n, d)) / std::sqrt(dist2);
        return cosl > 0.f ? dist2 / (cosl * area()) : 0.f;
    }
};

}  // namespace ntraycer
