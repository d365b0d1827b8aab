#pragma once
/// Render settings as a scene file and the command line give them: the light transport
/// strategy, the sample generator, the effect switches, and the names each is written with.
#include <cstdint>

#include "ntraycer/core/names.h"

namespace ntraycer {

/// Light transport strategy.
enum class Integrator { Bsdf, Nee, Mis };
/// Names of the strategies: "bsdf", "nee", "mis".
inline constexpr NameTable<Integrator, 3> kIntegratorNames{
    {{{Integrator::Bsdf, "bsdf"}, {Integrator::Nee, "nee"}, {Integrator::Mis, "mis"}}}};
constexpr const auto& name_table(Integrator) { return kIntegratorNames; }

/// Sample generator.
enum class SamplerKind { Independent, Sobol };
/// Names of the sample generators: "independent", "sobol".
inline constexpr NameTable<SamplerKind, 2> kSamplerNames{
    {{{SamplerKind::Independent, "independent"}, {SamplerKind::Sobol, "sobol"}}}};
constexpr const auto& name_table(SamplerKind) { return kSamplerNames; }

/// The "render" block.
struct RenderSettings {
    int width = 512;     ///< image width in pixels
    int height = 512;    ///< image height in pixels
    int spp = 64;        ///< samples per pixel
    int max_depth = 16;  ///< maximum path segments (1 = emitters seen directly only)
    uint64_t seed = 0;   ///< random seed
    Integrator integrator = Integrator::Mis;   ///< strategy
    SamplerKind sampler = SamplerKind::Sobol;  ///< sample generator
    double adaptive_threshold = 0;             ///< adaptive sampling's error threshold, 0 = off
    int adaptive_min_spp = 16;                 ///< samples before a pixel may stop
};

/// Effect switches (scene "effects" block and command line). Each may bias the image.
struct Effects {
    bool caustics = true;         ///< paths that went diffuse may continue through specular bounces
    bool indirect = true;         ///< light may bounce off more than one non-specular surface
    int max_specular_depth = -1;  ///< maximum specular bounces per path, -1 = unlimited
};

}  // namespace ntraycer
