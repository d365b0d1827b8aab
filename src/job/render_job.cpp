#include "ntraycer/job/render_job.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "ntraycer/render/metrics.h"

namespace ntraycer {

int pass_chunk(int width, int height) {
    double pixels = std::max(1.0, double(width) * double(height));
    int chunk = 1;
    while (chunk < 256 && double(chunk) * 2 * pixels <= double(1 << 22)) chunk *= 2;
    return chunk;
}

int next_pass_end(int range_begin, int done, int s_end, int chunk) {
    long d = long(done) - range_begin;
    long next = d <= 0 ? 1 : d < chunk ? std::min<long>(2 * d, chunk) : (d / chunk + 1) * chunk;
    return int(std::min<long>(s_end, range_begin + next));
}

size_t mark_converged(Film& film, double threshold, int min_spp) {
    const size_t pixels = size_t(film.width()) * film.height();
    if (!(threshold > 0) || film.samples() < std::max(2, min_spp))
        return pixels - film.done_count();
    film.enable_adaptive();
    const double t2 = threshold * threshold;
    size_t active = 0;
    for (int y = 0; y < film.height(); ++y)
        for (int x = 0; x < film.width(); ++x) {
            if (film.done(x, y)) continue;
            const Color m = film.mean(x, y);
            double r = 0;
            for (int c = 0; c < 3; ++c)
                r += film.variance_of_mean(x, y, c) / (double(m[c]) * m[c] + kRelMseEpsilon);
            if (r / 3.0 <= t2)
                film.set_done(x, y);
            else
                ++active;
        }
    return active;
}

JobOutcome run_passes(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                      Film& film, const PassPolicy& policy, RenderStats& stats,
                      const JobControl& control) {
    JobOutcome out;
    const int begin = film.sample_begin();
    const int chunk = pass_chunk(opt.width, opt.height);
    const double pixels = double(film.width()) * film.height();
    if (control.progress) {
        control.progress->total = uint64_t(pixels * std::max(0, policy.s_end - film.sample_end()));
        control.progress->done = 0;
    }
    // A film resumed from a checkpoint gets the adaptive decision of the pass that ended it (the
    // same film state gives the same decision; pixels already done stay done).
    if (opt.adaptive_threshold > 0 &&
        mark_converged(film, opt.adaptive_threshold, opt.adaptive_min_spp) == 0)
        return out;
    const double start_seconds = stats.seconds;
    int rendered = 0;  // samples per pixel rendered in this run
    std::optional<Film> scratch;
    if (control.cancel)
        scratch.emplace(film.width(), film.height(), film.x0(), film.y0(), 0, film.has_aux());
    while (film.sample_end() < policy.s_end) {
        const int done = film.sample_end();
        int next;
        if (policy.progressive) {
            int have = done - begin;
            next = std::min(policy.s_end, begin + (have == 0 ? 2 : 2 * have));
            if (policy.time_budget > 0 && rendered > 0) {
                // Fit the pass to what remains of the budget.
                double spent = stats.seconds - start_seconds;
                double per_sample = spent / rendered;
                double fit_d =
                    per_sample > 0 ? std::floor((policy.time_budget - spent) / per_sample) : 1e9;
                if (!(fit_d >= 1)) break;
                int fit = int(std::min(fit_d, 1e9));
                next = std::min(next, done + fit);
            }
            if (control.progress) {  // the bar shows the pass: the total is not known
                control.progress->total = uint64_t(pixels * (next - done));
                control.progress->done = 0;
            }
        } else {
            next = next_pass_end(begin, done, policy.s_end, chunk);
        }
        if (!render_pass(scene, camera, opt, film, next, stats, control.progress, control.cancel,
                         scratch ? &*scratch : nullptr)) {
            out.cancelled = true;
            break;
        }
        rendered += next - done;
        const bool all_done =
            opt.adaptive_threshold > 0 &&
            mark_converged(film, opt.adaptive_threshold, opt.adaptive_min_spp) == 0;
        if (control.after_pass) control.after_pass(film);
        if (all_done) {
            out.converged = film.sample_end() < policy.s_end;
            break;
        }
        if (policy.progressive && film.samples() >= 2) {
            out.estimate = std::sqrt(half_buffer_rel_mse(film));
            if (policy.target_error > 0 && out.estimate <= policy.target_error) break;
        }
        if (control.cancel && control.cancel->load()) {
            out.cancelled = true;
            break;
        }
    }
    if (control.progress) control.progress->total = control.progress->done.load();
    return out;
}

}  // namespace ntraycer
