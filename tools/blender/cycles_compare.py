"""Renders one scene with Blender's Cycles and with ntraycer at equal settings and prints both
times, the ratio, and each image's error against its own high-spp reference. Run headless:

    blender -b --factory-startup --python tools/blender/cycles_compare.py -- \
        --ntraycer build/ntraycer --out build/cycles [--size 256] [--spp 64] [--ref-spp 1024] \
        [--depth 8] [--threads 2] [--repeats 5]

The scene is a Cornell box built here: Diffuse BSDF walls, an Emission light plane, a Glass BSDF
sphere (IOR 1.5) and a sharp Glossy BSDF mirror sphere. Cycles renders those pure shaders (CPU,
Standard view transform, no denoising, adaptive sampling off, box filter of width 1, no clamping,
no glossy filter, caustics on, max bounces = depth - 2 in every category). For ntraycer the
materials are swapped for their Principled equivalents (what Blender's glTF exporter writes:
base colour, metallic 1 roughness 0, transmission 1 roughness 0, emission), the scene exported
as .glb with its camera, and rendered with --max-depth depth. ntraycer's depth counts path
segments including the last one to a light, Cycles counts bounces: with 0 bounces Cycles still
shades the first hit with direct light (2 segments), so depth = bounces + 2 (checked: the means of
the two references agree within their noise only with this mapping).
The 64-spp (--spp) renders are timed --repeats times, alternating Cycles and ntraycer, so that a
disturbance of this shared machine hits both; the ratio printed is the median of the per-pair
ratios, with their range. Times are wall clock of the whole render: Cycles' bpy.ops.render.render (scene sync, BVH, render)
and ntraycer's process (start-up, load, BVH, render, write). Errors are relMSE (eps 0.01) against
each renderer's own render at --ref-spp with another seed; the two references are also compared
with each other. Cycles' sampling pattern is its default (stratified), ntraycer's is its default
(Sobol); pass --ntraycer-args="--sampler independent" to compare with independent samples.
"""
import argparse
import math
import os
import shlex
import subprocess
import sys
import time

import bpy
import numpy as np
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--ntraycer", required=True)
ap.add_argument("--out", required=True)
ap.add_argument("--size", type=int, default=256)
ap.add_argument("--spp", type=int, default=64)
ap.add_argument("--ref-spp", type=int, default=1024)
ap.add_argument("--depth", type=int, default=8)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--repeats", type=int, default=5, help="timed Cycles/ntraycer pairs at --spp, alternating")
ap.add_argument("--ntraycer-args", default="", help="extra ntraycer render flags, as one string")
a = ap.parse_args(argv)
out = os.path.abspath(a.out)
os.makedirs(out, exist_ok=True)
exe = os.path.abspath(a.ntraycer)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene


def node_material(name, kind, color=(0.8, 0.8, 0.8), strength=1.0):
    """A material whose surface is one pure shader node."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    o = nt.nodes.new("ShaderNodeOutputMaterial")
    n = nt.nodes.new({"diffuse": "ShaderNodeBsdfDiffuse", "glossy": "ShaderNodeBsdfGlossy",
                      "glass": "ShaderNodeBsdfGlass", "emission": "ShaderNodeEmission"}[kind])
    n.inputs["Color"].default_value = (*color, 1.0)
    if kind in ("glossy", "glass"):
        n.inputs["Roughness"].default_value = 0.0
    if kind == "glass":
        n.inputs["IOR"].default_value = 1.5
    if kind == "emission":
        n.inputs["Strength"].default_value = strength
    nt.links.new(n.outputs[0], o.inputs["Surface"])
    return m


def principled(name, kind, color=(0.8, 0.8, 0.8), strength=1.0):
    """The Principled BSDF the glTF exporter understands, equivalent to node_material."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    b = m.node_tree.nodes["Principled BSDF"]
    b.inputs["Base Color"].default_value = (*color, 1.0)
    b.inputs["Roughness"].default_value = 1.0 if kind == "diffuse" else 0.0
    b.inputs["Metallic"].default_value = 1.0 if kind == "glossy" else 0.0
    b.inputs["Transmission"].default_value = 1.0 if kind == "glass" else 0.0
    b.inputs["IOR"].default_value = 1.5
    b.inputs["Specular"].default_value = 0.0 if kind == "diffuse" else 0.5
    if kind == "emission":
        b.inputs["Base Color"].default_value = (0, 0, 0, 1)
        b.inputs["Emission"].default_value = (*color, 1.0)
        b.inputs["Emission Strength"].default_value = strength
    return m


specs = {"white": ("diffuse", (0.73, 0.73, 0.73), 1), "red": ("diffuse", (0.65, 0.05, 0.05), 1),
         "green": ("diffuse", (0.12, 0.45, 0.15), 1), "light": ("emission", (1, 1, 1), 15.0),
         "glass": ("glass", (1, 1, 1), 1), "mirror": ("glossy", (0.9, 0.9, 0.9), 1)}
pure = {k: node_material(k, *v) for k, v in specs.items()}
export_mats = {k: principled(k + "_export", *v) for k, v in specs.items()}
objects = []


def add(o, mat):
    o.data.materials.append(pure[mat])
    objects.append((o, mat))


s = 5.55
for name, loc, rot, size, mat in [("floor", (0, 0, 0), (0, 0, 0), s, "white"),
                                  ("ceiling", (0, 0, s), (math.pi, 0, 0), s, "white"),
                                  ("back", (0, s / 2, s / 2), (math.pi / 2, 0, 0), s, "white"),
                                  ("left", (-s / 2, 0, s / 2), (0, math.pi / 2, 0), s, "red"),
                                  ("right", (s / 2, 0, s / 2), (0, -math.pi / 2, 0), s, "green"),
                                  ("light", (0, 0, s - 0.01), (math.pi, 0, 0), 1.3, "light")]:
    bpy.ops.mesh.primitive_plane_add(size=size, location=loc, rotation=rot)
    bpy.context.active_object.name = name
    add(bpy.context.active_object, mat)
for name, loc, mat in [("glass_sphere", (-1.1, -0.4, 1.0), "glass"), ("mirror_sphere", (1.2, 0.8, 1.0), "mirror")]:
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=loc, segments=64, ring_count=32)
    bpy.ops.object.shade_smooth()
    bpy.context.active_object.name = name
    add(bpy.context.active_object, mat)
bpy.ops.object.camera_add(location=(0, -10.5, s / 2))
cam = bpy.context.active_object
cam.rotation_euler = Vector((0, 1, 0)).to_track_quat("-Z", "Y").to_euler()
cam.data.sensor_fit = "VERTICAL"
cam.data.angle_y = math.radians(40.0)
scene.camera = cam
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world

r = scene.render
r.engine = "CYCLES"
r.resolution_x = r.resolution_y = a.size
r.resolution_percentage = 100
r.threads_mode = "FIXED"
r.threads = a.threads
r.image_settings.file_format = "OPEN_EXR"
r.image_settings.color_depth = "32"
c = scene.cycles
c.device = "CPU"
c.use_adaptive_sampling = False
c.use_denoising = False
c.pixel_filter_type = "BOX"
c.filter_width = 1.0
bounces = a.depth - 2
c.max_bounces = bounces
c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.transparent_max_bounces = bounces
c.volume_bounces = 0
c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
c.blur_glossy = 0.0
c.caustics_reflective = c.caustics_refractive = True
c.light_sampling_threshold = 0.0
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.view_settings.exposure = 0.0
scene.view_settings.gamma = 1.0


def cycles(spp, name, seed):
    c.samples = spp
    c.seed = seed
    r.filepath = os.path.join(out, name)
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - t, r.filepath


def load(path):
    img = bpy.data.images.load(path, check_existing=False)
    px = np.array(img.pixels[:], dtype=np.float64).reshape(img.size[1], img.size[0], 4)[..., :3]
    bpy.data.images.remove(img)
    return px


def rel_mse(img, ref):
    return float(np.mean((img - ref) ** 2 / (ref ** 2 + 0.01)))


# Different seeds for the image and its reference: with one seed the reference would repeat the
# image's first samples and understate its error.
t_cy_ref, cy_ref_path = cycles(a.ref_spp, "cycles_ref.exr", 2)
for o, mat in objects:
    o.data.materials[0] = export_mats[mat]
glb = os.path.join(out, "scene.glb")
bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", export_cameras=True, export_apply=True,
                          export_yup=True)
# A model file rendered directly keeps ntraycer's default sky; the Cycles world here is black, so
# ntraycer renders a scene file that holds the model, its camera and a black background.
scene_json = os.path.join(out, "scene.json")
with open(scene_json, "w") as f:
    f.write('{ "version": 1, "background": { "type": "constant", "color": [0, 0, 0] },\n'
            '  "objects": [ { "type": "gltf", "file": "scene.glb", "use_camera": true } ] }\n')


def ntraycer(spp, name, seed):
    path = os.path.join(out, name)
    t = time.perf_counter()
    subprocess.run([exe, "render", scene_json, "-o", path, "--width", str(a.size), "--height", str(a.size),
                    "--spp", str(spp), "--max-depth", str(a.depth), "--threads", str(a.threads),
                    "--seed", str(seed), "-q", *shlex.split(a.ntraycer_args)], check=True)
    return time.perf_counter() - t, path


# The glTF file is written; Cycles renders the pure shaders again.
for o, mat in objects:
    o.data.materials[0] = pure[mat]
t_cys, t_nts = [], []
for i in range(max(1, a.repeats)):
    t, cy_path = cycles(a.spp, "cycles.exr", 1)
    t_cys.append(t)
    t, nt_path = ntraycer(a.spp, "ntraycer.exr", 1)
    t_nts.append(t)
t_nt_ref, nt_ref_path = ntraycer(a.ref_spp, "ntraycer_ref.exr", 2)
cy, cy_ref, nt, nt_ref = load(cy_path), load(cy_ref_path), load(nt_path), load(nt_ref_path)
e_cy, e_nt = rel_mse(cy, cy_ref), rel_mse(nt, nt_ref)
ratios = sorted(c / n for c, n in zip(t_cys, t_nts))
ratio = float(np.median(ratios))
t_cy, t_nt = float(np.median(t_cys)), float(np.median(t_nts))
print("cycles_compare: Cornell box (diffuse walls, glass and mirror spheres), "
      f"{a.size}x{a.size}, {a.spp} spp, depth {a.depth} ({bounces} bounces), {a.threads} threads")
print(f"cycles_compare: Cycles sampling pattern {c.sampling_pattern}; ntraycer flags {a.ntraycer_args or '(none)'}")
print(f"cycles_compare: {len(ratios)} alternating pairs at {a.spp} spp; medians below")
print(f"cycles_compare: Cycles   {t_cy:7.2f} s  {a.size * a.size * a.spp / t_cy:10.4g} samples/s  relMSE {e_cy:.4g}"
      f"  (times {', '.join(f'{t:.2f}' for t in t_cys)})")
print(f"cycles_compare: ntraycer {t_nt:7.2f} s  {a.size * a.size * a.spp / t_nt:10.4g} samples/s  relMSE {e_nt:.4g}"
      f"  (times {', '.join(f'{t:.2f}' for t in t_nts)})")
print(f"cycles_compare: ntraycer / Cycles samples per second: {ratio:.2f} (pairs {ratios[0]:.2f}-{ratios[-1]:.2f}); "
      f"efficiency 1/(relMSE x time), ntraycer / Cycles: {ratio * e_cy / e_nt:.2f}")
print(f"cycles_compare: references ({a.ref_spp} spp): Cycles {t_cy_ref:.1f} s, ntraycer {t_nt_ref:.1f} s; "
      f"relMSE of ntraycer's reference against Cycles': {rel_mse(nt_ref, cy_ref):.4g}, "
      f"mean ratio {float(nt_ref.mean() / cy_ref.mean()):.4f}")
