#!/usr/bin/env python3
"""Paste into the README and the pages of docs/ what their commands print: every code block
that follows a line `<!-- output: COMMAND -->` is replaced by the standard output of COMMAND, run
by bash from the repository's root (`gimbal` is ./target/release/gimbal). With --check nothing
is written: the blocks that differ from a fresh run are listed and the exit status is 1
(tests/test_readme.py).

    .venv/bin/python scripts/readme_outputs.py [--check]"""

import argparse
import difflib
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"^<!-- output: (.+) -->$")


def run(command):
    """What `command` prints, `gimbal` being the project's release binary."""
    script = f'gimbal() {{ "{ROOT}/target/release/gimbal" "$@"; }}\n{command}'
    out = subprocess.run(["bash", "-c", script], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"README command failed: {command}\n{out.stderr}")
    return out.stdout.rstrip("\n")


def refreshed(text):
    """`text` with every marked block replaced, and the commands whose blocks changed."""
    lines, out, changed = text.split("\n"), [], []
    k = 0
    while k < len(lines):
        out.append(lines[k])
        marker = MARKER.match(lines[k].strip())
        if marker and k + 1 < len(lines) and lines[k + 1].startswith("```"):
            end = next(j for j in range(k + 2, len(lines)) if lines[j].startswith("```"))
            old = lines[k + 2:end]
            new = run(marker.group(1)).split("\n")
            if new != old:
                changed.append((marker.group(1), old, new))
            out.extend([lines[k + 1], *new, lines[end]])
            k = end + 1
            continue
        k += 1
    return "\n".join(out), changed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only say which blocks are stale")
    args = parser.parse_args()
    stale = 0
    for page in PAGES:
        text, changed = refreshed(page.read_text())
        stale += len(changed)
        if args.check:
            for command, old, new in changed:
                print(f"stale in {page.relative_to(ROOT)}: {command}")
                sys.stdout.writelines(line + "\n" for line in difflib.unified_diff(old, new, lineterm=""))
        elif changed:
            page.write_text(text)
    if args.check:
        sys.exit(1 if stale else 0)
    print(f"{stale} block(s) refreshed", file=sys.stderr)


if __name__ == "__main__":
    main()
