#!/usr/bin/env python3
"""Writes the EXT_meshopt_compression test files under tests/data: assets/blender/cornell.glb
compressed by gltfpack (meshoptimizer's packer, from npm: `npm install gltfpack@0.18`, or set
GLTFPACK to its path), once without quantization (-c -noq: decodes to the original's bytes) and
once quantized with filters (-cc: KHR_mesh_quantization and the octahedral filter), plus a
copy of the first whose first compressed bufferView is cut short (tests/data/bad_models).
The tests need only the written files:
    python3 tools/make_meshopt_test.py"""
import json
import os
import pathlib
import shlex
import struct
import subprocess

root = pathlib.Path(__file__).resolve().parent.parent
src = root / "assets/blender/cornell.glb"
good = root / "tests/data/gltf"
bad = root / "tests/data/bad_models"
gltfpack = shlex.split(os.environ.get("GLTFPACK", "npx --yes gltfpack@0.18"))
for name, flags in (("meshopt_cornell.glb", ["-c", "-noq"]), ("meshopt_cornell_filtered.glb", ["-cc"])):
    subprocess.run([*gltfpack, "-i", str(src), "-o", str(good / name), *flags], check=True,
                   capture_output=True)
    print("wrote", good / name)

# The unquantized file with its first compressed view's byteLength cut to 16 bytes.
data = (good / "meshopt_cornell.glb").read_bytes()
n = struct.unpack_from("<I", data, 12)[0]
doc = json.loads(data[20:20 + n])
ext = doc["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]
ext["byteLength"] = 16
chunk = json.dumps(doc).encode()
chunk += b" " * (-len(chunk) % 4)
rest = data[20 + n:]
(bad / "meshopt_truncated.glb").write_bytes(
    b"glTF" + struct.pack("<II", 2, 12 + 8 + len(chunk) + len(rest)) + struct.pack("<I", len(chunk)) +
    b"JSON" + chunk + rest)
(bad / "meshopt_truncated.expect").write_text(
    "bufferViews[0].extensions.EXT_meshopt_compression\nthe compressed bytes do not decode\n")
print("wrote", bad / "meshopt_truncated.glb")
