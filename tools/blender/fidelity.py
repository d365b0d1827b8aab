"""How close ntraycer's image of a glTF model is to what a Blender user sees: each model is
imported with Blender's own glTF importer (default options), framed by a camera placed here,
lit by a uniform white world and rendered by Cycles; the same camera and white sky go into an
ntraycer scene file that places the model, which ntraycer renders. The two are compared over the
model's pixels: those both renderers see covered (Cycles' alpha with a transparent film, and an
ntraycer render of the model as a white emitter under a black sky). Run headless from the
repository root:

    blender -b --factory-startup --python tools/blender/fidelity.py -- \\
        --ntraycer build/ntraycer --out build/fidelity [--size 192] [--spp 128] \\
        [--multiscatter] [--probes] [--models-file tools/blender/fidelity_models.txt] \\
        [MODEL.gltf|glb ...]

Cycles: CPU, no denoising, no adaptive sampling, box filter of width 1, Standard view
transform, no clamping, no glossy filter, caustics on, 14 bounces in every category (ntraycer's
--max-depth 16 counts segments: bounces + 2), transparent bounces 64 (ntraycer passes at most 64
alpha layers); linear EXR. --multiscatter switches every Principled BSDF to Multiscatter GGX
(the glTF BRDF is single-scattering GGX; ntraycer adds multiple-scattering energy to its metal
lobe, which Cycles' default GGX does not have).

Each renderer renders twice with different seeds. Printed per model, and written as a Markdown
table to OUT/fidelity.md with side-by-side images in OUT/images (Cycles | ntraycer | |difference|
x 4, sRGB): the covered pixels' share of the image; the mean of each channel over them, ntraycer
against Cycles in percent; and the share of covered pixels where the two means differ by at most
twice the standard deviation of that difference (estimated from each renderer's two seeds,
pooled over the pixel's 5 x 5 neighbourhood): about 95 % where the two compute the same image.
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import zlib

import numpy as np

np.bool = bool  # Debian's Blender 3.4 glTF importer uses np.bool, which numpy 1.24 removed

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--ntraycer", required=True)
ap.add_argument("--out", required=True)
ap.add_argument("--size", type=int, default=192)
ap.add_argument("--spp", type=int, default=128)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--multiscatter", action="store_true")
ap.add_argument("--probes", action="store_true",
                help="also compare spheres of a white pbr material at metallic 0 and 1, roughness "
                     "0.2, 0.5 and 1 (glTF files written to OUT/probes), to show where the two "
                     "BRDFs differ by design")
ap.add_argument("--models-file", help="a file naming one model per line (# comments); a model "
                "that is missing is skipped with a message (../shared/assets is not everywhere)")
ap.add_argument("models", nargs="*")
a = ap.parse_args(argv)
if a.models_file:
    with open(a.models_file) as fh:
        for line in fh:
            m = line.split("#")[0].strip()
            if not m:
                continue
            if os.path.isfile(m):
                a.models.append(m)
            else:
                print(f"fidelity: {m}: not found; skipped", flush=True)
out = os.path.abspath(a.out)
os.makedirs(os.path.join(out, "images"), exist_ok=True)


def write_probe(path, metallic, roughness):
    """A unit sphere (64 x 32 quads, smooth normals) of one white pbr material, as .gltf."""
    pos, nrm, idx = [], [], []
    nu, nv = 64, 32
    for j in range(nv + 1):
        th = math.pi * j / nv
        for i in range(nu + 1):
            ph = 2 * math.pi * i / nu
            n = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
            pos += n
            nrm += n
    for j in range(nv):
        for i in range(nu):
            a0, a1 = j * (nu + 1) + i, j * (nu + 1) + i + 1
            b0, b1 = a0 + nu + 1, a1 + nu + 1
            idx += [a0, a1, b0, a1, b1, b0]
    blob = struct.pack(f"<{len(pos)}f", *pos) + struct.pack(f"<{len(nrm)}f", *nrm) + \
        struct.pack(f"<{len(idx)}I", *idx)
    nvert, n3 = len(pos) // 3, len(pos) * 4
    doc = {"asset": {"version": "2.0", "generator": "ntraycer tools/blender/fidelity.py"},
           "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2,
                                       "material": 0}]}],
           "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1],
                                                   "metallicFactor": metallic,
                                                   "roughnessFactor": roughness}}],
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," +
                               __import__("base64").b64encode(blob).decode()}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": n3},
                           {"buffer": 0, "byteOffset": n3, "byteLength": n3},
                           {"buffer": 0, "byteOffset": 2 * n3, "byteLength": len(idx) * 4}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": nvert, "type": "VEC3",
                          "min": [-1, -1, -1], "max": [1, 1, 1]},
                         {"bufferView": 1, "componentType": 5126, "count": nvert, "type": "VEC3"},
                         {"bufferView": 2, "componentType": 5125, "count": len(idx),
                          "type": "SCALAR"}]}
    with open(path, "w") as fh:
        json.dump(doc, fh)


if a.probes:
    os.makedirs(os.path.join(out, "probes"), exist_ok=True)
    for metallic in (0, 1):
        for roughness in (0.2, 0.5, 1.0):
            p = os.path.join(out, "probes", f"probe_m{metallic}_r{roughness:g}.gltf")
            write_probe(p, metallic, roughness)
            a.models.append(p)
exe = os.path.abspath(a.ntraycer)
FOV = 40.0


def setup_cycles(scene):
    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x = r.resolution_y = a.size
    r.resolution_percentage = 100
    r.threads_mode = "FIXED"
    r.threads = a.threads
    r.film_transparent = True
    r.image_settings.file_format = "OPEN_EXR"
    r.image_settings.color_depth = "32"
    r.image_settings.color_mode = "RGBA"
    c = scene.cycles
    c.device = "CPU"
    c.samples = a.spp
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = 14
    c.transparent_max_bounces = 64
    c.volume_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.caustics_reflective = c.caustics_refractive = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0


def frame(scene):
    """A camera that sees the whole model from the front, right and above (glTF's +Z is the
    front, Blender's -Y), in Blender's and in glTF's coordinates."""
    lo, hi = Vector((1e30,) * 3), Vector((-1e30,) * 3)
    for o in scene.objects:
        if o.type != "MESH":
            continue
        for corner in o.bound_box:
            w = o.matrix_world @ Vector(corner)
            lo = Vector(map(min, lo, w))
            hi = Vector(map(max, hi, w))
    centre, radius = (lo + hi) / 2, max((hi - lo).length / 2, 1e-6)
    d_gltf = Vector((0.4, 0.3, 1.0)).normalized()
    d = Vector((d_gltf.x, -d_gltf.z, d_gltf.y))
    pos = centre + d * (1.05 * radius / math.sin(math.radians(FOV) / 2))
    bpy.ops.object.camera_add(location=pos)
    cam = bpy.context.active_object
    cam.rotation_euler = (centre - pos).to_track_quat("-Z", "Y").to_euler()
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(FOV)
    cam.data.clip_start = radius * 1e-3
    cam.data.clip_end = radius * 100
    scene.camera = cam
    to_gltf = lambda v: [v.x, v.z, -v.y]  # noqa: E731
    return to_gltf(pos), to_gltf(centre)


def load_exr(path):
    img = bpy.data.images.load(path, check_existing=False)
    px = np.array(img.pixels[:], dtype=np.float64).reshape(img.size[1], img.size[0], 4)[::-1]
    bpy.data.images.remove(img)
    return px  # rows from the top


def save_png(px, path):
    """Linear RGB (rows from the top) as an 8-bit sRGB PNG."""
    rgb = np.clip(px[..., :3], 0, 1)
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * rgb ** (1 / 2.4) - 0.055)
    b = np.round(srgb * 255).astype(np.uint8)
    h, w = b.shape[:2]
    raw = b"".join(b"\x00" + b[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                 chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def box5(x):
    """Mean over each pixel's 5 x 5 neighbourhood (edges clamped)."""
    p = np.pad(x, ((2, 2), (2, 2)) + ((0, 0),) * (x.ndim - 2), mode="edge")
    s = np.zeros_like(x)
    h, w = x.shape[:2]
    for dy in range(5):
        for dx in range(5):
            s += p[dy:dy + h, dx:dx + w]
    return s / 25


def ntraycer(scene_file, name, seed):
    path = os.path.join(out, name)
    subprocess.run([exe, "render", scene_file, "-o", path, "--seed", str(seed), "-q",
                    "--threads", str(a.threads)], check=True)
    return load_exr(path)


rows = []
for model in a.models:
    model = os.path.abspath(model)
    tag = os.path.splitext(os.path.basename(model))[0]
    if tag in ("scene", "model"):  # Sketchfab's name for every model: its folder's instead
        tag = os.path.basename(os.path.dirname(model))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.import_scene.gltf(filepath=model)
    for o in list(scene.objects):
        if o.type == "CAMERA":
            bpy.data.objects.remove(o)
    if a.multiscatter:
        for m in bpy.data.materials:
            for n in (m.node_tree.nodes if m.node_tree else []):
                if n.type == "BSDF_PRINCIPLED":
                    n.distribution = "MULTI_GGX"
    pos, look = frame(scene)
    world = bpy.data.worlds.new("white")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (1, 1, 1, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    scene.world = world
    setup_cycles(scene)
    cyc = []
    for seed in (1, 2):
        scene.cycles.seed = seed
        scene.render.filepath = os.path.join(out, f"{tag}.cycles{seed}.exr")
        bpy.ops.render.render(write_still=True)
        cyc.append(load_exr(scene.render.filepath))

    base = {"version": 1,
            "render": {"width": a.size, "height": a.size, "spp": a.spp, "max_depth": 16},
            "camera": {"type": "pinhole", "position": pos, "look_at": look, "up": [0, 1, 0],
                       "fov": FOV}}
    lit = dict(base, background={"type": "constant", "color": [1, 1, 1]},
               objects=[{"type": "gltf", "file": model}])
    cover = dict(base, background={"type": "constant", "color": [0, 0, 0]},
                 materials={"cover": {"type": "emissive", "emission": [1, 1, 1],
                                      "two_sided": True}},
                 objects=[{"type": "gltf", "file": model, "material": "cover"}])
    lit_file, cover_file = (os.path.join(out, f"{tag}.{k}.json") for k in ("lit", "cover"))
    for f, s in ((lit_file, lit), (cover_file, cover)):
        with open(f, "w") as fh:
            json.dump(s, fh, indent=1)
    ntr = [ntraycer(lit_file, f"{tag}.ntraycer{seed}.exr", seed) for seed in (1, 2)]
    coverage = ntraycer(cover_file, f"{tag}.cover.exr", 3)[..., 0]

    mask = (cyc[0][..., 3] >= 0.999) & (cyc[1][..., 3] >= 0.999) & (coverage >= 0.999)
    covered = float(mask.mean())
    c_mean, n_mean = (cyc[0][..., :3] + cyc[1][..., :3]) / 2, (ntr[0][..., :3] + ntr[1][..., :3]) / 2
    if mask.sum() == 0:
        rows.append((tag, 0.0, None, None))
        print(f"fidelity: {tag}: no pixel covered in both renders", flush=True)
        continue
    ratio = [100 * (n_mean[..., k][mask].mean() / max(c_mean[..., k][mask].mean(), 1e-12) - 1)
             for k in range(3)]
    # Variance of the difference of the two-seed means: (a1 - a2)^2 / 4 estimates a mean's.
    var = box5(((cyc[0][..., :3] - cyc[1][..., :3]) ** 2 + (ntr[0][..., :3] - ntr[1][..., :3]) ** 2) / 4)
    within = np.abs(n_mean - c_mean) <= 2 * np.sqrt(var) + 1e-6
    within2 = float(within[mask].mean())
    rows.append((tag, covered, ratio, within2))
    diff = np.abs(n_mean - c_mean) * 4
    save_png(np.concatenate([c_mean, n_mean, diff], axis=1), os.path.join(out, "images", f"{tag}.png"))
    print(f"fidelity: {tag}: covered {100 * covered:.0f} %, mean ntraycer vs Cycles R {ratio[0]:+.1f} % "
          f"G {ratio[1]:+.1f} % B {ratio[2]:+.1f} %, within 2 sd {100 * within2:.0f} %", flush=True)

with open(os.path.join(out, "fidelity.md"), "w") as fh:
    fh.write("| model | covered | mean R | mean G | mean B | within 2 sd |\n|---|---|---|---|---|---|\n")
    for tag, covered, ratio, within2 in rows:
        if ratio is None:
            fh.write(f"| {tag} | 0 % | - | - | - | - |\n")
            continue
        fh.write(f"| {tag} | {100 * covered:.0f} % | {ratio[0]:+.1f} % | {ratio[1]:+.1f} % | "
                 f"{ratio[2]:+.1f} % | {100 * within2:.0f} % |\n")
print("fidelity: table in", os.path.join(out, "fidelity.md"))
