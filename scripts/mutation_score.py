"""Mutation score of the modules that decide what a crew installs (issue 35).

mutmut (https://mutmut.readthedocs.io) changes one operator, constant or call at a time in a
module and runs the tests that reach the changed function; a mutant the tests do not notice
"survives". The modules and the tests that guard each are ``[tool.mutmut]`` in pyproject.toml
(``only_mutate``) and ``GUARDS`` below; install with ``pip install -e '.[mutation]'``. Each module runs in its own scratch copy of the tree
(mutmut writes a ``mutants/`` folder beside the code), so the working tree is not touched.

Prints, per module: mutants, killed (including timeouts), survived, not reached by any test,
and the score killed / (killed + survived + not reached): equivalent mutants are left out,
mutants no guarding test reaches count as survivors; then every survivor with its diff, unless it is
equivalent (``ACCEPTED`` and the float-coercion rule, each with its reason, counted apart). Exits 1 when
the overall score of non-equivalent mutants is under ``--goal`` (default 90 %).

Numba-compiled kernels (``@njit``) and other decorated functions are not mutated by mutmut;
their slips are the business of scripts/slip_check.py and the kernel-against-numpy tests.

Slow: hours for every module on 2 cores; not in CI. One module:
    python scripts/mutation_score.py --only sbopt/physics/tension.py
Usage: python scripts/mutation_score.py [--only PATH ...] [--jobs 2] [--goal 90] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

GUARDS = {
    "sbopt/physics/strain.py": ["tests/physics/test_strain.py", "tests/physics/test_supports.py"],
    "sbopt/physics/span.py": ["tests/physics/test_span.py", "tests/physics/test_response.py",
                              "tests/physics/test_supports.py", "tests/physics/test_modes.py"],
    "sbopt/physics/ebm.py": ["tests/physics/test_ebm.py", "tests/physics/test_ebm_coupled.py"],
    "sbopt/physics/ebm_coupled.py": ["tests/physics/test_ebm_coupled.py"],
    "sbopt/physics/self_damping.py": ["tests/physics/test_self_damping.py",
                                      "tests/catalogues/test_field_damping.py"],
    "sbopt/physics/wind_power.py": ["tests/physics/test_wind_power.py"],
    "sbopt/physics/turbulence.py": ["tests/physics/test_turbulence.py"],
    "sbopt/physics/tension.py": ["tests/physics/test_tension.py"],
    "sbopt/physics/fatigue.py": ["tests/physics/test_fatigue.py"],
    "sbopt/problems/verdict.py": ["tests/problems/test_verdict.py"],
    "sbopt/solvers/decision.py": ["tests/solvers/test_decision.py"],
    "sbopt/run/schedule.py": ["tests/run/test_schedule.py"],
    "sbopt/io/sweep_file.py": ["tests/io/test_line_file.py"],
    "sbopt/store/atomic.py": ["tests/store/test_atomic.py"],
    "sbopt/service/security.py": ["tests/service/test_security.py"],
}
"""Module -> the test files that mirror it (mutmut runs, of these, the tests that reach the
mutated function)."""

ACCEPTED = [
    # (module, text of the original line, text of the mutated line, why it is equivalent)
    ("sbopt/physics/fatigue.py", "1.0 - np.exp", "2.0 - np.exp",
     "the CDF's constant cancels in cdf(v_hi) - cdf(v_lo)"),
    ("sbopt/physics/fatigue.py", "np.where(s >= a1", "np.where(s > a1",
     "at the knee stress both branches give N = N_knee"),
    ("sbopt/physics/span.py", "dataclasses.replace(d, position_m=0.0)", "replace(d,",
     "the cache key of a damper's block: the block does not depend on its position"),
    ("sbopt/physics/span.py", "same = [(s, k) for m, s, k in done", "same = None",
     "a cache: without it each block is computed afresh, the same block"),
    ("sbopt/physics/span.py", "np.zeros(omega.shape + (0, 2, 2), dtype=complex)", "np.zeros(",
     "a span without dampers: the empty block array is never read"),
    ("sbopt/physics/span.py", "damper.internal_count(omega, span.inboard_sign(damper))",
     "damper.internal_count(omega,",
     "a damper's internal count with its clamp held does not depend on which way it faces"),
    ("sbopt/physics/span.py", "j = np.zeros(omega.shape, dtype=np.int64)", "j = np.zeros(",
     "the count held as floats: the same whole numbers"),
    ("sbopt/physics/span.py", "np.linalg.eigvalsh(k) < 0.0", "np.linalg.eigvalsh(k) <= 0.0",
     "a grid frequency exactly on a natural frequency (probability zero) counted either way"),
    ("sbopt/physics/span.py", "damper.position_m <= 0.5 * self.length_m",
     "damper.position_m < 0.5 * self.length_m",
     "a damper exactly at mid-span: either end's convention is valid"),
    ("sbopt/physics/span.py", "abs(self.positions_m[idx] - x_m) > 1e-8",
     "abs(self.positions_m[idx] - x_m) >= 1e-8", "a tie at the lookup tolerance"),
    ("sbopt/physics/span.py", "if x - pos[-1] > 1e-9:", "if x - pos[-1] >= 1e-9:",
     "a tie at the 1 nm node-sharing tolerance"),
    ("sbopt/physics/ebm.py", '_strain.clamp_strain("fymax", conductor, 0.0, f, 0.0, None, y0)',
     '_strain.clamp_strain("fymax"', "the f y_max strain uses neither the tension nor alpha"),
    ("sbopt/physics/ebm.py", "axis=1), 0)", "axis=1), 1)",
     "rows without a crossing: the index is not used (their amplitude is 0)"),
    ("sbopt/physics/ebm.py", "axis=-1), 0)", "axis=-1), 1)",
     "rows without a crossing: the index is not used (their amplitude is 0)"),
    ("sbopt/physics/ebm.py", "for _ in range(60):", "for _ in range(61):",
     "one more step of a bisection converged to machine precision"),
    ("sbopt/physics/ebm.py", "n_grid=400, polish=8):", "n_grid=40",
     "a finer search grid: the same root"),
    ("sbopt/physics/ebm.py", "n_grid=400, polish=8):", "polish=9",
     "one more polishing step of a converged root"),
    ("sbopt/physics/ebm.py", "np.where(hm > 0, mid, lo), np.where(hm > 0, hi, mid)", ">= 0",
     "a bisection midpoint exactly on the root (probability zero)"),
]
"""Survivors judged equivalent, each with the reason (the README lists them)."""

_COERCION = re.compile(r",\s*(dtype=)?(float|None)\s*(?=\))|,\s*(?=\))")


def accepted_reason(module: str, diff: str) -> str | None:
    """Why a surviving mutant is equivalent, or None."""
    minus = [l[1:] for l in diff.splitlines() if l.startswith("-")]
    plus = [l[1:] for l in diff.splitlines() if l.startswith("+")]
    for mod, old, new, why in ACCEPTED:
        if mod == module and any(old in l for l in minus) and any(new in l for l in plus):
            return why
    if minus and len(minus) == len(plus) and all(
            ("asarray(" in a or "array(" in a) and _COERCION.sub("", a) == _COERCION.sub("", b)
            for a, b in zip(minus, plus)):
        return ("float coercion dropped: the values the library passes are float arrays, "
                "or the next arithmetic makes them so")
    return None


_STATUS = re.compile(r"^\s*(\S+__mutmut_\d+):\s*(.+?)\s*$")


def configured_modules() -> list[str]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return list(data["tool"]["mutmut"]["only_mutate"])


def scratch_tree(dest: Path) -> None:
    """A copy of the tracked files (and the working tree's edits) at ``dest``."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def write_config(tree: Path, module: str) -> None:
    """The scratch pyproject's ``[tool.mutmut]``: one module, its guarding tests."""
    text = (tree / "pyproject.toml").read_text()
    start = text.index("[tool.mutmut]")
    end = text.find("\n[", start + 1)
    section = ("[tool.mutmut]\n"
               'source_paths = ["sbopt"]\n'
               f"only_mutate = [{json.dumps(module)}]\n"
               f"pytest_add_cli_args_test_selection = {json.dumps(GUARDS[module])}\n"
               'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]\n'
               'also_copy = ["problems", "scripts", "README.md"]\n'
               "use_git_change_detection = false\n")
    tail = "" if end < 0 else text[end:]
    (tree / "pyproject.toml").write_text(text[:start] + section + tail)


def run_module(module: str, jobs: int, keep: Path | None) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="sbopt-mutmut-")) if keep is None else keep / \
        module.replace("/", "_")
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        scratch_tree(tmp)
        write_config(tmp, module)
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", NUMBA_CACHE_DIR=str(tmp / ".numba"))
        t0 = time.time()
        run = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs)],
                             cwd=tmp, env=env, capture_output=True, text=True)
        elapsed = time.time() - t0
        listing = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"],
                                 cwd=tmp, env=env, capture_output=True, text=True)
        status = {}
        for line in listing.stdout.splitlines():
            m = _STATUS.match(line)
            if m:
                status[m.group(1)] = m.group(2)
        if not status:
            raise RuntimeError(f"{module}: mutmut gave no results\n{run.stdout[-3000:]}\n"
                               f"{run.stderr[-3000:]}")
        diffs = {}
        for name, st in status.items():
            if st == "survived":
                d = subprocess.run([sys.executable, "-m", "mutmut", "show", name], cwd=tmp,
                                   env=env, capture_output=True, text=True).stdout
                diffs[name] = "\n".join(l for l in d.splitlines()
                                        if l.startswith(("+", "-")) and not
                                        l.startswith(("+++", "---")))
        accepted = {n: why for n, d in diffs.items() if (why := accepted_reason(module, d))}
        return {"module": module, "status": status, "diffs": diffs, "accepted": accepted,
                "seconds": elapsed}
    finally:
        if keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


def tally(status: dict, accepted: dict) -> dict:
    t = {"mutants": len(status), "killed": 0, "survived": 0, "accepted": 0, "no tests": 0,
         "other": 0}
    for name, st in status.items():
        if st in ("killed", "timeout", "segfault"):
            t["killed"] += 1
        elif st == "survived":
            t["accepted" if name in accepted else "survived"] += 1
        elif st == "no tests":
            t["no tests"] += 1
        else:
            t["other"] += 1
    return t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", help="module paths (default: every configured one)")
    ap.add_argument("--jobs", type=int, default=2, help="mutants run at once")
    ap.add_argument("--goal", type=float, default=90.0, help="score goal, percent")
    ap.add_argument("--keep", type=Path, help="keep each module's scratch tree under this folder")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    modules = configured_modules()
    missing = sorted(set(modules) ^ set(GUARDS))
    if missing:
        ap.error(f"pyproject's only_mutate and GUARDS disagree on {missing}")
    chosen = args.only or modules
    unknown = [m for m in chosen if m not in GUARDS]
    if unknown:
        ap.error(f"--only: {unknown} are not configured; choose from {modules}")
    results, total = [], {"killed": 0, "survived": 0}
    print(f"{'module':34s} {'mutants':>7s} {'killed':>6s} {'survived':>8s} {'equivalent':>10s}"
          f" {'no tests':>8s} {'score':>6s} {'time':>7s}", flush=True)
    for module in chosen:
        r = run_module(module, args.jobs, args.keep)
        t = tally(r["status"], r["accepted"])
        results.append({**r, "tally": t})
        total["killed"] += t["killed"]
        total["survived"] += t["survived"] + t["no tests"] + t["other"]
        judged = t["killed"] + t["survived"] + t["no tests"] + t["other"]
        score = 100.0 * t["killed"] / judged if judged else float("nan")
        print(f"{module:34s} {t['mutants']:7d} {t['killed']:6d} {t['survived']:8d} "
              f"{t['accepted']:10d} {t['no tests']:8d} {score:5.1f}% {r['seconds']:6.0f}s",
              flush=True)
    judged = total["killed"] + total["survived"]
    score = 100.0 * total["killed"] / judged if judged else float("nan")
    print(f"# score: {total['killed']} of {judged} non-equivalent mutants killed ({score:.1f} %);"
          f" goal {args.goal:g} %")
    for r in results:
        for name, diff in r["diffs"].items():
            if name not in r["accepted"]:
                print(f"\nSURVIVED {name}\n{diff}")
        for name, st in r["status"].items():
            if st not in ("killed", "timeout", "segfault", "survived"):
                print(f"\n{st.upper()} {name}")
    reasons: dict[str, int] = {}
    for r in results:
        for why in r["accepted"].values():
            reasons[why] = reasons.get(why, 0) + 1
    if reasons:
        print("\n# equivalent survivors (not in the score):")
        for why, n in reasons.items():
            print(f"#   {n} x {why}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0 if judged and score >= args.goal else 1


if __name__ == "__main__":
    sys.exit(main())
