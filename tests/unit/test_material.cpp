// Materials: chi-square goodness of fit of sampling against pdf, sample weights equal f cos/pdf,
// energy conservation, reciprocity, and Fresnel edge cases.
#include <doctest/doctest.h>

#include <vector>

#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampling.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

constexpr int kThetaBins = 10, kPhiBins = 20;

/// Chi-square test of sample() against pdf() on a (theta, phi) grid over the whole sphere
/// (pbrt-v4's bsdfs_test approach). Returns the p-value.
double chi2_test(const Material& m, const Vec3& wo, int samples, uint64_t seed, int& bad_weights) {
    std::vector<double> observed(kThetaBins * kPhiBins, 0.0), expected(kThetaBins * kPhiBins, 0.0);
    Rng rng(seed);
    bad_weights = 0;
    for (int i = 0; i < samples; ++i) {
        BsdfSample bs;
        Vec2 u(rng.next_float(), rng.next_float());
        if (!sample(m, wo, true, u, rng.next_float(), bs)) continue;
        float theta = std::acos(std::clamp(bs.wi.z, -1.f, 1.f));
        float phi = std::atan2(bs.wi.y, bs.wi.x);
        if (phi < 0) phi += 2 * kPi;
        int ti = std::min(kThetaBins - 1, int(theta / kPi * kThetaBins));
        int pi = std::min(kPhiBins - 1, int(phi / (2 * kPi) * kPhiBins));
        observed[ti * kPhiBins + pi] += 1;
        // The weight must equal f * cos / pdf, evaluated independently.
        Color w = eval(m, wo, bs.wi) / pdf(m, wo, bs.wi);
        if (glm::length(w - bs.weight) > 1e-3f * std::max(1.f, glm::length(w))) ++bad_weights;
    }
    // Expected counts by integrating pdf over each bin (midpoint rule, 16x16 per bin).
    const int sub = 16;
    for (int ti = 0; ti < kThetaBins; ++ti)
        for (int pi = 0; pi < kPhiBins; ++pi) {
            double acc = 0;
            double dt = kPi / kThetaBins / sub, dp = 2 * kPi / kPhiBins / sub;
            for (int a = 0; a < sub; ++a)
                for (int b = 0; b < sub; ++b) {
                    double theta = (ti * sub + a + 0.5) * dt, phi = (pi * sub + b + 0.5) * dp;
                    Vec3 wi(float(std::sin(theta) * std::cos(phi)),
                            float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
                    acc += pdf(m, wo, wi) * std::sin(theta) * dt * dp;
                }
            expected[ti * kPhiBins + pi] = acc * samples;
        }
    // Pool bins with small expectation (pbrt: expected < 5).
    double chi2 = 0, pooled_obs = 0, pooled_exp = 0;
    int dof = 0;
    for (size_t i = 0; i < observed.size(); ++i) {
        if (expected[i] < 5) {
            pooled_obs += observed[i];
            pooled_exp += expected[i];
            continue;
        }
        chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
        ++dof;
    }
    if (pooled_exp > 0) {
        chi2 += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
        ++dof;
    }
    return nt_test::chi2_pvalue(chi2, dof - 1);
}

Vec3 wo_at(float theta_deg) {
    float t = glm::radians(theta_deg);
    return glm::normalize(Vec3(std::sin(t), 0.3f * std::sin(t), std::cos(t)));
}

}  // namespace

TEST_CASE("material: sampling matches pdf (chi-square, significance 1% over all tests)") {
    std::vector<std::pair<std::string, Material>> mats = {
        {"lambertian", Lambertian{Color(0.5f)}},
        {"emissive with albedo", Emissive{Color(1.f), false, Color(0.7f)}},
        {"metal fuzz 0.2", Metal{Color(0.9f), 0.2f}},
        {"metal fuzz 0.5", Metal{Color(0.9f), 0.5f}},
        {"metal fuzz 1", Metal{Color(0.9f), 1.f}},
    };
    const float angles[] = {5.f, 45.f, 80.f,
                            88.f};  // 88: grazing, many microfacet samples fall below
    const int tests = int(mats.size()) * 4;
    const double alpha = 0.01 / tests;  // Bonferroni
    uint64_t seed = 1;
    for (auto& entry : mats)
        for (float a : angles) {
            const auto& name = entry.first;  // (clang 14 cannot capture structured bindings)
            auto& m = entry.second;
            int bad = 0;
            double p = chi2_test(m, wo_at(a), 200000, seed++, bad);
            INFO(name << " at " << a << " degrees: p = " << p);
            CHECK(p > alpha);
            CHECK(bad == 0);
        }
}

TEST_CASE(
    "material: dielectric reflects with probability F and refracts otherwise (binomial, 5 sigma)") {
    Rng rng(17);
    for (float ior : {1.5f, 0.75f, 2.4f, 1.f})
        for (bool front : {true, false})
            for (float deg : {0.f, 30.f, 60.f, 85.f, 89.9f}) {
                Vec3 wo = wo_at(deg);
                float eta = front ? ior : 1.f / ior;
                double f = fresnel_dielectric(wo.z, eta);
                const int n = 20000;
                int reflected = 0, bad = 0;
                for (int i = 0; i < n; ++i) {
                    BsdfSample bs;
                    bool ok = sample(Dielectric{ior}, wo, front, Vec2(0.5f), rng.next_float(), bs);
                    bad += !ok || !is_finite(bs.wi) || std::abs(glm::length(bs.wi) - 1.f) > 1e-4f;
                    reflected += ok && bs.wi.z > 0.f;
                }
                CHECK(bad == 0);
                double sigma = std::sqrt(std::max(f * (1 - f), 1e-12) / n);
                INFO("ior " << ior << (front ? " entering" : " leaving") << " at " << deg
                            << " deg: " << double(reflected) / n << " vs F = " << f);
                CHECK(std::abs(double(reflected) / n - f) <= 5 * sigma + 1e-9);
            }
}

TEST_CASE("material: albedo-1 Lambertian reflects exactly all energy; metals never gain energy") {
    Rng rng(5);
    const int n = 100000;
    for (float a : {0.f, 60.f, 89.f}) {
        double lam = 0, metal = 0;
        for (int i = 0; i < n; ++i) {
            Vec2 u(rng.next_float(), rng.next_float());
            BsdfSample bs;
            if (sample(Lambertian{Color(1.f)}, wo_at(a), true, u, 0.5f, bs)) lam += bs.weight.x;
            if (sample(Metal{Color(1.f), 1.f}, wo_at(a), true, u, 0.5f, bs)) {
                CHECK(bs.weight.x <= 1.0001f);
                CHECK(std::isfinite(bs.weight.x));
                metal += bs.weight.x;
            }
        }
        CHECK(lam / n == doctest::Approx(1.0).epsilon(1e-6));
        CHECK(metal / n <= 1.0);
    }
}

TEST_CASE("material: rough metal BRDF is reciprocal and below-surface samples are absorbed") {
    Rng rng(11);
    Metal m{Color(0.8f, 0.5f, 0.3f), 0.4f};
    for (int i = 0; i < 1000; ++i) {
        Vec3 a = sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float()));
        Vec3 b = sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float()));
        if (a.z < 1e-3f || b.z < 1e-3f) continue;
        Color fab = eval(m, a, b) / b.z, fba = eval(m, b, a) / a.z;
        CHECK(glm::length(fab - fba) <= 1e-3f * std::max(1.f, glm::length(fab)));
    }
    // At grazing incidence many microfacet reflections go below the horizon: they must be
    // rejected (false), never returned with NaN or a weight above 1.
    int rejected = 0;
    for (int i = 0; i < 10000; ++i) {
        BsdfSample bs;
        if (!sample(Metal{Color(1.f), 1.f}, wo_at(89.5f), true,
                    Vec2(rng.next_float(), rng.next_float()), 0.f, bs))
            ++rejected;
        else
            CHECK(bs.weight.x <= 1.0001f);
    }
    CHECK(rejected > 0);
}

TEST_CASE("material: dielectric Fresnel, Snell's law and total internal reflection") {
    for (float eta : {0.5f, 0.75f, 1.f, 1.33f, 1.5f, 2.4f})
        for (int i = 0; i <= 100; ++i) {
            float c = i / 100.f;
            float f = fresnel_dielectric(c, eta);
            CHECK(f >= 0.f);
            CHECK(f <= 1.f);
        }
    CHECK(fresnel_dielectric(1.f, 1.5f) == doctest::Approx(0.04f));
    CHECK(fresnel_dielectric(0.3f, 1.f) == doctest::Approx(0.f));
    CHECK(fresnel_dielectric(0.f, 1.5f) == doctest::Approx(1.f));
    // Leaving glass (eta = 1/1.5) beyond the critical angle (41.8 degrees): total reflection.
    CHECK(fresnel_dielectric(std::cos(glm::radians(45.f)), 1.f / 1.5f) == 1.f);
    Dielectric glass{1.5f};
    Vec3 wo = wo_at(50.f);
    BsdfSample bs;
    REQUIRE(sample(glass, wo, true, Vec2(0.5f), 0.999f, bs));  // uc near 1: refraction
    CHECK(bs.wi.z < 0.f);
    float sin_i = std::sqrt(1 - wo.z * wo.z), sin_t = std::sqrt(1 - bs.wi.z * bs.wi.z);
    CHECK(sin_i == doctest::Approx(1.5f * sin_t).epsilon(1e-4));
    // ior = 1: the ray passes straight through.
    REQUIRE(sample(Dielectric{1.f}, wo, true, Vec2(0.5f), 0.5f, bs));
    CHECK(bs.wi.x == doctest::Approx(-wo.x));
    CHECK(bs.wi.z == doctest::Approx(-wo.z));
    CHECK(bs.weight.x == doctest::Approx(1.f));
    // Inside glass beyond the critical angle: every sample reflects.
    for (float uc : {0.f, 0.5f, 0.9999f}) {
        REQUIRE(sample(glass, wo_at(60.f), false, Vec2(0.5f), uc, bs));
        CHECK(bs.wi.z > 0.f);
    }
}
