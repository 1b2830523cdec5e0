"""Damper placement problems: a span, a damper type, wind scenarios, objectives, constraints.

A :class:`PlacementProblem` is pure data (frozen, picklable, no runner inside). It evaluates the
metrics of many layouts at once (:func:`evaluate_layouts`): every candidate's span is solved
exactly at every frequency of the wind band in one batched call, and the worst case over a band
is taken on a log grid refined to the damping bandwidth, with each resonance peak refined by a
parabola through ``1/metric^2`` (exact for a single Lorentzian peak) and re-evaluated, so the
result does not depend on the luck of a grid.

Layout convention: damper positions are distances (m) from the span end they belong to
(end "A" at x = 0, end "B" at x = L); orientation ``flip = 0`` keeps the damper's arms as
defined (inboard arm towards mid-span), ``flip = 1`` swaps them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sbopt.physics import batch as _batch
from sbopt.physics import strain as _strain
from sbopt.physics.aeolian import (loop_length_string_m, loop_length_taut_beam_m,
                                   strouhal_frequency_hz)
from sbopt.physics.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.damping import ConstantDamping, DampingLaw
from sbopt.physics.span import Span

__all__ = ["WindBand", "Excitation", "Design", "Fatigue", "PlacementProblem", "Layouts", "METRICS",
           "evaluate_layouts", "loop_length_m", "flipped", "NaNObjectiveError"]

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
    energy balance method, one-way: wind_power_curve against the self-damping of `damping`
    and the dampers' dissipation; turbulence_intensity for the CIGRE curve).
    damping: the conductor's damping law.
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
           "max_amplitude_over_diameter", "max_damper_clamp_displacement_mm", "damper_count")
"""Band metrics; ``max_clamp_strain_<sub-band>_microstrain`` etc. exist for each sub-band."""


@dataclass(frozen=True)
class PlacementProblem:
    """A placement problem: everything needed to evaluate a layout, and nothing that runs it.

    span: conductor, length and tension (its own dampers are ignored). damper: the damper type
    placed (its position is ignored). objectives: metric names to minimise. constraints:
    ``((metric, upper limit), ...)``. strain_method: suspension-clamp strain relation.
    grid_factor: log-grid spacing as a fraction of the damping bandwidth (zeta f).
    """

    span: Span
    damper: DoubleBeamDamper | LumpedDamper
    wind: WindBand = field(default_factory=WindBand)
    excitation: Excitation = field(default_factory=Excitation)
    design: Design = field(default_factory=Design)
    objectives: tuple[str, ...] = ("max_clamp_strain_microstrain",)
    constraints: tuple[tuple[str, float], ...] = ()
    strain_method: str = "boundary-layer"
    grid_factor: float = 0.5
    peaks_refined: int = 3
    name: str = "problem"
    fatigue: Fatigue | None = None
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
        """Log grid over the band with ratio ``1 + factor * zeta_min``."""
        lo, hi = self.band_hz()
        factor = self.grid_factor if factor is None else factor
        law = self.excitation.damping
        probe = np.geomspace(lo, hi, 64)
        zeta = law.damping_ratio(probe, np.full(probe.shape, 0.01), self.span.tension_n)
        zeta_min = max(float(np.min(zeta)), 1e-4)
        step = np.log1p(factor * zeta_min)
        n = max(16, int(np.ceil(np.log(hi / lo) / step)) + 1)
        return np.geomspace(lo, hi, n)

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
                      f"max_damper_clamp_displacement_{sub}_mm"]
        if self.uncertainty is not None:
            base = [n for n in names if n != "damper_count"]
            names += [f"robust_{n}" for n in base] + [f"spread_{n}" for n in base]
        return tuple(names)


def loop_length_m(problem: PlacementProblem, wind_speed_m_s: float, form: str) -> float:
    """Loop length (m) at a wind speed, "string" or "taut-beam" form (physics notes 5)."""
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


def _arm_reach(damper, flip):
    """Lengths (m) the damper occupies towards its span end and towards mid-span."""
    if isinstance(damper, LumpedDamper):
        return 0.0, 0.0
    d = flipped(damper) if flip else damper
    return d.outboard.messenger_length_m, d.inboard.messenger_length_m


def _geometry_violation(problem, pos, flips):
    """Largest violation (m) of: arms past the support, spacing between dampers at one end."""
    b, k = pos.shape
    worst = np.full(b, -np.inf)
    if k == 0:
        return worst
    out_reach = np.empty((b, k))
    in_reach = np.empty((b, k))
    for f in (0, 1):
        o, i = _arm_reach(problem.damper, f)
        out_reach = np.where(flips == f, o, out_reach)
        in_reach = np.where(flips == f, i, in_reach)
    worst = np.maximum(worst, np.max(out_reach - pos, axis=1))
    if k > 1:
        order = np.argsort(pos, axis=1)
        p = np.take_along_axis(pos, order, 1)
        lo = p - np.take_along_axis(out_reach, order, 1)
        hi = p + np.take_along_axis(in_reach, order, 1)
        gap = lo[:, 1:] - hi[:, :-1]
        worst = np.maximum(worst, np.max(problem.design.min_spacing_m - gap, axis=1))
    return worst


class _Evaluator:
    """Solves a batch of layouts at (B, F) frequencies and reduces to per-frequency metrics."""

    def __init__(self, problem: PlacementProblem, layouts: Layouts):
        self.p = problem
        span = problem.span
        length = span.length_m
        xa = layouts.end_a_m
        xb = length - layouts.end_b_m
        inner = [xa, xb]
        self.force_node = None
        if problem.excitation.kind == "point-force":
            inner.append(np.full((layouts.size, 1), problem.force_position_m))
        inner = np.concatenate(inner, axis=1)
        order = np.argsort(inner, axis=1, kind="stable")
        rank = np.argsort(order, axis=1)  # node index - 1 of each inner point
        b = layouts.size
        self.positions = np.concatenate([np.zeros((b, 1)), np.take_along_axis(inner, order, 1),
                                         np.full((b, 1), length)], axis=1)
        if np.any(np.diff(self.positions, axis=1) <= 1e-6):
            raise ValueError("two dampers (or a damper and the force) share a position")
        ka, kb = xa.shape[1], xb.shape[1]
        self.nd = ka + kb
        self.distance = np.concatenate([layouts.end_a_m, layouts.end_b_m], axis=1)
        self.end_sign = np.concatenate([np.ones((b, ka)), -np.ones((b, kb))], axis=1)
        self.damper_nodes = rank[:, : self.nd] + 1
        if problem.excitation.kind == "point-force":
            self.force_node = rank[:, self.nd] + 1
        # damper variant index per damper: flip (0/1) * 2 + end (0: A, 1: B)
        flips = np.concatenate([layouts.flip_a, layouts.flip_b], axis=1).astype(np.int64)
        ends = np.concatenate([np.zeros((b, ka), np.int64), np.ones((b, kb), np.int64)], axis=1)
        self.variant = flips * 2 + ends
        self.variants = [(flipped(problem.damper) if f else problem.damper, 1 if e == 0 else -1)
                         for f in (0, 1) for e in (0, 1)]

    def blocks(self, omega):
        """``(B or 1, F, nd, 2, 2)`` damper clamp stiffnesses at omega ``(B or 1, F)``."""
        per_variant = np.stack([d.clamp_stiffness(omega, s) for d, s in self.variants], axis=-3)
        b = self.variant.shape[0]
        pv = np.broadcast_to(per_variant, (b,) + per_variant.shape[1:])
        idx = np.broadcast_to(self.variant[:, None, :, None, None],
                              (b, pv.shape[1], self.nd, 2, 2))
        return np.take_along_axis(pv, idx, axis=2)

    def loads(self, f_hz):
        ex = self.p.excitation
        if ex.kind == "point-force":
            return [(self.force_node, ex.amplitude_n)], None
        if ex.amplitude_n_per_m is not None:
            return [], np.broadcast_to(ex.amplitude_n_per_m, f_hz.shape)
        c = self.p.span.conductor
        v = f_hz * c.diameter_m / self.p.wind.strouhal_number
        return [], 0.5 * ex.air_density_kg_m3 * v**2 * c.diameter_m * ex.lift_coefficient

    def solve_ebm(self, f_hz):
        """One-way energy balance per layout and frequency (see :mod:`sbopt.physics.ebm`)."""
        from sbopt.physics.beam import wavenumbers
        from sbopt.physics.ebm import balance_from_table
        from sbopt.physics.self_damping import as_power_law
        from sbopt.physics.wind_power import curve

        p, span = self.p, self.p.span
        c = span.conductor
        ex = p.excitation
        wind_curve = curve(ex.wind_power_curve, ex.turbulence_intensity)
        law = as_power_law(ex.damping, c)
        b = self.positions.shape[0]
        f = np.broadcast_to(f_hz, (b,) + np.shape(f_hz)[1:])
        omega = TWO_PI * f
        alpha = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                            c.mass_per_length_kg_m)[0].real
        blocks = self.blocks(omega)  # (B, F, nd, 2, 2)
        s = self.distance[:, None, :]
        q = np.stack([np.sin(alpha[..., None] * s),
                      self.end_sign[:, None, :] * alpha[..., None] * np.cos(alpha[..., None] * s)],
                     axis=-1).astype(complex)
        cd = 0.5 * omega * np.imag(np.einsum("bfji,bfjik,bfjk->bf", np.conj(q), blocks, q))
        length, d, t = span.length_m, c.diameter_m, span.tension_n
        if f.shape[0] == 1 or np.all(f == f[:1]):
            y0 = balance_from_table(lambda y, fr: wind_curve.power_w(y, fr, d, length),
                                    lambda y, fr: length * law.power_per_length_w_m(y, fr, t),
                                    cd, f[0], 2.0 * d)
        else:  # refinement frequencies differ per layout: one table per row
            y0 = np.stack([balance_from_table(
                lambda y, fr: wind_curve.power_w(y, fr, d, length),
                lambda y, fr: length * law.power_per_length_w_m(y, fr, t),
                cd[i:i + 1], f[i], 2.0 * d)[0] for i in range(f.shape[0])])
        out = {"clamp_strain": _strain.boundary_layer_strain(alpha * y0, d, t,
                                                             c.bending_stiffness_n_m2) * 1e6,
               "amplitude_over_diameter": y0 / d, "clamp_slope": alpha * y0}
        sin = np.abs(np.sin(alpha[..., None] * s))
        out["damper_clamp_strain"] = (_strain.curvature_strain(
            alpha[..., None] ** 2 * y0[..., None] * sin, d) * 1e6).max(axis=-1) \
            if self.nd else np.zeros(f.shape)
        out["damper_clamp_displacement"] = (y0[..., None] * sin * 1e3).max(axis=-1) \
            if self.nd else np.zeros(f.shape)
        return out

    def solve(self, f_hz):
        """Per-frequency metrics, dict of ``(B, F)`` arrays, at f_hz ``(B or 1, F)``."""
        if self.p.excitation.kind == "ebm":
            return self.solve_ebm(np.asarray(f_hz, dtype=float))
        p, span = self.p, self.p.span
        c = span.conductor
        omega = TWO_PI * f_hz
        law = p.excitation.damping
        blocks = self.blocks(omega)
        points, dist = self.loads(f_hz)
        zeta = law.damping_ratio(f_hz, np.full(f_hz.shape, 0.1), span.tension_n)
        zeta = np.broadcast_to(zeta, (self.positions.shape[0],) + f_hz.shape[1:]).copy()
        for _ in range(100 if law.amplitude_dependent else 1):
            sol = _batch.solve(c, span.tension_n, self.positions, self.damper_nodes, blocks,
                               omega, 2.0 * zeta, points, dist)
            if not law.amplitude_dependent:
                break
            amp = sol.antinode_amplitude_m
            new = law.damping_ratio(f_hz, np.maximum(2 * amp / c.diameter_m, 1e-12),
                                    span.tension_n)
            done = np.all(np.abs(new - zeta) <= 1e-6 * np.abs(new))
            zeta = np.broadcast_to(new, zeta.shape).copy()
            if done:
                break
        else:
            raise FloatingPointError("self-damping fixed point did not converge")
        out = {}
        slopes = np.abs(sol.support_slopes_rad)
        amp = sol.antinode_amplitude_m
        method = p.strain_method
        ei, t, d = c.bending_stiffness_n_m2, span.tension_n, c.diameter_m
        if method == "boundary-layer":
            eps = _strain.boundary_layer_strain(slopes, d, t, ei).max(axis=-1)
        elif method == "poffenberger-swart":
            yb = _strain.poffenberger_swart_amplitude_m(slopes, t, ei)
            eps = _strain.poffenberger_swart_strain(yb, c.outer_wire_diameter_m, t, ei).max(-1)
        elif method == "fymax":
            eps = _strain.fymax_strain(f_hz, amp, d, c.mass_per_length_kg_m, ei)
        elif method == "legacy-thesis":
            eps = _strain.legacy_thesis_strain(f_hz, amp, d, c.mass_per_length_kg_m, t)
        else:
            raise ValueError(f"unknown strain method {method!r}")
        out["clamp_strain"] = np.broadcast_to(eps * 1e6, amp.shape)
        out["clamp_slope"] = slopes.max(axis=-1)
        ds = np.zeros(amp.shape)
        dd = np.zeros(amp.shape)
        for j in range(self.nd):
            node = self.damper_nodes[:, j]
            ds = np.maximum(ds, _strain.curvature_strain(sol.node_curvature(node), d) * 1e6)
            dd = np.maximum(dd, np.abs(sol.node_displacement(node)) * 1e3)
        out["damper_clamp_strain"] = ds
        out["amplitude_over_diameter"] = amp / d
        out["damper_clamp_displacement"] = dd
        return out


_PER_FREQUENCY = {"max_clamp_strain_microstrain": "clamp_strain",
                  "max_damper_clamp_strain_microstrain": "damper_clamp_strain",
                  "max_amplitude_over_diameter": "amplitude_over_diameter",
                  "max_damper_clamp_displacement_mm": "damper_clamp_displacement"}


def _split_metric(problem, name):
    """(per-frequency quantity, band name) of a band metric, or raise with the known names."""
    if name in _PER_FREQUENCY:
        return _PER_FREQUENCY[name], ""
    for sub, _, _ in problem.wind.sub_bands:
        for base, qty in _PER_FREQUENCY.items():
            stem = base.replace("_microstrain", "").replace("_mm", "")
            unit = base[len(stem):]
            if name == f"{stem}_{sub}{unit}":
                return qty, sub
    raise ValueError(f"unknown metric {name!r}; known: {', '.join(problem.metric_names())}")


def _fatigue_damage(problem: PlacementProblem, grid, slope):
    """Miner damage per year from the clamp slope per frequency (Poffenberger-Swart stress)."""
    from sbopt.physics.fatigue import yearly_damage

    c, t = problem.span.conductor, problem.span.tension_n
    if problem.fatigue is None:
        raise ValueError("fatigue metrics need a [fatigue] table (Weibull wind statistics)")
    if c.outer_wire_diameter_m is None:
        raise ValueError("fatigue metrics need conductor.outer_wire_diameter")
    yb = _strain.poffenberger_swart_amplitude_m(slope, t, c.bending_stiffness_n_m2)
    eps = _strain.poffenberger_swart_strain(yb, c.outer_wire_diameter_m, t,
                                            c.bending_stiffness_n_m2)
    stress_mpa = eps * c.outer_wire_youngs_modulus_pa / 1e6
    v = grid * c.diameter_m / problem.wind.strouhal_number
    fa = problem.fatigue
    return yearly_damage(grid, stress_mpa, v, fa.weibull_shape, fa.weibull_scale_m_s, fa.layers,
                         fa.time_fraction)


def _parabola_vertex(f, y):
    """Vertex abscissa of the parabola through three points per row (f, y: ``(..., 3)``)."""
    f0, f1, f2 = f[..., 0], f[..., 1], f[..., 2]
    y0, y1, y2 = y[..., 0], y[..., 1], y[..., 2]
    num = (f1 - f0) ** 2 * (y1 - y2) - (f1 - f2) ** 2 * (y1 - y0)
    den = (f1 - f0) * (y1 - y2) - (f1 - f2) * (y1 - y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = f1 - 0.5 * num / den
    return np.where(np.isfinite(v), np.clip(v, f0, f2), f1)


def evaluate_layouts(problem: PlacementProblem, layouts: Layouts, metrics=None,
                     grid_hz=None, refine: bool = True) -> dict[str, np.ndarray]:
    """Band metrics ``(B,)`` of a batch of layouts, plus ``geometry_violation_m``.

    metrics: names to compute (default: objectives and constraints). grid_hz: frequency grid
    (default :meth:`PlacementProblem.frequency_grid_hz`). refine: refine resonance peaks.
    Raises NaNObjectiveError on a non-finite result.
    """
    if metrics is None:
        metrics = tuple(dict.fromkeys(problem.objectives + tuple(n for n, _ in
                                                                 problem.constraints)))
    if any(m.startswith(("robust_", "spread_")) for m in metrics):
        from sbopt.problems.robust import evaluate_robust

        if problem.uncertainty is None:
            raise ValueError("robust_/spread_ metrics need an [uncertainty] table")
        if grid_hz is not None or not refine:
            raise ValueError("robust metrics use each scenario's own refined grid")
        out = evaluate_robust(problem, layouts, problem.uncertainty, metrics)
        if "damper_count" in metrics:
            out["damper_count"] = np.full(layouts.size, float(
                layouts.end_a_m.shape[1] + layouts.end_b_m.shape[1]))
        out["geometry_violation_m"] = np.maximum(
            _geometry_violation(problem, layouts.end_a_m, layouts.flip_a),
            _geometry_violation(problem, layouts.end_b_m, layouts.flip_b))
        return out
    grid = problem.frequency_grid_hz() if grid_hz is None else np.asarray(grid_hz, float)
    ev = _Evaluator(problem, layouts)
    values = ev.solve(grid[None, :])
    bands = problem.bands()
    out: dict[str, np.ndarray] = {}
    wanted = [(m, *_split_metric(problem, m)) for m in metrics
              if m not in ("damper_count", "fatigue_damage_per_year", "fatigue_life_years")]
    # refine the largest grid peaks of every wanted (quantity, band) pair in one batched call
    brackets = []
    for name, qty, band in wanted:
        lo, hi = bands[band]
        inb = (grid >= lo * (1 - 1e-12)) & (grid <= hi * (1 + 1e-12))
        v = np.where(inb[None, :], values[qty], -np.inf)
        out[name] = v.max(axis=1)
        if not refine:
            continue
        interior = np.zeros_like(v, dtype=bool)
        interior[:, 1:-1] = (v[:, 1:-1] >= v[:, :-2]) & (v[:, 1:-1] >= v[:, 2:]) & \
            np.isfinite(v[:, :-2]) & np.isfinite(v[:, 2:])
        score = np.where(interior, v, -np.inf)
        top = np.argsort(-score, axis=1)[:, : problem.peaks_refined]
        valid = np.take_along_axis(score, top, 1) > -np.inf
        brackets.append((name, qty, top, valid))
    if refine and brackets:
        b = layouts.size
        fr, yr, qs = [], [], []
        for name, qty, top, valid in brackets:
            idx = top[..., None] + np.array([-1, 0, 1])
            f3 = grid[idx]
            y3 = np.take_along_axis(values[qty], idx.reshape(b, -1), 1).reshape(idx.shape)
            fr.append(f3)
            yr.append(1.0 / np.maximum(y3, 1e-300) ** 2)
            qs.append((name, qty, valid, f3))
        f3 = np.concatenate(fr, axis=1)  # (B, P, 3)
        y3 = np.concatenate(yr, axis=1)
        vert = _parabola_vertex(f3, y3)  # (B, P)
        first = ev.solve(vert)
        # second pass: parabola through the vertex and its two nearest bracket points
        pts_f = np.concatenate([f3, vert[..., None]], axis=-1)
        col = 0
        second_inputs = []
        for name, qty, valid, f3q in qs:
            n_p = f3q.shape[1]
            yv = 1.0 / np.maximum(first[qty][:, col:col + n_p], 1e-300) ** 2
            pf = pts_f[:, col:col + n_p]
            py = np.concatenate([y3[:, col:col + n_p], yv[..., None]], axis=-1)
            order = np.argsort(pf, axis=-1)
            pf, py = np.take_along_axis(pf, order, -1), np.take_along_axis(py, order, -1)
            k = np.argmin(py, axis=-1)  # the highest metric value
            k = np.clip(k, 1, 2)
            sel = np.stack([k - 1, k, k + 1], axis=-1).clip(0, 3)
            second_inputs.append(_parabola_vertex(np.take_along_axis(pf, sel, -1),
                                                  np.take_along_axis(py, sel, -1)))
            col += n_p
        vert2 = np.concatenate(second_inputs, axis=1)
        second = ev.solve(vert2)
        col = 0
        for name, qty, valid, f3q in qs:
            n_p = f3q.shape[1]
            cand = np.maximum(first[qty][:, col:col + n_p], second[qty][:, col:col + n_p])
            cand = np.where(valid, cand, -np.inf)
            out[name] = np.maximum(out[name], cand.max(axis=1))
            col += n_p
    if "damper_count" in metrics:
        out["damper_count"] = np.full(layouts.size, float(ev.nd))
    if {"fatigue_damage_per_year", "fatigue_life_years"} & set(metrics):
        dmg = _fatigue_damage(problem, grid, values["clamp_slope"])
        out["fatigue_damage_per_year"] = dmg
        out["fatigue_life_years"] = 1.0 / np.maximum(dmg, 1e-300)
    for name, val in out.items():
        if not np.all(np.isfinite(val)):
            raise NaNObjectiveError(f"metric {name} is not finite for some layouts")
    geo_a = _geometry_violation(problem, layouts.end_a_m, layouts.flip_a)
    geo_b = _geometry_violation(problem, layouts.end_b_m, layouts.flip_b)
    out["geometry_violation_m"] = np.maximum(geo_a, geo_b)
    return out


def band_spectra(problem: PlacementProblem, layouts: Layouts, grid_hz=None):
    """Per-frequency quantities ``(B, F)`` on a grid (for plots): dict with "frequency_hz"."""
    grid = problem.frequency_grid_hz() if grid_hz is None else np.asarray(grid_hz, float)
    out = _Evaluator(problem, layouts).solve(grid[None, :])
    out["frequency_hz"] = grid
    return out


def smooth_worst_case(problem: PlacementProblem, layouts: Layouts, names, grid_hz,
                      error: float = 0.01) -> dict[str, np.ndarray]:
    """Smooth upper bound of band maxima: the p-norm over the band's grid points, ``(B,)``.

    ``max <= ||v||_p <= N^(1/p) max`` with ``p = ln N / ln(1 + error)``: the aggregate lies
    within ``error`` (relative) above the grid maximum and is differentiable in the positions.
    Also returns ``geometry_violation_m``.
    """
    grid = np.asarray(grid_hz, dtype=float)
    values = _Evaluator(problem, layouts).solve(grid[None, :])
    bands = problem.bands()
    out = {}
    for name in names:
        qty, band = _split_metric(problem, name)
        lo, hi = bands[band]
        v = values[qty][:, (grid >= lo * (1 - 1e-12)) & (grid <= hi * (1 + 1e-12))]
        p = np.log(v.shape[1]) / np.log1p(error)
        vmax = v.max(axis=1, keepdims=True)
        out[name] = vmax[:, 0] * np.sum((v / vmax) ** p, axis=1) ** (1.0 / p)
        if not np.all(np.isfinite(out[name])):
            raise NaNObjectiveError(f"metric {name} is not finite")
    out["geometry_violation_m"] = np.maximum(
        _geometry_violation(problem, layouts.end_a_m, layouts.flip_a),
        _geometry_violation(problem, layouts.end_b_m, layouts.flip_b))
    return out
