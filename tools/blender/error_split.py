"""Where an image's error sits: relMSE (eps 0.01) against a reference, the share of it held by the
worst 0.1 % and 1 % of pixels (fireflies), and the median pixel's error. Run with Blender's
Python (it has numpy and reads EXR):

    blender -b --factory-startup --python tools/blender/error_split.py -- IMAGE REF [IMAGE REF ...]

e.g. with the files tools/blender/cycles_compare.py leaves in its --out folder:
    ... -- build/cycles/cycles.exr build/cycles/cycles_ref.exr \\
           build/cycles/ntraycer.exr build/cycles/ntraycer_ref.exr
"""
import sys

import bpy
import numpy as np

args = sys.argv[sys.argv.index("--") + 1:]
if len(args) < 2 or len(args) % 2:
    sys.exit("error_split.py: give IMAGE REF pairs")


def load(path):
    im = bpy.data.images.load(path)
    w, h = im.size
    return np.array(im.pixels[:], dtype=np.float64).reshape(h, w, 4)[:, :, :3]


for img, ref in zip(args[0::2], args[1::2]):
    x, r = load(img), load(ref)
    if x.shape != r.shape:
        sys.exit(f"error_split.py: {img} and {ref} differ in size")
    e = ((x - r) ** 2 / (r ** 2 + 0.01)).mean(axis=2).ravel()
    worst = np.sort(e)[::-1]
    n = worst.size
    total = max(worst.sum(), 1e-300)
    print(f"error_split: {img}: relMSE {e.mean():.5f}; worst 0.1% of pixels hold "
          f"{100 * worst[: max(1, n // 1000)].sum() / total:.0f}%, worst 1% "
          f"{100 * worst[: max(1, n // 100)].sum() / total:.0f}%; median pixel {np.median(e):.4f}; "
          f"mean {x.mean():.5f} (reference {r.mean():.5f})")
