"""Chapter 5 of the thesis, redone with the exact model: plots and a summary table.

For the 27.25 m test span (F = 20 N) and the 366 m span (F0 = 370.9 N), both with the thesis
damper, zeta = 0.006 and an assumed messenger loss factor 0.1:
1. one damper moved through the loop length at 2, 4 and 7 m/s (thesis Figs 5.1-5.3);
2. counterweight orientation, heavy mass towards the span end or mid-span (Fig 5.4);
3. symmetric rules against the asymmetric pair, strain against wind speed (Figs 5.7-5.13);
4. rules of thumb against the optimised layouts: the NSGA-II front of low- versus high-wind
   worst clamp strain with the rules marked, and the SLSQP optimum of the worst over 1-7 m/s.
Strain is the outer-layer wire strain at the suspension clamp mouth (EI_min, exact clamped
boundary layer), zero-to-peak, on pinned supports.

Usage: python scripts/chapter5_study.py [--out results/chapter5] [--quick]
Needs matplotlib (installed with sbopt).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sbopt.io.span_file import load_span  # noqa: E402
from sbopt.physics.wind.aeolian import wind_speed_m_s  # noqa: E402
from sbopt.problems.baselines import baselines, evaluate_baselines, one_damper_sweep  # noqa
from sbopt.problems.evaluator import band_spectra  # noqa: E402
from sbopt.problems.placement import (Excitation, Layouts, PlacementProblem,  # noqa: E402
                                      loop_length_m)
from sbopt.solvers.nsga2 import run_nsga2  # noqa: E402
from sbopt.solvers.settings import SolverSettings  # noqa: E402
from sbopt.solvers.slsqp import run_slsqp  # noqa: E402

plt.rcParams.update({"font.size": 11, "axes.grid": True, "grid.alpha": 0.3})
CASES = (("test span 27.25 m, F = 20 N", "thesis-test-span-27840N.toml", 20.0),
         ("366 m span, F0 = 370.9 N", "thesis-366m-two-dampers.toml", 370.9))
OBJ_LOW, OBJ_HIGH = "max_clamp_strain_low_microstrain", "max_clamp_strain_high_microstrain"
WORST = "max_clamp_strain_microstrain"


def make_problem(file, force, objectives):
    span = load_span(ROOT / "problems" / file)
    return PlacementProblem(span.with_dampers(()), span.dampers[0],
                            excitation=Excitation(amplitude_n=force), objectives=objectives)


def fig_sweeps(case, p, out):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    fr = np.linspace(0.2, 1.2, 41)
    lines = []
    for v, band, style in ((2.0, "low", "-"), (4.0, "medium", "--"), (7.0, "high", ":")):
        metric = f"max_clamp_strain_{band}_microstrain"
        res = one_damper_sweep(p, v, fr, "string", (metric,))
        best = fr[int(np.argmin(res[metric]))]
        ax.plot(100 * fr, res[metric], style, lw=2,
                label=f"{v:g} m/s loop, worst in {band} band (best {100 * best:.0f} %)")
        lines.append((v, band, best, float(res[metric].min())))
    ax.set_xlabel("damper position, % of the string loop length at that wind speed")
    ax.set_ylabel("worst suspension-clamp strain, microstrain")
    ax.set_title(f"One damper through the loop (Figs 5.1-5.3): {case}", fontsize=10)
    ax.legend(fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return lines


def strain_curves(p, named_layouts):
    grid = p.frequency_grid_hz(0.25)
    lay = Layouts(*(np.array([getattr(b, k) for b in named_layouts])
                    for k in ("end_a_m", "end_b_m", "flip_a", "flip_b")))
    spec = band_spectra(p, lay, grid)
    v = wind_speed_m_s(grid, p.span.conductor.diameter_m, p.wind.strouhal_number)
    return v, spec["clamp_strain"]


def fig_curves(case, p, names, out, title):
    base = {b.name: b for b in baselines(p)}
    chosen = [base[n] for n in names]
    v, strain = strain_curves(p, chosen)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for b, s in zip(chosen, strain):
        ax.semilogy(v, s, lw=1.2, label=b.name)
    ax.axhline(150, color="k", lw=1, ls="--", label="150 microstrain")
    ax.set_xlabel("wind speed (Strouhal, S = 0.2), m/s")
    ax.set_ylabel("suspension-clamp strain, microstrain")
    ax.set_title(f"{title}: {case}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def fig_front(case, p, front, base_eval, opt, out):
    fig, ax = plt.subplots(figsize=(7, 5))
    f = front.objectives
    ax.plot(f[:, 0], f[:, 1], "o", color="C0", label="NSGA-II front (optimised)")
    for b, m in base_eval:
        if b.name.endswith("-string"):
            ax.plot(m[OBJ_LOW], m[OBJ_HIGH], "s", ms=6)
            ax.annotate(b.name.replace("-string", ""), (m[OBJ_LOW], m[OBJ_HIGH]), fontsize=7,
                        xytext=(4, 2), textcoords="offset points")
    ax.plot(opt.metrics[OBJ_LOW], opt.metrics[OBJ_HIGH], "*", ms=14, color="C3",
            label="SLSQP optimum of the worst over 1-7 m/s")
    ax.set_xlabel("worst clamp strain, 1-3 m/s, microstrain")
    ax.set_ylabel("worst clamp strain, 5-7 m/s, microstrain")
    ax.set_title(f"Rules of thumb (squares) vs optimised: {case}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "chapter5"))
    ap.add_argument("--quick", action="store_true", help="small NSGA-II and one SLSQP start")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    nsga = SolverSettings(population=24 if args.quick else 60,
                          generations=10 if args.quick else 40, seed=1)
    report = ["# Chapter 5 with the exact model", ""]
    for k, (case, file, force) in enumerate(CASES):
        tag = "27m" if k == 0 else "366m"
        p = make_problem(file, force, (OBJ_LOW, OBJ_HIGH))
        report += [f"## {case}", ""]
        loops = {v: (loop_length_m(p, v, "string"), loop_length_m(p, v, "taut-beam"))
                 for v in (2.0, 4.0, 7.0)}
        report.append("loop lengths (string / taut-beam, m): " + ", ".join(
            f"{v:g} m/s {a:.3f} / {b:.3f}" for v, (a, b) in loops.items()))
        for v, band, best, val in fig_sweeps(case, p, out / f"{tag}-one-damper-sweeps.png"):
            report.append(f"- one damper, {v:g} m/s loop: best at {100 * best:.0f} % "
                          f"(worst {band}-band strain {val:.0f} microstrain)")
        fig_curves(case, p, ["thesis-asymmetric-heavy-to-end-string",
                             "thesis-asymmetric-heavy-to-mid-string"],
                   out / f"{tag}-orientation.png", "Counterweight orientation (Fig 5.4)")
        fig_curves(case, p, ["epri-70pct-string", "epri-80pct-string", "thesis-90pct-high-string",
                             "thesis-67pct-low-string", "thesis-asymmetric-heavy-to-end-string"],
                   out / f"{tag}-symmetric-vs-asymmetric.png",
                   "Symmetric rules vs the asymmetric pair (Figs 5.7-5.13)")
        base_eval = evaluate_baselines(p, (OBJ_LOW, OBJ_HIGH, WORST))
        front = run_nsga2(p, nsga)
        p1 = dataclasses.replace(p, objectives=(WORST,))
        opt = run_slsqp(p1, SolverSettings(algorithm="slsqp", starts=1 if args.quick else 3,
                                           seed=1))
        from sbopt.problems.evaluate import evaluate_layouts
        from sbopt.problems.design_space import layouts_of

        (_, lay), = layouts_of(p1, opt.designs)
        opt_m = evaluate_layouts(p, lay, (OBJ_LOW, OBJ_HIGH, WORST))
        opt = dataclasses.replace(opt, metrics=opt_m)
        fig_front(case, p, front, base_eval, opt, out / f"{tag}-front.png")
        report += ["", "| layout | positions from each end, m | orientation | worst 1-7 m/s "
                   "| 1-3 m/s | 5-7 m/s |", "|---|---|---|---|---|---|"]
        rows = sorted(base_eval, key=lambda bm: bm[1][WORST])
        for b, m in rows:
            report.append(f"| {b.name} | {b.end_a_m[0]:.2f} / {b.end_b_m[0]:.2f} | "
                          f"{'flipped' if b.flip_a[0] else 'as defined'} | {m[WORST]:.0f} | "
                          f"{m[OBJ_LOW]:.0f} | {m[OBJ_HIGH]:.0f} |")
        d = opt.designs[0]
        report.append(f"| **SLSQP optimum** | {d['a0']:.2f} / {d['b0']:.2f} | "
                      f"{d.get('fa0')}/{d.get('fb0')} (1 = heavy to end) | "
                      f"{opt_m[WORST][0]:.0f} | {opt_m[OBJ_LOW][0]:.0f} | "
                      f"{opt_m[OBJ_HIGH][0]:.0f} |")
        best_rule = rows[0]
        report += ["", f"best rule: {best_rule[0].name} at {best_rule[1][WORST]:.0f} "
                   f"microstrain; optimum {opt_m[WORST][0]:.0f} "
                   f"({100 * (1 - opt_m[WORST][0] / best_rule[1][WORST]):.0f} % lower)", ""]
    (out / "summary.md").write_text("\n".join(report) + "\n")
    print("\n".join(report))
    print(f"\nplots and summary in {out}")


if __name__ == "__main__":
    main()
