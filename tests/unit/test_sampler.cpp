// Samplers: Owen-scrambled Sobol keeps its stratification in every padded dimension group, is
// deterministic, and beats independent samples on a diffuse scene.
#include <doctest/doctest.h>

#include <fstream>
#include <iterator>

#include "ntraycer/core/sampler.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/render/metrics.h"
#include "ntraycer/render/renderer.h"
#include "test_util.h"

using namespace ntraycer;

TEST_CASE("sampler: Sobol direction numbers match the known first values") {
    using namespace sobol_detail;
    // Dimension 1 (polynomial x + 1) gives 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8 for indices 0..7.
    const double expect[8] = {0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
    for (uint32_t i = 0; i < 8; ++i) CHECK(sobol(i, 1) * 0x1p-32 == doctest::Approx(expect[i]));
    // The four-lane tables against the definition, value by value (the scramble seed 0 still
    // hashes, so the definition goes through laine_karras too).
    for (uint32_t i = 0; i < 1000; ++i) {
        float lanes[4];
        sobol_group(reverse_bits(i), 0u, lanes);
        for (int d = 0; d < 4; ++d) {
            const uint32_t v = reverse_bits(
                laine_karras(reverse_bits(sobol(i, d)), 0x9e3779b9u * uint32_t(d + 1)));
            CHECK(lanes[d] == float(v >> 8) * 0x1p-24f);
        }
    }
}

TEST_CASE(
    "sampler: in each half (even, odd samples) the first two dimensions of every padded group "
    "form a (0,8,2)-net: one point per cell") {
    for (uint64_t pixel : {0ull, 12345ull})
        for (uint32_t half : {0u, 1u})
            for (int pair : {0, 2, 4}) {
                // Dimensions (4g, 4g+1) are Sobol's first two dimensions, scrambled: fully
                // stratified.
                int cells[16][16] = {};
                for (uint32_t i = 0; i < 256; ++i) {
                    SobolSampler smp(7, pixel, 2 * i + half);
                    float v[12];
                    for (float& x : v) x = smp.next_float();
                    float a = v[2 * pair], b = v[2 * pair + 1];
                    cells[int(a * 16)][int(b * 16)]++;
                }
                int bad = 0;
                for (auto& row : cells)
                    for (int c : row) bad += c != 1;
                INFO("pixel " << pixel << " half " << half << " dimensions " << 2 * pair << ","
                              << 2 * pair + 1);
                CHECK(bad == 0);
            }
    // The halves are scrambled independently: the first 256 samples together are not a net
    // (two interleaved 128-point nets of independent scrambles leave cells empty).
    int cells[16][16] = {}, empty = 0;
    for (uint32_t i = 0; i < 256; ++i) {
        SobolSampler smp(7, 99, i);
        float a = smp.next_float(), b = smp.next_float();
        cells[int(a * 16)][int(b * 16)]++;
    }
    for (auto& row : cells)
        for (int c : row) empty += c == 0;
    CHECK(empty > 0);
    // Deterministic and different per pixel.
    SobolSampler a(1, 5, 3), b(1, 5, 3), c(1, 6, 3);
    float x = a.next_float(), y = b.next_float(), z = c.next_float();
    CHECK(x == y);
    CHECK(x != z);
}

TEST_CASE("sampler: the four-lane group gives the bits of the one-at-a-time Sobol formula") {
    using namespace ntraycer::sobol_detail;
    uint32_t checked = 0;
    for (uint32_t index : {0u, 1u, 2u, 255u, 256u, 65535u, 65536u, 0x12345678u, 0xFFFFFFFFu})
        for (uint32_t seed : {0u, 1u, 0xdeadbeefu, 0x80000000u}) {
            float lanes[4];
            sobol_group(reverse_bits(index), seed, lanes);
            for (int d = 0; d < 4; ++d) {
                const uint32_t v = reverse_bits(laine_karras(
                    reverse_bits(sobol(index, d)), seed ^ (0x9e3779b9u * uint32_t(d + 1))));
                INFO("index " << index << " seed " << seed << " dimension " << d);
                CHECK(lanes[d] == float(v >> 8) * 0x1p-24f);
                ++checked;
            }
        }
    CHECK(checked == 9 * 4 * 4);
}

TEST_CASE("sampler: Sobol gives a lower relMSE than independent samples on a diffuse scene") {
    SceneDesc d = nt_test::diffuse_cornell();
    RenderScene s = RenderScene::build(d);
    RenderOptions opt = nt_test::options(16, 16, 4096, 4, 99, Integrator::Mis, 0);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    std::vector<float> ref = render(s, cam, opt, st).pixels();
    opt.spp = 64;
    double err[2];
    for (int k = 0; k < 2; ++k) {
        opt.sampler = k ? SamplerKind::Sobol : SamplerKind::Independent;
        double sum = 0;
        for (uint64_t seed = 1; seed <= 4; ++seed) {  // average over seeds to steady the comparison
            opt.seed = seed;
            sum += rel_mse(render(s, cam, opt, st).pixels(), ref);
        }
        err[k] = sum / 4;
    }
    INFO("relMSE at 64 spp: independent " << err[0] << ", sobol " << err[1]);
    CHECK(err[1] < 0.85 * err[0]);
}

TEST_CASE(
    "sampling: power-heuristic weights of two strategies sum to one and favour the larger pdf") {
    // The MIS estimator is unbiased only if w(f, g) + w(g, f) = 1 wherever either pdf is
    // positive; pdfs span the range a renderer meets (tiny lights far away to delta-like lobes).
    for (float a : {1e-6f, 1e-3f, 0.1f, 0.5f, 1.f, 3.f, 40.f, 1e4f})
        for (float b : {0.f, 1e-5f, 0.2f, 1.f, 7.f, 1e3f}) {
            INFO("pdfs " << a << " and " << b);
            CHECK(ntraycer::power_heuristic(a, b) + ntraycer::power_heuristic(b, a) ==
                  doctest::Approx(1.0).epsilon(1e-5));
            if (a > b) CHECK(ntraycer::power_heuristic(a, b) > 0.5f);
        }
    CHECK(ntraycer::power_heuristic(1.f, 2.f) == doctest::Approx(0.2));  // 1 / (1 + 4)
    CHECK(ntraycer::power_heuristic(0.f, 0.f) == 0.f);
}
