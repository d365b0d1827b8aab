#pragma once
/// The load step: model files referenced by a scene are imported (each file once) and merged
/// into its SceneDesc; a model file given on its own becomes a scene with its camera or an
/// automatic framing camera.
#include <string>

#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// True for .gltf, .glb and .obj paths.
bool is_model_file(const std::string& path);
/// A scene that shows one model file: its first camera, or an automatic one after loading.
SceneDesc scene_for_model_file(const std::string& path);
/// Imports every ExternalRef of desc and merges objects, materials, textures and cameras.
/// Throws SceneError naming the scene object and the file's place.
/// Model, buffer and image files larger than max_file_bytes are refused.
void load_external_files(SceneDesc& desc, double max_file_bytes = 1e18);
/// FNV-1a hash over the bytes of every input file of a loaded scene (the scene file, model
/// files, buffers, images, .mtl): parts and checkpoints of a changed asset do not match.
uint64_t scene_inputs_hash(const SceneDesc& desc);
/// Settings of a scene load.
struct LoadOptions {
    double max_file_bytes = 1e18;  ///< refuse model, buffer and image files larger than this
};
/// Where a load's time went.
struct LoadTimings {
    double parse_seconds = 0;  ///< reading and parsing the scene file (or wrapping a model file)
    double load_seconds = 0;   ///< importing the model files it references
};
/// The one way every command reads a scene: parse (JSON) or wrap (model file), load the model
/// files, validate (scene_validate.h). The result is ready to flatten. Throws SceneError or
/// IoError naming the file.
SceneDesc load_scene_file(const std::string& path, const LoadOptions& opt = {},
                          LoadTimings* timings = nullptr);

}  // namespace ntraycer
