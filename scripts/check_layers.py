#!/usr/bin/python3
"""Fails when a source file includes a folder its layer may not use.

The rules live once, in docs/design.md, between the lines `<!-- layers -->` and
`<!-- /layers -->`, one folder a line: `- folder: allowed folders...` (a folder may always
include itself). Every project include ("otql/...", "agents/...", "envs/...") of every .h/.cpp
under the listed folders is checked. Exit 0 when clean, 1 with one line per violation, 2 when
the rules cannot be read.
Usage: scripts/check_layers.py [SOURCE_ROOT]
"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
design = root / "docs" / "design.md"
try:
    text = design.read_text()
    block = text.split("<!-- layers -->", 1)[1].split("<!-- /layers -->", 1)[0]
except (OSError, IndexError):
    print(f"check_layers: {design}: no '<!-- layers -->' … '<!-- /layers -->' block", file=sys.stderr)
    sys.exit(2)

rules = {}
for line in block.splitlines():
    m = re.match(r"^\s*-\s*`?([\w/]+)`?\s*:\s*(.*)$", line)
    if m:
        allowed = set(re.findall(r"[\w/]+", m.group(2).replace("(nothing)", "")))
        rules[m.group(1).rstrip("/")] = allowed | {m.group(1).rstrip("/")}
if not rules:
    print(f"check_layers: {design}: the layers block lists no folder", file=sys.stderr)
    sys.exit(2)


def folder_of(rel):
    """The most specific rule folder holding `rel` (e.g. otql/nn/flow.h → otql/nn)."""
    best = None
    for f in rules:
        if rel == f or rel.startswith(f + "/"):
            if best is None or len(f) > len(best):
                best = f
    return best


include = re.compile(r'^\s*#\s*include\s+"((?:otql|agents|envs)/[^"]+)"', re.M)
bad = []
checked = 0
for f in sorted(rules):
    for path in sorted((root / f).rglob("*")):
        if path.suffix not in (".h", ".cpp") or folder_of(path.relative_to(root).as_posix()) != f:
            continue
        checked += 1
        for lineno, line in enumerate(path.read_text().splitlines(), 1):
            m = include.match(line)
            if not m:
                continue
            target = folder_of(m.group(1))
            if target is None:
                bad.append(f"{path.relative_to(root)}:{lineno}: includes {m.group(1)}, a folder docs/design.md does not list")
            elif target not in rules[f]:
                bad.append(f"{path.relative_to(root)}:{lineno}: {f}/ may not include {target}/ ({m.group(1)}); "
                           f"allowed: {', '.join(sorted(rules[f]))}")
for b in bad:
    print(b)
print(f"check_layers: {checked} files in {len(rules)} folders, {len(bad)} violations", file=sys.stderr)
sys.exit(1 if bad else 0)
