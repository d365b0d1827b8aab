#pragma once
/// The glTF 2.0 metallic-roughness material (the specification's appendix B) with the
/// extensions that shape its BSDF: KHR_materials_ior, _specular, _transmission, _volume,
/// _clearcoat, _emissive_strength. The members are the values at one surface point (a scene's
/// textures are applied by RenderScene::shading_material before the BSDF is evaluated).
///
/// Lobes, in the local shading frame (normal +z, wo.z > 0):
///  - specular reflection: GGX (alpha = roughness^2, sampled by visible normals) with the
///    Fresnel of a dielectric, F_d = specular x Schlick(f0 = min(((ior-1)/(ior+1))^2 x
///    specular_color, 1)), blended by metallic with a conductor, F_m = Schlick(f0 = base_color);
///  - the conductor's multiple scattering (Kulla and Conty 2017), so a white metal keeps its
///    energy at every roughness;
///  - diffuse: base_color / pi, weighted by (1 - metallic)(1 - transmission)(1 - max F_d);
///  - transmission: the same GGX lobe through the surface, weighted by (1 - metallic)
///    transmission (1 - max F_d) base_color: mirrored through the surface plane where the
///    material is thin-walled (no refraction), refracted by ior (Walter et al. 2007) where it has
///    a volume, whose attenuation (Beer-Lambert) the path tracer applies inside;
///  - clearcoat: a second GGX reflection (f0 = 0.04, alpha = clearcoat_roughness^2) weighted by
///    clearcoat x Schlick; the layers below it are attenuated by (1 - clearcoat F_c(cos o))
///    (1 - clearcoat F_c(cos i)), light crossing the coat on the way in and out, which keeps the
///    BSDF reciprocal (the extension's text attenuates by the view direction alone).
/// A lobe with alpha below kDeltaAlpha is a delta lobe (a perfect mirror or a straight or
/// refracted pass-through). Sampling picks a lobe with a probability estimated from wo, and
/// pdf() is the exact mixture density over the non-delta lobes, so MIS works.
#include <cstdint>
#include <string_view>

#include "ntraycer/core/math.h"
#include "ntraycer/core/names.h"

// Included by material.h after BsdfSample and Emission.

namespace ntraycer {

/// How a surface's alpha (base colour alpha x vertex colour alpha x texture alpha) is used.
enum class AlphaMode : uint8_t { Opaque, Mask, Blend };
/// Names of the alpha modes: "opaque", "mask", "blend".
inline constexpr NameTable<AlphaMode, 3> kAlphaModeNames{
    {{{AlphaMode::Opaque, "opaque"}, {AlphaMode::Mask, "mask"}, {AlphaMode::Blend, "blend"}}}};
constexpr const auto& name_table(AlphaMode) { return kAlphaModeNames; }

/// The glTF PBR material at one surface point.
struct Pbr {
    static constexpr std::string_view kName = "pbr";  ///< type in scene files
    Color base_color{1.f};         ///< baseColorFactor (x texture x COLOR_0), linear, in [0, 1]
    float metallic = 1.f;          ///< metallicFactor in [0, 1]
    float roughness = 1.f;         ///< perceptual roughness in [0, 1]: GGX alpha = roughness^2
    float ior = 1.5f;              ///< KHR_materials_ior, >= 1
    float specular = 1.f;          ///< KHR_materials_specular specularFactor in [0, 1]
    Color specular_color{1.f};     ///< KHR_materials_specular specularColorFactor, >= 0
    float transmission = 0.f;      ///< KHR_materials_transmission transmissionFactor in [0, 1]
    bool thin_walled = false;      ///< transmission passes straight through (no refraction)
    Color attenuation_color{1.f};  ///< KHR_materials_volume: colour after attenuation_distance
    float attenuation_distance = kInfinity;  ///< KHR_materials_volume, > 0 (inf: no absorption)
    float clearcoat = 0.f;                   ///< KHR_materials_clearcoat clearcoatFactor in [0, 1]
    float clearcoat_roughness = 0.f;         ///< clearcoatRoughnessFactor in [0, 1]
    Color emissive{0.f};     ///< emissiveFactor x emissiveStrength (x texture), >= 0
    bool two_sided = false;  ///< emits from the back side too (glTF doubleSided)
    /// Camera rays do not see its back faces (a glTF material that is not doubleSided: the
    /// back-face culling glTF viewers apply, and the Khronos samples' screenshots show); other
    /// rays meet both sides, so a single-sided surface still casts shadows.
    bool cull_back = false;
    bool unlit = false;  ///< KHR_materials_unlit: emits base_color, reflects nothing
    AlphaMode alpha_mode = AlphaMode::Opaque;  ///< how alpha is used
    float alpha = 1.f;          ///< baseColorFactor's alpha (x texture and vertex alpha)
    float alpha_cutoff = 0.5f;  ///< Mask: opaque where alpha >= alpha_cutoff
    int32_t textures = -1;      ///< index of its texture bindings in the scene, -1 for none

    inline bool is_delta() const;
    inline bool sample(const Vec3& wo, bool front, Vec2 u, float uc, BsdfSample& out) const;
    inline Color eval(const Vec3& wo, const Vec3& wi, bool front) const;
    /// eval() and pdf() with the lobes at wo set up once.
    inline Color eval_pdf(const Vec3& wo, const Vec3& wi, bool front, float& pdf_out) const;
    inline float pdf(const Vec3& wo, const Vec3& wi, bool front) const;
    inline Emission emission() const;
    /// Whether some lobe passes light through the surface (light sampling then looks below it).
    bool transmits() const { return transmission > 0.f && metallic < 1.f && !unlit; }
    bool bends_shading_normal() const { return true; }
    /// Base colour, towards white as far as the surface is clear transmission.
    Color denoise_albedo() const {
        return glm::mix(base_color, Color(1.f), transmission * (1.f - metallic));
    }
    /// KHR_materials_volume's Beer-Lambert coefficient -ln(attenuation_color) / distance.
    Color absorption() const {
        if (thin_walled || !(attenuation_distance < kInfinity)) return Color(0.f);
        const Color c = glm::max(attenuation_color, Color(1e-6f));
        return -Color(std::log(c.x), std::log(c.y), std::log(c.z)) / attenuation_distance;
    }
};

inline constexpr float kDeltaAlpha = 1e-3f;  ///< GGX alpha below this is a delta lobe

}  // namespace ntraycer
