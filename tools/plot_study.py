#!/usr/bin/env python3
"""Draws the pictures of an `ntraycer study` folder with matplotlib (Debian: python3-matplotlib):
error_vs_time.png (log-log relMSE against render time, one curve per configuration, dashed: the
half-buffer estimate) and equal_time.png (each configuration's image at the equal-time budget
beside the reference).   python3 tools/plot_study.py STUDY_DIR"""
import csv
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

d = pathlib.Path(sys.argv[1])
rows = list(csv.DictReader(open(d / "study.csv")))
meta = json.loads((d / "study.json").read_text())
fig, ax = plt.subplots(figsize=(7, 5))
configs = sorted({r["config"] for r in rows if r["axis"] == "spp"})
for c in configs:
    rs = [r for r in rows if r["config"] == c]
    t = [float(r["seconds"]) for r in rs]
    line, = ax.loglog(t, [float(r["rel_mse"]) for r in rs], marker="o", ms=3, label=c)
    est = [(float(r["seconds"]), float(r["est_rel_mse"])) for r in rs if float(r["est_rel_mse"]) > 0]
    if est:
        ax.loglog(*zip(*est), ls="--", lw=0.8, color=line.get_color())
ax.set_xlabel("render time [s]")
ax.set_ylabel("relative MSE")
ax.set_title(f"{meta['scene']}: error vs time (dashed: half-buffer estimate)")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(d / "error_vs_time.png", dpi=110)

names = [c.replace("/", "_") for c in configs] + ["reference"]
fig, axes = plt.subplots(1, len(names), figsize=(2.2 * len(names), 2.6))
for a, n in zip(axes, names):
    a.imshow(mpimg.imread(d / f"equal_time_{n}.png"))
    a.set_title(n.replace("_", "\n"), fontsize=8)
    a.axis("off")
fig.suptitle(f"equal time: {meta['equal_time_seconds']:.3g} s of render time each", fontsize=9)
fig.tight_layout()
fig.savefig(d / "equal_time.png", dpi=70)
print("wrote", d / "error_vs_time.png", "and", d / "equal_time.png")
