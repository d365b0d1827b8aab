#pragma once
/// Definitions of material.h's functions, inline so that a kernel compiled for another
/// instruction set (renderer.cpp's AVX2 tile kernel) inlines them instead of calling the
/// baseline copies. Included by material.h only.
#include <type_traits>
#include <utility>

#include "ntraycer/core/error.h"
#include "ntraycer/core/sampling.h"

namespace ntraycer {

namespace ggx {

inline float d(const Vec3& m, float alpha) {
    if (m.z <= 0.f) return 0.f;
    float a2 = alpha * alpha;
    float t = m.z * m.z * (a2 - 1.f) + 1.f;
    return a2 / (kPi * t * t);
}

inline float lambda(const Vec3& w, float alpha) {
    float cos2 = w.z * w.z;
    float sin2 = std::max(0.f, 1.f - cos2);
    if (sin2 == 0.f) return 0.f;
    float tan2 = sin2 / cos2;
    return 0.5f * (std::sqrt(1.f + alpha * alpha * tan2) - 1.f);
}

inline Vec3 sample_visible_normal(const Vec3& wo, float alpha, Vec2 u) {
    Vec3 vh = glm::normalize(Vec3(alpha * wo.x, alpha * wo.y, wo.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    Vec3 t1 = lensq > 0.f ? Vec3(-vh.y, vh.x, 0.f) / std::sqrt(lensq) : Vec3(1.f, 0.f, 0.f);
    Vec3 t2 = glm::cross(vh, t1);
    float r = std::sqrt(u.x);
    const SinCos phi = sincos_turn(u.y);
    float p1 = r * phi.c;
    float p2 = r * phi.s;
    float s = 0.5f * (1.f + vh.z);
    p2 = (1.f - s) * safe_sqrt(1.f - p1 * p1) + s * p2;
    Vec3 nh = p1 * t1 + p2 * t2 + safe_sqrt(1.f - p1 * p1 - p2 * p2) * vh;
    return glm::normalize(Vec3(alpha * nh.x, alpha * nh.y, std::max(1e-7f, nh.z)));
}

}  // namespace ggx

inline float fresnel_dielectric(float cos_i, float eta) {
    cos_i = std::clamp(cos_i, 0.f, 1.f);
    float sin2_t = (1.f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.f) return 1.f;
    float cos_t = safe_sqrt(1.f - sin2_t);
    float r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return std::clamp(0.5f * (r_parl * r_parl + r_perp * r_perp), 0.f, 1.f);
}

namespace material_detail {

inline Color schlick(const Color& f0, float cos_theta) {
    float m = std::clamp(1.f - cos_theta, 0.f, 1.f);
    float m5 = (m * m) * (m * m) * m;
    return f0 + (Color(1.f) - f0) * m5;
}

/// The diffuse lobe of Lambertian and Emissive.
inline bool sample_diffuse(const Color& albedo, const Vec3& wo, Vec2 u, BsdfSample& out) {
    if (is_black(albedo) || wo.z <= 0.f) return false;
    out.wi = sample_cosine_hemisphere(u);
    if (out.wi.z <= 0.f) return false;
    out.pdf = out.wi.z * kInvPi;
    out.weight = albedo;
    out.delta = false;
    return true;
}
inline Color eval_diffuse(const Color& albedo, const Vec3& wi) { return albedo * (kInvPi * wi.z); }
inline float pdf_diffuse(const Color& albedo, const Vec3& wi) {
    return is_black(albedo) ? 0.f : wi.z * kInvPi;
}

}  // namespace material_detail

// Lambertian

inline bool Lambertian::sample(const Vec3& wo, bool, Vec2 u, float, BsdfSample& out) const {
    return material_detail::sample_diffuse(albedo, wo, u, out);
}
inline Color Lambertian::eval(const Vec3& wo, const Vec3& wi, bool) const {
    if (wo.z <= 0.f || wi.z <= 0.f) return Color(0.f);
    return material_detail::eval_diffuse(albedo, wi);
}
inline float Lambertian::pdf(const Vec3& wo, const Vec3& wi, bool) const {
    if (wo.z <= 0.f || wi.z <= 0.f) return 0.f;
    return material_detail::pdf_diffuse(albedo, wi);
}

// Metal

inline bool Metal::is_delta() const { return fuzz < kDeltaFuzz; }

inline bool Metal::sample(const Vec3& wo, bool, Vec2 u, float, BsdfSample& out) const {
    if (wo.z <= 0.f) return false;
    if (fuzz < kDeltaFuzz) {
        out.wi = Vec3(-wo.x, -wo.y, wo.z);
        out.weight = material_detail::schlick(albedo, wo.z);
        out.pdf = 1.f;
        out.delta = true;
        return true;
    }
    Vec3 wm = ggx::sample_visible_normal(wo, fuzz, u);
    float wo_m = glm::dot(wo, wm);
    if (wo_m <= 0.f) return false;
    Vec3 wi = 2.f * wo_m * wm - wo;
    if (wi.z <= 0.f) return false;  // below the surface: absorbed
    float lo = ggx::lambda(wo, fuzz), li = ggx::lambda(wi, fuzz);
    out.wi = wi;
    out.pdf = ggx::d(wm, fuzz) / ((1.f + lo) * 4.f * wo.z);
    out.weight = material_detail::schlick(albedo, wo_m) * ((1.f + lo) / (1.f + lo + li));
    out.delta = false;
    return out.pdf > 0.f && std::isfinite(out.pdf);
}

inline Color Metal::eval(const Vec3& wo, const Vec3& wi, bool) const {
    if (fuzz < kDeltaFuzz || wo.z <= 0.f || wi.z <= 0.f) return Color(0.f);
    Vec3 wm = glm::normalize(wo + wi);
    float g = 1.f / (1.f + ggx::lambda(wo, fuzz) + ggx::lambda(wi, fuzz));
    float dm = ggx::d(wm, fuzz);
    return material_detail::schlick(albedo, glm::dot(wo, wm)) * (dm * g / (4.f * wo.z));
}

inline float Metal::pdf(const Vec3& wo, const Vec3& wi, bool) const {
    if (fuzz < kDeltaFuzz || wo.z <= 0.f || wi.z <= 0.f) return 0.f;
    Vec3 wm = glm::normalize(wo + wi);
    return ggx::d(wm, fuzz) / ((1.f + ggx::lambda(wo, fuzz)) * 4.f * wo.z);
}

// Dielectric

inline bool Dielectric::sample(const Vec3& wo, bool front, Vec2, float uc, BsdfSample& out) const {
    float cos_o = wo.z;
    if (cos_o <= 0.f) return false;
    float eta = front ? ior : 1.f / ior;
    float f = fresnel_dielectric(cos_o, eta);
    out.delta = true;
    if (uc < f) {
        out.wi = Vec3(-wo.x, -wo.y, wo.z);
        out.weight = Color(1.f);
        out.pdf = f;
        return true;
    }
    float sin2_t = (1.f - cos_o * cos_o) / (eta * eta);
    float cos_t = safe_sqrt(1.f - sin2_t);
    out.wi = glm::normalize(Vec3(-wo.x / eta, -wo.y / eta, -cos_t));
    out.weight = Color(1.f / (eta * eta));  // radiance scales with 1/eta^2 across the interface
    out.pdf = 1.f - f;
    return out.pdf > 0.f;
}

// Emissive

inline bool Emissive::sample(const Vec3& wo, bool, Vec2 u, float, BsdfSample& out) const {
    return material_detail::sample_diffuse(albedo, wo, u, out);
}
inline Color Emissive::eval(const Vec3& wo, const Vec3& wi, bool) const {
    if (wo.z <= 0.f || wi.z <= 0.f) return Color(0.f);
    return material_detail::eval_diffuse(albedo, wi);
}
inline float Emissive::pdf(const Vec3& wo, const Vec3& wi, bool) const {
    if (wo.z <= 0.f || wi.z <= 0.f) return 0.f;
    return material_detail::pdf_diffuse(albedo, wi);
}

// Dispatch over the closed set

template <MaterialSet S, typename F>
decltype(auto) visit_material(F&& f, const Material& m) {
    if constexpr (S == MaterialSet::All) {
        return std::visit(std::forward<F>(f), m);
    } else {
        static_assert(std::variant_size_v<Material> == 5 &&
                          std::is_same_v<std::variant_alternative_t<4, Material>, Pbr>,
                      "MaterialSet::Seed covers the alternatives before Pbr");
        switch (m.index()) {
            case 0:
                return f(*std::get_if<0>(&m));
            case 1:
                return f(*std::get_if<1>(&m));
            case 2:
                return f(*std::get_if<2>(&m));
            case 3:
                return f(*std::get_if<3>(&m));
        }
        NT_UNREACHABLE();
    }
}

template <MaterialSet S>
inline bool is_delta(const Material& m) {
    return visit_material<S>([](const auto& x) { return x.is_delta(); }, m);
}

template <MaterialSet S>
inline bool sample(const Material& m, const Vec3& wo, bool front, Vec2 u, float uc,
                   BsdfSample& out) {
    return visit_material<S>([&](const auto& x) { return x.sample(wo, front, u, uc, out); }, m);
}

template <MaterialSet S>
inline Color eval(const Material& m, const Vec3& wo, const Vec3& wi, bool front) {
    return visit_material<S>([&](const auto& x) { return x.eval(wo, wi, front); }, m);
}

template <MaterialSet S>
inline float pdf(const Material& m, const Vec3& wo, const Vec3& wi, bool front) {
    return visit_material<S>([&](const auto& x) { return x.pdf(wo, wi, front); }, m);
}

template <MaterialSet S>
inline Color eval_pdf(const Material& m, const Vec3& wo, const Vec3& wi, bool front,
                      float& pdf_out) {
    return visit_material<S>(
        [&](const auto& x) -> Color {
            if constexpr (requires { x.eval_pdf(wo, wi, front, pdf_out); }) {
                return x.eval_pdf(wo, wi, front, pdf_out);  // one set-up for both
            } else {
                pdf_out = x.pdf(wo, wi, front);
                return x.eval(wo, wi, front);
            }
        },
        m);
}

inline bool transmits(const Material& m) {
    return std::visit([](const auto& x) { return x.transmits(); }, m);
}

inline Color absorption(const Material& m) {
    return std::visit([](const auto& x) { return x.absorption(); }, m);
}

inline bool bends_shading_normal(const Material& m) {
    return std::visit([](const auto& x) { return x.bends_shading_normal(); }, m);
}

template <MaterialSet S>
inline Color denoise_albedo(const Material& m) {
    const Color a = visit_material<S>([](const auto& x) { return x.denoise_albedo(); }, m);
    return glm::clamp(a, Color(0.f), Color(1.f));
}

inline Emission emission(const Material& m) {
    return std::visit([](const auto& x) { return x.emission(); }, m);
}

template <MaterialSet S>
inline Color emitted(const Material& m, bool front) {
    const Emission e = visit_material<S>([](const auto& x) { return x.emission(); }, m);
    return (front || e.two_sided) ? e.radiance : Color(0.f);
}

}  // namespace ntraycer

#include "ntraycer/material/pbr_impl.h"
