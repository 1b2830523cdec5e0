"""Damper placement problems: a span, a damper type, wind scenarios, objectives, constraints.

A :class:`PlacementProblem` is pure data (frozen, picklable, no runner inside). Its layouts are
evaluated by :mod:`sbopt.problems.evaluator` (nominal) and :mod:`sbopt.problems.robust`
(uncertainty sets), both behind :func:`sbopt.problems.evaluate.evaluate_layouts`.

Layout convention: damper positions are distances (m) from the span end they belong to
(end "A" at x = 0, end "B" at x = L); orientation ``flip = 0`` keeps the damper's arms as
defined (inboard arm towards mid-span), ``flip = 1`` swaps them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sbopt.physics.wind.aeolian import (loop_length_string_m, loop_length_taut_beam_m,
                                        strouhal_frequency_hz)
from sbopt.physics.wind import resonance
from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.damping import ConstantDamping, DampingLaw
from sbopt.physics.span_model.span import Span

__all__ = ["WindBand", "Excitation", "Design", "Fatigue", "PlacementProblem", "Layouts", "METRICS",
           "MIN_CLAMP_DISTANCE_M",
           "loop_length_m", "flipped", "split_metric", "NaNObjectiveError"]

TWO_PI = 2.0 * np.pi


class NaNObjectiveError(FloatingPointError):
    """An objective or constraint evaluated to NaN or infinity."""


@dataclass(frozen=True)
class WindBand:
    """Wind scenarios. Speeds in m/s; sub_bands: ``((name, v_min, v_max), ...)``."""

    speed_min_m_s: float = 1.0
    speed_max_m_s: float = 7.0
    strouhal_number: float = 0.2
    design_speeds_m_s: tuple[tuple[str, float], ...] = (("low", 2.0), ("medium", 4.0),
                                                        ("high", 7.0))
    sub_bands: tuple[tuple[str, float, float], ...] = (("low", 1.0, 3.0), ("medium", 3.0, 5.0),
                                                      ("high", 5.0, 7.0))

    def design_speed(self, name: str) -> float:
        return dict(self.design_speeds_m_s)[name]


@dataclass(frozen=True)
class Excitation:
    """How the conductor is driven at the Strouhal frequency of each wind speed.

    kind: "point-force" (amplitude_n N at position_m, default mid-span: the thesis's F0),
    "distributed" (uniform lift, amplitude_n_per_m N/m, or if None the wind lift
    ``0.5 rho v^2 D C_L`` with v the Strouhal wind speed of each frequency), or "ebm" (the
    energy balance method: wind_power_curve against the self-damping of `damping` and the
    dampers' dissipation; turbulence_intensity for the CIGRE curve). coupling (ebm only):
    "coupled" (default: the exact damped resonant shape of the span with its dampers,
    :mod:`sbopt.physics.wind.ebm_coupled`) or "one-way" (the classical form: the bare standing wave
    drives the dampers). damping: the conductor's damping law. turbulence_source: where
    turbulence_intensity came from, in words (for outputs).
    """

    kind: str = "point-force"
    amplitude_n: float = 20.0
    position_m: float | None = None
    amplitude_n_per_m: float | None = None
    lift_coefficient: float = 1.2
    air_density_kg_m3: float = 1.225
    damping: DampingLaw = field(default_factory=ConstantDamping)
    wind_power_curve: str = "cigre"
    turbulence_intensity: float | None = None
    coupling: str = "coupled"
    turbulence_source: str = ""


MIN_CLAMP_DISTANCE_M = 0.2
"""Closest a damper clamp may sit to a suspension clamp, m: about one bending boundary layer
``sqrt(EI/T)`` of common conductors (0.2-0.35 m), inside which the free loop whose slope the
clamp strain uses is not established. Placement refuses a window that starts closer, and a
rule of thumb or layout that puts a clamp closer is infeasible (a geometric violation)."""


@dataclass(frozen=True)
class Design:
    """Design variables.

    dampers_per_end: fixed count per span end, or ``(min, max)`` for an integer variable.
    position_min_m / position_max_m: installation window from each span end, m (max None: the
    loop length at the lowest design wind speed, loop_length_form). orientation_variable: the
    counterweight orientation of each damper is a binary variable. arrangement: "symmetric"
    (both ends mirror each other) or "free". min_spacing_m: clear gap between dampers at one end.
    """

    dampers_per_end: int | tuple[int, int] = 1
    position_min_m: float = 0.3
    position_max_m: float | None = None
    orientation_variable: bool = True
    arrangement: str = "free"
    min_spacing_m: float = 0.0
    loop_length_form: str = "taut-beam"

    @property
    def count_range(self) -> tuple[int, int]:
        d = self.dampers_per_end
        return (d, d) if isinstance(d, int) else (int(d[0]), int(d[1]))


@dataclass(frozen=True)
class Fatigue:
    """Wind statistics for the fatigue metrics: Weibull shape k and scale c (m/s), conductor
    layers ("multi-layer" or "single-layer" ACSR safe border line), time_fraction of the year
    with aeolian vibration."""

    weibull_shape: float = 2.0
    weibull_scale_m_s: float = 4.0
    layers: str = "multi-layer"
    time_fraction: float = 1.0


METRICS = ("max_clamp_strain_microstrain", "max_damper_clamp_strain_microstrain",
           "max_amplitude_over_diameter", "max_damper_clamp_displacement_mm",
           "max_damper_power_w", "damper_count")
"""Band metrics; ``max_clamp_strain_<sub-band>_microstrain`` etc. exist for each sub-band.
``max_damper_power_w``: the largest power any one damper dissipates in the band, W."""


@dataclass(frozen=True)
class PlacementProblem:
    """A placement problem: everything needed to evaluate a layout, and nothing that runs it.

    span: conductor, length and tension (its own dampers are ignored). damper: the damper type
    placed (its position is ignored). objectives: metric names to minimise. constraints:
    ``((metric, upper limit), ...)``. strain_method: suspension-clamp strain relation, one of
    :data:`sbopt.physics.span_model.strain.STRAIN_METHODS` (default "outer-wire").
    strain_convention: "zero-to-peak" (default) or "peak-to-peak": the convention of every strain
    metric and so of the limits given for them.
    grid_factor: log-grid spacing as a fraction of the damping bandwidth (zeta f).
    grid_amplitude: for an amplitude-dependent damping law, the amplitude whose bandwidth the
    grid follows: "resonance" (default: the amplitude a mode of the bare span reaches at
    resonance under the problem's force, :mod:`sbopt.physics.wind.resonance`, whose bandwidth no
    layout's peak of that mode undercuts) or a number, the peak-to-peak amplitude over D at
    every frequency (0.01: the small-amplitude grid of earlier releases).
    """

    span: Span
    damper: DoubleBeamDamper | LumpedDamper
    wind: WindBand = field(default_factory=WindBand)
    excitation: Excitation = field(default_factory=Excitation)
    design: Design = field(default_factory=Design)
    objectives: tuple[str, ...] = ("max_clamp_strain_microstrain",)
    constraints: tuple[tuple[str, float], ...] = ()
    strain_method: str = "outer-wire"
    strain_convention: str = "zero-to-peak"
    grid_factor: float = 0.5
    grid_amplitude: float | str = "resonance"
    peaks_refined: int = 3
    name: str = "problem"
    fatigue: Fatigue | None = None
    damper_rated_power_w: float | None = None  # with the safety factor: a max_damper_power_w limit
    damper_power_safety_factor: float = 1.5
    uncertainty: object | None = None  # sbopt.problems.robust.Uncertainty

    # ---- frequency bands ------------------------------------------------------------------
    def band_hz(self, v_min=None, v_max=None) -> tuple[float, float]:
        w = self.wind
        f = strouhal_frequency_hz([w.speed_min_m_s if v_min is None else v_min,
                                   w.speed_max_m_s if v_max is None else v_max],
                                  self.span.conductor.diameter_m, w.strouhal_number)
        return float(f[0]), float(f[1])

    def bands(self) -> dict[str, tuple[float, float]]:
        out = {"": self.band_hz()}
        for name, lo, hi in self.wind.sub_bands:
            out[name] = self.band_hz(lo, hi)
        return out

    def frequency_grid_hz(self, factor: float | None = None) -> np.ndarray:
        """Frequency grid over the band, Hz.

        Forced excitations: a log grid with ratio ``1 + factor * zeta`` (the damping
        bandwidth: resonance peaks are that narrow), zeta the conductor's damping ratio at
        each frequency (for amplitude-dependent laws at :meth:`grid_amplitude_pp_over_d`). The
        EBM: a linear grid with spacing
        ``factor`` times the span's mode spacing ``sqrt(T/m) / (2 L)`` (its results follow the
        span's resonances, not a damping bandwidth).
        """
        lo, hi = self.band_hz()
        factor = self.grid_factor if factor is None else factor
        if self.excitation.kind == "ebm":
            c = self.span.conductor
            spacing = np.sqrt(self.span.tension_n / c.mass_per_length_kg_m) / (
                2.0 * self.span.length_m)
            n = max(16, int(np.ceil((hi - lo) / (factor * spacing))) + 1)
            return np.linspace(lo, hi, n)
        law = self.excitation.damping
        probe = np.geomspace(lo, hi, 512)
        y = (self.grid_amplitude_pp_over_d(probe) if law.amplitude_dependent
             else np.full(probe.shape, 0.01))
        zeta = np.maximum(law.damping_ratio(probe, y, self.span.tension_n), 1e-4)
        zeta = np.broadcast_to(zeta, probe.shape)
        if np.ptp(zeta) <= 1e-12 * zeta.max():  # a constant ratio: the uniform log grid
            step = np.log1p(factor * float(zeta.min()))
            n = max(16, int(np.ceil(np.log(hi / lo) / step)) + 1)
            return np.geomspace(lo, hi, n)
        # a ratio that varies over the band (amplitude- and frequency-dependent laws, at the
        # grid amplitude): the local step is factor times the local bandwidth zeta(f), so
        # every peak is resolved as finely as on the uniform grid of the smallest ratio, with
        # far fewer points where the ratio is larger
        steps = np.log1p(factor * zeta)
        x = np.log(probe)
        count = np.concatenate([[0.0], np.cumsum(np.diff(x) * 0.5 * (1 / steps[1:]
                                                                     + 1 / steps[:-1]))])
        n = max(16, int(np.ceil(count[-1])) + 1)
        grid = np.exp(np.interp(np.linspace(0.0, count[-1], n), count, x))
        grid[0], grid[-1] = lo, hi
        return grid

    def grid_amplitude_pp_over_d(self, frequency_hz) -> np.ndarray:
        """The amplitude (peak-to-peak over D) whose damping bandwidth the forced grid
        follows at frequency_hz (Hz): ``grid_amplitude``, or with "resonance" twice the
        resonant antinode amplitude of :func:`sbopt.physics.wind.resonance.resonant_amplitude_m`
        for the modes the force drives hardest (a point force at their antinodes; a uniform
        load on the odd modes)."""
        f = np.asarray(frequency_hz, dtype=float)
        if self.grid_amplitude != "resonance":
            return np.full(f.shape, float(self.grid_amplitude))
        span, ex = self.span, self.excitation
        c = span.conductor
        if ex.kind == "point-force":
            force = resonance.point_force_modal_force_n(ex.amplitude_n, f)
        elif ex.kind == "distributed":
            force = resonance.uniform_load_modal_force_n(self.distributed_load_n_per_m(f), f,
                                                         span.tension_n, c, span.length_m)
        else:
            raise ValueError("the EBM's grid follows the span's mode spacing, not an amplitude")
        a = resonance.resonant_amplitude_m(ex.damping, f, force, c, span.tension_n,
                                           span.length_m)
        return 2.0 * a / c.diameter_m

    def distributed_load_n_per_m(self, frequency_hz) -> np.ndarray:
        """A distributed excitation's uniform load (N/m) at frequency_hz (Hz): amplitude_n_per_m,
        or the wind lift ``0.5 rho v^2 D C_L`` at the Strouhal speed v of each frequency."""
        f = np.asarray(frequency_hz, dtype=float)
        ex, c = self.excitation, self.span.conductor
        if ex.amplitude_n_per_m is not None:
            return np.broadcast_to(ex.amplitude_n_per_m, f.shape)
        v = f * c.diameter_m / self.wind.strouhal_number
        return 0.5 * ex.air_density_kg_m3 * v**2 * c.diameter_m * ex.lift_coefficient

    @property
    def force_position_m(self) -> float:
        p = self.excitation.position_m
        return 0.5 * self.span.length_m if p is None else float(p)

    def position_bounds_m(self) -> tuple[float, float]:
        d = self.design
        hi = d.position_max_m
        if hi is None:
            low = min(v for _, v in self.wind.design_speeds_m_s)
            hi = loop_length_m(self, low, d.loop_length_form)
        return float(d.position_min_m), float(hi)

    def metric_names(self) -> tuple[str, ...]:
        names = list(METRICS)
        for sub, _, _ in self.wind.sub_bands:
            names += [f"max_clamp_strain_{sub}_microstrain",
                      f"max_damper_clamp_strain_{sub}_microstrain",
                      f"max_amplitude_over_diameter_{sub}",
                      f"max_damper_clamp_displacement_{sub}_mm",
                      f"max_damper_power_{sub}_w"]
        if self.uncertainty is not None:
            base = [n for n in names if n != "damper_count"]
            names += [f"robust_{n}" for n in base] + [f"spread_{n}" for n in base]
        return tuple(names)


def loop_length_m(problem: PlacementProblem, wind_speed_m_s: float, form: str) -> float:
    """Loop length (m) at a wind speed, "string" or "taut-beam" form."""
    span, c = problem.span, problem.span.conductor
    f = strouhal_frequency_hz(wind_speed_m_s, c.diameter_m, problem.wind.strouhal_number)
    if form == "string":
        return float(loop_length_string_m(f, span.tension_n, c.mass_per_length_kg_m))
    if form == "taut-beam":
        return float(loop_length_taut_beam_m(f, span.tension_n, c.mass_per_length_kg_m,
                                             c.bending_stiffness_n_m2))
    raise ValueError(f"unknown loop length form {form!r}; use string or taut-beam")


def flipped(damper):
    """The damper turned round: arms swapped (no-op for a lumped damper)."""
    if isinstance(damper, DoubleBeamDamper):
        return dataclasses.replace(damper, inboard=damper.outboard, outboard=damper.inboard)
    return damper


@dataclass(frozen=True)
class Layouts:
    """A batch of B layouts with the same number of dampers per end.

    end_a_m / end_b_m: ``(B, ka)`` / ``(B, kb)`` distances from x = 0 / from x = L, m.
    flip_a / flip_b: same shapes, 0 or 1.
    """

    end_a_m: np.ndarray
    end_b_m: np.ndarray
    flip_a: np.ndarray
    flip_b: np.ndarray

    @property
    def size(self) -> int:
        return int(self.end_a_m.shape[0])


_PER_FREQUENCY = {"max_clamp_strain_microstrain": "clamp_strain",
                  "max_damper_clamp_strain_microstrain": "damper_clamp_strain",
                  "max_amplitude_over_diameter": "amplitude_over_diameter",
                  "max_damper_clamp_displacement_mm": "damper_clamp_displacement",
                  "max_damper_power_w": "damper_power"}


def split_metric(problem, name):
    """(per-frequency quantity, band name) of a band metric, or raise with the known names."""
    if name in _PER_FREQUENCY:
        return _PER_FREQUENCY[name], ""
    for sub, _, _ in problem.wind.sub_bands:
        for base, qty in _PER_FREQUENCY.items():
            stem = base.replace("_microstrain", "").replace("_mm", "").replace("_power_w",
                                                                                "_power")
            unit = base[len(stem):]
            if name == f"{stem}_{sub}{unit}":
                return qty, sub
    raise ValueError(f"unknown metric {name!r}; known: {', '.join(problem.metric_names())}")


