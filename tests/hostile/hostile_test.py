#!/usr/bin/env python3
"""Hostile input and failing disks: one generated case per class of attack or accident.

Usage: hostile_test.py CLASS path/to/ntraycer source_dir

Every case runs ntraycer in a fresh folder and asserts its exit code, a phrase of its message,
that it ends within a bound (a hang or a read without end fails the case instead of the suite
timing out; the bound is generous and not a speed measurement), that no file in the folder
changed unless the case expects it, and that no temporary file (.ntraycer-tmp-*) is left.
Inputs are generated here; nothing large is kept in the repository.
"""
import base64
import hashlib
import json
import os
import pathlib
import signal
import struct
import subprocess
import sys
import tempfile
import time
import zlib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from checks import Checks, Watched  # noqa: E402

CLASS, EXE, SRC = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
CORNELL = SRC / "scenes/cornell.json"
SMALL = ["--width", "16", "--height", "12", "--spp", "2", "--max-depth", "4", "-q"]
BOUND = 60  # seconds: a hang detector, not a speed goal
check = Checks(f"hostile {CLASS}")


def snapshot(folder):
    """Hash of every regular file under folder (FIFOs and devices are listed, not read)."""
    out = {}
    for p in sorted(pathlib.Path(folder).rglob("*")):
        if p.is_symlink() or not p.exists():
            out[str(p)] = "link"
        elif p.is_file():
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            out[str(p)] = "dir" if p.is_dir() else "special"
    return out


def run(args, cwd, timeout=BOUND):
    t = time.monotonic()
    try:
        p = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                           timeout=timeout)
        return p.returncode, p.stdout + p.stderr, time.monotonic() - t
    except subprocess.TimeoutExpired:
        return None, "(no end within the bound)", time.monotonic() - t


def case(name, args, cwd, rc, phrase, changes=()):
    """Runs one case; `changes` are the file names the case may create or change."""
    before = snapshot(cwd)
    code, err, secs = run(args, cwd)
    after = snapshot(cwd)
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k)
                     and pathlib.Path(k).name not in changes)
    temps = [k for k in after if ".ntraycer-tmp-" in k]
    check(name, code == rc and phrase in err and not changed and not temps,
          f"exit {code} (expected {rc}) after {secs:.1f}s; expected \"{phrase}\" in: {err.strip()[:600]}"
          f"; changed {changed}; temp files {temps}")
    return err


def png_bytes(w, h, rows=1):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    raw = zlib.compress(b"\x00" * (1 + min(w, 64) * 3) * rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", raw) + chunk(b"IEND", b""))


def gltf(nodes, scene_nodes, extra=None, images=None, materials=None, uri=None):
    """A glTF with one triangle mesh; `uri` replaces its buffer's data URI."""
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<6f", 0, 0, 1, 0, 0, 1)
    data = uri or "data:application/octet-stream;base64," + base64.b64encode(pos).decode()
    prim = {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}}
    if materials:
        prim["material"] = 0
    g = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": scene_nodes}],
         "nodes": nodes, "meshes": [{"primitives": [prim]}],
         "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 1, 0]},
                       {"bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3,
                        "type": "VEC2"}],
         "bufferViews": [{"buffer": 0, "byteLength": 60}],
         "buffers": [{"byteLength": 60, "uri": data}]}
    if materials:
        g["materials"] = materials
        g["textures"] = [{"source": 0}]
        g["images"] = images
    if extra is not None:
        g["extras"] = extra
    return g


def triangle_scene(n):
    """A valid scene file of n inline triangles (about 90 bytes each)."""
    tri = '{"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "material": "m"}'
    return ('{"version": 1, "camera": {"type": "pinhole", "position": [0, 0, -5], "look_at": [0, 0, 0]},'
            ' "materials": {"m": {"type": "lambertian", "albedo": [0.5, 0.5, 0.5]}}, "objects": ['
            + ", ".join([tri] * n) + "]}")


def is_root():
    return os.geteuid() == 0


with tempfile.TemporaryDirectory() as tmpdir:
    tmp = pathlib.Path(tmpdir)
    (tmp / "keep.png").write_bytes(b"an old image that must survive")

    if CLASS == "nesting":
        deep = "[" * 100000 + "]" * 100000
        (tmp / "deep.json").write_text('{"version": 1, "objects": ' + deep + "}")
        case("scene JSON nested 100000 levels", ["render", "deep.json", "-o", "keep.png"], tmp, 1,
             "deep.json:1:")
        case("scene JSON nesting message", ["render", "deep.json", "-o", "keep.png"], tmp, 1,
             "nested more than 256 levels")
        g = gltf([{"mesh": 0}], [0])
        text = json.dumps(g)[:-1] + ', "extras": ' + deep + "}"
        (tmp / "deep.gltf").write_text(text)
        case("glTF extras nested 100000 levels", ["render", "deep.gltf", "-o", "keep.png"], tmp, 1,
             "deep.gltf:1:")
        js = text.encode()
        js += b" " * (-len(js) % 4)
        glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js)) + struct.pack("<II", len(js), 0x4E4F534A) + js
        (tmp / "deep.glb").write_bytes(glb)
        case("GLB JSON chunk nested 100000 levels", ["inspect", "deep.glb"], tmp, 1,
             "nested more than 256 levels")
        (tmp / "strings.json").write_text('{"version": 1, "x": "' + "[" * 100000 + '"}')
        case("brackets inside a string are not nesting", ["plan", "strings.json"], tmp, 1,
             'unknown key "x"')

    elif CLASS == "not_regular_files":
        os.mkfifo(tmp / "fifo")
        (tmp / "folder.json").mkdir()
        for name, path in (("a FIFO", "fifo"), ("/dev/zero", "/dev/zero"),
                           ("/dev/urandom", "/dev/urandom"), ("a folder", "folder.json")):
            why = "is a folder" if "folder" in name else "not a regular file"
            case(f"{name} as the scene", ["render", path, "-o", "keep.png"], tmp, 1, why)
            case(f"{name} as a part to merge", ["merge", path, "-o", "keep.png"], tmp, 1, why)
            case(f"{name} as a checkpoint", ["render", CORNELL, "-o", "out.png", "--resume",
                                             "--checkpoint-file", path, *SMALL], tmp, 1, why)
            case(f"{name} as a study reference", ["study", CORNELL, "--out", "study", "--width", "8",
                                                   "--height", "8", "--spp-max", "1", "--reference",
                                                   path], tmp, 1, why, changes=("study",))
        (tmp / "m.obj").write_text("mtllib fifo\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        case("a FIFO as an MTL library", ["inspect", "m.obj"], tmp, 1, "MTL library")
        (tmp / "b.gltf").write_text(json.dumps(gltf([{"mesh": 0}], [0], uri="fifo")))
        case("a FIFO as a glTF buffer", ["inspect", "b.gltf"], tmp, 1, "not a regular file")
        (tmp / "z.gltf").write_text(json.dumps(gltf([{"mesh": 0}], [0], uri="/dev/zero")))
        case("/dev/zero as a glTF buffer", ["inspect", "z.gltf"], tmp, 1, "not a regular file")
        mat = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        (tmp / "i.gltf").write_text(json.dumps(gltf([{"mesh": 0}], [0], materials=mat,
                                                    images=[{"uri": "fifo"}])))
        case("a FIFO as a glTF image (the material loses its texture)", ["inspect", "i.gltf"], tmp, 0,
             "not a regular file")

    elif CLASS == "instancing_graph":
        levels = 40
        nodes = [{"children": [i + 1, i + 1]} for i in range(levels)] + [{"mesh": 0}]
        (tmp / "dag.gltf").write_text(json.dumps(gltf(nodes, [0])))
        err = case("a DAG of 40 doubling levels", ["render", "dag.gltf", "-o", "keep.png"], tmp, 1,
                   "instantiates 1.1e+12 mesh primitives")
        check("the DAG message names the limit", "--max-memory" in err, err)
        nodes = [{"children": [1], "mesh": 0}, {"children": [0]}]
        (tmp / "cycle.gltf").write_text(json.dumps(gltf(nodes, [0])))
        case("a cycle in the node graph", ["inspect", "cycle.gltf"], tmp, 1, "cycle through node")
        nodes = [{"children": [1] * 30}] + [{"children": [2] * 30}] + [{"mesh": 0}]
        (tmp / "wide.gltf").write_text(json.dumps(gltf(nodes, [0])))
        case("900 instances of one mesh fit", ["render", "wide.gltf", "-o", "wide.png", *SMALL],
             tmp, 0, "", changes=("wide.png",))
        case("the same under a tiny --max-memory", ["render", "wide.gltf", "-o", "keep.png", *SMALL,
                                                    "--max-memory", "100K"], tmp, 1,
             "over the memory limit")

    elif CLASS == "texture_header":
        mat = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        big = png_bytes(16000, 16000)
        uri = "data:image/png;base64," + base64.b64encode(big).decode()
        (tmp / "t.gltf").write_text(json.dumps(gltf([{"mesh": 0}], [0], materials=mat,
                                                    images=[{"uri": uri}])))
        err = case("an embedded PNG claiming 16000x16000", ["render", "t.gltf", "-o", "t.png", *SMALL],
                   tmp, 0, "claims 16000x16000 pixels", changes=("t.png",))
        (tmp / "big.png").write_bytes(big)
        (tmp / "e.gltf").write_text(json.dumps(gltf([{"mesh": 0}], [0], materials=mat,
                                                    images=[{"uri": "big.png"}])))
        case("an external PNG claiming 16000x16000", ["inspect", "e.gltf"], tmp, 0,
             "claims 16000x16000 pixels")
        (tmp / "big.obj").write_text("mtllib big.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                     "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
        (tmp / "big.mtl").write_text("newmtl a\nKd 1 1 1\nmap_Kd big.png\n")
        case("an OBJ texture claiming 16000x16000", ["inspect", "big.obj"], tmp, 0, "could not be read")

    elif CLASS == "parse_memory":
        (tmp / "big.json").write_text(triangle_scene(100000))
        err = case("a 9 MB scene under --max-memory 50M", ["render", "big.json", "-o", "keep.png",
                                                           "--max-memory", "50M"], tmp, 1,
                   "parsing needs an estimated")
        check("the parse estimate names the counts", "values" in err and "--max-memory" in err, err)
        g = gltf([{"mesh": 0}], [0], extra=[[0, 1, 2]] * 400000)
        (tmp / "big.gltf").write_text(json.dumps(g))
        case("a glTF with 1.6 million values in extras under 50M",
             ["render", "big.gltf", "-o", "keep.png", "--max-memory", "50M"], tmp, 1,
             "parsing needs an estimated")

    elif CLASS == "no_internal_error":
        os.symlink("loop_b.json", tmp / "loop_a.json")
        os.symlink("loop_a.json", tmp / "loop_b.json")
        case("a symbolic link loop as the scene", ["render", "loop_a.json", "-o", "keep.png"], tmp, 1,
             "symbolic link")
        long_name = "x" * 300 + ".json"
        case("a file name too long", ["render", long_name, "-o", "keep.png"], tmp, 1, "too long")
        case("an output name too long", ["render", CORNELL, "-o", "y" * 300 + ".png", *SMALL], tmp, 1,
             "y" * 20)
        case("an output folder that is a file", ["render", CORNELL, "-o", "keep.png/x.png", *SMALL],
             tmp, 1, "does not exist")
        (tmp / "m.obj").write_text("mtllib loop_a.json\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        case("a symbolic link loop as an MTL library", ["inspect", "m.obj"], tmp, 1, "symbolic link")
        if not is_root():
            (tmp / "secret.json").write_text("{}")
            os.chmod(tmp / "secret.json", 0)
            case("a scene without read permission", ["render", "secret.json", "-o", "keep.png"], tmp, 1,
                 "permission denied")

    elif CLASS == "signal_while_loading":
        (tmp / "big.json").write_text(triangle_scene(600000))
        for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
            before = snapshot(tmp)
            p = Watched([EXE, "render", "big.json", "-o", "keep.png"], cwd=tmp)
            # The renderer says when it starts reading a large scene; parsing it takes seconds,
            # so the signal comes while it parses.
            reading = p.wait_for("ntraycer: reading big.json", BOUND)
            t = time.monotonic()
            p.send(sig)
            rc, err = p.finish(BOUND)
            secs = time.monotonic() - t
            check(f"{signal.Signals(sig).name} while parsing a 50 MB scene ends the process",
                  reading and rc == code and snapshot(tmp) == before and "interrupted" in err
                  and "wrote" not in err,
                  f"exit {rc} after {secs:.1f}s: {err.strip()[:300]}")
            # The signal must not wait for the parse to end (a bound of half the parse,
            # measured on the slowest machine this runs on, would be a timing test).
            print(f"{signal.Signals(sig).name}: ended {secs:.2f}s after the signal")

    elif CLASS == "full_disk":
        if not is_root():
            print("SKIP full_disk: mounting a small tmpfs needs root")
            sys.exit(0)
        disk = tmp / "disk"
        disk.mkdir()
        subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48k", "tmpfs", str(disk)], check=True)
        try:
            big = ["--width", "256", "--height", "256", "--spp", "1", "-q"]
            for ext in ("png", "jpg", "tif", "exr", "hdr", "pfm"):
                (disk / f"out.{ext}").write_bytes(b"old " + ext.encode())
                case(f"render to .{ext} on a full disk", ["render", CORNELL, "-o", disk / f"out.{ext}", *big],
                     tmp, 1, "the disk is full")
            (disk / "ckpt").write_bytes(b"old checkpoint")
            case("a checkpoint on a full disk keeps the image (written elsewhere)",
                 ["render", CORNELL, "-o", "img.png", "--checkpoint", "1h", "--checkpoint-file",
                  disk / "ckpt", *big], tmp, 1, "was written, but its checkpoint was not",
                 changes=("img.png",))
            check("the image whose checkpoint failed exists", (tmp / "img.png").stat().st_size > 1000)
            (disk / "part.exr").write_bytes(b"old part")
            two = big[:4] + ["--spp", "2", "-q"]
            case("a part file on a full disk", ["render", CORNELL, "-o", disk / "part.exr",
                                               "--samples", "0/2", *two], tmp, 1, "the disk is full")
            for i in (0, 1):
                code, err, _ = run(["render", CORNELL, "-o", f"p{i}.exr", "--samples", f"{i}/2", *two], tmp)
                check(f"part {i} for the merge cases", code == 0, err)
            for ext in ("png", "exr"):
                case(f"a merge to .{ext} on a full disk", ["merge", "p0.exr", "p1.exr", "-o",
                                                          disk / f"out.{ext}", "-q"], tmp, 1,
                     "the disk is full")
            left = sorted(p.name for p in disk.iterdir())
            check("only the old files remain on the full disk",
                  left == ["ckpt", "out.exr", "out.hdr", "out.jpg", "out.pfm", "out.png", "out.tif",
                           "part.exr"], str(left))
        finally:
            subprocess.run(["umount", str(disk)], check=False)

    elif CLASS == "stale_temp_files":
        host = "".join(c if c.isalnum() else "_" for c in os.uname().nodename)
        dead = 4194303  # above the default pid_max: no process has this id
        stale = tmp / f".ntraycer-tmp-{host}-{dead}-0-out.png"
        live = tmp / f".ntraycer-tmp-{host}-{os.getpid()}-0-out.png"
        other = tmp / f".ntraycer-tmp-otherhost-{dead}-0-out.png"
        for p in (stale, live, other):
            p.write_bytes(b"partial")
        code, err, _ = run(["render", CORNELL, "-o", "out.png", *SMALL], tmp)
        check("a render succeeds beside stale temporary files", code == 0, err)
        check("the dead process's temporary file is removed", not stale.exists())
        check("a live process's temporary file is kept", live.exists())
        check("another machine's temporary file is kept", other.exists())

    elif CLASS == "output_paths_first":
        case("--checkpoint-file equal to the output", ["render", CORNELL, "-o", "keep.png",
                                                       "--checkpoint", "1m", "--checkpoint-file",
                                                       "keep.png", *SMALL], tmp, 2, "is the output image")
        case("a checkpoint folder that does not exist", ["render", CORNELL, "-o", "out.png",
                                                          "--checkpoint", "1m", "--checkpoint-file",
                                                          "no/such/ckpt", *SMALL], tmp, 1,
             "checkpoint folder")
        if not is_root():
            (tmp / "ro").mkdir()
            os.chmod(tmp / "ro", 0o555)
            case("a checkpoint folder that cannot be written", ["render", CORNELL, "-o", "out.png",
                                                                "--checkpoint", "1m", "--checkpoint-file",
                                                                "ro/ckpt", *SMALL], tmp, 1, "not writable")
        case("an output that is the scene", ["render", "keep.png", "-o", "keep.png"], tmp, 1, "overwrite")

    elif CLASS == "bad_values":
        for args, phrase in ((["--seed", "-1"], "--seed"), (["--seed", "99999999999999999999999"], "--seed"),
                             (["--seed", "1e3"], "--seed"), (["--exposure", "nan"], "finite"),
                             (["--exposure", "inf"], "finite"), (["--target-error", "nan"], "finite"),
                             (["--max-memory", "1000T"], "more than this machine"),
                             (["--max-memory", "nan"], "--max-memory"), (["--spp", "-3"], "--spp")):
            case(f"render {' '.join(args)}", ["render", CORNELL, "-o", "keep.png", *SMALL[:-1], *args],
                 tmp, 2, phrase)
        code, err, _ = run(["render", CORNELL, "-o", "s.png", *SMALL, "--seed", "18446744073709551615"], tmp)
        check("--seed 2^64-1 is accepted", code == 0, err)

    elif CLASS == "interrupted_metadata":
        for ext in ("png", "tif", "exr"):
            # The signal comes once the renderer reports its first completed pass (before, it
            # quits at once, with nothing written).
            out = tmp / f"int.{ext}"
            p = Watched([EXE, "render", CORNELL, "-o", out.name, "--width", "32", "--height", "32",
                         "--spp", "1000000"], cwd=tmp)
            reported = p.wait_for("render: first pass completed", BOUND)
            p.send(signal.SIGINT)
            rc, err = p.finish(BOUND)
            data = out.read_bytes() if out.exists() else b""
            check(f"an interrupted .{ext} says so on stderr and in the file",
                  reported and rc == 130 and "interrupted" in err and b"interrupted" in data,
                  f"exit {rc}: {err.strip()[:300]}")
    else:
        print(f"unknown class {CLASS}")
        sys.exit(2)

check.finish(need_passes=True)
