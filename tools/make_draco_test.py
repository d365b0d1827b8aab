#!/usr/bin/env python3
"""Writes tests/data/gltf/draco_quad.gltf: a unit quad (two triangles with normals and texture
coordinates) compressed with KHR_draco_mesh_compression, its Draco data made by Debian's
draco_encoder (`apt-get install draco`; the tests need only the written file):
    python3 tools/make_draco_test.py"""
import base64
import json
import pathlib
import subprocess
import tempfile

root = pathlib.Path(__file__).resolve().parent.parent
out = root / "tests/data/gltf/draco_quad.gltf"
obj = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""
with tempfile.TemporaryDirectory() as tmp:
    src, drc = pathlib.Path(tmp) / "quad.obj", pathlib.Path(tmp) / "quad.drc"
    src.write_text(obj)
    # 14-bit positions and texture coordinates: the decoded values are within 1e-4 of the OBJ's.
    subprocess.run(["draco_encoder", "-i", str(src), "-o", str(drc), "-qp", "14", "-qt", "14",
                    "-qn", "10"], check=True, capture_output=True)
    data = drc.read_bytes()
# draco_encoder numbers an OBJ's attributes position 0, texture coordinate 1, normal 2.
doc = {
    "asset": {"version": "2.0", "generator": "ntraycer tools/make_draco_test.py"},
    "extensionsUsed": ["KHR_draco_mesh_compression"],
    "extensionsRequired": ["KHR_draco_mesh_compression"],
    "buffers": [{"byteLength": len(data),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    "bufferViews": [{"buffer": 0, "byteLength": len(data)}],
    "accessors": [
        {"componentType": 5125, "count": 6, "type": "SCALAR"},
        {"componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"componentType": 5126, "count": 4, "type": "VEC3"},
        {"componentType": 5126, "count": 4, "type": "VEC2"},
    ],
    "meshes": [{"primitives": [{
        "attributes": {"POSITION": 1, "NORMAL": 2, "TEXCOORD_0": 3}, "indices": 0, "mode": 4,
        "extensions": {"KHR_draco_mesh_compression": {
            "bufferView": 0, "attributes": {"POSITION": 0, "TEXCOORD_0": 1, "NORMAL": 2}}}}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
}
out.write_text(json.dumps(doc, indent=1) + "\n")
print("wrote", out, f"({len(data)} bytes of Draco data)")
