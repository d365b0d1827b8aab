// `ntraycer render`: a scene or model file to an image, a part file or a checkpointed render.
// The run is a sequence of steps, each a function below: check the arguments and outputs, load
// the scene, resolve the options, check memory, flatten, set up the film (fresh or resumed),
// render the passes, write the result, print the summary.
#include <sys/resource.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_util.h"
#include "commands.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/job/aov.h"
#include "ntraycer/job/checkpoint.h"
#include "ntraycer/job/part_file.h"
#include "ntraycer/job/render_job.h"
#include "ntraycer/render/progress.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/scene/features.h"
#include "ntraycer/scene/render_scene.h"
#include "ntraycer/version.h"
#include "signals.h"

namespace ntraycer::app {

namespace {

/// The render command's options as parsed.
struct RenderArgs {
    std::string scene, output;
    RenderOverrides over;
    std::optional<std::string> integrator, sampler, caustics, indirect;
    float exposure = 0.f;
    bool quiet = false, explain = false;
    std::optional<std::string> debug_pixel, time_budget, checkpoint, checkpoint_file;
    std::optional<double> target_error;
    bool resume = false;
    std::optional<std::string> samples, region, tile, max_memory, aov;
};

/// What the arguments ask for, checked before anything is loaded.
struct RenderRequest {
    bool part = false;                ///< --samples, --region or --tile: write a part file
    bool checkpointing = false;       ///< --checkpoint or --resume
    std::string checkpoint_path;      ///< where the checkpoint goes
    double checkpoint_every = 0;      ///< seconds between checkpoints (0: only at the end)
    double max_memory = 0;            ///< bytes the render may use
    double time_budget = -1;          ///< --time in seconds, or -1
    bool needs_image_module = false;  ///< the output goes through an image module
    unsigned aovs = 0;                ///< --aov layers (aov.h bits)
};

/// Checks the flags and the output path; throws UsageError or IoError.
RenderRequest check_request(const RenderArgs& a) {
    RenderRequest q;
    q.part = a.samples || a.region || a.tile;
    check_output_path(a.output);
    q.needs_image_module = write_needs_image_module(a.output);
    if (q.needs_image_module) check_image_module(a.output);
    if (q.part && lower_extension(a.output) != ".exr")
        throw UsageError(
            "--samples, --region and --tile write a part file for `ntraycer merge`, "
            "which is OpenEXR: name the output .exr");
    if (a.samples && a.samples->find(':') != std::string::npos && a.over.spp)
        throw UsageError(
            "--samples BEGIN:END gives the sample range itself; it cannot be "
            "combined with --spp (I/N shares can)");
    if (a.samples && (a.time_budget || a.target_error))
        throw UsageError("--samples cannot be combined with --time or --target-error");
    if (a.samples && a.over.adaptive_threshold && *a.over.adaptive_threshold > 0)
        throw UsageError(
            "--samples cannot be combined with --adaptive-threshold: a pixel stops by the "
            "error of all its samples so far, which a part of later samples does not have "
            "(split by --region or --tile instead)");
    if (a.region && a.tile) throw UsageError("give either --region or --tile, not both");
    if (a.aov) {
        q.aovs = parse_aovs(*a.aov);
        if (lower_extension(a.output) != ".exr")
            throw UsageError("--aov writes its layers into an OpenEXR image: name the output .exr");
    }
    if (a.resume && a.time_budget) throw UsageError("--resume cannot be combined with --time");
    if (a.checkpoint) {
        q.checkpoint_every = parse_duration(*a.checkpoint);
        if (q.checkpoint_every <= 0)
            throw UsageError("--checkpoint expects a duration such as 30s, 5m or 1h, found \"" +
                             *a.checkpoint + "\"");
    }
    q.checkpointing = a.checkpoint || a.resume;
    q.checkpoint_path = a.checkpoint_file.value_or(a.output + ".ntckpt");
    if (q.checkpointing) {
        // Checked now, not after the render: a checkpoint that cannot be written is known
        // before any time is spent.
        if (same_file(q.checkpoint_path, a.output))
            throw UsageError("--checkpoint-file " + q.checkpoint_path +
                             " is the output image; give the checkpoint a name of its own");
        check_writable_path(q.checkpoint_path, "checkpoint");
    }
    const double machine = machine_memory_bytes();
    q.max_memory = 0.9 * machine;
    if (a.max_memory) {
        q.max_memory = parse_bytes(*a.max_memory);
        if (q.max_memory <= 0)
            throw UsageError("--max-memory expects a size such as 8G or 512M, found \"" +
                             *a.max_memory + "\"");
        // A limit the machine cannot give would let the kernel end the render instead.
        if (q.max_memory > machine)
            throw UsageError("--max-memory " + *a.max_memory + " is more than this machine's " +
                             gib(machine) + " of memory (or its cgroup's limit)");
    }
    set_input_byte_limit(q.max_memory);
    if (same_file(a.output, a.scene) || (q.checkpointing && same_file(q.checkpoint_path, a.scene)))
        throw IoError(a.output + ": the output would overwrite the input " + a.scene);
    if (a.time_budget) {
        q.time_budget = parse_duration(*a.time_budget);
        if (q.time_budget <= 0)
            throw UsageError("--time expects a duration such as 30s, 2m or 0.5h, found \"" +
                             *a.time_budget + "\"");
    }
    return q;
}

/// Refuses outputs that would overwrite one of the scene's inputs.
void check_outputs_not_inputs(const SceneDesc& desc, const RenderArgs& a, const RenderRequest& q) {
    for (const auto& f : desc.input_files)
        if (same_file(a.output, f) || (q.checkpointing && same_file(q.checkpoint_path, f)))
            throw IoError((same_file(a.output, f) ? a.output : q.checkpoint_path) +
                          ": the output would overwrite " + f + ", an input of the scene");
}

/// The part of the image and of each pixel's samples this process renders.
struct Share {
    Rect rect;
    int s_begin = 0, s_end = 0;
    bool progressive = false;
};

Share render_share(const RenderArgs& a, const RenderOptions& opt, const RenderRequest& q) {
    Share sh;
    sh.rect = Rect{0, 0, opt.width, opt.height};
    if (a.region) sh.rect = parse_region(*a.region, opt.width, opt.height);
    if (a.tile) sh.rect = parse_tile(*a.tile, opt.width, opt.height);
    sh.s_end = opt.spp;
    if (a.samples) std::tie(sh.s_begin, sh.s_end) = parse_sample_range(*a.samples, opt.spp);
    sh.progressive = q.time_budget > 0 || a.target_error.has_value();
    if (sh.progressive) sh.s_end = a.over.spp.value_or(65536);
    return sh;
}

/// Refuses, before allocating, a render whose counts imply more memory than allowed.
void check_memory(const RenderArgs& a, const SceneDesc& desc, const Share& sh,
                  const RenderRequest& q) {
    size_t prims = 0;
    const Rect& r = sh.rect;
    const double region_px = double(r.x1 - r.x0) * double(r.y1 - r.y0);
    const double scene_bytes = RenderScene::estimate_build_bytes(desc, &prims);
    // the film, the pass buffer, the output image and (when checkpointing) its serialised copy
    const double film_bytes =
        Film::bytes_for(region_px, aovs_need_first_hit(q.aovs)) * (q.checkpointing ? 3.0 : 2.0) +
        region_px * (7 + 10) * sizeof(float);
    if (scene_bytes + film_bytes > q.max_memory)
        throw IoError(a.scene + ": the render needs an estimated " + gib(scene_bytes + film_bytes) +
                      " (" + std::to_string(prims) +
                      " primitives after instancing: " + gib(scene_bytes) + "; " +
                      std::to_string(r.x1 - r.x0) + "x" + std::to_string(r.y1 - r.y0) +
                      " film: " + gib(film_bytes) + "), over the memory limit of " +
                      gib(q.max_memory) + " (--max-memory; default 90% of this machine's memory)");
}

/// Replays one pixel (--debug-pixel x,y).
void run_debug_pixel(const std::string& where, const RenderScene& scene, const Camera& camera,
                     const RenderOptions& opt) {
    int x = -1, y = -1;
    char comma = 0;
    std::istringstream ps(where);
    if (!(ps >> x >> comma >> y) || comma != ',' || x < 0 || y < 0 || x >= opt.width ||
        y >= opt.height)
        throw UsageError("--debug-pixel expects x,y inside the " + std::to_string(opt.width) + "x" +
                         std::to_string(opt.height) + " image");
    debug_pixel(scene, camera, opt, x, y, stdout);
}

/// The film: fresh, or the checkpoint's state after checking it belongs to this render.
Film start_film(const RenderArgs& a, const RenderRequest& q, const Share& sh,
                const CheckpointInfo& expect) {
    const Rect& r = sh.rect;
    const bool first_hit = aovs_need_first_hit(q.aovs);
    if (!a.resume) return Film(r.x1 - r.x0, r.y1 - r.y0, r.x0, r.y0, sh.s_begin, first_hit);
    CheckpointInfo ci;
    Film f = read_checkpoint(q.checkpoint_path, ci);
    auto refuse = [&](const std::string& what) {
        throw IoError(q.checkpoint_path + ": cannot resume: the checkpoint is of " + what +
                      "; delete it or render without --resume");
    };
    if (ci.scene_hash != expect.scene_hash)
        refuse("a different scene (its files or assets changed since)");
    if (ci.settings != expect.settings) refuse("other settings (" + ci.settings + ")");
    if (ci.version != expect.version) refuse("ntraycer " + ci.version);
    if (ci.first_hit != first_hit)
        refuse(ci.first_hit ? "a render with albedo, normal or depth layers (--aov)"
                            : "a render without albedo, normal or depth layers (--aov)");
    if (f.x0() != r.x0 || f.y0() != r.y0 || f.width() != r.x1 - r.x0 || f.height() != r.y1 - r.y0 ||
        f.sample_begin() != sh.s_begin)
        refuse("another region or sample range");
    if (f.sample_end() > sh.s_end)
        refuse(std::to_string(f.samples()) + " samples, more than the " +
               std::to_string(sh.s_end - sh.s_begin) + " asked for");
    if (!a.quiet)
        std::cerr << "resume: " << q.checkpoint_path << " holds " << f.samples()
                  << " spp; rendering up to " << sh.s_end - sh.s_begin << "\n";
    return f;
}

/// Where each phase's time went, for the summary.
struct PhaseTimes {
    LoadTimings load;
    double build = 0, write = 0, first_sample = 0;
};

void print_summary(const RenderArgs& a, const RenderOptions& opt, const RenderScene& scene,
                   const Film& film, const RenderStats& stats, const PhaseTimes& t) {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::fprintf(stderr,
                 "wrote %s (%dx%d, %d spp, %s, %s sampler, max depth %d, seed %llu)\n"
                 "scene: %zu primitives (%zu triangles, %zu quads, %zu spheres), %zu lights, %zu "
                 "materials\n"
                 "time: parse %.3fs, load %.3fs, flatten %.3fs, bvh build %.3fs (%zu 8-wide nodes, "
                 "depth %d), "
                 "render %.3fs, write %.3fs; first sample %.3fs after start\n"
                 "kernel: %s\n"
                 "speed: %.3g samples/s, %.3g rays/s on %d threads\n"
                 "memory: scene %.1f KiB, peak resident %.1f MiB\n",
                 a.output.c_str(), film.width(), film.height(), opt.spp, name_of(opt.integrator),
                 name_of(opt.sampler), opt.max_depth, (unsigned long long)opt.seed,
                 scene.primitive_count(), scene.triangle_count, scene.quads.size(),
                 scene.spheres.size(), scene.lights.size(), scene.materials.size(),
                 t.load.parse_seconds, t.load.load_seconds, t.build - scene.bvh_build_seconds,
                 scene.bvh_build_seconds, scene.bvh.wide.size(), scene.bvh.depth(), stats.seconds,
                 t.write, t.first_sample,
                 kernel_description(opt.integrator, !scene.lights.empty(), scene.plain_shading,
                                    opt.specialise)
                     .c_str(),
                 double(stats.samples) / std::max(stats.seconds, 1e-9),
                 double(stats.rays) / std::max(stats.seconds, 1e-9), stats.threads,
                 double(scene.memory_bytes()) / 1024.0, double(ru.ru_maxrss) / 1024.0);
}

int run_render(RenderArgs a) {
    // Until the film exists a signal quits at once (signals.h): parsing and loading a large
    // scene can take a while, and nothing is lost by stopping them.
    set_cancellable(false);
    const RenderRequest q = check_request(a);
    if (a.integrator) a.over.integrator = parse_name<Integrator>(*a.integrator);
    if (a.sampler) a.over.sampler = parse_name<SamplerKind>(*a.sampler);
    if (a.caustics) a.over.caustics = *a.caustics == "on";
    if (a.indirect) a.over.indirect = *a.indirect == "on";

    PhaseTimes times;
    // A large scene takes seconds to parse: say what is being read, and that an interrupt stops it.
    std::error_code size_error;
    const auto scene_size = std::filesystem::file_size(a.scene, size_error);
    if (!a.quiet && !size_error && scene_size >= (16u << 20))
        std::fprintf(stderr, "ntraycer: reading %s (%.1f MB)\n", a.scene.c_str(),
                     double(scene_size) / 1e6);
    SceneDesc desc = load_scene_file(a.scene, {.max_file_bytes = q.max_memory}, &times.load);
    for (const auto& w : desc.warnings) std::cerr << w << "\n";
    if (!a.quiet)
        for (const auto& s : desc.import_summaries) std::cerr << "import: " << s << "\n";
    check_outputs_not_inputs(desc, a, q);

    RenderOptions opt = resolve_render_options(desc, a.over);
    const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    if (desc.camera_aspect > 0.f &&
        std::abs(desc.camera_aspect - float(opt.width) / float(opt.height)) > 1e-3f)
        std::cerr << "warning: the file camera's aspect ratio " << desc.camera_aspect
                  << " differs from the image's " << float(opt.width) / float(opt.height)
                  << "; keeping its vertical field of view\n";
    const Share sh = render_share(a, opt, q);
    check_memory(a, desc, sh, q);

    auto t_build = std::chrono::steady_clock::now();
    RenderScene scene;
    tbb::task_arena(threads).execute([&] { scene = RenderScene::build(desc); });
    times.build = seconds_since(t_build);
    // The image module loads in the background while the render runs. Started during the scene
    // build, its mmap-heavy loading slows the build's page faults and parallel loops.
    if (q.needs_image_module) preload_image_module(a.output);
    Camera camera(desc.camera, opt.width, opt.height);
    if (a.explain) {
        SceneFeatures f = analyse_scene(scene, desc.camera.position,
                                        desc.camera.thin_lens ? desc.camera.aperture : 0.f);
        std::cerr << explain_plan(f, opt.effects, opt.integrator, opt.specialise);
        std::cerr << sampling_plan(opt, sh.s_end - sh.s_begin);
    }
    for (const auto& w : scene.warnings) std::cerr << "warning: " << w << "\n";
    if (a.debug_pixel) {
        run_debug_pixel(*a.debug_pixel, scene, camera, opt);
        return 0;
    }

    const std::string scene_hash = hex64(scene_inputs_hash(desc));
    const std::string settings = render_settings_key(opt);
    const CheckpointInfo ckpt_info{NTRAYCER_VERSION, scene_hash, settings, opt.width, opt.height};
    Film film = start_film(a, q, sh, ckpt_info);
    set_cancellable(true);

    RenderProgress progress;
    RenderStats stats;
    PassPolicy policy;
    policy.s_end = sh.s_end;
    policy.progressive = sh.progressive;
    policy.time_budget = q.time_budget;
    policy.target_error = a.target_error.value_or(-1);
    JobControl control;
    control.cancel = &cancel_flag();
    control.progress = &progress;
    auto last_ckpt = std::chrono::steady_clock::now();
    // A checkpoint that cannot be written (a full disk) is reported and the render goes on: the
    // image is worth more than the means to resume it.
    std::string checkpoint_failure;
    auto save_checkpoint = [&](const Film& f) {
        try {
            write_checkpoint(q.checkpoint_path, f, ckpt_info);
            checkpoint_failure.clear();
        } catch (const IoError& e) {
            if (checkpoint_failure.empty())
                std::cerr << "ntraycer: warning: " << e.what() << "; the render goes on\n";
            checkpoint_failure = e.what();
        }
    };
    // Where stderr is a log (not a terminal), the first completed pass is reported: from then on
    // an interrupt writes an image of the completed samples instead of nothing.
    bool first_pass_reported = a.quiet || isatty(STDERR_FILENO);
    control.after_pass = [&](const Film& f) {
        if (!first_pass_reported) {
            std::fprintf(stderr, "render: first pass completed (%d spp)\n", f.samples());
            first_pass_reported = true;
        }
        if (q.checkpointing && q.checkpoint_every > 0 &&
            seconds_since(last_ckpt) >= q.checkpoint_every && f.sample_end() < sh.s_end) {
            save_checkpoint(f);
            last_ckpt = std::chrono::steady_clock::now();
        }
    };
    JobOutcome outcome;
    times.first_sample = seconds_since(process_start());
    {
        ProgressDisplay display(progress, a.quiet);
        outcome = run_passes(scene, camera, opt, film, policy, stats, control);
    }
    const bool interrupted = outcome.cancelled;
    opt.spp = film.samples();
    if (q.checkpointing && film.samples() > 0) save_checkpoint(film);
    if (film.samples() == 0) {
        std::cerr << "ntraycer: interrupted before the first pass completed; no image written\n";
        return signal_exit_code();
    }

    auto t_write = std::chrono::steady_clock::now();
    if (q.part) {
        PartInfo pi;
        pi.version = NTRAYCER_VERSION;
        pi.scene_hash = scene_hash;
        pi.scene_file = a.scene;
        pi.settings = settings;
        pi.image_width = opt.width;
        pi.image_height = opt.height;
        pi.render_seconds = stats.seconds;
        pi.aovs = aov_list(q.aovs);
        write_part(a.output, film, pi);
    } else {
        ImageMetadata meta{opt.spp,       opt.seed,   name_of(opt.integrator),
                           stats.seconds, scene_hash, a.scene,
                           interrupted,   settings};
        const ExtraChannels layers = q.aovs ? aov_channels(q.aovs, aov_planes(film, q.aovs),
                                                           size_t(film.width()) * film.height())
                                            : ExtraChannels{};
        write_image(a.output, film.pixels(), opt.width, opt.height, meta, a.exposure, layers);
    }
    times.write = seconds_since(t_write);

    if (!a.quiet) {
        print_summary(a, opt, scene, film, stats, times);
        const Rect& r = sh.rect;
        if (q.part)
            std::fprintf(stderr, "part: pixels (%d, %d)-(%d, %d), samples [%d, %d)\n", r.x0, r.y0,
                         r.x1, r.y1, film.sample_begin(), film.sample_end());
        if (film.adaptive()) {
            const double pixels = double(film.width()) * film.height();
            double total = 0;
            int lo = film.samples(), hi = 0;
            for (int y = 0; y < film.height(); ++y)
                for (int x = 0; x < film.width(); ++x) {
                    total += film.count(x, y);
                    lo = std::min(lo, film.count(x, y));
                    hi = std::max(hi, film.count(x, y));
                }
            std::fprintf(stderr,
                         "adaptive: %.1f%% of pixels converged (relative error <= %g); %.1f spp on "
                         "average (%d..%d), %.0f%% of the samples of a uniform render%s\n",
                         100.0 * double(film.done_count()) / pixels, opt.adaptive_threshold,
                         total / pixels, lo, hi, 100.0 * total / (pixels * sh.s_end),
                         outcome.converged ? "; every pixel converged before the spp cap" : "");
        }
        if (outcome.estimate >= 0)
            std::fprintf(
                stderr,
                "progressive: %d spp reached; estimated relative error %.4g (half-buffer)\n",
                opt.spp, outcome.estimate);
        if (stats.bad_samples)
            std::fprintf(stderr,
                         "warning: %llu non-finite or negative samples were dropped; the first at "
                         "pixel (%d, %d), sample %d: replay with --debug-pixel %d,%d\n",
                         (unsigned long long)stats.bad_samples, stats.bad_x, stats.bad_y,
                         stats.bad_sample, stats.bad_x, stats.bad_y);
        if (q.checkpointing)
            std::fprintf(stderr, "checkpoint: %s (%d spp; continue with --resume)\n",
                         q.checkpoint_path.c_str(), film.samples());
    }
    if (interrupted) {
        std::fprintf(stderr,
                     "ntraycer: interrupted: %s holds the %d completed samples per pixel%s\n",
                     a.output.c_str(), film.samples(),
                     q.checkpointing && checkpoint_failure.empty()
                         ? "; continue with --resume"
                         : " (render with --checkpoint to be able to resume)");
        return signal_exit_code();
    }
    if (signal_exit_code() != 0) {
        // The signal came after the last pass: the image is complete, and the exit code still
        // says that the process was asked to stop.
        std::fprintf(stderr,
                     "ntraycer: interrupted while writing: %s is complete (%d spp); exit code %d "
                     "reports the signal\n",
                     a.output.c_str(), film.samples(), signal_exit_code());
        return signal_exit_code();
    }
    if (!checkpoint_failure.empty()) {
        std::fprintf(stderr, "ntraycer: error: %s was written, but its checkpoint was not: %s\n",
                     a.output.c_str(), checkpoint_failure.c_str());
        return 1;
    }
    return 0;
}

}  // namespace

Subcommand add_render_command(CLI::App& app) {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand("render", "Render a scene file to an image");
    c->add_option("scene", a->scene, "Scene (.json) or model file (.gltf, .glb, .obj)")->required();
    c->add_option("-o,--output", a->output,
                  "Output image: .png .jpg .tif (8-bit sRGB) or .exr .hdr .pfm (float)")
        ->required();
    c->add_option("--spp", a->over.spp, "Samples per pixel (overrides the scene)")
        ->check(CLI::Range(1, 1 << 24));
    c->add_option("--width", a->over.width, "Image width in pixels")->check(CLI::Range(1, 65536));
    c->add_option("--height", a->over.height, "Image height in pixels")
        ->check(CLI::Range(1, 65536));
    c->add_option("--threads", a->over.threads, "Worker threads (default: all cores)")
        ->check(CLI::Range(1, 4096));
    c->add_option("--seed", a->over.seed, "Random seed")->check(unsigned64());
    c->add_option("--max-depth", a->over.max_depth, "Maximum path segments")
        ->check(CLI::Range(1, 100000));
    c->add_option("--integrator", a->integrator, "Light transport strategy")
        ->check(CLI::IsMember(names_of<Integrator>().names()));
    c->add_option("--exposure", a->exposure, "Exposure in stops for 8-bit outputs")
        ->check(finite_range(-64.0, 64.0));
    c->add_flag("-q,--quiet", a->quiet, "No progress or summary on stderr");
    c->add_flag("--explain", a->explain,
                "Print the render plan (effects on/off and kernel) before rendering");
    c->add_flag("--generic", a->over.generic,
                "Run the requested integrator's kernel even where the scene lets a cheaper one "
                "give the same "
                "image");
    c->add_option("--caustics", a->caustics,
                  "Caustic paths (overrides effects.caustics; off is biased)")
        ->check(CLI::IsMember({"on", "off"}));
    c->add_option("--indirect", a->indirect,
                  "Indirect light (overrides effects.indirect; off is biased)")
        ->check(CLI::IsMember({"on", "off"}));
    c->add_option("--max-specular-depth", a->over.max_specular_depth,
                  "Maximum specular bounces per path")
        ->check(CLI::Range(0, 100000));
    c->add_option("--sampler", a->sampler, "Sample generator (overrides the scene)")
        ->check(CLI::IsMember(names_of<SamplerKind>().names()));
    c->add_option("--time", a->time_budget,
                  "Render whole sample passes until this much render time is spent (e.g. 30s, 2m)");
    c->add_option(
         "--target-error", a->target_error,
         "Stop when the estimated relative error (half-buffer RMS) is below this (e.g. 0.01)")
        ->check(finite_range(1e-6, 10.0));
    c->add_option("--debug-pixel", a->debug_pixel,
                  "Replay one pixel: print each of its samples (x,y), write no image");
    c->add_option(
        "--checkpoint", a->checkpoint,
        "Save the exact render state this often (e.g. 5m), on Ctrl-C and at the end, for --resume");
    c->add_option("--checkpoint-file", a->checkpoint_file,
                  "Checkpoint path (default: OUTPUT.ntckpt)");
    c->add_flag("--resume", a->resume,
                "Continue from the checkpoint (same scene and settings; --spp may grow)");
    c->add_option("--samples", a->samples,
                  "Render only sample indices BEGIN:END of every pixel, or share I/N of the spp (a "
                  "part for merge)");
    c->add_option("--region", a->region,
                  "Render only pixels X0,Y0,X1,Y1 (exclusive ends; a part for merge)");
    c->add_option("--tile", a->tile,
                  "Render only row band I of N (I/N, 0-based; a part for merge)");
    c->add_option("--adaptive-threshold", a->over.adaptive_threshold,
                  "Adaptive sampling: a pixel stops once its estimated relative error is at most "
                  "this (e.g. 0.01; 0 = off)")
        ->check(CLI::Range(0.0, 1.0));
    c->add_option("--adaptive-min-spp", a->over.adaptive_min_spp,
                  "Adaptive sampling: samples every pixel gets first (default 16)")
        ->check(CLI::Range(2, 1 << 24));
    c->add_option("--aov", a->aov,
                  "Extra EXR layers for denoisers and compositors: albedo,normal,depth,variance");
    c->add_option("--max-memory", a->max_memory,
                  "Refuse renders estimated to need more (e.g. 8G; default 90% of RAM)");
    return {c, [a] { return run_render(*a); }};
}

}  // namespace ntraycer::app
