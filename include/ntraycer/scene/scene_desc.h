#pragma once
/// SceneDesc: what a scene file says, as plain structs, before flattening.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "ntraycer/core/math.h"
#include "ntraycer/material/material.h"
#include "ntraycer/material/texture.h"
#include "ntraycer/scene/settings.h"

namespace ntraycer {

/// The "camera" block.
struct CameraDesc {
    bool thin_lens = false;        ///< "thin_lens" instead of "pinhole"
    Vec3 position{0.f, 0.f, 1.f};  ///< eye position
    Vec3 look_at{0.f};             ///< point looked at
    Vec3 up{0.f, 1.f, 0.f};        ///< up hint
    float fov = 40.f;              ///< vertical field of view, degrees
    float aperture = 0.f;          ///< lens radius (thin_lens)
    float focus_distance = 0.f;    ///< distance to the plane in focus; 0 = |look_at - position|
};

/// The "background" block: radiance of rays that leave the scene.
struct BackgroundDesc {
    bool gradient = false;          ///< "gradient" instead of "constant"
    Color color{0.f};               ///< constant colour
    Color horizon{1.f};             ///< gradient colour at and below the horizon
    Color zenith{0.5f, 0.7f, 1.f};  ///< gradient colour straight up
};

/// A texture as a material uses it: which texture, which texture coordinates, transformed how
/// (KHR_texture_transform), scaled how (a normal map's scale).
struct TextureBinding {
    int32_t texture = -1;      ///< index into the scene's textures, -1 for none
    uint8_t texcoord = 0;      ///< 0 for the mesh's uvs, 1 for uvs1
    bool transformed = false;  ///< uv' = (m[0] u + m[1] v + m[2], m[3] u + m[4] v + m[5])
    float m[6] = {1.f, 0.f, 0.f, 0.f, 1.f, 0.f};  ///< the transform, row-major 2 x 3
    float scale = 1.f;  ///< normal map scale (x and y of the tangent-space normal)
    bool bound() const { return texture >= 0; }
};

/// The textures of a Pbr material (Pbr::textures indexes a table of these). Channels as glTF
/// defines them: base colour RGBA (sRGB); metallic B and roughness G (linear); normal RGB
/// (tangent space); emissive RGB (sRGB); transmission R; clearcoat R; clearcoat roughness G;
/// specular A; specular colour RGB (sRGB). Three more, which OBJ/MTL files have and glTF does
/// not, are grey images of one value: roughness (R, x the roughness factor), metallic (R) and
/// alpha (its A where the image has one, else R).
struct PbrTextures {
    TextureBinding base_color, metallic_roughness, normal, emissive, transmission, clearcoat,
        clearcoat_roughness, specular, specular_color, roughness, metallic, alpha;
    /// Calls f on every binding (the one list of them).
    template <typename F>
    void for_each(F&& f) {
        for (TextureBinding* b :
             {&base_color, &metallic_roughness, &normal, &emissive, &transmission, &clearcoat,
              &clearcoat_roughness, &specular, &specular_color, &roughness, &metallic, &alpha})
            f(*b);
    }
    template <typename F>
    void for_each(F&& f) const {
        const_cast<PbrTextures*>(this)->for_each([&](TextureBinding& b) { f(std::as_const(b)); });
    }
};

/// A named material (inline materials get a generated name).
struct MaterialDesc {
    std::string name;     ///< key in "materials", or "<inline>"
    std::string pointer;  ///< JSON pointer of its definition
    Material material;    ///< the material
};

/// Geometry of an object, in object space.
struct SphereShape {
    Vec3 center;
    float radius;
};  ///< sphere
struct QuadShape {
    Vec3 origin, u, v;
};  ///< parallelogram
struct TriangleShape {
    Vec3 p0, p1, p2;
};  ///< single triangle
/// Triangle mesh data shared by every object that instances it.
struct MeshData {
    std::vector<Vec3> positions;  ///< vertex positions
    std::vector<Vec3> normals;    ///< per-vertex shading normals (empty or one per position)
    std::vector<Vec2> uvs;        ///< per-vertex texture coordinates (empty or one per position)
    std::vector<Vec2> uvs1;       ///< a second set of texture coordinates (glTF TEXCOORD_1)
    std::vector<Vec4>
        tangents;              ///< per-vertex tangent (xyz) and bitangent sign (w), for normal maps
    std::vector<Vec4> colors;  ///< per-vertex linear RGBA colour (glTF COLOR_0, OBJ v x y z r g b)
    std::vector<uint32_t> indices;  ///< 3 per triangle, each < positions.size()
};
/// Triangle mesh (shared data).
struct MeshShape {
    std::shared_ptr<const MeshData> data;  ///< never null
};
/// Any object shape.
using Shape = std::variant<SphereShape, QuadShape, TriangleShape, MeshShape>;

/// One entry of "objects".
struct ObjectDesc {
    std::string pointer;    ///< JSON pointer, for messages
    Shape shape;            ///< geometry
    Mat4 transform{1.f};    ///< object -> world
    uint32_t material = 0;  ///< index into SceneDesc::materials
};

/// An object that places the contents of a model file (.gltf, .glb, .obj) in the scene.
struct ExternalRef {
    std::string where;           ///< "scene.json:12:5: /objects/3" for messages
    std::string path;            ///< file path, resolved relative to the scene file
    Mat4 transform{1.f};         ///< applied on top of the file's own transforms
    int32_t material = -1;       ///< material override (index into materials), -1 = file's
    bool use_camera = false;     ///< take the scene camera from the file
    float light_radius = 0.05f;  ///< radius of spheres standing in for punctual lights
};

/// Everything a scene file describes.
struct SceneDesc {
    std::string file;                     ///< path it was read from ("" if from a string)
    uint64_t content_hash = 0;            ///< FNV-1a of the file bytes
    RenderSettings render;                ///< render settings
    Effects effects;                      ///< effect switches
    CameraDesc camera;                    ///< camera
    BackgroundDesc background;            ///< background
    std::vector<MaterialDesc> materials;  ///< material table
    std::vector<std::shared_ptr<const Texture>> textures;  ///< textures the materials refer to
    std::vector<PbrTextures>
        pbr_textures;                    ///< the texture bindings of Pbr materials (Pbr::textures)
    std::vector<ObjectDesc> objects;     ///< objects in file order
    std::vector<std::string> warnings;   ///< non-fatal remarks, printable
    std::vector<ExternalRef> externals;  ///< model files to load (resolved by load_external_files)
    bool has_camera = false;             ///< the camera block (or a file camera) defines the view
    bool auto_camera = false;            ///< frame the whole scene automatically after loading
    float camera_aspect = 0.f;           ///< aspect ratio stored with a file camera (0 = none)
    std::vector<std::string> import_summaries;  ///< one line per loaded model file
    std::vector<std::string> import_reports;    ///< full report per loaded model file
    std::vector<std::string> input_files;       ///< every file read: scene, models, buffers, images
};

}  // namespace ntraycer
