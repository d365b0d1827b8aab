#include "ntraycer/io/material_mapping.h"

#include "ntraycer/io/import.h"

namespace ntraycer {

std::string describe_pbr(const Pbr& p, const PbrTextures& tx) {
    std::string d = "pbr (baseColor " + format_number(p.base_color.x) + " " +
                    format_number(p.base_color.y) + " " + format_number(p.base_color.z) +
                    ", metallic " + format_number(p.metallic) + ", roughness " +
                    format_number(p.roughness);
    if (p.specular != 1.f || p.specular_color != Color(1.f))
        d += ", specular " + format_number(p.specular) + " colour " +
             format_number(p.specular_color.x) + " " + format_number(p.specular_color.y) + " " +
             format_number(p.specular_color.z);
    if (p.transmission > 0.f)
        d += ", transmission " + format_number(p.transmission) +
             (p.thin_walled ? " thin-walled" : " refracting");
    if (p.clearcoat > 0.f) d += ", clearcoat " + format_number(p.clearcoat);
    if (!is_black(p.emissive))
        d += ", emission " + format_number(p.emissive.x) + " " + format_number(p.emissive.y) + " " +
             format_number(p.emissive.z) + (p.two_sided ? " two-sided" : "");
    if (p.alpha_mode != AlphaMode::Opaque)
        d += std::string(", alpha ") + name_of(p.alpha_mode) + " " + format_number(p.alpha);
    if (p.unlit) d += ", unlit";
    std::vector<std::string> maps;
    if (tx.base_color.bound()) maps.push_back("baseColor");
    if (tx.metallic_roughness.bound()) maps.push_back("metallicRoughness");
    if (tx.roughness.bound()) maps.push_back("roughness");
    if (tx.metallic.bound()) maps.push_back("metallic");
    if (tx.alpha.bound()) maps.push_back("alpha");
    if (tx.normal.bound()) maps.push_back("normal");
    if (tx.emissive.bound()) maps.push_back("emissive");
    if (tx.transmission.bound()) maps.push_back("transmission");
    if (tx.clearcoat.bound() || tx.clearcoat_roughness.bound()) maps.push_back("clearcoat");
    if (tx.specular.bound() || tx.specular_color.bound()) maps.push_back("specular");
    if (!maps.empty()) {
        d += "; textures:";
        for (const auto& t : maps) d += " " + t;
    }
    return d + ")";
}

MappedMaterial simplest_material(Pbr p, const PbrTextures& tx, std::vector<PbrTextures>& table) {
    bool textured = false, only_base = true;
    tx.for_each([&](const TextureBinding& b) {
        textured = textured || b.bound();
        only_base = only_base && (!b.bound() || &b == &tx.base_color);
    });
    const bool base_plain =
        !tx.base_color.bound() || (!tx.base_color.transformed && tx.base_color.texcoord == 0);
    const bool simple = p.clearcoat == 0.f && p.alpha_mode == AlphaMode::Opaque && !p.unlit;
    const bool smooth = p.roughness * p.roughness < kDeltaAlpha;
    MappedMaterial r;
    r.textured = textured;
    if (simple && !textured && is_black(p.emissive) && smooth && p.metallic == 1.f) {
        r.material = Metal{p.base_color, 0.f, -1};
        r.description = "metal (a smooth mirror: baseColor is its reflectance; as pbr, exactly)";
        return r;
    }
    if (simple && !textured && is_black(p.emissive) && smooth && p.metallic == 0.f &&
        p.transmission == 1.f && !p.thin_walled && p.base_color == Color(1.f) &&
        p.specular == 1.f && p.specular_color == Color(1.f) &&
        !(p.attenuation_distance < kInfinity)) {
        r.material = Dielectric{p.ior};
        r.description =
            "dielectric (smooth clear glass, ior " + format_number(p.ior) + "; as pbr, exactly)";
        return r;
    }
    // No specular lobe (specular factor 0), no metal, no transmission: a diffuse surface.
    if (simple && only_base && base_plain && p.specular == 0.f && p.metallic == 0.f &&
        p.transmission == 0.f) {
        const int32_t tex = tx.base_color.bound() ? tx.base_color.texture : -1;
        if (is_black(p.emissive)) {
            r.material = Lambertian{p.base_color, tex};
            r.description = "lambertian (baseColor as albedo; as pbr without specular, exactly)";
        } else {
            r.material = Emissive{p.emissive, p.two_sided, p.base_color, tex};
            r.description = "emissive (emission " + format_number(p.emissive.x) + " " +
                            format_number(p.emissive.y) + " " + format_number(p.emissive.z) +
                            ", reflecting diffusely with baseColor; as pbr without specular, "
                            "exactly)";
        }
        return r;
    }
    if (textured) {
        p.textures = int32_t(table.size());
        table.push_back(tx);
    }
    r.material = p;
    r.description = describe_pbr(p, tx);
    return r;
}

}  // namespace ntraycer
