"""Energy balance method (EBM): the steady antinode amplitude where wind power = dissipation.

At a vibration frequency f the conductor vibrates in a standing wave of antinode amplitude y0
(zero-to-peak); y0 is the largest amplitude at which the wind power input (a
:mod:`sbopt.physics.wind.wind_power` curve) falls to the conductor self-damping (a
:mod:`sbopt.physics.wind.self_damping` law) plus the dampers' dissipation. Two ways:

- ``one-way`` (the industry's classical form): the bare conductor's standing wave
  ``y0 sin(alpha s)`` from the nearer support (s the distance from it) drives each damper's clamp;
  the damper does not change the wave. Damper power ``1/2 omega Im(q^H D q)`` with the clamp
  motion q = y0 (sin(alpha s), +-alpha cos(alpha s)) and D the damper's clamp stiffness
  (``1/2 Re(Z)|V|^2`` for the translation alone).
- ``two-way`` (undamped modes): the exact span model with the dampers in place: its natural
  modes in the band (Wittrick-Williams, complete), each scaled so that its largest loop
  amplitude is y0; wind and self-damping powers are integrated loop by loop over the span with
  the local loop amplitudes, the damper powers use the mode's own clamp motion. The undamped
  modes are exact only as the dampers' loss tends to zero: on a mode with a near-node at a
  damper they miss most of its dissipation.
- ``coupled`` (exact, :mod:`sbopt.physics.wind.ebm_coupled`): at each frequency the span's own
  resonant shape with its dampers (damped, no modal truncation), loop amplitudes from that
  shape's envelope, the full nonlinear balance.

Strains follow from y0 (zero-to-peak): the suspension clamp by the chosen method of
:mod:`sbopt.physics.span_model.strain` (default: the outer-layer wire with EI_min, from the
free-loop slope), ``f y_max`` (outer wire, EI_min), and the damper clamp as the solid-beam fibre
(D/2) |w''|.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sbopt.physics.span_model import strain as _strain
from sbopt.physics.span_model.beam import segment_max_abs, wavenumbers
from sbopt.physics.span_model.modes import modes
from sbopt.physics.wind.self_damping import PowerLawSelfDamping
from sbopt.physics.span_model.span import Span
from sbopt.physics.wind.wind_power import WindPowerCurve

__all__ = ["EBMResult", "ebm_one_way", "ebm_two_way", "ebm_coupled", "balance_amplitude",
           "COUPLINGS"]

COUPLINGS = ("one-way", "two-way", "coupled")
"""The EBM forms: classical one-way, undamped-mode two-way, exact coupled."""

TWO_PI = 2.0 * np.pi


def balance_amplitude(wind, loss, y_max_m, n_grid=400):
    """Largest y in (0, y_max] where ``wind(y) - loss(y)`` crosses from + to - (per row).

    wind, loss: callables of y ``(N, G)`` returning ``(N, G)`` powers (W). y_max_m: ``(N,)``,
    the end of the wind curve's range: where the wind still beats the losses there, y_max is
    returned (the amplitude is at least that; :func:`at_limit` flags it). Rows with no
    crossing (the wind never beats the losses) give 0, and so do equilibria below
    ``1e-6 y_max`` (nanometre amplitudes: no vibration worth the name).
    """
    y_max_m = np.asarray(y_max_m, dtype=float)
    grid = y_max_m[:, None] * np.geomspace(1e-6, 1.0, n_grid)[None, :]
    h = wind(grid) - loss(grid)
    top = h[:, -1] > 0  # the wind still wins at the end of the curve's range: saturate there
    cross = (h[:, :-1] > 0) & (h[:, 1:] <= 0)
    has = cross.any(axis=1)
    last = np.where(has, n_grid - 2 - np.argmax(cross[:, ::-1], axis=1), 0)
    rows = np.arange(grid.shape[0])
    lo, hi = grid[rows, last], grid[rows, last + 1]
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        hm = wind(mid[:, None])[:, 0] - loss(mid[:, None])[:, 0]
        lo, hi = np.where(hm > 0, mid, lo), np.where(hm > 0, hi, mid)
    return np.where(top, y_max_m, np.where(has, np.sqrt(lo * hi), 0.0))


@dataclass(frozen=True)
class EBMResult:
    """EBM per frequency: amplitude (m, zero-to-peak), powers (W) at that amplitude, strains
    (dimensionless, zero-to-peak). damper arrays are ``(N, n_dampers)``."""

    coupling: str
    curve: str
    law: str
    frequency_hz: np.ndarray
    amplitude_m: np.ndarray
    wind_power_w: np.ndarray
    self_damping_w: np.ndarray
    damper_power_w: np.ndarray
    clamp_strain: np.ndarray  # (N, 2) at x = 0 and x = L, by strain_method
    fymax_strain: np.ndarray  # (N,) outer wire, EI_min (NaN without stranding data)
    damper_clamp_strain: np.ndarray
    strain_method: str = "outer-wire"
    mass_shift: np.ndarray | None = None  # coupled only: (N,) complex mu, N/m^2
    at_curve_limit: np.ndarray | None = None  # (N,) the largest loop at the curve's range end
    below_curve_data: np.ndarray | None = None  # (N,) the largest loop below its first point

    def flags(self, curve: WindPowerCurve, diameter_m: float, largest_loop_m=None):
        """Fill the range flags from the largest loop amplitude (default y0), m."""
        lo, hi = curve.valid_range
        a = self.amplitude_m if largest_loop_m is None else largest_loop_m
        return replace(self, at_curve_limit=a >= hi * diameter_m * (1 - 1e-9),
                       below_curve_data=(a > 0) & (a < lo * diameter_m))


def _fymax(conductor, f, y0):
    if not conductor.has_outer_wire_data:
        return np.full(np.shape(y0), np.nan)
    return _strain.clamp_strain("fymax", conductor, 0.0, f, 0.0, None, y0)


def _damper_power_coefficient(span, omega, clamp_unit):
    """1/2 omega Im(q^H D q) for unit-scaled clamp motions ``(N, nd, 2)`` -> ``(N, nd)`` W/m^2."""
    out = np.zeros(clamp_unit.shape[:2])
    for j, d in enumerate(span.dampers):
        dm = d.clamp_stiffness(omega, span.inboard_sign(d))
        q = clamp_unit[:, j, :]
        out[:, j] = 0.5 * omega * np.imag(np.einsum("ni,nij,nj->n", np.conj(q), dm, q))
    return out


def ebm_one_way(span: Span, frequency_hz, curve: WindPowerCurve,
                law: PowerLawSelfDamping, strain_method: str = "outer-wire") -> EBMResult:
    """Classical EBM at the given vibration frequencies (Hz); strains by strain_method."""
    c = span.conductor
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    omega = TWO_PI * f
    alpha, _ = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                           c.mass_per_length_kg_m)
    alpha = alpha.real
    nd = len(span.dampers)
    q = np.zeros((f.size, nd, 2), dtype=complex)
    dist = np.zeros(nd)
    for j, d in enumerate(span.dampers):
        near_x0 = d.position_m <= 0.5 * span.length_m
        s = d.position_m if near_x0 else span.length_m - d.position_m
        dist[j] = s
        q[:, j, 0] = np.sin(alpha * s)
        q[:, j, 1] = (1.0 if near_x0 else -1.0) * alpha * np.cos(alpha * s)
    cd = _damper_power_coefficient(span, omega, q)
    length, diam, t = span.length_m, c.diameter_m, span.tension_n
    ff = f[:, None]

    def wind(y):
        return curve.power_w(y, ff, diam, length)

    def loss(y):
        return (length * law.power_per_length_w_m(y, ff, t) + cd.sum(axis=1)[:, None] * y**2)

    y0 = balance_amplitude(wind, loss, np.full(f.size, curve.valid_range[1] * diam))
    theta = alpha * y0  # the free loop's slope at its node
    bl = _strain.clamp_strain(strain_method, c, t, f, alpha, theta, y0)
    curv = alpha[:, None] ** 2 * y0[:, None] * np.abs(np.sin(alpha[:, None] * dist[None, :]))
    return EBMResult(
        "one-way", curve.name, law.name, f, y0, wind(y0[:, None])[:, 0],
        length * law.power_per_length_w_m(y0, f, t), cd * y0[:, None] ** 2,
        np.column_stack([bl, bl]), _fymax(c, f, y0), _strain.curvature_strain(curv, diam),
        strain_method).flags(curve, diam)


def ebm_two_way(span: Span, curve: WindPowerCurve, law: PowerLawSelfDamping,
                min_frequency_hz: float, max_frequency_hz: float,
                strain_method: str = "outer-wire") -> EBMResult:
    """EBM on every natural mode of the span with its dampers in (min, max] Hz."""
    c = span.conductor
    ms = modes(span, max_frequency_hz=max_frequency_hz, min_frequency_hz=min_frequency_hz)
    f, omega, lay = ms.frequencies_hz, ms.omega, ms.layout
    alpha, beta = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                              c.mass_per_length_kg_m)
    lengths = lay.segment_lengths_m
    env = np.column_stack([segment_max_abs(lengths[s], alpha, beta,
                                           ms.nodal[:, 2 * s:2 * s + 4])
                           for s in range(lengths.size)])  # (N, S)
    amax = env.max(axis=1)
    rel = env / amax[:, None]  # loop amplitude of each segment per unit antinode amplitude
    nd = len(span.dampers)
    q = np.stack([ms.clamp_dofs(j) for j in range(nd)], axis=1).astype(complex) \
        / amax[:, None, None] if nd else np.zeros((f.size, 0, 2), complex)
    cd = _damper_power_coefficient(span, omega, q)
    diam, t = c.diameter_m, span.tension_n
    ff = f[:, None, None]

    def wind(y):
        return np.sum(curve.power_w(y[..., None] * rel[:, None, :], ff, diam,
                                    lengths[None, None, :]), axis=-1)

    def loss(y):
        sd = np.sum(lengths * law.power_per_length_w_m(y[..., None] * rel[:, None, :], ff, t),
                    axis=-1)
        return sd + cd.sum(axis=1)[:, None] * y**2

    y0 = balance_amplitude(wind, loss, np.full(f.size, curve.valid_range[1] * diam))
    scale = y0 / amax
    ends = ms.conductor_shape([0.0, span.length_m], 1) * np.array([1.0, -1.0])
    curvs = ms.conductor_shape([0.0, span.length_m], 2)
    slopes = _strain.loop_slope_rad(ends, curvs, alpha[:, None], beta[:, None]) * scale[:, None]
    bl = _strain.clamp_strain(strain_method, c, t, f[:, None], alpha[:, None], slopes,
                              y0[:, None] * np.ones((1, 2)))
    dcs = np.zeros((f.size, nd))
    for j, d in enumerate(span.dampers):
        x = d.position_m
        left = ms.conductor_shape([x - 1e-7], 2)[:, 0]
        right = ms.conductor_shape([x], 2)[:, 0]
        dcs[:, j] = _strain.curvature_strain(np.maximum(np.abs(left), np.abs(right)) * scale,
                                             diam)
    y = y0[:, None]
    return EBMResult(
        "two-way", curve.name, law.name, f, y0, wind(y)[:, 0],
        np.sum(lengths * law.power_per_length_w_m(y * rel, f[:, None], t), axis=-1),
        cd * y**2, bl, _fymax(c, f, y0), dcs, strain_method).flags(curve, diam)


def balance_from_table(wind, self_loss, damper_coefficient, frequency_hz, y_max_m,
                       n_grid=400, polish=8):
    """One-way balance for many damper coefficients at once: ``(B, F)`` amplitudes, m.

    wind(y, f), self_loss(y, f): powers (W) for y, f broadcast together. damper_coefficient:
    ``(B, F)`` W/m^2 (damper power / y^2). The balance ``g(y) = (wind - self)/y^2 = c_d`` is
    tabulated once per frequency on a log grid of y, the largest crossing found per row and
    then polished by a few Illinois steps on the exact functions.
    """
    f = np.asarray(frequency_hz, dtype=float).reshape(1, -1)
    cd = np.asarray(damper_coefficient, dtype=float)
    y = y_max_m * np.geomspace(1e-6, 1.0, n_grid)
    yy = y[None, :]
    g = (wind(yy, f.T) - self_loss(yy, f.T)) / yy**2  # (F, G)
    above = g[None, :, :] > cd[..., None]
    top = above[..., -1].copy()  # the wind still wins at the end of the range: saturate there
    above[..., -1] = False  # (a copy: a view of the column would be cleared with it)
    cross = above[..., :-1] & ~above[..., 1:]
    has = cross.any(axis=-1)
    i = np.where(has, n_grid - 2 - np.argmax(cross[..., ::-1], axis=-1), 0)
    fi = np.broadcast_to(np.arange(g.shape[0]), i.shape)
    lo, hi = y[i], y[i + 1]
    h = lambda yv: wind(yv, f) - self_loss(yv, f) - cd * yv**2  # noqa: E731
    hlo, hhi = h(lo), h(hi)
    g0, g1 = g[fi, i], g[fi, i + 1]
    t = np.clip((g0 - cd) / np.where(g0 != g1, g0 - g1, 1.0), 0.0, 1.0)
    x = np.exp(np.log(lo) + t * (np.log(hi) - np.log(lo)))
    for _ in range(polish):
        hx = h(x)
        pos = hx > 0
        lo, hlo = np.where(pos, x, lo), np.where(pos, hx, hlo)
        hi, hhi = np.where(pos, hi, x), np.where(pos, hhi, hx)
        den = np.where(hlo != hhi, hlo - hhi, 1.0)
        x = np.clip(lo + (hi - lo) * hlo / den, lo, hi)
    return np.where(top, y_max_m, np.where(has, x, 0.0))


def ebm_coupled(span: Span, frequency_hz, curve: WindPowerCurve, law: PowerLawSelfDamping,
                strain_method: str = "outer-wire", window: float | None = None) -> EBMResult:
    """Exact coupled EBM at the given vibration frequencies (Hz), see
    :mod:`sbopt.physics.wind.ebm_coupled`: at each frequency the worst of the resonant roots within
    ``window`` mode spacings (default :data:`sbopt.physics.wind.resonant_shapes.ROOT_WINDOW`; 0: the
    nearest root only); strains by strain_method from the exact shape."""
    from sbopt.physics.span_model.batch import constrained_dofs
    from sbopt.physics.wind.ebm_coupled import coupled_balance
    from sbopt.physics.wind.resonant_shapes import ROOT_WINDOW
    from sbopt.physics.span_model.span import damper_blocks, layout

    c = span.conductor
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    k_support = span.support_rotational_stiffness_n_m_per_rad
    lay = layout(span)
    if len(constrained_dofs(lay.positions_m.size, k_support)) == 2 * lay.positions_m.size:
        lay = layout(span, (0.381966 * span.length_m,))  # a clamped bare span: one free node
    w = (TWO_PI * f)[None, :]
    bal = coupled_balance(c, span.tension_n, lay.positions_m[None, :],
                          np.asarray(lay.damper_nodes, dtype=np.int64)[None, :],
                          damper_blocks(span, w), w, k_support, curve, law, strain_method,
                          ROOT_WINDOW if window is None else window, fields=True, n_grid=400)
    y0 = bal.amplitude_m[0]
    diam = c.diameter_m
    result = EBMResult("coupled", curve.name, law.name, f, y0, bal.wind_power_w[0],
                       bal.self_damping_w[0], bal.damper_coefficient[0] * y0[:, None] ** 2,
                       bal.clamp_strain[0], _fymax(c, f, y0),
                       _strain.curvature_strain(bal.damper_curvature[0], diam), strain_method,
                       bal.mass_shift[0])
    return replace(result, at_curve_limit=bal.at_curve_limit[0],
                   below_curve_data=bal.below_curve_data[0])
