#!/usr/bin/env python3
"""Fails if a relative link in README.md, CONTRIBUTING.md or docs/*.md names a file that does not
exist, or an anchor (#section) that no heading of the target makes (GitHub's heading ids).
Usage: check_doc_links.py [repository root]"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)


def anchors(md):
    out = set()
    for h in re.findall(r"^#+ (.*)$", md, re.M):
        a = re.sub(r"[^\w\- ]", "", h.strip().lower().replace("`", "")).replace(" ", "-")
        out.add(a)
    return out


docs = [root / "README.md", root / "CONTRIBUTING.md"] + sorted((root / "docs").glob("*.md"))
bad = []
links = 0
for doc in docs:
    text = doc.read_text()
    text_no_code = re.sub(r"```.*?```", "", text, flags=re.S)
    for target in re.findall(r"\]\(([^)\s]+)\)", text_no_code):
        if re.match(r"[a-z]+:", target):
            continue
        links += 1
        path, _, anchor = target.partition("#")
        dest = (doc.parent / path).resolve() if path else doc
        if not dest.exists():
            bad.append(f"{doc.relative_to(root)}: link to {target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text()):
            bad.append(f"{doc.relative_to(root)}: link to {target}: no heading makes #{anchor}")
for b in bad:
    print(b)
print(f"check_doc_links: {links} links in {len(docs)} documents, {len(bad)} broken")
sys.exit(1 if bad else 0)
