"""Run one placement optimisation and describe its designs and baselines (library API)."""

from __future__ import annotations

import datetime as _dt
import platform
import time

import numpy as np
import pandas as pd

from sbopt import __version__
from sbopt.io.problem_file import ProblemFile, inline_inputs
from sbopt.physics.span_model.dampers import DoubleBeamDamper
from sbopt.physics.span_model.span import support_label
from sbopt.problems.baselines import evaluate_baselines
from sbopt.problems.design_space import layouts_of
from sbopt.problems.evaluator import BELOW_DATA, CONSTANT_SHARE, CURVE_LIMIT
from sbopt.problems.placement import PlacementProblem
from sbopt.solvers.nsga2 import run_nsga2
from sbopt.solvers.result import OptimisationResult
from sbopt.solvers.slsqp import run_slsqp
from sbopt.store.results import RunFolder

__all__ = ["optimise", "describe_layout", "front_table", "baselines_table", "write_run",
           "alternatives_table", "plateau_rise", "plateau_scan",
           "summary", "CURVE_LIMIT", "BELOW_DATA", "CONSTANT_SHARE", "EBM_FLAGS",
           "dedupe_front"]


EBM_FLAGS = (CURVE_LIMIT, BELOW_DATA, CONSTANT_SHARE)
"""The EBM's range flags a layout carries (:mod:`sbopt.problems.evaluator`)."""


def layouts_from_items(problem: PlacementProblem, items):
    """Layouts (one per item) from summary items (ends, distances_from_end_m, orientations)."""
    from sbopt.problems.placement import Layouts

    rows = []
    for it in items:
        a = [(d, o) for d, e, o in zip(it["distances_from_end_m"], it["ends"],
                                       it["orientations"]) if e == "x0"]
        b = [(d, o) for d, e, o in zip(it["distances_from_end_m"], it["ends"],
                                       it["orientations"]) if e == "xL"]
        rows.append((a, b))
    ka, kb = len(rows[0][0]), len(rows[0][1])
    if any(len(a) != ka or len(b) != kb for a, b in rows):
        raise ValueError("items with different damper counts")
    flip = {orientation_label(problem, 0): 0, orientation_label(problem, 1): 1}
    return Layouts(np.array([[d for d, _ in a] for a, _ in rows]).reshape(len(rows), ka),
                   np.array([[d for d, _ in b] for _, b in rows]).reshape(len(rows), kb),
                   np.array([[flip[o] for _, o in a] for a, _ in rows], np.int64).reshape(
                       len(rows), ka),
                   np.array([[flip[o] for _, o in b] for _, b in rows], np.int64).reshape(
                       len(rows), kb))


def orientation_label(problem: PlacementProblem, flip: int) -> str:
    """Which counterweight points towards mid-span, in words."""
    d = problem.damper
    if not isinstance(d, DoubleBeamDamper) or d.inboard.mass_kg == d.outboard.mass_kg:
        return "flipped" if flip else "as-defined"
    inboard_heavy = (d.inboard.mass_kg > d.outboard.mass_kg) != bool(flip)
    return "heavy-to-mid" if inboard_heavy else "heavy-to-end"


def describe_layout(problem: PlacementProblem, end_a, end_b, flip_a, flip_b) -> dict:
    """positions_m (absolute, from x = 0, ascending), distances from each end, orientations."""
    length = problem.span.length_m
    items = [(float(x), "x0", float(x), int(f)) for x, f in zip(end_a, flip_a)]
    items += [(length - float(x), "xL", float(x), int(f)) for x, f in zip(end_b, flip_b)]
    items.sort()
    return {"positions_m": [round(p, 6) for p, _, _, _ in items],
            "ends": [e for _, e, _, _ in items],
            "distances_from_end_m": [round(d, 6) for _, _, d, _ in items],
            "orientations": [orientation_label(problem, f) for _, _, _, f in items]}


def _designs_layouts(problem, designs):
    out = [None] * len(designs)
    for idx, lay in layouts_of(problem, designs):
        for row, i in enumerate(idx):
            out[i] = describe_layout(problem, lay.end_a_m[row], lay.end_b_m[row],
                                     lay.flip_a[row], lay.flip_b[row])
    return out


def _nominal_objectives(problem):
    return [o for o in problem.objectives if not o.startswith(("robust_", "spread_"))] or [
        o.split("_", 1)[1] for o in problem.objectives]


def _robust_columns(problem, items):
    """robust_/spread_ values and the fragile flag per layout item, batched per damper count
    (layouts of one count share a batch); None without an uncertainty set. The damper count
    is not uncertain: its robust value is itself."""
    from sbopt.problems.robust import evaluate_robust

    if problem.uncertainty is None or not items:
        return None
    nominal = [n for n in _nominal_objectives(problem) if n != "damper_count"]
    groups: dict[tuple, list[int]] = {}
    for i, it in enumerate(items):
        key = (it["ends"].count("x0"), it["ends"].count("xL"))
        groups.setdefault(key, []).append(i)
    rows: list[dict] = [{} for _ in items]
    for idx in groups.values():
        sub = [items[i] for i in idx]
        res = evaluate_robust(problem, layouts_from_items(problem, sub), problem.uncertainty,
                              tuple(f"robust_{n}" for n in nominal))
        for j, i in enumerate(idx):
            row = rows[i]
            for n in nominal:
                row[f"robust_{n}"] = float(res[f"robust_{n}"][j])
                row[f"spread_{n}"] = float(res[f"spread_{n}"][j])
            if "damper_count" in _nominal_objectives(problem) or \
                    "robust_damper_count" in problem.objectives:
                count = float(len(items[i]["ends"]))
                row["robust_damper_count"], row["spread_damper_count"] = count, 0.0
            row["fragile"] = bool(res["fragile"][j])
    return rows


def front_table(problem: PlacementProblem, result: OptimisationResult) -> pd.DataFrame:
    rows = []
    lays = _designs_layouts(problem, result.designs)
    for i, (design, lay) in enumerate(zip(result.designs, lays)):
        row = {"design": i, "positions_m": lay["positions_m"],
               "distances_from_end_m": lay["distances_from_end_m"], "ends": lay["ends"],
               "orientations": lay["orientations"]}
        row.update({f"var_{k}": v for k, v in design.items()})
        for name in problem.objectives:
            row[name] = float(result.metrics[name][i])
        for j, (name, limit) in enumerate(problem.constraints):
            row[f"constraint_{name}_le_{limit:g}"] = float(result.constraints[i, j])
            row.setdefault(name, float(result.metrics[name][i]))
        row["feasible"] = bool(np.all(result.constraints[i] <= 1e-9))
        for flag in EBM_FLAGS:
            if flag in result.metrics:
                v = result.metrics[flag][i]
                row[flag] = float(v) if flag == CONSTANT_SHARE else int(v)
        rows.append(row)
    if problem.uncertainty is not None:
        for row, extra in zip(rows, _robust_columns(problem, lays)):
            row.update({k: v for k, v in extra.items() if k not in row})
    return pd.DataFrame(rows)


def baselines_table(problem: PlacementProblem) -> pd.DataFrame:
    rows = []
    lo, hi = problem.position_bounds_m()
    for base, metrics in evaluate_baselines(problem):
        lay = describe_layout(problem, base.end_a_m, base.end_b_m, base.flip_a, base.flip_b)
        row = {"name": base.name, "description": base.description, **lay}
        row.update(metrics)
        row["within_design_window"] = bool(all(lo <= d <= hi for d in
                                               lay["distances_from_end_m"]))
        cons_ok = all(metrics[n] <= lim for n, lim in problem.constraints)
        row["feasible"] = bool(cons_ok and metrics["geometry_violation_m"] <= 0)
        rows.append(row)
    if problem.uncertainty is not None:
        for row, extra in zip(rows, _robust_columns(problem, rows)):
            row.update({k: v for k, v in extra.items() if k not in row})
    return pd.DataFrame(rows)


def dedupe_front(front: pd.DataFrame, tolerance_m: float = 0.01) -> pd.DataFrame:
    """Front rows whose layouts lie within the installation tolerance of an earlier row's
    (same ends and orientations, every clamp within tolerance_m, m) dropped; designs
    renumbered."""
    from sbopt.solvers.decision import same_layout

    kept, rows = [], []
    for i, row in front.iterrows():
        item = {"positions_m": list(row["positions_m"]), "ends": list(row["ends"]),
                "orientations": list(row["orientations"])}
        if not any(same_layout(item, k, tolerance_m) for k in kept):
            kept.append(item)
            rows.append(i)
    out = front.loc[rows].reset_index(drop=True)
    if "design" in out:
        out["design"] = range(len(out))
    return out


def alternatives_table(problem: PlacementProblem, result: OptimisationResult) -> pd.DataFrame:
    """The result's near-optimal alternatives (feasible, off the Pareto set) as front rows;
    empty when there are none."""
    if result.alternatives is None:
        return pd.DataFrame()
    return front_table(problem, result.alternatives)


def optimise(pf: ProblemFile, parallel=None, n_chunks: int = 1, progress=None):
    """Solve a problem file's problem with its solver; returns (result, front, baselines).
    The front is de-duplicated to the problem's installation tolerance; the result's
    alternatives (:func:`alternatives_table`) are the tie-break's further candidates."""
    s = pf.solver
    if s.algorithm == "nsga2":
        result = run_nsga2(pf.problem, s, parallel, n_chunks, progress)
    else:
        result = run_slsqp(pf.problem, s)
    front = dedupe_front(front_table(pf.problem, result), pf.decision.tolerance_m)
    return result, front, baselines_table(pf.problem)


def _versions():
    import numpy
    import pymoo
    import scipy

    return {"sbopt": __version__, "python": platform.python_version(),
            "numpy": numpy.__version__, "scipy": scipy.__version__, "pandas": pd.__version__,
            "pymoo": pymoo.__version__}


def strain_definition(problem: PlacementProblem) -> str:
    """What the problem's strain metrics mean: method, wire, convention (for outputs)."""
    from sbopt.physics.span_model.strain import describe_method

    text = describe_method(problem.strain_method,
                           problem.strain_convention == "peak-to-peak")
    c = problem.span.conductor
    if c.has_outer_wire_data:
        text += (f"; d_a = {c.outer_wire_diameter_m * 1e3:.4g} mm, EI_min = "
                 f"{c.min_bending_stiffness_n_m2:.4g} N m^2")
    return text + "; damper-clamp strain: solid-beam fibre (D/2)|w''| of the span model"


def strain_uncertainty(problem: PlacementProblem) -> str:
    """What the slipped zone's length does to the problem's strain (outputs state it)."""
    from sbopt.physics.span_model.strain import (OUTER_WIRE_METHODS, SLIP_ZONE_NOTE,
                                                 canonical_method)

    if canonical_method(problem.strain_method) not in OUTER_WIRE_METHODS:
        return ""
    return SLIP_ZONE_NOTE


def excitation_definition(problem: PlacementProblem) -> str:
    """What drives the span, in words (for outputs): the force, or the EBM's inputs."""
    ex = problem.excitation
    if ex.kind == "point-force":
        where = ("mid-span" if ex.position_m is None else f"x = {ex.position_m:g} m")
        return f"point force {ex.amplitude_n:g} N (amplitude) at {where}"
    if ex.kind == "distributed":
        return ("uniform lift " + (f"{ex.amplitude_n_per_m:g} N/m" if ex.amplitude_n_per_m
                                   else f"0.5 rho v^2 D C_L, C_L = {ex.lift_coefficient:g}"))
    from sbopt.physics.wind.wind_power import curve, turbulence_reduction

    c = curve(ex.wind_power_curve)
    lo, hi = c.valid_range
    text = (f"energy balance method ({ex.coupling}): wind power curve {ex.wind_power_curve}, "
            f"valid for A/D {lo:g}-{hi:g} (zero-to-peak); self-damping {ex.damping.describe()}")
    if ex.turbulence_intensity is not None:
        text += (f"; turbulence {ex.turbulence_source or f'Iu = {ex.turbulence_intensity:.3g}'}"
                 f", reduction 1/sqrt(1 + (Iu/0.09)^2) = "
                 f"{float(turbulence_reduction(ex.turbulence_intensity)):.3f}")
    elif ex.wind_power_curve.startswith("cigre"):
        text += "; smooth flow (no turbulence reduction)"
    return text


def write_run(folder: RunFolder, pf: ProblemFile, result: OptimisationResult,
              front: pd.DataFrame, base: pd.DataFrame, started: float):
    """Write front, baselines, history (Parquet + CSV) and finally the manifest."""
    folder.write_table("front", front)
    folder.write_table("baselines", base)
    folder.write_table("history", pd.DataFrame(result.history))
    alternatives = alternatives_table(pf.problem, result)
    if not alternatives.empty:
        folder.write_table("alternatives", alternatives)
    folder.write_manifest({
        "sbopt_run": True, "kind": "optimise", "name": pf.problem.name,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "problem_file": pf.source, "problem_sha256": pf.digest,
        "inputs": inline_inputs(pf.raw, pf.base_dir, pf.source),
        "base_dir": str(pf.base_dir),
        "solver": vars(pf.solver) if hasattr(pf.solver, "__dict__") else str(pf.solver),
        "seed": result.seed, "algorithm": result.algorithm,
        "n_evaluations": result.n_evaluations, "solver_seconds": round(result.elapsed_s, 3),
        "wall_seconds": round(time.time() - started, 3), "versions": _versions(),
        "objectives": list(pf.problem.objectives),
        "constraints": {n: v for n, v in pf.problem.constraints},
        "assumptions": {"conductor_damping": pf.problem.excitation.damping.describe(),
                        "strain_method": pf.problem.strain_method,
                        "strain": strain_definition(pf.problem),
                        "supports": support_label(pf.problem.span),
                        "messenger_loss_factor": getattr(pf.problem.damper,
                                                         "messenger_loss_factor", None),
                        **_conditions(pf.problem)},
        "files": ["front.parquet", "front.csv", "baselines.parquet", "baselines.csv",
                  "history.parquet", "history.csv"] + (
            ["alternatives.parquet", "alternatives.csv"] if not alternatives.empty else [])})


def _years(value: float) -> str:
    """A fatigue life in words: years to 2-3 significant figures, or a lower bound."""
    if value is None:
        return "n/a"
    if value >= 1e4:
        return "over 10 000 years"
    if value >= 100:
        return f"{value:.0f} years"
    if value >= 1:
        return f"{value:.2g} years".replace("e+0", "e")
    return f"{value * 12:.2g} months" if value * 12 >= 1 else f"{value * 365.25:.2g} days"


def bare_verdict(pf: ProblemFile) -> dict | None:
    """The bare span's worst clamp strain (microstrain) and fatigue life (years), and whether
    it meets the strain limit (None: no limit), for an EBM problem; else None."""
    from sbopt.problems.verdict import bare_layouts, layout_verdict

    p = pf.problem
    v = layout_verdict(p, bare_layouts())
    if v is None:
        return None
    limit = dict(p.constraints).get("max_clamp_strain_microstrain")
    strain = v["max_clamp_strain_microstrain"][0]
    return {"max_clamp_strain_microstrain": strain,
            "fatigue_life_years": v["fatigue_life_years"][0],
            "meets_limit": None if limit is None else bool(strain <= limit)}


def recommendation_verdict(pf: ProblemFile, reco: dict, bare: dict | None,
                           cond: dict) -> dict | None:
    """The recommended layout's fatigue life, the bare span's strain and life, whether the
    energy balance and CIGRE TB 273 agree on the bare span, the self-damping over the dampers'
    power and the limit's source (EBM problems, :mod:`sbopt.problems.verdict`); None for a
    forced excitation."""
    from sbopt.problems.verdict import fatigue_statement, layout_verdict, limit_source

    p = pf.problem
    if bare is None:
        return None
    chosen = layout_verdict(p, layouts_from_items(p, [reco["design"]]))
    limit = dict(p.constraints).get("max_clamp_strain_microstrain")
    ebm_says = (None if bare["meets_limit"] is None else
                "needs dampers" if not bare["meets_limit"] else "undamped-safe")
    tb = cond["tb273_verdict"]
    return {"fatigue_life_years": chosen["fatigue_life_years"][0],
            "fatigue": fatigue_statement(p.fatigue or _default_fatigue(p.span.conductor),
                                         p.fatigue is not None),
            "governing_frequency_hz": chosen["governing_frequency_hz"][0],
            "self_damping_over_damper_power": chosen["self_damping_over_damper_power"][0],
            "bare_span": {**bare, "ebm_verdict": ebm_says,
                          "agrees_with_tb273": None if ebm_says is None else
                          ((ebm_says == "undamped-safe") == (tb == "undamped-safe"))},
            "limit_source": limit_source(limit, p.strain_convention, p.strain_method),
            "limit_source_short": limit_source(limit, p.strain_convention, p.strain_method,
                                               short=True)}


def _default_fatigue(conductor):
    from sbopt.problems.verdict import default_fatigue

    return default_fatigue(conductor)


def _shifted(items_layouts, index, distance):
    """Layouts (one row) with damper `index` (in the item's ascending-position order, ends
    x0 then xL) set to distance (m from its end)."""
    import dataclasses as _dc

    lay = items_layouts
    ka = lay.end_a_m.shape[1]
    a, b = lay.end_a_m.copy(), lay.end_b_m.copy()
    if index < ka:
        a[0, index] = distance
    else:
        b[0, index - ka] = distance
    return _dc.replace(lay, end_a_m=a, end_b_m=b)


def _stack(layouts):
    from sbopt.problems.placement import Layouts

    return Layouts(*(np.vstack([getattr(x, k) for x in layouts])
                     for k in ("end_a_m", "end_b_m", "flip_a", "flip_b")))


def _governing(problem: PlacementProblem) -> str:
    """The nominal metric a recommendation's margin is governed by: the first constrained
    metric (the strain limit where there is one), else the first objective."""
    names = [n for n, _ in problem.constraints]
    if "max_clamp_strain_microstrain" in names:
        return "max_clamp_strain_microstrain"
    name = names[0] if names else _nominal_objectives(problem)[0]
    return name[len("robust_"):] if name.startswith("robust_") else name


def plateau_rise(problem: PlacementProblem, items: list[dict], fraction: float) -> list[float]:
    """Per item: the largest relative rise of its governing value when one damper at a time
    moves by +-fraction of its distance (inside the design window): how narrow its plateau
    is (0: flat)."""
    from sbopt.problems.evaluate import evaluate_layouts

    lo, hi = problem.position_bounds_m()
    metric = _governing(problem)
    out = []
    for it in items:
        lay = layouts_from_items(problem, [it])
        dists = np.concatenate([lay.end_a_m[0], lay.end_b_m[0]])
        rows = [lay]
        for j, d in enumerate(dists):
            for sgn in (-1.0, 1.0):
                rows.append(_shifted(lay, j, float(np.clip(d * (1 + sgn * fraction), lo, hi))))
        if len(rows) == 1:
            out.append(0.0)
            continue
        v = evaluate_layouts(problem, _stack(rows), (metric,))[metric]
        out.append(float(max(0.0, v[1:].max() / v[0] - 1.0)) if v[0] > 0 else 0.0)
    return out


def plateau_scan(problem: PlacementProblem, item: dict, points: int = 25) -> dict | None:
    """The governing value against each damper's distance over the design window, the others
    held (for the report's plateau plot): ``{"metric", "dampers": [{"end", "distance_m",
    "recommended_m", "value"}]}``; None for a bare span."""
    from sbopt.problems.evaluate import evaluate_layouts

    lay = layouts_from_items(problem, [item])
    dists = np.concatenate([lay.end_a_m[0], lay.end_b_m[0]])
    if dists.size == 0:
        return None
    lo, hi = problem.position_bounds_m()
    metric = _governing(problem)
    grid = np.linspace(lo, hi, points)
    ka = lay.end_a_m.shape[1]
    out = []
    for j, d in enumerate(dists):
        v = evaluate_layouts(problem, _stack([_shifted(lay, j, float(x)) for x in grid]),
                             (metric,))[metric]
        out.append({"end": "x0" if j < ka else "xL", "distance_m": [round(float(x), 4)
                                                                     for x in grid],
                    "recommended_m": float(d), "value": [float(x) for x in v]})
    return {"metric": metric, "dampers": out}


def ebm_caution(flags: dict, curve_name: str) -> str:
    """What the EBM's range flags of a layout mean, in words ("" when none applies)."""
    out = ""
    n_lim = int(flags.get(CURVE_LIMIT, 0) or 0)
    if n_lim:
        out += (f" Caution: at {n_lim} frequencies of the band the wind still beat the losses "
                "at the end of its power curve's valid range, so the amplitudes and strains "
                "there are lower bounds (outside the curve's data).")
    n_low = int(flags.get(BELOW_DATA, 0) or 0)
    if n_low:
        out += (f" At {n_low} frequencies the largest loop lay below the {curve_name} curve's "
                "first data point (its first segment extended).")
    share = float(flags.get(CONSTANT_SHARE, 0.0) or 0.0)
    if share > 0.5:
        out += (f" The {curve_name} curve's constant term feeds {100 * share:.0f} % of the "
                "wind input where this layout is worst: the answer rests on the fit's "
                "zero-amplitude power, not on measured data.")
    return out


def _conditions(problem: PlacementProblem) -> dict:
    """Tension in N, % RTS and H/w, and the CIGRE TB 273 verdict of the problem's span."""
    from sbopt.physics.span_model.tension import span_conditions

    sp = problem.span
    return span_conditions(sp.conductor, sp.length_m, sp.tension_n, sp.terrain_category)


def summary(pf: ProblemFile, front: pd.DataFrame, base: pd.DataFrame,
            alternatives: pd.DataFrame | None = None, ends=("start", "end")) -> dict:
    """The --json object: the front (de-duplicated) and baselines with positions_m,
    orientations, objectives, constraint values; the recommendation; the definitions of the
    quantities (which strain, supports, amplitude, positions, tension, TB 273) and the span's
    conditions (tension and TB 273) on their own. ends: names of the span ends at x = 0 and
    x = L (tower ids) for the recommendation's words."""
    objs = list(pf.problem.objectives)

    def item(row):
        out = {"positions_m": list(row["positions_m"]),
                "distances_from_end_m": list(row["distances_from_end_m"]),
                "ends": list(row["ends"]),
                "orientations": list(row["orientations"]),
                "objectives": {k: float(row[k]) for k in objs},
                "constraint_values": {n: float(row[n]) for n, _ in pf.problem.constraints},
                "feasible": bool(row["feasible"])}
        if "fragile" in row:
            out["robust"] = {k: float(row[k]) for k in row.index
                             if k.startswith(("robust_", "spread_"))}
            out["fragile"] = bool(row["fragile"])
        flags = {f: (float(row[f]) if f == CONSTANT_SHARE else int(row[f])) for f in EBM_FLAGS
                 if f in row.index and row[f] == row[f]}
        if flags:
            out["flags"] = flags
        return out

    from sbopt.solvers.decision import dedupe, recommend

    items = dedupe([item(r) for _, r in front.iterrows()], pf.decision.tolerance_m)
    extra = [] if alternatives is None or alternatives.empty else [
        item(r) for _, r in alternatives.iterrows()]
    rules = {r["name"]: item(r) for _, r in base.iterrows()}
    cond = _conditions(pf.problem)
    bare = bare_verdict(pf)
    floor, why = 0, ""
    tb273 = (f"CIGRE TB 273 ({cond['tb273_verdict']}: H/w = "
             f"{cond['catenary_parameter_m']:.0f} m > the undamped limit "
             f"{cond['tb273_undamped_limit_h_over_w_m']:.0f} m of terrain category "
             f"{cond['tb273_terrain_category']})")
    if pf.decision.tb273 == "require" and cond["tb273_verdict"] != "undamped-safe":
        floor = 1
        why = tb273
        if bare is not None and bare["meets_limit"] is False:
            why = (f"the bare span's {bare['max_clamp_strain_microstrain']:.0f} microstrain "
                   f"exceeds the limit, and {tb273} agrees")
        elif bare is not None and bare["meets_limit"]:
            why += (f", although the energy balance puts the bare span at "
                    f"{bare['max_clamp_strain_microstrain']:.0f} microstrain, within the limit")
    plateau = pf.decision.plateau

    def rise(tied):
        return plateau_rise(pf.problem, tied, plateau)

    reco = recommend(items + extra, rules, objs, dict(pf.problem.constraints), pf.decision.rule,
                     pf.decision.tolerance_m, pf.decision.tie_margin, floor, why,
                     rise if plateau > 0 else None, ends)
    reco["reason"] += ebm_caution(reco["design"].get("flags") or {},
                                  pf.problem.excitation.wind_power_curve)
    if cond["tb273_verdict"] == "beyond the damped limit":
        reco["reason"] += (" The span is beyond TB 273's damped limit (H/w = "
                           f"{cond['tb273_damped_limit_h_over_w_m']:.0f} m): dampers alone are "
                           "not a proven protection there; lower the tension or have a "
                           "specific damping study made.")
    verdict = recommendation_verdict(pf, reco, bare, cond)
    if verdict is not None:
        reco["reason"] += (f" Fatigue life {_years(verdict['fatigue_life_years'])} (the bare "
                           f"span: {_years(bare['fatigue_life_years'])}).")
    return {"front": items,
            "baselines": rules,
            "recommendation": reco,
            "verdict": verdict,
            "plateau": plateau_scan(pf.problem, reco["design"]),
            "definitions": {"strain": strain_definition(pf.problem),
                            "strain_uncertainty": strain_uncertainty(pf.problem),
                            "supports": support_label(pf.problem.span),
                            "excitation": excitation_definition(pf.problem),
                            "amplitude": "antinode amplitude: max |w(x)| over the span, "
                                         "zero-to-peak, over D",
                            "positions": "clamp positions from x = 0 (m); distances from each "
                                         "clamp's own span end (m)",
                            **({"fatigue": verdict["fatigue"],
                                "limit": verdict["limit_source"]} if verdict else {}),
                            **cond},
            "conditions": cond}
