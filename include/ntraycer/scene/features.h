#pragma once
/// Scene analysis: which effects a scene calls for, the effect switches a user may turn off,
/// and the specialised render kernel chosen from them.
#include <cstdint>
#include <string>

#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

/// What the analysis found in a flattened scene.
struct SceneFeatures {
    size_t triangles = 0, quads = 0, spheres = 0;  ///< primitive counts
    size_t lambertian = 0, metal_rough = 0, metal_mirror = 0, dielectric = 0, emissive = 0,
           pbr = 0;  ///< materials in use
    size_t pbr_transmission = 0, pbr_clearcoat = 0,
           pbr_unlit = 0;          ///< pbr materials with these lobes
    size_t emitters = 0;           ///< emissive primitives with non-zero power
    size_t unused_emissive = 0;    ///< emissive materials no primitive uses
    bool all_delta = false;        ///< every material in use is a delta lobe
    bool background_black = true;  ///< the background radiance is zero everywhere
    double background_seen = 0;    ///< fraction of probe rays from the camera that escape
    bool aperture = false;         ///< the camera has a lens aperture
    bool textures = false;         ///< a material in use has a texture
    bool shading_normals = false;  ///< some triangle has interpolated normals
    bool caustics_possible =
        false;                   ///< a specular surface can be seen from a diffuse one, with light
    bool plain_shading = false;  ///< RenderScene::plain_shading: the Plain kernel can render it
};

/// Analyses a flattened scene seen by a camera at camera_pos (aperture as given).
SceneFeatures analyse_scene(const RenderScene& s, const Vec3& camera_pos, float aperture);
/// The render plan in words: effects on and off, and the kernel.
std::string explain_plan(const SceneFeatures& f, const Effects& e, Integrator integrator,
                         bool specialise = true);
/// Which kernel runs for a requested strategy, e.g. "bsdf (specialised: no emitters, ...)".
std::string kernel_description(Integrator requested, bool has_emitters, bool plain_shading,
                               bool specialise = true);

}  // namespace ntraycer
