"""Placement commands: optimise, sensitivity."""

from __future__ import annotations

import io
import json
import sys

from sbopt.cli.common import UsageError, parse_layout, table_out
from sbopt.store.atomic import write_bytes_atomic


def _cmd_optimise(args) -> int:
    import time

    from sbopt.io.problem_file import load_problem
    from sbopt.run.optimise import alternatives_table, optimise, summary, write_run
    from sbopt.store.results import RunExistsError, staged_run

    started = time.time()
    pf = load_problem(args.problem)
    if args.jobs < 1:
        raise UsageError("--jobs must be >= 1")
    from sbopt.run.estimate import WorkTooLargeError, check_work, estimate_problem

    try:
        check_work(estimate_problem(pf), args.allow_large, args.jobs)
    except WorkTooLargeError as exc:
        raise UsageError(str(exc)) from None
    bar = None
    progress = None
    if pf.solver.algorithm == "nsga2":
        from sbopt.cli.progress import Progress

        bar = Progress(pf.solver.generations, f"NSGA-II {pf.problem.name}", "generations")

        def on_generation(row):
            best = {"best " + k[5:]: float(v) for k, v in row.items() if k.startswith("best_")}
            bar.update(int(row["generation"]), **best)

        progress = on_generation

    try:  # written into a staging folder, swapped into --out only when complete
        with staged_run(args.out, overwrite=args.overwrite) as staging:
            if args.jobs > 1:
                from joblib import Parallel

                with Parallel(n_jobs=args.jobs) as parallel:
                    result, front, base = optimise(pf, parallel, args.jobs, progress)
            else:
                result, front, base = optimise(pf, None, 1, progress)
            if bar is not None:
                bar.close()
            write_run(staging, pf, result, front, base, started)
    except RunExistsError as exc:
        raise UsageError(str(exc)) from None
    finally:
        if bar is not None:
            bar.close()
    s = summary(pf, front, base, alternatives_table(pf.problem, result))
    if args.json:
        sys.stdout.write(json.dumps(s) + "\n")
        return 0
    cols = ["positions_m", "orientations", *pf.problem.objectives, "feasible"]
    print(f"# {pf.problem.name}: {len(front)} design(s) from {result.algorithm}, "
          f"{result.n_evaluations} layouts evaluated in {result.elapsed_s:.1f} s; "
          f"written to {args.out}")
    from sbopt.physics.span_model.span import support_label
    from sbopt.run.optimise import strain_definition

    print(f"# strain: {strain_definition(pf.problem)}")
    if s["definitions"].get("strain_uncertainty"):
        print(f"# strain uncertainty: {s['definitions']['strain_uncertainty']}")
    print(f"# supports: "
          f"{support_label(pf.problem.span)}")
    print(front[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print("\n# baselines (rules of thumb), same objectives")
    print(base[["name", "positions_m", "orientations", *pf.problem.objectives,
                "feasible"]].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"\n# recommended: {s['recommendation']['reason']}")
    return 0


def _cmd_sensitivity(args) -> int:
    from pathlib import Path

    import pandas as pd

    from sbopt.io.problem_file import load_problem
    from sbopt.problems.design_space import layouts_of, variables
    from sbopt.problems.robust import Uncertainty, sensitivity

    pf = load_problem(args.problem)
    problem = pf.problem
    if problem.uncertainty is None:
        raise UsageError("the problem has no [uncertainty] table to vary")
    names = [v.name for v in variables(problem)]
    designs = [parse_layout(t) for t in (args.layout or [])]
    labels = [f"layout {i}" for i in range(len(designs))]
    if args.from_run:
        front = pd.read_parquet(Path(args.from_run) / "front.parquet")
        for obj in problem.objectives:
            if obj in front.columns:
                row = front.loc[front[obj].idxmin()]
                designs.append({k[4:]: float(row[k]) for k in front.columns
                                if k.startswith("var_")})
                labels.append(f"best {obj}")
    if not designs:
        raise UsageError("give --layout NAME=VALUE,... or --run RUN")
    for d in designs:
        unknown = set(d) - set(names)
        missing = set(names) - set(d) - {"n"}
        if unknown or missing:
            raise UsageError(f"--layout needs exactly the variables {', '.join(names)}; "
                             f"unknown {sorted(unknown)}, missing {sorted(missing)}")
    groups = layouts_of(problem, designs)
    if len(groups) != 1:
        raise UsageError("all layouts must have the same damper count")
    (idx, lay), = groups
    objs = [o for o in problem.objectives if not o.startswith(("robust_", "spread_"))] or \
        [problem.objectives[0].split("_", 1)[1]]
    unc: Uncertainty = problem.uncertainty
    rows = sensitivity(problem, lay, unc, objs)
    table = pd.DataFrame(rows)
    order = {int(i): labels[k] for k, i in enumerate(idx)}
    table["layout"] = [order[int(b)] for b in table["layout"]]
    nominal = table[table.input == "nominal"].set_index("layout")
    for o in objs:
        table[f"{o}_change_pct"] = [100 * (v / nominal.loc[lab, o] - 1)
                                    for v, lab in zip(table[o], table["layout"])]
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        o = objs[0]
        inputs = [i for i in dict.fromkeys(table.input) if i != "nominal"]
        fig, ax = plt.subplots(figsize=(8, 0.6 * len(inputs) + 1.6))
        for k, lab in enumerate(labels):
            sub = table[table.layout == lab]
            for j, inp in enumerate(inputs):
                v = sub[sub.input == inp][f"{o}_change_pct"]
                y = j + 0.3 * (k - (len(labels) - 1) / 2)
                ax.plot([v.min(), v.max()], [y, y], lw=6, color=f"C{k}", alpha=0.8,
                        label=lab if j == 0 else None, solid_capstyle="butt")
                ax.plot(v, [y] * len(v), "o", color=f"C{k}", ms=5)
        ax.axvline(0, color="k", lw=0.8)
        ax.axvline(100 * unc.fragility_threshold, color="C3", ls="--", lw=1,
                   label=f"fragility threshold {100 * unc.fragility_threshold:g} %")
        ax.set_yticks(range(len(inputs)), inputs)
        ax.set_xlabel(f"change of {o} from nominal, %")
        ax.set_title("Sensitivity to each uncertain input and jointly", fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120)
        write_bytes_atomic(args.plot, buf.getvalue())
    notes = {"uncertainty": str(dict(unc.values)), "position_tolerance_m":
             str(unc.position_tolerance_m), "layouts": "; ".join(
                 f"{lab}: {d}" for lab, d in zip(labels, designs))}
    table_out(table, args.format, args.output, notes)
    return 0


def register(sub) -> None:
    """Add this group's subcommands to the subparsers ``sub``."""
    o = sub.add_parser("optimise", aliases=["optimize"],
                       help="optimise damper placement (NSGA-II front or SLSQP optimum)")
    o.add_argument("problem", help="problem file (TOML)")
    o.add_argument("--out", required=True, help="run folder to write, e.g. results/NAME")
    o.add_argument("--json", action="store_true",
                   help="print one JSON object with the front and the baselines")
    o.add_argument("--jobs", type=int, default=1, help="worker processes (joblib), default 1")
    o.add_argument("--overwrite", action="store_true", help="replace a finished run in --out")
    o.add_argument("--allow-large", action="store_true",
                   help="run even when the estimated work or memory exceeds the limits")
    o.set_defaults(run=_cmd_optimise)

    se = sub.add_parser("sensitivity", help="how a layout's objectives move over each "
                                            "uncertain input, one at a time and jointly")
    se.add_argument("problem", help="problem file with an [uncertainty] table")
    se.add_argument("--layout", action="append",
                    help="design variables, e.g. a0=2.4,b0=2.4,fa0=1,fb0=1 (repeatable)")
    se.add_argument("--run", dest="from_run", metavar="RUN",
                    help="also take the best layout of each objective of this run")
    se.add_argument("--plot", help="write a PNG tornado plot here")
    se.add_argument("--format", choices=("table", "csv", "json"), default="table")
    se.add_argument("--output", help="write to this file (atomically)")
    se.set_defaults(run=_cmd_sensitivity)
