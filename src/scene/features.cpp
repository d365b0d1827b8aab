#include "ntraycer/scene/features.h"

#include <set>
#include <sstream>

#include "ntraycer/core/overloaded.h"
#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampling.h"

namespace ntraycer {

SceneFeatures analyse_scene(const RenderScene& s, const Vec3& camera_pos, float aperture) {
    SceneFeatures f;
    f.triangles = s.triangle_count;
    f.quads = s.quads.size();
    f.spheres = s.spheres.size();
    f.emitters = s.lights.size();
    std::set<uint32_t> used;
    for (const PrimRef& p : s.prims)
        if (p.kind() == PrimKind::Triangle) used.insert(s.triangle(p.index()).material);
    for (const auto& q : s.quads) used.insert(q.material);
    for (const auto& sp : s.spheres) used.insert(sp.material);
    bool any_non_delta = false, any_delta = false;
    for (uint32_t m = 0; m < s.materials.size(); ++m) {
        const Material& mat = s.materials[m];
        bool in_use = used.count(m) > 0;
        if (!in_use) {
            if (max_component(emission(mat).radiance) > 0.f) f.unused_emissive++;
            continue;
        }
        std::visit(
            Overloaded{
                [&](const Lambertian&) { f.lambertian++; },
                [&](const Metal& x) { (x.fuzz < kDeltaFuzz ? f.metal_mirror : f.metal_rough)++; },
                [&](const Dielectric&) { f.dielectric++; },
                [&](const Emissive&) { f.emissive++; },
                [&](const Pbr& x) {
                    f.pbr++;
                    f.pbr_transmission += x.transmits();
                    f.pbr_clearcoat += x.clearcoat > 0.f;
                    f.pbr_unlit += x.unlit;
                },
            },
            mat);
        std::visit(
            [&](const auto& x) {
                if constexpr (requires { x.texture; }) f.textures = f.textures || x.texture >= 0;
            },
            mat);
        (is_delta(mat) ? any_delta : any_non_delta) = true;
    }
    f.all_delta = any_delta && !any_non_delta;
    f.background_black = s.background.gradient
                             ? (is_black(s.background.horizon) && is_black(s.background.zenith))
                             : is_black(s.background.color);
    // Probe: how much of the view from the camera position escapes to the background.
    Rng rng(12345);
    const int probes = 4096;
    int escaped = 0;
    for (int i = 0; i < probes; ++i) {
        Ray r{camera_pos, sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()))};
        Hit h;
        if (!s.intersect(r, h)) ++escaped;
    }
    f.background_seen = double(escaped) / probes;
    f.aperture = aperture > 0.f;
    f.shading_normals = false;
    for (const auto& sh : s.tri_shading)
        f.shading_normals = f.shading_normals || (sh.flags & TriangleShading::kNormals);
    f.plain_shading = s.plain_shading;
    bool light_source = f.emitters > 0 || !f.background_black;
    f.caustics_possible = any_delta && any_non_delta && light_source;
    return f;
}

std::string kernel_description(Integrator requested, bool has_emitters, bool plain_shading,
                               bool specialise) {
    std::string r = name_of(requested);
    if (!specialise) return r + " (generic: --generic)";
    if (!has_emitters && requested != Integrator::Bsdf)
        r = std::string("bsdf (specialised: no emitters, so the light-sampling code of ") + r +
            " has nothing to do; same image)";
    if (plain_shading)
        r += ", plain shading (only the four basic materials, untextured, no vertex colours: "
             "the code for textures and the pbr material is left out; same image)";
    return r;
}

std::string explain_plan(const SceneFeatures& f, const Effects& e, Integrator integ,
                         bool specialise) {
    std::vector<std::string> on, off;
    auto plural = [](size_t n, const char* what) { return std::to_string(n) + " " + what; };
    if (f.emitters)
        on.push_back("direct light from " +
                     plural(f.emitters, f.emitters == 1 ? "emitter" : "emitters") +
                     (integ == Integrator::Bsdf  ? " (BSDF sampling only)"
                      : integ == Integrator::Nee ? " (light sampling, power-weighted)"
                                                 : " (NEE+MIS, power-weighted)"));
    else {
        std::string why = "light sampling (no emitters";
        if (f.unused_emissive) why += ", " + plural(f.unused_emissive, "emissive materials unused");
        why += "; the bsdf kernel runs whatever the integrator)";
        off.push_back(why);
    }
    if (!f.background_black)
        on.push_back("background lighting (escaping rays; " +
                     std::to_string(int(100 * f.background_seen + 0.5)) +
                     "% of directions from the camera escape)");
    else
        off.push_back(f.background_seen == 0 ? "background lookups (black background, closed scene)"
                                             : "background lookups (black background)");
    if (f.pbr) {
        std::string what =
            "glTF PBR shading (" + plural(f.pbr, f.pbr == 1 ? "material" : "materials");
        if (f.pbr_transmission) what += ", " + std::to_string(f.pbr_transmission) + " transmitting";
        if (f.pbr_clearcoat) what += ", " + std::to_string(f.pbr_clearcoat) + " clearcoated";
        if (f.pbr_unlit) what += ", " + std::to_string(f.pbr_unlit) + " unlit";
        on.push_back(what + ")");
    }
    if (f.lambertian || f.emissive || f.pbr > f.pbr_unlit) {
        if (e.indirect)
            on.push_back("diffuse interreflection");
        else
            off.push_back("indirect light (effects.indirect = false: direct light only, biased)");
    }
    if (f.metal_mirror || f.metal_rough)
        on.push_back("mirror/fuzzy reflection (" + plural(f.metal_mirror + f.metal_rough, "metal") +
                     ", " + plural(f.metal_mirror, "sharp") + ")");
    else
        off.push_back("metal reflection (no metals)");
    if (f.dielectric)
        on.push_back("refraction (" + plural(f.dielectric, "dielectric") + ")");
    else
        off.push_back("refraction (no dielectrics)");
    if (f.caustics_possible) {
        if (e.caustics)
            on.push_back("caustics (specular surfaces seen from diffuse ones)");
        else
            off.push_back("caustics (effects.caustics = false, biased)");
    } else {
        off.push_back("caustics (no specular surface can be seen from a diffuse one)");
    }
    if (e.max_specular_depth >= 0)
        on.push_back("at most " + std::to_string(e.max_specular_depth) +
                     " specular bounces (biased)");
    (f.aperture ? on : off)
        .push_back(f.aperture ? "depth of field" : "depth of field (aperture 0)");
    (f.textures ? on : off).push_back(f.textures ? "textures" : "textures (none used)");
    if (f.shading_normals) on.push_back("interpolated shading normals");
    if (!f.spheres) off.push_back("sphere intersection (no spheres)");
    if (!f.quads) off.push_back("quad intersection (no quads)");
    if (!f.triangles) off.push_back("triangle intersection (no triangles)");
    std::ostringstream os;
    auto list = [&](const char* head, const std::vector<std::string>& xs) {
        os << head;
        for (size_t i = 0; i < xs.size(); ++i) os << (i ? ",\n             " : "") << xs[i];
        os << "\n";
    };
    list("effects on:  ", on);
    list("effects off: ", off);
    os << "kernel:      " << kernel_description(integ, f.emitters > 0, f.plain_shading, specialise)
       << "\n";
    return os.str();
}

}  // namespace ntraycer
