// Scene analysis, effect switches and specialised kernels: the analysis finds what a scene
// holds, each switch removes exactly the light it names, and specialised kernels give images
// bit-identical to the generic kernel on every shipped scene.
#include <doctest/doctest.h>

#include <filesystem>

#include "ntraycer/io/scene_json.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/scene/features.h"
#include "test_util.h"

using namespace ntraycer;
namespace fs = std::filesystem;

namespace {

const char* kCam =
    R"("camera": { "type": "pinhole", "position": [0, 1, 4], "look_at": [0, 1, 0], "fov": 50 })";

SceneFeatures analyse(const SceneDesc& d) {
    RenderScene s = RenderScene::build(d);
    return analyse_scene(s, d.camera.position, d.camera.thin_lens ? d.camera.aperture : 0.f);
}

Film render_with(const SceneDesc& d, RenderOptions opt) {
    RenderScene s = RenderScene::build(d);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    return render(s, cam, opt, st);
}

double mean_luminance(const Film& f, double* se = nullptr) {
    double m = 0, v = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            m += luminance(f.mean(x, y));
            v += f.variance_of_mean(x, y, 1);
        }
    double n = double(f.width()) * f.height();
    if (se) *se = std::sqrt(v) / n;
    return m / n;
}

}  // namespace

TEST_CASE("features: the analysis reports what the scene holds, including the edge cases") {
    // An emissive material nobody uses is not a light; a metal only visible through glass still
    // counts.
    SceneDesc d = nt_test::scene_from(std::string(R"({ "version": 1, )") + kCam + R"(,
      "materials": { "unused_light": { "type": "emissive", "emission": [5, 5, 5] },
                     "steel": { "type": "metal", "albedo": [0.9, 0.9, 0.9], "fuzz": 0.3 },
                     "glass": { "type": "dielectric", "ior": 1.5 } },
      "objects": [ { "type": "sphere", "center": [0, 1, 0], "radius": 1, "material": "glass" },
                   { "type": "sphere", "center": [0, 1, 0], "radius": 0.3, "material": "steel" } ] })");
    SceneFeatures f = analyse(d);
    CHECK(f.emitters == 0);
    CHECK(f.unused_emissive == 1);
    CHECK(f.metal_rough == 1);
    CHECK(f.dielectric == 1);
    CHECK((f.spheres == 2 && f.quads == 0 && f.triangles == 0));
    CHECK_FALSE(f.caustics_possible);  // no diffuse surface, no light
    CHECK(f.background_black);
    CHECK(f.background_seen > 0.5);
    // A closed room: no probe ray from the camera escapes.
    SceneDesc room = nt_test::scene_from(std::string(R"({ "version": 1, )") + kCam + R"(,
      "materials": { "w": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] }, "l": { "type": "emissive", "emission": [1, 1, 1] } },
      "objects": [ { "type": "quad", "origin": [-5, -5, -5], "u": [10, 0, 0], "v": [0, 10, 0], "material": "w" },
                   { "type": "quad", "origin": [-5, -5, 5], "u": [10, 0, 0], "v": [0, 10, 0], "material": "w" },
                   { "type": "quad", "origin": [-5, -5, -5], "u": [0, 10, 0], "v": [0, 0, 10], "material": "w" },
                   { "type": "quad", "origin": [5, -5, -5], "u": [0, 10, 0], "v": [0, 0, 10], "material": "w" },
                   { "type": "quad", "origin": [-5, -5, -5], "u": [10, 0, 0], "v": [0, 0, 10], "material": "w" },
                   { "type": "quad", "origin": [-5, 5, -5], "u": [10, 0, 0], "v": [0, 0, 10], "material": "l" } ] })");
    SceneFeatures fr = analyse(room);
    CHECK(fr.background_seen == 0.0);
    CHECK(fr.emitters == 1);
    CHECK((fr.quads == 6 && fr.spheres == 0 && fr.triangles == 0));
    CHECK_FALSE(fr.caustics_possible);  // nothing specular
    std::string plan = explain_plan(fr, Effects{}, Integrator::Mis);
    CHECK(plan.find("closed scene") != std::string::npos);
    CHECK(plan.find("direct light from 1 emitter") != std::string::npos);
    // The shipped Cornell box: everything but textures and depth of field.
    SceneFeatures fc = analyse(load_scene_file(nt_test::src_path("scenes/cornell.json")));
    CHECK(fc.caustics_possible);
    CHECK((fc.triangles > 0 && fc.quads > 0 && fc.spheres > 0 && fc.emitters > 0));
    // No emitters: the plan names the bsdf kernel whatever strategy was asked for.
    CHECK(explain_plan(f, Effects{}, Integrator::Mis).find("bsdf (specialised: no emitters") !=
          std::string::npos);
    CHECK(explain_plan(f, Effects{}, Integrator::Mis, false).find("mis (generic") !=
          std::string::npos);
    // The four basic materials untextured: the plain-shading kernel, and the plan says so.
    CHECK(fc.plain_shading);
    CHECK(explain_plan(fc, Effects{}, Integrator::Mis).find("plain shading") != std::string::npos);
    SceneFeatures fp = analyse(load_scene_file(nt_test::src_path("scenes/pbr_sweep.json")));
    CHECK(!fp.plain_shading);
    CHECK(explain_plan(fp, Effects{}, Integrator::Mis).find("plain shading") == std::string::npos);
}

TEST_CASE("features: plain shading only without pbr materials, textures or vertex colours") {
    auto plain = [](const char* json) {
        return RenderScene::build(parse_scene(json, "<test>")).plain_shading;
    };
    const char* head =
        R"({"version": 1, "camera": {"type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0]},
        "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": )";
    CHECK(plain(
        (std::string(head) + R"({"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}]})").c_str()));
    CHECK(plain(
        (std::string(head) + R"({"type": "metal", "albedo": [0.9, 0.9, 0.9], "fuzz": 0.2}}]})")
            .c_str()));
    CHECK(!plain((std::string(head) + R"({"type": "pbr"}}]})").c_str()));
}

TEST_CASE(
    "features: specialised kernels give bit-identical images to the generic kernel on every "
    "scene") {
    int scenes = 0, plain = 0;  // plain: scenes the plain-shading kernel renders
    std::vector<fs::path> files;
    for (const char* dir : {"scenes", "scenes/hard"})
        for (const auto& e : fs::directory_iterator(nt_test::src_path(dir)))
            if (e.path().extension() == ".json") files.push_back(e.path());
    for (const fs::path& path : files) {
        SceneDesc d = load_scene_file(path.string());
        ++scenes;
        plain += RenderScene::build(d).plain_shading;
        for (Integrator mode : {Integrator::Bsdf, Integrator::Nee, Integrator::Mis}) {
            RenderOptions opt = nt_test::options(24, 16, 3, 8, 9, mode, 0);
            std::vector<float> spec = render_with(d, opt).pixels();
            opt.specialise = false;
            std::vector<float> gen = render_with(d, opt).pixels();
            INFO(path.filename().string() << " with " << name_of(mode));
            CHECK(spec == gen);
        }
    }
    CHECK(scenes >= 20);
    CHECK((plain >= 10 && plain < scenes));
}

TEST_CASE("features: the AVX2 tile kernel gives the baseline kernel's bits on every scene") {
    if (!Bvh::simd_avx2()) {
        MESSAGE("this CPU (or NTRAYCER_SIMD=sse) runs the baseline kernel only");
        return;
    }
    std::vector<fs::path> files;
    for (const char* dir : {"scenes", "scenes/hard"})
        for (const auto& e : fs::directory_iterator(nt_test::src_path(dir)))
            if (e.path().extension() == ".json") files.push_back(e.path());
    int compared = 0;
    for (const fs::path& path : files) {
        SceneDesc d = load_scene_file(path.string());
        for (Integrator mode : {Integrator::Bsdf, Integrator::Mis})
            for (SamplerKind sampler : {SamplerKind::Independent, SamplerKind::Sobol}) {
                RenderOptions opt = nt_test::options(24, 16, 3, 8, 9, mode, 0);
                opt.sampler = sampler;
                const Film avx2 = render_with(d, opt);
                opt.baseline_isa = true;
                const Film base = render_with(d, opt);
                INFO(path.filename().string()
                     << " with " << name_of(mode) << ", " << name_of(sampler));
                CHECK(avx2.pixels() == base.pixels());
                ++compared;
            }
    }
    CHECK(compared >= 80);
}

TEST_CASE("features: with caustics off, a floor lit only through glass is exactly black") {
    // Light above a closed glass slab; floor and camera below it. Every light path to the floor
    // crosses the glass, so each one is a caustic.
    std::string slab;
    const float x0 = -20, x1 = 20, y0 = 2, y1 = 2.3f, z0 = -20, z1 = 20;
    auto q = [&](Vec3 o, Vec3 u, Vec3 v) {
        slab += R"(, { "type": "quad", "origin": [)" + std::to_string(o.x) + "," +
                std::to_string(o.y) + "," + std::to_string(o.z) + R"(], "u": [)" +
                std::to_string(u.x) + "," + std::to_string(u.y) + "," + std::to_string(u.z) +
                R"(], "v": [)" + std::to_string(v.x) + "," + std::to_string(v.y) + "," +
                std::to_string(v.z) + R"(], "material": "glass" })";
    };
    // Six faces with outward normals (u x v points out).
    q({x0, y0, z0}, {0, 0, z1 - z0}, {x1 - x0, 0, 0});  // bottom, normal -y
    q({x0, y1, z0}, {x1 - x0, 0, 0}, {0, 0, z1 - z0});  // top, normal +y
    q({x0, y0, z0}, {x1 - x0, 0, 0}, {0, y1 - y0, 0});  // back, normal -z
    q({x0, y0, z1}, {0, y1 - y0, 0}, {x1 - x0, 0, 0});  // front, normal +z
    q({x0, y0, z0}, {0, y1 - y0, 0}, {0, 0, z1 - z0});  // left, normal -x
    q({x1, y0, z0}, {0, 0, z1 - z0}, {0, y1 - y0, 0});  // right, normal +x
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 1.5, 0.01], "look_at": [0, 0, 0], "fov": 40 },
      "materials": { "floor": { "type": "lambertian", "albedo": [0.8, 0.8, 0.8] }, "glass": { "type": "dielectric", "ior": 1.5 },
                     "light": { "type": "emissive", "emission": [50, 50, 50] } },
      "objects": [ { "type": "quad", "origin": [-20, 0, -20], "u": [0, 0, 40], "v": [40, 0, 0], "material": "floor" },
                   { "type": "sphere", "center": [0, 6, 0], "radius": 0.5, "material": "light" })" +
                                      slab + "] }");
    for (Integrator mode : {Integrator::Bsdf, Integrator::Nee, Integrator::Mis}) {
        RenderOptions opt = nt_test::options(16, 16, 64, 12, 2, mode, 0);
        double on = mean_luminance(render_with(d, opt));
        opt.effects.caustics = false;
        double off = mean_luminance(render_with(d, opt));
        INFO(name_of(mode) << ": caustics on " << on << ", off " << off);
        CHECK(off == 0.0);
        if (mode != Integrator::Nee) CHECK(on > 0.01);  // nee cannot find a caustic through glass
    }
}

TEST_CASE(
    "features: indirect off leaves exactly direct light (furnace: E + aE instead of E/(1-a))") {
    SceneDesc d = nt_test::furnace_scene();
    for (Integrator mode : {Integrator::Bsdf, Integrator::Nee, Integrator::Mis}) {
        RenderOptions opt = nt_test::options(8, 8, 256, 100, 4, mode, 0);
        opt.effects.indirect = false;
        double se = 0;
        double m = mean_luminance(render_with(d, opt), &se);
        INFO(name_of(mode) << ": " << m << " +- " << se);
        CHECK(std::abs(m - 1.5) < 5 * se + 1e-6);  // 5 sigma over 3 tests
    }
}

TEST_CASE(
    "features: a mirror sphere in a uniform environment returns it, max_specular_depth 0 removes "
    "it") {
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 10 },
      "background": { "type": "constant", "color": [0.7, 0.7, 0.7] },
      "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 1, "material": { "type": "metal", "albedo": [1, 1, 1] } } ] })");
    RenderOptions opt = nt_test::options(8, 8, 4, 16, 1, Integrator::Mis, 0);
    Film f = render_with(d, opt);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) CHECK(f.mean(x, y).x == doctest::Approx(0.7f).epsilon(1e-5));
    opt.effects.max_specular_depth = 0;
    CHECK(mean_luminance(render_with(d, opt)) == 0.0);
}
