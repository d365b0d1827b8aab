#include "ntraycer/render/renderer.h"

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <optional>

#include "ntraycer/core/error.h"
#include "ntraycer/core/inline.h"
#include "ntraycer/core/sampler.h"
#include "ntraycer/render/path_tracer.h"

namespace ntraycer {

namespace {

/// One tile's pixels x in [x0, x1), y in [y0, y1) (full-image coordinates), samples [s_begin,
/// s_end) each, into the film; returns the samples dropped as non-finite or negative (the first
/// one's key, (pixel << 24) + sample, kept in first_bad).
template <Integrator Mode, typename Sampler, Shading Sh>
NT_ALWAYS_INLINE inline uint64_t tile_pixels(const RenderScene& scene, const Camera& camera,
                                             const RenderOptions& opt, int x0, int y0, int x1,
                                             int y1, int s_begin, int s_end, Film& film,
                                             bool replace, PathStats& st,
                                             std::atomic<uint64_t>& first_bad) {
    const int fx0 = film.x0(), fy0 = film.y0();
    const float spread = camera.pixel_spread();
    const bool aux = film.has_aux();
    uint64_t local_bad = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            if (film.done(x - fx0, y - fy0)) continue;  // adaptive sampling: converged
            double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0}, even[3] = {0, 0, 0};
            double first_hit[Film::kAux] = {0, 0, 0, 0, 0, 0, kInfinity};
            uint64_t pixel = uint64_t(y) * uint64_t(opt.width) + uint64_t(x);
            for (int s = s_begin; s < s_end; ++s) {
                Sampler rng(opt.seed, pixel, uint32_t(s));
                float fx = float(x) + rng.next_float(), fy = float(y) + rng.next_float();
                Vec2 ul(rng.next_float(), rng.next_float());
                FirstHit fh;
                Color L = trace_path<Mode, Sampler, Sh>(scene, camera.generate(fx, fy, ul), rng,
                                                        opt.max_depth, st, opt.effects, spread,
                                                        aux ? &fh : nullptr);
                if (aux) [[unlikely]] {
                    for (int c = 0; c < 3; ++c) {
                        first_hit[c] += fh.albedo[c];
                        first_hit[3 + c] += fh.normal[c];
                    }
                    first_hit[Film::kAuxDepth] =
                        std::min(first_hit[Film::kAuxDepth], double(fh.depth));
                }
                // NaN/Inf firewall: a bad sample never reaches the film.
                if (!is_finite(L) || L.x < 0.f || L.y < 0.f || L.z < 0.f) {
                    ++local_bad;
                    uint64_t key = (pixel << 24) + uint64_t(s);
                    uint64_t cur = first_bad.load();
                    while (key < cur && !first_bad.compare_exchange_weak(cur, key)) {
                    }
                    continue;
                }
                for (int c = 0; c < 3; ++c) {
                    sum[c] += L[c];
                    sq[c] += double(L[c]) * L[c];
                    if (s % 2 == 0) even[c] += L[c];
                }
            }
            if (replace)
                film.set(x - fx0, y - fy0, sum, sq, even);
            else
                film.add(x - fx0, y - fy0, sum, sq, even);
            if (aux) {
                if (replace)
                    film.set_aux(x - fx0, y - fy0, first_hit);
                else
                    film.add_aux(x - fx0, y - fy0, first_hit);
            }
        }
    return local_bad;
}

/// tile_pixels compiled twice: for the baseline (x86-64-v2), and for CPUs with AVX2 with what it
/// calls inlined into it (gnu::flatten: the path tracer, surface points, materials, light
/// sampling, the camera; not the traversal, which is already compiled per instruction set), so
/// that all of it is VEX-encoded three-operand code. Only AVX2 is enabled — no FMA, and
/// contraction is off — so both run the same IEEE operations and give the same bits (test:
/// every shipped scene). The AVX2 one runs where Bvh::simd_avx2() does (NTRAYCER_SIMD=sse forces
/// the baseline); it executes fewer instructions (docs/performance-log.md).
template <Integrator Mode, typename Sampler, Shading Sh>
[[gnu::noinline]] uint64_t tile_pixels_base(const RenderScene& scene, const Camera& camera,
                                            const RenderOptions& opt, int x0, int y0, int x1,
                                            int y1, int s_begin, int s_end, Film& film,
                                            bool replace, PathStats& st,
                                            std::atomic<uint64_t>& first_bad) {
    return tile_pixels<Mode, Sampler, Sh>(scene, camera, opt, x0, y0, x1, y1, s_begin, s_end, film,
                                          replace, st, first_bad);
}
template <Integrator Mode, typename Sampler, Shading Sh>
[[gnu::noinline, gnu::flatten]] NT_TARGET_AVX2 uint64_t
tile_pixels_avx2(const RenderScene& scene, const Camera& camera, const RenderOptions& opt, int x0,
                 int y0, int x1, int y1, int s_begin, int s_end, Film& film, bool replace,
                 PathStats& st, std::atomic<uint64_t>& first_bad) {
    return tile_pixels<Mode, Sampler, Sh>(scene, camera, opt, x0, y0, x1, y1, s_begin, s_end, film,
                                          replace, st, first_bad);
}

template <Integrator Mode, typename Sampler, Shading Sh>
void render_tiles(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                  int s_begin, int s_end, Film& film, bool replace, RenderStats& stats,
                  RenderProgress* progress, const std::atomic<bool>* cancel) {
    // Tiles cover the film's rectangle; x, y below are full-image pixel coordinates.
    const int fx0 = film.x0(), fy0 = film.y0();
    const int tiles_x = (film.width() + kTileSize - 1) / kTileSize;
    const int tiles_y = (film.height() + kTileSize - 1) / kTileSize;
    const bool avx2 = !opt.baseline_isa && Bvh::simd_avx2();
    std::atomic<uint64_t> rays{0}, bad{0};
    std::atomic<uint64_t> first_bad{~0ull};  // (pixel index << 24) + sample of the first bad sample
    tbb::parallel_for(
        tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& r) {
            PathStats st;
            uint64_t local_bad = 0;
            for (int tile = r.begin(); tile != r.end(); ++tile) {
                if (cancel && cancel->load(std::memory_order_relaxed)) break;
                int x0 = fx0 + (tile % tiles_x) * kTileSize,
                    y0 = fy0 + (tile / tiles_x) * kTileSize;
                int x1 = std::min(x0 + kTileSize, fx0 + film.width()),
                    y1 = std::min(y0 + kTileSize, fy0 + film.height());
                local_bad +=
                    (avx2 ? tile_pixels_avx2<Mode, Sampler, Sh>
                          : tile_pixels_base<Mode, Sampler, Sh>)(scene, camera, opt, x0, y0, x1, y1,
                                                                 s_begin, s_end, film, replace, st,
                                                                 first_bad);
                if (progress)
                    progress->done.fetch_add(
                        uint64_t(x1 - x0) * uint64_t(y1 - y0) * uint64_t(s_end - s_begin),
                        std::memory_order_relaxed);
            }
            rays.fetch_add(st.rays, std::memory_order_relaxed);
            bad.fetch_add(local_bad, std::memory_order_relaxed);
        });
    stats.rays += rays.load();
    if (bad.load() && stats.bad_samples == 0) {  // the first pass with a bad sample names it
        uint64_t k = first_bad.load(), pixel = k >> 24;
        stats.bad_sample = int(k & ((1u << 24) - 1));
        stats.bad_x = int(pixel % uint64_t(opt.width));
        stats.bad_y = int(pixel / uint64_t(opt.width));
    }
    stats.bad_samples += bad.load();
}

/// The strategy whose kernel runs: the requested one, or bsdf in a scene without emitters (where
/// nee and mis would sample no light and give the same image) unless opt.specialise is off.
Integrator kernel_strategy(const RenderScene& scene, const RenderOptions& opt) {
    if (opt.specialise && scene.lights.empty()) return Integrator::Bsdf;
    return opt.integrator;
}

/// Whether the Plain shading kernel runs: a scene of the seed's untextured materials (which it
/// renders to the same bits as the Full kernel), unless opt.specialise is off.
bool plain_kernel(const RenderScene& scene, const RenderOptions& opt) {
    return opt.specialise && scene.plain_shading;
}

template <typename Sampler, Shading Sh>
void dispatch_mode(Integrator mode, const RenderScene& scene, const Camera& camera,
                   const RenderOptions& opt, int s_begin, int s_end, Film& film, bool replace,
                   RenderStats& stats, RenderProgress* progress, const std::atomic<bool>* cancel) {
    switch (mode) {
        case Integrator::Bsdf:
            render_tiles<Integrator::Bsdf, Sampler, Sh>(scene, camera, opt, s_begin, s_end, film,
                                                        replace, stats, progress, cancel);
            break;
        case Integrator::Nee:
            render_tiles<Integrator::Nee, Sampler, Sh>(scene, camera, opt, s_begin, s_end, film,
                                                       replace, stats, progress, cancel);
            break;
        case Integrator::Mis:
            render_tiles<Integrator::Mis, Sampler, Sh>(scene, camera, opt, s_begin, s_end, film,
                                                       replace, stats, progress, cancel);
            break;
    }
}

template <typename Sampler>
void dispatch_shading(Integrator mode, const RenderScene& scene, const Camera& camera,
                      const RenderOptions& opt, int s_begin, int s_end, Film& film, bool replace,
                      RenderStats& stats, RenderProgress* progress,
                      const std::atomic<bool>* cancel) {
    if (plain_kernel(scene, opt))
        dispatch_mode<Sampler, Shading::Plain>(mode, scene, camera, opt, s_begin, s_end, film,
                                               replace, stats, progress, cancel);
    else
        dispatch_mode<Sampler, Shading::Full>(mode, scene, camera, opt, s_begin, s_end, film,
                                              replace, stats, progress, cancel);
}

void dispatch(Integrator mode, const RenderScene& scene, const Camera& camera,
              const RenderOptions& opt, int s_begin, int s_end, Film& film, bool replace,
              RenderStats& stats, RenderProgress* progress, const std::atomic<bool>* cancel) {
    if (opt.sampler == SamplerKind::Sobol)
        dispatch_shading<SobolSampler>(mode, scene, camera, opt, s_begin, s_end, film, replace,
                                       stats, progress, cancel);
    else
        dispatch_shading<IndependentSampler>(mode, scene, camera, opt, s_begin, s_end, film,
                                             replace, stats, progress, cancel);
}

template <Integrator Mode, typename Sampler>
int debug_pixel_impl(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                     int x, int y, std::FILE* out) {
    PathStats st;
    int bad = 0;
    double sum[3] = {0, 0, 0};
    uint64_t pixel = uint64_t(y) * uint64_t(opt.width) + uint64_t(x);
    for (int s = 0; s < opt.spp; ++s) {
        Sampler rng(opt.seed, pixel, uint32_t(s));
        float fx = float(x) + rng.next_float(), fy = float(y) + rng.next_float();
        Vec2 ul(rng.next_float(), rng.next_float());
        Color L = trace_path<Mode>(scene, camera.generate(fx, fy, ul), rng, opt.max_depth, st,
                                   opt.effects, camera.pixel_spread());
        bool ok = is_finite(L) && L.x >= 0.f && L.y >= 0.f && L.z >= 0.f;
        bad += !ok;
        if (ok)
            for (int c = 0; c < 3; ++c) sum[c] += L[c];
        std::fprintf(out, "pixel (%d, %d) sample %d: %g %g %g%s\n", x, y, s, L.x, L.y, L.z,
                     ok ? "" : "  <- dropped");
    }
    std::fprintf(out, "pixel (%d, %d): mean %g %g %g over %d samples, %d dropped\n", x, y,
                 sum[0] / opt.spp, sum[1] / opt.spp, sum[2] / opt.spp, opt.spp, bad);
    return bad;
}

}  // namespace

int debug_pixel(const RenderScene& scene, const Camera& camera, const RenderOptions& opt, int x,
                int y, std::FILE* out) {
    switch (kernel_strategy(scene, opt)) {
        case Integrator::Bsdf:
            return opt.sampler == SamplerKind::Sobol
                       ? debug_pixel_impl<Integrator::Bsdf, SobolSampler>(scene, camera, opt, x, y,
                                                                          out)
                       : debug_pixel_impl<Integrator::Bsdf, IndependentSampler>(scene, camera, opt,
                                                                                x, y, out);
        case Integrator::Nee:
            return opt.sampler == SamplerKind::Sobol
                       ? debug_pixel_impl<Integrator::Nee, SobolSampler>(scene, camera, opt, x, y,
                                                                         out)
                       : debug_pixel_impl<Integrator::Nee, IndependentSampler>(scene, camera, opt,
                                                                               x, y, out);
        default:
            return opt.sampler == SamplerKind::Sobol
                       ? debug_pixel_impl<Integrator::Mis, SobolSampler>(scene, camera, opt, x, y,
                                                                         out)
                       : debug_pixel_impl<Integrator::Mis, IndependentSampler>(scene, camera, opt,
                                                                               x, y, out);
    }
}

bool render_pass(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
                 Film& film, int s_end, RenderStats& stats, RenderProgress* progress,
                 const std::atomic<bool>* cancel, Film* scratch) {
    const int s_begin = film.sample_end();
    NT_CHECK(film.x0() >= 0 && film.y0() >= 0 && film.x0() + film.width() <= opt.width &&
             film.y0() + film.height() <= opt.height && s_end > s_begin);
    int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    auto t0 = std::chrono::steady_clock::now();
    // Choose the kernel once per render. Without emitters every strategy gives the bsdf
    // image (no light sampling happens), so the bsdf kernel runs unless opt.specialise is off.
    const Integrator mode = kernel_strategy(scene, opt);
    tbb::task_arena arena(threads);
    RenderStats pass_stats;
    if (cancel) {
        // A cancellable pass renders into its own buffer (every pixel written once, so no
        // clearing) and is added only when complete: the same sums as adding in place. Reusing
        // the caller's scratch film avoids faulting in fresh pages every pass.
        std::optional<Film> own;
        if (!scratch || scratch->width() != film.width() || scratch->height() != film.height() ||
            scratch->has_aux() != film.has_aux())
            scratch = &own.emplace(film.width(), film.height(), film.x0(), film.y0(), s_begin,
                                   film.has_aux());
        Film& pass = *scratch;
        if (film.adaptive()) pass.copy_done(film);
        arena.execute([&] {
            dispatch(mode, scene, camera, opt, s_begin, s_end, pass, true, pass_stats, progress,
                     cancel);
        });
        if (cancel->load()) return false;
        film.accumulate(pass);
    } else {
        arena.execute([&] {
            dispatch(mode, scene, camera, opt, s_begin, s_end, film, false, pass_stats, progress,
                     nullptr);
        });
    }
    film.set_samples(s_end - film.sample_begin());
    if (pass_stats.bad_samples && stats.bad_samples == 0) {  // the first pass with one names it
        stats.bad_x = pass_stats.bad_x;
        stats.bad_y = pass_stats.bad_y;
        stats.bad_sample = pass_stats.bad_sample;
    }
    stats.bad_samples += pass_stats.bad_samples;
    stats.rays += pass_stats.rays;
    stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const size_t sampled = size_t(film.width()) * film.height() - film.done_count();
    stats.samples += uint64_t(sampled) * uint64_t(s_end - s_begin);
    stats.threads = threads;
    return true;
}

Film render(const RenderScene& scene, const Camera& camera, const RenderOptions& opt,
            RenderStats& stats, RenderProgress* progress) {
    Film film(opt.width, opt.height);
    stats = RenderStats{};
    render_pass(scene, camera, opt, film, opt.spp, stats, progress);
    return film;
}

}  // namespace ntraycer
