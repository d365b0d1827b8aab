// Textures: the sRGB decode, bilinear and nearest lookups, the three wrap modes far outside
// [0, 1], the mip pyramid and lookups between its levels, and the level of detail a ray's
// footprint selects on a mesh, with texture transforms.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>

#include "ntraycer/io/image_output.h"
#include "ntraycer/material/texture.h"
#include "ntraycer/scene/render_scene.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

/// A w x h grey texture whose texel (x, y) holds x + 10 y (linear floats).
Texture ramp(int w, int h) {
    std::vector<float> px(size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) px[size_t(y * w + x)] = float(x + 10 * y);
    return texture_from_float(px.data(), w, h, 1, "ramp");
}

/// The lookup at the centre of texel (x, y) of level 0.
Vec2 centre(const Texture& t, float x, float y) {
    return Vec2((x + 0.5f) / float(t.width), (y + 0.5f) / float(t.height));
}

}  // namespace

TEST_CASE("texture: the sRGB encoder at known points, and decode(encode(x)) = x") {
    // IEC 61966-2-1: 12.92 x up to 0.0031308, then 1.055 x^(1/2.4) - 0.055.
    CHECK(srgb_encode(0.f) == 0.f);
    CHECK(srgb_encode(1.f) == doctest::Approx(1.f).epsilon(1e-6));
    CHECK(srgb_encode(0.002f) == doctest::Approx(0.02584f).epsilon(1e-5));
    CHECK(srgb_encode(0.0031308f) == doctest::Approx(0.040449936f).epsilon(1e-4));
    CHECK(srgb_encode(0.18f) == doctest::Approx(0.46135613f).epsilon(1e-5));  // mid grey
    CHECK(srgb_encode(0.5f) == doctest::Approx(0.73535698f).epsilon(1e-5));
    CHECK(srgb_encode(0.9f) == doctest::Approx(0.95468748f).epsilon(1e-5));
    CHECK(srgb_encode(-1.f) == 0.f);  // clamped
    CHECK(srgb_encode(4.f) == doctest::Approx(1.f).epsilon(1e-6));
    // 8-bit codes of an image written as PNG (write_image rounds 255 x encode)
    CHECK(std::lround(255.f * srgb_encode(0.5f)) == 188);
    CHECK(std::lround(255.f * srgb_encode(0.18f)) == 118);
    for (int i = 0; i <= 1000; ++i) {
        const float x = float(i) / 1000.f;
        INFO("x = " << x);
        CHECK(srgb_to_linear(srgb_encode(x)) == doctest::Approx(x).epsilon(2e-5).scale(1e-6));
    }
}

TEST_CASE("texture: 8-bit colour decodes the sRGB curve, alpha and data stay linear") {
    const unsigned char px[4] = {128, 255, 0, 128};
    const Texture c = texture_from_8bit(px, 1, 1, 4, true, "srgb");
    const Vec4 v = c.lookup(Vec2(0.5f));
    CHECK(v.x == doctest::Approx(srgb_to_linear(128.f / 255.f)).epsilon(1e-6));
    CHECK(v.x == doctest::Approx(0.2158605).epsilon(1e-5));  // the sRGB curve at 128/255
    CHECK(v.y == 1.f);
    CHECK(v.w == doctest::Approx(128.f / 255.f));  // alpha is linear
    CHECK(c.has_alpha);
    const Texture d = texture_from_8bit(px, 1, 1, 4, false, "data");
    CHECK(d.lookup(Vec2(0.5f)).x == doctest::Approx(128.f / 255.f));
    const unsigned char grey[1] = {51};
    const Texture g = texture_from_8bit(grey, 1, 1, 1, false, "grey");
    CHECK(!g.has_alpha);
    CHECK(g.lookup(Vec2(0.5f)) == Vec4(0.2f, 0.2f, 0.2f, 1.f));
}

TEST_CASE("texture: bilinear between texel centres, nearest when magnifying with NEAREST") {
    Texture t = ramp(4, 4);
    CHECK(t.lookup(centre(t, 1, 2)).x == doctest::Approx(21.f));
    // Halfway between texels (1, 2) and (2, 2), and between rows 2 and 3.
    CHECK(t.lookup(centre(t, 1.5f, 2)).x == doctest::Approx(21.5f));
    CHECK(t.lookup(centre(t, 1, 2.25f)).x == doctest::Approx(23.5f));
    t.nearest = true;
    CHECK(t.lookup(centre(t, 1.4f, 2)).x == 21.f);
    CHECK(t.lookup(centre(t, 1.6f, 2)).x == 22.f);
}

TEST_CASE("texture: repeat, mirror and clamp far outside [0, 1]") {
    Texture t = ramp(4, 4);
    t.nearest = true;
    const Vec2 c = centre(t, 1, 1);  // texel (1, 1) = 11
    // Repeat: a whole number of widths away is the same texel.
    CHECK(t.lookup(c + Vec2(3.f, -7.f)).x == 11.f);
    CHECK(t.lookup(c + Vec2(1e6f, 0.f)).x == 11.f);
    // Mirror: one width to the right reads the texture flipped: texel 4 - 1 - 1 = 2.
    t.wrap_s = Wrap::Mirror;
    CHECK(t.lookup(c + Vec2(1.f, 0.f)).x == 12.f);
    CHECK(t.lookup(c + Vec2(2.f, 0.f)).x == 11.f);
    CHECK(t.lookup(c + Vec2(-1.f, 0.f)).x == 12.f);
    // Clamp: everything to the right of the texture reads its last column, however far.
    t.wrap_s = Wrap::Clamp;
    for (float du : {1.f, 1.5f, 2.5f, 100.f, 1e9f}) {
        INFO("u + " << du);
        CHECK(t.lookup(c + Vec2(du, 0.f)).x == 13.f);
        CHECK(t.lookup(c - Vec2(du, 0.f)).x == 10.f);
    }
}

TEST_CASE("texture: the mip pyramid box-filters in linear values, and lod blends its levels") {
    Texture t = ramp(8, 8);
    REQUIRE(t.levels.size() == 4);  // 8, 4, 2, 1
    CHECK(t.levels[1].width == 4);
    CHECK(t.levels[3].width == 1);
    // Level 1's texel (1, 1) is the mean of level 0's (2..3, 2..3): (22 + 23 + 32 + 33) / 4.
    CHECK(t.texel(1, 1, 1).x == doctest::Approx(27.5f));
    // The top level is the mean of all: 3.5 + 35.
    CHECK(t.texel(3, 0, 0).x == doctest::Approx(38.5f));
    CHECK(t.mean.x == doctest::Approx(38.5f));
    const Vec2 uv(0.3f, 0.6f);
    const float l0 = t.lookup(uv, 0.f).x, l1 = t.lookup(uv, 1.f).x;
    CHECK(t.lookup(uv, 0.25f).x == doctest::Approx(0.75f * l0 + 0.25f * l1));
    CHECK(t.lookup(uv, 10.f).x == doctest::Approx(38.5f));
    CHECK(t.lookup(uv, -3.f).x == doctest::Approx(l0));
    t.mipmaps = false;  // a sampler whose minification names no mipmaps
    CHECK(t.lookup(uv, 2.f).x == doctest::Approx(l0));
    // An odd size: 5 -> 2 -> 1; the last texel of level 1 takes level 0's last three columns,
    // so the top level is the mean of all 5 x 3 texels (no column or row dropped).
    Texture odd = ramp(5, 3);
    REQUIRE(odd.levels.size() == 3);
    CHECK(odd.levels[1].width == 2);
    CHECK(odd.texel(1, 1, 0).x == doctest::Approx((2 + 3 + 4 + 12 + 13 + 14 + 22 + 23 + 24) / 9.f));
    CHECK(odd.mean.x == doctest::Approx(12.f));  // 2 + 10 x 1
    // sRGB bytes average in linear values: black and white make linear 0.5, not sRGB 0.5.
    const unsigned char bw[6] = {0, 0, 0, 255, 255, 255};
    const Texture s = texture_from_8bit(bw, 2, 1, 3, true, "bw");
    CHECK(s.texel(1, 0, 0).x == doctest::Approx(0.5f).epsilon(0.01));
}

TEST_CASE("texture: a mesh lookup's level of detail follows the ray's footprint in texels") {
    // A 2 x 2 m quad of two triangles whose uvs cover [0, 1]^2 once, with a 64 x 64 texture:
    // 32 texels per metre. A footprint of 1/8 m covers 4 texels: lod 2.
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0] },
      "materials": { "tex": { "type": "pbr", "metallic": 0 } },
      "objects": [ { "type": "sphere", "center": [0, 0, 10], "radius": 0.1, "material": "tex" } ] })");
    std::vector<float> px(64 * 64);
    for (size_t i = 0; i < px.size(); ++i) px[i] = float(i % 7);
    d.textures.push_back(std::make_shared<Texture>(texture_from_float(px.data(), 64, 64, 1, "t")));
    PbrTextures tx;
    tx.base_color.texture = 0;
    d.pbr_textures.push_back(tx);
    std::get<Pbr>(d.materials.at(0).material).textures = 0;
    auto mesh = std::make_shared<MeshData>();
    mesh->positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    mesh->uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    mesh->indices = {0, 1, 2, 0, 2, 3};
    ObjectDesc o;
    o.shape = MeshShape{mesh};
    d.objects.push_back(o);
    const RenderScene s = RenderScene::build(d);
    Ray r{Vec3(0.3f, 0.2f, 3.f), Vec3(0.f, 0.f, -1.f)};
    Hit h;
    REQUIRE(s.intersect(r, h));
    SurfacePoint sp = s.surface(h, r);
    const SurfaceAttributes a = s.attributes(sp);
    CHECK(a.uv0.x == doctest::Approx(0.65f));
    CHECK(a.uv0.y == doctest::Approx(0.4f));
    const Texture& t = *s.textures[0];
    sp.footprint = 0.125f;
    CHECK(s.texture_value(tx.base_color, sp, a).x == doctest::Approx(t.lookup(a.uv0, 2.f).x));
    CHECK(s.texture_value(tx.base_color, sp, a, false).x == doctest::Approx(t.lookup(a.uv0).x));
    // A transform (KHR_texture_transform's matrix): u' = 2u + 0.1, v' = v.
    TextureBinding b = tx.base_color;
    b.transformed = true;
    const float m[6] = {2.f, 0.f, 0.1f, 0.f, 1.f, 0.f};
    std::copy(m, m + 6, b.m);
    const Vec2 uv = RenderScene::binding_uv(b, a);
    CHECK(uv.x == doctest::Approx(1.4f));
    CHECK(uv.y == doctest::Approx(0.4f));
}
