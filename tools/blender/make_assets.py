"""Builds ntraycer's Blender test scenes from scratch and exports them with Blender's own glTF
and OBJ exporters into assets/blender/. Run from the repository root:

    blender -b --factory-startup --python tools/blender/make_assets.py

Scenes:
  cornell   - Cornell box, light = plane with an emission shader, camera (fov 40)
  spheres   - metal, glass (transmission, ior 1.5) and emissive spheres on a floor, a point lamp
  hierarchy - parented empties with TRS transforms, one mesh reused by three objects, a smooth
              subdivided Suzanne (shading normals)
"""
import math
import os
import sys

import bpy

OUT = os.path.join(os.getcwd(), "assets", "blender")
os.makedirs(OUT, exist_ok=True)


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def material(name, color=(0.8, 0.8, 0.8), metallic=0.0, roughness=0.5, transmission=0.0, ior=1.45,
             emission=None, strength=1.0):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    b = m.node_tree.nodes["Principled BSDF"]
    b.inputs["Base Color"].default_value = (*color, 1.0)
    b.inputs["Metallic"].default_value = metallic
    b.inputs["Roughness"].default_value = roughness
    b.inputs["Transmission"].default_value = transmission
    b.inputs["IOR"].default_value = ior
    if emission is not None:
        b.inputs["Emission"].default_value = (*emission, 1.0)
        b.inputs["Emission Strength"].default_value = strength
    return m


def emission_material(name, color, strength):
    """A pure emission shader (what an artist uses for a light plane)."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (*color, 1.0)
    em.inputs["Strength"].default_value = strength
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    return m


def plane(name, loc, rot, size, mat):
    bpy.ops.mesh.primitive_plane_add(size=size, location=loc, rotation=rot)
    o = bpy.context.active_object
    o.name = name
    o.data.materials.append(mat)
    return o


def camera(loc, look_at, fov_deg=40.0, aspect=(512, 512)):
    bpy.ops.object.camera_add(location=loc)
    cam = bpy.context.active_object
    direction = [look_at[i] - loc[i] for i in range(3)]
    from mathutils import Vector
    cam.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(fov_deg)
    bpy.context.scene.camera = cam
    bpy.context.scene.render.resolution_x, bpy.context.scene.render.resolution_y = aspect
    return cam


def export(name):
    base = os.path.join(OUT, name)
    common = dict(export_cameras=True, export_lights=True, export_apply=True, export_yup=True)
    bpy.ops.export_scene.gltf(filepath=base + ".glb", export_format="GLB", **common)
    bpy.ops.export_scene.gltf(filepath=base + ".gltf", export_format="GLTF_SEPARATE", **common)
    bpy.ops.wm.obj_export(filepath=base + ".obj", export_materials=True, export_triangulated_mesh=False,
                          forward_axis="NEGATIVE_Z", up_axis="Y")
    print("exported", base)


# Cornell box: 5.55 m box like the classic one, scaled to metres.
reset()
white = material("white", (0.73, 0.73, 0.73), roughness=1.0)
red = material("red", (0.65, 0.05, 0.05), roughness=1.0)
green = material("green", (0.12, 0.45, 0.15), roughness=1.0)
light = emission_material("light", (1.0, 1.0, 1.0), 15.0)
s = 5.55
plane("floor", (0, 0, 0), (0, 0, 0), s, white)
plane("ceiling", (0, 0, s), (math.pi, 0, 0), s, white)
plane("back", (0, s / 2, s / 2), (math.pi / 2, 0, 0), s, white)
plane("left", (-s / 2, 0, s / 2), (0, math.pi / 2, 0), s, red)
plane("right", (s / 2, 0, s / 2), (0, -math.pi / 2, 0), s, green)
plane("light", (0, 0, s - 0.01), (math.pi, 0, 0), 1.3, light)
bpy.ops.mesh.primitive_cube_add(size=1.6, location=(0.9, 0.6, 0.8), rotation=(0, 0, math.radians(-18)))
bpy.context.active_object.data.materials.append(white)
camera((0, -10.5, s / 2), (0, 0, s / 2), 40.0)
export("cornell")

# Material spheres with a point lamp.
reset()
floor_m = material("floor", (0.5, 0.5, 0.5), roughness=1.0)
plane("floor", (0, 0, 0), (0, 0, 0), 12, floor_m)
specs = [("gold", dict(color=(1.0, 0.77, 0.34), metallic=1.0, roughness=0.3), -2.2),
         ("glass", dict(color=(1, 1, 1), transmission=1.0, roughness=0.0, ior=1.5), 0.0),
         ("lamp", dict(color=(0.8, 0.8, 0.8), emission=(1.0, 0.6, 0.2), strength=4.0), 2.2)]
for name, kw, x in specs:
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(x, 0, 1.0), segments=32, ring_count=16)
    o = bpy.context.active_object
    o.name = name + "_sphere"
    bpy.ops.object.shade_smooth()
    o.data.materials.append(material(name, **kw))
bpy.ops.object.light_add(type="POINT", location=(0, -3, 5))
bpy.context.active_object.data.energy = 800.0
camera((0, -9, 4), (0, 0, 1), 35.0, (640, 400))
export("spheres")

# Hierarchy: parent empty rotated/scaled, children offset, one mesh shared by three objects.
reset()
m = material("clay", (0.7, 0.6, 0.5), roughness=0.8)
bpy.ops.object.empty_add(location=(0, 0, 1))
root = bpy.context.active_object
root.name = "root"
root.rotation_euler = (0, 0, math.radians(30))
root.scale = (2, 2, 2)
bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0, 0, 0))
cube = bpy.context.active_object
cube.name = "cube_a"
cube.data.materials.append(m)
for i, name in enumerate(["cube_b", "cube_c"]):
    o = cube.copy()  # linked duplicate: shares the mesh data
    o.name = name
    o.location = (1.0 * (i + 1), 0, 0)
    bpy.context.collection.objects.link(o)
for o in (cube, bpy.data.objects["cube_b"], bpy.data.objects["cube_c"]):
    o.parent = root
bpy.ops.mesh.primitive_monkey_add(location=(0, 2.5, 1))
suz = bpy.context.active_object
suz.name = "suzanne"
mod = suz.modifiers.new("subsurf", "SUBSURF")
mod.levels = 1
bpy.ops.object.shade_smooth()
suz.data.materials.append(material("suzanne_metal", (0.9, 0.9, 0.9), metallic=1.0, roughness=0.2))
bpy.ops.object.light_add(type="POINT", location=(2, -2, 5))
bpy.context.active_object.data.energy = 500.0
camera((6, -6, 4), (1, 1, 1), 45.0)
export("hierarchy")
sys.exit(0)
