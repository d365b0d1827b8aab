// Model import: Blender-exported glTF and OBJ assets (counts, transforms, cameras, material
// mapping), hand-made glTF edge cases, every bad model file, and low-spp renders without NaN.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "ntraycer/core/error.h"
#include "ntraycer/io/import.h"
#include "ntraycer/io/polygon.h"
#include "ntraycer/io/tangents.h"
#include "ntraycer/render/renderer.h"
#include "test_util.h"

using namespace ntraycer;
namespace fs = std::filesystem;

namespace {

const Material& material_named(const ImportedModel& m, const std::string& name) {
    for (const auto& md : m.materials)
        if (md.name == name) return md.material;
    FAIL("no material " << name);
    return m.materials.front().material;
}

size_t triangle_count(const SceneDesc& d) {
    size_t n = 0;
    for (const auto& o : d.objects)
        if (auto* m = std::get_if<MeshShape>(&o.shape)) n += m->data->indices.size() / 3;
    return n;
}

/// Renders a tiny image and returns (bad samples, mean luminance).
std::pair<uint64_t, double> tiny_render(const SceneDesc& d) {
    RenderScene s = RenderScene::build(d);
    RenderOptions opt = nt_test::options(16, 12, 4, 6, 1, Integrator::Mis, 0);
    Camera cam(d.camera, opt.width, opt.height);
    RenderStats st;
    Film f = render(s, cam, opt, st);
    double sum = 0;
    for (int y = 0; y < opt.height; ++y)
        for (int x = 0; x < opt.width; ++x) sum += luminance(f.mean(x, y));
    return {st.bad_samples, sum / (opt.width * opt.height)};
}

/// Whether the import report lists an extension line starting with `line` ("NAME: ...").
bool reports_extension(const ImportedModel& m, const std::string& line) {
    for (const auto& e : m.report.extensions)
        if (e.rfind(line, 0) == 0) return true;
    return false;
}

}  // namespace

TEST_CASE("import: Blender's Cornell box as .glb and .gltf+.bin says what the file says") {
    for (const char* f : {"assets/blender/cornell.glb", "assets/blender/cornell.gltf"}) {
        INFO(f);
        ImportedModel m = load_gltf(nt_test::src_path(f));
        CHECK(m.report.meshes == 7);
        CHECK(m.report.triangles == 24);
        CHECK(m.report.instances == 7);
        REQUIRE(m.cameras.size() == 1);
        CHECK(m.cameras[0].camera.fov == doctest::Approx(40.f).epsilon(1e-4));
        // Blender (0, -10.5, 2.775) z-up is (0, 2.775, 10.5) in glTF's y-up, looking down -Z.
        CHECK(m.cameras[0].camera.position.y == doctest::Approx(2.775f).epsilon(1e-4));
        CHECK(m.cameras[0].camera.position.z == doctest::Approx(10.5f).epsilon(1e-4));
        Vec3 dir = m.cameras[0].camera.look_at - m.cameras[0].camera.position;
        CHECK(dir.z == doctest::Approx(-1.f).epsilon(1e-4));
        const auto& light = std::get<Pbr>(material_named(m, "light"));
        CHECK(light.emissive ==
              Color(15.f));      // emission shader strength 15 via KHR_materials_emissive_strength
        CHECK(light.two_sided);  // doubleSided, like Cycles' emission (both sides)
        const auto& red = std::get<Pbr>(material_named(m, "red"));
        CHECK(red.base_color.x == doctest::Approx(0.65f));
        CHECK(red.metallic == 0.f);
        CHECK(red.roughness == 1.f);
    }
    SceneDesc d = load_scene_file(nt_test::src_path("assets/blender/cornell.glb"));
    auto [bad, mean] = tiny_render(d);
    CHECK(bad == 0);
    CHECK(mean > 0.05);
}

TEST_CASE("import: metal, glass, emission and a point lamp map as documented") {
    ImportedModel m = load_gltf(nt_test::src_path("assets/blender/spheres.glb"));
    const auto& gold = std::get<Pbr>(material_named(m, "gold"));
    CHECK(gold.metallic == 1.f);
    CHECK(gold.roughness == doctest::Approx(0.3f));
    CHECK(gold.base_color.y == doctest::Approx(0.77f).epsilon(1e-3));
    // Blender's glass: transmission 1 without KHR_materials_volume, which glTF calls
    // thin-walled; refracting, as Blender's importer and Cycles render it: smooth clear glass.
    const auto& glass = std::get<Dielectric>(material_named(m, "glass"));
    CHECK(glass.ior == doctest::Approx(1.5f));
    CHECK(std::get<Pbr>(material_named(m, "lamp")).emissive.y ==
          doctest::Approx(2.4f).epsilon(1e-3));
    CHECK(m.report.lights == 1);
    size_t spheres = 0;
    for (const auto& o : m.objects)
        if (auto* s = std::get_if<SphereShape>(&o.shape)) {
            ++spheres;
            CHECK(s->radius == doctest::Approx(0.05f));
            // Blender lamp at (0, -3, 5) z-up -> (0, 5, 3) y-up.
            CHECK(s->center.y == doctest::Approx(5.f).epsilon(1e-4));
            CHECK(s->center.z == doctest::Approx(3.f).epsilon(1e-4));
        }
    CHECK(spheres == 1);
    REQUIRE(m.cameras.size() == 1);
    CHECK(m.cameras[0].aspect == doctest::Approx(1.6f));
    CHECK(m.cameras[0].camera.fov == doctest::Approx(35.f).epsilon(1e-3));
    SceneDesc d = load_scene_file(nt_test::src_path("assets/blender/spheres.glb"));
    CHECK(d.render.width ==
          819);  // a model rendered directly keeps its camera's aspect at 512 high
    CHECK(tiny_render(d).first == 0);
}

TEST_CASE("import: parented transforms compose and a reused mesh is stored once") {
    ImportedModel m = load_gltf(nt_test::src_path("assets/blender/hierarchy.glb"));
    CHECK(m.report.instances == 4);
    CHECK(m.report.meshes == 2);
    std::map<const MeshData*, int> uses;
    for (const auto& o : m.objects)
        if (auto* ms = std::get_if<MeshShape>(&o.shape)) uses[ms->data.get()]++;
    REQUIRE(uses.size() == 2);
    int max_uses = 0;
    for (auto& [_, n] : uses) max_uses = std::max(max_uses, n);
    CHECK(max_uses == 3);  // cube_a, cube_b, cube_c share one mesh
    // cube_c sits at local x = 2 under root (rotated 30 degrees about Blender's z, scaled 2, at z =
    // 1): world (Blender) = (4 cos 30, 4 sin 30, 1) -> glTF (3.464, 1, -2).
    bool found = false;
    for (const auto& o : m.objects) {
        Vec3 c(o.transform * glm::vec4(0, 0, 0, 1));
        if (glm::length(c - Vec3(3.4641f, 1.f, -2.f)) < 1e-3f) found = true;
    }
    CHECK(found);
    // Suzanne is smooth-shaded: the mesh carries normals for shading.
    bool has_normals = false;
    for (const auto& [data, _] : uses) has_normals = has_normals || !data->normals.empty();
    CHECK(has_normals);
    SceneDesc d = load_scene_file(nt_test::src_path("assets/blender/hierarchy.gltf"));
    CHECK(triangle_count(d) == 3 * 12 + 3936);  // three cube instances and Suzanne
    CHECK(tiny_render(d).first == 0);
}

TEST_CASE("import: Blender's OBJ exports: planar quads become Quads, MTL maps as documented") {
    ImportedModel c = load_obj(nt_test::src_path("assets/blender/cornell.obj"));
    CHECK(c.report.quads == 12);  // five walls, the light and six cube faces
    CHECK(c.report.triangles == 0);
    ImportedModel s = load_obj(nt_test::src_path("assets/blender/spheres.obj"));
    // As Blender's importer maps them: illum 3 in a Blender file reads Ka 1 as metallic 1;
    // roughness 1 - sqrt(Ns / 1000); specular mean(Ks) 0.5 -> F0 0.04 (colour 1 at ior 1.5).
    const auto& gold = std::get<Pbr>(material_named(s, "gold"));  // illum 3, Ns 490
    CHECK(gold.metallic == 1.f);
    CHECK(gold.roughness == doctest::Approx(0.3f).epsilon(1e-3));
    CHECK(gold.base_color.y == doctest::Approx(0.77f));
    const auto& floor = std::get<Pbr>(material_named(s, "floor"));  // illum 2, Ns 0
    CHECK(floor.metallic == 0.f);
    CHECK(floor.roughness == 1.f);
    CHECK(floor.specular_color == Color(1.f));
    const auto& lamp = std::get<Pbr>(material_named(s, "lamp"));
    CHECK(lamp.emissive.x == doctest::Approx(4.f));
    for (const char* f : {"assets/blender/cornell.obj", "assets/blender/spheres.obj",
                          "assets/blender/hierarchy.obj"}) {
        INFO(f);
        SceneDesc d = load_scene_file(nt_test::src_path(f));
        CHECK(tiny_render(d).first == 0);
    }
}

TEST_CASE(
    "import: strips, fans, u8/u16 indices, normalized texcoords, data-URI textures, cameras") {
    ImportedModel strip = load_gltf(nt_test::src_path("tests/data/gltf/strip_u8.gltf"));
    REQUIRE(strip.objects.size() == 1);
    const MeshData& sm = *std::get<MeshShape>(strip.objects[0].shape).data;
    REQUIRE(sm.indices.size() == 6);
    // Both strip triangles wind the same way (+Z normals).
    for (int t = 0; t < 2; ++t) {
        Vec3 a = sm.positions[sm.indices[3 * t]], b = sm.positions[sm.indices[3 * t + 1]],
             c = sm.positions[sm.indices[3 * t + 2]];
        CHECK(glm::cross(b - a, c - a).z > 0.f);
    }
    ImportedModel fan = load_gltf(nt_test::src_path("tests/data/gltf/fan_u16_points.gltf"));
    CHECK(fan.report.triangles == 3);
    CHECK(fan.report.warnings.size() == 1);  // the POINTS primitive
    ImportedModel tex = load_gltf(nt_test::src_path("tests/data/gltf/texture_normalized_uv.gltf"));
    REQUIRE(tex.textures.size() == 1);
    const MeshData& tm = *std::get<MeshShape>(tex.objects[0].shape).data;
    REQUIRE(tm.uvs.size() == 3);
    CHECK(tm.uvs[1] == Vec2(1.f, 0.f));
    const Texture& t = *tex.textures[0];
    CHECK(t.wrap_s == Wrap::Clamp);
    // Texel centres: top-left red, bottom-right white; sRGB 255 decodes to linear 1.
    CHECK(Color(t.lookup(Vec2(0.25f, 0.25f))) == Color(1.f, 0.f, 0.f));
    CHECK(Color(t.lookup(Vec2(0.75f, 0.75f))) == Color(1.f));
    CHECK(Color(t.lookup(Vec2(5.f, 0.25f))) == Color(0.f, 1.f, 0.f));  // clamped to the right edge
    const auto& textured = std::get<Pbr>(tex.materials[0].material);
    REQUIRE(textured.textures == 0);
    CHECK(tex.pbr_textures.at(0).base_color.texture == 0);
    ImportedModel cams = load_gltf(nt_test::src_path("tests/data/gltf/cameras.gltf"));
    REQUIRE(cams.cameras.size() == 2);
    CHECK(cams.cameras[0].camera.fov == doctest::Approx(0.5 * 180.0 / M_PI));
    CHECK(cams.cameras[0].aspect == doctest::Approx(2.f));
    CHECK(cams.cameras[1].orthographic);
    CHECK_THROWS_WITH_AS(load_scene_file(nt_test::src_path("tests/data/gltf/ortho_only.gltf")),
                         doctest::Contains("orthographic"), SceneError);
    ImportedModel obj = load_obj(nt_test::src_path("tests/data/gltf/missing_mtl.obj"));
    CHECK(obj.report.quads == 1);
    CHECK(obj.report.triangles == 1);
    CHECK(std::get<Lambertian>(obj.materials[0].material).albedo == Color(0.6f));
    CHECK(!obj.report.warnings.empty());
}

TEST_CASE("import: a sparse accessor replaces the listed elements of its base") {
    ImportedModel m = load_gltf(nt_test::src_path("tests/data/gltf/sparse.gltf"));
    REQUIRE(m.objects.size() == 1);
    const MeshData& md = *std::get<MeshShape>(m.objects[0].shape).data;
    REQUIRE(md.positions.size() == 3);
    CHECK(md.positions[0] == Vec3(0.f));
    CHECK(md.positions[1] == Vec3(2.f, 0.f, 0.f));  // replaced
    CHECK(md.positions[2] == Vec3(0.f, 1.f, 0.f));
}

TEST_CASE("import: KHR_draco_mesh_compression decodes positions, normals, coordinates and faces") {
    // A unit quad encoded by draco_encoder (tools/make_draco_test.py) with 14-bit positions
    // and texture coordinates: each decoded value within 1e-4 of the source's.
    ImportedModel m = load_gltf(nt_test::src_path("tests/data/gltf/draco_quad.gltf"));
    REQUIRE(m.objects.size() == 1);
    const MeshData& md = *std::get<MeshShape>(m.objects[0].shape).data;
    REQUIRE(md.indices.size() == 6);
    REQUIRE(md.positions.size() >= 4);
    REQUIRE(md.normals.size() == md.positions.size());
    REQUIRE(md.uvs.size() == md.positions.size());
    // Every decoded vertex is a corner of the quad whose texture coordinate is its (x, y), with
    // the normal +z; the two triangles cover the quad: area 1.
    double area = 0;
    for (size_t t = 0; t < 2; ++t) {
        const Vec3 a = md.positions[md.indices[3 * t]], b = md.positions[md.indices[3 * t + 1]],
                   c = md.positions[md.indices[3 * t + 2]];
        area += 0.5 * double(glm::length(glm::cross(b - a, c - a)));
    }
    CHECK(area == doctest::Approx(1.0).epsilon(1e-3));
    for (size_t i = 0; i < md.positions.size(); ++i) {
        const Vec3 p = md.positions[i];
        INFO("vertex " << i << ": " << p.x << " " << p.y << " " << p.z);
        CHECK(std::min(std::abs(p.x), std::abs(p.x - 1.f)) < 1e-4f);
        CHECK(std::min(std::abs(p.y), std::abs(p.y - 1.f)) < 1e-4f);
        CHECK(std::abs(p.z) < 1e-4f);
        CHECK(std::abs(md.uvs[i].x - p.x) < 1e-4f);
        CHECK(std::abs(md.uvs[i].y - p.y) < 1e-4f);
        CHECK(md.normals[i].z > 0.999f);
    }
    CHECK(reports_extension(m, "KHR_draco_mesh_compression: honoured"));
}

TEST_CASE("import: EXT_meshopt_compression decodes to the original's vertices") {
    // assets/blender/cornell.glb packed by gltfpack (tools/make_meshopt_test.py), which bakes
    // the node transforms into the vertices: without quantization every world-space triangle
    // corner lies within float rounding of one of the original's, quantized with the
    // octahedral filter within the quantization's error (the box is 5.55 m).
    auto corners = [](const ImportedModel& m) {
        std::vector<Vec3> out;
        for (const auto& o : m.objects)
            if (const auto* s = std::get_if<MeshShape>(&o.shape))
                for (uint32_t i : s->data->indices)
                    out.push_back(Vec3(o.transform * Vec4(s->data->positions[i], 1.f)));
        return out;
    };
    auto farthest = [](const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
        float worst = 0.f;
        for (const Vec3& p : a) {
            float best = 1e30f;
            for (const Vec3& q : b) best = std::min(best, glm::length(p - q));
            worst = std::max(worst, best);
        }
        return worst;
    };
    const auto ref = corners(load_gltf(nt_test::src_path("assets/blender/cornell.glb")));
    const ImportedModel exact = load_gltf(nt_test::src_path("tests/data/gltf/meshopt_cornell.glb"));
    const auto exact_corners = corners(exact);
    const auto packed =
        corners(load_gltf(nt_test::src_path("tests/data/gltf/meshopt_cornell_filtered.glb")));
    REQUIRE(exact_corners.size() == ref.size());
    REQUIRE(packed.size() == ref.size());
    CHECK(farthest(exact_corners, ref) < 1e-5f);
    CHECK(farthest(ref, exact_corners) < 1e-5f);
    const float worst = std::max(farthest(packed, ref), farthest(ref, packed));
    INFO("largest vertex error after quantization " << worst);
    CHECK(worst < 2e-3f);
    CHECK(reports_extension(exact, "EXT_meshopt_compression: honoured"));
}

TEST_CASE("import: KTX2 textures (KHR_texture_basisu) fall back to PNG or are left out, said") {
    ImportedModel fb = load_gltf(nt_test::src_path("tests/data/gltf/basisu_fallback.gltf"));
    CHECK(fb.textures.size() == 1);  // the PNG fallback
    CHECK(reports_extension(fb, "KHR_texture_basisu: KTX2 images not decoded"));
    ImportedModel only = load_gltf(nt_test::src_path("tests/data/gltf/basisu_only.gltf"));
    CHECK(only.textures.empty());
    bool warned = false;
    for (const auto& w : only.report.warnings)
        warned =
            warned || w.find("has only a KTX2 image (KHR_texture_basisu)") != std::string::npos;
    CHECK(warned);
}

TEST_CASE("import: KHR_mesh_quantization reads integer positions, normals and coordinates") {
    // SHORT positions 0 / 1000 (not normalized), BYTE normalized normals, UNSIGNED_SHORT
    // normalized texture coordinates; the node's scale of 0.001 makes the unit triangle.
    ImportedModel m = load_gltf(nt_test::src_path("tests/data/gltf/quantized.gltf"));
    REQUIRE(m.objects.size() == 1);
    const MeshData& md = *std::get<MeshShape>(m.objects[0].shape).data;
    REQUIRE(md.positions.size() == 3);
    CHECK(md.positions[1] == Vec3(1000.f, 0.f, 0.f));
    CHECK(md.positions[2] == Vec3(0.f, 1000.f, 0.f));
    const Vec3 far = Vec3(m.objects[0].transform * Vec4(md.positions[1], 1.f));
    CHECK(far.x == doctest::Approx(1.0));
    REQUIRE(md.normals.size() == 3);
    CHECK(md.normals[0] == Vec3(0.f, 0.f, 1.f));  // 127 / 127
    REQUIRE(md.uvs.size() == 3);
    CHECK(md.uvs[1] == Vec2(1.f, 0.f));  // 65535 / 65535
    CHECK(reports_extension(m, "KHR_mesh_quantization: honoured"));
}

TEST_CASE("import: morph targets are applied at the default weights and reported") {
    ImportedModel m = load_gltf(nt_test::src_path("tests/data/gltf/morph.gltf"));
    REQUIRE(m.objects.size() == 1);
    const MeshData& md = *std::get<MeshShape>(m.objects[0].shape).data;
    CHECK(md.positions[2] == Vec3(0.f, 1.5f, 0.f));  // base (0, 1, 0) + 0.5 x (0, 1, 0)
    CHECK(md.positions[1] == Vec3(1.f, 0.f, 0.f));
    REQUIRE(m.report.features.size() == 2);
    CHECK(m.report.features[0].find("morph targets (1 mesh): rendered at the meshes' default "
                                    "weights") == 0);
    CHECK(m.report.features[1] == "meshes[0]: morph targets at its default weights");
}

TEST_CASE(
    "import: a missing texture is warned and left out and a %-named file is found as written") {
    ImportedModel missing = load_gltf(nt_test::src_path("tests/data/gltf/missing_texture.gltf"));
    CHECK(missing.textures.empty());
    CHECK(std::get<Pbr>(missing.materials.at(0).material).textures < 0);
    REQUIRE(missing.report.warnings.size() == 1);
    CHECK(missing.report.warnings[0].find("images[0] \"nothere.png\" could not be read") !=
          std::string::npos);
    CHECK(missing.report.warnings[0].find("pbrMetallicRoughness.baseColorTexture") !=
          std::string::npos);
    // The URI "tex%20file.png" decodes to "tex file.png", which does not exist; the file is
    // found under the name as written, with a warning that names the escapes.
    ImportedModel named =
        load_gltf(nt_test::src_path("tests/data/gltf/percent_named_texture.gltf"));
    REQUIRE(named.textures.size() == 1);
    CHECK(Color(named.textures[0]->lookup(Vec2(0.25f, 0.25f))) == Color(1.f, 0.f, 0.f));
    REQUIRE(named.report.warnings.size() == 1);
    CHECK(named.report.warnings[0].find("its %-escapes not decoded") != std::string::npos);
}

TEST_CASE("import: MTL maps as Blender maps it and illum 7 is glass only where d says so") {
    ImportedModel m = load_obj(nt_test::src_path("tests/data/obj/mapping.obj"));
    // map_Kd ".\\tex.png": the Windows separator read as a folder separator.
    const auto& textured = std::get<Pbr>(material_named(m, "textured"));
    REQUIRE(textured.textures >= 0);
    CHECK(m.pbr_textures.at(size_t(textured.textures)).base_color.bound());
    CHECK(m.textures.size() == 1);
    // Cinema 4D's illum 7 with Ka 1 1 1 and no d: an opaque glossy dielectric, not glass or
    // metal; specular mean(Ks) 1 -> F0 0.08 (colour 2 at ior 1.5), roughness 1 - sqrt(50/1000).
    const auto& c4d = std::get<Pbr>(material_named(m, "c4d_glass"));
    CHECK(c4d.alpha_mode == AlphaMode::Opaque);
    CHECK(c4d.transmission == 0.f);
    CHECK(c4d.metallic == 0.f);
    CHECK(c4d.specular_color == Color(2.f));
    CHECK(c4d.roughness == doctest::Approx(1.0 - std::sqrt(0.05)).epsilon(1e-5));
    const auto& clear = std::get<Pbr>(material_named(m, "see_through"));
    CHECK(clear.alpha_mode == AlphaMode::Blend);
    CHECK(clear.alpha == doctest::Approx(0.4f));
}

TEST_CASE("import: an OBJ polygon of any size is triangulated and its vertex colours are read") {
    ImportedModel m = load_obj(nt_test::src_path("tests/data/obj/ngon_colors.obj"));
    REQUIRE(m.objects.size() == 1);
    const MeshData& md = *std::get<MeshShape>(m.objects[0].shape).data;
    REQUIRE(md.indices.size() == 18);  // the concave U of 8 vertices: 6 triangles
    double area = 0;
    for (size_t t = 0; t < 6; ++t) {
        const Vec3 a = md.positions[md.indices[3 * t]], b = md.positions[md.indices[3 * t + 1]],
                   c = md.positions[md.indices[3 * t + 2]];
        const Vec3 n = glm::cross(b - a, c - a);
        CHECK(n.z > 0.f);  // the polygon's winding kept
        area += 0.5 * n.z;
    }
    CHECK(area == doctest::Approx(7.0));  // no triangle outside the U, none overlapping
    REQUIRE(md.colors.size() == md.positions.size());
    // Vertex (3, 3): r = g = 1, b = 0.5, read as sRGB.
    for (size_t v = 0; v < md.positions.size(); ++v)
        if (md.positions[v] == Vec3(3.f, 3.f, 0.f)) {
            CHECK(md.colors[v].x == doctest::Approx(1.f));
            CHECK(md.colors[v].z == doctest::Approx(srgb_to_linear(0.5f)));
        }
    CHECK(m.report.full().find("vertex colours") != std::string::npos);
}

TEST_CASE("import: polygon triangulation keeps area and winding, and says where it fans") {
    auto area = [](const std::vector<Vec3>& p, const std::vector<uint32_t>& t) {
        double a = 0;
        for (size_t k = 0; k + 2 < t.size(); k += 3)
            a += 0.5 * glm::cross(p[t[k + 1]] - p[t[k]], p[t[k + 2]] - p[t[k]]).z;
        return a;
    };
    // A five-pointed star (10 vertices, concave), counter-clockwise.
    std::vector<Vec3> star;
    for (int k = 0; k < 10; ++k) {
        const double ang = M_PI / 2 + k * M_PI / 5, r = k % 2 ? 0.4 : 1.0;
        star.emplace_back(float(r * std::cos(ang)), float(r * std::sin(ang)), 0.f);
    }
    double shoelace = 0;
    for (size_t k = 0; k < star.size(); ++k) {
        const Vec3 a = star[k], b = star[(k + 1) % star.size()];
        shoelace += 0.5 * (double(a.x) * b.y - double(b.x) * a.y);
    }
    std::vector<uint32_t> t;
    CHECK(triangulate_polygon(star, t));
    CHECK(t.size() == 3 * 8);
    CHECK(area(star, t) == doctest::Approx(shoelace));
    for (size_t k = 0; k < t.size(); k += 3)
        CHECK(glm::cross(star[t[k + 1]] - star[t[k]], star[t[k + 2]] - star[t[k]]).z > 0.f);
    // Clockwise, in a plane tilted out of z: the same triangles' count, the winding kept.
    std::vector<Vec3> cw(star.rbegin(), star.rend());
    for (Vec3& v : cw) v = Vec3(v.x, v.y * 0.6f, v.y * 0.8f);
    t.clear();
    CHECK(triangulate_polygon(cw, t));
    CHECK(t.size() == 3 * 8);
    // A bow tie crosses itself: no ear-clipping, fanned, and said so.
    const std::vector<Vec3> bow = {{0, 0, 0}, {2, 2, 0}, {2, 0, 0}, {0, 2, 0}};
    t.clear();
    CHECK(triangulate_polygon(bow, t) == false);
    CHECK(t.size() == 6);
    // A convex 1000-gon is fanned.
    std::vector<Vec3> circle;
    for (int k = 0; k < 1000; ++k)
        circle.emplace_back(std::cos(k * 2 * M_PI / 1000), std::sin(k * 2 * M_PI / 1000), 0.f);
    t.clear();
    CHECK(triangulate_polygon(circle, t));
    CHECK(t.size() == 3 * 998);
    CHECK(t[3] == 0);
}

TEST_CASE("import: the report names each skinned mesh, shown in its bind pose") {
    const std::string file =
        nt_test::shared_asset("blender-io/03_skinned_cylinder/03_skinned_cylinder.gltf");
    if (file.empty()) {
        MESSAGE("../shared/assets is absent: skipped");
        return;
    }
    const ImportedModel m = load_gltf(file);
    bool named = false;
    for (const auto& f : m.report.features)
        named = named || f == "meshes[0] \"Cylinder\": skinned, rendered in its bind pose";
    CHECK(named);
}

TEST_CASE("import: generated tangents agree with the TANGENT a file carries") {
    // Khronos' NormalTangentMirrorTest carries TANGENT (mirrored texture coordinates too): the
    // tangents generate_tangents builds from its positions, normals and uvs must agree with it.
    const std::string file =
        nt_test::shared_asset("khronos/NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf");
    if (file.empty()) {
        MESSAGE("../shared/assets is absent: skipped");
        return;
    }
    ImportedModel m = load_gltf(file);
    size_t corners = 0, close = 0, same_sign = 0;
    for (const ObjectDesc& o : m.objects) {
        const MeshData& md = *std::get<MeshShape>(o.shape).data;
        if (md.tangents.empty() || md.uvs.empty() || md.normals.empty()) continue;
        MeshData gen = md;
        gen.tangents.clear();
        generate_tangents(gen, 0);
        REQUIRE(gen.indices.size() == md.indices.size());
        for (size_t k = 0; k < md.indices.size(); ++k) {
            const Vec4 tf = md.tangents[md.indices[k]], tg = gen.tangents[gen.indices[k]];
            const Vec3 n = glm::normalize(md.normals[md.indices[k]]);
            const Vec3 a = glm::normalize(Vec3(tf) - n * glm::dot(n, Vec3(tf)));
            const Vec3 b = glm::normalize(Vec3(tg) - n * glm::dot(n, Vec3(tg)));
            ++corners;
            close += glm::dot(a, b) > std::cos(glm::radians(15.f));
            same_sign += (tf.w < 0.f) == (tg.w < 0.f);
        }
    }
    REQUIRE(corners > 1000);
    INFO(corners << " corners: " << close << " within 15 degrees, " << same_sign
                 << " with the same handedness");
    CHECK(double(close) / double(corners) > 0.95);
    CHECK(double(same_sign) / double(corners) > 0.99);
}

TEST_CASE("import: every tests/data/bad_models file fails with its expected message") {
    int files =
        nt_test::check_expected_failures(nt_test::src_path("tests/data/bad_models"),
                                         [](const std::string& f) { return load_model(f); });
    CHECK(files >= 12);
}

TEST_CASE("import: a JSON scene places a glTF scene and an OBJ mesh, loading each file once") {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/imported.json"));
    CHECK(d.import_summaries.size() == 2);  // cornell.glb is referenced twice but loaded once
    CHECK(d.has_camera);
    CHECK(d.camera.fov == doctest::Approx(40.f).epsilon(1e-4));
    CHECK(tiny_render(d).first == 0);
}
