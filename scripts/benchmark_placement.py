"""Benchmark of placement optimisation on the 366 m span (issues 3 and 11).

Prints: layouts evaluated per second one by one, batched, and batched over worker processes
(the same 200 layouts, measured in this run), batched with the strain or the exact antinode
amplitude (max |w| over the span) as the only objective, then the wall time of NSGA-II with
population 100 for 100 generations, two dampers with orientation, 1-7 m/s
(problems/thesis-366m-point-force). Then the same for the energy balance method
(problems/thesis-366m-ebm: exact coupled, and one-way), batched, with its ratio to the
point-force evaluation of the same layouts in this run, and its NSGA-II wall time.

With ``--baseline REF`` (a git revision) it instead times the batched evaluation of the same
layouts by this tree and by REF (exported to a temporary folder and imported in a subprocess),
alternately, in one run, and prints each throughput and the ratio: point force with constant
damping and with the thesis's Eq 2.8 (each code on its own default grid), the coupled EBM, and
robust evaluation (problems/thesis-test-span-robust: all scenarios of 16 layouts); then, for
each code, what Eq 2.8 costs against constant damping.

Usage: python scripts/benchmark_placement.py [--jobs 2] [--generations 100] [--population 100]
       [--skip-point-force-nsga]
       python scripts/benchmark_placement.py --baseline REF [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

import os  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CODE = Path(os.environ.get("SBOPT_BENCH_CODE", ROOT))  # which sbopt to import (--baseline)
sys.path.insert(0, str(CODE))

from joblib import Parallel  # noqa: E402

from sbopt.io.problem_file import load_problem  # noqa: E402
from sbopt.problems.design_space import evaluate_designs, variables  # noqa: E402
from sbopt.solvers.nsga2 import run_nsga2  # noqa: E402


def random_designs(problem, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = {}
        for v in variables(problem):
            d[v.name] = (float(rng.uniform(*v.bounds)) if v.kind == "real"
                         else int(rng.integers(v.bounds[0], v.bounds[1] + 1)))
        out.append(d)
    return out


CASES = ("point force, constant zeta", "point force, Eq 2.8", "EBM coupled", "robust, 27 m")
ROBUST_LAYOUTS = 16
"""Layouts of the robust case (problems/thesis-test-span-robust: every layout at each of its
scenarios and their nominal, for the nominal and the robust objective); the others take 64."""


def measure(n_layouts: int = 64) -> dict:
    """Batched layouts per second of the CASES with the sbopt on sys.path (same layouts)."""
    from sbopt.physics.span_model.damping import ThesisSelfDamping

    pf = load_problem(ROOT / "problems" / "thesis-366m-point-force.toml").problem
    eq28 = dataclasses.replace(pf, excitation=dataclasses.replace(
        pf.excitation, damping=ThesisSelfDamping()))
    ebm = load_problem(ROOT / "problems" / "thesis-366m-ebm.toml").problem
    robust = load_problem(ROOT / "problems" / "thesis-test-span-robust.toml").problem
    out = {}
    for name, p in zip(CASES, (pf, eq28, ebm, robust)):
        n = ROBUST_LAYOUTS if p is robust else n_layouts
        designs = random_designs(p, n)
        evaluate_designs(p, designs[:2])  # warm up
        # the steady state, as in an optimisation: best of up to 3 evaluations (within 20 s);
        # the first touches fresh memory, which costs the array-heavy older code most
        best, start = np.inf, time.perf_counter()
        for _ in range(3):
            t0 = time.perf_counter()
            evaluate_designs(p, designs)
            best = min(best, time.perf_counter() - t0)
            if time.perf_counter() - start > 20.0:
                break
        out[name] = n / best
    return out


def baseline(ref: str, repeat: int):
    """This tree against git revision ref, alternately in subprocesses, one run."""
    from revision_runs import alternate

    rows = alternate(__file__, ["--measure-json"], ref, repeat)
    print(f"batched layouts per second, 366 m, 64 random layouts (the robust case: the 27 m "
          f"test span, {ROBUST_LAYOUTS}), best of {repeat} alternating runs (each the best of up "
          f"to 3 evaluations): this tree vs {ref}")
    for case in CASES:
        new = max(r[case] for r in rows["this tree"])
        old = max(r[case] for r in rows[ref])
        print(f"  {case:28s} {new:8.2f}  vs {old:8.2f}   ratio {new / old:5.2f}x")
    for label, rs in (("this tree", rows["this tree"]), (ref, rows[ref])):
        cost = max(r[CASES[0]] for r in rs) / max(r[CASES[1]] for r in rs)
        print(f"  Eq 2.8 costs {cost:5.2f}x the constant-damping evaluation ({label}; "
              "issue 16: at most 3x)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--skip-point-force-nsga", action="store_true")
    ap.add_argument("--baseline", help="a git revision to time against, in the same run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--measure-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.measure_json:
        import json

        print(json.dumps(measure()))
        return
    if args.baseline:
        baseline(args.baseline, args.repeat)
        return
    pf = load_problem(ROOT / "problems" / "thesis-366m-point-force.toml")
    problem = pf.problem
    designs = random_designs(problem, 200)
    grid = problem.frequency_grid_hz()
    print(f"366 m span, 2 dampers with orientation, 1-7 m/s: {grid.size} grid frequencies "
          f"+ peak refinement per layout")

    evaluate_designs(problem, designs[:4])  # warm up (first calls pay for imports and caches)
    t0 = time.perf_counter()
    one = [evaluate_designs(problem, [d]).objectives[0] for d in designs[:50]]
    t_one = (time.perf_counter() - t0) / 50
    t0 = time.perf_counter()
    batched = evaluate_designs(problem, designs).objectives
    t_batch = (time.perf_counter() - t0) / len(designs)
    with Parallel(n_jobs=args.jobs) as par:
        evaluate_designs(problem, designs[:8], par, args.jobs)  # start the workers
        t0 = time.perf_counter()
        par_res = evaluate_designs(problem, designs, par, args.jobs).objectives
        t_par = (time.perf_counter() - t0) / len(designs)
    assert np.allclose(np.asarray(one), batched[:50], rtol=1e-10)
    assert np.allclose(par_res, batched, rtol=1e-12)
    print(f"one by one:           {1 / t_one:8.1f} layouts/s")
    print(f"batched:              {1 / t_batch:8.1f} layouts/s  ({t_one / t_batch:.1f}x)")
    print(f"batched, {args.jobs} processes: {1 / t_par:8.1f} layouts/s  ({t_one / t_par:.1f}x)")
    for objs in (("max_clamp_strain_microstrain",), ("max_amplitude_over_diameter",)):
        p1 = dataclasses.replace(problem, objectives=objs)
        t0 = time.perf_counter()
        evaluate_designs(p1, designs)
        t1 = (time.perf_counter() - t0) / len(designs)
        print(f"batched, {objs[0]} only: {1 / t1:8.1f} layouts/s")

    settings = dataclasses.replace(pf.solver, population=args.population,
                                   generations=args.generations)
    if not args.skip_point_force_nsga:
        nsga(problem, settings, args, "point force")

    pe = load_problem(ROOT / "problems" / "thesis-366m-ebm.toml")
    ebm = pe.problem
    one_way = dataclasses.replace(ebm, excitation=dataclasses.replace(ebm.excitation,
                                                                      coupling="one-way"))
    print(f"\nEBM ({ebm.excitation.wind_power_curve}, {ebm.excitation.damping.describe()}): "
          f"{ebm.frequency_grid_hz().size} grid frequencies (half the mode spacing) + peak "
          "refinement per layout")
    # the ratio to the point force: each warmed up (the first call loads the compiled
    # kernels), then timed alternately, best of 3 each
    cases = {"point force": problem, "coupled (exact)": ebm, "one-way": one_way}
    for p in cases.values():
        evaluate_designs(p, designs[:4])
    best = dict.fromkeys(cases, np.inf)
    for _ in range(3):
        for name, p in cases.items():
            t0 = time.perf_counter()
            evaluate_designs(p, designs)
            best[name] = min(best[name], (time.perf_counter() - t0) / len(designs))
    t_pf = best["point force"]
    for name in ("coupled (exact)", "one-way"):
        t_e = best[name]
        print(f"EBM {name:16s} batched: {1 / t_e:8.1f} layouts/s  ({t_pf / t_e:.2f}x the "
              f"point-force evaluation of the same layouts, {1 / t_pf:.1f} layouts/s, "
              "this run; best of 3 alternating)")
    nsga(ebm, dataclasses.replace(pe.solver, population=args.population,
                                  generations=args.generations), args, "EBM coupled")


def nsga(problem, settings, args, label):
    t0 = time.perf_counter()
    with Parallel(n_jobs=args.jobs) as par:
        res = run_nsga2(problem, settings, par, args.jobs)
    wall = time.perf_counter() - t0
    print(f"NSGA-II {label} {settings.population} x {settings.generations}, {args.jobs} "
          f"processes: {wall:.1f} s wall, {res.n_evaluations} layouts "
          f"({res.n_evaluations / wall:.1f} layouts/s), front of {len(res.designs)}; best "
          f"{problem.objectives[0]} = {res.objectives[:, 0].min():.1f}")


if __name__ == "__main__":
    main()
