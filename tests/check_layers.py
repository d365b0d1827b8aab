#!/usr/bin/env python3
"""Fails if a source file includes a header of a module its module may not depend on: the
modules form layers (docs/architecture.md), each using only those below it, so data flows one
way (parse -> load -> validate -> flatten -> render -> job -> app) and nothing includes upward.
Usage: check_layers.py [repository root]"""
import pathlib
import re
import sys

BELOW = {
    "core": set(),
    "geometry": {"core"},
    "accel": {"core"},
    "material": {"core"},
    "scene": {"core", "geometry", "accel", "material"},
    "io": {"core", "geometry", "accel", "material", "scene"},
    "render": {"core", "geometry", "accel", "material", "scene"},
    "job": {"core", "geometry", "accel", "material", "scene", "io", "render"},
    "app": {"core", "geometry", "accel", "material", "scene", "io", "render", "job"},
    # image modules (loaded with dlopen) and the allocator see only the module interface
    "oiio": {"io"},
    "exr": {"io"},
    "alloc": set(),
}

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent.parent)
bad = []
files = 0
for path in sorted(list(root.glob("include/ntraycer/*/*")) + list(root.glob("src/*/*"))):
    if path.suffix not in (".h", ".cpp", ".inc"):
        continue
    parts = path.relative_to(root).parts
    module = parts[2] if parts[0] == "include" else parts[1]
    if module not in BELOW:
        bad.append(f"{path}: module '{module}' has no place in the layers (tests/check_layers.py)")
        continue
    files += 1
    for n, line in enumerate(path.read_text().splitlines(), 1):
        m = re.match(r'\s*#include "ntraycer/([a-z_]+)/', line)
        if m and m.group(1) != module and m.group(1) not in BELOW[module]:
            bad.append(f"{path}:{n}: {module} includes {m.group(1)}, which is not below it")
for b in bad:
    print(b)
print(f"check_layers: {files} files, {len(bad)} upward includes")
sys.exit(1 if bad else 0)
