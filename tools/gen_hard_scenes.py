#!/usr/bin/env python3
"""Writes the hard-case suite scenes/hard/*.json (what each must satisfy is in
scenes/hard/README.md and is checked by tests/unit/test_hard.cpp):
    python3 tools/gen_hard_scenes.py"""
import copy
import json
import math
import pathlib

root = pathlib.Path(__file__).resolve().parent.parent
out = root / "scenes" / "hard"
out.mkdir(parents=True, exist_ok=True)
SCHEMA = "../../schemas/scene.schema.json"


def write(name, scene):
    scene = {"$schema": SCHEMA, **scene}
    (out / f"{name}.json").write_text(json.dumps(scene, indent=1) + "\n")


# Scale and translation: the contract Cornell box scaled by 1e-4 and 1e4, and moved by 1e5, 1e6.
base = json.loads((root / "scenes" / "cornell.json").read_text())
for name, scale, shift in [("cornell_scale_1e-4", 1e-4, 0.0), ("cornell_scale_1e4", 1e4, 0.0),
                           ("cornell_offset_1e5", 1.0, 1e5), ("cornell_offset_1e6", 1.0, 1e6)]:
    s = copy.deepcopy(base)
    del s["$schema"]
    for o in s["objects"]:
        o["transform"] = {"scale": scale, "translate": [shift, shift, shift]}
    cam = s["camera"]
    cam["position"] = [c * scale + shift for c in cam["position"]]
    cam["look_at"] = [c * scale + shift for c in cam["look_at"]]
    write(name, s)


def sphere_mesh(subdiv, radius, center):
    verts = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    faces = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    for _ in range(subdiv):
        cache, nf = {}, []
        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = [(verts[a][k] + verts[b][k]) / 2 for k in range(3)]
                n = math.sqrt(sum(c * c for c in p))
                verts.append(tuple(c / n for c in p))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        faces = nf
    pos = [[round(center[k] + radius * v[k], 7) for k in range(3)] for v in verts]
    return pos, [i for f in faces for i in f]


pos, idx = sphere_mesh(4, 2.0, (0, 0, 0))  # 2048 triangles, shared vertices
write("leak_inside_mesh", {
    "version": 1,
    "render": {"width": 32, "height": 32, "spp": 16, "max_depth": 8, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0.3, -0.2, 0.1], "look_at": [1, 0.5, -1], "fov": 120},
    "background": {"type": "constant", "color": [10, 10, 10]},
    "objects": [{"type": "mesh", "positions": pos, "indices": idx,
                 "material": {"type": "lambertian", "albedo": [0.8, 0.8, 0.8]}}]})

# The same closed mesh and camera moved 1e5 from the origin: the traversal's slab distances must
# not lose the ray's short distances to cancellation (computed as plane / d - o / d, paths missed
# their exit triangle and the sky leaked into 137 of the 1,024 pixels).
SHIFT = 1e5
write("leak_inside_mesh_far", {
    "version": 1,
    "render": {"width": 32, "height": 32, "spp": 16, "max_depth": 8, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0.3 + SHIFT, -0.2 + SHIFT, 0.1 + SHIFT],
               "look_at": [1 + SHIFT, 0.5 + SHIFT, -1 + SHIFT], "fov": 120},
    "background": {"type": "constant", "color": [10, 10, 10]},
    "objects": [{"type": "mesh", "positions": pos, "indices": idx, "transform": {"translate": [SHIFT, SHIFT, SHIFT]},
                 "material": {"type": "lambertian", "albedo": [0.8, 0.8, 0.8]}}]})

# Shading normals bent at random (up to about 60 degrees off) on the same closed mesh: still no
# light may leak in. And a coarse smooth sphere under the sky: no black facets at the terminator.
import random
rng = random.Random(5)
bent = []
for p in pos:
    n = [c / 2.0 for c in p]
    n = [n[k] + rng.uniform(-0.9, 0.9) for k in range(3)]
    bent.append([round(c, 6) for c in n])
write("leak_shading_normals", {
    "version": 1,
    "render": {"width": 32, "height": 32, "spp": 16, "max_depth": 8, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0.3, -0.2, 0.1], "look_at": [1, 0.5, -1], "fov": 120},
    "background": {"type": "constant", "color": [10, 10, 10]},
    "objects": [{"type": "mesh", "positions": pos, "normals": bent, "indices": idx,
                 "material": {"type": "lambertian", "albedo": [0.8, 0.8, 0.8]}}]})
cpos, cidx = sphere_mesh(1, 1.0, (0, 0, 0))  # 32 triangles: strongly faceted
write("terminator_smooth_mesh", {
    "version": 1,
    "render": {"width": 32, "height": 32, "spp": 32, "max_depth": 4, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 25},
    "background": {"type": "constant", "color": [1, 1, 1]},
    "objects": [{"type": "mesh", "positions": cpos, "normals": [list(v) for v in cpos], "indices": cidx,
                 "material": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}]})

sky = {"type": "constant", "color": [1, 1, 1]}
for name, shift in [("acne_plane_grazing", 0.0), ("acne_plane_far", 1e5)]:
    write(name, {
        "version": 1,
        "render": {"width": 48, "height": 32, "spp": 8, "max_depth": 2, "seed": 1, "integrator": "bsdf"},
        "camera": {"type": "pinhole", "position": [shift, shift + 0.02, shift], "look_at": [shift, shift, shift - 100], "fov": 30},
        "background": sky,
        "objects": [{"type": "quad", "origin": [shift - 1e4, shift, shift - 1e4], "u": [0, 0, 2e4], "v": [2e4, 0, 0],
                     "material": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}]})
write("acne_sphere_large", {
    "version": 1,
    "render": {"width": 32, "height": 32, "spp": 8, "max_depth": 2, "seed": 1, "integrator": "bsdf"},
    "camera": {"type": "pinhole", "position": [0, 0, 1003], "look_at": [0, 0, 0], "fov": 60},
    "background": sky,
    "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1000, "material": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}]})
write("planet_ground", {
    "version": 1,
    "render": {"width": 48, "height": 32, "spp": 8, "max_depth": 2, "seed": 1, "integrator": "bsdf"},
    "camera": {"type": "pinhole", "position": [0, 2, 0], "look_at": [100, 0, 0], "fov": 40},
    "background": sky,
    "objects": [{"type": "sphere", "center": [0, -6.371e6, 0], "radius": 6.371e6, "material": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}]})
write("far_tiny_sphere", {
    "version": 1,
    "render": {"width": 16, "height": 16, "spp": 4, "max_depth": 2, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 0, 1e4], "look_at": [0, 0, 0], "fov": 0.00002},
    "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1e-3, "material": {"type": "emissive", "emission": [3, 3, 3]}}]})

glass = {"type": "dielectric", "ior": 1.5}
write("glass_furnace", {
    "version": 1,
    "render": {"width": 16, "height": 16, "spp": 256, "max_depth": 64, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30},
    "background": sky,
    "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": glass},
                {"type": "sphere", "name": "air bubble inside the glass", "center": [0.2, 0.1, 0.3], "radius": 0.4,
                 "material": {"type": "dielectric", "ior": 0.6666667}}]})
box = []
for o, u, v in [([-1, -1, -1], [0, 2, 0], [2, 0, 0]), ([-1, -1, 1], [2, 0, 0], [0, 2, 0]), ([-1, -1, -1], [0, 0, 2], [0, 2, 0]),
                ([1, -1, -1], [0, 2, 0], [0, 0, 2]), ([-1, -1, -1], [2, 0, 0], [0, 0, 2]), ([-1, 1, -1], [0, 0, 2], [2, 0, 0])]:
    box.append({"type": "quad", "origin": o, "u": u, "v": v, "material": glass,
                "transform": {"scale": [1, 1, 1], "rotate": [0, 1, 0]}})
write("glass_block_grazing", {
    "version": 1,
    "render": {"width": 16, "height": 16, "spp": 256, "max_depth": 64, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0, 1.05, 6], "look_at": [0, 1, 0], "fov": 20},
    "background": sky,
    "objects": box})

floor = {"type": "quad", "origin": [-50, 0, -50], "u": [0, 0, 100], "v": [100, 0, 0],
         "material": {"type": "lambertian", "albedo": [0.6, 0.6, 0.6]}}
cam = {"type": "pinhole", "position": [0, 3, 6], "look_at": [0, 0, 0], "fov": 45}
r = {"width": 12, "height": 12, "spp": 512, "max_depth": 6, "seed": 1, "integrator": "mis"}
write("light_tiny", {"version": 1, "render": r, "camera": cam, "objects": [floor,
      {"type": "quad", "name": "area 1e-8, facing down", "origin": [0, 2, 0], "u": [1e-4, 0, 0], "v": [0, 0, 1e-4],
       "material": {"type": "emissive", "emission": [1e8, 1e8, 1e8]}}]})
write("light_huge", {"version": 1, "render": r, "camera": cam, "objects": [floor,
      {"type": "quad", "name": "10 km wide, facing down", "origin": [-5000, 50, -5000], "u": [1e4, 0, 0], "v": [0, 0, 1e4],
       "material": {"type": "emissive", "emission": [0.5, 0.5, 0.5]}}]})
write("light_edge_on", {"version": 1, "render": r, "camera": cam, "objects": [floor,
      {"type": "quad", "name": "vertical light whose plane contains the camera", "origin": [-1, 0.01, 0], "u": [2, 0, 0], "v": [0, 2, 0],
       "material": {"type": "emissive", "emission": [4, 4, 4], "two_sided": True}}]})
write("light_point_like", {"version": 1, "render": r, "camera": cam, "objects": [floor,
      {"type": "sphere", "name": "radius 1e-3", "center": [0.5, 1.5, 0.2], "radius": 1e-3,
       "material": {"type": "emissive", "emission": [1e6, 1e6, 1e6]}}]})

# Degenerate geometry: zero-area triangles, slivers, duplicate vertices, collinear vertices.
dpos = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0], [0.5, 1e-7, 0], [0, 1, 0], [1, 1, 0]]
didx = [0, 1, 2, 0, 0, 0, 0, 1, 5, 0, 1, 6, 3, 4, 7, 1, 8, 2, 4, 4, 8]
write("degenerate_mesh", {
    "version": 1,
    "render": {"width": 16, "height": 16, "spp": 16, "max_depth": 6, "seed": 1, "integrator": "mis"},
    "camera": {"type": "pinhole", "position": [0.5, 0.5, 3], "look_at": [0.5, 0.5, 0], "fov": 40},
    "background": sky,
    "objects": [{"type": "mesh", "positions": dpos, "indices": didx, "material": {"type": "lambertian", "albedo": [0.7, 0.7, 0.7]}}]})
print("wrote", sorted(p.name for p in out.glob("*.json")))
