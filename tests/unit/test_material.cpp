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
double chi2_test(const Material& m, const Vec3& wo, int samples, uint64_t seed, int& bad_weights,
                 bool front = true) {
    std::vector<double> observed(kThetaBins * kPhiBins, 0.0), expected(kThetaBins * kPhiBins, 0.0);
    Rng rng(seed);
    bad_weights = 0;
    for (int i = 0; i < samples; ++i) {
        BsdfSample bs;
        Vec2 u(rng.next_float(), rng.next_float());
        if (!sample(m, wo, front, u, rng.next_float(), bs)) continue;
        float theta = std::acos(std::clamp(bs.wi.z, -1.f, 1.f));
        float phi = std::atan2(bs.wi.y, bs.wi.x);
        if (phi < 0) phi += 2 * kPi;
        int ti = std::min(kThetaBins - 1, int(theta / kPi * kThetaBins));
        int pi = std::min(kPhiBins - 1, int(phi / (2 * kPi) * kPhiBins));
        observed[ti * kPhiBins + pi] += 1;
        // The weight must equal f * cos / pdf, evaluated independently.
        if (bs.delta) continue;  // a delta lobe has no density to compare with
        Color w = eval(m, wo, bs.wi, front) / pdf(m, wo, bs.wi, front);
        if (glm::length(w - bs.weight) > 1e-3f * std::max(1.f, glm::length(w))) ++bad_weights;
    }
    // Expected counts by integrating pdf over each bin (midpoint rule, 48 x 48 per bin: at 16 x
    // 16 the rule's own error near a sharp lobe at grazing angles, a metal of roughness 0.3
    // seen at 80 degrees, showed as a misfit of p = 1e-4 to 0.04).
    const int sub = 48;
    for (int ti = 0; ti < kThetaBins; ++ti)
        for (int pi = 0; pi < kPhiBins; ++pi) {
            double acc = 0;
            double dt = kPi / kThetaBins / sub, dp = 2 * kPi / kPhiBins / sub;
            for (int a = 0; a < sub; ++a)
                for (int b = 0; b < sub; ++b) {
                    double theta = (ti * sub + a + 0.5) * dt, phi = (pi * sub + b + 0.5) * dp;
                    Vec3 wi(float(std::sin(theta) * std::cos(phi)),
                            float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
                    acc += pdf(m, wo, wi, front) * std::sin(theta) * dt * dp;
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

TEST_CASE("material: albedo-1 Lambertian reflects exactly all energy, metals never gain energy") {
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

namespace {

Pbr pbr_with(float metallic, float roughness) {
    Pbr p;
    p.base_color = Color(0.8f, 0.6f, 0.4f);
    p.metallic = metallic;
    p.roughness = roughness;
    return p;
}

/// Mean of sample weights for direction wo (the directional albedo), and its standard error.
std::pair<double, double> albedo(const Material& m, const Vec3& wo, bool front, int n,
                                 uint64_t seed) {
    Rng rng(seed);
    double sum = 0, sq = 0;
    for (int i = 0; i < n; ++i) {
        BsdfSample bs;
        double w = 0;
        if (sample(m, wo, front, Vec2(rng.next_float(), rng.next_float()), rng.next_float(), bs))
            w = bs.weight.x;
        sum += w;
        sq += w * w;
    }
    const double mean = sum / n;
    return {mean, std::sqrt(std::max(0.0, sq / n - mean * mean) / n)};
}

}  // namespace

TEST_CASE("pbr: sampling matches the lobe mixture's pdf (chi-square, 1% over all tests)") {
    std::vector<std::pair<std::string, Pbr>> mats;
    mats.push_back({"dielectric, roughness 0.5", pbr_with(0.f, 0.5f)});
    mats.push_back({"metal, roughness 0.3", pbr_with(1.f, 0.3f)});
    mats.push_back({"half metal, roughness 0.8", pbr_with(0.5f, 0.8f)});
    Pbr spec = pbr_with(0.f, 0.4f);
    spec.specular = 0.3f;
    spec.specular_color = Color(1.f, 0.5f, 2.f);
    mats.push_back({"specular 0.3 tinted", spec});
    Pbr thin = pbr_with(0.f, 0.4f);
    thin.transmission = 0.8f;
    mats.push_back({"thin transmission", thin});
    Pbr volume = thin;
    volume.thin_walled = false;
    volume.roughness = 0.5f;
    mats.push_back({"refracting transmission", volume});
    Pbr coat = pbr_with(0.3f, 0.6f);
    coat.clearcoat = 1.f;
    coat.clearcoat_roughness = 0.3f;
    mats.push_back({"clearcoat over rough", coat});
    const float angles[] = {5.f, 45.f, 80.f};
    const int tests = int(mats.size()) * 3 + 3;
    const double alpha = 0.01 / tests;
    uint64_t seed = 100;
    for (auto& entry : mats)
        for (float a : angles) {
            int bad = 0;
            double p = chi2_test(entry.second, wo_at(a), 200000, seed++, bad);
            INFO(entry.first << " at " << a << " degrees: p = " << p);
            CHECK(p > alpha);
            CHECK(bad == 0);
        }
    // From the back of a refracting volume (inside the glass: eta = 1 / ior, total internal
    // reflection beyond the critical angle).
    for (float a : angles) {
        int bad = 0;
        double p = chi2_test(volume, wo_at(a), 200000, seed++, bad, false);
        INFO("refracting transmission from inside at " << a << " degrees: p = " << p);
        CHECK(p > alpha);
        CHECK(bad == 0);
    }
}

TEST_CASE("pbr: white furnace: a white metal keeps its energy at every roughness") {
    // Multiple scattering restores what single-scattering GGX loses (measured below: 0.69 of
    // the energy at normal incidence and roughness 1 without it); a white metal then reflects
    // 1 within 2 % at every roughness and angle up to 80 degrees, and never gains energy.
    for (float r : {0.1f, 0.3f, 0.5f, 0.7f, 0.9f, 1.f})
        for (float a : {0.f, 40.f, 80.f}) {
            Pbr p;
            p.base_color = Color(1.f);
            p.metallic = 1.f;
            p.roughness = r;
            const auto est = albedo(p, wo_at(a), true, 100000, 7);
            const double mean = est.first, se = est.second;
            INFO("roughness " << r << " at " << a << " degrees: albedo " << mean << " +- " << se);
            CHECK(mean > 0.98 - 4 * se);
            CHECK(mean < 1.0 + 4 * se);
        }
    // Without the multiple-scattering term (the table's E alone): the single-scattering loss.
    CHECK(pbr_detail::ggx_albedo(1.f, 1.f) == doctest::Approx(0.307).epsilon(0.01));
}

TEST_CASE("pbr: a white dielectric and a clear thin glass keep their energy within bounds") {
    // White diffuse base under the dielectric specular: the glTF blend (1 - F(VdotH)) keeps
    // about all energy at normal incidence and gains a little at grazing angles, by design of
    // the specification's BRDF; bounded here.
    for (float r : {0.2f, 0.6f, 1.f})
        for (float a : {0.f, 60.f}) {
            Pbr p;
            p.base_color = Color(1.f);
            p.metallic = 0.f;
            p.roughness = r;
            const auto est = albedo(p, wo_at(a), true, 100000, 9);
            const double mean = est.first, se = est.second;
            INFO("dielectric roughness " << r << " at " << a << ": " << mean << " +- " << se);
            CHECK(mean > 0.9);
            CHECK(mean < 1.06);
        }
    // Smooth thin glass with a white base: every sample reflects (F) or passes straight
    // through (1 - F), so all energy is kept exactly.
    Pbr glass;
    glass.base_color = Color(1.f);
    glass.metallic = 0.f;
    glass.roughness = 0.f;
    glass.transmission = 1.f;
    glass.thin_walled = true;
    CHECK(glass.is_delta());
    const auto est = albedo(glass, wo_at(30.f), true, 20000, 3);
    const double mean = est.first, se = est.second;
    CHECK(mean == doctest::Approx(1.0).epsilon(1e-4));
    (void)se;
}

TEST_CASE("pbr: the reflection is reciprocal: f(wo, wi) = f(wi, wo)") {
    Rng rng(21);
    Pbr coat = pbr_with(0.4f, 0.5f);
    coat.clearcoat = 0.7f;
    coat.clearcoat_roughness = 0.3f;
    coat.specular = 0.6f;
    for (const Pbr& p : {pbr_with(0.f, 0.3f), pbr_with(1.f, 0.7f), pbr_with(0.5f, 1.f), coat}) {
        int bad = 0;
        for (int i = 0; i < 2000; ++i) {
            Vec3 a = sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float()));
            Vec3 b = sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float()));
            if (a.z < 1e-2f || b.z < 1e-2f) continue;
            Color fab = p.eval(a, b, true) / b.z, fba = p.eval(b, a, true) / a.z;
            bad += glm::length(fab - fba) > 1e-3f * std::max(1.f, glm::length(fab));
        }
        CHECK(bad == 0);
    }
}

TEST_CASE("pbr: smooth lobes are delta lobes with the Fresnel weights") {
    Pbr mirror;
    mirror.base_color = Color(0.9f, 0.6f, 0.3f);
    mirror.metallic = 1.f;
    mirror.roughness = 0.f;
    CHECK(mirror.is_delta());
    BsdfSample bs;
    const Vec3 wo = wo_at(60.f);
    REQUIRE(mirror.sample(wo, true, Vec2(0.3f), 0.5f, bs));
    CHECK(bs.delta);
    CHECK(bs.wi.x == doctest::Approx(-wo.x));
    CHECK(bs.wi.z == doctest::Approx(wo.z));
    const Color f = pbr_detail::schlick(mirror.base_color, wo.z);
    CHECK(bs.weight.y == doctest::Approx(f.y / bs.pdf * bs.pdf));  // all probability on the mirror
    // A smooth refracting volume obeys Snell's law inside and outside.
    Pbr glass;
    glass.base_color = Color(1.f);
    glass.metallic = 0.f;
    glass.roughness = 0.f;
    glass.transmission = 1.f;
    glass.thin_walled = false;
    glass.ior = 1.5f;
    Rng rng(2);
    int refracted = 0;
    for (int i = 0; i < 200; ++i) {
        if (!glass.sample(wo, true, Vec2(0.5f), rng.next_float(), bs) || bs.wi.z >= 0.f) continue;
        ++refracted;
        const float sin_i = std::sqrt(1 - wo.z * wo.z), sin_t = std::sqrt(1 - bs.wi.z * bs.wi.z);
        CHECK(sin_i == doctest::Approx(1.5f * sin_t).epsilon(1e-4));
    }
    CHECK(refracted > 100);
    // An unlit material emits its base colour to the camera alone and reflects nothing.
    Pbr unlit;
    unlit.unlit = true;
    unlit.base_color = Color(0.2f, 0.4f, 0.6f);
    CHECK_FALSE(unlit.sample(wo, true, Vec2(0.5f), 0.5f, bs));
    CHECK(unlit.emission().camera_only);
    CHECK(unlit.emission().radiance == unlit.base_color);
}

TEST_CASE("pbr: the GGX albedo table matches a Monte Carlo estimate of this code's GGX") {
    // E(mu, alpha) is the albedo of a Fresnel-1 GGX reflection: a white Metal's mean weight.
    for (float alpha : {0.2f, 0.5f, 0.9f})
        for (float mu : {0.1f, 0.5f, 0.95f}) {
            const Vec3 wo(std::sqrt(1.f - mu * mu), 0.f, mu);
            const auto est = albedo(Metal{Color(1.f), alpha}, wo, true, 200000, 13);
            const double mean = est.first, se = est.second;
            INFO("alpha " << alpha << ", mu " << mu << ": MC " << mean << " +- " << se << ", table "
                          << pbr_detail::ggx_albedo(mu, alpha));
            CHECK(std::abs(pbr_detail::ggx_albedo(mu, alpha) - mean) < 4 * se + 4e-3);
        }
}
