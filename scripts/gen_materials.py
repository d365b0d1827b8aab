#!/usr/bin/env python3
"""Writes scenes/materials.json: one sphere per material and parameter value, a row per
material type (Lambertian albedo, metal fuzz, dielectric ior, emissive strength), on a grey
floor under an area light and a sky gradient:  python3 scripts/gen_materials.py"""

from scene_writer import write_scene

xs = [-2.0, -1.0, 0.0, 1.0, 2.0]
rows = {
    1.5: [{"type": "lambertian", "albedo": [a, a, a]} for a in (0.1, 0.3, 0.5, 0.7, 0.9)],
    0.5: [{"type": "metal", "albedo": [0.95, 0.8, 0.55], "fuzz": f} for f in (0.0, 0.05, 0.2, 0.5, 1.0)],
    -0.5: [{"type": "dielectric", "ior": n} for n in (1.0, 1.2, 1.5, 1.9, 2.4)],
    -1.5: [{"type": "emissive", "emission": [e, 0.6 * e, 0.3 * e]} for e in (0.5, 1.0, 2.0, 4.0, 8.0)],
}
objects = [
    {"type": "quad", "name": "floor", "origin": [-20, 0, -20], "u": [0, 0, 40], "v": [40, 0, 0], "material": "floor"},
    {"type": "quad", "name": "light", "origin": [-2, 6, -2], "u": [4, 0, 0], "v": [0, 0, 4], "material": "light"},
]
for z, mats in rows.items():
    for x, m in zip(xs, mats):
        objects.append({"type": "sphere", "center": [x, 0.4, z], "radius": 0.4, "material": m})
scene = {
    "$schema": "../schemas/scene.schema.json",
    "version": 1,
    "render": {"width": 640, "height": 480, "spp": 128, "max_depth": 16, "seed": 2, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 4.2, 6.5], "look_at": [0, 0.2, 0], "up": [0, 1, 0], "fov": 38},
    "background": {"type": "gradient", "horizon": [0.6, 0.6, 0.65], "zenith": [0.15, 0.25, 0.5]},
    "materials": {
        "floor": {"type": "lambertian", "albedo": [0.45, 0.45, 0.45]},
        "light": {"type": "emissive", "emission": [4, 4, 4]},
    },
    "objects": objects,
}
out = write_scene("materials", scene)
print(f"wrote {out} with {len(objects)} objects")
