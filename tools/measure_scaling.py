#!/usr/bin/env python3
"""Scaling of `ntraycer render`: time and memory against triangle count (generated .glb meshes
from scripts/gen_big_mesh.py, 10k to 4M triangles), against resolution and spp (the Cornell box),
threads 1 -> 2, and the time to first sample (process start to the first pass: start-up, parse,
load, flatten, BVH) of a 1.3M-triangle .glb. Prints Markdown tables. Images are written as PFM
(ntraycer's own writer), so the OpenImageIO module, which other formats load in the background
while the render runs, does not share the cores with the phases measured; the time to first
sample is given for .pfm and .exr.
Usage: measure_scaling.py path/to/ntraycer [work folder, default build/scaling]"""
import pathlib
import re
import subprocess
import sys
import time

exe = sys.argv[1]
work = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "build/scaling")
src = pathlib.Path(__file__).resolve().parent.parent
work.mkdir(parents=True, exist_ok=True)


def render(scene, *args, out="out.pfm"):
    t = time.perf_counter()
    p = subprocess.run([exe, "render", str(scene), "-o", str(work / out), *map(str, args)],
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    err = p.stderr
    phases = {k: float(v) for k, v in
              re.findall(r"(parse|load|flatten|bvh build|render|write) ([0-9.]+)s", err)}
    phases["first sample"] = float(re.search(r"first sample ([0-9.]+)s after start", err).group(1))
    rss = float(re.search(r"peak resident ([0-9.]+) MiB", err).group(1))
    return wall, phases, rss


def mesh(tris):
    d = work / f"mesh{tris}"
    f = d / "bigmesh.glb"
    if not f.exists():
        subprocess.run([sys.executable, str(src / "scripts/gen_big_mesh.py"), str(d), str(tris)],
                       check=True, capture_output=True)
    return f


print("### Triangle count (a .glb rendered directly, 256x256, 16 spp, 2 threads, best of 2)\n")
print("| triangles | load | flatten | BVH build | render | peak resident memory |")
print("|---|---|---|---|---|---|")
for tris in (10_000, 100_000, 1_000_000, 4_000_000):
    # Best of 2 processes: the first touch of a freshly written mesh file is noisy here.
    wall, ph, rss = min((render(mesh(tris), "--width", 256, "--height", 256, "--spp", 16)
                         for _ in range(2)), key=lambda r: r[0])
    print(f"| {tris:,} | {ph['load']:.3f} s | {ph['flatten']:.3f} s | {ph['bvh build']:.3f} s | "
          f"{ph['render']:.2f} s | {rss:.0f} MiB |")

cornell = src / "scenes/cornell.json"
print("\n### Resolution (Cornell box, 16 spp, 2 threads)\n")
print("| image | render | samples/s |")
print("|---|---|---|")
for side in (128, 256, 512, 1024):
    wall, ph, rss = render(cornell, "--width", side, "--height", side, "--spp", 16)
    print(f"| {side}x{side} | {ph['render']:.2f} s | {side * side * 16 / ph['render']:.3g} |")

print("\n### Samples per pixel (Cornell box, 256x256, 2 threads)\n")
print("| spp | render | per sample |")
print("|---|---|---|")
for spp in (4, 16, 64, 256):
    wall, ph, rss = render(cornell, "--width", 256, "--height", 256, "--spp", spp)
    print(f"| {spp} | {ph['render']:.2f} s | {ph['render'] / spp * 1e3:.1f} ms |")

print("\n### Threads (render phase; ratio = 1-thread time / 2-thread time)\n")
print("| scene | 1 thread | 2 threads | speed-up |")
print("|---|---|---|---|")
for name, scene, args in (("Cornell box 256x256, 32 spp", cornell, ["--width", 256, "--height", 256, "--spp", 32]),
                          ("1M-triangle mesh 256x256, 16 spp", mesh(1_000_000), ["--width", 256, "--height", 256, "--spp", 16])):
    t1 = render(scene, *args, "--threads", 1)[1]["render"]
    t2 = render(scene, *args, "--threads", 2)[1]["render"]
    print(f"| {name} | {t1:.2f} s | {t2:.2f} s | {t1 / t2:.2f} |")

big = mesh(1_300_000)
print(f"\n### Time to first sample (1.3M-triangle .glb, best of 3 processes)\n")
print("| output | first sample after | load | flatten | BVH | write | process start to exit |")
print("|---|---|---|---|---|---|---|")
for ext in ("pfm", "exr"):
    runs = [render(big, "--width", 1, "--height", 1, "--spp", 1, out=f"out.{ext}") for _ in range(3)]
    wall, ph, rss = min(runs, key=lambda r: r[1]["first sample"])
    print(f"| .{ext} | **{ph['first sample']:.2f} s** | {ph['load']:.3f} s | {ph['flatten']:.3f} s | "
          f"{ph['bvh build']:.3f} s | {ph['write']:.3f} s | {wall:.2f} s |")
