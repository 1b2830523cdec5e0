"""The report's figures: matplotlib plots rendered to small embedded PNGs (the front, clamp
strain over the wind band, the NSGA-II history, a drawing of the span ends, the plateau of a
recommendation), each returned as an ``<img>`` tag with a data URI."""

from __future__ import annotations

import base64
import io

import numpy as np

from sbopt.report.words import (_SUSPENSION_POINT, _case_ends, _num, _rule_label, _strain_words,
                                _words)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 11, "axes.grid": True, "grid.alpha": 0.3,
                         "axes.formatter.useoffset": False,
                         "axes.formatter.limits": (-6, 7)})
    return plt


def _plain_log(axis):
    """Plain numbers on a log axis (100, 200, 400), not 10^2 or 2x10^2."""
    from matplotlib.ticker import FuncFormatter, LogLocator

    fmt = FuncFormatter(lambda v, _: _num(v, 3))
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(fmt)
    axis.set_minor_formatter(FuncFormatter(lambda v, _: ""))


IMAGE_DPI = 90


IMAGE_COLOURS = 64
"""Figures are PNGs at this resolution reduced to a palette of this many colours (line art
loses nothing visible; a 300-span report stays near 20 MB)."""


def _img(fig) -> str:
    from PIL import Image

    plt = _plt()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=IMAGE_DPI, bbox_inches="tight")
    plt.close(fig)
    buf.seek(0)
    img = Image.open(buf).convert("RGB").quantize(IMAGE_COLOURS,
                                                   method=Image.Quantize.FASTOCTREE)
    out = io.BytesIO()
    img.save(out, format="png", optimize=True)
    return ('<img alt="figure" src="data:image/png;base64,'
            + base64.b64encode(out.getvalue()).decode() + '">')


def _styles(n):
    """n distinct (marker, colour) pairs: one per series, never repeated."""
    markers = ["s", "^", "v", "D", "P", "X", "<", ">", "h", "p", "d", "H", "8", "o"]
    colours = ["0.25", "C1", "C2", "C4", "C5", "C6", "C8", "C9"]  # C0, C3: front, star
    # both cycle together: pairs repeat only after lcm(14, 8) = 56 series
    return [(markers[i % len(markers)], colours[i % len(colours)]) for i in range(n)]


def _fig_front(rec):
    plt = _plt()
    objs = rec["objectives"]
    chosen = rec["chosen"]
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    if len(objs) >= 2:
        if rec["front"]:
            f = np.array([[d["objectives"][objs[0]], d["objectives"][objs[1]]]
                          for d in rec["front"]])
            ax.plot(f[:, 0], f[:, 1], "o", color="C0", label="optimised (Pareto front)")
        rules = sorted(rec["baselines"].items())
        for (name, b), (mk, colour) in zip(rules, _styles(len(rules))):
            ax.plot(b["objectives"][objs[0]], b["objectives"][objs[1]], mk, ms=7,
                    mfc="none" if not b["feasible"] else None, color=colour,
                    label=_rule_label(name) + ("" if b["feasible"] else " (infeasible)"))
        ax.plot(chosen["objectives"][objs[0]], chosen["objectives"][objs[1]], "*", ms=18,
                color="C3", mec="k", label="recommended", zorder=5)
        ax.set_xlabel(_words(objs[0], rec))
        ax.set_ylabel(_words(objs[1], rec))
        from matplotlib.ticker import MaxNLocator

        for name, axis in ((objs[0], ax.xaxis), (objs[1], ax.yaxis)):
            if name.endswith("damper_count"):
                axis.set_major_locator(MaxNLocator(integer=True))
    else:
        names = ["recommended"] + sorted(rec["baselines"])
        vals = [chosen["objectives"][objs[0]]] + [
            rec["baselines"][n]["objectives"][objs[0]] for n in names[1:]]
        ax.barh([_rule_label(n) for n in names], vals,
                color=["C3"] + ["C7"] * (len(names) - 1))
        ax.set_xlabel(_words(objs[0], rec))
    ax.set_title("Optimised layouts, the recommendation (star) and the rules of thumb "
                 "(open: infeasible)", fontsize=10)
    if len(objs) >= 2:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return _img(fig)


def _fig_strain(problem, rec, items):
    from sbopt.physics.wind.aeolian import wind_speed_m_s
    from sbopt.problems.evaluator import band_spectra
    from sbopt.run.optimise import layouts_from_items

    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.2))
    grid = problem.frequency_grid_hz()
    v = wind_speed_m_s(grid, problem.span.conductor.diameter_m, problem.wind.strouhal_number)
    positive = True
    for k, (name, lo, hi) in enumerate(problem.wind.sub_bands):
        ax.axvspan(lo, hi, color=f"C{k}", alpha=0.07, lw=0)
        ax.text(0.5 * (lo + hi), 1.0, name, transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=8, color="0.3")
    curves = {}
    by_count = {}
    for k, (_, it) in enumerate(items):  # one solve per damper count, all its layouts
        by_count.setdefault((it["ends"].count("x0"), it["ends"].count("xL")), []).append(k)
    for ks in by_count.values():
        spec = band_spectra(problem, layouts_from_items(problem, [items[k][1] for k in ks]),
                            grid, wanted=("clamp_strain",))
        for row, k in enumerate(ks):
            curves[k] = spec["clamp_strain"][row]
    for k, ((label, _), color) in enumerate(zip(items, ("C3", "C0", "C2", "C1"))):
        y = curves[k]
        positive &= bool(np.all(y > 0))
        ax.plot(v, y, lw=1.2, color=color, label=label)
    if positive:
        ax.set_yscale("log")
        _plain_log(ax.yaxis)
    limit = rec["constraints"].get("max_clamp_strain_microstrain")
    if limit:
        ax.axhline(limit, color="k", ls="--", lw=1, label=f"limit {limit:g} microstrain")
    ax.set_xlabel("wind speed (Strouhal), m/s; shaded: the problem's sub-bands")
    ax.set_ylabel(f"suspension-clamp strain, {_strain_words(rec)}")
    ax.set_title("Clamp strain over the wind band", fontsize=10, pad=14)
    ax.legend(fontsize=8)
    return _img(fig)


def _fig_history(rec) -> str:
    """NSGA-II's best value of each objective per generation, for the objectives that moved;
    a one-line note when none did (nothing to plot)."""
    hist = rec.get("history") or []
    keys = [k for k in (hist[0] if hist else {}) if k.startswith("best_")]
    if len(hist) < 2 or not keys:
        return ""
    from sbopt.solvers.decision import metric_words

    def moved(k):
        v = np.array([h[k] for h in hist], float)
        return np.nanmax(v) - np.nanmin(v) > 1e-9 * max(1.0, np.nanmax(np.abs(v)))

    changed = [k for k in keys if moved(k)]
    if not changed:
        return (f'<p class="note">NSGA-II: the best value of each objective was found in the '
                f'first generation and did not change over the {len(hist)} generations.</p>')
    plt = _plt()
    fig, axes = plt.subplots(1, len(changed), figsize=(4.6 * len(changed), 3.0),
                             squeeze=False, layout="constrained")
    gen = [h["generation"] for h in hist]
    for ax, k in zip(axes[0], changed):
        ax.plot(gen, [h[k] for h in hist], "-o", ms=3, color="C0")
        ax.set_xlabel("generation")
        ax.set_ylabel(metric_words(k[len("best_"):]), fontsize=8)
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if k.endswith("damper_count"):
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle("NSGA-II convergence: the best value in the population per generation",
                 fontsize=10)
    return _img(fig)


def _fig_layout(problem, item, ref=_SUSPENSION_POINT, ends=("start", "end")):
    from sbopt.physics.span_model.dampers import DoubleBeamDamper

    from sbopt.problems.placement import flipped
    from sbopt.run.optimise import orientation_label

    plt = _plt()
    d = problem.damper
    flips = {orientation_label(problem, 0): 0, orientation_label(problem, 1): 1}
    lo, hi = problem.position_bounds_m()
    fig, axes = plt.subplots(1, 2, figsize=(10, 2.6))
    for ax, end in zip(axes, ("x0", "xL")):
        ax.plot([0, hi + 1.0], [0, 0], color="k", lw=2)
        ax.plot([0, 0], [-0.05, 0.35], color="0.3", lw=6)  # suspension clamp / insulator
        ax.axvspan(lo, hi, color="C2", alpha=0.08)
        for dist, e, o in zip(item["distances_from_end_m"], item["ends"], item["orientations"]):
            if e != end:
                continue
            ax.plot([dist, dist], [0, -0.12], color="C0", lw=3)
            if isinstance(d, DoubleBeamDamper):
                placed = flipped(d) if flips[o] else d
                for arm, sgn in ((placed.inboard, 1), (placed.outboard, -1)):  # +: to mid-span
                    x1 = dist + sgn * arm.messenger_length_m
                    ax.plot([dist, x1], [-0.12, -0.12], color="C0", lw=1.5)
                    w = 0.04 + 0.03 * arm.mass_kg
                    ax.add_patch(plt.Rectangle((x1 - w / 2, -0.2), w, 0.16, color="C1"))
            ax.annotate(f"{ref.mm(dist)} mm\n{o}", (dist, 0.02), ha="center", fontsize=8,
                        xytext=(0, 8), textcoords="offset points")
        ax.set_xlim(-0.3, hi + 1.0)
        ax.set_ylim(-0.3, 0.5)
        ax.set_yticks([])
        ax.set_xlabel("distance from the suspension point, m " + ("(x = 0)" if end == "x0"
                                                                 else "(x = L)")
                      + (f"; labels: mm from the {ref.short}" if ref.given else ""))
        ax.set_title(f"{ends[0]} (x = 0)" if end == "x0" else f"{ends[1]} (x = L)",
                     fontsize=9)
    fig.suptitle("The recommended layout at each end (green: the installation window)",
                 fontsize=10, y=1.06)
    return _img(fig)


def _fig_plateau(rec, ref=_SUSPENSION_POINT) -> str:
    """The governing value against each damper's distance, the others held: the plateau the
    recommendation sits on."""
    scan = rec.get("plateau")
    if not scan:
        return ""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ends = _case_ends(rec)
    for k, d in enumerate(scan["dampers"]):
        label = f"{ends[0] if d['end'] == 'x0' else ends[1]} damper"
        x = (np.asarray(d["distance_m"]) - ref.offset_m) * 1e3
        ax.plot(x, d["value"], color=f"C{k}", lw=1.3, label=label)
        ax.axvline((d["recommended_m"] - ref.offset_m) * 1e3, color=f"C{k}", ls=":", lw=1)
    limit = (rec.get("constraints") or {}).get(scan["metric"])
    if limit:
        ax.axhline(limit, color="k", ls="--", lw=1, label=f"limit {_num(limit)}")
    ax.set_xlabel(f"distance from the {ref.short}, mm (dotted: recommended)")
    ax.set_ylabel(_words(scan["metric"], rec), fontsize=9)
    ax.set_title("The governing value against each damper's distance, the others held",
                 fontsize=10)
    ax.legend(fontsize=8)
    return _img(fig)
