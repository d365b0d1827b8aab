// `ntraycer plan`: the render plan of a scene (what it calls for and what runs), no rendering.
#include <iostream>

#include "commands.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/render/render_options.h"
#include "ntraycer/scene/features.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer::app {

Subcommand add_plan_command(CLI::App& app) {
    auto path = std::make_shared<std::string>();
    CLI::App* c = app.add_subcommand("plan", "Print the render plan of a scene without rendering");
    c->add_option("file", *path, "Scene (.json) or model (.gltf, .glb, .obj)")->required();
    return {c, [path] {
                SceneDesc desc = load_scene_file(*path);
                RenderScene scene = RenderScene::build(desc);
                const RenderOptions opt = resolve_render_options(desc);
                SceneFeatures f = analyse_scene(scene, desc.camera.position,
                                                desc.camera.thin_lens ? desc.camera.aperture : 0.f);
                std::cout << explain_plan(f, opt.effects, opt.integrator, opt.specialise)
                          << sampling_plan(opt, opt.spp);
                return 0;
            }};
}

}  // namespace ntraycer::app
