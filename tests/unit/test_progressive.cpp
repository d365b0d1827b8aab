// Progressive rendering, error metrics and the half-buffer estimate.
#include <doctest/doctest.h>

#include <fstream>
#include <iterator>

#include "ntraycer/render/metrics.h"
#include "ntraycer/render/renderer.h"
#include "test_util.h"

using namespace ntraycer;

TEST_CASE("metrics: RMSE, relative MSE, MAE and bias on hand-computed images") {
    std::vector<float> ref = {1, 1, 1, 0, 0, 0};
    std::vector<float> img = {2, 1, 1, 0, 0, 0.5f};
    CHECK(rmse(img, ref) == doctest::Approx(std::sqrt((1.0 + 0.25) / 6)));
    CHECK(rel_mse(img, ref, 0.01) == doctest::Approx((1.0 / 1.01 + 0.25 / 0.01) / 6));
    CHECK(mae(img, ref) == doctest::Approx(1.5 / 6));
    CHECK(mean_bias(img, ref) == doctest::Approx(1.5 / 6));
    CHECK(mean_bias(ref, ref) == 0.0);
}

TEST_CASE(
    "progressive: passes of 2, 2, 4, 8 samples give the image of one 16-sample pass, bit for bit") {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/cornell.json"));
    RenderScene s = RenderScene::build(d);
    RenderOptions opt = nt_test::options(24, 20, 16, 8, 3, Integrator::Mis, 0);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    std::vector<float> once = render(s, cam, opt, st).pixels();
    Film f(opt.width, opt.height);
    RenderStats st2;
    for (int next : {2, 4, 8, 16}) render_pass(s, cam, opt, f, next, st2);
    CHECK(f.samples() == 16);
    CHECK(f.pixels() == once);
    CHECK(st2.samples == st.samples);
}

TEST_CASE(
    "progressive: the half-buffer estimate tracks the true error, and relMSE falls at least as "
    "1/spp") {
    // The diffuse Cornell box (caustic fireflies are heavy-tailed, which no variance estimate
    // tracks at low spp). Reference: the same small view at 4096 spp.
    // True relMSE of N-spp images against it, and the half-buffer estimate, at N = 64 and 256,
    // for both samplers: the Sobol sampler's halves are independent scrambles, so its estimate
    // must be as honest as the independent sampler's.
    SceneDesc d = nt_test::diffuse_cornell();
    RenderScene s = RenderScene::build(d);
    RenderOptions opt = nt_test::options(16, 16, 4096, 8, 99, Integrator::Mis, 0);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    std::vector<float> ref = render(s, cam, opt, st).pixels();
    for (SamplerKind sampler : {SamplerKind::Independent, SamplerKind::Sobol}) {
        opt.sampler = sampler;
        double true_err[2], est[2];
        int spps[2] = {64, 256};
        for (int k = 0; k < 2; ++k) {
            opt.spp = spps[k];
            opt.seed = 5;  // independent of the reference's seed
            Film f = render(s, cam, opt, st);
            true_err[k] = rel_mse(f.pixels(), ref);
            est[k] = half_buffer_rel_mse(f);
            INFO(std::string(name_of(sampler))
                 << ", " << spps[k] << " spp: true relMSE " << true_err[k]
                 << ", half-buffer estimate " << est[k]);
            // The reference adds 1/64 and 1/16 of the test images' variance to the true error
            // (less with Sobol), and the estimate has its own noise: they must agree within a
            // factor 1.5 either way.
            CHECK(est[k] > true_err[k] / 1.5);
            CHECK(est[k] < true_err[k] * 1.5);
        }
        // Four times the samples: relMSE about a quarter with independent samples (0.25 plus
        // the reference's share, within [0.18, 0.36]); Sobol falls faster.
        double ratio = true_err[1] / true_err[0];
        INFO(std::string(name_of(sampler)) << ": relMSE ratio at 4x samples: " << ratio);
        CHECK(ratio < 0.36);
        if (sampler == SamplerKind::Independent) CHECK(ratio > 0.18);
    }
}
