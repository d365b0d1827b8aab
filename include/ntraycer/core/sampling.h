#pragma once
/// Warps from the unit square to directions and shapes, with their densities.
#include "ntraycer/core/math.h"

namespace ntraycer {

/// A sine and a cosine.
struct SinCos {
    float s, c;
};

/// sin(x) and cos(x) for |x| <= pi / 4, as polynomials: sin x = x + x^3 p(x^2) and
/// cos x = 1 - x^2 / 2 + x^4 q(x^2), p and q of degree 2 with minimax coefficients (fitted by
/// tools/fit_sincos.py). Within 0.76 and 1.22 ulp of the exact values (test_geometry.cpp bounds
/// them); no call and no range reduction, which libm's sincosf needs for any argument.
inline SinCos sincos_quarter(float x) {
    const float z = x * x;
    const float p = -0x1.555546p-3f + z * (0x1.11073ap-7f + z * -0x1.9943e0p-13f);
    const float q = 0x1.55554ap-5f + z * (-0x1.6c0c34p-10f + z * 0x1.99eb9cp-16f);
    return {x + (x * z) * p, (1.f - 0.5f * z) + (z * z) * q};
}

/// sin(2 pi u) and cos(2 pi u) for u in [0, 1] (a uniformly drawn angle; not NaN): whole
/// quarter turns k = round(4 u) taken off exactly, sincos_quarter of the rest, rotated by k
/// quarter turns. Within 1.95 ulp of the exact values, relative even near the zeros
/// (test_geometry.cpp), where rounding 2 pi u to a float first, as libm's argument, costs all
/// relative accuracy.
inline SinCos sincos_turn(float u) {
    const float t = 4.f * u;  // exact
    const int k = int(t + 0.5f);
    const SinCos q = sincos_quarter((t - float(k)) * (kPi / 2.f));  // t - k exact
    // sin(k pi/2 + r), cos(k pi/2 + r): (s, c), (c, -s), (-s, -c), (-c, s) for k mod 4 = 0..3.
    const bool odd = k & 1;
    const float s = odd ? q.c : q.s, c = odd ? q.s : q.c;
    return {(k & 2) ? -s : s, ((k + 1) & 2) ? -c : c};
}

/// Uniform point on the unit disk (Shirley-Chiu concentric map).
inline Vec2 sample_concentric_disk(Vec2 u) {
    Vec2 o = 2.f * u - Vec2(1.f);
    if (o.x == 0.f && o.y == 0.f) return Vec2(0.f);
    // The angle is (pi / 4) (y / x), or pi / 2 - (pi / 4) (x / y): its cosine and sine are the
    // cosine and sine, or the sine and cosine, of an angle within [-pi / 4, pi / 4].
    if (std::abs(o.x) > std::abs(o.y)) {
        const SinCos t = sincos_quarter((kPi / 4.f) * (o.y / o.x));
        return o.x * Vec2(t.c, t.s);
    }
    const SinCos t = sincos_quarter((kPi / 4.f) * (o.x / o.y));
    return o.y * Vec2(t.s, t.c);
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
    const SinCos phi = sincos_turn(u.y);
    return {r * phi.c, r * phi.s, z};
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
