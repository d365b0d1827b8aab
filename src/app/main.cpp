// ntraycer command line: parse arguments -> call the library -> print errors -> exit code.
// Exit codes: 0 success, 1 bad scene / unreadable input / unwritable output, 2 usage error.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/checkpoint.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/io/part_file.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/render/metrics.h"
#include "ntraycer/render/merge.h"
#include "ntraycer/render/progress.h"
#include "ntraycer/render/render_job.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/render/study.h"
#include "ntraycer/scene/features.h"
#include "ntraycer/version.h"

using namespace ntraycer;
namespace fs = std::filesystem;

namespace {

struct RenderArgs {
    std::string scene, output;
    std::optional<int> spp, width, height, threads, max_depth;
    std::optional<uint64_t> seed;
    std::optional<std::string> integrator;
    float exposure = 0.f;
    bool quiet = false;
    bool explain = false;
    bool generic = false;
    std::optional<std::string> caustics, indirect;
    std::optional<int> max_specular_depth;
    std::optional<std::string> debug_pixel;
    std::optional<std::string> time_budget;
    std::optional<std::string> sampler;
    std::optional<double> target_error;
    std::optional<std::string> checkpoint, checkpoint_file;
    bool resume = false;
    std::optional<std::string> samples, region, tile, max_memory;
};

/// A message that quotes bytes from a file, made safe for a terminal: bytes that are not valid
/// UTF-8 and control characters other than newline and tab are shown as \xNN.
std::string printable(const std::string& s) {
    std::string out;
    auto hex = [&](unsigned char c) {
        char b[5];
        std::snprintf(b, sizeof b, "\\x%02X", c);
        out += b;
    };
    for (size_t i = 0; i < s.size();) {
        unsigned char c = (unsigned char)s[i];
        size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
        bool ok = len > 0 && i + len <= s.size() && !(len == 2 && c < 0xC2);
        for (size_t k = 1; ok && k < len; ++k) ok = ((unsigned char)s[i + k] >> 6) == 0x2;
        if (!ok) {
            hex(c);
            ++i;
        } else if (len == 1 && c < 0x20 && c != '\n' && c != '\t') {
            hex(c);
            ++i;
        } else {
            out.append(s, i, len);
            i += len;
        }
    }
    return out;
}

/// Usage errors (exit code 2) found after CLI11's own checks.
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// "30s", "2m", "1.5h" or plain seconds; negative or unparsable gives -1.
double parse_duration(const std::string& t) {
    size_t pos = 0;
    double v = -1;
    try {
        v = std::stod(t, &pos);
    } catch (...) {
        return -1;
    }
    std::string unit = t.substr(pos);
    double scale = unit.empty() || unit == "s"    ? 1
                   : unit == "ms"                 ? 1e-3
                   : unit == "m" || unit == "min" ? 60
                   : unit == "h"                  ? 3600
                                                  : -1;
    if (scale < 0 || !(v > 0) || !std::isfinite(v)) return -1;
    return v * scale;
}

/// "8G", "512M", "2.5GiB", "1000000" (bytes); unparsable gives -1.
double parse_bytes(const std::string& t) {
    size_t pos = 0;
    double v = -1;
    try {
        v = std::stod(t, &pos);
    } catch (...) {
        return -1;
    }
    std::string u = t.substr(pos);
    for (auto& c : u) c = char(std::toupper((unsigned char)c));
    if (u.size() > 1 && u.back() == 'B') u.pop_back();
    if (u.size() > 1 && u.back() == 'I') u.pop_back();
    double scale = u.empty() || u == "B" ? 1
                   : u == "K"            ? 1024.0
                   : u == "M"            ? 1024.0 * 1024
                   : u == "G"            ? 1024.0 * 1024 * 1024
                   : u == "T"            ? 1024.0 * 1024 * 1024 * 1024
                                         : -1;
    if (scale < 0 || !(v > 0) || !std::isfinite(v)) return -1;
    return v * scale;
}

/// Physical memory, or the cgroup (container) limit if lower.
double machine_memory_bytes() {
    double phys = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    std::ifstream cg("/sys/fs/cgroup/memory.max");
    std::string v;
    if (cg >> v && v != "max") {
        double lim = std::atof(v.c_str());
        if (lim > 0 && lim < phys) phys = lim;
    }
    return phys;
}

std::string gib(double bytes) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
    return b;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string hex64(uint64_t h) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", (unsigned long long)h);
    return b;
}

// Signals: the first SIGINT/SIGTERM asks the render to stop after abandoning the pass in flight
// (the completed samples are written); a second one removes temporary files and quits at once.
std::atomic<bool> g_cancel{false};
std::atomic<int> g_signal{0};
std::atomic<bool> g_cancellable{false};  // a render that stops at the next pass boundary

extern "C" void on_signal(int sig) {
    // Commands that cannot stop early (merge, study, ...) quit at once, leaving no temp files.
    if (g_signal.exchange(sig) != 0 || !g_cancellable.load()) {
        remove_pending_temp_files();
        _exit(128 + sig);
    }
    g_cancel.store(true);
    const char msg[] = "\nntraycer: interrupted; finishing with the completed samples (again to quit at once)\n";
    ssize_t ignored = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)ignored;
}

void install_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

/// Same file (existing) or same normalised path.
bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

/// Parses "a:b" (sample indices [a, b)) or "i/N" (the i-th of N equal shares of spp samples).
std::pair<int, int> parse_sample_range(const std::string& t, int spp) {
    int a = -1, b = -1;
    char sep = 0, extra = 0;
    std::istringstream ss(t);
    bool ok = bool(ss >> a >> sep >> b) && !(ss >> extra);
    if (ok && sep == '/') {
        if (b < 1 || a < 0 || a >= b || b > spp)
            throw UsageError("--samples I/N expects 0 <= I < N <= spp (" + std::to_string(spp) +
                             "), found \"" + t + "\"");
        return {int(int64_t(spp) * a / b), int(int64_t(spp) * (a + 1) / b)};
    }
    if (!ok || sep != ':' || a < 0 || b <= a || b > (1 << 24))
        throw UsageError("--samples expects BEGIN:END with 0 <= BEGIN < END <= 16777216, or I/N, "
                         "found \"" + t + "\"");
    return {a, b};
}

struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// "x0,y0,x1,y1" (x1, y1 exclusive) inside the image.
Rect parse_region(const std::string& t, int w, int h) {
    Rect r;
    char c1 = 0, c2 = 0, c3 = 0, extra = 0;
    std::istringstream ss(t);
    if (!(ss >> r.x0 >> c1 >> r.y0 >> c2 >> r.x1 >> c3 >> r.y1) || c1 != ',' || c2 != ',' ||
        c3 != ',' || (ss >> extra) || r.x0 < 0 || r.y0 < 0 || r.x1 > w || r.y1 > h ||
        r.x1 <= r.x0 || r.y1 <= r.y0)
        throw UsageError("--region expects X0,Y0,X1,Y1 (X1, Y1 exclusive) inside the " +
                         std::to_string(w) + "x" + std::to_string(h) + " image, found \"" + t +
                         "\"");
    return r;
}

/// "i/N": the i-th (0-based) of N bands of whole rows of the image.
Rect parse_tile(const std::string& t, int w, int h) {
    int i = -1, n = 0;
    char slash = 0, extra = 0;
    std::istringstream ss(t);
    if (!(ss >> i >> slash >> n) || slash != '/' || (ss >> extra) || n < 1 || i < 0 || i >= n ||
        n > h)
        throw UsageError("--tile expects I/N with 0 <= I < N <= image height, found \"" + t +
                         "\"");
    return Rect{0, int(int64_t(h) * i / n), w, int(int64_t(h) * (i + 1) / n)};
}

/// When main() began: the time to the first sample is measured from here (the dynamic loader's
/// work before main is a few milliseconds now that OpenImageIO is a module).
std::chrono::steady_clock::time_point g_main_start;

int run_render(const RenderArgs& a) {
    using clock = std::chrono::steady_clock;
    g_cancellable = true;
    const bool part_mode = a.samples || a.region || a.tile;
    std::string problem = output_problem(a.output);
    if (!problem.empty()) {
        std::cerr << "ntraycer: error: " << a.output << ": " << problem << "\n";
        return problem.rfind("unsupported", 0) == 0 ? 2 : 1;
    }
    const bool needs_image_module = write_needs_image_module(a.output);
    if (needs_image_module) check_image_module(a.output);
    if (part_mode && lower_extension(a.output) != ".exr")
        throw UsageError("--samples, --region and --tile write a part file for `ntraycer merge`, "
                         "which is OpenEXR: name the output .exr");
    if (a.samples && a.samples->find(':') != std::string::npos && a.spp)
        throw UsageError("--samples BEGIN:END gives the sample range itself; it cannot be "
                         "combined with --spp (I/N shares can)");
    if (a.samples && (a.time_budget || a.target_error))
        throw UsageError("--samples cannot be combined with --time or --target-error");
    if (a.region && a.tile) throw UsageError("give either --region or --tile, not both");
    if (a.resume && (a.time_budget)) throw UsageError("--resume cannot be combined with --time");
    double checkpoint_every = 0;
    if (a.checkpoint) {
        checkpoint_every = parse_duration(*a.checkpoint);
        if (checkpoint_every <= 0)
            throw UsageError("--checkpoint expects a duration such as 30s, 5m or 1h, found \"" +
                             *a.checkpoint + "\"");
    }
    const bool checkpointing = a.checkpoint || a.resume;
    const std::string ckpt_path = a.checkpoint_file.value_or(a.output + ".ntckpt");
    double max_memory = 0.9 * machine_memory_bytes();
    if (a.max_memory) {
        max_memory = parse_bytes(*a.max_memory);
        if (max_memory <= 0)
            throw UsageError("--max-memory expects a size such as 8G or 512M, found \"" +
                             *a.max_memory + "\"");
    }
    if (same_file(a.output, a.scene) || (checkpointing && same_file(ckpt_path, a.scene)))
        throw IoError(a.output + ": the output would overwrite the input " + a.scene);
    double budget = -1;
    if (a.time_budget) {
        budget = parse_duration(*a.time_budget);
        if (budget <= 0)
            throw UsageError("--time expects a duration such as 30s, 2m or 0.5h, found \"" +
                             *a.time_budget + "\"");
    }

    auto t_parse = clock::now();
    SceneDesc desc =
        is_model_file(a.scene) ? scene_for_model_file(a.scene) : parse_scene_file(a.scene);
    double parse_s = seconds_since(t_parse);
    auto t_load = clock::now();
    load_external_files(desc, max_memory);
    double load_s = seconds_since(t_load);
    for (const auto& w : desc.warnings) std::cerr << w << "\n";
    if (!a.quiet)
        for (const auto& s : desc.import_summaries) std::cerr << "import: " << s << "\n";
    for (const auto& f : desc.input_files)
        if (same_file(a.output, f) || (checkpointing && same_file(ckpt_path, f)))
            throw IoError((same_file(a.output, f) ? a.output : ckpt_path) +
                          ": the output would overwrite " + f + ", an input of the scene");

    RenderOptions opt;
    const RenderSettings& rs = desc.render;
    opt.width = a.width.value_or(rs.width);
    opt.height = a.height.value_or(rs.height);
    opt.spp = a.spp.value_or(rs.spp);
    opt.max_depth = a.max_depth.value_or(rs.max_depth);
    opt.seed = a.seed.value_or(rs.seed);
    opt.integrator = rs.integrator;
    if (a.integrator)
        opt.integrator = *a.integrator == "bsdf"  ? Integrator::Bsdf
                         : *a.integrator == "nee" ? Integrator::Nee
                                                  : Integrator::Mis;
    opt.threads = a.threads.value_or(0);
    opt.effects = desc.effects;
    if (a.caustics) opt.effects.caustics = *a.caustics == "on";
    if (a.indirect) opt.effects.indirect = *a.indirect == "on";
    if (a.max_specular_depth) opt.effects.max_specular_depth = *a.max_specular_depth;
    opt.generic = a.generic;
    opt.sampler = rs.sobol ? SamplerKind::Sobol : SamplerKind::Independent;
    if (a.sampler)
        opt.sampler = *a.sampler == "sobol" ? SamplerKind::Sobol : SamplerKind::Independent;
    int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    if (desc.camera_aspect > 0.f &&
        std::abs(desc.camera_aspect - float(opt.width) / float(opt.height)) > 1e-3f)
        std::cerr << "warning: the file camera's aspect ratio " << desc.camera_aspect
                  << " differs from the image's " << float(opt.width) / float(opt.height)
                  << "; keeping its vertical field of view\n";

    // What this process renders: a region of the image and a range of sample indices.
    Rect rect{0, 0, opt.width, opt.height};
    if (a.region) rect = parse_region(*a.region, opt.width, opt.height);
    if (a.tile) rect = parse_tile(*a.tile, opt.width, opt.height);
    int s_begin = 0, s_end = opt.spp;
    if (a.samples) std::tie(s_begin, s_end) = parse_sample_range(*a.samples, opt.spp);
    const bool progressive = budget > 0 || a.target_error.has_value();
    if (progressive) s_end = a.spp.value_or(65536);

    // Memory: refuse before allocating what the counts in the files imply.
    size_t prims = 0;
    const double region_px = double(rect.x1 - rect.x0) * double(rect.y1 - rect.y0);
    const double scene_bytes = RenderScene::estimate_build_bytes(desc, &prims);
    // the film, the pass buffer, the output image and (when checkpointing) its serialised copy
    const double film_bytes =
        Film::bytes_for(region_px) * (checkpointing ? 3.0 : 2.0) + region_px * 7 * sizeof(float);
    if (scene_bytes + film_bytes > max_memory)
        throw IoError(a.scene + ": the render needs an estimated " +
                      gib(scene_bytes + film_bytes) + " (" + std::to_string(prims) +
                      " primitives after instancing: " + gib(scene_bytes) + "; " +
                      std::to_string(rect.x1 - rect.x0) + "x" + std::to_string(rect.y1 - rect.y0) +
                      " film: " + gib(film_bytes) + "), over the memory limit of " +
                      gib(max_memory) + " (--max-memory; default 90% of this machine's memory)");

    auto t_build = clock::now();
    RenderScene scene;
    tbb::task_arena(threads).execute([&] { scene = RenderScene::build(desc); });
    double build_s = seconds_since(t_build);
    // OpenImageIO loads in the background while the render runs. Started during the scene
    // build, its 0.4 s of mmap-heavy loading slowed the build's page faults and parallel loops
    // by about as much (1.3M triangles: flatten 0.06-0.10 s -> 0.31-0.62 s).
    if (needs_image_module) preload_image_module(a.output);
    Camera camera(desc.camera, opt.width, opt.height);
    if (g_cancel.load()) {
        std::cerr << "ntraycer: interrupted before rendering; nothing written\n";
        return 128 + g_signal.load();
    }

    if (a.explain) {
        SceneFeatures f = analyse_scene(scene, desc.camera.position,
                                        desc.camera.thin_lens ? desc.camera.aperture : 0.f);
        std::cerr << explain_plan(f, opt.effects, opt.integrator, opt.generic);
    }
    for (const auto& w : scene.warnings) std::cerr << "warning: " << w << "\n";
    if (a.debug_pixel) {
        int x = -1, y = -1;
        char comma = 0;
        std::istringstream ps(*a.debug_pixel);
        if (!(ps >> x >> comma >> y) || comma != ',' || x < 0 || y < 0 || x >= opt.width ||
            y >= opt.height)
            throw UsageError("--debug-pixel expects x,y inside the " + std::to_string(opt.width) +
                             "x" + std::to_string(opt.height) + " image");
        debug_pixel(scene, camera, opt, x, y, stdout);
        return 0;
    }

    // The film: fresh, or the checkpoint's state after checking it belongs to this render.
    const std::string scene_hash = hex64(scene_inputs_hash(desc));
    const std::string settings = render_settings_key(opt);
    std::optional<Film> film_holder;
    if (a.resume) {
        CheckpointInfo ci;
        Film f = read_checkpoint(ckpt_path, ci);
        auto refuse = [&](const std::string& what) {
            throw IoError(ckpt_path + ": cannot resume: the checkpoint is of " + what +
                          "; delete it or render without --resume");
        };
        if (ci.scene_hash != scene_hash)
            refuse("a different scene (its files or assets changed since)");
        if (ci.settings != settings) refuse("other settings (" + ci.settings + ")");
        if (ci.version != NTRAYCER_VERSION) refuse("ntraycer " + ci.version);
        if (f.x0() != rect.x0 || f.y0() != rect.y0 || f.width() != rect.x1 - rect.x0 ||
            f.height() != rect.y1 - rect.y0 || f.sample_begin() != s_begin)
            refuse("another region or sample range");
        if (f.sample_end() > s_end)
            refuse(std::to_string(f.samples()) + " samples, more than the " +
                   std::to_string(s_end - s_begin) + " asked for");
        if (!a.quiet)
            std::cerr << "resume: " << ckpt_path << " holds " << f.samples()
                      << " spp; rendering up to " << s_end - s_begin << "\n";
        film_holder.emplace(std::move(f));
    } else {
        film_holder.emplace(rect.x1 - rect.x0, rect.y1 - rect.y0, rect.x0, rect.y0, s_begin);
    }
    Film& film = *film_holder;
    CheckpointInfo ckpt_info{NTRAYCER_VERSION, scene_hash, settings, opt.width, opt.height};

    RenderProgress progress;
    RenderStats stats;
    PassPolicy policy;
    policy.s_end = s_end;
    policy.progressive = progressive;
    policy.time_budget = budget;
    policy.target_error = a.target_error.value_or(-1);
    JobControl control;
    control.cancel = &g_cancel;
    control.progress = &progress;
    auto last_ckpt = clock::now();
    if (checkpointing && checkpoint_every > 0)
        control.after_pass = [&](const Film& f) {
            if (seconds_since(last_ckpt) >= checkpoint_every && f.sample_end() < s_end) {
                write_checkpoint(ckpt_path, f, ckpt_info);
                last_ckpt = clock::now();
            }
        };
    JobOutcome outcome;
    const double first_sample_s = seconds_since(g_main_start);
    {
        ProgressDisplay display(progress, a.quiet);
        outcome = run_passes(scene, camera, opt, film, policy, stats, control);
    }
    const bool interrupted = outcome.cancelled;
    opt.spp = film.samples();
    if (checkpointing && film.samples() > 0) write_checkpoint(ckpt_path, film, ckpt_info);
    if (film.samples() == 0) {
        std::cerr << "ntraycer: interrupted before the first pass completed; no image written\n";
        return 128 + g_signal.load();
    }

    auto t_write = clock::now();
    if (part_mode) {
        PartInfo pi;
        pi.version = NTRAYCER_VERSION;
        pi.scene_hash = scene_hash;
        pi.scene_file = a.scene;
        pi.settings = settings;
        pi.image_width = opt.width;
        pi.image_height = opt.height;
        pi.render_seconds = stats.seconds;
        write_part(a.output, film, pi);
    } else {
        ImageMetadata meta{opt.spp,    opt.seed, integrator_name(opt.integrator), stats.seconds,
                           scene_hash, a.scene,  interrupted,                     settings};
        write_image(a.output, film.pixels(), opt.width, opt.height, meta, a.exposure);
    }
    double write_s = seconds_since(t_write);

    if (!a.quiet) {
        rusage ru{};
        getrusage(RUSAGE_SELF, &ru);
        std::fprintf(
            stderr,
            "wrote %s (%dx%d, %d spp, %s, %s sampler, max depth %d, seed %llu)\n"
            "scene: %zu primitives (%zu triangles, %zu quads, %zu spheres), %zu lights, %zu "
            "materials\n"
            "time: parse %.3fs, load %.3fs, flatten %.3fs, bvh build %.3fs (%zu 8-wide nodes, depth %d), "
            "render "
            "%.3fs, write %.3fs; first sample %.3fs after start\n"
            "kernel: %s\n"
            "speed: %.3g samples/s, %.3g rays/s on %d threads\n"
            "memory: scene %.1f KiB, peak resident %.1f MiB\n",
            a.output.c_str(), film.width(), film.height(), opt.spp,
            integrator_name(opt.integrator), sampler_name(opt.sampler), opt.max_depth,
            (unsigned long long)opt.seed, scene.primitive_count(), scene.triangle_count,
            scene.quads.size(), scene.spheres.size(), scene.lights.size(), scene.materials.size(),
            parse_s, load_s, build_s - scene.bvh_build_seconds, scene.bvh_build_seconds,
            scene.bvh.wide.size(), scene.bvh.depth(), stats.seconds, write_s, first_sample_s,
            kernel_description(opt.integrator, !scene.lights.empty(), opt.generic).c_str(),
            double(stats.samples) / std::max(stats.seconds, 1e-9),
            double(stats.rays) / std::max(stats.seconds, 1e-9), stats.threads,
            double(scene.memory_bytes()) / 1024.0, double(ru.ru_maxrss) / 1024.0);
        if (part_mode)
            std::fprintf(stderr, "part: pixels (%d, %d)-(%d, %d), samples [%d, %d)\n", rect.x0,
                         rect.y0, rect.x1, rect.y1, film.sample_begin(), film.sample_end());
        if (outcome.estimate >= 0)
            std::fprintf(
                stderr,
                "progressive: %d spp reached; estimated relative error %.4g (half-buffer)\n",
                opt.spp, outcome.estimate);
        if (stats.bad_samples)
            std::fprintf(stderr,
                         "warning: %llu non-finite or negative samples were dropped; the first at "
                         "pixel (%d, %d), "
                         "sample %d: replay with --debug-pixel %d,%d\n",
                         (unsigned long long)stats.bad_samples, stats.bad_x, stats.bad_y,
                         stats.bad_sample, stats.bad_x, stats.bad_y);
        if (checkpointing)
            std::fprintf(stderr, "checkpoint: %s (%d spp; continue with --resume)\n",
                         ckpt_path.c_str(), film.samples());
    }
    if (interrupted) {
        std::fprintf(stderr,
                     "ntraycer: interrupted: %s holds the %d completed samples per pixel%s\n",
                     a.output.c_str(), film.samples(),
                     checkpointing ? "; continue with --resume"
                                   : " (render with --checkpoint to be able to resume)");
        return 128 + g_signal.load();
    }
    return 0;
}

int run_merge(const std::vector<std::string>& inputs, const std::string& output, bool keep,
              bool quiet) {
    preload_image_module("part.exr");  // the parts
    if (write_needs_image_module(output)) preload_image_module(output);
    std::string problem = output_problem(output);
    if (!problem.empty()) {
        std::cerr << "ntraycer: error: " << output << ": " << problem << "\n";
        return problem.rfind("unsupported", 0) == 0 ? 2 : 1;
    }
    std::vector<Part> parts;
    for (const auto& f : inputs) {
        if (same_file(f, output)) throw IoError(output + ": the output would overwrite the part " + f);
        parts.push_back(read_part(f));
    }
    auto t0 = std::chrono::steady_clock::now();
    MergeResult m = merge_parts(parts);
    for (const auto& w : m.warnings) std::cerr << "merge: warning: " << w << "\n";
    if (!quiet)
        for (const auto& c : m.checked) std::cerr << "merge: check: " << c << "\n";
    for (const auto& o : m.outliers)
        std::cerr << "merge: " << (keep ? "warning" : "error") << ": " << o.file
                  << " deviates from the other parts by " << o.z
                  << " standard errors (mean luminance " << o.mean << " vs " << o.others
                  << "): a node with a different build or asset version?\n";
    if (!m.outliers.empty() && !keep) {
        std::cerr << "ntraycer: error: merge refused; check the flagged parts, or pass "
                     "--keep-outliers to merge them anyway\n";
        return 1;
    }
    ImageMetadata meta{m.min_spp, 0, "", m.render_seconds, parts[0].info.scene_hash,
                       parts[0].info.scene_file, false, parts[0].info.settings};
    write_image(output, m.rgb, m.width, m.height, meta);
    if (!quiet)
        std::fprintf(stderr, "merged %zu parts into %s (%dx%d, %d%s spp, %.3fs render time in all, merge %.3fs)\n",
                     parts.size(), output.c_str(), m.width, m.height, m.min_spp,
                     m.min_spp == m.max_spp ? "" : (".." + std::to_string(m.max_spp)).c_str(),
                     m.render_seconds, seconds_since(t0));
    return 0;
}

}  // namespace

int run_plan(const std::string& path) {
    SceneDesc desc = load_scene_file(path);
    RenderScene scene = RenderScene::build(desc);
    SceneFeatures f = analyse_scene(scene, desc.camera.position,
                                    desc.camera.thin_lens ? desc.camera.aperture : 0.f);
    std::cout << explain_plan(f, desc.effects, desc.render.integrator, false);
    return 0;
}

int run_inspect(const std::string& path) {
    SceneDesc desc = is_model_file(path) ? scene_for_model_file(path) : parse_scene_file(path);
    load_external_files(desc);
    for (const auto& r : desc.import_reports) std::cout << r;
    for (const auto& w : desc.warnings) std::cout << w << "\n";
    size_t tris = 0;
    for (const auto& o : desc.objects)
        if (auto* m = std::get_if<MeshShape>(&o.shape)) tris += m->data->indices.size() / 3;
    std::cout << "scene " << path << ": " << desc.objects.size() << " objects (" << tris
              << " mesh triangles), " << desc.materials.size() << " materials, "
              << desc.textures.size() << " textures; camera at (" << desc.camera.position.x << ", "
              << desc.camera.position.y << ", " << desc.camera.position.z << ") looking at ("
              << desc.camera.look_at.x << ", " << desc.camera.look_at.y << ", "
              << desc.camera.look_at.z << "), fov " << desc.camera.fov << "\n";
    return 0;
}

int run_main(int argc, char** argv) {
    CLI::App app{"ntraycer: a physically based Monte Carlo path tracer", "ntraycer"};
    app.set_version_flag("--version", std::string("ntraycer ") + NTRAYCER_VERSION);
    app.require_subcommand(1);
    RenderArgs ra;
    CLI::App* render_cmd = app.add_subcommand("render", "Render a scene file to an image");
    render_cmd->add_option("scene", ra.scene, "Scene (.json) or model file (.gltf, .glb, .obj)")
        ->required();
    render_cmd
        ->add_option("-o,--output", ra.output,
                     "Output image: .png .jpg .tif (8-bit sRGB) or .exr .hdr .pfm (float)")
        ->required();
    render_cmd->add_option("--spp", ra.spp, "Samples per pixel (overrides the scene)")
        ->check(CLI::Range(1, 1 << 24));
    render_cmd->add_option("--width", ra.width, "Image width in pixels")
        ->check(CLI::Range(1, 65536));
    render_cmd->add_option("--height", ra.height, "Image height in pixels")
        ->check(CLI::Range(1, 65536));
    render_cmd->add_option("--threads", ra.threads, "Worker threads (default: all cores)")
        ->check(CLI::Range(1, 4096));
    render_cmd->add_option("--seed", ra.seed, "Random seed");
    render_cmd->add_option("--max-depth", ra.max_depth, "Maximum path segments")
        ->check(CLI::Range(1, 100000));
    render_cmd->add_option("--integrator", ra.integrator, "Light transport strategy")
        ->check(CLI::IsMember({"bsdf", "nee", "mis"}));
    render_cmd->add_option("--exposure", ra.exposure, "Exposure in stops for 8-bit outputs")
        ->check(CLI::Range(-64.0, 64.0));
    render_cmd->add_flag("-q,--quiet", ra.quiet, "No progress or summary on stderr");
    render_cmd->add_flag("--explain", ra.explain,
                         "Print the render plan (effects on/off and kernel) before rendering");
    render_cmd->add_flag("--generic", ra.generic,
                         "Run the generic kernel instead of the scene-specialised one");
    render_cmd
        ->add_option("--caustics", ra.caustics,
                     "Caustic paths (overrides effects.caustics; off is biased)")
        ->check(CLI::IsMember({"on", "off"}));
    render_cmd
        ->add_option("--indirect", ra.indirect,
                     "Indirect light (overrides effects.indirect; off is biased)")
        ->check(CLI::IsMember({"on", "off"}));
    render_cmd
        ->add_option("--max-specular-depth", ra.max_specular_depth,
                     "Maximum specular bounces per path")
        ->check(CLI::Range(0, 100000));
    render_cmd->add_option("--sampler", ra.sampler, "Sample generator (overrides the scene)")
        ->check(CLI::IsMember({"independent", "sobol"}));
    render_cmd->add_option(
        "--time", ra.time_budget,
        "Render whole sample passes until this much render time is spent (e.g. 30s, 2m)");
    render_cmd
        ->add_option(
            "--target-error", ra.target_error,
            "Stop when the estimated relative error (half-buffer RMS) is below this (e.g. 0.01)")
        ->check(CLI::Range(1e-6, 10.0));
    render_cmd->add_option("--debug-pixel", ra.debug_pixel,
                           "Replay one pixel: print each of its samples (x,y), write no image");
    render_cmd->add_option("--checkpoint", ra.checkpoint,
                           "Save the exact render state this often (e.g. 5m), on Ctrl-C and at "
                           "the end, for --resume");
    render_cmd->add_option("--checkpoint-file", ra.checkpoint_file,
                           "Checkpoint path (default: OUTPUT.ntckpt)");
    render_cmd->add_flag("--resume", ra.resume,
                         "Continue from the checkpoint (same scene and settings; --spp may grow)");
    render_cmd->add_option("--samples", ra.samples,
                           "Render only sample indices BEGIN:END of every pixel, or share I/N of the spp (a part "
                           "for merge)");
    render_cmd->add_option("--region", ra.region,
                           "Render only pixels X0,Y0,X1,Y1 (exclusive ends; a part for merge)");
    render_cmd->add_option("--tile", ra.tile,
                           "Render only row band I of N (I/N, 0-based; a part for merge)");
    render_cmd->add_option("--max-memory", ra.max_memory,
                           "Refuse renders estimated to need more (e.g. 8G; default 90% of RAM)");
    std::vector<std::string> merge_inputs;
    std::string merge_output;
    bool merge_keep = false, merge_quiet = false;
    CLI::App* merge_cmd =
        app.add_subcommand("merge", "Combine part files (render --samples/--region/--tile)");
    merge_cmd->add_option("parts", merge_inputs, "Part files (.exr)")->required();
    merge_cmd->add_option("-o,--output", merge_output, "Merged image (any output format)")
        ->required();
    merge_cmd->add_flag("--keep-outliers", merge_keep,
                        "Merge even if a part fails the statistical consistency check");
    merge_cmd->add_flag("-q,--quiet", merge_quiet, "Print only warnings and errors");
    std::string study_scene;
    StudyOptions study;
    std::string study_integrators = "bsdf,nee,mis", study_samplers = "independent,sobol",
                study_depths = "1,2,3,4,6,8,16";
    CLI::App* study_cmd =
        app.add_subcommand("study", "Measure error against render time per configuration");
    study_cmd->add_option("scene", study_scene, "Scene (.json) or model file")->required();
    study_cmd->add_option("--out", study.out_dir, "Output folder")->required();
    study_cmd->add_option("--width", study.width, "Image width")->check(CLI::Range(1, 4096));
    study_cmd->add_option("--height", study.height, "Image height")->check(CLI::Range(1, 4096));
    study_cmd->add_option("--spp-max", study.spp_max, "Last rung of the 1, 2, 4, ... spp ladder")
        ->check(CLI::Range(1, 1 << 20));
    study_cmd->add_option("--integrators", study_integrators, "Comma-separated: bsdf,nee,mis");
    study_cmd->add_option("--samplers", study_samplers, "Comma-separated: independent,sobol");
    std::string study_effects = "default";
    study_cmd->add_option("--effects", study_effects,
                          "Comma-separated effect-switch axis: default, no-caustics, direct-only");
    study_cmd->add_option("--depths", study_depths,
                          "Comma-separated max_depth values for the depth axis (empty: none)");
    study_cmd->add_option("--reference", study.reference,
                          "Reference EXR of the same size (default: render one and cache it)");
    study_cmd->add_option("--reference-spp", study.reference_spp, "Samples of a rendered reference")
        ->check(CLI::Range(1, 1 << 24));
    study_cmd->add_option("--threads", study.threads, "Worker threads")->check(CLI::Range(1, 4096));
    study_cmd->add_flag("-q,--quiet", study.quiet, "No progress");
    std::string plan_path;
    CLI::App* plan_cmd =
        app.add_subcommand("plan", "Print the render plan of a scene without rendering");
    plan_cmd->add_option("file", plan_path, "Scene (.json) or model (.gltf, .glb, .obj)")
        ->required();
    std::string inspect_path;
    CLI::App* inspect_cmd =
        app.add_subcommand("inspect", "Print the import report of a scene or model file");
    inspect_cmd->add_option("file", inspect_path, "Scene (.json) or model (.gltf, .glb, .obj)")
        ->required();

    install_signal_handlers();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        if (*render_cmd) return run_render(ra);
        if (*merge_cmd) return run_merge(merge_inputs, merge_output, merge_keep, merge_quiet);
        if (*inspect_cmd) return run_inspect(inspect_path);
        if (*plan_cmd) return run_plan(plan_path);
        if (*study_cmd) {
            auto split = [](const std::string& list) {
                std::vector<std::string> out;
                std::stringstream ss(list);
                for (std::string item; std::getline(ss, item, ',');)
                    if (!item.empty()) out.push_back(item);
                return out;
            };
            study.integrators.clear();
            for (const auto& i : split(study_integrators)) {
                if (i != "bsdf" && i != "nee" && i != "mis") {
                    std::cerr << "ntraycer: error: --integrators: unknown \"" << i
                              << "\" (bsdf, nee, mis)\n";
                    return 2;
                }
                study.integrators.push_back(i == "bsdf"  ? Integrator::Bsdf
                                            : i == "nee" ? Integrator::Nee
                                                         : Integrator::Mis);
            }
            study.samplers.clear();
            for (const auto& smp : split(study_samplers)) {
                if (smp != "independent" && smp != "sobol") {
                    std::cerr << "ntraycer: error: --samplers: unknown \"" << smp
                              << "\" (independent, sobol)\n";
                    return 2;
                }
                study.samplers.push_back(smp == "sobol" ? SamplerKind::Sobol
                                                        : SamplerKind::Independent);
            }
            study.effects = split(study_effects);
            for (const auto& fx : study.effects)
                if (fx != "default" && fx != "no-caustics" && fx != "direct-only") {
                    std::cerr << "ntraycer: error: --effects: unknown \"" << fx
                              << "\" (default, no-caustics, direct-only)\n";
                    return 2;
                }
            if (study.effects.empty()) study.effects = {"default"};
            study.depths.clear();
            for (const auto& d : split(study_depths)) {
                int v = std::atoi(d.c_str());
                if (v < 1) {
                    std::cerr << "ntraycer: error: --depths: \"" << d << "\" is not a depth >= 1\n";
                    return 2;
                }
                study.depths.push_back(v);
            }
            if (study.integrators.empty() || study.samplers.empty()) {
                std::cerr
                    << "ntraycer: error: the study needs at least one integrator and one sampler\n";
                return 2;
            }
            SceneDesc desc = load_scene_file(study_scene);
            preload_image_module("reference.exr");  // the cached reference
            preload_image_module("equal_time.png");  // the equal-time images
            run_study(desc, study);
            if (!study.quiet)
                std::cerr << "study: wrote " << study.out_dir
                          << "/README.md, study.csv, study.json\n";
            return 0;
        }
    } catch (const UsageError& e) {
        std::cerr << "ntraycer: error: " << e.what() << "\n";
        return 2;
    } catch (const SceneError& e) {
        std::cerr << printable(e.what()) << "\n";
        return 1;
    } catch (const IoError& e) {
        std::cerr << "ntraycer: error: " << printable(e.what()) << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "ntraycer: internal error: " << printable(e.what()) << "\n";
        return 3;
    }
    return 2;
}

int main(int argc, char** argv) {
    g_main_start = std::chrono::steady_clock::now();
    const int rc = run_main(argc, argv);
    finish_image_module_loads();
    return rc;
}
