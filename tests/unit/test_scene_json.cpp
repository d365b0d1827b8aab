// Scene parsing: the contract scene, every tests/data/bad file, transforms and references.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/json_reader.h"
#include "ntraycer/scene/scene_validate.h"
#include "test_util.h"

using namespace ntraycer;
namespace fs = std::filesystem;

TEST_CASE("scene_json: the contract scene parses with the values written in it") {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/cornell.json"));
    CHECK(d.render.width == 512);
    CHECK(d.render.height == 512);
    CHECK(d.render.spp == 64);
    CHECK(d.render.max_depth == 16);
    CHECK(d.render.seed == 7);
    CHECK(d.render.integrator == Integrator::Mis);
    CHECK(d.camera.fov == doctest::Approx(40));
    CHECK(d.objects.size() == 9);
    CHECK(d.materials.size() == 6);
    auto find = [&](const std::string& name) -> const Material& {
        for (const auto& m : d.materials)
            if (m.name == name) return m.material;
        FAIL("no material " << name);
        return d.materials[0].material;
    };
    CHECK(std::get<Emissive>(find("light")).radiance == Color(15.f));
    CHECK(std::get<Metal>(find("steel")).fuzz == doctest::Approx(0.05));
    CHECK(std::get<Dielectric>(find("glass")).ior == doctest::Approx(1.5));
    RenderScene s = RenderScene::build(d);
    CHECK(s.quads.size() == 6);
    CHECK(s.spheres.size() == 2);
    CHECK(s.triangle_count == 1);
    REQUIRE(s.lights.size() == 1);
    CHECK(s.lights[0].area == doctest::Approx(130.0 * 105.0));
}

TEST_CASE("scene_json: every tests/data/bad file fails with its expected message") {
    int files =
        nt_test::check_expected_failures(nt_test::src_path("tests/data/bad"),
                                         [](const std::string& f) { return parse_scene_file(f); });
    CHECK(files >= 20);
}

TEST_CASE("scene_json: the JSON counting pass counts values, containers, members and keys") {
    const std::string text =
        R"({"a": [1, "s", {"k": true}], "long key of twenty chars": null, "e": {}})";
    const JsonShape s = scan_json(text.data(), text.size(), "t.json");
    CHECK(s.values == 8);  // root, array, 1, "s", {"k"}, true, null, {}
    CHECK(s.arrays == 1);
    CHECK(s.objects == 3);
    CHECK(s.members == 4);             // a, k, the long key, e
    CHECK(s.strings == 1);             // keys are not string values
    CHECK(s.long_string_bytes == 25);  // the long key and its opening quote
    CHECK(s.text_bytes == double(text.size()));
    const std::string deep = std::string(300, '[') + std::string(300, ']');
    CHECK_THROWS_WITH_AS(scan_json(deep.data(), deep.size(), "d.json"),
                         doctest::Contains("d.json:1:257: JSON nested more than 256 levels"),
                         SceneError);
}

TEST_CASE("scene_json: a missing file is an IoError naming it") {
    CHECK_THROWS_WITH_AS(
        load_scene_file("no/such/scene.json"),
        doctest::Contains("no/such/scene.json: cannot read scene file: no such file"), IoError);
}

static const char* kHead =
    R"({ "version": 1, "camera": { "type": "pinhole", "position": [0, 0, 5], "look_at": [0, 0, 0] },
  "materials": { "w": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] } }, "objects": [ )";

TEST_CASE("scene_json: transforms compose scale, then rotate X/Y/Z, then translate") {
    SceneDesc d = nt_test::scene_from(
        std::string(kHead) +
        R"({ "type": "triangle", "vertices": [[1,0,0],[0,1,0],[0,0,1]], "material": "w",
        "transform": { "scale": 2, "rotate": [0, 0, 90], "translate": [10, 0, 0] } } ] })");
    RenderScene s = RenderScene::build(d);
    REQUIRE(s.triangle_count == 1);
    // (1,0,0) -> scale 2 -> (2,0,0) -> rotZ 90 -> (0,2,0) -> +10x -> (10,2,0)
    CHECK(s.triangle(0).p0.x == doctest::Approx(10.f));
    CHECK(s.triangle(0).p0.y == doctest::Approx(2.f));
    CHECK(s.triangle(0).p0.z == doctest::Approx(0.f).epsilon(1e-5));
}

TEST_CASE("scene_json: a row-major matrix transform moves spheres and scales their radius") {
    SceneDesc d =
        nt_test::scene_from(std::string(kHead) +
                            R"({ "type": "sphere", "center": [0,0,0], "radius": 1, "material": "w",
        "transform": { "matrix": [3,0,0,1, 0,3,0,2, 0,0,3,3, 0,0,0,1] } } ] })");
    RenderScene s = RenderScene::build(d);
    REQUIRE(s.spheres.size() == 1);
    CHECK(s.spheres[0].center == Vec3(1, 2, 3));
    CHECK(s.spheres[0].radius == doctest::Approx(3.f));
}

TEST_CASE("scene_json: inline materials, meshes, gradient background and thin lens") {
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "thin_lens", "position": [0, 0, 5], "look_at": [0, 0, 0], "aperture": 0.1, "focus_distance": 5 },
      "background": { "type": "gradient", "horizon": [1, 1, 1], "zenith": [0.2, 0.4, 1] },
      "objects": [ { "type": "mesh", "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "indices": [0,1,2, 0,2,3],
                     "material": { "type": "emissive", "emission": [2, 2, 2], "two_sided": true } } ] })");
    CHECK(d.camera.thin_lens);
    CHECK(d.camera.aperture == doctest::Approx(0.1));
    CHECK(d.background.gradient);
    REQUIRE(d.materials.size() == 1);
    RenderScene s = RenderScene::build(d);
    CHECK(s.triangle_count == 2);
    CHECK(s.lights.size() == 2);
    CHECK(s.background_radiance(Vec3(0, 1, 0)) == Vec3(0.2f, 0.4f, 1.f));
    CHECK(s.background_radiance(Vec3(1, -1, 0)) == Vec3(1.f));
}

TEST_CASE("scene_json: did-you-mean suggests only plausible keys") {
    CHECK(closest_match("radus", {"radius", "center"}) == "radius");
    CHECK(closest_match("xyzzy", {"radius", "center"}).empty());
    CHECK(edit_distance("kitten", "sitting") == 3);
}

TEST_CASE(
    "scene_validate: a loaded scene's indices, counts and numbers are checked before flattening") {
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 5], "look_at": [0, 0, 0] },
      "materials": { "w": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] } },
      "objects": [ { "type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "w" } ] })");
    CHECK_NOTHROW(validate_scene(d));
    auto problems = [&](SceneDesc bad) -> std::string {
        try {
            validate_scene(bad);
        } catch (const SceneError& e) {
            return e.what();
        }
        return "";
    };
    SceneDesc m = d;
    m.objects[0].material = 7;
    CHECK(problems(m).find("its material index 7 is not below 1") != std::string::npos);
    SceneDesc r = d;
    std::get<SphereShape>(r.objects[0].shape).radius = std::nanf("");
    CHECK(problems(r).find("radius is not a positive finite number") != std::string::npos);
    SceneDesc t = d;
    t.objects[0].transform[3][0] = INFINITY;
    CHECK(problems(t).find("its transform is not finite") != std::string::npos);
    SceneDesc tex = d;
    std::get<Lambertian>(tex.materials[0].material).texture = 2;
    CHECK(problems(tex).find("material \"w\" names texture 2 of 0") != std::string::npos);
    // A mesh: an index past the vertices, normals that do not match, a NaN position; all three
    // reported at once, each naming the object.
    SceneDesc mesh = d;
    auto data = std::make_shared<MeshData>();
    data->positions = {Vec3(0.f), Vec3(1.f, 0.f, 0.f), Vec3(0.f, std::nanf(""), 0.f)};
    data->normals = {Vec3(0.f, 0.f, 1.f)};
    data->indices = {0, 1, 3};
    mesh.objects[0].shape = MeshShape{data};
    const std::string p = problems(mesh);
    CHECK(p.find("/objects/0: a vertex index (3) is not below the vertex count 3") !=
          std::string::npos);
    CHECK(p.find("the mesh has 1 normals for 3 vertices") != std::string::npos);
    CHECK(p.find("a vertex position is not finite") != std::string::npos);
    SceneDesc empty = d;
    empty.objects.clear();
    CHECK(problems(empty).find("the scene has no geometry") != std::string::npos);
}
