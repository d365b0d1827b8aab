#pragma once
/// Warps from the unit square to directions and shapes, with their densities.
#include "ntraycer/core/math.h"

namespace ntraycer {

/// Uniform point on the unit disk (Shirley-Chiu concentric map).
inline Vec2 sample_concentric_disk(Vec2 u) {
    Vec2 o = 2.f * u - Vec2(1.f);
    if (o.x == 0.f && o.y == 0.f) return Vec2(0.f);
    float r, theta;
    if (std::abs(o.x) > std::abs(o.y)) {
        r = o.x;
        theta = (kPi / 4.f) * (o.y / o.x);
    } else {
        r = o.y;
        theta = kPi / 2.f - (kPi / 4.f) * (o.x / o.y);
    }
    return r * Vec2(std::cos(theta), std::sin(theta));
}

/// Cosine-weighted direction on the +z hemisphere; pdf = cos(theta)/pi.
inline Vec3 sample_cosine_hemisphere(Vec2 u) {
    Vec2 d = sample_concentric_disk(u);
    float z = safe_sqrt(1.f - d.x * d.x - d.y * d.y);
    return {d.x, d.y, z};
}

/// Uniform direction on the unit sphere; pdf = 1/(4 pi).
inline Vec3 sample_uniform_sphere(Vec2 u) {
    float z = 1.f - 2.f * u.x;
    float r = safe_sqrt(1.f - z * z);
    float phi = 2.f * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

/// Uniform barycentrics (b1, b2) on a triangle (Heitz 2019 low-distortion map).
inline Vec2 sample_uniform_triangle(Vec2 u) {
    float b0, b1;
    if (u.x < u.y) {
        b0 = u.x / 2.f;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.f;
        b0 = u.x - b1;
    }
    return {b1, 1.f - b0 - b1};
}

/// Power heuristic (beta = 2) weight of strategy f against g.
inline float power_heuristic(float pdf_f, float pdf_g) {
    float f = pdf_f * pdf_f, g = pdf_g * pdf_g;
    if (std::isinf(f)) return 1.f;
    return (f + g) > 0.f ? f / (f + g) : 0.f;
}

}  // namespace ntraycer
