#pragma once
/// Importing external model files (glTF 2.0, OBJ/MTL) into scene objects, with a report of
/// what each file contained and what was mapped, approximated or ignored.
#include <memory>
#include <string>
#include <vector>

#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Settings for an import.
struct ImportOptions {
    float light_radius =
        0.05f;  ///< radius of the emissive sphere that stands in for a punctual light
    double max_file_bytes = 1e18;  ///< refuse model, buffer and image files larger than this
};

/// What an import found and did, for `ntraycer inspect` and the render summary.
struct ImportReport {
    std::string file;                     ///< the file
    size_t meshes = 0;                    ///< distinct meshes
    size_t primitives = 0;                ///< glTF primitives / OBJ material groups
    size_t triangles = 0;                 ///< triangles (one instance of each mesh)
    size_t quads = 0;                     ///< quads (OBJ planar quads)
    size_t instances = 0;                 ///< mesh instances placed by the node hierarchy
    size_t cameras = 0;                   ///< cameras found
    size_t lights = 0;                    ///< punctual lights converted to emissive spheres
    std::vector<std::string> materials;   ///< "name -> type (details)" per material
    std::vector<std::string> extensions;  ///< "name: honoured|approximated|ignored (why)"
    /// Other features of the file and what became of them, "what: honoured|approximated|
    /// ignored|rendered in the bind pose ... (why)": vertex colours, skins, morph targets,
    /// animations, texture transforms, polygons.
    std::vector<std::string> features;
    std::vector<std::string> warnings;  ///< non-fatal problems
    std::vector<std::string> files;     ///< every file read: the model, buffers, images, .mtl
    /// One line: counts and warning count.
    std::string summary() const;
    /// The whole report, several lines.
    std::string full() const;
};

/// A camera found in a file.
struct ImportedCamera {
    std::string name;           ///< node or camera name
    CameraDesc camera;          ///< world-space camera (file coordinates)
    float aspect = 0.f;         ///< aspect ratio stored in the file, 0 if none
    bool orthographic = false;  ///< orthographic cameras cannot be used
};

/// The contents of one model file, in the file's own coordinates.
struct ImportedModel {
    std::vector<ObjectDesc> objects;      ///< material indices refer to `materials`
    std::vector<MaterialDesc> materials;  ///< texture indices refer to `textures`
    std::vector<std::shared_ptr<const Texture>> textures;  ///< decoded textures
    std::vector<PbrTextures> pbr_textures;  ///< texture bindings of Pbr materials (into textures)
    std::vector<ImportedCamera> cameras;    ///< cameras in node order
    ImportReport report;                    ///< what happened
};

/// A number with 4 significant digits, for reports.
std::string format_number(double x);

/// Loads a .gltf or .glb file. Throws SceneError naming the file and the glTF path.
ImportedModel load_gltf(const std::string& path, const ImportOptions& opt = {});
/// Loads an .obj file (and its .mtl). Throws SceneError naming the file and line.
ImportedModel load_obj(const std::string& path, const ImportOptions& opt = {});
/// Loads by extension (.gltf, .glb, .obj). Throws SceneError.
ImportedModel load_model(const std::string& path, const ImportOptions& opt = {});

}  // namespace ntraycer
