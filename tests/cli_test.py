#!/usr/bin/env python3
"""Command-line contract: exit codes (0 ok, 1 bad input, 2 usage), messages on stderr, and no
output file created or overwritten on failure. Usage: cli_test.py path/to/ntraycer source_dir"""
import pathlib
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from checks import Checks  # noqa: E402

exe, src = sys.argv[1], pathlib.Path(sys.argv[2])
check = Checks()


def run(*args):
    p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


cornell = src / "scenes/cornell.json"
small = ["--width", 16, "--height", 12, "--spp", 2, "--max-depth", 4]
with tempfile.TemporaryDirectory() as tmp:
    tmp = pathlib.Path(tmp)
    rc, out, err = run("--help")
    check("--help", rc == 0 and "render" in out, out + err)
    rc, out, err = run("render", "--help")
    check("render --help", rc == 0 and "--spp" in out and "--integrator" in out, out + err)
    rc, out, err = run("--version")
    check("--version", rc == 0 and out.startswith("ntraycer "), out + err)
    for args in ([], ["render"], ["render", cornell], ["frobnicate"], ["render", cornell, "-o", tmp / "a.png", "--spp", 0],
                 ["render", cornell, "-o", tmp / "a.png", "--integrator", "path"],
                 ["render", cornell, "-o", tmp / "a.png", "--bogus"], ["render", cornell, "-o", tmp / "a.xyz"]):
        rc, out, err = run(*args)
        check(f"usage error {args}", rc == 2 and err.strip(), f"rc={rc} err={err}")
    check("no output after usage errors", not any(tmp.iterdir()), str(list(tmp.iterdir())))

    # Bad scenes: exit 1, message names the file, existing output left untouched.
    keep = tmp / "keep.png"
    keep.write_bytes(b"keep")
    bad = sorted((src / "tests/data/bad").glob("*.json"))
    for f in bad:
        rc, out, err = run("render", f, "-o", keep, *small)
        check(f"bad scene {f.name}", rc == 1 and f.name in err, f"rc={rc} err={err}")
    check("existing output untouched by failures", keep.read_bytes() == b"keep")
    for f in sorted((src / "tests/data/bad_models").iterdir()):
        if f.suffix == ".expect":
            continue
        rc, out, err = run("render", f, "-o", keep, *small)
        check(f"bad model {f.name}", rc == 1 and f.name in err, f"rc={rc} err={err}")
        rc, out, err = run("inspect", f)
        check(f"inspect bad model {f.name}", rc == 1 and f.name in err, f"rc={rc} err={err}")
    check("existing output untouched by bad models", keep.read_bytes() == b"keep")
    (tmp / "folder.glb").mkdir()
    rc, out, err = run("render", tmp / "folder.glb", "-o", tmp / "f.png")
    check("unreadable model (a folder)", rc == 1 and "is a folder" in err and not (tmp / "f.png").exists(), err)
    rc, out, err = run("inspect", src / "assets/blender/spheres.glb")
    check("inspect report", rc == 0 and "gold -> pbr (baseColor 1 0.77 0.34, metallic 1, roughness 0.3)" in out and "KHR_lights_punctual" in out, out + err)
    for model in ("assets/blender/cornell.glb", "assets/blender/hierarchy.obj", "scenes/imported.json"):
        rc, out, err = run("render", src / model, "-o", tmp / "model.exr", *small)
        check(f"render {model}", rc == 0 and "import: " in err, err)
    rc, out, err = run("plan", src / "scenes/spheres.json")
    check("plan", rc == 0 and "effects on:" in out and "bsdf (specialised: no emitters" in out, out + err)
    rc, out, err = run("render", cornell, "-o", tmp / "e.png", *small, "--explain", "--caustics", "off", "--indirect", "on")
    check("--explain", rc == 0 and "effects off:" in err and "caustics (effects.caustics = false" in err, err)
    rc, out, err = run("render", src / "scenes/spheres.json", "-o", tmp / "g.png", *small, "--generic", "--integrator", "nee")
    check("--generic", rc == 0 and "kernel: nee (generic" in err, err)
    rc, out, err = run("render", cornell, "-o", tmp / "x.png", *small, "--caustics", "maybe")
    check("bad --caustics is a usage error", rc == 2, err)
    rc, out, err = run("render", cornell, "-o", tmp / "dbg.png", *small, "--debug-pixel", "5,6")
    check("--debug-pixel", rc == 0 and "pixel (5, 6) sample 1:" in out and "over 2 samples, 0 dropped" in out
          and not (tmp / "dbg.png").exists(), out + err)
    rc, out, err = run("render", cornell, "-o", tmp / "dbg.png", *small, "--debug-pixel", "99,0")
    check("--debug-pixel outside the image", rc == 2 and "inside the 16x12 image" in err, err)
    import re
    rc, out, err = run("render", cornell, "-o", tmp / "te.exr", "--width", 32, "--height", 32, "--target-error", "0.08")
    m = re.search(r"progressive: (\d+) spp reached; estimated relative error ([0-9.e+-]+)", err)
    check("--target-error reaches the target", rc == 0 and m and float(m.group(2)) <= 0.08, err)
    rc, out, err = run("render", cornell, "-o", tmp / "tb.exr", "--width", 32, "--height", 32, "--time", "1s")
    m = re.search(r"render ([0-9.]+)s", err)
    # The budget is spent, not cut short: the last pass is fitted to what remains, so the render
    # stops less than one sample per pixel (about a millisecond at 32x32) before the budget.
    # How far a loaded machine overruns it is load, not logic, and is not asserted.
    check("--time spends its budget", rc == 0 and m and float(m.group(1)) >= 0.9 and "spp reached" in err, err)
    # --aov: layers in the EXR with their names; only EXR outputs; known names only.
    rc, out, err = run("render", cornell, "-o", tmp / "aov.exr", "--width", 16, "--height", 12, "--spp", 4,
                       "--aov", "albedo,normal,depth,variance", "-q")
    data = (tmp / "aov.exr").read_bytes() if (tmp / "aov.exr").exists() else b""
    check("--aov writes albedo, normal, Z and variance layers",
          rc == 0 and all(n + b"\0" in data[:2000] for n in (b"albedo.R", b"normal.X", b"Z", b"variance.B")), err)
    rc, out, err = run("render", cornell, "-o", tmp / "aov.png", "--aov", "albedo", "-q")
    check("--aov into a PNG is a usage error", rc == 2 and "OpenEXR" in err and not (tmp / "aov.png").exists(), err)
    rc, out, err = run("render", cornell, "-o", tmp / "aov2.exr", "--aov", "albedo,shadows", "-q")
    check("--aov with an unknown layer is a usage error", rc == 2 and "unknown layer \"shadows\"" in err, err)
    for k in range(2):
        run("render", cornell, "-o", tmp / f"ap{k}.exr", "--width", 16, "--height", 12, "--spp", 4,
            "--tile", f"{k}/2", "--aov", "albedo,depth", "-q")
    rc, out, err = run("merge", tmp / "ap0.exr", tmp / "ap1.exr", "-o", tmp / "am.exr", "-q")
    data = (tmp / "am.exr").read_bytes() if (tmp / "am.exr").exists() else b""
    check("merged --aov parts keep their layers", rc == 0 and b"albedo.G\0" in data[:2000] and b"Z\0" in data[:2000]
          and b"normal.X\0" not in data[:2000], err)
    run("render", cornell, "-o", tmp / "ac.exr", "--width", 16, "--height", 12, "--spp", 4, "--aov", "normal",
        "--checkpoint", "1h", "-q")
    rc, out, err = run("render", cornell, "-o", tmp / "ac.exr", "--width", 16, "--height", 12, "--spp", 8,
                       "--resume", "-q")
    check("resuming a checkpoint with --aov layers without them is refused", rc == 1 and "--aov" in err, err)
    rc, out, err = run("render", cornell, "-o", tmp / "ad.exr", "--width", 16, "--height", 12, "--spp", 64,
                       "--adaptive-threshold", "0.1", "--explain")
    check("adaptive sampling is planned and summarised",
          rc == 0 and "adaptive: every pixel gets 16 samples" in err and re.search(r"adaptive: [0-9.]+% of pixels converged", err),
          err)
    rc, out, err = run("render", cornell, "-o", tmp / "ads.exr", "--samples", "0:8", "--adaptive-threshold", "0.1")
    check("adaptive sampling with --samples is a usage error", rc == 2 and "--region or --tile" in err, err)
    rc, out, err = run("render", cornell, "-o", tmp / "tb.exr", "--time", "soon")
    check("bad --time is a usage error", rc == 2 and "--time expects a duration" in err, err)
    rc, out, err = run("study", cornell, "--out", tmp / "study", "--width", 12, "--height", 12, "--spp-max", 8,
                       "--reference-spp", 64, "--depths", "1,2", "-q")
    csv_rows = (tmp / "study" / "study.csv").read_text().splitlines() if (tmp / "study" / "study.csv").exists() else []
    check("study writes its table", rc == 0 and len(csv_rows) == 1 + 6 * 4 + 2 and (tmp / "study" / "README.md").exists()
          and (tmp / "study" / "equal_time_reference.png").exists(), err)
    # The README links only files the study wrote; both plots are well-formed SVG with one
    # solid curve (error_vs_time) or one bar (equal_time) per configuration.
    readme = (tmp / "study" / "README.md").read_text() if (tmp / "study" / "README.md").exists() else ""
    links = re.findall(r"\]\(([^)]+)\)", readme)
    check("study README links only files it wrote", links and all((tmp / "study" / f).is_file() for f in links),
          str(links))
    import xml.etree.ElementTree as ET
    svg = "{http://www.w3.org/2000/svg}"
    try:
        curves = ET.parse(tmp / "study" / "error_vs_time.svg").getroot().iter(svg + "polyline")
        solid = [c for c in curves if "stroke-dasharray" not in c.attrib]
        bars = [r for r in ET.parse(tmp / "study" / "equal_time.svg").getroot().iter(svg + "rect")
                if r.get("height") != "100%"]
        check("study plots: a curve and a bar per configuration", len(solid) == 6 and len(bars) == 6,
              f"{len(solid)} curves, {len(bars)} bars")
    except (OSError, ET.ParseError) as e:
        check("study plots are SVG files", False, str(e))
    rc, out, err = run("study", cornell, "--out", tmp / "study3", "--width", 8, "--height", 8, "--spp-max", 4,
                       "--reference-spp", 16, "--integrators", "mis", "--samplers", "independent",
                       "--effects", "default,no-caustics", "--depths", "", "-q")
    text = (tmp / "study3" / "study.csv").read_text() if (tmp / "study3" / "study.csv").exists() else ""
    check("study effects axis", rc == 0 and "mis/independent/no-caustics" in text
          and (tmp / "study3" / "equal_time_mis_independent_no-caustics.png").exists(), err + text)
    rc, out, err = run("study", cornell, "--out", tmp / "study2", "--integrators", "path")
    check("study with a bad axis value is a usage error", rc == 2 and "unknown" in err, err)
    rc, out, err = run("render", tmp / "missing.json", "-o", tmp / "m.png")
    check("missing scene", rc == 1 and "missing.json" in err and not (tmp / "m.png").exists(), err)
    rc, out, err = run("render", cornell, "-o", tmp / "nodir" / "x.png", *small)
    check("missing output folder", rc == 1 and "does not exist" in err, err)

    # Successful renders in every output format; nothing temporary is left behind.
    for ext in ("png", "jpg", "tif", "exr", "hdr", "pfm"):
        path = tmp / f"out.{ext}"
        rc, out, err = run("render", cornell, "-o", path, *small, "--threads", 2, "--seed", 3)
        check(f"render .{ext}", rc == 0 and path.exists() and path.stat().st_size > 0, err)
    check("summary printed", "samples/s" in err and "bvh build" in err, err)
    rc, out, err = run("render", cornell, "-o", tmp / "q.png", *small, "--quiet")
    check("--quiet prints nothing", rc == 0 and err == "" and out == "", err)
    leftovers = [p.name for p in tmp.iterdir() if p.name.startswith(".ntraycer-tmp")]
    check("no temporary files left", not leftovers, str(leftovers))
    pfm = (tmp / "out.pfm").read_bytes()
    check("pfm header", pfm.startswith(b"PF\n16 12\n-1.0\n") and len(pfm) == len(b"PF\n16 12\n-1.0\n") + 16 * 12 * 12)

check.finish()
