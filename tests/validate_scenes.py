#!/usr/bin/env python3
"""Every scene in scenes/ and scenes/hard/ validates against schemas/scene.schema.json and
names it via "$schema"; a few files from tests/data/bad/ must be rejected by the schema too,
so the check can fail."""
import json
import pathlib
import sys

import jsonschema

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
schema = json.loads((root / "schemas/scene.schema.json").read_text())
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)

failures = 0
scenes = sorted((root / "scenes").glob("*.json")) + sorted((root / "scenes/hard").glob("*.json"))
for path in scenes:
    doc = json.loads(path.read_text())
    errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
    if errors:
        failures += 1
        for e in errors[:5]:
            print(f"FAIL {path}: /{'/'.join(map(str, e.path))}: {e.message[:300]}")
    if path.parent.name in ("scenes", "hard") and not str(doc.get("$schema", "")).endswith("schemas/scene.schema.json"):
        failures += 1
        print(f"FAIL {path}: does not name the schema in \"$schema\"")

# Schema-level mistakes that the schema itself must catch.
must_fail = ["unknown_key", "unknown_type", "negative_radius", "fuzz_out_of_range", "width_zero",
             "empty_scene", "missing_camera", "bad_version", "wrong_type", "ior_zero"]
for name in must_fail:
    doc = json.loads((root / "tests/data/bad" / f"{name}.json").read_text())
    if validator.is_valid(doc):
        failures += 1
        print(f"FAIL tests/data/bad/{name}.json: accepted by the schema")

print(f"{len(scenes) + len(must_fail) - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
