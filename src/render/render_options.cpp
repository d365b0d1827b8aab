#include "ntraycer/render/render_options.h"

#include <cstdio>

namespace ntraycer {

RenderOptions resolve_render_options(const SceneDesc& desc, const RenderOverrides& over) {
    const RenderSettings& rs = desc.render;
    RenderOptions opt;
    opt.width = over.width.value_or(rs.width);
    opt.height = over.height.value_or(rs.height);
    opt.spp = over.spp.value_or(rs.spp);
    opt.max_depth = over.max_depth.value_or(rs.max_depth);
    opt.seed = over.seed.value_or(rs.seed);
    opt.integrator = over.integrator.value_or(rs.integrator);
    opt.sampler = over.sampler.value_or(rs.sampler);
    opt.threads = over.threads.value_or(0);
    opt.effects = desc.effects;
    opt.effects.caustics = over.caustics.value_or(opt.effects.caustics);
    opt.effects.indirect = over.indirect.value_or(opt.effects.indirect);
    opt.effects.max_specular_depth =
        over.max_specular_depth.value_or(opt.effects.max_specular_depth);
    opt.specialise = !over.generic;
    opt.adaptive_threshold = over.adaptive_threshold.value_or(rs.adaptive_threshold);
    opt.adaptive_min_spp = over.adaptive_min_spp.value_or(rs.adaptive_min_spp);
    return opt;
}

std::string sampling_plan(const RenderOptions& opt, int spp) {
    char line[256];
    if (opt.adaptive_threshold > 0)
        std::snprintf(line, sizeof line,
                      "sampling:    %s sampler, adaptive: every pixel gets %d samples, then stops "
                      "once its estimated relative error is at most %g (at most %d spp)\n",
                      name_of(opt.sampler), opt.adaptive_min_spp, opt.adaptive_threshold, spp);
    else
        std::snprintf(line, sizeof line, "sampling:    %s sampler, %d spp in every pixel\n",
                      name_of(opt.sampler), spp);
    return line;
}

std::string render_settings_key(const RenderOptions& opt) {
    return "width=" + std::to_string(opt.width) + " height=" + std::to_string(opt.height) +
           " max_depth=" + std::to_string(opt.max_depth) + " seed=" + std::to_string(opt.seed) +
           " integrator=" + name_of(opt.integrator) + " sampler=" + name_of(opt.sampler) +
           " caustics=" + (opt.effects.caustics ? "on" : "off") +
           " indirect=" + (opt.effects.indirect ? "on" : "off") +
           " max_specular_depth=" + std::to_string(opt.effects.max_specular_depth) +
           (opt.adaptive_threshold > 0
                ? " adaptive_threshold=" + std::to_string(opt.adaptive_threshold) +
                      " adaptive_min_spp=" + std::to_string(opt.adaptive_min_spp)
                : std::string());
}

}  // namespace ntraycer
