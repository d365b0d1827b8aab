"""Shared by the scene generators: writes a scene as JSON with the top-level blocks indented and
one object per line, so generated scenes stay readable and diff well."""
import json
import pathlib


def write_scene(name, scene):
    """Writes scenes/NAME.json next to this folder and returns its path."""
    out = pathlib.Path(__file__).resolve().parent.parent / "scenes" / f"{name}.json"
    lines = ",\n    ".join(json.dumps(o) for o in scene["objects"])
    head = json.dumps({k: v for k, v in scene.items() if k != "objects"}, indent=2)[:-2]
    out.write_text(head + ',\n  "objects": [\n    ' + lines + "\n  ]\n}\n")
    return out
