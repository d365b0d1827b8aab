#!/usr/bin/env python3
"""Writes the small hand-made glTF/OBJ edge cases under tests/data/gltf (valid) and
tests/data/bad_models (invalid, each with a .expect file of message substrings):
    python3 tools/make_gltf_tests.py"""
import base64
import json
import pathlib
import struct
import zlib

root = pathlib.Path(__file__).resolve().parent.parent
good = root / "tests/data/gltf"
bad = root / "tests/data/bad_models"
good.mkdir(parents=True, exist_ok=True)
bad.mkdir(parents=True, exist_ok=True)


def data_uri(b, mime="application/octet-stream"):
    return f"data:{mime};base64," + base64.b64encode(b).decode()


def png(w, h, rgb_rows):
    raw = b"".join(b"\x00" + bytes(row) for row in rgb_rows)
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def gltf(buffers, accessors, views, prims, extra=None, nodes=None, uri=None):
    doc = {
        "asset": {"version": "2.0", "generator": "ntraycer tools/make_gltf_tests.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes or [{"mesh": 0}],
        "meshes": [{"primitives": prims}],
        "buffers": [{"byteLength": len(buffers), "uri": uri if uri is not None else data_uri(buffers)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    if extra:
        doc.update(extra)
    return doc


def write(path, doc, expect=None):
    path.write_text(json.dumps(doc, indent=1) + "\n")
    if expect:
        path.with_suffix(".expect").write_text("\n".join(expect) + "\n")


quad_pos = struct.pack("<12f", 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0)
F, U8, U16, U32 = 5126, 5121, 5123, 5125


def pos_accessor(count, view=0, **kw):
    a = {"bufferView": view, "componentType": F, "count": count, "type": "VEC3",
         "min": [0, 0, 0], "max": [1, 1, 0]}
    a.update(kw)
    return a


# Triangle strip with u8 indices: 4 vertices -> 2 triangles with consistent winding.
buf = quad_pos + bytes([0, 1, 2, 3])
write(good / "strip_u8.gltf", gltf(buf, [pos_accessor(4), {"bufferView": 1, "componentType": U8, "count": 4, "type": "SCALAR"}],
      [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 4}],
      [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 5}]))

# Fan with u16 indices over a pentagon: 3 triangles; plus a POINTS primitive that is skipped.
pent = b"".join(struct.pack("<3f", x, y, 0) for x, y in [(0, 0), (1, 0), (1.3, 0.8), (0.5, 1.4), (-0.3, 0.8)])
buf = pent + struct.pack("<5H", 0, 1, 2, 3, 4) + b"\x00\x00"
write(good / "fan_u16_points.gltf", gltf(buf, [pos_accessor(5, max=[1.3, 1.4, 0], min=[-0.3, 0, 0]),
      {"bufferView": 1, "componentType": U16, "count": 5, "type": "SCALAR"}],
      [{"buffer": 0, "byteOffset": 0, "byteLength": 60}, {"buffer": 0, "byteOffset": 60, "byteLength": 10}],
      [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 6}, {"attributes": {"POSITION": 0}, "mode": 0}]))

# Non-indexed triangles with normalized u8 texture coordinates and a 2x2 PNG data-URI texture
# (top-left red, top-right green, bottom-left blue, bottom-right white), clamped.
uv = bytes([0, 0, 255, 0, 0, 255, 255, 255])  # 4 vertices x 2 components, normalized
buf = quad_pos + uv
image = png(2, 2, [[255, 0, 0, 0, 255, 0], [0, 0, 255, 255, 255, 255]])
write(good / "texture_normalized_uv.gltf", gltf(
    buf, [pos_accessor(3), {"bufferView": 1, "componentType": U8, "normalized": True, "count": 3, "type": "VEC2"}],
    [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 8}],
    [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}],
    extra={"materials": [{"name": "checker", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0}}],
           "textures": [{"source": 0, "sampler": 0}], "samplers": [{"wrapS": 33071, "wrapT": 33071}],
           "images": [{"uri": data_uri(image, "image/png")}]}))

# A camera 3 m in front of the quad on +Z, yfov 0.5 rad, aspect 2; an orthographic camera too.
write(good / "cameras.gltf", gltf(quad_pos, [pos_accessor(4)], [{"buffer": 0, "byteLength": 48}],
      [{"attributes": {"POSITION": 0}, "mode": 5}],
      nodes=[{"mesh": 0, "children": [1, 2]}, {"camera": 0, "translation": [0.5, 0.5, 3]}, {"camera": 1, "translation": [0, 0, 5]}],
      extra={"cameras": [{"type": "perspective", "perspective": {"yfov": 0.5, "aspectRatio": 2.0, "znear": 0.1}},
                         {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}]}))
write(good / "ortho_only.gltf", gltf(quad_pos, [pos_accessor(4)], [{"buffer": 0, "byteLength": 48}],
      [{"attributes": {"POSITION": 0}, "mode": 5}], nodes=[{"mesh": 0, "children": [1]}, {"camera": 0, "translation": [0, 0, 5]}],
      extra={"cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}]}))

# A sparse accessor: the triangle (0,0,0) (1,0,0) (0,1,0) with vertex 1 replaced by (2,0,0)
# (indices u8 then values, each in its own view after the base).
sparse_buf = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + bytes([1, 0, 0, 0]) + struct.pack("<3f", 2, 0, 0)
write(good / "sparse.gltf", gltf(sparse_buf, [dict(pos_accessor(3), max=[2, 1, 0], sparse={
    "count": 1, "indices": {"bufferView": 1, "componentType": U8}, "values": {"bufferView": 2}})],
    [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 1},
     {"buffer": 0, "byteOffset": 40, "byteLength": 12}], [{"attributes": {"POSITION": 0}}]))

# A morph target moving vertex 2 by (0, 1, 0), at the mesh's default weight 0.5.
morph_buf = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<9f", 0, 0, 0, 0, 0, 0, 0, 1, 0)
morph = gltf(morph_buf, [pos_accessor(3), dict(pos_accessor(3, view=1), max=[0, 1, 0])],
             [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36}],
             [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}])
morph["meshes"][0]["weights"] = [0.5]
write(good / "morph.gltf", morph)

# The texture file of texture_normalized_uv saved under a name with a %-escape as written
# ("tex%20file.png" on disk; its URI decodes to "tex file.png", which does not exist).
(good / "tex%20file.png").write_bytes(image)
percent = json.loads((good / "texture_normalized_uv.gltf").read_text())
percent["images"] = [{"uri": "tex%20file.png"}]
write(good / "percent_named_texture.gltf", percent)
# A texture whose file is missing: the material renders without it (a warning).
missing_tex = json.loads((good / "texture_normalized_uv.gltf").read_text())
missing_tex["images"] = [{"uri": "nothere.png"}]
write(good / "missing_texture.gltf", missing_tex)
# KHR_texture_basisu: a KTX2 image beside the PNG fallback (the PNG is used), and a texture with
# the KTX2 image only (warned, rendered without it).
basisu = json.loads((good / "texture_normalized_uv.gltf").read_text())
basisu["extensionsUsed"] = ["KHR_texture_basisu"]
basisu["images"].append({"uri": "tex.ktx2", "mimeType": "image/ktx2"})
basisu["textures"][0]["extensions"] = {"KHR_texture_basisu": {"source": 1}}
write(good / "basisu_fallback.gltf", basisu)
del basisu["textures"][0]["source"]
write(good / "basisu_only.gltf", basisu)

# KHR_mesh_quantization: SHORT positions (not normalized) 0 / 1000 under a node scale of 0.001,
# BYTE normalized normals (0, 0, 127) and UNSIGNED_SHORT normalized texture coordinates.
I8, I16 = 5120, 5122
q_buf = (struct.pack("<9h", 0, 0, 0, 1000, 0, 0, 0, 1000, 0) + b"\0\0" +
         struct.pack("<12b", 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0) +
         struct.pack("<6H", 0, 0, 65535, 0, 0, 65535))
quantized = gltf(q_buf,
                 [{"bufferView": 0, "componentType": I16, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1000, 1000, 0]},
                  {"bufferView": 1, "componentType": I8, "normalized": True, "count": 3, "type": "VEC3"},
                  {"bufferView": 2, "componentType": U16, "normalized": True, "count": 3, "type": "VEC2"}],
                 [{"buffer": 0, "byteOffset": 0, "byteLength": 18}, {"buffer": 0, "byteOffset": 20, "byteLength": 12, "byteStride": 4},
                  {"buffer": 0, "byteOffset": 32, "byteLength": 12}],
                 [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}],
                 extra={"extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"]},
                 nodes=[{"mesh": 0, "scale": [0.001, 0.001, 0.001]}])
write(good / "quantized.gltf", quantized)

# ---- invalid files -------------------------------------------------------------------------
unquantized = json.loads(json.dumps(quantized))
del unquantized["extensionsUsed"], unquantized["extensionsRequired"]
write(bad / "quantized_without_extension.gltf", unquantized,
      ["meshes[0].primitives[0].attributes.POSITION", "needs KHR_mesh_quantization"])
# A file that requires an extension ntraycer does not read, and whose accessors have no
# bufferView (as compressed files write them): tinygltf refuses the indices accessor; the
# message names the required extension instead.
compressed = {"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_draco_mesh_compression"],
              "extensionsRequired": ["KHR_draco_mesh_compression"],
              "buffers": [{"byteLength": 4, "uri": data_uri(bytes(4))}],
              "bufferViews": [{"buffer": 0, "byteLength": 4}],
              "accessors": [{"componentType": U16, "count": 3, "type": "SCALAR"},
                            {"componentType": F, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
              "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0, "extensions": {
                  "KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}}]}],
              "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
compressed["extensionsUsed"] = compressed["extensionsRequired"] = ["KHR_texture_basisu"]
compressed["meshes"][0]["primitives"][0]["extensions"] = {}
del compressed["buffers"][0]["uri"]
chunk = json.dumps(compressed).encode()
chunk += b" " * (-len(chunk) % 4)
(bad / "unhonoured_required.glb").write_bytes(
    b"glTF" + struct.pack("<II", 2, 12 + 8 + len(chunk) + 8 + 4) + struct.pack("<I", len(chunk)) + b"JSON" +
    chunk + struct.pack("<I", 4) + b"BIN\0" + bytes(4))
(bad / "unhonoured_required.expect").write_text(
    'extensionsRequired\nrequires extension "KHR_texture_basisu"\ncannot honour\n')
# The Draco quad of tools/make_draco_test.py with its Draco data cut to 40 bytes.
draco = json.loads((good / "draco_quad.gltf").read_text())
cut = base64.b64decode(draco["buffers"][0]["uri"].split(",", 1)[1])[:40]
draco["buffers"][0]["uri"] = data_uri(cut)
draco["buffers"][0]["byteLength"] = draco["bufferViews"][0]["byteLength"] = len(cut)
write(bad / "draco_truncated.gltf", draco,
      ["meshes[0].primitives[0].extensions.KHR_draco_mesh_compression", "the Draco data does not decode"])
tri = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
write(bad / "index_out_of_range.gltf", gltf(tri + bytes([0, 1, 7, 0]),
      [pos_accessor(3), {"bufferView": 1, "componentType": U8, "count": 3, "type": "SCALAR"}],
      [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 4}],
      [{"attributes": {"POSITION": 0}, "indices": 1}]),
      ["meshes[0].primitives[0].indices", "index 7 at position 2 is out of range (3 vertices)"])
write(bad / "accessor_out_of_bounds.gltf", gltf(tri, [pos_accessor(300)], [{"buffer": 0, "byteLength": 36}],
      [{"attributes": {"POSITION": 0}}]), ["accessors[0]", "count 300"])
write(bad / "nan_position.gltf", gltf(struct.pack("<9f", 0, 0, 0, float("nan"), 0, 0, 0, 1, 0), [pos_accessor(3)],
      [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}]),
      ["meshes[0].primitives[0].attributes.POSITION", "element 1 is not a finite number"])
write(bad / "node_cycle.gltf", gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}],
      nodes=[{"mesh": 0, "children": [1]}, {"children": [0]}]), ["cycle"])
write(bad / "required_extension.gltf", gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}],
      extra={"extensionsUsed": ["KHR_texture_basisu"], "extensionsRequired": ["KHR_texture_basisu"]}),
      ["extensionsRequired", "KHR_texture_basisu"])
write(bad / "missing_buffer.gltf", gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}],
      uri="nothere.bin"), ["missing_buffer.gltf", "nothere.bin"])
write(bad / "folder_uri.gltf", gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}],
      uri="%nothere.bin"), ["folder_uri.gltf", "names a folder", "not a file: expected a file name"])
write(bad / "network_buffer.gltf", gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}],
      uri="https://example.com/tri.bin"), ["network_buffer.gltf", "points at the network", "https://example.com/tri.bin"])
data_short = gltf(tri, [pos_accessor(3)], [{"buffer": 0, "byteLength": 36}], [{"attributes": {"POSITION": 0}}])
data_short["buffers"][0]["byteLength"] = 3600  # the data URI holds 36 bytes
write(bad / "data_uri_size.gltf", data_short, ["data_uri_size.gltf", "cannot load glTF"])
write(bad / "sparse_index.gltf", gltf(sparse_buf[:36] + bytes([5, 0, 0, 0]) + sparse_buf[40:],
      [dict(pos_accessor(3), sparse={"count": 1, "indices": {"bufferView": 1, "componentType": U8},
                                     "values": {"bufferView": 2}})],
      [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 1},
       {"buffer": 0, "byteOffset": 40, "byteLength": 12}], [{"attributes": {"POSITION": 0}}]),
      ["accessors[0].sparse.indices", "index 5 (entry 0) is not below the count 3"])
(bad / "not_json.gltf").write_text("{ this is not json\n")
(bad / "not_json.expect").write_text("not_json.gltf\ncannot load glTF\n")
(bad / "bad_magic.glb").write_bytes(b"glTX" + struct.pack("<II", 2, 20) + b"\x00" * 8)
(bad / "bad_magic.expect").write_text("bad_magic.glb\ncannot load glTF\n")
(bad / "bad_face.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n# a face that names vertex 9\nf 1 2 9\n")
(bad / "bad_face.expect").write_text("bad_face.obj:5: face references vertex 9, but the file has 3 vertices\n")
glb = (root / "assets/blender/cornell.glb").read_bytes()
(bad / "truncated.glb").write_bytes(glb[: len(glb) // 2])
(bad / "truncated.expect").write_text("truncated.glb\ncannot load glTF\n")
(bad / "nan_vertex.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
(bad / "nan_vertex.expect").write_text("nan_vertex.obj:2: vertex coordinate \"nan\" is not a finite number\n")
(good / "missing_mtl.obj").write_text("mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nusemtl ghost\nf 1 2 3 4\nf 2 5 3\n")

# ---- OBJ/MTL mapping cases (tests/data/obj) ---------------------------------------------------
objd = root / "tests/data/obj"
objd.mkdir(parents=True, exist_ok=True)
(objd / "tex.png").write_bytes(image)
# A texture named with a Windows path (".\\tex.png"); illum 7 without and with transparency.
(objd / "mapping.mtl").write_text(
    "newmtl textured\nKd 1 1 1\nKs 0 0 0\nmap_Kd .\\tex.png\n\n"
    "newmtl c4d_glass\nKa 1 1 1\nKd 0.8 0.8 0.8\nKs 1 1 1\nNs 50\nillum 7\n\n"
    "newmtl see_through\nKd 0.2 0.4 0.8\nNs 900\nd 0.4\nillum 7\n")
(objd / "mapping.obj").write_text(
    "mtllib mapping.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "usemtl textured\nf 1/1 2/2 3/3 4/4\n"
    "v 2 0 0\nv 3 0 0\nv 3 1 0\nusemtl c4d_glass\nf 5 6 7\n"
    "v 4 0 0\nv 5 0 0\nv 5 1 0\nusemtl see_through\nf 8 9 10\n")
# A concave polygon of 8 vertices (a U, area 7) and vertex colours (v x y z r g b).
u = [(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]
(objd / "ngon_colors.obj").write_text(
    "".join(f"v {x} {y} 0 {x / 3:.4f} {y / 3:.4f} 0.5\n" for x, y in u) +
    "f " + " ".join(str(i + 1) for i in range(len(u))) + "\n")
print("wrote", sorted(p.name for p in good.iterdir()), sorted(p.name for p in bad.iterdir()),
      sorted(p.name for p in objd.iterdir()))
