#pragma once
/// Parallel tiled rendering: deterministic for any thread count, since each sample's random
/// stream is derived from (pixel, sample index, seed) and each pixel is summed in sample order.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include "ntraycer/render/camera.h"
#include "ntraycer/render/film.h"
#include "ntraycer/render/render_options.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

/// Live counters a progress display may read while rendering.
struct RenderProgress {
    std::atomic<uint64_t> done{0};  ///< pixel samples finished
    uint64_t total = 0;             ///< pixel samples to do (set by the caller before starting)
};

/// Totals of a finished render.
struct RenderStats {
    uint64_t rays = 0;         ///< rays traced
    uint64_t samples = 0;      ///< camera samples
    uint64_t bad_samples = 0;  ///< non-finite or negative samples dropped (counted as black)
    int bad_x = -1, bad_y = -1, bad_sample = -1;  ///< the first dropped sample in pixel order
    double seconds = 0;                           ///< wall time of the render loop
    int threads = 0;                              ///< threads used
};

/// Adds samples [film.sample_end(), s_end) of every pixel of the film's rectangle to it, so a
/// render can grow progressively. The film may cover a region of the opt.width x opt.height
/// image; each pixel's samples are those of the whole image. Stats accumulate (time, samples,
/// rays); progress->done grows by the pixel samples finished. If `cancel` becomes true during
/// the pass, the pass is abandoned: the film is left as it was and false is returned. A
/// cancellable pass renders into `scratch` (same rectangle; allocated if null) first.
bool render_pass(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                 Film& film, int s_end, RenderStats& stats, RenderProgress* progress = nullptr,
                 const std::atomic<bool>* cancel = nullptr, Film* scratch = nullptr);

/// Renders the scene into a new film with opt.spp samples per pixel.
Film render(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
            RenderStats& stats, RenderProgress* progress = nullptr);

/// Re-renders the samples of one pixel exactly as render() does and prints each sample's
/// radiance (non-finite ones marked), for replaying a NaN or firefly. Returns the bad count.
int debug_pixel(const RenderScene& scene, const Camera& camera, const RenderOptions& opt, int x,
                int y, std::FILE* out);

/// Side length of a square render tile.
inline constexpr int kTileSize = 16;

}  // namespace ntraycer
