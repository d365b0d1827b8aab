#!/usr/bin/env python3
"""Fails if docs/cli.md and the command line disagree: every subcommand of `ntraycer --help` has
a section "## `ntraycer NAME`", every option of `ntraycer NAME --help` is in that section's
table as `--option`, and the table names no option the command does not have.
Usage: check_cli_doc.py path/to/ntraycer [repository root]"""
import pathlib
import re
import subprocess
import sys

exe = sys.argv[1]
root = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else pathlib.Path(__file__).resolve().parent.parent)
doc = (root / "docs/cli.md").read_text()


def help_text(*args):
    return subprocess.run([exe, *args, "--help"], capture_output=True, text=True, check=True).stdout


top = help_text()
commands = re.findall(r"^  ([a-z]+)\s{2,}", top.split("Subcommands:")[1], re.M)
sections = dict(re.findall(r"^## `ntraycer ([a-z]+)`\n(.*?)(?=^## |\Z)", doc, re.M | re.S))
problems = []
for c in commands:
    if c not in sections:
        problems.append(f"docs/cli.md has no section \"## `ntraycer {c}`\"")
        continue
    options = set(re.findall(r"^\s+(?:-[a-z],)?(--[a-z][a-z-]*)", help_text(c), re.M)) - {"--help"}
    first_cells = re.findall(r"^\|((?:[^|\n]|\\\|)*?)(?<!\\)\|", sections[c], re.M)
    table = {o for cell in first_cells for o in re.findall(r"`(--[a-z][a-z-]*)", cell)}
    for o in sorted(options - table):
        problems.append(f"docs/cli.md, ntraycer {c}: {o} is not in the section's table")
    for o in sorted(table - options):
        problems.append(f"docs/cli.md, ntraycer {c}: {o} is documented but `ntraycer {c} --help` has no such option")
for p in problems:
    print(p)
print(f"check_cli_doc: {len(commands)} subcommands, {len(problems)} problems")
sys.exit(1 if problems else 0)
