// `ntraycer merge`: part files (render --samples / --region / --tile) into one image.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "cli_util.h"
#include "commands.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/job/aov.h"
#include "ntraycer/job/merge.h"

namespace ntraycer::app {

namespace {

struct MergeArgs {
    std::vector<std::string> inputs;
    std::string output;
    bool keep = false, quiet = false;
};

int run_merge(const MergeArgs& a) {
    preload_image_module("part.exr");  // the parts
    if (write_needs_image_module(a.output)) preload_image_module(a.output);
    check_output_path(a.output);
    std::vector<Part> parts;
    for (const auto& f : a.inputs) {
        if (same_file(f, a.output))
            throw IoError(a.output + ": the output would overwrite the part " + f);
        parts.push_back(read_part(f));
    }
    auto t0 = std::chrono::steady_clock::now();
    MergeResult m = merge_parts(parts);
    for (const auto& w : m.warnings) std::cerr << "merge: warning: " << w << "\n";
    if (!a.quiet)
        for (const auto& c : m.checked) std::cerr << "merge: check: " << c << "\n";
    for (const auto& o : m.outliers)
        std::cerr << "merge: " << (a.keep ? "warning" : "error") << ": " << o.file
                  << " deviates from the other parts by " << o.z
                  << " standard errors (mean luminance " << o.mean << " vs " << o.others
                  << "): a node with a different build or asset version?\n";
    if (!m.outliers.empty() && !a.keep) {
        std::cerr << "ntraycer: error: merge refused; check the flagged parts, or pass "
                     "--keep-outliers to merge them anyway\n";
        return 1;
    }
    ImageMetadata meta{m.min_spp,
                       0,
                       "",
                       m.render_seconds,
                       parts[0].info.scene_hash,
                       parts[0].info.scene_file,
                       false,
                       parts[0].info.settings};
    ExtraChannels layers;
    if (!m.aovs.empty()) {
        const size_t npx = size_t(m.width) * m.height;
        AovPlanes planes;
        planes.variance = m.variance;
        if (!m.first_hit.empty()) {
            planes.albedo.resize(npx * 3);
            planes.normal.resize(npx * 3);
            planes.depth.resize(npx);
            for (size_t i = 0; i < npx; ++i) {
                std::copy_n(&m.first_hit[i * 7], 3, &planes.albedo[i * 3]);
                std::copy_n(&m.first_hit[i * 7 + 3], 3, &planes.normal[i * 3]);
                planes.depth[i] = m.first_hit[i * 7 + 6];
            }
        }
        layers = aov_channels(parse_aovs(m.aovs), planes, npx);
    }
    write_image(a.output, m.rgb, m.width, m.height, meta, 0.f, layers);
    if (!a.quiet)
        std::fprintf(
            stderr,
            "merged %zu parts into %s (%dx%d, %d%s spp, %.3fs render time in all, merge %.3fs)\n",
            parts.size(), a.output.c_str(), m.width, m.height, m.min_spp,
            m.min_spp == m.max_spp ? "" : (".." + std::to_string(m.max_spp)).c_str(),
            m.render_seconds, seconds_since(t0));
    return 0;
}

}  // namespace

Subcommand add_merge_command(CLI::App& app) {
    auto a = std::make_shared<MergeArgs>();
    CLI::App* c =
        app.add_subcommand("merge", "Combine part files (render --samples/--region/--tile)");
    c->add_option("parts", a->inputs, "Part files (.exr)")->required();
    c->add_option("-o,--output", a->output, "Merged image (any output format)")->required();
    c->add_flag("--keep-outliers", a->keep,
                "Merge even if a part fails the statistical consistency check");
    c->add_flag("-q,--quiet", a->quiet, "Print only warnings and errors");
    return {c, [a] { return run_merge(*a); }};
}

}  // namespace ntraycer::app
