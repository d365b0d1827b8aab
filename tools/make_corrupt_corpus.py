#!/usr/bin/env python3
"""Writes a corpus of corrupted scene and model files into a folder: truncations, bit flips and
huge counts, sizes, offsets and indices, derived deterministically (fixed seed) from the
repository's own valid files. Usage: make_corrupt_corpus.py SOURCE_DIR OUT_DIR [COUNT_PER_KIND]
Each output file is named after its seed and the corruption it carries."""
import json
import pathlib
import random
import struct
import sys

src, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
per_kind = int(sys.argv[3]) if len(sys.argv) > 3 else 4
out.mkdir(parents=True, exist_ok=True)
rng = random.Random(20261213)
HUGE = [2**31 - 1, 2**32 - 1, 2**53, 10**18, -1, -2**31]

seeds = {
    "json": [src / "scenes/cornell.json", src / "scenes/materials.json", src / "scenes/imported.json"],
    "gltf": [src / "tests/data/gltf/strip_u8.gltf", src / "tests/data/gltf/texture_normalized_uv.gltf",
             src / "assets/blender/hierarchy.gltf"],
    "glb": [src / "assets/blender/cornell.glb", src / "assets/blender/spheres.glb"],
    "obj": [src / "assets/blender/cornell.obj", src / "assets/blender/hierarchy.obj"],
}
written = []


def emit(seed, tag, data, ext=None):
    name = f"{seed.stem}.{tag}{ext or seed.suffix}"
    (out / name).write_bytes(data if isinstance(data, bytes) else data.encode())
    written.append(name)


def truncations(seed, data):
    for k in range(per_kind):
        cut = rng.randrange(1, max(2, len(data)))
        emit(seed, f"truncated{k}", data[:cut])


def bit_flips(seed, data):
    for k in range(per_kind):
        b = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        emit(seed, f"flipped{k}", bytes(b))


def huge_json_numbers(seed, doc, paths):
    """Set numeric fields found under each path prefix to huge or negative values."""
    for k in range(per_kind):
        d = json.loads(json.dumps(doc))
        targets = []

        def walk(node, prefix):
            if isinstance(node, dict):
                for key, v in node.items():
                    walk(v, prefix + [key])
            elif isinstance(node, list):
                for i, v in enumerate(node):
                    walk(v, prefix + [i])
            elif isinstance(node, (int, float)) and not isinstance(node, bool):
                if any(p in prefix for p in paths):
                    targets.append(prefix)

        walk(d, [])
        if not targets:
            return
        for _ in range(rng.randint(1, 3)):
            path = rng.choice(targets)
            node = d
            for p in path[:-1]:
                node = node[p]
            node[path[-1]] = rng.choice(HUGE)
        emit(seed, f"huge{k}", json.dumps(d))


for seed in seeds["json"]:
    data = seed.read_bytes()
    truncations(seed, data)
    bit_flips(seed, data)
    huge_json_numbers(seed, json.loads(data), ["render", "objects", "camera", "materials"])

for seed in seeds["gltf"]:
    data = seed.read_bytes()
    truncations(seed, data)
    bit_flips(seed, data)
    doc = json.loads(data)
    huge_json_numbers(seed, doc, ["accessors", "bufferViews", "buffers", "nodes", "meshes", "images", "textures"])

for seed in seeds["glb"]:
    data = seed.read_bytes()
    truncations(seed, data)
    bit_flips(seed, data)
    # Chunk lengths and the JSON's counts made huge.
    json_len = struct.unpack_from("<I", data, 12)[0]
    for k, value in enumerate([2**31 - 1, 2**32 - 1, len(data) * 4]):
        b = bytearray(data)
        struct.pack_into("<I", b, 12 if k != 2 else 8, value)  # JSON chunk length or total length
        emit(seed, f"hugechunk{k}", bytes(b))
    doc = json.loads(data[20:20 + json_len])
    for k in range(per_kind):
        d = json.loads(json.dumps(doc))
        acc = rng.choice(d["accessors"])
        acc[rng.choice(["count", "byteOffset"])] = rng.choice(HUGE)
        text = json.dumps(d).encode()
        text += b" " * (-len(text) % 4)
        b = bytearray(data[:12]) + struct.pack("<I", len(text)) + data[16:20] + text + data[20 + json_len:]
        struct.pack_into("<I", b, 8, len(b))
        emit(seed, f"hugeaccessor{k}", bytes(b))

for seed in seeds["obj"]:
    data = seed.read_bytes()
    truncations(seed, data)
    bit_flips(seed, data)
    lines = data.decode().splitlines()
    for k in range(per_kind):
        ls = list(lines)
        faces = [i for i, l in enumerate(ls) if l.startswith("f ")]
        i = rng.choice(faces)
        parts = ls[i].split()
        j = rng.randrange(1, len(parts))
        parts[j] = str(rng.choice(HUGE))
        ls[i] = " ".join(parts)
        emit(seed, f"hugeindex{k}", "\n".join(ls) + "\n")

print(f"make_corrupt_corpus: wrote {len(written)} files to {out}")
