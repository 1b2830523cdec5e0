"""How support fixity moves the worked example (issues 10 and 30): the worst outer-wire clamp
strain over 1-7 m/s of the test-span optimum and of every rule of thumb, with pinned supports,
a suspension clamp whose strands slip (the realistic clamp), an elastic restraint and a
full-stick clamp (the bound), and the optimum re-found under the suspension clamp and under the
full-stick clamp.

Usage: python scripts/support_fixity.py [--generations 25]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbopt.io.problem_file import load_problem  # noqa: E402
from sbopt.physics.span_model.span import with_supports  # noqa: E402
from sbopt.problems.baselines import baselines  # noqa: E402
from sbopt.problems.evaluate import evaluate_layouts  # noqa: E402
from sbopt.problems.placement import Layouts  # noqa: E402
from sbopt.solvers.nsga2 import run_nsga2  # noqa: E402

WORST = "max_clamp_strain_microstrain"
SUPPORTS = (("pinned", "pinned"), ("suspension clamp", "suspension-clamp"),
            ("elastic 1e4 N m/rad", 1e4), ("full-stick clamp", "clamped"))


def with_support(problem, value):
    return dataclasses.replace(problem, span=with_supports(problem.span, value),
                               objectives=(WORST,))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=25)
    args = ap.parse_args(argv)
    pf = load_problem(ROOT / "problems" / "thesis-test-span-placement.toml")
    nominal = with_support(pf.problem, "pinned")
    settings = dataclasses.replace(pf.solver, generations=args.generations)
    opt = run_nsga2(nominal, settings)
    best = int(np.argmin(opt.objectives[:, 0]))
    d = opt.designs[best]
    optimum = Layouts(np.array([[d["a0"]]]), np.array([[d["b0"]]]),
                      np.array([[int(d["fa0"])]]), np.array([[int(d["fb0"])]]))
    rows = [("optimum on pinned supports", optimum)]
    rows += [(b.name, b.layouts()) for b in baselines(nominal)]
    k = nominal.span.conductor
    print(f"suspension clamp: k = {with_supports(nominal.span, 'suspension-clamp').support_rotational_stiffness_n_m_per_rad:.0f} N m/rad")
    print("| layout | " + " | ".join(n for n, _ in SUPPORTS)
          + " | suspension clamp / pinned | full-stick / pinned |")
    print("|---|" + "---|" * (len(SUPPORTS) + 2))
    ratios = []
    for name, lay in rows:
        vals = [float(evaluate_layouts(with_support(pf.problem, v), lay, (WORST,))[WORST][0])
                for _, v in SUPPORTS]
        ratios.append((vals[1] / vals[0], vals[-1] / vals[0]))
        print(f"| {name} | " + " | ".join(f"{v:.0f}" for v in vals)
              + f" | {100 * (ratios[-1][0] - 1):+.1f} % | {100 * (ratios[-1][1] - 1):+.0f} % |")
    rules = ratios[1:]
    print(f"\nrules of thumb: suspension clamp / pinned {100 * (min(r[0] for r in rules) - 1):+.1f}"
          f" % to {100 * (max(r[0] for r in rules) - 1):+.1f} %; full-stick / pinned "
          f"{100 * (min(r[1] for r in rules) - 1):+.0f} % to "
          f"{100 * (max(r[1] for r in rules) - 1):+.0f} %")
    for label, value in (("suspension clamp", "suspension-clamp"), ("full-stick clamp", "clamped")):
        prob = with_support(pf.problem, value)
        opt_c = run_nsga2(prob, settings)
        j = int(np.argmin(opt_c.objectives[:, 0]))
        dd = opt_c.designs[j]
        print(f"optimum re-found on the {label}: {opt_c.objectives[j, 0]:.0f} microstrain with "
              f"the dampers at {dd['a0']:.2f} m and {dd['b0']:.2f} m")


if __name__ == "__main__":
    main()
