"""The ``sbopt`` command: one CLI with subcommands over the library API.

Exit status: 0 success, 2 bad input (file, key, value or option; nothing is written),
1 a computation that failed (e.g. a damping fixed point that did not converge).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from sbopt import __version__
from sbopt.analysis import assumptions, bare_mode_count, default_band_hz, response_table, \
    spectrum_table
from sbopt.io.span_file import SpanFileError, load_span
from sbopt.physics.damping import ConstantDamping, ThesisSelfDamping
from sbopt.physics.response import NonConvergenceError
from sbopt.store.atomic import write_text_atomic

__all__ = ["main"]


class UsageError(ValueError):
    """A command-line value is invalid."""


def _positive(name):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not np.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be finite and > 0, got {text!r}")
        return value
    return parse


def _count(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--count must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"--count must be >= 1, got {value}")
    return value


def _damping(text):
    if text == "thesis-eq-2.8":
        return ThesisSelfDamping()
    if text.startswith("constant:"):
        try:
            ratio = float(text.split(":", 1)[1])
        except ValueError:
            ratio = -1.0
        if np.isfinite(ratio) and ratio >= 0:
            return ConstantDamping(ratio)
    raise argparse.ArgumentTypeError("--damping must be 'constant:ZETA' (e.g. constant:0.006) "
                                     f"or 'thesis-eq-2.8', got {text!r}")


def _emit(text: str, output: str | None):
    if output:
        write_text_atomic(output, text)
    else:
        sys.stdout.write(text)


def _cmd_modes(args) -> int:
    span = load_span(args.span)
    if args.count is None and args.max_frequency is None:
        raise UsageError("give --count N or --max-frequency HZ")
    if args.max_frequency is not None and args.max_frequency <= args.min_frequency:
        raise UsageError("--max-frequency must exceed --min-frequency")
    table = spectrum_table(span, count=args.count, max_frequency_hz=args.max_frequency,
                           min_frequency_hz=args.min_frequency)
    if args.json:
        _emit(json.dumps({"frequencies_hz": table["frequency_hz"].tolist()}) + "\n", args.output)
        return 0
    top = float(table["frequency_hz"].iloc[-1]) if len(table) else args.min_frequency
    n_bare = bare_mode_count(span, top)
    lines = [f"# {args.span}: {span.length_m:g} m, {span.tension_n:g} N, "
             f"{len(span.dampers)} damper(s)",
             f"# {len(table)} natural frequencies (undamped, complete: Wittrick-Williams count)",
             f"# the bare span has {n_bare} modes up to {top:.4f} Hz",
             "# damper_i_mass_share: share of the mode's modal mass moving in damper i", ""]
    _emit("\n".join(lines) + table.to_string(index=False, float_format=lambda v: f"{v:.6f}")
          + "\n", args.output)
    return 0


def _cmd_response(args) -> int:
    span = load_span(args.span)
    lo, hi = default_band_hz(span)
    f_lo = args.from_hz if args.from_hz is not None else lo
    f_hi = args.to_hz if args.to_hz is not None else hi
    if f_hi <= f_lo:
        raise UsageError("--to-hz must exceed --from-hz")
    if args.points < 1:
        raise UsageError("--points must be >= 1")
    x_f = 0.5 * span.length_m if args.force_position is None else args.force_position
    if not 0 < x_f < span.length_m:
        raise UsageError(f"--force-position must lie inside the span (0, {span.length_m:g}) m")
    freqs = np.linspace(f_lo, f_hi, args.points)
    table = response_table(span, freqs, x_f, args.force_amplitude, args.damping)
    notes = assumptions(span, args.damping)
    notes["force"] = f"{args.force_amplitude:g} N harmonic point force at x = {x_f:g} m"
    if args.format == "json":
        body = {"assumptions": notes, **{k: table[k].tolist() for k in table.columns}}
        _emit(json.dumps(body) + "\n", args.output)
    elif args.format == "csv":
        head = "".join(f"# {k}: {v}\n" for k, v in notes.items())
        _emit(head + table.to_csv(index=False), args.output)
    else:
        head = "".join(f"# {k}: {v}\n" for k, v in notes.items())
        _emit(head + table.to_string(index=False, float_format=lambda v: f"{v:.5g}") + "\n",
              args.output)
    return 0


def _cmd_optimise(args) -> int:
    import time

    from sbopt.io.problem_file import load_problem
    from sbopt.run.optimise import optimise, summary, write_run
    from sbopt.store.results import RunExistsError, RunFolder

    started = time.time()
    pf = load_problem(args.problem)
    if args.jobs < 1:
        raise UsageError("--jobs must be >= 1")
    folder = RunFolder(args.out)
    try:
        folder.prepare(overwrite=args.overwrite)
    except RunExistsError as exc:
        raise UsageError(str(exc)) from None
    bar = None
    progress = None
    if pf.solver.algorithm == "nsga2":
        from tqdm import tqdm

        bar = tqdm(total=pf.solver.generations, desc=f"NSGA-II {pf.problem.name}",
                   unit="gen", file=sys.stderr, disable=None)

        def progress(row):
            bar.update(1)
            best = {k[5:]: f"{v:.4g}" for k, v in row.items() if k.startswith("best_")}
            bar.set_postfix(best, refresh=False)

    try:
        if args.jobs > 1:
            from joblib import Parallel

            with Parallel(n_jobs=args.jobs) as parallel:
                result, front, base = optimise(pf, parallel, args.jobs, progress)
        else:
            result, front, base = optimise(pf, None, 1, progress)
    finally:
        if bar is not None:
            bar.close()
    write_run(folder, pf, result, front, base, started)
    if args.json:
        sys.stdout.write(json.dumps(summary(pf, front, base)) + "\n")
        return 0
    cols = ["positions_m", "orientations", *pf.problem.objectives, "feasible"]
    print(f"# {pf.problem.name}: {len(front)} design(s) from {result.algorithm}, "
          f"{result.n_evaluations} layouts evaluated in {result.elapsed_s:.1f} s; "
          f"written to {folder.path}")
    print(front[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print("\n# baselines (rules of thumb), same objectives")
    print(base[["name", "positions_m", "orientations", *pf.problem.objectives,
                "feasible"]].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sbopt", description="Stockbridge damper placement: "
                                "exact span model, optimisation and reports.")
    p.add_argument("--version", action="version", version=f"sbopt {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    m = sub.add_parser("modes", help="natural frequencies of a span (complete in the band)")
    m.add_argument("span", help="span file (TOML)")
    m.add_argument("--count", type=_count, help="the lowest N natural frequencies")
    m.add_argument("--max-frequency", type=_positive("--max-frequency"),
                   help="every natural frequency up to this limit, Hz")
    m.add_argument("--min-frequency", type=float, default=0.0,
                   help="start of the band, Hz (default 0)")
    m.add_argument("--json", action="store_true",
                   help='print one JSON object {"frequencies_hz": [...]}')
    m.add_argument("--output", help="write to this file (atomically) instead of stdout")
    m.set_defaults(run=_cmd_modes)

    r = sub.add_parser("response", help="forced response to a harmonic point force")
    r.add_argument("span", help="span file (TOML)")
    r.add_argument("--force-position", type=float, help="m from x = 0 (default mid-span)")
    r.add_argument("--force-amplitude", type=_positive("--force-amplitude"), default=1.0,
                   help="N (default 1)")
    r.add_argument("--from-hz", type=_positive("--from-hz"),
                   help="first frequency, Hz (default Strouhal frequency at 1 m/s)")
    r.add_argument("--to-hz", type=_positive("--to-hz"),
                   help="last frequency, Hz (default Strouhal frequency at 7 m/s)")
    r.add_argument("--points", type=int, default=500, help="number of frequencies (default 500)")
    r.add_argument("--damping", type=_damping,
                   help="override the conductor damping: constant:ZETA or thesis-eq-2.8")
    r.add_argument("--format", choices=("table", "csv", "json"), default="table")
    r.add_argument("--output", help="write to this file (atomically) instead of stdout")
    r.set_defaults(run=_cmd_response)

    o = sub.add_parser("optimise", aliases=["optimize"],
                       help="optimise damper placement (NSGA-II front or SLSQP optimum)")
    o.add_argument("problem", help="problem file (TOML)")
    o.add_argument("--out", required=True, help="run folder to write, e.g. results/NAME")
    o.add_argument("--json", action="store_true",
                   help="print one JSON object with the front and the baselines")
    o.add_argument("--jobs", type=int, default=1, help="worker processes (joblib), default 1")
    o.add_argument("--overwrite", action="store_true", help="replace a finished run in --out")
    o.set_defaults(run=_cmd_optimise)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except SpanFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except UsageError as exc:
        print(f"sbopt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (NonConvergenceError, FloatingPointError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
