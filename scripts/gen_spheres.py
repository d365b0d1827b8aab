#!/usr/bin/env python3
"""Writes scenes/spheres.json: the final scene of "Ray Tracing in One Weekend" (a large ground
sphere and about 480 small random spheres of the three non-emissive materials under a sky
gradient), generated with a fixed seed so the file is reproducible:  python3 scripts/gen_spheres.py"""
import math
import random

from scene_writer import write_scene

rng = random.Random(20240611)
r = lambda lo=0.0, hi=1.0: lo + (hi - lo) * rng.random()
q = lambda x: round(x, 4)

objects = [{"type": "sphere", "center": [0, -1000, 0], "radius": 1000, "material": "ground"}]
for a in range(-11, 11):
    for b in range(-11, 11):
        choose = r()
        center = [a + 0.9 * r(), 0.2, b + 0.9 * r()]
        if math.dist(center, [4, 0.2, 0]) <= 0.9:
            continue
        if choose < 0.8:
            mat = {"type": "lambertian", "albedo": [q(r() * r()) for _ in range(3)]}
        elif choose < 0.95:
            mat = {"type": "metal", "albedo": [q(r(0.5, 1)) for _ in range(3)], "fuzz": q(r(0, 0.5))}
        else:
            mat = {"type": "dielectric", "ior": 1.5}
        objects.append({"type": "sphere", "center": [q(c) for c in center], "radius": 0.2, "material": mat})
objects += [
    {"type": "sphere", "center": [0, 1, 0], "radius": 1.0, "material": "glass"},
    {"type": "sphere", "center": [-4, 1, 0], "radius": 1.0, "material": "brown"},
    {"type": "sphere", "center": [4, 1, 0], "radius": 1.0, "material": "mirror"},
]
scene = {
    "$schema": "../schemas/scene.schema.json",
    "version": 1,
    "render": {"width": 640, "height": 360, "spp": 64, "max_depth": 16, "seed": 1, "integrator": "mis"},
    "camera": {"type": "thin_lens", "position": [13, 2, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 20,
               "aperture": 0.05, "focus_distance": 10},
    "background": {"type": "gradient", "horizon": [1, 1, 1], "zenith": [0.5, 0.7, 1.0]},
    "materials": {
        "ground": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]},
        "glass": {"type": "dielectric", "ior": 1.5},
        "brown": {"type": "lambertian", "albedo": [0.4, 0.2, 0.1]},
        "mirror": {"type": "metal", "albedo": [0.7, 0.6, 0.5], "fuzz": 0.0},
    },
    "objects": objects,
}
out = write_scene("spheres", scene)
print(f"wrote {out} with {len(objects)} spheres")
