#pragma once
#include <doctest/doctest.h>

// Shared helpers for the unit tests: statistics and small scene builders.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>

#include "ntraycer/core/error.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/scene/render_scene.h"

namespace nt_test {

/// Path of a file in the source tree.
inline std::string src_path(const std::string& rel) {
    return std::string(NT_SOURCE_DIR) + "/" + rel;
}

/// A file of ../shared/assets (the real-world models beside the repository), or "" where the
/// folder is absent (a fresh clone): the caller then skips with a message.
inline std::string shared_asset(const std::string& rel) {
    const std::string p = std::string(NT_SOURCE_DIR) + "/../shared/assets/" + rel;
    std::FILE* f = std::fopen(p.c_str(), "rb");
    if (!f) return "";
    std::fclose(f);
    return p;
}

/// Regularised upper incomplete gamma Q(a, x) (Numerical Recipes: series / continued fraction).
inline double gamma_q(double a, double x) {
    if (x <= 0) return 1.0;
    double gln = std::lgamma(a);
    if (x < a + 1) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 1000; ++n) {
            ap += 1;
            del *= x / ap;
            sum += del;
            if (std::abs(del) < std::abs(sum) * 1e-15) break;
        }
        return 1.0 - sum * std::exp(-x + a * std::log(x) - gln);
    }
    double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
    for (int i = 1; i < 1000; ++i) {
        double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::abs(d) < 1e-300) d = 1e-300;
        c = b + an / c;
        if (std::abs(c) < 1e-300) c = 1e-300;
        d = 1 / d;
        double del = d * c;
        h *= del;
        if (std::abs(del - 1) < 1e-15) break;
    }
    return std::exp(-x + a * std::log(x) - gln) * h;
}

/// p-value of a chi-square statistic with `dof` degrees of freedom.
inline double chi2_pvalue(double chi2, int dof) { return gamma_q(0.5 * dof, 0.5 * chi2); }

/// Render options without designated initialisers (so new fields keep their defaults).
inline ntraycer::RenderOptions options(int w, int h, int spp, int depth, uint64_t seed,
                                       ntraycer::Integrator integ, int threads) {
    ntraycer::RenderOptions o;
    o.width = w;
    o.height = h;
    o.spp = spp;
    o.max_depth = depth;
    o.seed = seed;
    o.integrator = integ;
    o.threads = threads;
    return o;
}

/// Every file in dir (but .expect files) must make `load` throw a SceneError whose message holds
/// each non-empty line of the file's NAME.expect. Returns the number of files checked.
template <typename Load>
int check_expected_failures(const std::string& dir, Load&& load) {
    int files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() == ".expect") continue;
        ++files;
        std::filesystem::path expect = e.path();
        expect.replace_extension(".expect");
        REQUIRE_MESSAGE(std::filesystem::exists(expect), "missing " << expect);
        std::string msg;
        try {
            load(e.path().string());
        } catch (const ntraycer::SceneError& err) {
            msg = err.what();
        }
        INFO("file: " << e.path().filename().string() << "\nmessage:\n" << msg);
        REQUIRE_FALSE(msg.empty());
        CHECK(msg.find(e.path().filename().string()) != std::string::npos);
        std::ifstream in(expect);
        for (std::string line; std::getline(in, line);)
            if (!line.empty())
                CHECK_MESSAGE(msg.find(line) != std::string::npos, "expected substring: " << line);
    }
    return files;
}

/// The contract Cornell box with its glass and steel made Lambertian: no caustic fireflies, so
/// error estimates and convergence rates behave as the textbooks say.
inline ntraycer::SceneDesc diffuse_cornell() {
    std::ifstream in(src_path("scenes/cornell.json"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::pair<std::string, std::string> swaps[] = {
        {R"("type": "dielectric", "ior": 1.5)",
         R"("type": "lambertian", "albedo": [0.5, 0.5, 0.5])"},
        {R"("type": "metal", "albedo": [0.8, 0.85, 0.88], "fuzz": 0.05)",
         R"("type": "lambertian", "albedo": [0.3, 0.3, 0.6])"}};
    for (const auto& [a, b] : swaps) {
        size_t at = text.find(a);
        REQUIRE(at != std::string::npos);
        text.replace(at, a.size(), b);
    }
    return ntraycer::parse_scene(text, "diffuse cornell");
}

/// Scene description from JSON text.
inline ntraycer::SceneDesc scene_from(const std::string& json) {
    return ntraycer::parse_scene(json, "<test>");
}

/// The furnace: the camera inside a closed, two-sided emitting sphere (emission 1, diffuse albedo
/// 0.5), whose every pixel sees E / (1 - a) = 2 in expectation.
inline ntraycer::SceneDesc furnace_scene() {
    return scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90 },
      "objects": [ { "type": "sphere", "center": [0.1, -0.2, 0.05], "radius": 1,
        "material": { "type": "emissive", "emission": [1, 1, 1], "albedo": [0.5, 0.5, 0.5], "two_sided": true } } ] })");
}

}  // namespace nt_test
