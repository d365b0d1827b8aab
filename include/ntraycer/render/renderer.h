#pragma once
/// Parallel tiled rendering: deterministic for any thread count, since each sample's random
/// stream is derived from (pixel, sample index, seed) and each pixel is summed in sample order.
#include <atomic>
#include <cstdint>
#include <cstdio>

#include "ntraycer/core/sampler.h"
#include "ntraycer/render/camera.h"
#include "ntraycer/render/film.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

/// What to render.
struct RenderOptions {
    int width = 512;                          ///< pixels
    int height = 512;                         ///< pixels
    int spp = 64;                             ///< samples per pixel
    int max_depth = 16;                       ///< path segments
    uint64_t seed = 0;                        ///< random seed
    Integrator integrator = Integrator::Mis;  ///< strategy
    int threads = 0;                          ///< 0 = all cores
    Effects effects;                          ///< effect switches
    SamplerKind sampler = SamplerKind::Independent;  ///< sample generator
    bool generic = false;                     ///< force the generic kernel instead of the specialised one
};

/// Live counters a progress display may read while rendering.
struct RenderProgress {
    std::atomic<uint64_t> tiles_done{0};  ///< finished tiles
    uint64_t tiles_total = 0;             ///< all tiles (set before rendering starts)
};

/// Totals of a finished render.
struct RenderStats {
    uint64_t rays = 0;         ///< rays traced
    uint64_t samples = 0;      ///< camera samples
    uint64_t bad_samples = 0;  ///< non-finite or negative samples dropped (counted as black)
    int bad_x = -1, bad_y = -1, bad_sample = -1;  ///< the first dropped sample in pixel order
    double seconds = 0;        ///< wall time of the render loop
    int threads = 0;           ///< threads used
};

/// Adds samples [s_begin, s_end) of every pixel to a film that holds samples [0, s_begin), so a
/// render can grow progressively and ends bit-identical to one pass of s_end samples. Stats
/// accumulate (time, samples, rays).
void render_pass(const RenderScene& scene, const Camera& camera, const RenderOptions& opt, Film& film, int s_begin,
                 int s_end, RenderStats& stats, RenderProgress* progress = nullptr);

/// Renders the scene into a new film with opt.spp samples per pixel.
Film render(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
            RenderStats& stats, RenderProgress* progress = nullptr);

/// Re-renders the samples of one pixel exactly as render() does and prints each sample's
/// radiance (non-finite ones marked), for replaying a NaN or firefly. Returns the bad count.
int debug_pixel(const RenderScene& scene, const Camera& camera, const RenderOptions& opt, int x, int y,
                std::FILE* out);

/// Side length of a square render tile.
inline constexpr int kTileSize = 16;

}  // namespace ntraycer
