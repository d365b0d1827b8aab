#include "study.h"

#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/job/render_job.h"
#include "ntraycer/render/metrics.h"
#include "ntraycer/version.h"
#include "svg_plot.h"

namespace ntraycer {

namespace fs = std::filesystem;

namespace {

struct Fit {
    double slope = 0, intercept = 0;  // log10(relMSE) = intercept + slope * log10(time)
    bool ok = false;
};

Fit fit_loglog(const std::vector<StudyRow>& rows) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& r : rows) {
        if (r.spp < 4 || !(r.rel_mse > 0) || !(r.seconds > 0)) continue;
        double x = std::log10(r.seconds), y = std::log10(r.rel_mse);
        n += 1;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    Fit f;
    double den = n * sxx - sx * sx;
    if (n < 2 || den == 0) return f;
    f.slope = (n * sxy - sx * sy) / den;
    f.intercept = (sy - f.slope * sx) / n;
    f.ok = true;
    return f;
}

/// Time to reach a relative error (sqrt relMSE): measured if a rung reached it, else extrapolated.
std::string time_to(const std::vector<StudyRow>& rows, const Fit& fit, double rel_err) {
    for (const auto& r : rows)
        if (std::sqrt(r.rel_mse) <= rel_err) {
            char b[64];
            std::snprintf(b, sizeof b, "%.3g s (measured)", r.seconds);
            return b;
        }
    // A slope this flat means the error is not falling (bias or the reference's noise dominates).
    if (!fit.ok || fit.slope > -0.2) return "n/a (error not falling)";
    double t = std::pow(10.0, (std::log10(rel_err * rel_err) - fit.intercept) / fit.slope);
    char b[64];
    std::snprintf(b, sizeof b, "%.3g s (extrapolated)", t);
    return b;
}

std::string config_name(Integrator i, SamplerKind s) {
    return std::string(name_of(i)) + "/" + name_of(s);
}

}  // namespace

std::vector<StudyRow> run_study(const SceneDesc& desc, const StudyOptions& so) {
    std::error_code ec;
    fs::create_directories(so.out_dir, ec);
    if (ec) throw IoError(so.out_dir + ": cannot create the study folder: " + ec.message());
    RenderScene scene = RenderScene::build(desc);
    Camera cam(desc.camera, so.width, so.height);
    auto base = [&](int spp, Integrator integ, SamplerKind smp, int depth) {
        RenderOverrides over;
        over.width = so.width;
        over.height = so.height;
        over.spp = spp;
        over.max_depth = depth;
        over.integrator = integ;
        over.sampler = smp;
        over.threads = so.threads;
        return resolve_render_options(desc, over);
    };
    auto say = [&](const std::string& s) {
        if (!so.quiet) std::fprintf(stderr, "study: %s\n", s.c_str());
    };

    // Reference: the user's image, or a high-spp render cached by scene hash and settings.
    std::vector<float> ref;
    std::string ref_note;
    if (!so.reference.empty()) {
        int w, h;
        ref = read_image(so.reference, w, h);
        if (w != so.width || h != so.height)
            throw IoError(so.reference + ": the reference is " + std::to_string(w) + "x" +
                          std::to_string(h) + ", the study renders " + std::to_string(so.width) +
                          "x" + std::to_string(so.height));
        ref_note = "user reference " + so.reference;
    } else {
        char key[128];
        std::snprintf(key, sizeof key, "reference-%016llx-%dx%d-%dspp-d%d-s%llu.exr",
                      (unsigned long long)desc.content_hash, so.width, so.height, so.reference_spp,
                      desc.render.max_depth, (unsigned long long)(desc.render.seed + 1000003));
        fs::path cached = fs::path(so.out_dir) / key;
        if (fs::exists(cached)) {
            int w, h;
            ref = read_image(cached.string(), w, h);
            ref_note = "cached reference " + cached.filename().string();
        } else {
            say("rendering the reference (" + std::to_string(so.reference_spp) +
                " spp, mis, sobol; not in the bar)");
            RenderOptions o =
                base(so.reference_spp, Integrator::Mis, SamplerKind::Sobol, desc.render.max_depth);
            o.seed = desc.render.seed + 1000003;  // independent of the study's samples
            RenderStats st;
            ref = render(scene, cam, o, st).pixels();
            write_image(cached.string(), ref, so.width, so.height,
                        ImageMetadata{so.reference_spp, o.seed, "mis", st.seconds, "", desc.file,
                                      false, ""});
            ref_note = "rendered reference " + cached.filename().string();
        }
    }

    std::vector<StudyRow> rows;
    std::map<std::string, std::vector<StudyRow>> by_config;
    std::map<std::string, std::vector<std::pair<double, std::vector<float>>>>
        images;  // per rung, for equal time
    // Progress over the whole study, in samples (ladders plus the depth axis).
    const double pixels = double(so.width) * so.height;
    const double total = pixels * (double(so.spp_max) * so.integrators.size() * so.samplers.size() *
                                       so.effects.size() * so.adaptive.size() +
                                   double(std::max(1, so.spp_max / 4)) * so.depths.size());
    double done_samples = 0;
    // On a terminal a bar redrawn in place; in a log a line per tenth of the study.
    const bool tty = isatty(STDERR_FILENO) != 0;
    int logged_tenths = 0;
    auto progress = [&](double add) {
        done_samples += add;
        if (so.quiet) return;
        if (!tty) {
            const int tenths = int(10 * done_samples / total);
            if (tenths > logged_tenths)
                std::fprintf(stderr, "study: %d%% of the samples rendered\n", 10 * tenths);
            logged_tenths = std::max(logged_tenths, tenths);
            return;
        }
        int fill = int(40 * done_samples / total);
        std::fprintf(stderr, "\rstudy: [%s%s] %5.1f%%", std::string(size_t(fill), '#').c_str(),
                     std::string(size_t(40 - fill), '.').c_str(), 100 * done_samples / total);
        if (done_samples >= total) std::fputc('\n', stderr);
        std::fflush(stderr);
    };
    for (Integrator integ : so.integrators)
        for (SamplerKind smp : so.samplers)
            for (const StudyEffects fx : so.effects)
                for (const double adaptive : so.adaptive) {
                    char adaptive_name[48] = "";
                    if (adaptive > 0)
                        std::snprintf(adaptive_name, sizeof adaptive_name, "/adaptive=%g",
                                      adaptive);
                    std::string name =
                        config_name(integ, smp) +
                        (fx == StudyEffects::Default ? "" : std::string("/") + name_of(fx)) +
                        adaptive_name;
                    RenderOptions o = base(so.spp_max, integ, smp, desc.render.max_depth);
                    o.adaptive_threshold = adaptive;
                    o.adaptive_min_spp = so.adaptive_min_spp;
                    switch (fx) {
                        case StudyEffects::Default:
                            break;
                        case StudyEffects::NoCaustics:
                            o.effects.caustics = false;
                            break;
                        case StudyEffects::DirectOnly:
                            o.effects.indirect = false;
                            break;
                    }
                    Film film(so.width, so.height);
                    RenderStats st;
                    for (int done = 0, next = 1; done < so.spp_max;
                         done = next, next = std::min(so.spp_max, 2 * next)) {
                        render_pass(scene, cam, o, film, next, st);
                        mark_converged(film, o.adaptive_threshold, o.adaptive_min_spp);
                        progress(pixels * (next - done));
                        std::vector<float> img = film.pixels();
                        StudyRow r{"spp",
                                   name,
                                   next,
                                   o.max_depth,
                                   st.seconds,
                                   rmse(img, ref),
                                   rel_mse(img, ref),
                                   mae(img, ref),
                                   mean_bias(img, ref),
                                   next >= 2 ? half_buffer_rel_mse(film) : -1};
                        rows.push_back(r);
                        by_config[name].push_back(r);
                        images[name].push_back({st.seconds, std::move(img)});
                    }
                }
    // Depth axis: truncation bias against time.
    int depth_spp = std::max(1, so.spp_max / 4);
    for (int depth : so.depths) {
        RenderOptions o = base(depth_spp, Integrator::Mis, SamplerKind::Sobol, depth);
        RenderStats st;
        std::vector<float> img = render(scene, cam, o, st).pixels();
        progress(pixels * depth_spp);
        rows.push_back({"depth", "mis/sobol/depth=" + std::to_string(depth), depth_spp, depth,
                        st.seconds, rmse(img, ref), rel_mse(img, ref), mae(img, ref),
                        mean_bias(img, ref), -1});
    }

    // study.csv
    {
        std::ostringstream csv;
        csv << "axis,config,spp,max_depth,seconds,rmse,rel_mse,mae,bias,est_rel_mse\n";
        for (const auto& r : rows)
            csv << r.axis << "," << r.config << "," << r.spp << "," << r.max_depth << ","
                << r.seconds << "," << r.rmse << "," << r.rel_mse << "," << r.mae << "," << r.bias
                << "," << r.est_rel_mse << "\n";
        const std::string text = csv.str();
        write_file_atomically((fs::path(so.out_dir) / "study.csv").string(), text.data(),
                              text.size());
    }
    // Equal time: the budget every configuration reached; each one's last rung within it.
    double t_equal = 1e300;
    for (auto& [name, v] : by_config) t_equal = std::min(t_equal, v.back().seconds);
    std::ostringstream md, js;
    int threads = so.threads > 0 ? so.threads : tbb::info::default_concurrency();
    md << "# Convergence study of " << desc.file << "\n\n"
       << so.width << "x" << so.height << " pixels, spp ladder 1.." << so.spp_max << ", max depth "
       << desc.render.max_depth << ", " << threads << " threads; error against the " << ref_note
       << ". Relative error = sqrt(relMSE), relMSE "
       << "with epsilon " << kRelMseEpsilon << ". Time is render time only.\n\n"
       << "| config | spp | time s | relMSE | half-buffer est. | efficiency 1/(relMSE t) | slope d "
          "log relMSE / d log t | "
          "time to 10 % | to 1 % | to 0.1 % | relMSE at equal time "
       << t_equal << " s |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::string cpu = "unknown";
    {
        std::ifstream info("/proc/cpuinfo");
        for (std::string line; std::getline(info, line);)
            if (line.rfind("model name", 0) == 0) {
                cpu = line.substr(line.find(':') + 2);
                break;
            }
        for (auto& c : cpu)
            if (c == '"' || c == '\\') c = ' ';
    }
    js << "{\n  \"machine\": {\"cpu\": \"" << cpu
       << "\", \"hardware_threads\": " << tbb::info::default_concurrency()
       << "},\n  \"scene\": " << nlohmann::json(desc.file).dump() << ",\n  \"scene_hash\": \""
       << std::hex << desc.content_hash << std::dec << "\",\n  \"version\": \"" << NTRAYCER_VERSION
       << "\",\n  \"threads\": " << threads << ",\n  \"width\": " << so.width
       << ",\n  \"height\": " << so.height << ",\n  \"spp_max\": " << so.spp_max
       << ",\n  \"reference\": " << nlohmann::json(ref_note).dump()
       << ",\n  \"equal_time_seconds\": " << t_equal << ",\n  \"configs\": [";
    bool first = true;
    // Per configuration, in by_config's order: its equal-time image file and relMSE.
    std::vector<std::string> eq_files;
    std::vector<std::pair<std::string, double>> bars;
    for (auto& [name, v] : by_config) {
        Fit fit = fit_loglog(v);
        const StudyRow& last = v.back();
        // relMSE at the equal-time budget: the last rung within it.
        const StudyRow* eq = &v.front();
        size_t eq_i = 0;
        for (size_t i = 0; i < v.size(); ++i)
            if (v[i].seconds <= t_equal * 1.0001) {
                eq = &v[i];
                eq_i = i;
            }
        double eff = 1.0 / (last.rel_mse * last.seconds);
        char line[512];
        std::snprintf(
            line, sizeof line,
            "| %s | %d | %.3g | %.3g | %.3g | %.3g | %.3f | %s | %s | %s | %.3g (%d spp) |\n",
            name.c_str(), last.spp, last.seconds, last.rel_mse, last.est_rel_mse, eff, fit.slope,
            time_to(v, fit, 0.1).c_str(), time_to(v, fit, 0.01).c_str(),
            time_to(v, fit, 0.001).c_str(), eq->rel_mse, eq->spp);
        md << line;
        js << (first ? "" : ",") << "\n    {\"config\": \"" << name
           << "\", \"slope\": " << fit.slope << ", \"efficiency\": " << eff
           << ", \"equal_time_rel_mse\": " << eq->rel_mse << ", \"equal_time_spp\": " << eq->spp
           << "}";
        first = false;
        std::string file = "equal_time_" + name + ".png";
        std::replace(file.begin(), file.end(), '/', '_');
        write_image(
            (fs::path(so.out_dir) / file).string(), images[name][eq_i].second, so.width, so.height,
            ImageMetadata{eq->spp, desc.render.seed, name, eq->seconds, "", desc.file, false, ""});
        eq_files.push_back(file);
        bars.push_back({name, eq->rel_mse});
    }
    write_image((fs::path(so.out_dir) / "equal_time_reference.png").string(), ref, so.width,
                so.height, ImageMetadata{});
    md << "\n| max_depth | spp | time s | relMSE | bias of the mean |\n|---|---|---|---|---|\n";
    for (const auto& r : rows)
        if (r.axis == "depth") {
            char line[256];
            std::snprintf(line, sizeof line, "| %d | %d | %.3g | %.3g | %.3g |\n", r.max_depth,
                          r.spp, r.seconds, r.rel_mse, r.bias);
            md << line;
        }
    md << "\nThe half-buffer estimate needs no reference: it is E[(A-B)^2]/4 over the even and odd "
          "samples, two independent estimates with either sampler (the sobol sampler scrambles "
          "the even and the odd samples independently).\n\n"
          "![error vs time](error_vs_time.svg)\n\n![equal time](equal_time.svg)\n\n"
          "Images at the equal-time budget:\n\n|";
    for (auto& [name, v] : by_config) md << " " << name << " |";
    md << " reference |\n|";
    for (size_t i = 0; i <= by_config.size(); ++i) md << "---|";
    md << "\n|";
    for (size_t i = 0; i < bars.size(); ++i)
        md << " ![" << bars[i].first << "](" << eq_files[i] << ") |";
    md << " ![reference](equal_time_reference.png) |\n";
    js << "\n  ]\n}\n";

    // Plots: relMSE against time per configuration (dashed: the half-buffer estimate), and
    // relMSE at the equal-time budget.
    std::vector<SvgSeries> curves;
    int colour = 0;
    for (auto& [name, v] : by_config) {
        SvgSeries measured{name, {}, colour, false}, estimated{name, {}, colour, true};
        for (const auto& r : v) {
            measured.points.push_back({r.seconds, r.rel_mse});
            if (r.est_rel_mse > 0) estimated.points.push_back({r.seconds, r.est_rel_mse});
        }
        curves.push_back(std::move(measured));
        curves.push_back(std::move(estimated));
        ++colour;
    }
    char eq_title[160];
    std::snprintf(eq_title, sizeof eq_title, "relative MSE at equal time (%.3g s of render time)",
                  t_equal);
    const fs::path dir(so.out_dir);
    auto put = [&](const char* name, const std::string& text) {
        write_file_atomically((dir / name).string(), text.data(), text.size());
    };
    put("error_vs_time.svg", svg_loglog(fs::path(desc.file).filename().string() +
                                            ": error against time (dashed: half-buffer estimate)",
                                        "render time [s]", "relative MSE", curves));
    put("equal_time.svg", svg_log_bars(eq_title, "relative MSE (lower is better)", bars));
    put("README.md", md.str());
    put("study.json", js.str());
    return rows;
}

}  // namespace ntraycer
