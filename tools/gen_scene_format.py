#!/usr/bin/env python3
"""Writes the reference tables of docs/scene-format.md from schemas/scene.schema.json, between
the markers BEGIN and END below, so that the document and the schema cannot drift: every key,
its type and range, whether it is required, its default and its meaning come from the schema.
Every property must have a description (the script fails naming the one that lacks it).

Usage: gen_scene_format.py [--check] [repository root]
  --check: write nothing; exit 1 if the document differs from what would be written."""
import json
import pathlib
import sys

BEGIN = "<!-- BEGIN reference: generated from schemas/scene.schema.json by tools/gen_scene_format.py; do not edit by hand -->"
END = "<!-- END reference -->"


def fmt_num(x):
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(x)


def range_text(p, kind):
    lo, hi = p.get("minimum"), p.get("maximum")
    xlo, xhi = p.get("exclusiveMinimum"), p.get("exclusiveMaximum")
    if lo is not None and hi is not None:
        return f"{kind} in [{fmt_num(lo)}, {fmt_num(hi)}]"
    if xlo is not None and xhi is not None:
        return f"{kind} in ({fmt_num(xlo)}, {fmt_num(xhi)})"
    if lo is not None:
        return f"{kind} >= {fmt_num(lo)}"
    if xlo is not None:
        return f"{kind} > {fmt_num(xlo)}"
    if hi is not None:
        return f"{kind} <= {fmt_num(hi)}"
    return kind


REFS = {
    "#/$defs/vec3": "[x, y, z]",
    "#/$defs/color": "[r, g, b], each >= 0",
    "#/$defs/albedo": "[r, g, b], each in [0, 1]",
    "#/$defs/transform": "object (see `transform`)",
    "#/$defs/material_ref": "material name, or a material object",
    "#/$defs/render": "object (see `render`)",
    "#/$defs/camera": "object (see `camera`)",
    "#/$defs/background": "object (see `background`)",
}


def type_text(p):
    if "$ref" in p:
        return REFS[p["$ref"]]
    if "const" in p:
        return f"`{json.dumps(p['const'])}`"
    if "enum" in p:
        return ", ".join(f"`{json.dumps(v)}`" for v in p["enum"])
    if "oneOf" in p:
        return " or ".join(type_text(q) for q in p["oneOf"])
    t = p.get("type")
    if t == "number":
        return range_text(p, "number")
    if t == "integer":
        return range_text(p, "integer")
    if t == "boolean":
        return "`true` or `false`"
    if t == "string":
        return "string"
    if t == "array":
        items = p.get("items", {})
        n = p.get("minItems"), p.get("maxItems")
        if items.get("$ref") == "#/$defs/vec3":
            inner = "[x, y, z]"
        elif items.get("$ref") == "#/$defs/material":
            inner = "material"
        elif items.get("$ref") == "#/$defs/object":
            inner = "object"
        else:
            inner = type_text(items) if items else "value"
        if n[0] is not None and n[0] == n[1]:
            return f"array of {n[0]} {inner}"
        return f"array of {inner}" + (f" (at least {n[0]})" if n[0] else "")
    if t == "object":
        return "object"
    raise SystemExit(f"gen_scene_format: cannot describe the type of {json.dumps(p)[:120]}")


def table(props, required, where, skip=()):
    rows = ["| key | value | required | default | meaning |", "|---|---|---|---|---|"]
    for key, p in props.items():
        if key in skip or p is True:
            continue
        desc = p.get("description")
        if not desc:
            raise SystemExit(f"gen_scene_format: {where}/{key} has no description in the schema")
        default = f"`{json.dumps(p['default'])}`" if "default" in p else ""
        req = "yes" if key in required else ""
        desc = desc.replace("|", "\\|")  # a pipe would end the table cell
        rows.append(f"| `{key}` | {type_text(p)} | {req} | {default} | {desc} |")
    return "\n".join(rows)


def variants(block, where, heading):
    out = []
    for v in block["oneOf"]:
        t = v["properties"]["type"]["const"]
        desc = v.get("description")
        if not desc:
            raise SystemExit(f"gen_scene_format: {where} type {t} has no description in the schema")
        out.append(f"#### {heading} `\"{t}\"`\n\n{desc}\n\n" +
                   table(v["properties"], v.get("required", []), f"{where}/{t}", skip=("type",)))
    return out


def generate(schema):
    d = schema["$defs"]
    top = schema["properties"]
    parts = []
    parts.append("### Top level\n\n" + schema["description"] + "\n\n" +
                 table(top, schema["required"], "", skip=("$schema",)))
    parts.append("### `render`\n\n" + d["render"]["description"] + "\n\n" +
                 table(d["render"]["properties"], [], "render"))
    cam = d["camera"]
    parts.append("### `camera`\n\n" + cam["description"] + "\n\n" +
                 table(cam["properties"], cam["required"], "camera"))
    parts.append("### `background`\n\n" + d["background"]["description"] + "\n\n" +
                 "\n\n".join(variants(d["background"], "background", "Background")))
    eff = top["effects"]
    parts.append("### `effects`\n\n" + eff["description"] + "\n\n" + table(eff["properties"], [], "effects"))
    parts.append("### Materials\n\n" + d["material"]["description"] + "\n\n" +
                 "\n\n".join(variants(d["material"], "material", "Material")))
    common = d["object_common"]
    parts.append("### Objects\n\n" + d["object"]["description"] + "\n\n" +
                 table(common["properties"], [], "object") + "\n\n" +
                 "\n\n".join(variants(d["object"], "object", "Object")))
    tr = d["transform"]
    parts.append("### `transform`\n\n" + tr["description"] + "\n\n" + "\n\n".join(
        table(v["properties"], v.get("required", []), "transform") for v in tr["oneOf"]))
    return "\n\n".join(parts) + "\n"


def main():
    args = [a for a in sys.argv[1:] if a != "--check"]
    check = "--check" in sys.argv[1:]
    root = pathlib.Path(args[0] if args else pathlib.Path(__file__).resolve().parent.parent)
    schema = json.loads((root / "schemas/scene.schema.json").read_text())
    doc_path = root / "docs/scene-format.md"
    doc = doc_path.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"{doc_path}: the markers of the generated reference are missing")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = head + BEGIN + "\n\n" + generate(schema) + "\n" + END + tail
    if check:
        if new != doc:
            print(f"{doc_path} differs from schemas/scene.schema.json: run tools/gen_scene_format.py")
            sys.exit(1)
        print("gen_scene_format: docs/scene-format.md matches the schema")
        return
    doc_path.write_text(new)


if __name__ == "__main__":
    main()
