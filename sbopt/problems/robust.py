"""Robust placement: metrics over an uncertainty set of scenarios around the nominal problem.

An :class:`Uncertainty` names the values each uncertain input may take (tension or % RTS,
Strouhal number, wind band edges, conductor EI, conductor damping ratio or law, messenger loss
factor, support fixity: pinned, a suspension clamp whose strands slip, a full-stick clamp or a
rotational stiffness) and a position tolerance (installation, +-m). Its scenarios are the nominal
problem with one input changed at a time ("one-at-a-time", the default) or every combination
("joint"); each scenario is evaluated at the layout positions shifted by the tolerance (both dampers
of an end together, and the ends in all sign combinations). The robust value of a metric is its
worst case over all of them, or a high percentile.

Metric names: ``robust_<metric>`` (the worst case or percentile) and ``spread_<metric>``
(robust / nominal - 1). A set with only the nominal scenario and no tolerance gives exactly
the nominal metrics.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.damping import ConstantDamping
from sbopt.physics.span_model.dampers import DoubleBeamDamper
from sbopt.physics.span_model.span import support_label, with_supports
from sbopt.problems.evaluator import evaluate_nominal
from sbopt.problems.placement import Layouts, PlacementProblem

__all__ = ["Uncertainty", "scenarios", "scenario_problem", "evaluate_robust",
           "split_robust_metrics", "sensitivity"]

PARAMETERS = ("tension_percent_rts", "tension", "strouhal_number", "speed_min", "speed_max",
              "bending_stiffness", "damping_ratio", "damping_law", "messenger_loss_factor",
              "supports")
UNITS = {"tension_percent_rts": "% RTS", "tension": "N", "strouhal_number": "", "speed_min":
         "m/s", "speed_max": "m/s", "bending_stiffness": "N m^2", "damping_ratio": "", "damping_law": "(law name)",
         "messenger_loss_factor": "",
         "supports": "pinned | suspension-clamp | clamped | N m/rad"}


@dataclass(frozen=True)
class Uncertainty:
    """values: ``((parameter, (v1, v2, ...)), ...)`` with parameters from PARAMETERS.
    position_tolerance_m: installation tolerance, m. combination: "one-at-a-time", "joint"
    (every combination, nominal values included) or "corners" (each input at an extreme).
    percentile: None for the worst case, else e.g. 90. fragility_threshold: a layout whose
    robust value exceeds its nominal one by more than this fraction is flagged fragile."""

    values: tuple[tuple[str, tuple[float, ...]], ...] = ()
    position_tolerance_m: float = 0.0
    combination: str = "one-at-a-time"
    percentile: float | None = None
    fragility_threshold: float = 0.1


def scenario_problem(problem: PlacementProblem, changes: dict) -> PlacementProblem:
    """The nominal problem with some uncertain inputs changed."""
    span, wind, ex, damper = problem.span, problem.wind, problem.excitation, problem.damper
    c = span.conductor
    for key, v in changes.items():
        if key == "tension_percent_rts":
            span = dataclasses.replace(span, tension_n=v / 100.0 * c.rated_tensile_strength_n)
        elif key == "tension":
            span = dataclasses.replace(span, tension_n=v)
        elif key == "strouhal_number":
            wind = dataclasses.replace(wind, strouhal_number=v)
        elif key == "speed_min":
            wind = dataclasses.replace(wind, speed_min_m_s=v, sub_bands=tuple(
                (n, v if a == problem.wind.speed_min_m_s else a, b)
                for n, a, b in wind.sub_bands))
        elif key == "speed_max":
            wind = dataclasses.replace(wind, speed_max_m_s=v, sub_bands=tuple(
                (n, a, v if b == problem.wind.speed_max_m_s else b)
                for n, a, b in wind.sub_bands))
        elif key == "bending_stiffness":
            span = dataclasses.replace(span, conductor=dataclasses.replace(
                span.conductor, bending_stiffness_n_m2=v))
        elif key == "damping_ratio":
            ex = dataclasses.replace(ex, damping=ConstantDamping(v))
        elif key == "damping_law":  # a named law: thesis-eq-2.8 or a self-damping power law
            from sbopt.physics.span_model.damping import ThesisSelfDamping
            from sbopt.physics.wind.self_damping import self_damping_law

            law = ThesisSelfDamping() if v == "thesis-eq-2.8" else self_damping_law(v, c)
            ex = dataclasses.replace(ex, damping=law)
        elif key == "supports":  # "pinned", "suspension-clamp", "clamped" or N m/rad
            span = with_supports(span, v)
        elif key == "messenger_loss_factor":
            if isinstance(damper, DoubleBeamDamper):
                damper = dataclasses.replace(damper, messenger_loss_factor=v)
        else:
            raise ValueError(f"unknown uncertain input {key!r}; known: {', '.join(PARAMETERS)}")
    return dataclasses.replace(problem, span=span, wind=wind, excitation=ex, damper=damper)


def scenarios(unc: Uncertainty) -> list[dict]:
    """The scenarios of an uncertainty set, the nominal ({}) first."""
    out = [{}]
    if unc.combination == "corners":  # the corners of the box: each input at an extreme
        keys = [k for k, _ in unc.values]
        ends = [(None,) + tuple(v) if k in ("supports", "damping_law") else
                ((min(v), max(v)) if len(v) > 1 else (None, v[0])) for k, v in unc.values]
        for combo in itertools.product(*ends):
            change = {k: v for k, v in zip(keys, combo) if v is not None}
            if change:
                out.append(change)
    elif unc.combination == "joint":  # every combination, each input also at its nominal value
        keys = [k for k, _ in unc.values]
        for combo in itertools.product(*((None,) + tuple(vals) for _, vals in unc.values)):
            change = {k: v for k, v in zip(keys, combo) if v is not None}
            if change:
                out.append(change)
    else:
        for key, vals in unc.values:
            out.extend({key: v} for v in vals)
    return out


def _shifts(layouts: Layouts, tol: float):
    if tol <= 0:
        return [layouts]
    out = [layouts]
    for sa, sb in itertools.product((-1, 1), repeat=2):
        out.append(Layouts(layouts.end_a_m + sa * tol, layouts.end_b_m + sb * tol,
                           layouts.flip_a, layouts.flip_b))
    return out


def split_robust_metrics(names):
    """(nominal metric names needed, robust ones asked) from a list of names."""
    robust = [n for n in names if n.startswith(("robust_", "spread_"))]
    base = [n.split("_", 1)[1] for n in robust]
    nominal = [n for n in names if n not in robust]
    return tuple(dict.fromkeys(nominal + base)), robust


def evaluate_robust(problem: PlacementProblem, layouts: Layouts, unc: Uncertainty, metrics):
    """Nominal metrics plus ``robust_*`` and ``spread_*`` ones, arrays ``(B,)``.

    Also ``fragile`` (1.0 where any spread exceeds the fragility threshold) and
    ``worst_scenario_<metric>`` (index into :func:`scenarios`).
    """
    base_names, _ = split_robust_metrics(metrics)
    base_names = tuple(n for n in base_names if n != "damper_count")
    nominal = evaluate_nominal(problem, layouts, base_names)
    shifts = _shifts(layouts, unc.position_tolerance_m)
    b = layouts.size
    stacked = Layouts(*(np.concatenate([getattr(x, k) for x in shifts])
                        for k in ("end_a_m", "end_b_m", "flip_a", "flip_b")))
    stacks = {n: [] for n in base_names}
    which = []
    for i, change in enumerate(scenarios(unc)):
        if change:  # every shift of every layout in one batched solve
            res = evaluate_nominal(scenario_problem(problem, change), stacked, base_names)
        elif len(shifts) > 1:
            tail = Layouts(*(getattr(stacked, k)[b:] for k in ("end_a_m", "end_b_m", "flip_a",
                                                                "flip_b")))
            rest = evaluate_nominal(problem, tail, base_names)
            res = {n: np.concatenate([nominal[n], rest[n]]) for n in base_names}
        else:
            res = nominal
        for n in base_names:
            stacks[n].extend(res[n].reshape(len(shifts), b))
        which.extend([i] * len(shifts))
    out = dict(nominal)
    which = np.asarray(which)
    fragile = np.zeros(layouts.size, dtype=bool)
    for n in base_names:
        v = np.stack(stacks[n])  # (S, B)
        if unc.percentile is None:
            robust = v.max(axis=0)
        else:
            robust = np.percentile(v, unc.percentile, axis=0)
        out[f"robust_{n}"] = robust
        spread = robust / np.maximum(nominal[n], 1e-300) - 1.0
        out[f"spread_{n}"] = spread
        out[f"worst_scenario_{n}"] = which[np.argmax(v, axis=0)].astype(float)
        fragile |= spread > unc.fragility_threshold
    out["fragile"] = fragile.astype(float)
    return out


def sensitivity(problem: PlacementProblem, layouts: Layouts, unc: Uncertainty, metrics):
    """One-at-a-time and joint sensitivity of metrics for the given layouts.

    Returns rows: dicts with "input", "value", "layout" (index) and each metric, first the
    nominal, then each input value alone, the position tolerance alone, and finally the joint
    worst case ("joint worst") over the corners of the set (every input at an extreme of its
    values; a single value against the nominal) with the tolerance.
    """
    names = tuple(n for n in metrics)
    rows = []
    nominal = evaluate_nominal(problem, layouts, names)
    for b in range(layouts.size):
        rows.append({"input": "nominal", "value": "", "layout": b,
                     **{n: float(nominal[n][b]) for n in names}})
    for key, vals in unc.values:
        for v in vals:
            res = evaluate_nominal(scenario_problem(problem, {key: v}), layouts, names)
            shown = (v if isinstance(v, str) else support_label(v)) if key == "supports" else v
            for b in range(layouts.size):
                rows.append({"input": key, "value": shown, "layout": b,
                             **{n: float(res[n][b]) for n in names}})
    if unc.position_tolerance_m > 0:
        shifted = _shifts(layouts, unc.position_tolerance_m)[1:]
        worst = {n: np.max([evaluate_nominal(problem, s, names)[n] for s in shifted], axis=0)
                 for n in names}
        for b in range(layouts.size):
            rows.append({"input": "position_tolerance", "value": unc.position_tolerance_m,
                         "layout": b, **{n: float(worst[n][b]) for n in names}})
    joint = dataclasses.replace(unc, combination="corners", percentile=None)
    rob = evaluate_robust(problem, layouts, joint, tuple(f"robust_{n}" for n in names))
    for b in range(layouts.size):
        rows.append({"input": "joint worst", "value": "all", "layout": b,
                     **{n: float(rob[f"robust_{n}"][b]) for n in names}})
    return rows
