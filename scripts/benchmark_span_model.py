"""Benchmark of the exact span model against the FE reference, timed in the same run.

Prints: the time for every natural frequency up to 62 Hz of the 366 m span with two dampers
(304 of them), the time of 1000-frequency response sweeps on the 27.25 m span (one damper) and
the 366 m span (two dampers), and the FE reference model's time on the same tasks at the mesh
that reaches the stated accuracy, with the speed-up ratios.

With ``--baseline REF``: the response sweeps only (constant damping, and the thesis's Eq 2.8
self-damping on the 366 m span), this tree against git revision REF, alternately in
subprocesses of one run, and the ratios.

Usage: python scripts/benchmark_span_model.py [--repeat N] [--quick] [--baseline REF]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CODE = Path(os.environ.get("SBOPT_BENCH_CODE", ROOT))  # which sbopt to import (--baseline)
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(CODE))

from sbopt.io.span_file import load_span  # noqa: E402
from sbopt.physics.span_model.modes import natural_frequencies_hz  # noqa: E402
from sbopt.physics.span_model.response import PointForce, harmonic_response  # noqa: E402
from tests.reference.fe_model import FEModel  # noqa: E402


def best_of(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


RESPONSES = (("27.25 m, 1 damper", "thesis-test-span-27840N.toml", 13.625, 20.0, 0.01),
             ("366 m, 2 dampers", "thesis-366m-two-dampers.toml", 183.0, 370.9, 0.1))


def measure_responses(repeat: int) -> dict:
    """Best-of-repeat seconds of the 1000-frequency response sweeps, by the sbopt on sys.path:
    constant damping on both spans, Eq 2.8 self-damping on the 366 m span."""
    from sbopt.physics.span_model.damping import ThesisSelfDamping

    freqs = np.linspace(7.1, 49.7, 1000)
    out = {}
    for name, file, x_f, amp, _ in RESPONSES:
        span = load_span(ROOT / "problems" / file)
        harmonic_response(span, freqs, PointForce(x_f, amp))  # warm up (compiled kernels)
        out[f"response 1000 f, {name}"] = best_of(
            lambda: harmonic_response(span, freqs, PointForce(x_f, amp)), repeat)[0]
    span = load_span(ROOT / "problems" / RESPONSES[1][1])
    eq28 = lambda: harmonic_response(span, freqs, PointForce(183.0, 370.9),  # noqa: E731
                                     damping=ThesisSelfDamping())
    eq28()
    out["response 1000 f, 366 m, Eq 2.8"] = best_of(eq28, max(1, repeat // 3))[0]
    return out


def baseline(ref: str, repeat: int):
    """The response sweeps, this tree against git revision ref, alternately, one run."""
    from revision_runs import alternate

    rows = alternate(__file__, ["--measure-json", "--repeat", str(repeat)], ref, 3)
    print(f"response sweeps, best of 3 alternating runs (each the best of {repeat}): "
          f"this tree vs {ref}")
    for task in rows["this tree"][0]:
        new = min(r[task] for r in rows["this tree"])
        old = min(r[task] for r in rows[ref])
        print(f"  {task:36s} {new * 1e3:9.2f} ms  vs {old * 1e3:9.2f} ms   ratio "
              f"{old / new:5.2f}x")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5, help="timing repeats (best of)")
    p.add_argument("--quick", action="store_true", help="fewer FE frequencies (extrapolated)")
    p.add_argument("--baseline", help="a git revision to time the responses against")
    p.add_argument("--measure-json", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.measure_json:
        import json

        print(json.dumps(measure_responses(args.repeat)))
        return
    if args.baseline:
        baseline(args.baseline, args.repeat)
        return

    span366 = load_span(ROOT / "problems" / "thesis-366m-two-dampers.toml")
    span27 = load_span(ROOT / "problems" / "thesis-test-span-27840N.toml")
    rows = []

    # --- spectrum: all natural frequencies up to 62 Hz of the 366 m span --------------------
    t_exact, f_exact = best_of(lambda: natural_frequencies_hz(span366, max_frequency_hz=62.0),
                               args.repeat)
    fe = FEModel(span366, element_length_m=0.15, arm_elements=8)
    t_fe, f_fe = best_of(lambda: fe.natural_frequencies_hz(62.0), 1)
    err = np.max(np.abs(f_fe / f_exact - 1)) if f_fe.size == f_exact.size else np.nan
    rows.append(("spectrum 366 m, 2 dampers, <= 62 Hz", f"{f_exact.size} roots", t_exact, t_fe,
                 f"FE {f_fe.size} roots, max rel. error {err:.1e}"))

    # --- response sweeps: 1000 frequencies ---------------------------------------------------
    for (name, _, x_f, amp, h), span in zip(RESPONSES, (span27, span366)):
        freqs = np.linspace(7.1, 49.7, 1000)
        force = PointForce(x_f, amp)
        t_exact, r = best_of(lambda: harmonic_response(span, freqs, force), args.repeat)
        eta = 2 * span.conductor_damping.ratio
        fe = FEModel(span, element_length_m=h, arm_elements=8, extra_nodes_m=[x_f],
                     conductor_loss_factor=eta)
        n_fe = 50 if args.quick else 1000
        sub = freqs[:: 1000 // n_fe]
        t_fe, u = best_of(lambda: fe.response(sub, [(x_f, amp)]), 1)
        t_fe *= 1000 / sub.size
        ref = u[:, fe.node_dof(x_f)]
        got = r.displacement([x_f])[:: 1000 // n_fe, 0]
        err = np.median(np.abs(got / ref - 1))
        rows.append((f"response 1000 f, {name}", "", t_exact, t_fe,
                     f"FE h = {h} m, median rel. difference {err:.1e}"
                     + (" (FE time extrapolated)" if args.quick else "")))

    print(f"{'task':44s} {'exact':>10s} {'FE ref':>10s} {'speed-up':>9s}  notes")
    for task, extra, te, tf, note in rows:
        print(f"{task:44s} {te * 1e3:8.2f} ms {tf * 1e3:8.0f} ms {tf / te:8.0f}x  "
              f"{extra + '; ' if extra else ''}{note}")


if __name__ == "__main__":
    main()
