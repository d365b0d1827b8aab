// Integrator: the furnace test, thread-count determinism, and agreement of the three
// strategies on the contract scene, each with stated confidence; a textured sphere's lookups.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>

#include "ntraycer/core/sampler.h"
#include "ntraycer/material/texture.h"
#include "ntraycer/render/renderer.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

Film render_desc(const SceneDesc& d, RenderOptions opt) {
    RenderScene s = RenderScene::build(d);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    return render(s, cam, opt, st);
}

}  // namespace

TEST_CASE("render: furnace - inside an emitting sphere of albedo a every pixel sees E/(1-a)") {
    // Closed sphere, diffuse albedo a = 0.5, emission E = 1 on both sides: L = E / (1 - a) = 2.
    SceneDesc d = nt_test::furnace_scene();
    for (Integrator mode : {Integrator::Bsdf, Integrator::Nee, Integrator::Mis}) {
        RenderOptions opt = nt_test::options(8, 8, 512, 200, 3, mode, 0);
        Film f = render_desc(d, opt);
        int outside = 0;
        double worst = 0;
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                double m = f.mean(x, y).x, se = std::sqrt(f.variance_of_mean(x, y, 0));
                // 5 sigma per pixel: with 64 pixels x 3 strategies, family-wise p < 1e-4.
                if (std::abs(m - 2.0) > 5 * se + 1e-6) ++outside;
                worst = std::max(worst, std::abs(m - 2.0));
            }
        INFO(std::string(name_of(mode)) << ": largest deviation " << worst);
        CHECK(outside == 0);
        CHECK(worst < 0.2);
    }
}

TEST_CASE("render: the image is bit-identical for 1 and 2 threads and changes with the seed") {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/cornell.json"));
    RenderOptions opt = nt_test::options(40, 32, 8, 8, 5, Integrator::Mis, 1);
    std::vector<float> one = render_desc(d, opt).pixels();
    opt.threads = 2;
    std::vector<float> two = render_desc(d, opt).pixels();
    CHECK(one == two);
    opt.seed = 6;
    CHECK(render_desc(d, opt).pixels() != two);
}

namespace {

/// bsdf, nee and mis render the scene to the same mean in every channel (4.5 sigma, 9
/// comparisons: family-wise false-failure probability < 1e-4), with the power to see a 10 %
/// error, and mis is never noisier than both single strategies.
void check_strategies_agree(const SceneDesc& d, int spp) {
    const int w = 24, h = 24;
    struct Est {
        double mean[3], var[3];
    };
    std::vector<Est> est;
    for (Integrator mode : {Integrator::Bsdf, Integrator::Nee, Integrator::Mis}) {
        RenderOptions opt = nt_test::options(w, h, spp, 16, 11, mode, 0);
        Film f = render_desc(d, opt);
        Est e{};
        for (int c = 0; c < 3; ++c) {
            double s = 0, v = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    s += f.mean(x, y)[c];
                    v += f.variance_of_mean(x, y, c);
                }
            e.mean[c] = s / (w * h);
            e.var[c] = v / (double(w * h) * (w * h));
        }
        est.push_back(e);
    }
    const char* names[] = {"bsdf", "nee", "mis"};
    for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
            for (int c = 0; c < 3; ++c) {
                double diff = est[a].mean[c] - est[b].mean[c];
                double se = std::sqrt(est[a].var[c] + est[b].var[c]);
                INFO(std::string(names[a])
                     << " vs " << std::string(names[b]) << " channel " << c << ": "
                     << est[a].mean[c] << " vs " << est[b].mean[c] << " (se " << se << ")");
                CHECK(std::abs(diff) < 4.5 * se);
                CHECK(se < 0.02 * est[a].mean[c]);  // the test has the power to see a 10% error
            }
    CHECK(est[2].var[1] <= std::max(est[0].var[1], est[1].var[1]));
}

}  // namespace

TEST_CASE("render: bsdf, nee and mis converge to the same mean on the contract scene") {
    check_strategies_agree(load_scene_file(nt_test::src_path("scenes/cornell.json")), 1024);
}

/// A closed 2 x 2 x 2 box of rough pbr walls, open towards the camera, lit by a ceiling lamp,
/// holding `objects` (JSON object entries, comma-separated).
static std::string lit_box_scene(const std::string& objects) {
    return R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 1, 3.2], "look_at": [0, 1, 0], "fov": 50 },
      "materials": {
        "wall": { "type": "pbr", "base_color": [0.7, 0.7, 0.7], "metallic": 0, "roughness": 0.9 },
        "lamp": { "type": "emissive", "emission": [4, 4, 4] } },
      "objects": [
        { "type": "quad", "origin": [-1, 0, -1], "u": [2, 0, 0], "v": [0, 0, 2], "material": "wall" },
        { "type": "quad", "origin": [-1, 2, -1], "u": [0, 0, 2], "v": [2, 0, 0], "material": "wall" },
        { "type": "quad", "origin": [-1, 0, -1], "u": [0, 2, 0], "v": [2, 0, 0], "material": "wall" },
        { "type": "quad", "origin": [-1, 0, -1], "u": [0, 0, 2], "v": [0, 2, 0], "material": "wall" },
        { "type": "quad", "origin": [1, 0, -1], "u": [0, 2, 0], "v": [0, 0, 2], "material": "wall" },
        { "type": "quad", "origin": [-0.6, 1.99, -0.6], "u": [1.2, 0, 0], "v": [0, 0, 1.2], "material": "lamp" },
)" + objects +
           " ] }";
}

TEST_CASE("render: bsdf, nee and mis converge to the same mean on pbr materials") {
    // A closed box lit by a ceiling lamp, holding pbr spheres whose lobes light sampling and
    // BSDF sampling both reach: rough metal, a coated dielectric, thin and refracting
    // transmission (the light seen through them), a tinted specular.
    SceneDesc d = nt_test::scene_from(lit_box_scene(R"(
        { "type": "sphere", "center": [-0.5, 0.35, -0.3], "radius": 0.3,
          "material": { "type": "pbr", "base_color": [0.9, 0.6, 0.3], "metallic": 1, "roughness": 0.4 } },
        { "type": "sphere", "center": [0.2, 0.35, 0.2], "radius": 0.3,
          "material": { "type": "pbr", "base_color": [0.2, 0.4, 0.8], "metallic": 0, "roughness": 0.5,
                        "clearcoat": 1, "clearcoat_roughness": 0.3, "specular_color": [1, 0.5, 1] } },
        { "type": "sphere", "center": [0.55, 1.2, -0.4], "radius": 0.3,
          "material": { "type": "pbr", "base_color": [0.9, 0.9, 0.9], "metallic": 0, "roughness": 0.4,
                        "transmission": 1 } },
        { "type": "sphere", "center": [-0.45, 1.2, 0.1], "radius": 0.3,
          "material": { "type": "pbr", "base_color": [0.9, 1, 0.9], "metallic": 0, "roughness": 0.5,
                        "transmission": 0.9, "thin_walled": false, "attenuation_color": [0.5, 0.9, 0.6],
                        "attenuation_distance": 0.5 } })"));
    check_strategies_agree(d, 2048);
}

TEST_CASE("render: an emissive texture's triangles are lights: bsdf, nee and mis agree") {
    // The box of the pbr test, lit only by a ceiling panel of two triangles whose pbr material
    // emits through a 4 x 4 checker texture (bright and dim texels, mip-mapped). The left
    // triangle's uvs lie in the texture's checker half, the right one's in a black column:
    // only the left one is a light, weighed by its texture's mean, its emission evaluated at
    // every light sample.
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 1, 3.2], "look_at": [0, 1, 0], "fov": 50 },
      "materials": {
        "wall": { "type": "pbr", "base_color": [0.7, 0.7, 0.7], "metallic": 0, "roughness": 0.9 },
        "panel": { "type": "pbr", "base_color": [0, 0, 0], "emission": [4, 3, 2] } },
      "objects": [
        { "type": "quad", "origin": [-1, 0, -1], "u": [2, 0, 0], "v": [0, 0, 2], "material": "wall" },
        { "type": "quad", "origin": [-1, 2, -1], "u": [0, 0, 2], "v": [2, 0, 0], "material": "wall" },
        { "type": "quad", "origin": [-1, 0, -1], "u": [0, 2, 0], "v": [2, 0, 0], "material": "wall" },
        { "type": "quad", "origin": [-1, 0, -1], "u": [0, 0, 2], "v": [0, 2, 0], "material": "wall" },
        { "type": "quad", "origin": [1, 0, -1], "u": [0, 2, 0], "v": [0, 0, 2], "material": "wall" },
        { "type": "sphere", "center": [0, 0.4, 0], "radius": 0.4,
          "material": { "type": "pbr", "base_color": [0.8, 0.5, 0.3], "metallic": 0.5, "roughness": 0.4 } } ] })");
    float checker[4 * 4 * 3];
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x)
            for (int c = 0; c < 3; ++c)
                checker[(y * 4 + x) * 3 + c] = x == 3 ? 0.f : ((x + y) % 2 ? 1.f : 0.1f);
    auto tex = std::make_shared<Texture>(texture_from_float(checker, 4, 4, 3, "checker"));
    tex->nearest = true;  // texels unblended: the black column stays black
    tex->wrap_s = tex->wrap_t = Wrap::Clamp;
    d.textures.push_back(tex);
    PbrTextures tx;
    tx.emissive.texture = 0;
    d.pbr_textures.push_back(tx);
    uint32_t panel = 0;
    while (d.materials.at(panel).name != "panel") ++panel;
    std::get<Pbr>(d.materials.at(panel).material).textures = 0;
    // Facing down from y = 1.98: the left triangle over the checker (u < 0.75), the right one
    // over the black column (u > 0.75).
    auto mesh = std::make_shared<MeshData>();
    mesh->positions = {{-0.6f, 1.98f, -0.6f}, {-0.6f, 1.98f, 0.6f}, {0.6f, 1.98f, -0.6f},
                       {0.6f, 1.98f, -0.6f},  {-0.6f, 1.98f, 0.6f}, {0.6f, 1.98f, 0.6f}};
    mesh->uvs = {{0.f, 0.f}, {0.f, 1.f}, {0.74f, 0.f}, {0.76f, 0.f}, {0.76f, 1.f}, {1.f, 1.f}};
    mesh->indices = {0, 2, 1, 3, 5, 4};  // front faces down
    ObjectDesc o;
    o.shape = MeshShape{mesh};
    o.material = panel;
    d.objects.push_back(o);
    const RenderScene s = RenderScene::build(d);
    REQUIRE(s.lights.size() == 1);
    CHECK(s.lights[0].textured);
    // Its weight is the texture's mean over it (between the dim and bright texels' emission).
    CHECK(s.lights[0].emission.x > 4 * 0.1f);
    CHECK(s.lights[0].emission.x < 4 * 1.f);
    check_strategies_agree(d, 2048);
}

TEST_CASE("render: alpha masks, blends, unlit surfaces and culled back faces pass the right rays") {
    // A unit quad at z = 0 seen from z = 2, with the material under test, in front of a
    // second, opaque quad at z = -1.
    auto scene = [](const std::string& material) {
        return RenderScene::build(nt_test::scene_from(R"({ "version": 1,
          "camera": { "type": "pinhole", "position": [0, 0, 2], "look_at": [0, 0, 0] },
          "objects": [
            { "type": "quad", "origin": [-1, -1, 0], "u": [2, 0, 0], "v": [0, 2, 0],
              "material": )" + material + R"( },
            { "type": "quad", "origin": [-1, -1, -1], "u": [2, 0, 0], "v": [0, 2, 0],
              "material": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] } } ] })"));
    };
    // The fraction of n rays from z = 2 toward random points of the quad that pass it.
    auto passing = [](const RenderScene& s, bool camera, bool shadow) {
        IndependentSampler rng(5, 0, 0);
        const int n = 20000;
        int through = 0;
        for (int i = 0; i < n; ++i) {
            const Vec3 target(1.2f * rng.next_float() - 0.6f, 1.2f * rng.next_float() - 0.6f, 0.f);
            Ray r{Vec3(0, 0, 2), target - Vec3(0, 0, 2)};
            if (shadow) {
                r.tmax = 1.25f;  // the segment ends between the quads: only the first can block
                through += !s.occluded_visible(r);
            } else {
                Hit h;
                REQUIRE(s.intersect_visible(r, h, camera));
                through += h.t > 1.01f;  // the far quad (t = 1.5)
            }
        }
        return double(through) / n;
    };
    const RenderScene blend = scene(R"({ "type": "pbr", "alpha": 0.3, "alpha_mode": "blend" })");
    CHECK((blend.see_through && blend.see_through_camera));
    // Binomial, p = 0.7, n = 20000: sd 0.0032; 5 sd (three checks: false failure < 1e-5).
    CHECK(std::abs(passing(blend, true, false) - 0.7) < 0.017);
    CHECK(std::abs(passing(blend, false, false) - 0.7) < 0.017);
    CHECK(std::abs(passing(blend, false, true) - 0.7) < 0.017);
    const RenderScene below =
        scene(R"({ "type": "pbr", "alpha": 0.4, "alpha_mode": "mask", "alpha_cutoff": 0.5 })");
    CHECK(passing(below, true, false) == 1.0);
    CHECK(passing(below, false, true) == 1.0);
    const RenderScene above =
        scene(R"({ "type": "pbr", "alpha": 0.4, "alpha_mode": "mask", "alpha_cutoff": 0.3 })");
    CHECK(passing(above, true, false) == 0.0);
    CHECK(passing(above, false, true) == 0.0);
    // Opaque ignores alpha; unlit stops camera rays only.
    const RenderScene opaque = scene(R"({ "type": "pbr", "alpha": 0.1 })");
    CHECK(!opaque.see_through);
    CHECK(!opaque.see_through_camera);
    CHECK(passing(opaque, true, false) == 0.0);
    const RenderScene unlit = scene(R"({ "type": "pbr", "unlit": true })");
    CHECK(passing(unlit, true, false) == 0.0);
    CHECK(passing(unlit, false, false) == 1.0);
    CHECK(passing(unlit, false, true) == 1.0);
    // A single-sided glTF material (cull_back) hides its back faces from camera rays only: the
    // quad faces +z (u x v), so the camera at z = 2 sees its front, and with u and v swapped its
    // back.
    auto culled = [](bool back) {
        SceneDesc d = nt_test::scene_from(
            std::string(R"({ "version": 1,
          "camera": { "type": "pinhole", "position": [0, 0, 2], "look_at": [0, 0, 0] },
          "objects": [
            { "type": "quad", "origin": [-1, -1, 0], )") +
            (back ? R"("u": [0, 2, 0], "v": [2, 0, 0])" : R"("u": [2, 0, 0], "v": [0, 2, 0])") +
            R"(, "material": { "type": "pbr" } },
            { "type": "quad", "origin": [-1, -1, -1], "u": [2, 0, 0], "v": [0, 2, 0],
              "material": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] } } ] })");
        for (auto& m : d.materials)
            if (auto* p = std::get_if<Pbr>(&m.material)) p->cull_back = true;
        return RenderScene::build(d);
    };
    const RenderScene front = culled(false), back = culled(true);
    CHECK((front.see_through_camera && !front.see_through));
    CHECK(passing(front, true, false) == 0.0);
    CHECK(passing(back, true, false) == 1.0);
    CHECK(passing(back, false, false) == 0.0);
    CHECK(passing(back, false, true) == 0.0);
}

TEST_CASE("render: bsdf, nee and mis agree through an alpha-blended surface") {
    // The box of the pbr test, its lamp behind a blended pane (alpha 0.5): light sampling's
    // shadow rays and BSDF sampling's rays each pass it at random, and both estimate the same
    // light.
    SceneDesc d = nt_test::scene_from(lit_box_scene(R"(
        { "type": "quad", "origin": [-0.8, 1.7, -0.8], "u": [1.6, 0, 0], "v": [0, 0, 1.6],
          "material": { "type": "pbr", "base_color": [0.2, 0.8, 0.3], "roughness": 0.6,
                        "alpha": 0.5, "alpha_mode": "blend", "two_sided": true } })"));
    check_strategies_agree(d, 2048);
}

TEST_CASE(
    "render: a textured sphere reads its texture at the hit normal's longitude and colatitude") {
    // The sphere's texture coordinates are computed only when a texture is looked up
    // (RenderScene::texture_uv): u = 0.5 + atan2(n.z, n.x) / (2 pi), v = acos(n.y) / pi. A 2 x 1
    // texture, red then green, clamped: the hit at +z (u = 0.75, v = 0.5) is on the green texel's
    // centre, the hit at -z (u = 0.25) on the red one's.
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40 },
      "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 1,
        "material": { "type": "lambertian", "albedo": [1, 1, 1] } } ] })");
    const float red_green[6] = {1, 0, 0, 0, 1, 0};
    auto tex = std::make_shared<Texture>(texture_from_float(red_green, 2, 1, 3, "red-green"));
    tex->wrap_s = tex->wrap_t = Wrap::Clamp;
    d.textures.push_back(tex);
    std::get<Lambertian>(d.materials.at(0).material).texture = 0;
    RenderScene s = RenderScene::build(d);
    auto albedo_along = [&](Vec3 o, Vec3 dir) {
        Ray r{o, dir};
        Hit h;
        REQUIRE(s.intersect(r, h));
        const SurfacePoint sp = s.surface(h, r);
        CHECK(sp.sphere_uv);
        return std::get<Lambertian>(s.shading_material(sp)).albedo;
    };
    const Color front = albedo_along(Vec3(0, 0, 5), Vec3(0, 0, -1));
    const Color back = albedo_along(Vec3(0, 0, -5), Vec3(0, 0, 1));
    CHECK(front.x == doctest::Approx(0.f).epsilon(1e-5));
    CHECK(front.y == doctest::Approx(1.f).epsilon(1e-5));
    CHECK(back.x == doctest::Approx(1.f).epsilon(1e-5));
    CHECK(back.y == doctest::Approx(0.f).epsilon(1e-5));
    // Off the axes: the formula itself, at a normal with all three components non-zero.
    SurfacePoint sp;
    sp.sphere_uv = true;
    sp.ng = glm::normalize(Vec3(1, 2, -3));
    const Vec2 uv = RenderScene::texture_uv(sp);
    CHECK(uv.x == doctest::Approx(0.5 + std::atan2(-3.0, 1.0) / (2 * M_PI)).epsilon(1e-6));
    CHECK(uv.y == doctest::Approx(std::acos(2.0 / std::sqrt(14.0)) / M_PI).epsilon(1e-6));
    sp.sphere_uv = false;
    sp.uv = Vec2(0.125f, 0.875f);
    CHECK(RenderScene::texture_uv(sp) == Vec2(0.125f, 0.875f));
}
