#pragma once
/// The materials as a closed set: each is a small struct with the same members (its name in
/// scene files, sample, eval, pdf, is_delta, emission, transmits, absorption,
/// bends_shading_normal, denoise_albedo), the Material variant
/// lists them all, and the free functions below dispatch with std::visit, so a material that lacks
/// a member, or a variant alternative that is not a material, fails to compile.
///
/// All directions are in the local shading frame (normal = +z) with wo.z > 0: the caller flips
/// the frame to the side the ray arrives from and says whether that side is the front.
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Result of sampling a material.
struct BsdfSample {
    Vec3 wi;             ///< sampled incident direction (local)
    Color weight{0.f};   ///< f * |cos wi| / pdf
    float pdf = 0.f;     ///< density of wi (discrete probability for delta lobes)
    bool delta = false;  ///< wi came from a delta (specular) lobe
};

/// What a material emits: radiance from its front side, and from its back side too if two-sided.
/// Camera-only radiance (an unlit surface) is seen by camera rays alone and lights nothing.
struct Emission {
    Color radiance{0.f};       ///< emitted radiance, linear RGB, >= 0
    bool two_sided = false;    ///< emits from the back side too
    bool camera_only = false;  ///< seen by camera rays only; not a light
};

/// Ideal diffuse reflector; reflects on both sides.
struct Lambertian {
    static constexpr std::string_view kName = "lambertian";  ///< type in scene files
    Color albedo{0.8f};                                      ///< reflectance in [0,1]
    int32_t texture = -1;  ///< texture multiplying albedo, -1 for none

    bool is_delta() const { return false; }
    inline bool sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const;
    inline Color eval(const Vec3& wo, const Vec3& wi, bool front) const;
    inline float pdf(const Vec3& wo, const Vec3& wi, bool front) const;
    Emission emission() const { return {}; }
    bool transmits() const { return false; }
    Color absorption() const { return Color(0.f); }
    bool bends_shading_normal() const { return false; }
    Color denoise_albedo() const { return albedo; }
};

/// Conductor. fuzz = 0 (below kDeltaFuzz) is a perfect mirror; otherwise a GGX microfacet lobe
/// with roughness alpha = fuzz, sampled by visible normals (Heitz 2018). Fresnel: Schlick with
/// F0 = albedo. Sampled directions below the surface are discarded (absorbed: energy is lost,
/// never gained).
struct Metal {
    static constexpr std::string_view kName = "metal";  ///< type in scene files
    Color albedo{0.9f};                                 ///< F0 reflectance in [0,1]
    float fuzz = 0.f;                                   ///< GGX alpha in [0,1]
    int32_t texture = -1;                               ///< texture multiplying albedo, -1 for none

    inline bool is_delta() const;
    inline bool sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const;
    inline Color eval(const Vec3& wo, const Vec3& wi, bool front) const;
    inline float pdf(const Vec3& wo, const Vec3& wi, bool front) const;
    Emission emission() const { return {}; }
    bool transmits() const { return false; }
    Color absorption() const { return Color(0.f); }
    bool bends_shading_normal() const { return false; }
    Color denoise_albedo() const { return albedo; }
};

/// Smooth dielectric interface: exact Fresnel, Snell refraction, total internal reflection.
struct Dielectric {
    static constexpr std::string_view kName = "dielectric";  ///< type in scene files
    float ior = 1.5f;  ///< index of refraction inside relative to outside, > 0

    bool is_delta() const { return true; }
    inline bool sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const;
    Color eval(const Vec3&, const Vec3&, bool) const { return Color(0.f); }
    float pdf(const Vec3&, const Vec3&, bool) const { return 0.f; }
    Emission emission() const { return {}; }
    bool transmits() const { return true; }
    Color absorption() const { return Color(0.f); }
    bool bends_shading_normal() const { return false; }
    Color denoise_albedo() const { return Color(1.f); }
};

/// Diffuse area light: emits `emission` from its front side (both with two_sided), and
/// reflects diffusely with `albedo` (default black).
struct Emissive {
    static constexpr std::string_view kName = "emissive";  ///< type in scene files
    Color radiance{1.f};                                   ///< emitted radiance, linear RGB, >= 0
    bool two_sided = false;                                ///< emit from the back side too
    Color albedo{0.f};                                     ///< diffuse reflectance in [0,1]
    int32_t texture = -1;  ///< texture multiplying albedo, -1 for none

    bool is_delta() const { return false; }
    inline bool sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const;
    inline Color eval(const Vec3& wo, const Vec3& wi, bool front) const;
    inline float pdf(const Vec3& wo, const Vec3& wi, bool front) const;
    Emission emission() const { return {radiance, two_sided, false}; }
    bool transmits() const { return false; }
    Color absorption() const { return Color(0.f); }
    bool bends_shading_normal() const { return false; }
    /// A lamp shows its colour (its emission, clamped) unless it has a reflectance of its own.
    Color denoise_albedo() const {
        return is_black(albedo) ? glm::clamp(radiance, Color(0.f), Color(1.f)) : albedo;
    }
};

}  // namespace ntraycer

#include "ntraycer/material/pbr.h"

namespace ntraycer {

/// Any material: the closed set every dispatch covers.
using Material = std::variant<Lambertian, Metal, Dielectric, Emissive, Pbr>;

/// Type names of the materials in variant order ("lambertian", ...), as scene files write them.
std::vector<std::string> material_type_names();

inline constexpr float kDeltaFuzz = 1e-3f;  ///< fuzz below this is a perfect mirror

/// The materials a dispatch handles: All, or the seed's four types only (Seed), for a kernel that
/// runs on scenes without a Pbr material and so never compiles the glTF BSDF into itself.
enum class MaterialSet : uint8_t { Seed, All };

/// f(m's alternative) over the set S (a Pbr material under Seed is undefined behaviour: the
/// caller guarantees there is none).
template <MaterialSet S = MaterialSet::All, typename F>
decltype(auto) visit_material(F&& f, const Material& m);

/// True if every lobe of m is a delta distribution (light sampling cannot help).
template <MaterialSet S = MaterialSet::All>
inline bool is_delta(const Material& m);
/// Samples wi given wo (local, wo.z > 0); `front` says wo is on the primitive's front side.
/// Returns false when no direction is produced (absorption).
template <MaterialSet S = MaterialSet::All>
inline bool sample(const Material& m, const Vec3& wo, bool front, Vec2 u, float uc,
                   BsdfSample& out);
/// eval() and pdf() of the same directions at once (a material whose lobes take a set-up, the
/// pbr material, does it once).
template <MaterialSet S = MaterialSet::All>
inline Color eval_pdf(const Material& m, const Vec3& wo, const Vec3& wi, bool front,
                      float& pdf_out);
/// f(wo, wi) * |cos wi| for non-delta lobes; wi below the surface (wi.z < 0) is a transmission,
/// which only a transmitting material returns. `front` says wo is on the front side.
template <MaterialSet S = MaterialSet::All>
inline Color eval(const Material& m, const Vec3& wo, const Vec3& wi, bool front = true);
/// Solid-angle density with which sample() produces wi (non-delta lobes only).
template <MaterialSet S = MaterialSet::All>
inline float pdf(const Material& m, const Vec3& wo, const Vec3& wi, bool front = true);
/// Whether m can pass light through the surface (light sampling then also looks below it).
inline bool transmits(const Material& m);
/// The absorption coefficient (per unit length) of the volume m encloses: a path that reaches
/// its back side from inside is attenuated by exp(-absorption x length) (Beer-Lambert).
inline Color absorption(const Material& m);
/// Whether the path tracer bends m's shading normal so that reflections of the view stay above
/// the surface (valid_reflection_normal): the glTF material, as Cycles shades it; the four
/// simple materials keep their shading normal.
inline bool bends_shading_normal(const Material& m);
/// The colour a denoiser's albedo layer shows for m (linear, in [0, 1]): the reflectance of a
/// diffuse or metal surface, white for clear glass, a lamp's clamped colour.
template <MaterialSet S = MaterialSet::All>
inline Color denoise_albedo(const Material& m);
/// What m emits.
inline Emission emission(const Material& m);
/// Radiance emitted toward the viewer; `front` says the viewer is on the front side.
template <MaterialSet S = MaterialSet::All>
inline Color emitted(const Material& m, bool front);

/// Unpolarised Fresnel reflectance of a dielectric interface, cos_i > 0 on the incident side,
/// eta = n_transmitted / n_incident; 1 under total internal reflection.
inline float fresnel_dielectric(float cos_i, float eta);

/// GGX distribution and masking (exposed for tests).
namespace ggx {
inline float d(const Vec3& m, float alpha);       ///< normal distribution D(m)
inline float lambda(const Vec3& w, float alpha);  ///< Smith Lambda
inline Vec3 sample_visible_normal(const Vec3& wo, float alpha, Vec2 u);  ///< VNDF sample
}  // namespace ggx

}  // namespace ntraycer

#include "ntraycer/material/material_impl.h"
