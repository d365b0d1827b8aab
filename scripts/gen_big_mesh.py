#!/usr/bin/env python3
"""Writes a ~1M-triangle bumpy sphere with normals as .glb and .obj for the import benchmark
(not committed; large):  python3 scripts/gen_big_mesh.py OUT_DIR [TRIANGLES]"""
import array
import json
import math
import pathlib
import struct
import sys

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "build/bigmesh")
tris = int(sys.argv[2]) if len(sys.argv) > 2 else 1_000_000
out.mkdir(parents=True, exist_ok=True)
nu = int(math.sqrt(tris))
nv = max(2, tris // (2 * nu))
pos, nrm, idx = array.array("f"), array.array("f"), array.array("I")
for j in range(nv + 1):
    th = math.pi * j / nv
    for i in range(nu + 1):
        ph = 2 * math.pi * i / nu
        r = 1.0 + 0.05 * math.sin(7 * th) * math.cos(9 * ph)
        x, y, z = math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)
        pos.extend((r * x, r * y, r * z))
        nrm.extend((x, y, z))
for j in range(nv):
    for i in range(nu):
        a, b = j * (nu + 1) + i, (j + 1) * (nu + 1) + i
        idx.extend((a, b, b + 1, a, b + 1, a + 1))
nvert, ntri = len(pos) // 3, len(idx) // 3
blob = pos.tobytes() + nrm.tobytes() + idx.tobytes()
doc = {
    "asset": {"version": "2.0", "generator": "ntraycer scripts/gen_big_mesh.py"},
    "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
    "buffers": [{"byteLength": len(blob)}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos) * 4},
                    {"buffer": 0, "byteOffset": len(pos) * 4, "byteLength": len(nrm) * 4},
                    {"buffer": 0, "byteOffset": len(pos) * 8, "byteLength": len(idx) * 4}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": nvert, "type": "VEC3", "min": [-1.1] * 3, "max": [1.1] * 3},
                  {"bufferView": 1, "componentType": 5126, "count": nvert, "type": "VEC3"},
                  {"bufferView": 2, "componentType": 5125, "count": len(idx), "type": "SCALAR"}],
}
js = json.dumps(doc).encode()
js += b" " * ((4 - len(js) % 4) % 4)
blob += b"\0" * ((4 - len(blob) % 4) % 4)
glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(blob)) + struct.pack("<II", len(js), 0x4E4F534A) + js + \
      struct.pack("<II", len(blob), 0x004E4942) + blob
(out / "bigmesh.glb").write_bytes(glb)
with open(out / "bigmesh.obj", "w") as f:
    for k in range(nvert):
        f.write("v %.6f %.6f %.6f\n" % (pos[3 * k], pos[3 * k + 1], pos[3 * k + 2]))
    for k in range(nvert):
        f.write("vn %.6f %.6f %.6f\n" % (nrm[3 * k], nrm[3 * k + 1], nrm[3 * k + 2]))
    for t in range(ntri):
        a, b, c = idx[3 * t] + 1, idx[3 * t + 1] + 1, idx[3 * t + 2] + 1
        f.write(f"f {a}//{a} {b}//{b} {c}//{c}\n")
print(f"wrote {out}/bigmesh.glb and .obj: {nvert} vertices, {ntri} triangles")
