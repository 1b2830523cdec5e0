"""Rule-of-thumb layouts engineers use today, evaluated with a problem's own metrics.

- EPRI: each damper at 70 % and at 80 % of the loop length at the highest design wind speed,
  symmetric (thesis Section 5.2, its reference [1]);
- the thesis's symmetric variants (Section 5.3.2): 90 % of the high-speed loop, 85 % of the
  medium-speed loop, 67 % of the low-speed loop;
- the thesis's recommended asymmetric pair (Section 5.3.4): one damper at 60 % of the low-speed
  loop (the middle of its 50-70 % range), the other at 90 % of the high-speed loop (85-95 %),
  with the heavy counterweight towards the span end and towards mid-span.

Every rule is built with both loop-length forms ("string", which the thesis's percentages refer
to, and "taut-beam"). With k dampers per end (the design's smallest count, at least one) the
j-th damper of a rule sits at j times the rule's distance (a spacing of one rule distance).
Orientation 0 is the damper as defined. When the design allows no damper (a count range from
0), the bare span is a baseline too ("bare-span"): does this span need a damper at all?
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.dampers import DoubleBeamDamper
from sbopt.problems.evaluate import evaluate_layouts
from sbopt.problems.placement import Layouts, PlacementProblem, loop_length_m

__all__ = ["Baseline", "baselines", "evaluate_baselines", "one_damper_sweep", "FORMS"]

FORMS = ("string", "taut-beam")


@dataclass(frozen=True)
class Baseline:
    """A named layout: distances from end A and end B (m) and their orientation flips."""

    name: str
    description: str
    end_a_m: tuple[float, ...]
    end_b_m: tuple[float, ...]
    flip_a: tuple[int, ...]
    flip_b: tuple[int, ...]

    def layouts(self) -> Layouts:
        return Layouts(np.array([self.end_a_m]), np.array([self.end_b_m]),
                       np.array([self.flip_a], dtype=np.int64),
                       np.array([self.flip_b], dtype=np.int64))


def _heavy_flip(problem: PlacementProblem, towards_end: bool) -> int:
    """Flip (0/1) that puts the heavier counterweight towards the span end or mid-span."""
    d = problem.damper
    if not isinstance(d, DoubleBeamDamper):
        return 0
    inboard_heavier = d.inboard.mass_kg >= d.outboard.mass_kg
    return int(inboard_heavier == towards_end)


def baselines(problem: PlacementProblem) -> list[Baseline]:
    n_min, n_max = problem.design.count_range
    k = max(1, n_min)
    speeds = dict(problem.wind.design_speeds_m_s)
    high = speeds.get("high", problem.wind.speed_max_m_s)
    medium = speeds.get("medium", 0.5 * (problem.wind.speed_min_m_s + high))
    low = speeds.get("low", problem.wind.speed_min_m_s)
    out = []
    for form in FORMS:
        loop = {v: loop_length_m(problem, v, form) for v in (low, medium, high)}

        def sym(name, frac, v, text):
            pos = tuple(j * frac * loop[v] for j in range(1, k + 1))
            out.append(Baseline(f"{name}-{form}", f"{text} ({form} loop {loop[v]:.3f} m)",
                                pos, pos, (0,) * k, (0,) * k))

        sym("epri-70pct", 0.70, high, f"EPRI: 70 % of the {high:g} m/s loop, symmetric")
        sym("epri-80pct", 0.80, high, f"EPRI: 80 % of the {high:g} m/s loop, symmetric")
        sym("thesis-90pct-high", 0.90, high, f"thesis: 90 % of the {high:g} m/s loop")
        sym("thesis-85pct-medium", 0.85, medium, f"thesis: 85 % of the {medium:g} m/s loop")
        sym("thesis-67pct-low", 0.67, low, f"thesis: 67 % of the {low:g} m/s loop")
        if k == 1:
            a, b = 0.60 * loop[low], 0.90 * loop[high]
            for towards_end, tag in ((True, "heavy-to-end"), (False, "heavy-to-mid")):
                f = _heavy_flip(problem, towards_end)
                out.append(Baseline(
                    f"thesis-asymmetric-{tag}-{form}",
                    f"thesis: 60 % of the {low:g} m/s loop at x = 0, 90 % of the {high:g} m/s "
                    f"loop at x = L, heavy counterweight {tag[6:]} ({form} loops)",
                    (a,), (b,), (f,), (f,)))
    if n_min == 0:
        out.append(Baseline("bare-span", "no damper at all", (), (), (), ()))
    return out


def evaluate_baselines(problem: PlacementProblem, metrics=None) -> list[tuple[Baseline, dict]]:
    """Each baseline with its metrics (floats), including geometry_violation_m."""
    if metrics is None:
        metrics = tuple(dict.fromkeys(problem.objectives + tuple(n for n, _ in problem.constraints)
                                      + ("max_clamp_strain_microstrain",
                                         "max_amplitude_over_diameter")))
    out = []
    for base in baselines(problem):
        res = evaluate_layouts(problem, base.layouts(), metrics)
        out.append((base, {k: float(v[0]) for k, v in res.items()}))
    return out


def one_damper_sweep(problem: PlacementProblem, wind_speed_m_s: float, fractions,
                     form: str = "string", metrics=None) -> dict[str, np.ndarray]:
    """One damper at end A moved through a loop length (thesis Figs 5.1-5.3).

    fractions: positions as fractions of the loop at wind_speed_m_s. Returns arrays per metric
    and "position_m", "fraction".
    """
    fr = np.asarray(fractions, dtype=float)
    loop = loop_length_m(problem, wind_speed_m_s, form)
    pos = fr * loop
    lay = Layouts(pos[:, None], np.zeros((fr.size, 0)), np.zeros((fr.size, 1), np.int64),
                  np.zeros((fr.size, 0), np.int64))
    metrics = metrics or ("max_clamp_strain_microstrain", "max_amplitude_over_diameter")
    res = evaluate_layouts(problem, lay, metrics)
    res["position_m"], res["fraction"] = pos, fr
    return res
