"""Cost of a line study on this machine: a synthetic line of N spans, each a robust placement
with the damper count free, run on a number of processes (joblib) or a Dask scheduler; prints
the seconds per span, the projected total for N spans, the peak memory per process, and (with a
Dask run) the cluster's overhead per case.

The line (issue 33): N spans (default 300) of 250-450 m drawn with a fixed seed, Drake, tension
by temperature (-5 deg C from 15 deg C at H/w 1700 m) on the line's ruling span, terrain
categories 1 and 2 alternating by section, the catalogue 4R damper (barry-4r), the field-default
coupled EBM, 0-3 dampers per end, the uncertainty set of the shipped robust problem
(problems/thesis-test-span-robust.toml: 11 scenarios, each at 5 installation shifts), the
objectives the damper count and the worst clamp strain over that set, constrained to 150
microstrain zero-to-peak (``--robust front``: the nominal strain, the set applied to the
front and the rules only), NSGA-II 40 x 25 (the shipped line's base problem,
problems/line-drake-base.toml, with those changes).

Only ``--sample`` spans (default 6, spread over the length range) are run; the total is the
sample's mean cost per span times N, divided over the processes (the cases are independent and
started largest first). ``--baseline REF`` runs the same sample serially with this tree and
with REF (exported by git archive), alternately (``--smooth`` for a revision before issue 29, which
reads no terrain turbulence), and prints both and their ratio, and whether the
recommendations agree (the same dampers per end, distances within the decision tolerance).

Usage: python scripts/benchmark_line.py [--spans 300] [--sample 6] [--jobs 2] [--dask]
       python scripts/benchmark_line.py --baseline REF [--sample 2] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CODE = Path(os.environ.get("SBOPT_BENCH_CODE", ROOT))  # which sbopt to import (--baseline)
sys.path.insert(0, str(CODE))
sys.path.insert(1, str(ROOT / "scripts"))

import numpy as np  # noqa: E402

ROBUST = ROOT / "problems" / "thesis-test-span-robust.toml"
BASE = ROOT / "problems" / "line-drake-base.toml"


def line_lengths(n: int, seed: int = 7) -> np.ndarray:
    """N span lengths (m), uniform over 250-450 m, rounded to 0.1 m."""
    return np.round(np.random.default_rng(seed).uniform(250.0, 450.0, n), 1)


def write_line(folder: Path, n_spans: int, sample: int, population: int,
               generations: int, temperature_c: float = -5.0, robust: str = "search",
               smooth: bool = False) -> Path:
    """The synthetic line's base problem, span list (the sample) and sweep file in folder;
    returns the sweep file. The sample: spans picked evenly over the sorted lengths. robust:
    "search" (every candidate's worst case over the set is the objective and the constrained
    value) or "front" (the search is nominal; the front's layouts and the rules are evaluated
    over the set and the recommendation takes robust margins). smooth: without the terrain's
    turbulence (older revisions, for --baseline, read only that)."""
    text = BASE.read_text()
    if smooth:
        text = "\n".join(line for line in text.splitlines()
                         if not line.startswith('turbulence_intensity = "terrain"')) + "\n"
    robust_text = ROBUST.read_text()
    unc = robust_text[robust_text.index("[uncertainty]"):robust_text.index("[solver]")]
    metric = "robust_max_clamp_strain_microstrain" if robust == "search" else \
        "max_clamp_strain_microstrain"
    body = text[:text.index("[objectives]")] + (
        "[objectives]\n"
        f'minimise = ["damper_count", "{metric}"]\n'
        'strain_method = "outer-wire"\nstrain_convention = "zero-to-peak"\n\n'
        f"[constraints]\n{metric} = 150.0\n\n")
    base = body + unc + (
        f'[solver]\nalgorithm = "nsga2"\npopulation = {population}\n'
        f"generations = {generations}\nseed = 1\n")
    (folder / "line-base.toml").write_text(base)
    lengths = line_lengths(n_spans)
    order = np.argsort(lengths)
    picked = sorted(order[np.linspace(0, n_spans - 1, min(sample, n_spans)).round().astype(int)])
    rows = ["span_id,length_m,temperature_c,terrain,from_tower,to_tower"]
    for i in picked:
        rows.append(f"S{i + 1:03d},{lengths[i]:.1f},{temperature_c:g},{1 + (i // 20) % 2},"
                    f"T{i + 1},T{i + 2}")
    (folder / "line-spans.csv").write_text("\n".join(rows) + "\n")
    ruling = float(np.sqrt(np.sum(lengths**3) / np.sum(lengths)))
    (folder / "line-sweep.toml").write_text(
        'name = "benchmark-line"\nbase = "line-base.toml"\n[line]\nspans = "line-spans.csv"\n'
        f"ruling_span = {ruling:.1f}\n[line.reference]\ntemperature = 15.0\n"
        "catenary_parameter = 1700.0\n")
    return folder / "line-sweep.toml"


def _descendants(pid: int) -> list[int]:
    kids = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        kids.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        for k in kids.get(todo.pop(), []):
            out.append(k)
            todo.append(k)
    return out


def peak_rss_mb() -> tuple[float, float]:
    """(this process, the largest worker process) peak resident set, MB: ru_maxrss for this
    process and the children it has waited for, VmHWM of the live ones (joblib's workers
    stay alive between calls). Linux."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    for pid in _descendants(os.getpid()):
        try:
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    kids = max(kids, int(line.split()[1]) / 1024)
        except OSError:
            continue
    return own, kids


def run(sweep: Path, out: Path, **kw) -> tuple[float, dict]:
    """Wall time (s) of the sweep and its records by case id."""
    from sbopt.io.sweep_file import load_sweep
    from sbopt.run.sweep import load_records, run_sweep

    spec = load_sweep(sweep)
    t0 = time.perf_counter()
    run_sweep(spec, out, sweep.parent, **kw)
    return time.perf_counter() - t0, load_records(out)


def decisions(records: dict) -> dict:
    """Per span: (dampers per end, distances from the ends, m) of the recommendation."""
    out = {}
    for rec in records.values():
        sid = (rec.get("line") or {}).get("span_id", rec["id"])
        if rec.get("status") != "done":
            out[sid] = ("failed", rec.get("error"))
            continue
        ch = rec["chosen"]
        out[sid] = ((rec.get("recommendation") or {}).get("dampers_per_end"),
                    [round(d, 4) for d in ch["distances_from_end_m"]])
    return out


def agree(a: dict, b: dict, tolerance_m: float = 0.01) -> list[str]:
    """Spans whose recommendations differ (count per end, or a distance beyond tolerance)."""
    bad = []
    for sid in sorted(set(a) | set(b)):
        x, y = a.get(sid), b.get(sid)
        if x is None or y is None or x[0] != y[0] or len(x[1]) != len(y[1]) or any(
                abs(p - q) > tolerance_m for p, q in zip(sorted(x[1]), sorted(y[1]))):
            bad.append(sid)
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", type=int, default=300, help="spans in the line")
    ap.add_argument("--sample", type=int, default=6, help="spans actually run")
    ap.add_argument("--jobs", type=int, default=2, help="processes")
    ap.add_argument("--dask", action="store_true",
                    help="also on a local Dask cluster of --jobs single-threaded workers")
    ap.add_argument("--population", type=int, default=40)
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--robust", choices=("search", "front"), default="search",
                    help="search: every candidate over the uncertainty set (default); front: "
                         "a nominal search, the front and the rules over the set")
    ap.add_argument("--smooth", action="store_true",
                    help="smooth flow (for --baseline against a revision before issue 29)")
    ap.add_argument("--temperature", type=float, default=-5.0,
                    help="deg C of every span (default -5: TB 273's coldest-month mean)")
    ap.add_argument("--baseline", help="a git revision to time against, in the same run")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--child-json", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="sbopt-line-"))
    try:
        if args.child_json:  # one serial run for --baseline: seconds and decisions as JSON
            sweep = Path(args.child_json)
            seconds, records = run(sweep, tmp / "run", n_jobs=1)
            print(json.dumps({"seconds": seconds, "decisions": decisions(records),
                              "evaluations": sum(r.get("n_evaluations", 0)
                                                 for r in records.values())}))
            return 0
        sweep = write_line(tmp, args.spans, args.sample, args.population, args.generations,
                           args.temperature, args.robust, args.smooth)
        n = args.sample
        print(f"synthetic line: {args.spans} spans of 250-450 m (Drake, -5 deg C on the ruling "
              f"span, terrain 1/2, barry-4r, coupled EBM, 0-3 per end, robust set of "
              f"{ROBUST.name}, NSGA-II {args.population} x {args.generations}); "
              f"{n} spans run")
        if args.baseline:
            from revision_runs import alternate

            rows = alternate(__file__, ["--child-json", str(sweep)], args.baseline, args.repeat)
            new = min(r["seconds"] for r in rows["this tree"])
            old = min(r["seconds"] for r in rows[args.baseline])
            print(f"serial, best of {args.repeat}: this tree {new / n:.1f} s/span, "
                  f"{args.baseline} {old / n:.1f} s/span, ratio {old / new:.2f}x")
            differ = agree(rows["this tree"][0]["decisions"], rows[args.baseline][0]["decisions"])
            print("recommendations agree within 10 mm on every sampled span" if not differ else
                  f"recommendations differ on {', '.join(differ)}")
            return 0
        seconds, records = run(sweep, tmp / "joblib", n_jobs=args.jobs)
        failed = [r["id"] for r in records.values() if r.get("status") != "done"]
        per_span = seconds * args.jobs / n  # process-seconds per span
        total = per_span * args.spans / args.jobs
        own, kids = peak_rss_mb()
        print(f"{args.jobs} processes: {seconds:.0f} s for {n} spans = {per_span:.1f} "
              f"process-s per span; {args.spans} spans: {total / 3600:.2f} h on {args.jobs} "
              f"processes (target 1 h)")
        print(f"peak RSS: main {own:.0f} MB, largest worker {kids:.0f} MB (limit 2048 MB)")
        for sid, (per_end, dists) in sorted(decisions(records).items()):
            print(f"  {sid}: {per_end} per end at {dists} m")
        print(f"  layouts evaluated in the searches: "
              f"{sum(r.get('n_evaluations', 0) for r in records.values())}")
        if failed:
            print(f"FAILED cases: {', '.join(failed)}")
        if args.dask:
            from dask.distributed import LocalCluster

            with LocalCluster(n_workers=args.jobs, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster:
                d_seconds, d_records = run(sweep, tmp / "dask",
                                           scheduler=cluster.scheduler_address)
            overhead = (d_seconds - seconds) * args.jobs / n
            print(f"dask, {args.jobs} workers: {d_seconds:.0f} s ({overhead:+.1f} s per case "
                  f"against joblib); {args.spans} spans on 16 workers: "
                  f"{(per_span + max(overhead, 0.0)) * args.spans / 16 / 60:.0f} min")
            differ = agree(decisions(records), decisions(d_records))
            print("dask and joblib agree on every span" if not differ else
                  f"dask and joblib differ on {', '.join(differ)}")
        return 1 if failed else 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
