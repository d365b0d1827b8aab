#!/usr/bin/env python3
"""Interrupts, checkpoints, resume, parts and merge, bounded resources, through the CLI.
Usage: reliability_test.py path/to/ntraycer source_dir"""
import json
import pathlib
import shutil
import signal
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from checks import Checks, Watched  # noqa: E402

exe, src = sys.argv[1], pathlib.Path(sys.argv[2]).resolve()
check = Checks('reliability_test')


def run(*args):
    p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def exr_attributes(path):
    """Header attributes of an OpenEXR file: {name: (type, raw bytes)}."""
    data = pathlib.Path(path).read_bytes()
    assert data[:4] == b"\x76\x2f\x31\x01", "not OpenEXR"
    at, attrs = 8, {}
    while data[at] != 0:
        name_end = data.index(b"\0", at)
        type_end = data.index(b"\0", name_end + 1)
        size = struct.unpack_from("<i", data, type_end + 1)[0]
        value = data[type_end + 5:type_end + 5 + size]
        attrs[data[at:name_end].decode()] = (data[name_end + 1:type_end].decode(), value)
        at = type_end + 5 + size
    return attrs


def exr_int(attrs, name):
    return struct.unpack("<i", attrs[name][1])[0]


def start(*args):
    return Watched([exe, *args])


FIRST_PASS = "render: first pass completed"
FINISHING = "finishing with the completed samples"


def interrupted_render(sig, out, *args):
    """Starts a render to `out`, sends `sig` once the renderer reports its first completed pass
    (from then on an interrupt writes the completed samples), and returns (the pass was
    reported, exit code, stderr)."""
    p = start("render", cornell, "-o", out, *args)
    reported = p.wait_for(FIRST_PASS)
    p.send(sig)
    rc, err = p.finish()
    return reported, rc, err


cornell = src / "scenes/cornell.json"
small = ["--width", 48, "--height", 36, "--max-depth", 6]
with tempfile.TemporaryDirectory() as tmp:
    tmp = pathlib.Path(tmp)

    # SIGINT: the completed samples are written, exit code 130, spp and interrupted in metadata.
    out = tmp / "int.exr"
    reported, rc, err = interrupted_render(signal.SIGINT, out, *small, "--spp", 1000000)
    check("SIGINT: the first pass is reported", reported, err)
    check("SIGINT: exit code 130", rc == 130, f"rc={rc} {err}")
    check("SIGINT: image of the completed samples", out.exists() and "completed samples per pixel" in err, err)
    if out.exists():
        a = exr_attributes(out)
        spp = exr_int(a, "ntraycer:spp")
        check("SIGINT: metadata spp and interrupted", 0 < spp < 1000000 and exr_int(a, "ntraycer:interrupted") == 1
              and f"holds the {spp} completed" in err, f"spp={spp} {err}")
    check("SIGINT: no temporary files", not list(tmp.glob(".ntraycer-tmp-*")))

    # SIGTERM: 143. Two SIGINTs: quit at once, no output, no temporary files.
    _, rc, err = interrupted_render(signal.SIGTERM, tmp / "term.png", *small, "--spp", 1000000)
    check("SIGTERM: exit code 143 and an image", rc == 143 and (tmp / "term.png").exists(), f"{rc} {err}")
    # The second SIGINT is sent once the renderer says it is finishing after the first. Writing
    # the 2000x1500 PNG of the completed samples takes about half a second, so the second one
    # comes while it is written; should the test process be held up that long, the image must
    # be whole, and the pair is sent again.
    for attempt in range(3):
        (tmp / "twice.png").unlink(missing_ok=True)
        p = start("render", cornell, "-o", tmp / "twice.png", "--width", 2000, "--height", 1500,
                  "--max-depth", 2, "--spp", 1000000)
        check("second SIGINT: first pass reported", p.wait_for(FIRST_PASS))
        p.send(signal.SIGINT)
        check("second SIGINT: the first is acknowledged", p.wait_for(FINISHING))
        p.send(signal.SIGINT)
        rc, err = p.finish()
        if not (tmp / "twice.png").exists():
            break
        check(f"second SIGINT too late (attempt {attempt}): the image written is whole",
              "completed samples per pixel" in err and (tmp / "twice.png").read_bytes()[-8:-4] == b"IEND", err)
    check("second SIGINT: exit 130 at once", rc == 130, f"{rc} {err}")
    check("second SIGINT: no broken output", not (tmp / "twice.png").exists() and not list(tmp.glob(".ntraycer-tmp-*")),
          str(list(tmp.iterdir())))

    # Checkpoint, interrupt, resume twice: equals the uninterrupted render byte for byte.
    args = ["--spp", 300, *small]
    rc, _, err = run("render", cornell, "-o", tmp / "whole.pfm", *args, "-q")
    check("uninterrupted render", rc == 0, err)
    ck = tmp / "r.pfm.ntckpt"
    for attempt in range(2):
        p = start("render", cornell, "-o", tmp / "r.pfm", *args, "--checkpoint", "1s",
                  *(["--resume"] if attempt else []))
        p.wait_for(FIRST_PASS)
        p.send(signal.SIGINT)
        rc, err = p.finish()
        check(f"checkpointed run {attempt} interrupted", rc in (0, 130) and ck.exists(), f"{rc} {err}")
    rc, _, err = run("render", cornell, "-o", tmp / "r.pfm", *args, "--resume", "-q")
    check("resumed render completes", rc == 0, err)
    check("resumed render equals the uninterrupted one bit for bit",
          (tmp / "r.pfm").read_bytes() == (tmp / "whole.pfm").read_bytes())
    rc, _, err = run("render", cornell, "-o", tmp / "r.pfm", *args, "--resume", "--seed", 99)
    check("resume with other settings refused", rc == 1 and "other settings" in err, err)
    changed = tmp / "changed.json"
    changed.write_text(cornell.read_text().replace('"spp"', ' "spp"', 1))
    rc, _, err = run("render", changed, "-o", tmp / "r.pfm", *args, "--resume", "--checkpoint-file", ck)
    check("resume of a changed scene refused", rc == 1 and "different scene" in err, err)
    rc, _, err = run("render", cornell, "-o", tmp / "none.pfm", *args, "--resume")
    check("resume without a checkpoint", rc == 1 and "no checkpoint" in err, err)
    ck.write_bytes(ck.read_bytes()[:1000])
    rc, _, err = run("render", cornell, "-o", tmp / "r.pfm", *args, "--resume")
    check("truncated checkpoint refused", rc == 1 and "truncated" in err, err)

    # Outputs never overwrite inputs; the folder must exist.
    scene_copy = tmp / "scene.json"
    shutil.copy(cornell, scene_copy)
    before = scene_copy.read_bytes()
    rc, _, err = run("render", scene_copy, "-o", tmp / "scene.json.png", *small, "--spp", 1, "--checkpoint-file", scene_copy, "--checkpoint", "1m")
    check("checkpoint over the scene refused", rc == 1 and "overwrite the input" in err and scene_copy.read_bytes() == before, err)
    rc, _, err = run("render", cornell, "-o", tmp / "tex.png", "--width", 4, "--height", 4, "--spp", 1, "-q")
    doc = json.loads((src / "tests/data/gltf/texture_normalized_uv.gltf").read_text())
    doc["images"] = [{"uri": "tex.png"}]
    (tmp / "textured.gltf").write_text(json.dumps(doc))
    tex_before = (tmp / "tex.png").read_bytes()
    rc, _, err = run("render", tmp / "textured.gltf", "-o", tmp / "tex.png", "--width", 8, "--height", 8, "--spp", 1)
    check("output over a texture refused", rc == 1 and "an input of the scene" in err and (tmp / "tex.png").read_bytes() == tex_before, err)
    rc, _, err = run("render", cornell, "-o", tmp / "no/such/dir/x.png", *small, "--spp", 1)
    check("missing output folder", rc == 1 and "does not exist" in err, err)

    # Memory limit: refused before allocating, with the estimate.
    rc, _, err = run("render", cornell, "-o", tmp / "m.png", "--width", 4000, "--height", 4000, "--spp", 1, "--max-memory", "100M")
    check("memory limit", rc == 1 and "over the memory limit" in err and "film" in err and not (tmp / "m.png").exists(), err)
    inst = {"version": 1, "render": {"width": 8, "height": 8, "spp": 1},
            "camera": {"type": "pinhole", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
            "materials": {"m": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}},
            "objects": [{"type": "gltf", "file": str(src / "assets/blender/cornell.glb"),
                         "transform": {"translate": [i, 0, 0]}} for i in range(2000)]}
    (tmp / "inst.json").write_text(json.dumps(inst))
    rc, _, err = run("render", tmp / "inst.json", "-o", tmp / "inst.png", "--max-memory", "5M")
    check("instancing beyond the memory limit", rc == 1 and "primitives after instancing" in err, err)
    rc, _, err = run("render", cornell, "-o", tmp / "m.png", "--max-memory", "lots")
    check("bad --max-memory is a usage error", rc == 2, err)

    # Parts and merge.
    rc, _, err = run("render", cornell, "-o", tmp / "full.pfm", "--spp", 8, *small, "-q")
    for i in range(3):
        rc, _, err = run("render", cornell, "-o", tmp / f"tile{i}.exr", "--tile", f"{i}/3", "--spp", 8, *small, "-q")
        check(f"tile part {i}", rc == 0, err)
    a = exr_attributes(tmp / "tile1.exr")
    check("part metadata", exr_int(a, "ntraycer:part") == 1 and exr_int(a, "ntraycer:sample_end") == 8
          and "ntraycer:scene_hash" in a and "ntraycer:settings" in a and "ntraycer:version" in a, str(a.keys()))
    rc, _, err = run("merge", *[tmp / f"tile{i}.exr" for i in range(3)], "-o", tmp / "merged.pfm")
    check("tile merge equals the single render", rc == 0 and (tmp / "merged.pfm").read_bytes() == (tmp / "full.pfm").read_bytes(), err)
    rc, _, err = run("merge", tmp / "tile0.exr", tmp / "tile2.exr", "-o", tmp / "gap.pfm")
    check("merge with a missing tile", rc == 1 and "no samples" in err and not (tmp / "gap.pfm").exists(), err)
    run("render", cornell, "-o", tmp / "s0.exr", "--samples", "0:3", *small, "-q")
    run("render", cornell, "-o", tmp / "s1.exr", "--samples", "3:8", *small, "-q")
    rc, _, err = run("merge", tmp / "s0.exr", tmp / "s1.exr", "-o", tmp / "ms.png")
    check("sample-range merge", rc == 0 and "merged 2 parts" in err, err)
    rc, _, err = run("merge", tmp / "s0.exr", tmp / "tile1.exr", "-o", tmp / "x.png")
    check("overlapping parts refused", rc == 1 and "both hold samples [0, 3)" in err, err)
    run("render", cornell, "-o", tmp / "seed.exr", "--samples", "3:8", "--seed", 5, *small, "-q")
    rc, _, err = run("merge", tmp / "s0.exr", tmp / "seed.exr", "-o", tmp / "x.png")
    check("parts of other settings refused", rc == 1 and "different render settings" in err, err)
    # Refused while the OpenImageIO module (for the .png) was still loading in the background:
    # such exits crashed in 3 of 30 runs before main waited for the load (24 runs catch that
    # rate with 92 % probability).
    codes = [run("merge", tmp / "s0.exr", tmp / "seed.exr", "-o", tmp / "x.png")[0] for _ in range(24)]
    check("refused merges exit cleanly while a module loads (24 runs)", codes == [1] * 24, str(codes))
    rc, _, err = run("merge", tmp / "whole.pfm", "-o", tmp / "x.png")
    check("a non-part refused", rc == 1 and "not a usable part file" in err or "cannot read" in err, err)
    rc, _, err = run("render", cornell, "-o", tmp / "p.png", "--samples", "0:4")
    check("part to a non-EXR is a usage error", rc == 2 and ".exr" in err, err)
    rc, _, err = run("render", cornell, "-o", tmp / "p.exr", "--samples", "4:2")
    check("bad --samples", rc == 2 and "BEGIN:END" in err, err)
    rc, _, err = run("render", cornell, "-o", tmp / "p.exr", "--region", "0,0,9999,4")
    check("bad --region", rc == 2 and "inside the" in err, err)
    rc, _, err = run("merge", tmp / "s0.exr", tmp / "s1.exr", "-o", tmp / "s0.exr")
    check("merge output over a part refused", rc == 1 and "overwrite" in err, err)

check.finish()
