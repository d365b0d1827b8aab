// `ntraycer inspect`: the import report of a scene's model files, no rendering.
#include <iostream>

#include "commands.h"
#include "ntraycer/io/scene_load.h"

namespace ntraycer::app {

Subcommand add_inspect_command(CLI::App& app) {
    auto path = std::make_shared<std::string>();
    CLI::App* c = app.add_subcommand("inspect", "Print the import report of a scene or model file");
    c->add_option("file", *path, "Scene (.json) or model (.gltf, .glb, .obj)")->required();
    return {c, [path] {
                SceneDesc desc = load_scene_file(*path);
                for (const auto& r : desc.import_reports) std::cout << r;
                for (const auto& w : desc.warnings) std::cout << w << "\n";
                size_t tris = 0;
                for (const auto& o : desc.objects)
                    if (auto* m = std::get_if<MeshShape>(&o.shape))
                        tris += m->data->indices.size() / 3;
                const CameraDesc& cam = desc.camera;
                std::cout << "scene " << *path << ": " << desc.objects.size() << " objects ("
                          << tris << " mesh triangles), " << desc.materials.size() << " materials, "
                          << desc.textures.size() << " textures; camera at (" << cam.position.x
                          << ", " << cam.position.y << ", " << cam.position.z << ") looking at ("
                          << cam.look_at.x << ", " << cam.look_at.y << ", " << cam.look_at.z
                          << "), fov " << cam.fov << "\n";
                return 0;
            }};
}

}  // namespace ntraycer::app
