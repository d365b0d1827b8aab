#!/usr/bin/env python3
"""Writes scenes/pbr_sweep.json: the glTF PBR material on a grid of spheres, roughness 0 to 1
left to right and metallic 0 to 1 front to back (a gold-coloured base), then a row of its
extensions (clearcoat, thin and refracting transmission, specular tint, emission), on a grey
floor under an area light and a sky gradient:  python3 scripts/gen_pbr_sweep.py"""

from scene_writer import write_scene

steps = [0.0, 0.25, 0.5, 0.75, 1.0]
xs = [-2.0, -1.0, 0.0, 1.0, 2.0]
base = [0.95, 0.65, 0.3]
objects = [
    {"type": "quad", "name": "floor", "origin": [-20, 0, -20], "u": [0, 0, 40], "v": [40, 0, 0], "material": "floor"},
    {"type": "quad", "name": "light", "origin": [-2, 6, -2], "u": [4, 0, 0], "v": [0, 0, 4], "material": "light"},
]
for zi, metallic in enumerate(steps):
    for x, roughness in zip(xs, steps):
        objects.append({"type": "sphere", "center": [x, 0.4, 1.5 - zi], "radius": 0.4,
                        "material": {"type": "pbr", "base_color": base, "metallic": metallic, "roughness": roughness}})
extras = [
    {"type": "pbr", "base_color": [0.6, 0.05, 0.05], "metallic": 0.0, "roughness": 0.6, "clearcoat": 1.0, "clearcoat_roughness": 0.05},
    {"type": "pbr", "base_color": [0.9, 0.9, 0.9], "metallic": 0.0, "roughness": 0.1, "transmission": 1.0, "thin_walled": True},
    {"type": "pbr", "base_color": [0.9, 1.0, 0.9], "metallic": 0.0, "roughness": 0.05, "transmission": 1.0, "thin_walled": False,
     "attenuation_color": [0.4, 0.8, 0.5], "attenuation_distance": 0.5},
    {"type": "pbr", "base_color": [0.1, 0.2, 0.6], "metallic": 0.0, "roughness": 0.3, "specular_color": [1.0, 0.3, 2.0]},
    {"type": "pbr", "base_color": [0.2, 0.2, 0.2], "metallic": 0.0, "roughness": 0.5, "emission": [4.0, 2.0, 0.6]},
]
for x, m in zip(xs, extras):
    objects.append({"type": "sphere", "center": [x, 0.4, -4.0], "radius": 0.4, "material": m})
scene = {
    "$schema": "../schemas/scene.schema.json",
    "version": 1,
    "render": {"width": 640, "height": 560, "spp": 128, "max_depth": 16, "seed": 4, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 5.0, 6.5], "look_at": [0, 0.2, -1.2], "up": [0, 1, 0], "fov": 42},
    "background": {"type": "gradient", "horizon": [0.6, 0.6, 0.65], "zenith": [0.15, 0.25, 0.5]},
    "materials": {
        "floor": {"type": "lambertian", "albedo": [0.45, 0.45, 0.45]},
        "light": {"type": "emissive", "emission": [4, 4, 4]},
    },
    "objects": objects,
}
out = write_scene("pbr_sweep", scene)
print(f"wrote {out} with {len(objects)} objects")
