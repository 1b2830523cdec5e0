"""Regenerate the example outputs in README.md and the manual (docs/*.md) by running their commands.

A block in README.md or a docs/*.md file between ``<!-- example: COMMAND -->`` and ``<!-- /example -->`` is
replaced by a ``text`` code block holding ``$ COMMAND`` and what it printed (run with bash from
the repository root, the installed ``sbopt`` on PATH). ``COMMAND`` may pipe through ``head`` or
``sed`` to keep the block short; ``--only TEXT`` regenerates the blocks whose command contains
TEXT; ``--file NAME`` only the blocks of that file (``README.md``, ``docs/user-guide.md``). So
the examples cannot go stale: rerun this script after a change.

Usage: python scripts/update_readme_examples.py [--only TEXT] [--file NAME]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"<!-- example: (?P<cmd>.+?) -->\n(?P<body>.*?)<!-- /example -->", re.S)


def run(cmd: str) -> str:
    """Run the command (its first stage must succeed), then any filter stages on its output."""
    first, _, rest = cmd.partition(" | ")
    out = subprocess.run(["bash", "-c", first], cwd=ROOT, capture_output=True, text=True,
                         timeout=1800)
    if out.returncode != 0:
        sys.exit(f"example failed ({out.returncode}): {first}\n{out.stderr}")
    text = out.stdout
    if rest:
        text = subprocess.run(["bash", "-c", rest], cwd=ROOT, input=text, capture_output=True,
                              text=True, check=True).stdout
    return f"```text\n$ {first}\n{text.rstrip()}\n```\n"


def pages() -> list[Path]:
    """The files whose examples are generated: the README, then the manual."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="regenerate only blocks whose command contains this")
    ap.add_argument("--file", help="regenerate only this file's blocks (relative to the root)")
    args = ap.parse_args(argv)
    done = {}  # a command shown on two pages runs once
    for path in pages():
        if args.file and path != ROOT / args.file:
            continue
        text = path.read_text(encoding="utf-8")

        def replace(m):
            cmd = m.group("cmd")
            if args.only and args.only not in cmd:
                return m.group(0)
            if cmd not in done:
                print(f"running ({path.relative_to(ROOT)}): {cmd}", file=sys.stderr)
                done[cmd] = run(cmd)
            return f"<!-- example: {cmd} -->\n{done[cmd]}<!-- /example -->"

        new = BLOCK.sub(replace, text)
        if new != text:
            tmp = path.with_suffix(".md.tmp")
            tmp.write_text(new, encoding="utf-8")
            tmp.replace(path)


if __name__ == "__main__":
    main()
