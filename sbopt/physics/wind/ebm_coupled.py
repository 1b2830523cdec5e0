"""Exact coupled energy balance: the span's own resonant shape with its dampers, at each frequency.

The shape is the span's free oscillation that the wind sustains at the frequency
(:mod:`sbopt.physics.wind.resonant_shapes`: the resonant mass shift mu and its null vector,
the excitation pattern, the root search and the worst root).

**Amplitude.** The shape fixes the amplitude of every loop relative to the antinode: the
envelope of its circular part, ``|a+| exp(-Im(alpha) xi) + |a-| exp(Im(alpha) xi)`` in each
segment (the crest amplitude of the loop through xi), integrated across each segment by
Gauss-Legendre quadrature. The antinode amplitude y0 is then where the wind power (the chosen
curve at each loop's amplitude) equals the self-damping (the chosen law at each loop's
amplitude) plus every damper's dissipation (``1/2 omega Im(q^H D q)`` from the exact clamp
motion q): the full nonlinear balance, closed to rounding.

The balance (:func:`coupled_balance`) finds every root within :data:`ROOT_WINDOW` spacings and
takes the one whose balance strains the clamp most, as classical practice takes the worst mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sbopt.physics.span_model import batch as _batch
from sbopt.physics.span_model.beam import _coefficients
from sbopt.physics.wind.resonant_shapes import ROOT_WINDOW, resonant_mass_shifts, shapes_at
from sbopt.physics.wind.wind_power import turbulence_reduction

__all__ = ["CoupledBalance", "coupled_balance", "LoopEnvelope", "loop_envelope", "loop_amplitudes",
           "loop_power", "power_exponents", "PowerSum", "balance_loops"]

_GAUSS = np.polynomial.legendre.leggauss(12)


_COMPILED_BALANCE = True
"""False: the loops' moments (:meth:`LoopEnvelope.moments`) and :func:`balance_loops` on whole
arrays for every input (the reference, for tests)."""


@dataclass(frozen=True)
class LoopEnvelope:
    """The loops' crest amplitudes of a unit shape, segment by segment: in segment s at xi m
    from its centre, ``plus exp(-decay xi - shift) + minus exp(decay xi - shift)`` (m per m of
    antinode scale). plus, minus, shift ``(B, F, S)``; decay ``(B, F)`` 1/m (Im alpha);
    half_length ``(B, S)`` m. :meth:`arrays` gives it at Gauss points; :meth:`moments`
    integrates its powers over the span, compiled."""

    plus: np.ndarray
    minus: np.ndarray
    shift: np.ndarray
    decay: np.ndarray
    half_length: np.ndarray
    _moments: dict = field(default_factory=dict, compare=False, repr=False)

    def arrays(self):
        """``(envelope (B, F, S, G), weights (B, 1, S, G) m)`` at the Gauss points: weights
        are the Gauss weights times the half lengths, so sums over (S, G) integrate dx."""
        xg, wg = _GAUSS
        c = self.half_length[:, None, :, None]
        xi = c * xg
        ai = self.decay[..., None, None]
        sh = self.shift[..., None]
        env = (self.plus[..., None] * np.exp(-ai * xi - sh)
               + self.minus[..., None] * np.exp(ai * xi - sh))
        return env, c * wg

    def moments(self, exponents):
        """``(moments (B, F, J) m^(p+1), largest envelope (B, F))``: the integrals over the
        span of envelope^p for each p of exponents (:func:`sbopt.physics.kernels.balance_kernel.
        loop_moments`, compiled; :meth:`arrays` summed is the reference). Kept: ask for every
        exponent needed in the first call and later calls cost nothing."""
        from sbopt.physics.kernels.balance_kernel import loop_moments

        exponents = tuple(float(p) for p in exponents)
        if not _COMPILED_BALANCE:
            return _gauss_moments(*self.arrays(), exponents)
        todo = tuple(p for p in dict.fromkeys(exponents) if p not in self._moments)
        if todo or "max" not in self._moments:
            m, e_max = loop_moments(self.plus, self.minus, self.shift, self.decay,
                                    self.half_length, _GAUSS, todo)
            self._moments.update(zip(todo, np.moveaxis(m, -1, 0)), max=e_max)
        shape = self._moments["max"].shape
        out = np.stack([self._moments[p] for p in exponents], axis=-1) if exponents else \
            np.empty(shape + (0,))
        return out, self._moments["max"]


def _gauss_moments(env, wts, exponents):
    """:meth:`LoopEnvelope.moments` from the Gauss-point arrays (the reference)."""
    moments = [np.sum(env**p * wts, axis=(2, 3)) for p in exponents]
    return (np.stack(moments, axis=-1) if moments else np.empty(env.shape[:2] + (0,)),
            env.max(axis=(2, 3)))


def power_exponents(curve=None, law=None):
    """The powers of the loops' envelope :func:`loop_power` integrates for a wind curve (a
    polynomial's 0, 1, ...; none for other curves) or a self-damping power law (its l), so
    that one :meth:`LoopEnvelope.moments` pass can serve both."""
    from sbopt.physics.wind.wind_power import PolynomialCurve

    if law is not None:
        return (float(law.l),)
    if isinstance(curve, PolynomialCurve):
        return tuple(float(i) for i in range(len(curve.coefficients)))
    return ()


def loop_envelope(solution: _batch.BatchSolution) -> LoopEnvelope:
    """The loops' crest amplitudes of a unit shape (:class:`LoopEnvelope`). It depends on the
    field only, not on where the nodes are, and on a bare span it is the antinode amplitude
    everywhere (the classical EBM).

    The crest amplitude of the loop through xi is the envelope of the circular part,
    ``|a+| exp(-Im(alpha) xi) + |a-| exp(Im(alpha) xi)``; the boundary layers (a few cm at each
    node) do not form loops.
    """
    half_length = 0.5 * np.asarray(solution.lengths, dtype=float)
    decay = np.imag(solution.alpha)
    if getattr(solution, "crest", None) is not None:  # the grid pass gave it
        return LoopEnvelope(solution.crest[..., 0], solution.crest[..., 1], solution.crest_shift,
                            np.broadcast_to(decay, solution.crest.shape[:2]), half_length)
    plus, minus, shifts = [], [], []
    shape = np.broadcast_shapes(np.shape(solution.alpha), (solution.lengths.shape[0], 1))
    for s in range(solution.lengths.shape[1]):
        length = solution.lengths[:, s, None]
        _, shift, a_s, _, a_a, _ = _coefficients(length, solution.alpha, solution.beta,
                                                 solution.segment_dofs(s))
        plus.append(np.broadcast_to(np.abs(0.5 * (a_s - 1j * a_a)), shape))
        minus.append(np.broadcast_to(np.abs(0.5 * (a_s + 1j * a_a)), shape))
        shifts.append(np.broadcast_to(shift, shape))
    return LoopEnvelope(np.stack(plus, axis=-1), np.stack(minus, axis=-1),
                        np.stack(shifts, axis=-1), np.broadcast_to(decay, shape), half_length)


def loop_amplitudes(solution: _batch.BatchSolution):
    """Relative loop amplitudes of a unit shape at Gauss points of each segment,
    ``(B, F, S, G)``, and the Gauss weights times the segment lengths ``(B, 1, S, G)`` m (so
    sums over (S, G) integrate dx): :meth:`LoopEnvelope.arrays` of :func:`loop_envelope`."""
    return loop_envelope(solution).arrays()


@dataclass(frozen=True)
class PowerSum:
    """A total power over the loops that is a sum of powers of the antinode scale y:
    ``sum_j coefficients[..., j] y^exponents[j]`` (W), exact for y up to exact_to_m ``(B, F)``
    m (beyond, where a loop passes a polynomial wind curve's zero and the curve is clipped, it
    calls beyond(y, rows), the loops summed directly). Called like :func:`loop_power`'s
    functions; :func:`balance_loops` solves sums of these compiled."""

    coefficients: np.ndarray  # (B or 1, F, J)
    exponents: tuple
    exact_to_m: np.ndarray
    beyond: object = None

    def __call__(self, y):
        """Total power (W) at y ``(B, F, K)`` m."""
        out = 0.0
        for j, p in enumerate(self.exponents):
            out = out + self.coefficients[..., j, None] * y**p
        past = y > self.exact_to_m[..., None]
        if past.any():
            out = np.array(np.broadcast_to(out, past.shape), copy=True)
            rows = np.nonzero(past.any(axis=-1))
            yr = np.broadcast_to(y, past.shape)[rows]
            out[rows] = np.where(past[rows], self.beyond(yr, rows), out[rows])
        return out


def loop_power(per_length, envelope, weights, frequency_hz, *, law=None, curve=None,
               diameter_m=None, tension_n=None):
    """Total power (W) over the span's loops as a function of the antinode scale y.

    Returns ``total(y)`` for y ``(B, F, K)`` m: ``sum over loops of per_length(y * envelope)``
    integrated with the weights. envelope, weights: :func:`loop_amplitudes`'s arrays, or a
    :class:`LoopEnvelope` (weights None: its moments are then integrated compiled, and the
    Gauss-point arrays are made only if the loops must be summed directly). Shortcuts, exact,
    returned as a :class:`PowerSum` (of the envelope's moments of :func:`power_exponents`): a
    power-law self-damping ``law`` is ``P/L(y) * sum(env^l w)``; a polynomial wind ``curve``
    uses the moments ``sum(env^i w)`` wherever no loop passes the polynomial's zero (beyond it
    the curve is clipped at 0 and the loops are summed directly).
    """
    f = np.asarray(frequency_hz, dtype=float)
    if isinstance(envelope, LoopEnvelope):
        arrays = []

        def moments(exponents):
            return envelope.moments(exponents)

        def env_wts():  # the Gauss-point arrays only where the loops are summed directly
            if not arrays:
                arrays.extend(envelope.arrays())
            return arrays
    else:
        def moments(exponents):
            return _gauss_moments(envelope, weights, exponents)

        def env_wts():
            return envelope, weights

    def direct(y, rows=None):
        """Loop sums at y ``(B, F, K)``; rows: only these (b, f) entries, y then ``(R, K)``."""
        env, wts = env_wts()
        if rows is None:
            a = y[..., None, None, :] * env[..., None]
            fa = f.reshape(f.shape + (1, 1, 1))
            return np.sum(per_length(a, fa) * wts[..., None], axis=(2, 3))
        full = env.shape[:2]
        e = np.broadcast_to(env, full + env.shape[2:])[rows]
        wr = np.broadcast_to(wts, full + wts.shape[2:])[rows]
        fr = np.broadcast_to(f, full)[rows]
        a = y[:, None, None, :] * e[..., None]
        return np.sum(per_length(a, fr[:, None, None, None]) * wr[..., None], axis=(1, 2))

    exponents = power_exponents(curve, law)
    if law is not None:
        e_l = moments(exponents)[0][..., 0]
        unit = law.power_per_length_w_m(1.0, f, tension_n)  # P/L at y = 1 m
        return PowerSum((unit * e_l)[..., None], exponents, np.full(e_l.shape, np.inf))
    if exponents:  # a polynomial curve
        coef = np.asarray(curve.coefficients, dtype=float)
        roots = np.roots(coef[::-1])
        real = roots[np.abs(roots.imag) < 1e-12].real
        r_zero = float(real[real > 0].min()) if np.any(real > 0) else np.inf
        factor = turbulence_reduction(curve.turbulence_intensity)
        scale = f**3 * diameter_m**4 * factor
        m_i, e_max = moments(exponents)
        terms = [scale * c * m_i[..., i] / diameter_m**i for i, c in enumerate(coef)]
        return PowerSum(np.stack(np.broadcast_arrays(*terms), axis=-1), exponents,
                        r_zero * diameter_m / e_max, direct)
    return direct


def balance_loops(wind_total, loss_total, damper_coefficient, y_max_m, n_grid=40,
                  max_steps=80):
    """Largest antinode scale y0 (m) with wind = self-damping + dampers, ``(B, F)``.

    wind_total(y), loss_total(y): total powers (W) over the loops at scales y ``(B, F, K)``
    (:func:`loop_power`). damper_coefficient: ``(B, F)`` damper power per y0^2, W/m^2.
    y_max_m: ``(B, F)`` or scalar, the scale at which the largest loop reaches the end of the
    wind curve's range; where the wind still beats the losses there, y_max is returned. The
    largest sign change from + to - on a log grid, then Illinois steps in log y to rounding.
    No crossing gives 0, and so does an equilibrium below ``1e-6 y_max`` (nanometres: no
    vibration worth the name). When both powers are :class:`PowerSum` exact up to y_max (a
    power-law self-damping, a polynomial wind curve short of its zero), each row is solved
    compiled, the same grid and bracket, then Newton steps to the same root
    (:func:`sbopt.physics.kernels.balance_kernel.balance_pass`); the array iteration below is the
    reference.
    """
    cd = np.asarray(damper_coefficient, dtype=float)
    y_max_m = np.broadcast_to(np.asarray(y_max_m, dtype=float), cd.shape)
    sums = (wind_total, loss_total)
    if (_COMPILED_BALANCE and all(isinstance(s, PowerSum) for s in sums)
            and np.all(y_max_m > 0) and np.all(np.isfinite(y_max_m))
            and all(np.all(y_max_m <= s.exact_to_m) for s in sums)):
        from sbopt.physics.kernels.balance_kernel import balance_pass

        shape = cd.shape
        coef = np.concatenate([np.broadcast_to(wind_total.coefficients, shape + (
            len(wind_total.exponents),)), -np.broadcast_to(loss_total.coefficients, shape + (
                len(loss_total.exponents),)), -cd[..., None]], axis=-1)
        exponents = wind_total.exponents + loss_total.exponents + (2.0,)
        y0 = balance_pass(coef.reshape(-1, len(exponents)), exponents, y_max_m.ravel(),
                          n_grid, max_steps)
        return y0.reshape(shape)

    def net(y):
        return wind_total(y) - loss_total(y) - cd[..., None] * y**2

    shape = cd.shape
    grid = y_max_m[..., None] * np.geomspace(1e-6, 1.0, n_grid)
    h = net(grid)
    top = h[..., -1] > 0  # the wind still wins at the end of the curve's range: saturate there
    h[..., -1] = np.minimum(h[..., -1], 0.0)
    cross = (h[..., :-1] > 0) & (h[..., 1:] <= 0)
    has = cross.any(axis=-1)
    last = np.where(has, n_grid - 2 - np.argmax(cross[..., ::-1], axis=-1), 0)
    rows = np.indices(shape)
    lo, hi = np.log(grid[(*rows, last)]), np.log(grid[(*rows, last + 1)])
    hlo, hhi = h[(*rows, last)], h[(*rows, last + 1)]
    side = np.zeros(shape, dtype=np.int64)
    x = lo
    for _ in range(max_steps):
        x_old = x
        den = np.where(hlo != hhi, hlo - hhi, 1.0)
        x = np.clip(lo + (hi - lo) * hlo / den, lo, hi)
        x = np.where(np.isfinite(x), x, 0.5 * (lo + hi))
        hx = net(np.exp(x)[..., None])[..., 0]
        pos = hx > 0
        # Illinois: halve the kept end's value when the same side is kept twice
        hhi = np.where(pos & (side == 1), 0.5 * hhi, hhi)
        hlo = np.where(~pos & (side == -1), 0.5 * hlo, hlo)
        side = np.where(pos, 1, -1)
        lo, hlo = np.where(pos, x, lo), np.where(pos, hx, hlo)
        hi, hhi = np.where(pos, hi, x), np.where(pos, hhi, hx)
        if np.all((hi - lo <= 1e-14) | (np.abs(x - x_old) <= 1e-15) | (hx == 0) | ~has):
            break
    return np.where(top, y_max_m, np.where(has, np.exp(x), 0.0))


@dataclass(frozen=True)
class CoupledBalance:
    """The coupled energy balance at every (layout, frequency), at the worst root
    (:func:`coupled_balance`). Arrays ``(B, F)`` unless noted.

    amplitude_m: the antinode amplitude y0 (m, zero-to-peak). mass_shift: the root mu
    (N/m^2). alpha: the span's (real) wavenumber at the root (1/m). loop_slopes_rad ``(B, F,
    2)``: the free-loop slopes at the supports (rad, zero-to-peak). clamp_strain ``(B, F, 2)``:
    by the strain method (dimensionless, zero-to-peak). damper_coefficient ``(B, F, nd)``:
    each damper's power per y0^2 (W/m^2). damper_displacement, damper_curvature ``(B, F,
    nd)``: |w| (m) and the larger |w''| (1/m) at each damper clamp (fields only, else None).
    wind_power_w, self_damping_w: the loops' totals (W). largest_loop_m: the largest loop's
    amplitude (m). at_curve_limit, below_curve_data: the largest loop at the end of the wind
    curve's range, or below its first point. constant_share: the share of the wind input fed
    by a polynomial curve's constant term (None for other curves). roots: how many candidate
    roots the window held.
    """

    amplitude_m: np.ndarray
    mass_shift: np.ndarray
    alpha: np.ndarray
    loop_slopes_rad: np.ndarray
    clamp_strain: np.ndarray
    damper_coefficient: np.ndarray
    damper_displacement: np.ndarray | None
    damper_curvature: np.ndarray | None
    wind_power_w: np.ndarray
    self_damping_w: np.ndarray
    largest_loop_m: np.ndarray
    at_curve_limit: np.ndarray
    below_curve_data: np.ndarray
    constant_share: np.ndarray | None
    roots: np.ndarray


def coupled_balance(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                    support_stiffness, curve, law, strain_method="outer-wire",
                    window=ROOT_WINDOW, fields=False, exact=True, exact_columns=None,
                    n_grid=64) -> CoupledBalance:
    """The exact coupled energy balance of a batch, the worst resonant root at each entry.

    Every root within the window (:func:`resonant_mass_shifts`) gives a damped resonant shape;
    each shape's loops balance the wind curve against the self-damping law and every damper's
    ``1/2 omega Im(q^H D q)`` (:func:`balance_loops`), and the root whose balance gives the
    largest clamp strain (by strain_method, the larger of the two supports) is taken, as
    classical practice takes the worst mode. Shapes as :func:`coupled_shapes`; omega ``(B or
    1, F)`` rad/s; window in mode spacings (0: the nearest root only); fields: also the
    damper clamps' displacement and curvature; n_grid: the balance's log grid.
    """
    from sbopt.physics.span_model import strain as _strain
    from sbopt.physics.wind.wind_power import PolynomialCurve

    positions_m = np.asarray(positions_m, dtype=float)
    omega = np.asarray(omega, dtype=float)
    b_count, n = positions_m.shape
    f_count = omega.shape[-1]
    nodes = np.asarray(damper_nodes, dtype=np.int64).reshape(b_count, -1)
    nd = nodes.shape[1]
    mu, count, _ = resonant_mass_shifts(conductor, tension_n, positions_m, nodes,
                                        damper_blocks, omega, support_stiffness, window)
    # rows: every layout at its first root, then at each further root the layouts that have
    # one in some column (padded columns repeat the first root)
    owner = np.concatenate([np.flatnonzero(count.max(axis=1) > r) for r in range(mu.shape[0])])
    r_of = np.concatenate([np.full(int(np.sum(count.max(axis=1) > r)), r)
                           for r in range(mu.shape[0])])
    rows = owner.size
    pos_r = positions_m[owner]
    nodes_r = nodes[owner]
    blocks = np.asarray(damper_blocks)
    blocks_r = blocks if blocks.shape[0] == 1 else blocks[owner]
    omega_r = omega if omega.shape[0] == 1 else omega[owner]
    cs = shapes_at(conductor, tension_n, pos_r, nodes_r, blocks_r, omega_r, support_stiffness,
                   mu[r_of, owner], exact, exact_columns, fields)
    sol = cs.solution
    w = np.broadcast_to(omega_r, (rows, f_count))
    f = w / (2.0 * np.pi)
    d, t = conductor.diameter_m, tension_n
    envelope = loop_envelope(sol)
    envelope.moments(power_exponents(law=law) + power_exponents(curve=curve))
    blocks_b = np.broadcast_to(blocks_r, (rows, f_count) + blocks.shape[2:])
    if nd:
        r_idx = np.arange(rows)[:, None, None, None]
        c_idx = np.arange(f_count)[None, :, None, None]
        q = sol.nodal[r_idx, c_idx, 2 * nodes_r[:, None, :, None] + np.arange(2)]
        cd = 0.5 * w[..., None] * np.imag(np.einsum("bfji,bfjik,bfjk->bfj", np.conj(q),
                                                     blocks_b, q))
    else:
        cd = np.zeros((rows, f_count, 0))
    wind = loop_power(lambda a, fa: curve.power_w(a, fa, d), envelope, None, f, curve=curve,
                      diameter_m=d)
    loss = loop_power(None, envelope, None, f, law=law, tension_n=t)
    e_max = envelope.moments(())[1]
    top = curve.valid_range[1] * d / e_max
    y0 = balance_loops(wind, loss, cd.sum(axis=-1), top, n_grid=n_grid)
    alpha = np.broadcast_to(np.real(sol.alpha), (rows, f_count))
    slopes = sol.support_loop_slopes_rad * y0[..., None]
    if _strain.needs_amplitude(strain_method):
        strain = _strain.clamp_strain(strain_method, conductor, t, f, alpha, None, y0)
        strain = np.stack([strain, strain], axis=-1)
    else:
        strain = _strain.clamp_strain(strain_method, conductor, t, f[..., None],
                                      alpha[..., None], slopes, None)
    # the worst root of each entry: the row (of its layout) whose balance strains it most
    score = strain.max(axis=-1)
    cols = np.arange(f_count)[None, :]
    best = np.broadcast_to(np.arange(b_count)[:, None], (b_count, f_count)).copy()
    for r in range(1, mu.shape[0]):  # rows of the r-th roots, of the layouts that have one
        block = np.flatnonzero(r_of == r)
        ob = owner[block]
        better = score[block] > score[best[ob], cols]
        best[ob] = np.where(better, block[:, None], best[ob])

    def chosen(a):
        a = np.broadcast_to(np.asarray(a), (rows, f_count) + np.shape(a)[2:])
        return a[best, cols]

    y = y0[..., None]
    wind_w = wind(y)[..., 0]
    self_w = loss(y)[..., 0]
    share = None
    if isinstance(curve, PolynomialCurve) and curve.coefficients[0] != 0.0 and \
            isinstance(wind, PowerSum):
        constant = np.broadcast_to(wind.coefficients[..., 0], wind_w.shape)
        share = chosen(np.where(wind_w > 0, constant / np.where(wind_w > 0, wind_w, 1.0), 0.0))
    disp = curv = None
    if fields and nd:
        disp = np.stack([np.abs(sol.node_displacement(nodes_r[:, j])) * y0
                         for j in range(nd)], axis=-1)
        curv = np.stack([sol.node_curvature(nodes_r[:, j]) * y0 for j in range(nd)], axis=-1)
        disp, curv = chosen(disp), chosen(curv)
    elif fields:
        disp = curv = np.zeros((b_count, f_count, 0))
    largest = y0 * e_max
    lo, hi = curve.valid_range
    return CoupledBalance(
        chosen(y0), chosen(mu[r_of, owner]), chosen(alpha), chosen(slopes),
        chosen(strain), chosen(cd), disp, curv, chosen(wind_w), chosen(self_w),
        chosen(largest), chosen(y0 >= top * (1.0 - 1e-9)),
        chosen((largest > 0) & (largest < lo * d)), share, count)
