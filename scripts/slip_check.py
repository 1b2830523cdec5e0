"""Are the slips a reviewer found caught? Each realistic slip (issue 35's survivors) is put
into a copy of this tree, one at a time, and the tests that guard it are run: a slip the
suite does not catch is listed as SURVIVED and the script exits 1.

This is a curated mutation test: fast (a minute), repeatable, and run whenever the guarded
code changes. It is not CI (it copies the tree per slip). A slip whose text is no longer in
the code is reported as STALE, so the list keeps up with the code.

Usage: python scripts/slip_check.py [--only TEXT]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# (what the slip is, file, text, slipped text, tests that must fail)
SLIPS = [
    ("orientation words swapped in the schedule", "sbopt/run/schedule.py",
     '_ORIENTATION = {"heavy-to-end": "heavy-to-span-end", "heavy-to-mid": "heavy-to-mid-span"}',
     '_ORIENTATION = {"heavy-to-end": "heavy-to-mid-span", "heavy-to-mid": "heavy-to-span-end"}',
     "tests/run/test_schedule.py::test_the_schedules_orientation_follows_the_drawn_layout"),
    ("orientation flag read the wrong way round", "sbopt/run/optimise.py",
     "inboard_heavy = (d.inboard.mass_kg > d.outboard.mass_kg) != bool(flip)",
     "inboard_heavy = (d.inboard.mass_kg > d.outboard.mass_kg) == bool(flip)",
     "tests/run/test_schedule.py::test_the_schedules_orientation_follows_the_drawn_layout"),
    ("terrain category 2 assumed when a span gives none", "sbopt/physics/span_model/tension.py",
     "cat = 1 if terrain_category is None else int(terrain_category)",
     "cat = 2 if terrain_category is None else int(terrain_category)",
     "tests/physics/span_model/test_tension.py"),
    ("Kraus & Hagedorn m 5.38 -> 5.83", "sbopt/physics/wind/self_damping.py",
     '"kraus-hagedorn-1991": (2.47, 5.38, 2.80,', '"kraus-hagedorn-1991": (2.47, 5.83, 2.80,',
     "tests/physics/wind/test_self_damping.py"),
    ("turbulence reduction linear in Iu/0.09", "sbopt/physics/wind/wind_power.py",
     "1.0 / np.sqrt(1.0 + (iu / TURBULENCE_REFERENCE) ** 2)",
     "1.0 / np.sqrt(1.0 + (iu / TURBULENCE_REFERENCE))",
     "tests/physics/wind/test_wind_power.py tests/physics/wind/test_ebm_coupled.py"),
    ("TB 273 damped constant 2615 -> 2695", "sbopt/physics/span_model/tension.py",
     "_DAMPED_C_M = {1: 2615.0,", "_DAMPED_C_M = {1: 2695.0,",
     "tests/physics/span_model/test_tension.py"),
    ("TB 273 undamped limit of category 3 1225 -> 1252", "sbopt/physics/span_model/tension.py",
     "3: 1225.0, 4: 1425.0}", "3: 1252.0, 4: 1425.0}", "tests/physics/span_model/test_tension.py"),
    ("Miner's bins end at the next speed, not halfway", "sbopt/physics/wind/fatigue.py",
     "edges = np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]])",
     "edges = np.concatenate([[v[0]], v[1:-1], [v[-1]], [v[-1]]])[: v.size + 1]",
     "tests/physics/wind/test_fatigue.py"),
    ("a span from a tower to itself accepted", "sbopt/io/sweep_file.py",
     "if towers[0] == towers[1]:", "if False:", "tests/io/test_line_file.py"),
    ("a failed atomic write keeps its temporary file", "sbopt/store/atomic.py",
     "            os.unlink(tmp)\n", "            pass\n", "tests/store/test_atomic.py"),
    ("the balance returns the first crossing, not the largest", "sbopt/physics/wind/ebm.py",
     "last = np.where(has, n_grid - 2 - np.argmax(cross[:, ::-1], axis=1), 0)",
     "last = np.where(has, np.argmax(cross, axis=1), 0)",
     "tests/physics/wind/test_ebm.py::test_two_crossings_the_balance_is_the_larger_amplitude"),
    ("TB 273's floor counts the better end (1 + 0 accepted)", "sbopt/solvers/decision.py",
     "items = [d for d in items if min(_per_end(d)) >= min_per_end]",
     "items = [d for d in items if max(_per_end(d)) >= min_per_end]",
     "tests/solvers/test_decision.py"),
    ("a job's file names not confined", "sbopt/io/inputs.py",
     "    if isinstance(base_dir, JobFiles):\n        if not PLAIN_NAME.match(name):",
     "    if False:\n        if not PLAIN_NAME.match(name):",
     "tests/service/test_security.py"),
    ("a '#' row after the header dropped again", "sbopt/io/sweep_file.py",
     "            if started:  # a dropped span", "            if False:  # a dropped span",
     "tests/io/test_line_file.py"),
    ("the outer-wire strain takes the wire's diameter, not its radius", "sbopt/physics/span_model/strain.py",
     "return 0.5 * outer_wire_diameter_m * boundary_layer_curvature_per_m(",
     "return 1.0 * outer_wire_diameter_m * boundary_layer_curvature_per_m(",
     "tests/physics/span_model/test_strain.py"),
]


def run(slip, workdir: Path) -> str:
    what, rel, old, new, tests = slip
    path = workdir / rel
    text = path.read_text()
    if old not in text:
        return "STALE"
    original = text
    path.write_text(text.replace(old, new, 1))
    try:
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                            *tests.split()], cwd=workdir, capture_output=True, text=True,
                           timeout=900)
    finally:
        path.write_text(original)
    return "caught" if r.returncode != 0 else "SURVIVED"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="run only the slips whose description contains this")
    args = ap.parse_args(argv)
    slips = [s for s in SLIPS if not args.only or args.only in s[0]]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "tree"
        shutil.copytree(ROOT, work, ignore=shutil.ignore_patterns(
            ".git", ".venv", "results", "__pycache__", "*.egg-info", ".hypothesis"))
        outcomes = []
        for slip in slips:
            outcome = run(slip, work)
            outcomes.append(outcome)
            print(f"{outcome:9s} {slip[0]}  ({slip[1]})", flush=True)
    caught = outcomes.count("caught")
    live = [o for o in outcomes if o != "STALE"]
    print(f"# {caught} of {len(live)} slips caught"
          + (f", {outcomes.count('STALE')} stale (the code changed: update the list)"
             if "STALE" in outcomes else ""))
    return 0 if caught == len(live) else 1


if __name__ == "__main__":
    raise SystemExit(main())
