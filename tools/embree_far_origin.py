#!/usr/bin/env python3
"""Hits far from the world origin: ours, Embree's default and Embree's robust mode, against the
exact closest hit. The bench's bumpy sphere and its rays are scaled by --scale and moved by
--offset along every axis (in float64, then rounded to float32, the same input for every
tracer); ntraycer_bench --embree traces them with ours and with Embree (once as Embree builds
by default, once with NT_EMBREE_ROBUST=1, RTC_SCENE_FLAG_ROBUST), and every ray on which a
tracer and ours disagree is traced again in float64 against every triangle (Moller-Trumbore;
a hit within 1e-4 relative of the exact t counts as right). Needs numpy and a bench built with
libembree-dev.

  /usr/bin/python3 tools/embree_far_origin.py --bench build/ntraycer_bench
      [--triangles 1000000] [--rays 1000000] [--scale 1000] [--offset 1e6] [--out build/far]

Prints, per ray kind and Embree mode, how many rays differ from ours and on how many of those
the exact hit is ours or Embree's. With --check (CTest bench.embree_far_origin), exits 1 unless
the exact hit is ours on every such ray and robust Embree differs from ours on none.
"""
import argparse
import os
import pathlib
import subprocess
import sys

import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("--bench", required=True)
ap.add_argument("--triangles", type=int, default=1000000)
ap.add_argument("--rays", type=int, default=1000000)
ap.add_argument("--scale", type=float, default=1000.0)
ap.add_argument("--offset", type=float, default=1e6)
ap.add_argument("--out", default="build/far")
ap.add_argument("--check", action="store_true",
                help="exit 1 unless ours has the exact hit on every ray where a tracer differs from ours, "
                     "and Embree's robust mode differs nowhere but on ties")
args = ap.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)

HIT = np.dtype([("f", "<u4"), ("t", "<f4"), ("p", "<u4")])


def run(cmd, env=None):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        sys.exit(f"embree_far_origin: {' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stderr}")
    return r.stdout


def read_mesh(path):
    b = path.read_bytes()
    nv, nt = (int(x) for x in np.frombuffer(b[8:24], np.uint64))
    pos = np.frombuffer(b[24:24 + 12 * nv], np.float32).reshape(-1, 3)
    tri = np.frombuffer(b[24 + 12 * nv:], np.uint32).reshape(-1, 3)
    return b[:24], pos, tri


def moved(kind):
    """The bench's mesh and `kind` rays, scaled and moved; returns the two paths."""
    m0, r0 = out / "mesh.ntmesh", out / f"{kind}.ntrays"
    run([args.bench, "--triangles", str(args.triangles), "--ray-kind", kind, "--ray-count", str(args.rays),
         "--threads", "1", "--save-mesh", str(m0), "--save-rays", str(r0)])
    head, pos, tri = read_mesh(m0)
    m1 = out / "mesh_far.ntmesh"
    far = (pos.astype(np.float64) * args.scale + args.offset).astype(np.float32)
    m1.write_bytes(head + far.tobytes() + tri.tobytes())
    rb = r0.read_bytes()
    rays = np.frombuffer(rb[16:], np.float32).reshape(-1, 8).astype(np.float64)
    rays[:, 0:3] = rays[:, 0:3] * args.scale + args.offset
    rays[:, 6:8] *= args.scale  # tnear, tfar: the directions keep their length
    r1 = out / f"{kind}_far.ntrays"
    r1.write_bytes(rb[:16] + rays.astype(np.float32).tobytes())
    return m1, r1


def exact_hits(mesh_path, rays_path, which):
    """float64 closest hit (t, or inf) of the rays `which`."""
    _, pos, tri = read_mesh(mesh_path)
    p = pos.astype(np.float64)
    v0, e1, e2 = p[tri[:, 0]], p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    rays = np.frombuffer(rays_path.read_bytes()[16:], np.float32).reshape(-1, 8).astype(np.float64)
    res = {}
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in which:
            o, d, tn, tf = rays[i, 0:3], rays[i, 3:6], rays[i, 6], rays[i, 7]
            pv = np.cross(d, e2)
            det = np.einsum("ij,ij->i", e1, pv)
            tv = o - v0
            u = np.einsum("ij,ij->i", tv, pv) / det
            qv = np.cross(tv, e1)
            v = (qv @ d) / det
            t = np.einsum("ij,ij->i", e2, qv) / det
            ok = (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= tn) & (t <= tf)
            res[i] = float(t[ok].min()) if ok.any() else np.inf
    return res


def right(h, t):
    if not np.isfinite(t):
        return not (h["f"] & 1)
    return bool(h["f"] & 1) and abs(float(h["t"]) - t) <= 1e-4 * abs(t)


failures = []
print(f"bumpy sphere of {args.triangles} triangles scaled by {args.scale:g} and moved by {args.offset:g}"
      f" on each axis, {args.rays} rays per kind")
print("| rays | Embree mode | rays that differ from ours | exact hit is ours | exact hit is Embree's |")
print("|---|---|---|---|---|")
for kind in ("primary", "incoherent"):
    mesh, rays = moved(kind)
    for mode, robust in (("default", "0"), ("robust", "1")):
        ours, theirs = out / f"{kind}_ours.nthits", out / f"{kind}_embree_{mode}.nthits"
        env = dict(os.environ, NT_EMBREE_ROBUST=robust)
        run([args.bench, "--mesh", str(mesh), "--rays", str(rays), "--threads", "1", "--embree",
             "--out", str(ours), "--embree-out", str(theirs)], env)
        a = np.frombuffer(ours.read_bytes()[16:], HIT)
        b = np.frombuffer(theirs.read_bytes()[16:], HIT)
        ha, hb = (a["f"] & 1) == 1, (b["f"] & 1) == 1
        ta, tb = a["t"].astype(np.float64), b["t"].astype(np.float64)
        with np.errstate(invalid="ignore"):
            same_t = ha & hb & (np.abs(ta - tb) <= 1e-4 * np.abs(tb))
        differ = np.nonzero((ha != hb) | (ha & hb & ~same_t))[0]
        ex = exact_hits(mesh, rays, differ)
        n_ours = sum(right(a[i], ex[i]) for i in differ)
        n_theirs = sum(right(b[i], ex[i]) for i in differ)
        print(f"| {kind} | {mode} | {len(differ)} | {n_ours} | {n_theirs} |", flush=True)
        if n_ours != len(differ):
            failures.append(f"{kind}, Embree {mode}: ours misses the exact hit on {len(differ) - n_ours} rays")
        if robust == "1" and len(differ):
            failures.append(f"{kind}: robust Embree differs from ours on {len(differ)} rays")
if args.check and failures:
    sys.exit("embree_far_origin: " + "; ".join(failures))
