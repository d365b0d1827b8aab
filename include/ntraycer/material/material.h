#pragma once
/// The four materials as a closed set (std::variant) with free functions eval / sample / pdf.
/// All directions are in the local shading frame (normal = +z) with wo.z > 0: the caller flips
/// the frame to the side the ray arrives from and says whether that side is the front.
#include <cstdint>
#include <variant>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Ideal diffuse reflector; reflects on both sides.
struct Lambertian {
    Color albedo{0.8f};    ///< reflectance in [0,1]
    int32_t texture = -1;  ///< texture multiplying albedo, -1 for none
};

/// Conductor. fuzz = 0 (below kDeltaFuzz) is a perfect mirror; otherwise a GGX microfacet lobe
/// with roughness alpha = fuzz, sampled by visible normals (Heitz 2018). Fresnel: Schlick with
/// F0 = albedo. Sampled directions below the surface are discarded (absorbed: energy is lost,
/// never gained).
struct Metal {
    Color albedo{0.9f};  ///< F0 reflectance in [0,1]
    float fuzz = 0.f;    ///< GGX alpha in [0,1]
    int32_t texture = -1;  ///< texture multiplying albedo, -1 for none
};

/// Smooth dielectric interface: exact Fresnel, Snell refraction, total internal reflection.
struct Dielectric {
    float ior = 1.5f;  ///< index of refraction inside relative to outside, > 0
};

/// Diffuse area light: emits `emission` from its front side (both with two_sided), and
/// reflects diffusely with `albedo` (default black).
struct Emissive {
    Color emission{1.f};     ///< emitted radiance, linear RGB, >= 0
    bool two_sided = false;  ///< emit from the back side too
    Color albedo{0.f};       ///< diffuse reflectance in [0,1]
    int32_t texture = -1;    ///< texture multiplying albedo, -1 for none
};

/// Any material.
using Material = std::variant<Lambertian, Metal, Dielectric, Emissive>;

inline constexpr float kDeltaFuzz = 1e-3f;  ///< fuzz below this is a perfect mirror

/// Result of sampling a material.
struct BsdfSample {
    Vec3 wi;             ///< sampled incident direction (local)
    Color weight{0.f};   ///< f * |cos wi| / pdf
    float pdf = 0.f;     ///< density of wi (discrete probability for delta lobes)
    bool delta = false;  ///< wi came from a delta (specular) lobe
};

/// True if every lobe of m is a delta distribution (light sampling cannot help).
inline bool is_delta(const Material& m);
/// Samples wi given wo (local, wo.z > 0); `front` says wo is on the primitive's front side.
/// Returns false when no direction is produced (absorption).
inline bool sample(const Material& m, const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out);
/// f(wo, wi) * |cos wi| for non-delta lobes.
inline Color eval(const Material& m, const Vec3& wo, const Vec3& wi);
/// Solid-angle density with which sample() produces wi (non-delta lobes only).
inline float pdf(const Material& m, const Vec3& wo, const Vec3& wi);
/// Radiance emitted toward the viewer; `front` says the viewer is on the front side.
inline Color emitted(const Material& m, bool front);

/// Unpolarised Fresnel reflectance of a dielectric interface, cos_i > 0 on the incident side,
/// eta = n_transmitted / n_incident; 1 under total internal reflection.
inline float fresnel_dielectric(float cos_i, float eta);

/// GGX distribution and masking (exposed for tests).
namespace ggx {
inline float d(const Vec3& m, float alpha);                              ///< normal distribution D(m)
inline float lambda(const Vec3& w, float alpha);                         ///< Smith Lambda
inline Vec3 sample_visible_normal(const Vec3& wo, float alpha, Vec2 u);  ///< VNDF sample
}  // namespace ggx

}  // namespace ntraycer

#include "ntraycer/material/material_impl.h"
