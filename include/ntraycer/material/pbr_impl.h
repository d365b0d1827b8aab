#pragma once
/// Definitions of Pbr's members (pbr.h), inline like the other materials' (material_impl.h
/// includes this file at its end).
#include "ntraycer/material/ggx_energy.h"

namespace ntraycer {

namespace pbr_detail {

/// (1 - c)^5, Schlick's weight, for c clamped to [0, 1].
inline float schlick_weight(float c) {
    const float m = std::clamp(1.f - c, 0.f, 1.f);
    return (m * m) * (m * m) * m;
}
inline Color schlick(const Color& f0, float c) {
    return f0 + (Color(1.f) - f0) * schlick_weight(c);
}
inline float schlick(float f0, float c) { return f0 + (1.f - f0) * schlick_weight(c); }
inline float max3(const Color& c) { return std::max(c.x, std::max(c.y, c.z)); }

/// Bilinear lookup of a table sampled at x = i / (kSize - 1), x in [0, 1].
inline float table_lerp(const float* row0, const float* row1, float ty, float x) {
    const float fx = std::clamp(x, 0.f, 1.f) * float(ggx_energy::kSize - 1);
    const int i = std::min(int(fx), ggx_energy::kSize - 2);
    const float tx = fx - float(i);
    const float a = row0[i] + (row0[i + 1] - row0[i]) * tx,
                b = row1[i] + (row1[i + 1] - row1[i]) * tx;
    return a + (b - a) * ty;
}
/// The directional albedo E(mu, alpha) of single-scattering GGX with Fresnel 1 (the table's
/// rows are roughness sqrt(alpha)).
inline float ggx_albedo(float mu, float alpha) {
    const float fa = std::sqrt(std::clamp(alpha, 0.f, 1.f)) * float(ggx_energy::kSize - 1);
    const int j = std::min(int(fa), ggx_energy::kSize - 2);
    return table_lerp(ggx_energy::kGgxAlbedo[j], ggx_energy::kGgxAlbedo[j + 1], fa - float(j), mu);
}
/// Its cosine-weighted average over directions, E_avg(alpha).
inline float ggx_albedo_avg(float alpha) {
    const float fa = std::sqrt(std::clamp(alpha, 0.f, 1.f)) * float(ggx_energy::kSize - 1);
    const int j = std::min(int(fa), ggx_energy::kSize - 2);
    const float t = fa - float(j);
    return ggx_energy::kGgxAlbedoAvg[j] +
           (ggx_energy::kGgxAlbedoAvg[j + 1] - ggx_energy::kGgxAlbedoAvg[j]) * t;
}

/// GGX single scattering D G2 / (4 cos o) for the half vector h of wo and wi (both above).
inline float ggx_reflect(const Vec3& wo, const Vec3& wi, const Vec3& h, float alpha) {
    return ggx::d(h, alpha) /
           ((1.f + ggx::lambda(wo, alpha) + ggx::lambda(wi, alpha)) * 4.f * wo.z);
}
/// Density of a reflection sampled by visible normals with half vector h: G1(wo) D(h) / (4 cos o).
inline float ggx_reflect_pdf(const Vec3& wo, const Vec3& h, float alpha) {
    return ggx::d(h, alpha) / ((1.f + ggx::lambda(wo, alpha)) * 4.f * wo.z);
}

/// What the lobes of a Pbr material are for one wo: weights, Fresnel at wo, the probabilities
/// sampling picks them with.
struct Lobes {
    float a = 0.f, ac = 0.f;  ///< GGX alphas of the specular and clearcoat lobes
    bool spec_delta = false, coat_delta = false;
    bool volume = false;  ///< transmission refracts (KHR_materials_volume)
    float eta = 1.f;      ///< n_transmitted / n_incident for a refracting transmission
    Color f0d{0.f};       ///< dielectric f0 (x specular colour, clamped)
    float s = 1.f;        ///< specular factor
    float kd = 0.f, kt = 0.f, m = 0.f;  ///< diffuse, transmission and metal weights
    float cc = 0.f;                     ///< clearcoat
    Color base{0.f};
    Color fms{0.f};                ///< Kulla-Conty's Fresnel factor of the multiple-scattering term
    float e_o = 1.f, e_avg = 1.f;  ///< GGX albedo at wo and its average
    float p_spec = 0.f, p_ms = 0.f, p_diff = 0.f, p_trans = 0.f, p_coat = 0.f;  ///< sum to 1
    bool any = false;  ///< some lobe can reflect or transmit

    /// The dielectric layer's Fresnel at cos c: thin or opaque, specular x Schlick(f0d); with a
    /// volume, specular x the exact Fresnel of eta (total internal reflection included) x the
    /// specular colour, clamped to 1.
    Color fresnel_d(float c) const {
        if (!volume) return s * schlick(f0d, c);
        return s * glm::min(Color(fresnel_dielectric(c, eta)) * f0d, Color(1.f));
    }
    /// Attenuation of the layers under the clearcoat, for light crossing it at cos o and cos i.
    float coat_attenuation(float co, float ci) const {
        if (cc == 0.f) return 1.f;
        return (1.f - cc * schlick(0.04f, co)) * (1.f - cc * schlick(0.04f, ci));
    }
    /// The reflection's Fresnel mix of dielectric and conductor at cos c.
    Color fresnel_spec(float c) const { return (1.f - m) * fresnel_d(c) + m * schlick(base, c); }
};

inline Lobes lobes(const Pbr& p, const Vec3& wo, bool front) {
    Lobes L;
    L.a = p.roughness * p.roughness;
    L.ac = p.clearcoat_roughness * p.clearcoat_roughness;
    L.spec_delta = L.a < kDeltaAlpha;
    L.coat_delta = L.ac < kDeltaAlpha;
    L.m = std::clamp(p.metallic, 0.f, 1.f);
    const float t = std::clamp(p.transmission, 0.f, 1.f);
    L.kd = (1.f - L.m) * (1.f - t);
    L.kt = (1.f - L.m) * t;
    L.cc = std::clamp(p.clearcoat, 0.f, 1.f);
    L.base = p.base_color;
    L.s = std::clamp(p.specular, 0.f, 1.f);
    L.volume = L.kt > 0.f && !p.thin_walled;
    const float ior = std::max(p.ior, 1.f);
    L.eta = front ? ior : 1.f / ior;
    if (L.volume) {
        L.f0d = glm::min(p.specular_color, Color(1.f));  // a tint of the exact Fresnel
    } else {
        const float r = (ior - 1.f) / (ior + 1.f);
        L.f0d = glm::min(r * r * p.specular_color, Color(1.f));
    }
    const float co = std::clamp(wo.z, 0.f, 1.f);
    if (L.m > 0.f && !L.spec_delta) {
        L.e_o = ggx_albedo(co, L.a);
        L.e_avg = ggx_albedo_avg(L.a);
        const Color f_avg = L.base + (Color(1.f) - L.base) * (1.f / 21.f);  // of Schlick's F
        L.fms = f_avg * f_avg * L.e_avg / (Color(1.f) - f_avg * (1.f - L.e_avg));
    }
    // Lobe probabilities from the weights at wo; every lobe that can contribute keeps at least
    // a small one, so the mixture density is positive wherever the BSDF is.
    const Color fd_o = L.fresnel_d(co);
    const float att = 1.f - L.cc * schlick(0.04f, co);
    const float base_max = max3(L.base);
    float w_spec = 0.f, w_ms = 0.f, w_diff = 0.f, w_trans = 0.f, w_coat = 0.f;
    constexpr float kFloor = 1e-3f;
    if ((1.f - L.m) * L.s > 0.f || L.m > 0.f)
        w_spec =
            std::max(kFloor, att * ((1.f - L.m) * max3(fd_o) + L.m * max3(schlick(L.base, co))));
    if (L.m > 0.f && !L.spec_delta)
        w_ms = std::max(kFloor, att * L.m * max3(L.fms) * (1.f - L.e_o));
    if (L.kd > 0.f && base_max > 0.f)
        w_diff = std::max(kFloor, att * L.kd * (1.f - max3(fd_o)) * base_max);
    if (L.kt > 0.f && base_max > 0.f)
        w_trans = std::max(kFloor, att * L.kt * (1.f - max3(fd_o)) * base_max);
    if (L.cc > 0.f) w_coat = std::max(kFloor, L.cc * schlick(0.04f, co));
    const float sum = w_spec + w_ms + w_diff + w_trans + w_coat;
    L.any = sum > 0.f && !p.unlit;
    if (L.any) {
        L.p_spec = w_spec / sum;
        L.p_ms = w_ms / sum;
        L.p_diff = w_diff / sum;
        L.p_trans = w_trans / sum;
        L.p_coat = w_coat / sum;
    }
    return L;
}

/// The refracting transmission's half vector for wo above and wi below, facing wo (h.z > 0), or
/// false where wi cannot be a refraction of wo through a microfacet.
inline bool refraction_half(const Vec3& wo, const Vec3& wi, float eta, Vec3& h) {
    h = wo + eta * wi;
    const float len = glm::length(h);
    if (!(len > 0.f)) return false;
    h /= len;
    if (h.z < 0.f) h = -h;
    return glm::dot(wo, h) > 0.f && glm::dot(wi, h) < 0.f;
}

/// The density of the refracting transmission: D_wo(h) |dh / dwi|.
inline float refraction_pdf(const Vec3& wo, const Vec3& wi, const Vec3& h, float eta, float alpha) {
    const float co = glm::dot(wo, h), ci = glm::dot(wi, h);
    const float denom = (co + eta * ci) * (co + eta * ci);
    if (!(denom > 0.f)) return 0.f;
    const float d_wo = ggx::d(h, alpha) * co / ((1.f + ggx::lambda(wo, alpha)) * wo.z);
    return d_wo * eta * eta * std::abs(ci) / denom;
}

}  // namespace pbr_detail

inline bool Pbr::is_delta() const {
    const bool spec_delta = roughness * roughness < kDeltaAlpha;
    const bool diffuse =
        (1.f - metallic) * (1.f - transmission) > 0.f && pbr_detail::max3(base_color) > 0.f;
    const bool coat = clearcoat > 0.f && clearcoat_roughness * clearcoat_roughness >= kDeltaAlpha;
    return spec_delta && !diffuse && !coat && !unlit;
}

namespace pbr_detail {

/// Pbr::eval with the lobes at wo already set up (sample() evaluates what it sampled with the
/// lobes it chose from, instead of setting them up again).
inline Color eval_lobes(const Lobes& L, const Vec3& wo, const Vec3& wi) {
    if (wo.z <= 0.f || wi.z == 0.f || !L.any) return Color(0.f);
    Color f(0.f);
    if (wi.z > 0.f) {  // reflection
        const Vec3 h = glm::normalize(wo + wi);
        const float c = glm::dot(wo, h);
        const float att = L.coat_attenuation(wo.z, wi.z);
        if (!L.spec_delta) f += att * ggx_reflect(wo, wi, h, L.a) * L.fresnel_spec(c);
        if (L.p_ms > 0.f)
            f += att * L.m * L.fms *
                 ((1.f - L.e_o) * (1.f - ggx_albedo(wi.z, L.a)) / (kPi * (1.f - L.e_avg)) * wi.z);
        if (L.kd > 0.f) f += att * L.kd * (1.f - max3(L.fresnel_d(c))) * L.base * (kInvPi * wi.z);
        if (L.cc > 0.f && !L.coat_delta)
            f += Color(L.cc * ggx_reflect(wo, wi, h, L.ac) * schlick(0.04f, c));
        return f;
    }
    if (L.kt == 0.f || L.spec_delta) return f;  // transmission: a delta lobe or none
    const float att = L.coat_attenuation(wo.z, -wi.z);
    if (!L.volume) {  // thin: the reflection lobe mirrored through the surface
        const Vec3 wr(wi.x, wi.y, -wi.z);
        const Vec3 h = glm::normalize(wo + wr);
        const float c = glm::dot(wo, h);
        return att * L.kt * (1.f - max3(L.fresnel_d(c))) * L.base * ggx_reflect(wo, wr, h, L.a);
    }
    Vec3 h;
    if (!refraction_half(wo, wi, L.eta, h)) return f;
    const float co = glm::dot(wo, h), ci = glm::dot(wi, h);
    const float denom = (co + L.eta * ci) * (co + L.eta * ci);
    const float g = 1.f / (1.f + ggx::lambda(wo, L.a) + ggx::lambda(wi, L.a));
    return att * L.kt * (1.f - max3(L.fresnel_d(co))) * L.base *
           (ggx::d(h, L.a) * g * co * std::abs(ci) / (denom * wo.z));
}

/// Pbr::pdf with the lobes at wo already set up.
inline float pdf_lobes(const Lobes& L, const Vec3& wo, const Vec3& wi) {
    if (wo.z <= 0.f || wi.z == 0.f || !L.any) return 0.f;
    if (wi.z > 0.f) {
        const Vec3 h = glm::normalize(wo + wi);
        float p = (L.p_diff + L.p_ms) * wi.z * kInvPi;
        if (!L.spec_delta) p += L.p_spec * ggx_reflect_pdf(wo, h, L.a);
        if (L.p_coat > 0.f && !L.coat_delta) p += L.p_coat * ggx_reflect_pdf(wo, h, L.ac);
        return p;
    }
    if (L.p_trans == 0.f || L.spec_delta) return 0.f;
    if (!L.volume) {
        const Vec3 wr(wi.x, wi.y, -wi.z);
        return L.p_trans * ggx_reflect_pdf(wo, glm::normalize(wo + wr), L.a);
    }
    Vec3 h;
    if (!refraction_half(wo, wi, L.eta, h)) return 0.f;
    return L.p_trans * refraction_pdf(wo, wi, h, L.eta, L.a);
}

}  // namespace pbr_detail

inline Color Pbr::eval(const Vec3& wo, const Vec3& wi, bool front) const {
    using namespace pbr_detail;
    if (wo.z <= 0.f || wi.z == 0.f) return Color(0.f);
    return eval_lobes(lobes(*this, wo, front), wo, wi);
}

inline Color Pbr::eval_pdf(const Vec3& wo, const Vec3& wi, bool front, float& pdf_out) const {
    using namespace pbr_detail;
    pdf_out = 0.f;
    if (wo.z <= 0.f || wi.z == 0.f) return Color(0.f);
    const Lobes L = lobes(*this, wo, front);
    pdf_out = pdf_lobes(L, wo, wi);
    return eval_lobes(L, wo, wi);
}

inline float Pbr::pdf(const Vec3& wo, const Vec3& wi, bool front) const {
    using namespace pbr_detail;
    if (wo.z <= 0.f || wi.z == 0.f) return 0.f;
    return pdf_lobes(lobes(*this, wo, front), wo, wi);
}

inline bool Pbr::sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const {
    using namespace pbr_detail;
    if (wo.z <= 0.f) return false;
    const Lobes L = lobes(*this, wo, front);
    if (!L.any) return false;
    // Pick a lobe by uc; a delta lobe gives its direction and weight directly.
    const float c1 = L.p_spec, c2 = c1 + L.p_coat, c3 = c2 + L.p_trans, c4 = c3 + L.p_ms;
    Vec3 wi;
    if (uc < c1) {
        if (L.spec_delta) {
            out.wi = Vec3(-wo.x, -wo.y, wo.z);
            out.weight = L.coat_attenuation(wo.z, wo.z) * L.fresnel_spec(wo.z) / L.p_spec;
            out.pdf = L.p_spec;
            out.delta = true;
            return true;
        }
        const Vec3 h = ggx::sample_visible_normal(wo, L.a, u);
        wi = 2.f * glm::dot(wo, h) * h - wo;
        if (wi.z <= 0.f) return false;
    } else if (uc < c2) {
        if (L.coat_delta) {
            out.wi = Vec3(-wo.x, -wo.y, wo.z);
            out.weight = Color(L.cc * schlick(0.04f, wo.z) / L.p_coat);
            out.pdf = L.p_coat;
            out.delta = true;
            return true;
        }
        const Vec3 h = ggx::sample_visible_normal(wo, L.ac, u);
        wi = 2.f * glm::dot(wo, h) * h - wo;
        if (wi.z <= 0.f) return false;
    } else if (uc < c3) {
        if (L.spec_delta) {  // straight through (thin) or refracted by the smooth surface
            float weight_scale = 1.f;
            if (!L.volume) {
                out.wi = -wo;
            } else {
                const float sin2_t = (1.f - wo.z * wo.z) / (L.eta * L.eta);
                if (sin2_t >= 1.f) return false;  // total internal reflection: the spec lobe's
                const float cos_t = safe_sqrt(1.f - sin2_t);
                out.wi = glm::normalize(Vec3(-wo.x / L.eta, -wo.y / L.eta, -cos_t));
                weight_scale = 1.f / (L.eta * L.eta);  // radiance across the interface
            }
            out.weight = L.coat_attenuation(wo.z, std::abs(out.wi.z)) * L.kt *
                         (1.f - max3(L.fresnel_d(wo.z))) * L.base * (weight_scale / L.p_trans);
            out.pdf = L.p_trans;
            out.delta = true;
            return true;
        }
        const Vec3 h = ggx::sample_visible_normal(wo, L.a, u);
        const float co = glm::dot(wo, h);
        if (!L.volume) {
            wi = 2.f * co * h - wo;
            if (wi.z <= 0.f) return false;
            wi.z = -wi.z;
        } else {
            const float sin2_t = (1.f - co * co) / (L.eta * L.eta);
            if (sin2_t >= 1.f) return false;
            const float cos_t = safe_sqrt(1.f - sin2_t);
            wi = glm::normalize(-wo / L.eta + (co / L.eta - cos_t) * h);
            if (wi.z >= 0.f) return false;
        }
    } else {
        wi = sample_cosine_hemisphere(u);  // diffuse or multiple scattering
        if (wi.z <= 0.f) return false;
        (void)c4;
    }
    out.pdf = pdf_lobes(L, wo, wi);
    if (!(out.pdf > 0.f) || !std::isfinite(out.pdf)) return false;
    out.wi = wi;
    out.weight = eval_lobes(L, wo, wi) / out.pdf;
    out.delta = false;
    return is_finite(out.weight);
}

inline Emission Pbr::emission() const {
    if (unlit) return {base_color, true, true};
    return {emissive, two_sided, false};
}

}  // namespace ntraycer
