"""The one entry point for metrics of layouts: nominal (:mod:`sbopt.problems.evaluator`) or over
an uncertainty set (:mod:`sbopt.problems.robust`)."""

from __future__ import annotations

import numpy as np

from sbopt.problems.evaluator import evaluate_nominal, geometry_violation_m
from sbopt.problems.placement import Layouts, PlacementProblem
from sbopt.problems.robust import evaluate_robust

__all__ = ["evaluate_layouts", "ebm_input_band"]


def evaluate_layouts(problem: PlacementProblem, layouts: Layouts, metrics=None,
                     grid_hz=None, refine: bool = True) -> dict[str, np.ndarray]:
    """Band metrics ``(B,)`` of a batch of layouts, plus ``geometry_violation_m``.

    metrics: names to compute (default: objectives and constraints); ``robust_*`` and
    ``spread_*`` names need the problem's uncertainty set. grid_hz: frequency grid (default
    :meth:`PlacementProblem.frequency_grid_hz`). refine: refine resonance peaks.
    Raises NaNObjectiveError on a non-finite result.
    """
    if metrics is None:
        metrics = tuple(dict.fromkeys(problem.objectives + tuple(n for n, _ in
                                                                 problem.constraints)))
    if not any(m.startswith(("robust_", "spread_")) for m in metrics):
        return evaluate_nominal(problem, layouts, metrics, grid_hz, refine)
    if problem.uncertainty is None:
        raise ValueError("robust_/spread_ metrics need an [uncertainty] table")
    if grid_hz is not None or not refine:
        raise ValueError("robust metrics use each scenario's own refined grid")
    out = evaluate_robust(problem, layouts, problem.uncertainty, metrics)
    if "damper_count" in metrics:
        out["damper_count"] = np.full(layouts.size, float(
            layouts.end_a_m.shape[1] + layouts.end_b_m.shape[1]))
    out["geometry_violation_m"] = geometry_violation_m(problem, layouts)
    return out


def ebm_input_band(problem: PlacementProblem, layouts: Layouts, metric, curves=None,
                   laws=None):
    """The metric(s) of each layout under every wind power curve x self-damping law (EBM only).

    metric: a metric name or a tuple of them (``fatigue_life_years`` takes the problem's
    [fatigue] table, else :data:`sbopt.problems.verdict.DEFAULT_FATIGUE`). Returns a table
    (pandas DataFrame) with columns curve, law, layout (index) and the metrics: how far a
    result moves with the inputs the EBM depends on most. curves / laws: names (default:
    every shipped curve, and every named law with its field-calibrated k; the thesis's
    laboratory law too on a span no longer than
    :data:`sbopt.physics.wind.self_damping.LABORATORY_SPAN_M`).
    """
    import dataclasses
    import warnings

    import pandas as pd

    from sbopt.physics.wind.self_damping import (LABORATORY_SPAN_M, NAMED_LAWS, SelfDampingWarning,
                                                 self_damping_law)
    from sbopt.physics.wind.wind_power import CURVES

    if problem.excitation.kind != "ebm":
        raise ValueError("the input band applies to EBM problems (excitation.kind = \"ebm\")")
    metrics = (metric,) if isinstance(metric, str) else tuple(metric)
    if "fatigue_life_years" in metrics and problem.fatigue is None:
        from sbopt.problems.fatigue_default import default_fatigue

        problem = dataclasses.replace(problem, fatigue=default_fatigue(problem.span.conductor))
    curves = list(CURVES) if curves is None else list(curves)
    if laws is None:
        laws = [n for n in NAMED_LAWS if n != "thesis-eq-2.8"
                or problem.span.length_m <= LABORATORY_SPAN_M]
    rows = []
    with warnings.catch_warnings():  # the problem's own law has warned already
        warnings.simplefilter("ignore", SelfDampingWarning)
        law_objs = {n: self_damping_law(n, problem.span.conductor) for n in laws}
    for cname in curves:
        for lname, law in law_objs.items():
            ex = dataclasses.replace(problem.excitation, wind_power_curve=cname, damping=law,
                                     turbulence_intensity=problem.excitation.turbulence_intensity
                                     if cname.startswith("cigre") else None)
            value = evaluate_nominal(dataclasses.replace(problem, excitation=ex), layouts,
                                     metrics)
            for i in range(layouts.size):
                rows.append({"curve": cname, "law": lname, "layout": i,
                             **{m: float(value[m][i]) for m in metrics}})
    return pd.DataFrame(rows)
