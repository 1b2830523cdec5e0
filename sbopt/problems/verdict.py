"""What a recommended layout is worth, beside its strain: its fatigue life, the bare span's
strain and life, the self-damping against the dampers' power, and where the limit comes from.

- **Fatigue life** (years): the CIGRE/EPRI safe border line of the conductor's layers on the
  Poffenberger-Swart outer-wire stress (EI_min, zero-to-peak) at every frequency of the band,
  Miner's rule over a year of Weibull wind (:mod:`sbopt.physics.wind.fatigue`), the EBM's amplitude
  held for ``time_fraction`` of the hours (the problem's ``[fatigue]`` table, else
  :data:`DEFAULT_FATIGUE`). With the default wind and the field self-damping the bare 400 m
  Drake span at TB 273's undamped limit (H/w = 1000 m) lasts about 170 years and at H/w =
  1200 m about 6: the life verdict and TB 273 agree.
- **The bare span**: the same metrics without dampers (what the dampers buy).
- **Power split**: at the layout's governing frequency (its largest clamp strain on the grid),
  the conductor's self-damping power over the span against all dampers' power: on a damped
  line span the dampers should dissipate a fair share, not a thousandth.
- **Limit source**: the limit's value and convention and what supports it.

The energy balance gives amplitudes in watts and metres; a forced response (a point force of
an assumed size) does not, so these are stated for EBM problems only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sbopt.problems.evaluate import evaluate_layouts
from sbopt.problems.fatigue_default import DEFAULT_FATIGUE, default_fatigue, layers_of
from sbopt.problems.placement import Fatigue, Layouts, PlacementProblem

__all__ = ["DEFAULT_FATIGUE", "FATIGUE_SOURCE", "fatigue_statement", "limit_source",
           "layout_verdict", "bare_layouts", "layers_of", "default_fatigue"]

FATIGUE_SOURCE = ("CIGRE/EPRI safe border line (EPRI Orange Book p. 3-30) on the "
                  "Poffenberger-Swart outer-wire stress (EI_min, zero-to-peak), Miner's rule")


def fatigue_statement(fatigue: Fatigue, given: bool) -> str:
    """The life's inputs in words."""
    src = "as given in [fatigue]" if given else (
        "sbopt's default: shape 2 = Rayleigh, as IEC 61400-1 takes the normal wind; scale "
        "4 m/s is an assumed light-wind site, give your site's")
    return (f"{FATIGUE_SOURCE}; {fatigue.layers} safe border line; Weibull wind k = "
            f"{fatigue.weibull_shape:g}, c = {fatigue.weibull_scale_m_s:g} m/s ({src}); the "
            f"EBM amplitude held for {100 * fatigue.time_fraction:g} % of the hours in the band")


def limit_source(limit: float | None, convention: str, method: str, short: bool = False) -> str:
    """Where a clamp-strain limit (microstrain in the problem's convention) comes from; short:
    a crew sheet's cell."""
    if limit is None:
        return "no strain limit given"
    zero_to_peak = limit if convention == "zero-to-peak" else 0.5 * limit
    outer = method in ("outer-wire", "poffenberger-swart", "fymax")
    if short:
        where = "outer wire" if outer else "not an outer-wire strain"
        if outer and abs(zero_to_peak - 150.0) < 1e-9:
            return (f"{limit:g} {convention}, {where}: the vendors' damping-study level "
                    "(IEC 61897 test level); safe border line 127 at 5e8 cycles")
        return f"{limit:g} {convention}, {where}, as given; safe border line 127 at 5e8 cycles"
    text = f"{limit:g} microstrain {convention} as given"
    if not outer:
        return text + " (not an outer-wire strain: limits refer to the outer wire)"
    if abs(zero_to_peak - 150.0) < 1e-9:
        text += ("; 150 zero-to-peak on the outer aluminium wire of multi-layer ACSR is the "
                 "level vendors' damping studies use and IEC 61897's efficacy test level (not "
                 "a life limit)")
    return text + ("; the CIGRE safe border line gives 127 zero-to-peak at 5e8 cycles "
                   "(263 N^-0.17 MPa, E = 69 GPa)")


def bare_layouts(size: int = 1) -> Layouts:
    """The bare span as a batch of one layout without dampers."""
    empty = np.zeros((size, 0))
    return Layouts(empty, empty, empty.astype(np.int64), empty.astype(np.int64))


def layout_verdict(problem: PlacementProblem, layouts: Layouts) -> dict | None:
    """For an EBM problem: per layout, ``fatigue_life_years``, ``max_clamp_strain_microstrain``
    and ``self_damping_over_damper_power`` (at the governing frequency; None without dampers),
    lists of length B; None for a forced excitation."""
    if problem.excitation.kind != "ebm" or not problem.span.conductor.has_outer_wire_data:
        return None
    from sbopt.problems.evaluator import band_spectra

    p = dataclasses.replace(problem, fatigue=problem.fatigue or default_fatigue(
        problem.span.conductor), uncertainty=None)
    metric = "max_clamp_strain_microstrain"
    m = evaluate_layouts(p, layouts, ("fatigue_life_years", metric))
    spec = band_spectra(p, layouts, wanted=("clamp_strain", "self_damping_power",
                                            "damper_power_total"))
    at = np.argmax(spec["clamp_strain"], axis=1)
    rows = np.arange(layouts.size)
    selfd = spec["self_damping_power"][rows, at]
    damper = spec["damper_power_total"][rows, at]
    ratio = [None if d <= 0 else float(s / d) for s, d in zip(selfd, damper)]
    return {"fatigue_life_years": [float(v) for v in m["fatigue_life_years"]],
            "max_clamp_strain_microstrain": [float(v) for v in m[metric]],
            "self_damping_over_damper_power": ratio,
            "governing_frequency_hz": [float(spec["frequency_hz"][i]) for i in at]}
