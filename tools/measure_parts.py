#!/usr/bin/env python3
"""Measures what splitting a frame into parts costs: the fixed cost of one part process (start-up,
parse, load, BVH, write), the render time per sample, the merge time against the part count, and
two part processes side by side on this machine's cores. Prints a Markdown table and the model
    T(P parts on N machines) = ceil(P / N) * (T_render / P + t_part) + T_merge(P).
Usage: measure_parts.py path/to/ntraycer SCENE [--width W --height H --spp S]"""
import argparse
import pathlib
import subprocess
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("exe")
ap.add_argument("scene")
ap.add_argument("--width", type=int, default=512)
ap.add_argument("--height", type=int, default=512)
ap.add_argument("--spp", type=int, default=64)
a = ap.parse_args()
size = ["--width", str(a.width), "--height", str(a.height)]


def timed(cmds):
    """Run commands concurrently; wall seconds."""
    t = time.perf_counter()
    ps = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for c in cmds]
    for p in ps:
        _, err = p.communicate()
        if p.returncode:
            raise SystemExit(f"failed: {err}")
    return time.perf_counter() - t


def best(cmds, n=3):
    return min(timed(cmds) for _ in range(n))


with tempfile.TemporaryDirectory() as tmp:
    tmp = pathlib.Path(tmp)
    render = [a.exe, "render", a.scene, *size, "-q"]
    t_one_sample = best([[*render, "-o", str(tmp / "p1.exr"), "--samples", "0:1", "--threads", "1"]])
    t_full_1thread = best([[*render, "-o", str(tmp / "f.exr"), "--samples", f"0:{a.spp}", "--threads", "1"]], 1)
    per_sample = (t_full_1thread - t_one_sample) / (a.spp - 1)
    t_part = t_one_sample - per_sample
    two_side_by_side = best([[*render, "-o", str(tmp / f"h{i}.exr"), "--samples", f"{i}/2", "--spp", str(a.spp),
                              "--threads", "1"] for i in range(2)], 1)
    t_two_threads = best([[*render, "-o", str(tmp / "t.exr"), "--spp", str(a.spp), "--threads", "2"]], 1)
    rows = []
    for parts in (2, 4, 8, 16, 32):
        files = []
        for i in range(parts):
            f = tmp / f"m{parts}-{i}.exr"
            subprocess.run([*render, "-o", str(f), "--samples", f"{i}:{i + 1}", "--threads", "2"], check=True)
            files.append(str(f))
        t_merge = best([[a.exe, "merge", *files, "-o", str(tmp / "merged.exr"), "-q"]])
        rows.append((parts, t_merge))

print(f"scene {a.scene} at {a.width}x{a.height}, {a.spp} spp")
print(f"- fixed cost of a part process t_part (start-up, parse, load, BVH, write): {t_part:.3f} s")
print(f"- render time of one sample in every pixel, 1 thread: {per_sample:.3f} s "
      f"(whole frame {t_full_1thread:.2f} s on 1 thread)")
print(f"- one process, 2 threads: {t_two_threads:.2f} s; two 1-thread parts side by side: {two_side_by_side:.2f} s")
print()
print("| parts | merge time (s) | merge per part (s) | predicted frame time on 1 machine x 1 thread (s) | on 16 machines (s) |")
print("|---|---|---|---|---|")
t_render = per_sample * a.spp
for parts, t_merge in rows:
    one = parts * (t_render / parts + t_part) + t_merge
    sixteen = -(-parts // 16) * (t_render / parts + t_part) + t_merge
    print(f"| {parts} | {t_merge:.3f} | {t_merge / parts:.4f} | {one:.2f} | {sixteen:.2f} |")
print()
print(f"largest sensible split: parts whose render time stays above t_part, P <= T_render / t_part = "
      f"{t_render / t_part:.0f} for this frame on one thread per part")
