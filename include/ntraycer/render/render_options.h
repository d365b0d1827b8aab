#pragma once
/// What a render does: the scene's render settings with the command line's overrides applied,
/// resolved in one place for every command (render, plan, study, parts, checkpoints).
#include <cstdint>
#include <optional>
#include <string>

#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// What to render.
struct RenderOptions {
    int width = 512;                           ///< pixels
    int height = 512;                          ///< pixels
    int spp = 64;                              ///< samples per pixel
    int max_depth = 16;                        ///< path segments
    uint64_t seed = 0;                         ///< random seed
    Integrator integrator = Integrator::Mis;   ///< strategy
    int threads = 0;                           ///< 0 = all cores
    Effects effects;                           ///< effect switches
    SamplerKind sampler = SamplerKind::Sobol;  ///< sample generator
    /// Run the bsdf kernel in a scene without emitters, where every strategy gives its image
    /// (false: the requested strategy's kernel runs anyway, for checking; `--generic`).
    bool specialise = true;
    bool baseline_isa =
        false;  ///< run the x86-64-v2 tile kernel even on AVX2 CPUs (tests compare the two)
    /// Adaptive sampling: after each pass from adaptive_min_spp samples on, a pixel whose
    /// estimated relative error is at most this stops being sampled (0: off).
    double adaptive_threshold = 0;
    int adaptive_min_spp = 16;  ///< samples every pixel gets before it may stop
};

/// Values the command line sets over the scene's; an empty one keeps the scene's.
struct RenderOverrides {
    std::optional<int> width, height, spp, max_depth, threads;  ///< sizes and counts
    std::optional<uint64_t> seed;                               ///< random seed
    std::optional<Integrator> integrator;                       ///< strategy
    std::optional<SamplerKind> sampler;                         ///< sample generator
    std::optional<bool> caustics, indirect;                     ///< effect switches
    std::optional<int> max_specular_depth;                      ///< effect switch
    std::optional<double> adaptive_threshold;                   ///< adaptive sampling
    std::optional<int> adaptive_min_spp;                        ///< adaptive sampling
    bool generic = false;                                       ///< RenderOptions::specialise off
};

/// The scene's render settings and effects with the overrides applied.
RenderOptions resolve_render_options(const SceneDesc& desc, const RenderOverrides& over = {});

/// The plan's sampling line: the sampler, and the samples per pixel (`spp`) or how adaptive
/// sampling spends up to them, e.g. "sampling:    sobol sampler, 64 spp in every pixel\n".
std::string sampling_plan(const RenderOptions& opt, int spp);

/// Every setting that changes a pixel's samples, as one canonical string (image size, depth,
/// seed, strategy, sampler, effects): parts and checkpoints must agree on it to be combined.
std::string render_settings_key(const RenderOptions& opt);

}  // namespace ntraycer
