#!/usr/bin/env python3
"""Render speed against the BVH's leaf grouping: a Cornell box around a bumpy sphere of N
triangles (scripts/gen_big_mesh.py, as OBJ), rendered with NTRAYCER_BVH_LEAF_GROUP=1 (a node
visit costs one triangle test) and =8 (leaves costed in groups of eight), alternating, one
thread. Prints samples per second (median of the repeats) and the ratio for each size.

  python3 tools/leaf_group_scenes.py --ntraycer build/ntraycer [--sizes 8000,128000,1000000]
      [--out build/leafgroups] [--spp 64] [--repeats 4] [--cpu 0] [--open]

--open renders the mesh's .glb on its own instead (the renderer's default camera and sky): an
open scene, where most bounce rays escape, as the bench's incoherent rays do.

--cpu pins every render to that CPU (taskset): on the project's VM the host slows one vCPU at
a time, so unpinned runs mix two speed levels. The scenes and meshes are written under --out
(not committed: the 1M mesh is 74 MB as OBJ).
"""
import argparse
import json
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

ap = argparse.ArgumentParser()
ap.add_argument("--ntraycer", required=True)
ap.add_argument("--sizes", default="8000,16000,32000,64000,128000,256000,512000,1000000")
ap.add_argument("--out", default="build/leafgroups")
ap.add_argument("--spp", type=int, default=64)
ap.add_argument("--size", type=int, default=128, help="image width and height")
ap.add_argument("--repeats", type=int, default=4)
ap.add_argument("--cpu", type=int, default=None)
ap.add_argument("--groups", default="1,8", help="the two NTRAYCER_BVH_LEAF_GROUP values compared")
ap.add_argument("--open", action="store_true", help="the mesh alone under the sky, not in the Cornell box")
args = ap.parse_args()

out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)
groups = [g.strip() for g in args.groups.split(",")]
cornell = json.loads((ROOT / "scenes" / "cornell.json").read_text())


def make_scene(n):
    mesh_dir = out / f"mesh{n}"
    obj = mesh_dir / "bigmesh.obj"
    if not obj.exists():
        subprocess.run([sys.executable, str(ROOT / "scripts" / "gen_big_mesh.py"), str(mesh_dir), str(n)],
                       check=True, stdout=subprocess.DEVNULL)
    if args.open:
        return mesh_dir / "bigmesh.glb"
    s = json.loads(json.dumps(cornell))
    s.pop("$schema", None)
    s["render"].update(width=args.size, height=args.size, spp=args.spp)
    # The two spheres make way for the mesh, a white bumpy sphere of radius 120 on the floor.
    s["objects"] = [o for o in s["objects"] if o["type"] != "sphere"]
    s["objects"].append({"type": "mesh", "file": os.path.relpath(obj, out),
                         "transform": {"scale": 120, "translate": [278, 150, 278]}, "material": "white"})
    path = out / f"cornell_mesh{n}.json"
    path.write_text(json.dumps(s, indent=1))
    return path


def render(scene, group):
    cmd = [args.ntraycer, "render", str(scene), "-o", str(out / "last.pfm"), "--threads", "1"]
    if args.open:  # a model file renders with the defaults: set what the scene file sets
        cmd += ["--spp", str(args.spp), "--width", str(args.size), "--height", str(args.size)]
    if args.cpu is not None and shutil.which("taskset"):
        cmd = ["taskset", "-c", str(args.cpu)] + cmd
    env = dict(os.environ, NTRAYCER_BVH_LEAF_GROUP=group)
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    m = re.search(r"^speed: ([0-9.e+]+) samples/s", r.stderr, re.M)
    scene_line = re.search(r"^scene: (\d+) primitives", r.stderr, re.M)
    if not m or not scene_line:
        sys.exit(f"leaf_group_scenes: no speed line in the output of {' '.join(cmd)}")
    return float(m.group(1)), int(scene_line.group(1))


print(f"{'triangles':>10} {'primitives':>10} " + " ".join(f"{'group ' + g + ' samples/s':>22}" for g in groups)
      + f" {'ratio ' + groups[0] + '/' + groups[1]:>10}")
for n in [int(x) for x in args.sizes.split(",")]:
    scene = make_scene(n)
    speeds = {g: [] for g in groups}
    prims = 0
    for _ in range(args.repeats):
        for g in groups:
            v, prims = render(scene, g)
            speeds[g].append(v)
    med = {g: statistics.median(speeds[g]) for g in groups}
    cells = " ".join(f"{med[g]:>12.3e} ({min(speeds[g]):.2e}-{max(speeds[g]):.2e})" for g in groups)
    print(f"{n:>10} {prims:>10} {cells} {med[groups[0]] / med[groups[1]]:>10.3f}", flush=True)
