"""Check that this tree gives the same results, bit for bit, as an older revision on the
shipped problems (for a change that must not change behaviour, such as a move of modules).

Each run below is made twice in subprocesses, once with this tree's sbopt and once with REF's
(exported by ``git archive``), from the repository root into separate folders. Compared:

- every file a run writes: text byte for byte, JSON by its values (floats by their hex form),
  CSV, Parquet and xlsx by their tables (``DataFrame.equals``: the same values bit for bit, NaN
  where NaN);
- what the command prints.

Left out, as they differ between any two runs: timings (``wall_seconds``, ``elapsed_s``,
"in 0.8 s"), creation times, process ids, a case record's checksum (it covers those), the
code's location, the report's HTML and the sweep log (they
carry those times), the run folder's own path in what a command prints, and the paths of test
files cited in messages (a move renames them: ``--rename OLD=NEW`` maps one before comparing).

Usage: python scripts/bit_identical.py REF [--only TEXT] [--rename OLD=NEW ...]
Exit status 0 when every run is identical.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

RUNS = [
    "sbopt modes problems/thesis-test-span-27840N.toml --count 8 --json",
    "sbopt modes problems/thesis-366m-two-dampers.toml --count 12 --json",
    "sbopt modes problems/thesis-chapter3-lumped.toml --count 6 --json",
    "sbopt modes problems/thesis-200m-lumped.toml --count 6 --json",
    "sbopt response problems/thesis-test-span-27840N.toml --points 40 --format csv",
    "sbopt response problems/thesis-test-span-34800N.toml --points 40 --format csv",
    "sbopt ebm problems/thesis-366m-two-dampers.toml --format csv",
    "sbopt ebm problems/thesis-test-span-34800N.toml --format csv --coupling coupled",
    "sbopt damper-test problems/thesis-test-span-27840N.toml --format csv",
    "sbopt optimise problems/thesis-test-span-placement.toml --out {out}/run",
    "sbopt optimise problems/thesis-test-span-robust.toml --out {out}/run",
    "sbopt optimise problems/thesis-366m-point-force.toml --out {out}/run",
    "sbopt optimise problems/thesis-366m-distributed.toml --out {out}/run",
    "sbopt optimise problems/thesis-366m-ebm.toml --out {out}/run",
    "sbopt sweep problems/line-drake-sweep.toml --out {out}/run --jobs 2",
    "sbopt sweep problems/line-example-sweep.toml --out {out}/run --jobs 2",
    "sbopt sweep problems/thesis-366m-ebm-sweep.toml --out {out}/run --jobs 2",
]

VOLATILE_KEYS = {"created", "wall_seconds", "solver_seconds", "seconds", "elapsed_s", "base_dir",
                 "started", "finished", "updated", "versions", "code", "run_seconds",
                 "worker_pid", "sha256"}
"""Keys (and table columns) that differ between any two runs: times, process ids, the code's
location, and a case record's checksum (it covers the record's time and process id)."""
SKIPPED_FILES = {"report.html", "sweep.log"}
SECONDS = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(\+\d\d:\d\d|Z)?"
                     r"|\d+(\.\d+)? ?s\b|\d+:\d\d(:\d\d)?")


def _export(ref: str, into: Path) -> Path:
    arc = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "sbopt"], capture_output=True,
                         check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(arc)) as tf:
        tf.extractall(into, filter="data")
    return into


_MAIN = ("import sys; sys.path.insert(0, sys.argv.pop(1)); from sbopt.cli.main import main; "
         "sys.exit(main(sys.argv[1:]))")
"""The CLI from a given tree: its folder first on sys.path (before the working directory, which
``python -m`` would put first, and before an editable install's finder)."""

_WHERE = ("import sys; sys.path.insert(0, sys.argv[1]); import joblib, sbopt; "
          "print(sbopt.__file__); print(joblib.Parallel(2)(joblib.delayed(__import__)('sbopt.cli') "
          "for _ in range(2))[0].__file__)")


def _env(code: Path) -> dict:
    return dict(os.environ, PYTHONPATH=str(code))  # worker processes of a sweep


def _check_imports(code: Path) -> None:
    """Refuse to compare unless the main process and a worker both import code's sbopt."""
    r = subprocess.run([sys.executable, "-c", _WHERE, str(code)], cwd=ROOT, env=_env(code),
                       capture_output=True, text=True, check=True)
    for line in r.stdout.split():
        if not Path(line).resolve().is_relative_to(code.resolve()):
            sys.exit(f"imports {line}, not the tree under {code}")


def _run(cmd: str, code: Path, out: Path) -> str:
    out.mkdir(parents=True, exist_ok=True)
    argv = cmd.format(out=out).split()
    r = subprocess.run([sys.executable, "-c", _MAIN, str(code), *argv[1:]], cwd=ROOT, env=_env(code),
                       capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}) with {code}: {cmd}\n{r.stderr[-2000:]}")
    return r.stdout


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items() if k not in VOLATILE_KEYS}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    if isinstance(obj, float):
        return obj.hex()
    return obj


def _text(s: str, renames) -> str:
    for old, new in renames:
        s = s.replace(old, new)
    return SECONDS.sub("<t>", s)


def _table(df, renames):
    """A table without its volatile columns, its text normalised, its rows in a fixed order (a
    parallel sweep appends cases as they finish)."""
    df = df.drop(columns=[c for c in df.columns if c in VOLATILE_KEYS])
    df = df.map(lambda v: _text(v, renames) if isinstance(v, str) else v)
    keys = [json.dumps(row, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
            for row in df.itertuples(index=False)]
    return df.iloc[sorted(range(len(keys)), key=keys.__getitem__)].reset_index(drop=True)


def _same_file(a: Path, b: Path, renames) -> bool:
    import pandas as pd
    if a.suffix == ".parquet":
        return _table(pd.read_parquet(a), renames).equals(_table(pd.read_parquet(b), renames))
    if a.suffix == ".csv" and a.read_text(encoding="utf-8") != b.read_text(encoding="utf-8"):
        read = lambda f: pd.read_csv(f, dtype=str, keep_default_na=False, comment=None)  # noqa: E731
        return _table(read(a), renames).equals(_table(read(b), renames))
    if a.suffix == ".xlsx":
        sa, sb = (pd.read_excel(f, sheet_name=None, header=None, dtype=str) for f in (a, b))
        return sa.keys() == sb.keys() and all(
            _table(sa[k], renames).equals(_table(sb[k], renames)) for k in sa)
    if a.suffix == ".json":
        ja = json.loads(_text(a.read_text(encoding="utf-8"), renames))
        jb = json.loads(_text(b.read_text(encoding="utf-8"), renames))
        return _clean(ja) == _clean(jb)
    return _text(a.read_text(encoding="utf-8"), renames) == _text(b.read_text(encoding="utf-8"),
                                                                   renames)


def compare(cmd: str, this: Path, ref: Path, tmp: Path, renames) -> list[str]:
    """The differences between the two trees' outputs of one run (empty: identical)."""
    outs = {}
    for label, code in (("this", this), ("ref", ref)):
        folder = tmp / label
        outs[label] = (_run(cmd, code, folder).replace(str(folder), "<out>"), folder)
    diffs = []
    (sa, fa), (sb, fb) = outs["this"], outs["ref"]
    try:
        same_stdout = _clean(json.loads(_text(sa, renames))) == _clean(json.loads(_text(sb, renames)))
    except json.JSONDecodeError:
        same_stdout = _text(sa, renames) == _text(sb, renames)
    if not same_stdout:
        diffs.append("printed output")
    files_a = {p.relative_to(fa) for p in fa.rglob("*") if p.is_file()}
    files_b = {p.relative_to(fb) for p in fb.rglob("*") if p.is_file()}
    if files_a != files_b:
        diffs.append(f"files written: {sorted(map(str, files_a ^ files_b))}")
    for rel in sorted(files_a & files_b):
        if rel.name in SKIPPED_FILES or rel.name.endswith(".lock"):
            continue
        if not _same_file(fa / rel, fb / rel, renames):
            diffs.append(str(rel))
    return diffs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ref", help="the git revision to compare with (e.g. the one before a move)")
    ap.add_argument("--only", help="only the runs whose command contains this")
    ap.add_argument("--rename", action="append", default=[],
                    help="OLD=NEW: a path a message cites, renamed by the change")
    args = ap.parse_args(argv)
    renames = [tuple(r.split("=", 1)) for r in args.rename]
    runs = [c for c in RUNS if not args.only or args.only in c]
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        ref_code = _export(args.ref, Path(tmp) / "ref-code")
        for code in (ROOT, ref_code):
            _check_imports(code)
        for i, cmd in enumerate(runs):
            diffs = compare(cmd, ROOT, ref_code, Path(tmp) / f"run{i}", renames)
            failed += bool(diffs)
            print(f"{'identical' if not diffs else 'DIFFERENT'}: {cmd.replace(' {out}/run', '')}"
                  + ("" if not diffs else f" ({'; '.join(diffs)})"), flush=True)
    print(f"{len(runs) - failed} of {len(runs)} runs identical to {args.ref}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
