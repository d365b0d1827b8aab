#pragma once
/// A render as a sequence of sample passes: the fixed schedule of a plain render, or the
/// progressive one of --time / --target-error, each pass cancellable (Ctrl-C) and followed by a
/// hook (checkpoints). The schedule depends only on the settings, never on timing, so a render
/// that is interrupted, checkpointed and resumed adds the same passes in the same order as an
/// uninterrupted one and ends bit-identical to it.
#include <atomic>
#include <functional>

#include "ntraycer/render/renderer.h"

namespace ntraycer {

/// Largest pass of the fixed schedule: about 4M pixel samples of the full image (about a second
/// on two cores), a power of two in [1, 256]. It depends on the full image size, not on a
/// region, so a region render sums each pixel exactly as the whole-image render does.
int pass_chunk(int width, int height);

/// End of the next pass of the fixed schedule for a film holding samples [range_begin, done)
/// with the range ending at s_end: passes of 1, 1, 2, 4, ... samples up to `chunk`, then of
/// `chunk` samples, so the boundaries are range_begin + {1, 2, 4, ..., chunk, 2 chunk, ...}.
int next_pass_end(int range_begin, int done, int s_end, int chunk);

/// When to stop.
struct PassPolicy {
    int s_end = 1;             ///< last sample index + 1 (the --spp cap when progressive)
    bool progressive = false;  ///< double the sample count each pass (--time, --target-error)
    double time_budget = -1;   ///< seconds of rendering in this run (progressive), <= 0 none
    double target_error = -1;  ///< stop when the half-buffer estimate is below it, <= 0 none
};

/// Adaptive sampling's decision after a pass: every pixel still sampled whose estimated
/// relative error, sqrt of the mean over channels of var(mean) / (mean^2 + 0.01) (the film's
/// variance of the mean, from its sums of squares; the relMSE of --target-error per pixel), is
/// at most `threshold` is marked done, once the film holds at least `min_spp` samples. It reads
/// only the pixel's own samples, so region parts decide as the whole render does. Returns the
/// pixels still sampled.
size_t mark_converged(Film& film, double threshold, int min_spp);

/// Hooks of a running job.
struct JobControl {
    const std::atomic<bool>* cancel = nullptr;    ///< set from a signal handler: abandon the pass
    RenderProgress* progress = nullptr;           ///< progress counters (total set by run_passes)
    std::function<void(const Film&)> after_pass;  ///< called after every completed pass
};

/// How a job ended.
struct JobOutcome {
    bool cancelled = false;  ///< stopped by `cancel`; the film holds the completed passes
    double estimate = -1;    ///< last half-buffer relative error estimate (progressive), or -1
    bool converged = false;  ///< adaptive sampling stopped every pixel before the spp cap
};

/// Renders passes into `film` (which may already hold samples, e.g. from a checkpoint) until
/// the policy is met or `cancel` is set.
JobOutcome run_passes(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                      Film& film, const PassPolicy& policy, RenderStats& stats,
                      const JobControl& control);

}  // namespace ntraycer
