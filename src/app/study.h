#pragma once
/// The convergence study: error against a reference as a function of render time, per
/// configuration (integrator x sampler, progressive doubling ladder of spp) and per max_depth.
#include <string>
#include <vector>

#include "ntraycer/render/renderer.h"
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// A value of the study's effect-switch axis: the scene's effects, caustics off, or direct
/// light only.
enum class StudyEffects { Default, NoCaustics, DirectOnly };
/// Names of the axis values: "default", "no-caustics", "direct-only".
inline constexpr NameTable<StudyEffects, 3> kStudyEffectsNames{
    {{{StudyEffects::Default, "default"},
      {StudyEffects::NoCaustics, "no-caustics"},
      {StudyEffects::DirectOnly, "direct-only"}}}};
constexpr const auto& name_table(StudyEffects) { return kStudyEffectsNames; }

/// What to study.
struct StudyOptions {
    std::string out_dir;            ///< output folder (created)
    int width = 128, height = 128;  ///< image size
    int spp_max = 256;              ///< last rung of the doubling ladder
    std::vector<Integrator> integrators = {Integrator::Bsdf, Integrator::Nee,
                                           Integrator::Mis};                             ///< axis
    std::vector<SamplerKind> samplers = {SamplerKind::Independent, SamplerKind::Sobol};  ///< axis
    std::vector<StudyEffects> effects = {StudyEffects::Default};  ///< effect-switch axis
    std::vector<double> adaptive = {0.0};  ///< adaptive-sampling thresholds axis (0 = off)
    int adaptive_min_spp = 16;             ///< samples before a pixel may stop
    std::vector<int> depths = {1, 2, 3, 4,
                               6, 8, 16};  ///< max_depth axis (mis, independent, spp_max/4 spp)
    std::string reference;                 ///< user reference EXR ("" = render one)
    int reference_spp = 4096;              ///< spp of a rendered reference
    int threads = 0;                       ///< 0 = all cores
    bool quiet = false;                    ///< no progress on stderr
};

/// One row of study.csv.
struct StudyRow {
    std::string axis;    ///< "spp" or "depth"
    std::string config;  ///< e.g. "mis/sobol" or "mis/independent/depth=3"
    int spp = 0, max_depth = 0;
    double seconds = 0;  ///< cumulative render time of this configuration
    double rmse = 0, rel_mse = 0, mae = 0, bias = 0, est_rel_mse = -1;  ///< metrics (-1 = n/a)
};

/// Runs the study and writes study.csv, study.json, README.md and equal-time images to
/// out_dir. Returns the rows. Throws IoError on output problems.
std::vector<StudyRow> run_study(const SceneDesc& desc, const StudyOptions& opt);

}  // namespace ntraycer
