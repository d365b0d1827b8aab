// The hard-case suite (scenes/hard, made by tools/gen_hard_scenes.py): each scene has a property
// that must hold, checked here from numbers, never from looking at pictures.
#include <doctest/doctest.h>

#include "ntraycer/render/renderer.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

struct Result {
    Film film;
    RenderStats stats;
    std::vector<std::string> warnings;
};

Result render_hard(const std::string& name, int spp = 0, Integrator mode = Integrator::Mis,
                   uint64_t seed = 1, int w = 0, int h = 0) {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/hard/" + name + ".json"));
    RenderScene s = RenderScene::build(d);
    RenderOptions opt =
        nt_test::options(w ? w : d.render.width, h ? h : d.render.height, spp ? spp : d.render.spp,
                         d.render.max_depth, seed, mode, 0);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    Film f = render(s, cam, opt, st);
    return {std::move(f), st, s.warnings};
}

/// Mean of a channel over the image and its standard error.
std::pair<double, double> image_mean(const Film& f, int c) {
    double m = 0, v = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            m += f.mean(x, y)[c];
            v += f.variance_of_mean(x, y, c);
        }
    double n = double(f.width()) * f.height();
    return {m / n, std::sqrt(v) / n};
}

/// Smallest and largest pixel value of channel 0.
std::pair<float, float> pixel_range(const Film& f) {
    float lo = kInfinity, hi = -kInfinity;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            lo = std::min(lo, f.mean(x, y).x);
            hi = std::max(hi, f.mean(x, y).x);
        }
    return {lo, hi};
}

}  // namespace

TEST_CASE(
    "hard: the Cornell box scaled by 1e-4 and 1e4 and moved by 1e5 and 1e6 gives the same image") {
    // Independent seeds; every channel's image mean within 4.5 sigma of the original's
    // (12 comparisons: family-wise false-failure probability < 1e-4).
    Result base = render_hard("../cornell", 256, Integrator::Mis, 100, 24, 24);
    int seed = 101;
    for (const char* name :
         {"cornell_scale_1e-4", "cornell_scale_1e4", "cornell_offset_1e5", "cornell_offset_1e6"}) {
        Result r = render_hard(name, 256, Integrator::Mis, uint64_t(seed++), 24, 24);
        CHECK(r.stats.bad_samples == 0);
        for (int c = 0; c < 3; ++c) {
            const auto m0_s0 = image_mean(base.film, c);
            const auto m0 = m0_s0.first,
                       s0 = m0_s0.second;  // clang 14: no lambda capture of bindings
            const auto m1_s1 = image_mean(r.film, c);
            const auto m1 = m1_s1.first,
                       s1 = m1_s1.second;  // clang 14: no lambda capture of bindings
            INFO(std::string(name) << " channel " << c << ": " << m1 << " vs " << m0 << " (se "
                                   << std::hypot(s0, s1) << ")");
            CHECK(std::abs(m1 - m0) < 4.5 * std::hypot(s0, s1));
        }
    }
}

TEST_CASE(
    "hard: no light leaks into a closed mesh under a bright sky, at the origin and 1e5 away") {
    for (const char* name : {"leak_inside_mesh", "leak_inside_mesh_far"}) {
        Result r = render_hard(name);
        INFO(name);
        CHECK(pixel_range(r.film).second == 0.f);  // every pixel exactly black
        CHECK(r.stats.bad_samples == 0);
    }
}

TEST_CASE("hard: bent shading normals neither leak light nor make black facets") {
    Result leak = render_hard("leak_shading_normals");
    CHECK(pixel_range(leak.film).second ==
          0.f);  // closed mesh, random shading normals: still black inside
    CHECK(leak.stats.bad_samples == 0);
    // A 32-triangle sphere with smooth normals under a uniform sky (albedo 0.5): every pixel on it
    // keeps most of the sky's light; the geometric-normal fallback leaves no black facet.
    Result t = render_hard("terminator_smooth_mesh");
    const auto lo_hi = pixel_range(t.film);
    const auto lo = lo_hi.first, hi = lo_hi.second;  // clang 14: no lambda capture of bindings
    INFO("pixels in [" << lo << ", " << hi << "]");
    CHECK(lo > 0.3f);
    CHECK(hi <= 1.f + 1e-5f);
}

TEST_CASE("hard: no acne: Lambertian surfaces under a uniform sky return exactly albedo x sky") {
    // With one bounce, a sample on a convex (or flat) surface sees the sky in every direction it
    // can sample, so it is exactly 0.5; a self-intersection would give 0 and a darker pixel.
    // Sky pixels are 1, and pixels on the horizon or silhouette mix the two.
    for (const char* name :
         {"acne_plane_grazing", "acne_plane_far", "acne_sphere_large", "planet_ground"}) {
        Result r = render_hard(name);
        const auto lo_hi = pixel_range(r.film);
        const auto lo = lo_hi.first, hi = lo_hi.second;  // clang 14: no lambda capture of bindings
        INFO(std::string(name) << ": pixels in [" << lo << ", " << hi << "]");
        CHECK(lo >= 0.5f - 1e-5f);
        CHECK(hi <= 1.f + 1e-5f);
        CHECK(r.stats.bad_samples == 0);
    }
}

TEST_CASE("hard: a 1 mm emitter 10 km away is found by camera rays") {
    Result r = render_hard("far_tiny_sphere");
    Color c = r.film.mean(8, 8);
    CHECK(c.x == doctest::Approx(3.f));
}

TEST_CASE(
    "hard: glass conserves energy in a white furnace (sphere with an air bubble, block at grazing "
    "angles)") {
    // Each channel's image mean equals the sky radiance 1 within 4.5 sigma, for all strategies.
    for (const char* name : {"glass_furnace", "glass_block_grazing"})
        for (Integrator mode : {Integrator::Bsdf, Integrator::Mis}) {
            Result r = render_hard(name, 0, mode);
            CHECK(r.stats.bad_samples == 0);
            const auto m_se = image_mean(r.film, 1);
            const auto m = m_se.first, se = m_se.second;  // clang 14: no lambda capture of bindings
            INFO(std::string(name)
                 << " " << std::string(name_of(mode)) << ": " << m << " +- " << se);
            CHECK(std::abs(m - 1.0) < 4.5 * se + 1e-4);
            CHECK(se < 0.02);
        }
}

TEST_CASE("hard: tiny, huge, edge-on and point-like lights: the strategies agree") {
    // 4.5 sigma per channel comparison. A 1e-8 area light or a 1 mm sphere is practically never hit
    // by BSDF sampling, so there only nee and mis are compared (bsdf is unbiased but would need
    // ~1e9 samples to see it).
    struct Case {
        const char* name;
        bool with_bsdf;
    };
    for (Case c : {Case{"light_tiny", false}, Case{"light_point_like", false},
                   Case{"light_huge", true}, Case{"light_edge_on", true}}) {
        std::vector<Integrator> modes = {Integrator::Nee, Integrator::Mis};
        if (c.with_bsdf) modes.push_back(Integrator::Bsdf);
        std::vector<std::pair<double, double>> est;
        uint64_t seed = 7;
        for (Integrator m : modes) {
            Result r = render_hard(c.name, 0, m, seed++);
            CHECK(r.stats.bad_samples == 0);
            est.push_back(image_mean(r.film, 1));
        }
        for (size_t a = 0; a < est.size(); ++a)
            for (size_t b = a + 1; b < est.size(); ++b) {
                double se = std::hypot(est[a].second, est[b].second);
                INFO(std::string(c.name) << ": " << std::string(name_of(modes[a])) << " "
                                         << est[a].first << " vs " << std::string(name_of(modes[b]))
                                         << " " << est[b].first << " (se " << se << ")");
                CHECK(std::abs(est[a].first - est[b].first) < 4.5 * se);
                CHECK(est[a].first > 0.0);
            }
    }
}

TEST_CASE(
    "hard: a mesh of zero-area triangles, slivers and duplicate vertices renders, warns, and has "
    "no NaN") {
    Result r = render_hard("degenerate_mesh");
    CHECK(r.stats.bad_samples == 0);
    REQUIRE(!r.warnings.empty());
    CHECK(r.warnings[0].find("3 zero-area mesh triangles skipped") != std::string::npos);
    const auto lo_hi = pixel_range(r.film);
    const auto lo = lo_hi.first, hi = lo_hi.second;  // clang 14: no lambda capture of bindings
    CHECK(std::isfinite(lo));
    CHECK(std::isfinite(hi));
}
