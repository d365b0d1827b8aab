// `ntraycer study`: error against render time per configuration (study.h).
#include <cstdlib>
#include <iostream>

#include "cli_util.h"
#include "commands.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/scene_load.h"
#include "study.h"

namespace ntraycer::app {

namespace {

struct StudyArgs {
    std::string scene;
    StudyOptions study;
    std::string integrators = "bsdf,nee,mis", samplers = "independent,sobol",
                depths = "1,2,3,4,6,8,16", effects = "default", adaptive = "0";
};

int run_study_command(StudyArgs& a) {
    StudyOptions& so = a.study;
    so.integrators = parse_name_list<Integrator>("--integrators", a.integrators);
    so.samplers = parse_name_list<SamplerKind>("--samplers", a.samplers);
    so.effects = parse_name_list<StudyEffects>("--effects", a.effects);
    if (so.effects.empty()) so.effects = {StudyEffects::Default};
    so.depths.clear();
    for (const auto& d : split_list(a.depths)) {
        int v = std::atoi(d.c_str());
        if (v < 1) throw UsageError("--depths: \"" + d + "\" is not a depth >= 1");
        so.depths.push_back(v);
    }
    so.adaptive.clear();
    for (const auto& t : split_list(a.adaptive)) {
        char* end = nullptr;
        const double v = std::strtod(t.c_str(), &end);
        if (end == t.c_str() || *end != '\0' || !(v >= 0.0 && v <= 1.0))
            throw UsageError("--adaptive: \"" + t + "\" is not a threshold in [0, 1]");
        so.adaptive.push_back(v);
    }
    if (so.adaptive.empty()) so.adaptive = {0.0};
    if (so.integrators.empty() || so.samplers.empty())
        throw UsageError("the study needs at least one integrator and one sampler");
    SceneDesc desc = load_scene_file(a.scene);
    preload_image_module("reference.exr");   // the cached reference
    preload_image_module("equal_time.png");  // the equal-time images
    run_study(desc, so);
    if (!so.quiet)
        std::cerr << "study: wrote " << so.out_dir
                  << "/README.md, study.csv, study.json, error_vs_time.svg, equal_time.svg\n";
    return 0;
}

}  // namespace

Subcommand add_study_command(CLI::App& app) {
    auto a = std::make_shared<StudyArgs>();
    StudyOptions& so = a->study;
    CLI::App* c =
        app.add_subcommand("study", "Measure error against render time per configuration");
    c->add_option("scene", a->scene, "Scene (.json) or model file")->required();
    c->add_option("--out", so.out_dir, "Output folder")->required();
    c->add_option("--width", so.width, "Image width")->check(CLI::Range(1, 4096));
    c->add_option("--height", so.height, "Image height")->check(CLI::Range(1, 4096));
    c->add_option("--spp-max", so.spp_max, "Last rung of the 1, 2, 4, ... spp ladder")
        ->check(CLI::Range(1, 1 << 20));
    c->add_option("--integrators", a->integrators,
                  "Comma-separated: " + names_of<Integrator>().list());
    c->add_option("--samplers", a->samplers, "Comma-separated: " + names_of<SamplerKind>().list());
    c->add_option("--effects", a->effects,
                  "Comma-separated effect-switch axis: " + names_of<StudyEffects>().list());
    c->add_option("--adaptive", a->adaptive,
                  "Comma-separated adaptive-sampling thresholds for an axis (0 = off; default 0)");
    c->add_option("--adaptive-min-spp", so.adaptive_min_spp,
                  "Samples before adaptive sampling may stop a pixel (default 16)")
        ->check(CLI::Range(2, 1 << 24));
    c->add_option("--depths", a->depths,
                  "Comma-separated max_depth values for the depth axis (empty: none)");
    c->add_option("--reference", so.reference,
                  "Reference EXR of the same size (default: render one and cache it)");
    c->add_option("--reference-spp", so.reference_spp, "Samples of a rendered reference")
        ->check(CLI::Range(1, 1 << 24));
    c->add_option("--threads", so.threads, "Worker threads")->check(CLI::Range(1, 4096));
    c->add_flag("-q,--quiet", so.quiet, "No progress");
    return {c, [a] { return run_study_command(*a); }};
}

}  // namespace ntraycer::app
