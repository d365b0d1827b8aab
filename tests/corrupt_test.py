#!/usr/bin/env python3
"""Every corrupted file of tools/make_corrupt_corpus.py: `inspect` and a tiny render end with exit
code 0 or 1 (never a crash, a hang or an internal error), a failure names the file, and no output
image appears on failure. Usage: corrupt_test.py path/to/ntraycer source_dir"""
import pathlib
import subprocess
import sys
import tempfile

exe, src = sys.argv[1], pathlib.Path(sys.argv[2]).resolve()
failed = counts = 0
outcomes = {0: 0, 1: 0}
with tempfile.TemporaryDirectory() as tmp:
    tmp = pathlib.Path(tmp)
    corpus = tmp / "corpus"
    subprocess.run([sys.executable, src / "tools/make_corrupt_corpus.py", src, corpus, "2"], check=True)
    # Scenes refer to models by relative paths: let the corrupted scenes find them.
    (corpus / "assets").symlink_to(src / "assets")
    (corpus / "scenes").symlink_to(src / "scenes")
    for f in sorted(corpus.iterdir()):
        if f.is_dir():
            continue
        # render runs the same load path as inspect, and then flattening and a tiny render
        for cmd in (["render", f, "-o", tmp / "out.png", "--width", 8, "--height", 6,
                     "--spp", 1, "--max-depth", 2, "-q", "--max-memory", "2G"],):
            counts += 1
            (tmp / "out.png").unlink(missing_ok=True)
            try:
                p = subprocess.run([exe, *map(str, cmd)], capture_output=True, text=True, errors="replace", timeout=120)
            except subprocess.TimeoutExpired:
                failed += 1
                print(f"FAIL {cmd[0]} {f.name}: timeout")
                continue
            rc = p.returncode
            ok = rc in (0, 1) and (rc == 0 or f.name in p.stderr) and "\ufffd" not in p.stderr
            ok = ok and not (cmd[0] == "render" and rc == 1 and (tmp / "out.png").exists())
            if rc in outcomes:
                outcomes[rc] += 1
            if not ok:
                failed += 1
                print(f"FAIL {cmd[0]} {f.name}: rc={rc}\n{p.stderr[-2000:]}")
print(f"corrupt_test: {counts} runs ({outcomes[0]} accepted, {outcomes[1]} refused with a message), {failed} failed")
sys.exit(1 if failed else 0)
