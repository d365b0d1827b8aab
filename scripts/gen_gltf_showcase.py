#!/usr/bin/env python3
"""Writes two small glTF models made here, with their textures, and the scenes that show them:

  scenes/models/bricks.gltf   a rounded block of bricks: base colour, metallic-roughness and
                              normal textures (the normal map from the same height field, so
                              the mortar lines are grooves), TANGENT left out so that ntraycer
                              generates tangents, a glossy pbr material
  scenes/models/fern.gltf     a plant of 120 leaf cards: one RGBA leaf texture whose alpha is the
                              leaf's outline, alphaMode MASK, double-sided
  scenes/textured.json        the bricks under a lamp, on a floor, with the default sky
  scenes/foliage.json         the fern in front of a sunlit wall

    python3 scripts/gen_gltf_showcase.py

Everything is procedural (numpy, zlib), so the output is the same on every machine."""
import base64
import json
import math
import pathlib
import struct
import zlib

import numpy as np

root = pathlib.Path(__file__).resolve().parent.parent
models = root / "scenes/models"
models.mkdir(parents=True, exist_ok=True)


def png(pixels):
    """uint8 array (h, w, channels 3 or 4) as PNG bytes."""
    h, w, c = pixels.shape
    raw = b"".join(b"\x00" + pixels[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6 if c == 4 else 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def gltf(path, positions, normals, uvs, indices, material, images, textures, nodes=None):
    """One mesh of one primitive with POSITION, NORMAL, TEXCOORD_0 and u32 indices."""
    pos = np.asarray(positions, np.float32)
    blob = pos.tobytes() + np.asarray(normals, np.float32).tobytes() + \
        np.asarray(uvs, np.float32).tobytes() + np.asarray(indices, np.uint32).tobytes()
    n = len(pos)
    views, off = [], 0
    for size in (12 * n, 12 * n, 8 * n, 4 * len(indices)):
        views.append({"buffer": 0, "byteOffset": off, "byteLength": size})
        off += size
    doc = {
        "asset": {"version": "2.0", "generator": "ntraycer scripts/gen_gltf_showcase.py"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes or [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                    "indices": 3, "material": 0}]}],
        "materials": [material],
        "textures": textures, "images": images, "samplers": [{}],
        "buffers": [{"byteLength": len(blob), "uri": path.stem + ".bin"}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": len(indices), "type": "SCALAR"}],
    }
    path.with_suffix(".bin").write_bytes(blob)
    path.write_text(json.dumps(doc, indent=1) + "\n")


# ---- bricks -------------------------------------------------------------------------------------
S = 256
v, u = np.mgrid[0:S, 0:S] / S
rows, cols = 8, 4
row = np.floor(v * rows)
x = u * cols + 0.5 * (row % 2)  # every other row offset by half a brick
fx, fy = x - np.floor(x), v * rows - row
edge = np.minimum(np.minimum(fx, 1 - fx) * 4 / cols * rows, np.minimum(fy, 1 - fy))  # in row units
height = np.clip(edge / 0.08, 0, 1)  # 0 in the mortar, 1 on the brick
brick_id = (np.floor(x) * 7 + row * 13) % 5
rng = np.random.default_rng(7)
grain = rng.random((S, S)) * 0.08
colour = np.stack([0.55 + 0.06 * brick_id / 5 + grain, 0.22 + 0.03 * brick_id / 5 + grain / 2,
                   0.16 + grain / 2], axis=-1)
mortar = np.array([0.62, 0.6, 0.56])
colour = np.where(height[..., None] > 0.5, colour, mortar)
# sRGB-encode the linear colour.
srgb = np.where(colour <= 0.0031308, 12.92 * colour, 1.055 * colour ** (1 / 2.4) - 0.055)
# Normal map from the height field (+X right, +Y up the image: glTF's convention).
hx = (np.roll(height, -1, 1) - np.roll(height, 1, 1)) * S / 2 / 40
hy = (np.roll(height, -1, 0) - np.roll(height, 1, 0)) * S / 2 / 40
nrm = np.stack([-hx, hy, np.ones_like(hx)], axis=-1)
nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
# Metallic-roughness: B metal 0, G roughness (bricks rough, mortar rougher).
mr = np.stack([np.zeros_like(height), 0.55 + 0.4 * (1 - height), np.zeros_like(height)], axis=-1)
for name, img in (("bricks_color.png", srgb), ("bricks_normal.png", nrm * 0.5 + 0.5),
                  ("bricks_mr.png", mr)):
    (models / name).write_bytes(png(np.round(np.clip(img, 0, 1) * 255).astype(np.uint8)))

# A box with rounded vertical edges, 2 x 1.2 x 1, uvs wrapping around it (4 bricks per unit).
pos, nor, uv, idx = [], [], [], []
W, H, D, R, seg = 2.0, 1.2, 1.0, 0.15, 6
# The outline in the xz plane: four straight sides joined by quarter circles.
outline = []
for corner, (cx, cz, a0) in enumerate([(W / 2 - R, D / 2 - R, 0), (-W / 2 + R, D / 2 - R, 90),
                                       (-W / 2 + R, -D / 2 + R, 180), (W / 2 - R, -D / 2 + R, 270)]):
    for k in range(seg + 1):
        a = math.radians(a0 + 90 * k / seg)
        outline.append((cx + R * math.cos(a), cz + R * math.sin(a), math.cos(a), math.sin(a)))
outline.append(outline[0])
length = [0.0]
for p0, p1 in zip(outline, outline[1:]):
    length.append(length[-1] + math.hypot(p1[0] - p0[0], p1[1] - p0[1]))
for (x0, z0, nx, nz), s in zip(outline, length):
    for y, t in ((0.0, 0.0), (H, 1.0)):
        pos.append((x0, y, z0))
        nor.append((nx, 0.0, nz))
        uv.append((s / 2.0, (1 - t) * H / 2.0 * rows / rows))
for k in range(len(outline) - 1):
    a, b = 2 * k, 2 * k + 2
    idx += [a, b, a + 1, b, b + 1, a + 1]
# The top: a fan from the centre, uvs from x and z.
top0 = len(pos)
pos.append((0.0, H, 0.0)); nor.append((0, 1, 0)); uv.append((0.5, 0.5))
for (x0, z0, _, _) in outline:
    pos.append((x0, H, z0)); nor.append((0, 1, 0)); uv.append((0.5 + x0 / 2, 0.5 + z0 / 2))
for k in range(len(outline) - 1):
    idx += [top0, top0 + 2 + k, top0 + 1 + k]
gltf(models / "bricks.gltf", pos, nor, uv, idx,
     {"name": "bricks", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                 "metallicRoughnessTexture": {"index": 1}},
      "normalTexture": {"index": 2, "scale": 1.0}},
     [{"uri": "bricks_color.png"}, {"uri": "bricks_mr.png"}, {"uri": "bricks_normal.png"}],
     [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}, {"source": 2, "sampler": 0}])

# ---- fern ---------------------------------------------------------------------------------------
L = 128
v, u = np.mgrid[0:L, 0:L] / L
# A leaf along v: width 0.45 sin(pi v), with a midrib and lobes.
half = 0.45 * np.sin(np.pi * v) * (0.75 + 0.25 * np.cos(v * 40))
inside = np.abs(u - 0.5) < half
green = np.stack([0.10 + 0.1 * v, 0.35 + 0.25 * (1 - v), 0.06 + 0 * v], axis=-1)
rib = np.abs(u - 0.5) < 0.015
green = np.where(rib[..., None], np.array([0.35, 0.45, 0.15]), green)
gs = np.where(green <= 0.0031308, 12.92 * green, 1.055 * green ** (1 / 2.4) - 0.055)
leaf = np.concatenate([gs, inside[..., None].astype(float)], axis=-1)
(models / "fern_leaf.png").write_bytes(png(np.round(leaf * 255).astype(np.uint8)))
pos, nor, uv, idx = [], [], [], []
rng = np.random.default_rng(3)
for k in range(120):
    yaw = rng.uniform(0, 2 * math.pi)
    tilt = rng.uniform(0.3, 1.1)  # from vertical
    length = rng.uniform(0.5, 0.9)
    width = 0.35 * length
    base = np.array([rng.normal(0, 0.05), rng.uniform(0, 0.15), rng.normal(0, 0.05)])
    up = np.array([math.sin(tilt) * math.cos(yaw), math.cos(tilt), math.sin(tilt) * math.sin(yaw)])
    side = np.cross(up, [0, 1, 0])
    side = side / (np.linalg.norm(side) + 1e-9)
    n = np.cross(side, up)
    n = n / np.linalg.norm(n)
    b0 = len(pos)
    for (su, sv) in ((0, 0), (1, 0), (1, 1), (0, 1)):
        p = base + (su - 0.5) * width * side + sv * length * up
        pos.append(tuple(p)); nor.append(tuple(n)); uv.append((su, 1 - sv))
    idx += [b0, b0 + 1, b0 + 2, b0, b0 + 2, b0 + 3]
gltf(models / "fern.gltf", pos, nor, uv, idx,
     {"name": "fern leaf", "alphaMode": "MASK", "alphaCutoff": 0.5, "doubleSided": True,
      "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0,
                               "roughnessFactor": 0.6}},
     [{"uri": "fern_leaf.png"}], [{"source": 0, "sampler": 0}])

# ---- scenes -------------------------------------------------------------------------------------
def scene(name, doc):
    (root / "scenes" / name).write_text(json.dumps(doc, indent=2) + "\n")


scene("textured.json", {
    "$schema": "../schemas/scene.schema.json", "version": 1,
    "render": {"width": 640, "height": 400, "spp": 128},
    "camera": {"type": "pinhole", "position": [2.2, 1.6, 2.8], "look_at": [0, 0.55, 0], "fov": 38},
    "background": {"type": "gradient", "horizon": [0.9, 0.9, 0.95], "zenith": [0.35, 0.5, 0.8]},
    "materials": {"floor": {"type": "pbr", "base_color": [0.5, 0.5, 0.5], "metallic": 0, "roughness": 0.7},
                  "lamp": {"type": "emissive", "emission": [6, 5.4, 4.6]}},
    "objects": [
        {"type": "quad", "origin": [-6, 0, -6], "u": [0, 0, 12], "v": [12, 0, 0], "material": "floor"},
        {"type": "quad", "origin": [1.0, 3.0, 0.0], "u": [1.0, 0, 0], "v": [0, 0, 1.0], "material": "lamp"},
        {"type": "gltf", "name": "procedural bricks: base colour, roughness and normal maps",
         "file": "models/bricks.gltf"}]})
scene("foliage.json", {
    "$schema": "../schemas/scene.schema.json", "version": 1,
    "render": {"width": 480, "height": 480, "spp": 128},
    "camera": {"type": "pinhole", "position": [0.0, 0.55, 2.2], "look_at": [0, 0.45, 0], "fov": 40},
    "background": {"type": "gradient", "horizon": [0.9, 0.9, 0.95], "zenith": [0.35, 0.5, 0.8]},
    "materials": {"wall": {"type": "pbr", "base_color": [0.8, 0.78, 0.72], "metallic": 0, "roughness": 0.9},
                  "sun": {"type": "emissive", "emission": [120, 110, 95]}},
    "objects": [
        {"type": "quad", "origin": [-3, 0, -1], "u": [6, 0, 0], "v": [0, 3, 0], "material": "wall"},
        {"type": "quad", "origin": [-3, 0, -1], "u": [0, 0, 5], "v": [6, 0, 0], "material": "wall"},
        {"type": "sphere", "center": [2.5, 3.5, 3.0], "radius": 0.3, "material": "sun"},
        {"type": "gltf", "name": "procedural fern: alpha-masked leaf cards", "file": "models/fern.gltf"}]})
print("wrote", sorted(p.name for p in models.iterdir()), "scenes/textured.json scenes/foliage.json")
