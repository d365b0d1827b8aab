// ntraycer command line: parse arguments -> call the library -> print errors -> exit code.
// Exit codes: 0 success, 1 bad scene / unreadable input / unwritable output, 2 usage error.
#include <sys/resource.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/render/metrics.h"
#include "ntraycer/render/progress.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/render/study.h"
#include "ntraycer/scene/features.h"
#include "ntraycer/version.h"

using namespace ntraycer;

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

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string hex64(uint64_t h) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", (unsigned long long)h);
    return b;
}

int run_render(const RenderArgs& a) {
    using clock = std::chrono::steady_clock;
    std::string problem = output_problem(a.output);
    if (!problem.empty()) {
        std::cerr << "ntraycer: error: " << a.output << ": " << problem << "\n";
        return problem.rfind("unsupported", 0) == 0 ? 2 : 1;
    }
    auto t_parse = clock::now();
    SceneDesc desc =
        is_model_file(a.scene) ? scene_for_model_file(a.scene) : parse_scene_file(a.scene);
    double parse_s = seconds_since(t_parse);
    auto t_load = clock::now();
    load_external_files(desc);
    double load_s = seconds_since(t_load);
    for (const auto& w : desc.warnings) std::cerr << w << "\n";
    if (!a.quiet)
        for (const auto& s : desc.import_summaries) std::cerr << "import: " << s << "\n";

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
    if (desc.camera_aspect > 0.f &&
        std::abs(desc.camera_aspect - float(opt.width) / float(opt.height)) > 1e-3f)
        std::cerr << "warning: the file camera's aspect ratio " << desc.camera_aspect
                  << " differs from the image's " << float(opt.width) / float(opt.height)
                  << "; keeping its vertical field of view\n";

    auto t_build = clock::now();
    RenderScene scene;
    tbb::task_arena(threads).execute([&] { scene = RenderScene::build(desc); });
    double build_s = seconds_since(t_build);
    Camera camera(desc.camera, opt.width, opt.height);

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
            y >= opt.height) {
            std::cerr << "ntraycer: error: --debug-pixel expects x,y inside the " << opt.width
                      << "x" << opt.height << " image\n";
            return 2;
        }
        debug_pixel(scene, camera, opt, x, y, stdout);
        return 0;
    }
    RenderProgress progress;
    RenderStats stats;
    Film film(opt.width, opt.height);
    double budget = -1;
    if (a.time_budget) {
        budget = parse_duration(*a.time_budget);
        if (budget <= 0) {
            std::cerr
                << "ntraycer: error: --time expects a duration such as 30s, 2m or 0.5h, found \""
                << *a.time_budget << "\"\n";
            return 2;
        }
    }
    double estimate = -1;
    if (budget > 0 || a.target_error) {
        // Progressive: passes of 1, 1, 2, 4, ... samples (doubling the total), up to the spp cap
        // (--spp, else 65536). --time runs a pass only if it is predicted to fit in the budget;
        // --target-error stops once the half-buffer estimate of the relative error is below it.
        int cap = a.spp.value_or(65536);
        int done = 0;
        ProgressDisplay display(progress, a.quiet);
        while (done < cap) {
            int next = std::min(cap, done == 0 ? 2 : 2 * done);
            if (budget > 0 && done > 0) {
                // Fit the last pass to what remains of the budget.
                double per_sample = stats.seconds / done;
                int fit = int(std::floor((budget - stats.seconds) / per_sample));
                if (fit < 1) break;
                next = std::min(next, done + fit);
            }
            render_pass(scene, camera, opt, film, done, next, stats, &progress);
            done = next;
            estimate = std::sqrt(half_buffer_rel_mse(film));
            if (a.target_error && estimate <= *a.target_error) break;
        }
        opt.spp = done;
    } else {
        ProgressDisplay display(progress, a.quiet);
        render_pass(scene, camera, opt, film, 0, opt.spp, stats, &progress);
    }

    auto t_write = clock::now();
    ImageMetadata meta{
        opt.spp, opt.seed, integrator_name(opt.integrator), stats.seconds, hex64(desc.content_hash),
        a.scene};
    write_image(a.output, film.pixels(), opt.width, opt.height, meta, a.exposure);
    double write_s = seconds_since(t_write);

    if (!a.quiet) {
        rusage ru{};
        getrusage(RUSAGE_SELF, &ru);
        std::fprintf(
            stderr,
            "wrote %s (%dx%d, %d spp, %s, %s sampler, max depth %d, seed %llu)\n"
            "scene: %zu primitives (%zu triangles, %zu quads, %zu spheres), %zu lights, %zu "
            "materials\n"
            "time: parse %.3fs, load %.3fs, flatten %.3fs, bvh build %.3fs (%zu nodes, depth %d), "
            "render "
            "%.3fs, write %.3fs\n"
            "kernel: %s\n"
            "speed: %.3g samples/s, %.3g rays/s on %d threads\n"
            "memory: scene %.1f KiB, peak resident %.1f MiB\n",
            a.output.c_str(), opt.width, opt.height, opt.spp, integrator_name(opt.integrator),
            sampler_name(opt.sampler), opt.max_depth, (unsigned long long)opt.seed,
            scene.primitive_count(), scene.triangles.size(), scene.quads.size(),
            scene.spheres.size(), scene.lights.size(), scene.materials.size(), parse_s, load_s,
            build_s - scene.bvh_build_seconds, scene.bvh_build_seconds, scene.bvh.nodes.size(),
            scene.bvh.depth(), stats.seconds, write_s,
            kernel_description(opt.integrator, !scene.lights.empty(), opt.generic).c_str(),
            double(stats.samples) / stats.seconds, double(stats.rays) / stats.seconds,
            stats.threads, double(scene.memory_bytes()) / 1024.0, double(ru.ru_maxrss) / 1024.0);
        if (estimate >= 0)
            std::fprintf(
                stderr,
                "progressive: %d spp reached; estimated relative error %.4g (half-buffer)\n",
                opt.spp, estimate);
        if (stats.bad_samples)
            std::fprintf(stderr,
                         "warning: %llu non-finite or negative samples were dropped; the first at "
                         "pixel (%d, %d), "
                         "sample %d: replay with --debug-pixel %d,%d\n",
                         (unsigned long long)stats.bad_samples, stats.bad_x, stats.bad_y,
                         stats.bad_sample, stats.bad_x, stats.bad_y);
    }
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

int main(int argc, char** argv) {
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

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        if (*render_cmd) return run_render(ra);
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
            run_study(desc, study);
            if (!study.quiet)
                std::cerr << "study: wrote " << study.out_dir
                          << "/README.md, study.csv, study.json\n";
            return 0;
        }
    } catch (const SceneError& e) {
        std::cerr << e.what() << "\n";
        return 1;
    } catch (const IoError& e) {
        std::cerr << "ntraycer: error: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "ntraycer: internal error: " << e.what() << "\n";
        return 3;
    }
    return 2;
}
