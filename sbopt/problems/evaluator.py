"""Batched nominal evaluation of placement layouts: band metrics of many layouts at once.

Every candidate's span is solved exactly at every frequency of the wind band in one batched
call (:mod:`sbopt.physics.span_model.batch`), and the worst case over a band is taken on a log grid
refined to the damping bandwidth, with each resonance peak refined by a parabola through
``1/metric^2`` (exact for a single Lorentzian peak) and re-evaluated, so the result does not
depend on the luck of a grid. Only the quantities the asked metrics need are computed. The
antinode amplitude on the grid is the fast lower bound of
:func:`sbopt.physics.span_model.beam.segment_max_abs` (it only locates peaks); every reported band
maximum comes from an exact evaluation (the refined peaks and the grid maximum itself).

Strains follow the problem's ``strain_method`` (default: the outer-layer wire at the clamp
mouth with EI_min, zero-to-peak) and ``strain_convention``; the damper-clamp strain is the
solid-beam outer fibre ``(D/2) |w''|`` of the span model at the clamp (labelled as such).

One module, about 680 lines, and kept whole: it is one algorithm (set up the layouts' spans,
solve the grid, refine the peaks, reduce to band metrics) whose steps share the evaluator's
state.
"""

from __future__ import annotations

import numpy as np

from sbopt.physics.span_model import batch as _batch
from sbopt.physics.span_model import strain as _strain
from sbopt.physics.span_model.dampers import LumpedDamper, turned_round
from sbopt.problems.placement import (Layouts, NaNObjectiveError, PlacementProblem, flipped,
                                      split_metric)

__all__ = ["evaluate_nominal", "band_spectra", "smooth_worst_case", "geometry_violation_m",
           "QUANTITIES", "EBM_POWERS", "CURVE_LIMIT", "BELOW_DATA", "CONSTANT_SHARE",
           "constant_share"]

TWO_PI = 2.0 * np.pi

BALANCE_GRID = 64
"""Log-grid points (1e-6 to 2 D) on which the coupled EBM balance looks for its root in
placement; a window where the wind beats the losses over less than one grid ratio (24 % in
amplitude) can be missed. ``sbopt ebm`` uses 400, as the one-way table does."""

CURVE_LIMIT = "ebm_frequencies_at_curve_limit"
"""EBM problems: grid frequencies of a layout whose amplitude stopped at the end of the wind
curve's valid range (the value there is a lower bound)."""
BELOW_DATA = "ebm_frequencies_below_curve_data"
"""EBM problems: grid frequencies whose largest loop lay below the wind curve's first data point
(its first segment extended)."""
CONSTANT_SHARE = "ebm_cigre_constant_share"
"""EBM problems: the share of the wind input a polynomial curve's constant term feeds at the
layout's governing grid frequency (the largest clamp strain)."""

QUANTITIES = ("clamp_strain", "damper_clamp_strain", "amplitude_over_diameter",
              "damper_clamp_displacement", "clamp_slope", "damper_power")
"""Per-frequency quantities: strains in microstrain (in the problem's convention), amplitude
over D (zero-to-peak), clamp displacement in mm (zero-to-peak), free-loop slope in rad, the
largest power one damper dissipates in W. The EBM also gives, when asked, the conductor's
self-damping power and every damper's together (W): :data:`EBM_POWERS`."""

EBM_POWERS = ("self_damping_power", "damper_power_total")
"""EBM per-frequency powers (W): the conductor's self-damping over the span, all dampers."""


def _arm_reach(damper, flip):
    """Lengths (m) the damper occupies towards its span end and towards mid-span."""
    if isinstance(damper, LumpedDamper):
        return 0.0, 0.0
    d = flipped(damper) if flip else damper
    return d.outboard.messenger_length_m, d.inboard.messenger_length_m


def _end_violation(problem, pos, flips):
    """Largest violation (m) at one end: arms past the support, a clamp within
    MIN_CLAMP_DISTANCE_M of it, spacing between dampers."""
    from sbopt.problems.placement import MIN_CLAMP_DISTANCE_M

    b, k = pos.shape
    if k == 0:
        return np.full(b, -np.inf)
    out_reach = np.empty((b, k))
    in_reach = np.empty((b, k))
    for f in (0, 1):
        o, i = _arm_reach(problem.damper, f)
        out_reach = np.where(flips == f, o, out_reach)
        in_reach = np.where(flips == f, i, in_reach)
    worst = np.maximum(np.max(out_reach - pos, axis=1),
                       np.max(MIN_CLAMP_DISTANCE_M - pos, axis=1))
    if k > 1:
        order = np.argsort(pos, axis=1)
        p = np.take_along_axis(pos, order, 1)
        lo = p - np.take_along_axis(out_reach, order, 1)
        hi = p + np.take_along_axis(in_reach, order, 1)
        gap = lo[:, 1:] - hi[:, :-1]
        worst = np.maximum(worst, np.max(problem.design.min_spacing_m - gap, axis=1))
    return worst


def geometry_violation_m(problem: PlacementProblem, layouts: Layouts) -> np.ndarray:
    """``(B,)`` largest geometric violation, m (<= 0 feasible; -1 m for a bare span)."""
    v = np.maximum(_end_violation(problem, layouts.end_a_m, layouts.flip_a),
                   _end_violation(problem, layouts.end_b_m, layouts.flip_b))
    return np.where(np.isfinite(v), v, -1.0)


def needed_quantities(problem: PlacementProblem, names) -> set[str]:
    """Per-frequency quantities the band metrics ``names`` need."""
    out = set()
    for n in names:
        if n == "damper_count":
            continue
        if n in ("fatigue_damage_per_year", "fatigue_life_years"):
            out.add("clamp_slope")
            continue
        out.add(split_metric(problem, n)[0])
    return out


MIN_NODE_GAP_M = 0.01
"""Closest two clamps (or a clamp and the force) are solved, m: nearer ones are moved apart to
this gap for the physics only (a clamp is wider than that, so such a layout of double-beam
dampers is infeasible anyway, and the move is within the installation tolerance). Nodes a
millimetre apart made the coupled EBM's root search fail."""


def _spread(inner, length_m, gap_m):
    """Sorted inner node positions ``(B, K)`` (m) moved apart to at least gap_m from each other
    and from both supports, each by as little as needed (towards mid-span first, then back
    where that passed the far support)."""
    k = inner.shape[1]
    if k == 0:
        return inner
    steps = gap_m * np.arange(k)
    out = np.maximum.accumulate(np.maximum(inner - steps, gap_m), axis=1) + steps
    back = np.minimum.accumulate(np.minimum(out[:, ::-1] + steps, length_m - gap_m), axis=1)
    return (back - steps)[:, ::-1]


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
        elif (problem.excitation.kind == "ebm" and xa.shape[1] + xb.shape[1] == 0
              and np.isinf(span.support_rotational_stiffness_n_m_per_rad)):
            # a clamped bare span has no free dof for the coupled shape's probe: one node
            inner.append(np.full((layouts.size, 1), 0.381966 * length))
        inner = np.concatenate(inner, axis=1)
        order = np.argsort(inner, axis=1, kind="stable")
        rank = np.argsort(order, axis=1)  # node index - 1 of each inner point
        b = layouts.size
        self.positions = np.concatenate([np.zeros((b, 1)), _spread(
            np.take_along_axis(inner, order, 1), length, MIN_NODE_GAP_M),
            np.full((b, 1), length)], axis=1)
        ka, kb = xa.shape[1], xb.shape[1]
        self.nd = ka + kb
        self.distance = np.concatenate([layouts.end_a_m, layouts.end_b_m], axis=1)
        self.end_sign = np.concatenate([np.ones((b, ka)), -np.ones((b, kb))], axis=1)
        self.damper_nodes = rank[:, : self.nd] + 1
        if problem.excitation.kind == "point-force":
            self.force_node = rank[:, self.nd] + 1
        # which of the damper's two orientations each damper has along the span: 0 its
        # inboard arm towards +x (the damper as given at end A, or turned round at end B), 1
        # towards -x (the mirror image)
        flips = np.concatenate([layouts.flip_a, layouts.flip_b], axis=1).astype(np.int64)
        ends = np.concatenate([np.zeros((b, ka), np.int64), np.ones((b, kb), np.int64)], axis=1)
        self.variant = flips ^ ends
        self.method = _strain.canonical_method(problem.strain_method)
        self.strain_factor = 2e6 if problem.strain_convention == "peak-to-peak" else 1e6

    def variant_blocks(self, omega):
        """``(B or 1, F, 2, 2, 2)`` clamp stiffnesses at omega ``(B or 1, F)`` of the damper in
        its two orientations (:attr:`variant` indexes the third axis)."""
        # the damper turned round (at the other end, or flipped) is its mirror image: theta
        # changes sign, so its stiffness is S K S with S = diag(1, -1); one damper solve
        k = self.p.damper.clamp_stiffness(omega, 1)
        return np.stack([k, turned_round(k)], axis=-3)

    def blocks(self, omega, per_variant=None):
        """``(B or 1, F, nd, 2, 2)`` damper clamp stiffnesses at omega ``(B or 1, F)`` (from
        :meth:`variant_blocks` if given)."""
        if per_variant is None:
            per_variant = self.variant_blocks(omega)
        b, f, v = self.variant.shape[0], per_variant.shape[1], per_variant.shape[2]
        # each layout's damper j at frequency k is the block (k, variant[j]) of its row: one
        # flat take (fancy indexing on three axes costs about 1.5x more)
        idx = np.arange(f)[None, :, None] * v + self.variant[:, None, :]  # (B, F, nd)
        if per_variant.shape[0] > 1:  # a frequency row per layout
            idx = idx + (np.arange(b) * f * v)[:, None, None]
        flat = per_variant.reshape(-1, 4)
        return np.take(flat, idx, axis=0).reshape(idx.shape + (2, 2))

    def loads(self, f_hz):
        ex = self.p.excitation
        if ex.kind == "point-force":
            return [(self.force_node, ex.amplitude_n)], None
        return [], self.p.distributed_load_n_per_m(f_hz)

    def _strain(self, f_hz, alpha, loop_slope, amplitude):
        """Suspension-clamp strain in microstrain (problem's method and convention)."""
        c, t = self.p.span.conductor, self.p.span.tension_n
        return _strain.clamp_strain(self.method, c, t, f_hz, alpha, loop_slope,
                                    amplitude) * self.strain_factor

    def _clamp_motion(self, nodal):
        """``(B, F, nd, 2)`` clamp dofs (w, theta) of every damper from nodal ``(B, F, 2N)``."""
        rows = np.arange(nodal.shape[0])[:, None, None, None]
        cols = np.arange(nodal.shape[1])[None, :, None, None]
        return nodal[rows, cols, 2 * self.damper_nodes[:, None, :, None] + np.arange(2)]

    def _damper_power(self, omega, blocks, q):
        """``(B, F, nd)`` power (W) each damper dissipates, ``1/2 omega Im(q^H D q)``, from the
        clamp motions q ``(B, F, nd, 2)``."""
        return 0.5 * omega[..., None] * np.imag(
            np.einsum("bfji,bfjik,bfjk->bfj", np.conj(q), blocks, q))

    def solve_ebm(self, f_hz, wanted, exact=True, exact_columns=None):
        """Energy balance per layout and frequency (see :mod:`sbopt.physics.wind.ebm`): the exact
        coupled form (default) or the classical one-way form."""
        from sbopt.physics.wind.self_damping import as_power_law
        from sbopt.physics.wind.wind_power import curve

        p, span = self.p, self.p.span
        c = span.conductor
        ex = p.excitation
        wind_curve = curve(ex.wind_power_curve, ex.turbulence_intensity)
        law = as_power_law(ex.damping, c)
        b = self.positions.shape[0]
        f = np.broadcast_to(f_hz, (b,) + np.shape(f_hz)[1:])
        omega = TWO_PI * f
        # the clamp stiffnesses depend on the frequency only: once per frequency of a shared grid
        blocks = self.blocks(TWO_PI * np.asarray(f_hz))
        blocks = np.broadcast_to(blocks, (b,) + blocks.shape[1:])  # (B, F, nd, 2, 2), a view
        if ex.coupling == "one-way":
            return self._ebm_one_way(f, omega, blocks, wind_curve, law, wanted)
        from sbopt.physics.wind.ebm_coupled import coupled_balance

        d = c.diameter_m
        wanted = set(wanted)
        fields = bool({"damper_clamp_strain", "damper_clamp_displacement"} & wanted)
        bal = coupled_balance(c, span.tension_n, self.positions, self.damper_nodes, blocks,
                              omega, span.support_rotational_stiffness_n_m_per_rad, wind_curve,
                              law, self.method, fields=fields, exact=exact,
                              exact_columns=exact_columns, n_grid=BALANCE_GRID)
        y0 = bal.amplitude_m
        out = {"self_damping_power": bal.self_damping_w,
               "damper_power_total": (bal.damper_coefficient.sum(axis=-1) * y0**2),
               "curve_limit": bal.at_curve_limit.astype(float),
               "below_curve_data": bal.below_curve_data.astype(float),
               "constant_share": (np.zeros(f.shape) if bal.constant_share is None
                                  else bal.constant_share)}
        if {"clamp_strain", "clamp_slope"} & wanted:
            out["clamp_slope"] = bal.loop_slopes_rad.max(axis=-1)
        if "clamp_strain" in wanted:
            out["clamp_strain"] = bal.clamp_strain.max(axis=-1) * self.strain_factor
        if "amplitude_over_diameter" in wanted:
            out["amplitude_over_diameter"] = y0 / d
        if "damper_power" in wanted:
            out["damper_power"] = (bal.damper_coefficient * y0[..., None] ** 2).max(axis=-1) \
                if self.nd else np.zeros(f.shape)
        if fields:
            out["damper_clamp_strain"] = (_strain.curvature_strain(
                bal.damper_curvature, d) * self.strain_factor).max(axis=-1) if self.nd \
                else np.zeros(f.shape)
            out["damper_clamp_displacement"] = (bal.damper_displacement * 1e3).max(axis=-1) \
                if self.nd else np.zeros(f.shape)
        return {k: out[k] for k in wanted}

    def _ebm_one_way(self, f, omega, blocks, wind_curve, law, wanted):
        """The classical one-way EBM (see :func:`sbopt.physics.wind.ebm.ebm_one_way`)."""
        from sbopt.physics.span_model.beam import wavenumbers
        from sbopt.physics.wind.ebm import balance_from_table

        span = self.p.span
        c = span.conductor
        alpha = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                            c.mass_per_length_kg_m)[0].real
        s = self.distance[:, None, :]
        q = np.stack([np.sin(alpha[..., None] * s),
                      self.end_sign[:, None, :] * alpha[..., None] * np.cos(alpha[..., None] * s)],
                     axis=-1).astype(complex)
        cd_each = self._damper_power(omega, blocks, q)
        cd = cd_each.sum(axis=-1)
        length, d, t = span.length_m, c.diameter_m, span.tension_n
        if f.shape[0] == 1 or np.all(f == f[:1]):
            y0 = balance_from_table(lambda y, fr: wind_curve.power_w(y, fr, d, length),
                                    lambda y, fr: length * law.power_per_length_w_m(y, fr, t),
                                    cd, f[0], wind_curve.valid_range[1] * d)
        else:  # refinement frequencies differ per layout: one table per row
            y0 = np.stack([balance_from_table(
                lambda y, fr: wind_curve.power_w(y, fr, d, length),
                lambda y, fr: length * law.power_per_length_w_m(y, fr, t),
                cd[i:i + 1], f[i], wind_curve.valid_range[1] * d)[0] for i in range(f.shape[0])])
        slope = alpha * y0  # the free loop's slope at its node
        lo, hi = wind_curve.valid_range
        out = {"clamp_strain": self._strain(f, alpha, slope, y0),
               "amplitude_over_diameter": y0 / d, "clamp_slope": slope,
               "curve_limit": (y0 >= hi * d * (1.0 - 1e-9)).astype(float),
               "below_curve_data": ((y0 > 0) & (y0 < lo * d)).astype(float),
               "constant_share": constant_share(wind_curve, y0 / d),
               "self_damping_power": length * law.power_per_length_w_m(y0, f, t),
               "damper_power_total": cd * y0**2}
        sin = np.abs(np.sin(alpha[..., None] * s))
        out["damper_clamp_strain"] = (_strain.curvature_strain(
            alpha[..., None] ** 2 * y0[..., None] * sin, d) * self.strain_factor).max(axis=-1) \
            if self.nd else np.zeros(f.shape)
        out["damper_clamp_displacement"] = (y0[..., None] * sin * 1e3).max(axis=-1) \
            if self.nd else np.zeros(f.shape)
        out["damper_power"] = (cd_each * y0[..., None] ** 2).max(axis=-1) if self.nd \
            else np.zeros(f.shape)
        return {k: out[k] for k in wanted}

    def solve(self, f_hz, wanted=QUANTITIES, exact=True, exact_columns=None, zeta_start=None):
        """Per-frequency quantities, dict of ``(B, F)`` arrays, at f_hz ``(B or 1, F)``.

        wanted: names from :data:`QUANTITIES`. exact: exact antinode amplitudes (else the fast
        lower bound, enough to locate peaks on a grid). exact_columns: with exact, the columns
        of f_hz whose amplitude must be exact (default all; the others get the lower bound).
        zeta_start ``(B, F)``: with an amplitude-dependent self-damping law, where its fixed
        point starts (default the law at 0.1 D peak-to-peak); only the iterations it takes
        depend on it.
        """
        if self.p.excitation.kind == "ebm":
            return self.solve_ebm(np.asarray(f_hz, dtype=float), wanted, exact, exact_columns)
        p, span = self.p, self.p.span
        c = span.conductor
        omega = TWO_PI * f_hz
        law = p.excitation.damping
        points, dist = self.loads(f_hz)
        zeta = law.damping_ratio(f_hz, np.full(f_hz.shape, 0.1), span.tension_n)
        if law.amplitude_dependent:
            zeta = np.array(np.broadcast_to(zeta if zeta_start is None else zeta_start,
                                            (self.positions.shape[0],) + f_hz.shape[1:]))
        k_support = span.support_rotational_stiffness_n_m_per_rad
        amp = None
        wanted = set(wanted)
        if "clamp_strain" in wanted and _strain.needs_amplitude(self.method):
            wanted.add("amplitude_over_diameter")
        # the compiled grid pass covers the slopes and the amplitude (its bound or exact)
        grid_ok = dist is None and wanted <= GRID_PASS_QUANTITIES
        amplitude = law.amplitude_dependent or "amplitude_over_diameter" in wanted
        # the compiled passes index the damper's two orientations' blocks; the array code
        # takes one block per damper
        per_variant = self.variant_blocks(omega)
        if grid_ok:
            blocks, variant = per_variant, self.variant
        else:
            blocks, variant = self.blocks(omega, per_variant), None

        def solve_at(z, exact_amplitude=True, columns=None):
            if grid_ok:  # compiled, the amplitude exact only in the columns asked for
                return _batch.solve_grid(c, span.tension_n, self.positions, self.damper_nodes,
                                         blocks, omega, 2.0 * z, points, k_support,
                                         amplitude=amplitude, exact=exact_amplitude,
                                         exact_columns=columns, damper_variant=variant)
            return _batch.solve(c, span.tension_n, self.positions, self.damper_nodes, blocks,
                                omega, 2.0 * z, points, dist, k_support)

        lower_bound_only = not exact or (exact_columns is not None and len(exact_columns) == 0)
        fast = None
        if law.amplitude_dependent and grid_ok and lower_bound_only:
            # each point to its own fixed point, compiled (None: the law is not a power law)
            fast = _batch.solve_grid_fixed_point(c, span.tension_n, self.positions,
                                                 self.damper_nodes, blocks, f_hz, law, zeta,
                                                 points, k_support, damper_variant=variant)
        elif law.amplitude_dependent and grid_ok:
            # the same on the exact amplitude, at every column (the damping follows the true
            # antinode amplitude wherever the amplitude must be exact)
            fast = _batch.solve_grid_fixed_point(c, span.tension_n, self.positions,
                                                 self.damper_nodes, blocks, f_hz, law, zeta,
                                                 points, k_support, tol=0.1 * FIXED_POINT_TOL,
                                                 exact=True, damper_variant=variant)
        if fast is not None:
            sol, amp = fast
        elif law.amplitude_dependent:
            sol, amp = _damping_fixed_point(solve_at, law, f_hz, zeta, c.diameter_m,
                                            span.tension_n, exact)
        else:
            sol = solve_at(zeta, not lower_bound_only, exact_columns)
        out = {}
        if "amplitude_over_diameter" in wanted:
            if amp is None:
                amp = sol.antinode_amplitude(exact, exact_columns)
            out["amplitude_over_diameter"] = amp / c.diameter_m
        if {"clamp_strain", "clamp_slope"} & wanted:
            slopes = sol.support_loop_slopes_rad  # (B, F, 2)
            out["clamp_slope"] = _larger_end(slopes)
        if "clamp_strain" in wanted:
            if _strain.needs_amplitude(self.method):
                out["clamp_strain"] = self._strain(f_hz, sol.alpha, None, amp)
            else:
                out["clamp_strain"] = _larger_end(self._strain(f_hz[..., None],
                                                               sol.alpha[..., None], slopes,
                                                               None))
        if "damper_clamp_strain" in wanted or "damper_clamp_displacement" in wanted:
            shape = sol.nodal.shape[:2]
            ds, dd = np.zeros(shape), np.zeros(shape)
            for j in range(self.nd):
                node = self.damper_nodes[:, j]
                ds = np.maximum(ds, _strain.curvature_strain(sol.node_curvature(node), c.diameter_m)
                                * self.strain_factor)
                dd = np.maximum(dd, np.abs(sol.node_displacement(node)) * 1e3)
            out["damper_clamp_strain"] = ds
            out["damper_clamp_displacement"] = dd
        if "damper_power" in wanted:
            out["damper_power"] = self._damper_power(
                np.broadcast_to(omega, sol.nodal.shape[:2]), blocks,
                self._clamp_motion(sol.nodal)).max(axis=-1) if self.nd \
                else np.zeros(sol.nodal.shape[:2])
        return {k: out[k] for k in wanted}


def constant_share(wind_curve, a_over_d):
    """The share of a polynomial wind curve's input fed by its constant term at the amplitude
    ratio a_over_d (the classical balance's single loop); 0 for other curves."""
    from sbopt.physics.wind.wind_power import PolynomialCurve

    a = np.asarray(a_over_d, dtype=float)
    if not isinstance(wind_curve, PolynomialCurve) or wind_curve.coefficients[0] == 0.0:
        return np.zeros(a.shape)
    total = np.polyval(wind_curve.coefficients[::-1], a)
    return np.where((a > 0) & (total > 0), wind_curve.coefficients[0] / np.where(
        total > 0, total, 1.0), 0.0)


def _larger_end(per_end):
    """``(..., 2)`` -> ``(...)``: the larger of the two span ends' values (np.maximum of the
    two: a reduction over so short an axis costs several times more)."""
    return np.maximum(per_end[..., 0], per_end[..., 1])


GRID_PASS_QUANTITIES = frozenset({"clamp_strain", "clamp_slope", "amplitude_over_diameter"})
"""Per-frequency quantities the compiled grid pass
(:func:`sbopt.physics.span_model.batch.solve_grid`)
gives; asking for any other sends the batch through the array code."""

FIXED_POINT_TOL = 1e-9
"""Relative tolerance on the amplitude-dependent damping ratio at its fixed point."""


def _damping_fixed_point(solve_at, law, f_hz, zeta, diameter_m, tension_n, exact,
                         max_iter: int = 60):
    """The conductor damping ratio consistent with the amplitude it gives, per layout and
    frequency: ``zeta = law(A(zeta))``. Returns (solution, antinode amplitude, m).

    Secant steps on ``x = ln zeta`` (the plain iteration converges only linearly, at the
    rate ``beta d ln A / d ln zeta``, about 0.3 for the thesis's Eq 2.8): a plain step
    first, then ``x - r / r'`` with the slope of the residual ``r = x - ln law(A)`` from the
    last two iterates (clipped to [0.2, 5], so a step never runs away). With ``exact`` the
    iteration runs on the fast amplitude bound until it converges and finishes on the exact
    amplitude (max |w| over the span), which then needs one or two more steps from there.
    """
    x = np.log(zeta)
    use_exact = False
    prev = slope = None
    for _ in range(max_iter):
        sol = solve_at(np.exp(x), use_exact)
        amp = sol.antinode_amplitude(use_exact)
        g = np.log(law.damping_ratio(f_hz, np.maximum(2 * amp / diameter_m, 1e-12),
                                     tension_n))
        g = np.broadcast_to(g, x.shape)
        r = x - g
        if np.all(np.abs(r) <= FIXED_POINT_TOL):
            if use_exact or not exact:
                return sol, amp
            use_exact, prev = True, None  # the exact amplitude from here on (same slope)
            continue
        if prev is not None:
            dx = x - prev[0]
            moved = np.abs(dx) > 1e-13
            est = (r - prev[1]) / np.where(moved, dx, 1.0)
            slope = np.where(moved, est, 1.0 if slope is None else slope)
        new = g if slope is None else x - r / np.clip(slope, 0.2, 5.0)
        prev = (x, r)
        x = new
    raise FloatingPointError("self-damping fixed point did not converge")


def _fatigue_damage(problem: PlacementProblem, grid, slope):
    """Miner damage per year from the free-loop slope per frequency: Poffenberger-Swart
    outer-wire stress (EI_min, zero-to-peak) against the safe border line."""
    from sbopt.physics.wind.fatigue import yearly_damage

    c, t = problem.span.conductor, problem.span.tension_n
    if problem.fatigue is None:
        raise ValueError("fatigue metrics need a [fatigue] table (Weibull wind statistics)")
    if not c.has_outer_wire_data:
        raise ValueError("fatigue metrics need the conductor's stranding (conductor.layers) or "
                         "outer_wire_diameter and min_bending_stiffness")
    eps = _strain.clamp_strain("poffenberger-swart", c, t, grid, 0.0, slope)
    stress_mpa = eps * c.outer_wire_youngs_modulus_pa / 1e6
    v = grid * c.diameter_m / problem.wind.strouhal_number
    fa = problem.fatigue
    return yearly_damage(grid, stress_mpa, v, fa.weibull_shape, fa.weibull_scale_m_s, fa.layers,
                         fa.time_fraction)


def _grid_log_damping(problem, grid, values):
    """``(B, F)`` ln zeta of the grid's own fixed points (the amplitude-dependent law at the
    grid's amplitudes), where the refinement's fixed points start
    (:func:`_grid_damping_start`); None where the law is constant or the grid has no
    amplitude."""
    law = problem.excitation.damping
    if not law.amplitude_dependent or "amplitude_over_diameter" not in values:
        return None
    y = 2.0 * values["amplitude_over_diameter"]  # peak-to-peak over D, the law's argument
    return np.log(law.damping_ratio(grid[None, :], np.maximum(y, 1e-12),
                                    problem.span.tension_n))


def _grid_damping_start(grid, x, f_hz):
    """``(B, P)`` damping ratios at the refinement frequencies f_hz: the grid's ln zeta x
    (:func:`_grid_log_damping`, or None: then None) interpolated linearly in frequency."""
    if x is None:
        return None
    hi = np.clip(np.searchsorted(grid, f_hz), 1, grid.size - 1)
    w = np.clip((f_hz - grid[hi - 1]) / (grid[hi] - grid[hi - 1]), 0.0, 1.0)
    lo_x = np.take_along_axis(x, hi - 1, 1)
    hi_x = np.take_along_axis(x, hi, 1)
    return np.exp(lo_x + w * (hi_x - lo_x))


def _parabola_vertex(f, y):
    """Vertex abscissa of the parabola through three points per row (f, y: ``(..., 3)``)."""
    f0, f1, f2 = f[..., 0], f[..., 1], f[..., 2]
    y0, y1, y2 = y[..., 0], y[..., 1], y[..., 2]
    num = (f1 - f0) ** 2 * (y1 - y2) - (f1 - f2) ** 2 * (y1 - y0)
    den = (f1 - f0) * (y1 - y2) - (f1 - f2) * (y1 - y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = f1 - 0.5 * num / den
    return np.where(np.isfinite(v), np.clip(v, f0, f2), f1)


def evaluate_nominal(problem: PlacementProblem, layouts: Layouts, metrics,
                     grid_hz=None, refine: bool = True) -> dict[str, np.ndarray]:
    """Band metrics ``(B,)`` of a batch of layouts (no robust_ metrics), plus
    ``geometry_violation_m`` and, for EBM problems, ``ebm_frequencies_at_curve_limit`` (grid
    frequencies of the band whose amplitude stopped at the end of the wind curve's valid
    range: there the metric is a lower bound, outside the curve's data).

    grid_hz: frequency grid (default :meth:`PlacementProblem.frequency_grid_hz`). refine:
    refine resonance peaks (else the exact values on the grid). Raises NaNObjectiveError on a
    non-finite result.
    """
    grid = problem.frequency_grid_hz() if grid_hz is None else np.asarray(grid_hz, float)
    ev = _Evaluator(problem, layouts)
    need = needed_quantities(problem, metrics)
    ebm = problem.excitation.kind == "ebm"
    flags = {"curve_limit", "below_curve_data", "constant_share"} if ebm else set()
    values = ev.solve(grid[None, :], need | flags, exact=not refine)
    bands = problem.bands()
    out: dict[str, np.ndarray] = {}
    if ebm:  # where the wind still beat the losses at the end of its curve's valid range,
        # where the largest loop lay below the curve's first data point, and the share of the
        # input a polynomial curve's constant term feeds where the layout is worst
        out[CURVE_LIMIT] = values.pop("curve_limit").sum(axis=1)
        out[BELOW_DATA] = values.pop("below_curve_data").sum(axis=1)
        share = values.pop("constant_share")
        governing = next((q for q in ("clamp_strain", "amplitude_over_diameter", *QUANTITIES)
                          if q in values), None)
        at = (np.argmax(values[governing], axis=1) if governing is not None
              else np.zeros(layouts.size, np.int64))
        out[CONSTANT_SHARE] = np.take_along_axis(share, at[:, None], 1)[:, 0]
    wanted = [(m, *split_metric(problem, m)) for m in metrics
              if m not in ("damper_count", "fatigue_damage_per_year", "fatigue_life_years")]
    b = layouts.size
    # refine the largest grid peaks of every wanted (quantity, band) pair in one batched call;
    # the grid maximum itself is re-evaluated exactly too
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
        brackets.append((name, qty, top, valid, np.argmax(v, axis=1)))
    if refine and brackets:
        fr, yr, qs = [], [], []
        for name, qty, top, valid, arg in brackets:
            idx = np.clip(top[..., None] + np.array([-1, 0, 1]), 0, grid.size - 1)
            f3 = grid[idx]
            y3 = np.take_along_axis(values[qty], idx.reshape(b, -1), 1).reshape(idx.shape)
            fr.append(f3)
            yr.append(1.0 / np.maximum(y3, 1e-150) ** 2)
            qs.append((name, qty, valid, f3))
        f3 = np.concatenate(fr, axis=1)  # (B, P, 3)
        y3 = np.concatenate(yr, axis=1)
        vert = _parabola_vertex(f3, y3)  # (B, P)
        at_max = np.stack([grid[arg] for *_, arg in brackets], axis=1)  # (B, Q)
        # exact amplitudes only where an amplitude metric (or an amplitude-based strain) looks
        amp_based = {"amplitude_over_diameter"} | (
            {"clamp_strain"} if _strain.needs_amplitude(ev.method) else set())
        widths = [f3q.shape[1] for *_, f3q in qs]
        amp_cols = np.concatenate([np.full(wd, q[1] in amp_based) for wd, q in
                                   zip(widths, qs)] + [[q[1] in amp_based for q in brackets]])
        f_first = np.concatenate([vert, at_max], axis=1)
        x_grid = _grid_log_damping(problem, grid, values)
        first_all = ev.solve(f_first, need, exact_columns=np.flatnonzero(amp_cols),
                             zeta_start=_grid_damping_start(grid, x_grid, f_first))
        first = {k: v[:, : vert.shape[1]] for k, v in first_all.items()}
        for q, (name, qty, *_rest) in enumerate(brackets):
            out[name] = first_all[qty][:, vert.shape[1] + q]  # exact at the grid maximum
        # second pass: parabola through the vertex and its two nearest bracket points
        pts_f = np.concatenate([f3, vert[..., None]], axis=-1)
        col = 0
        second_inputs = []
        for name, qty, valid, f3q in qs:
            n_p = f3q.shape[1]
            yv = 1.0 / np.maximum(first[qty][:, col:col + n_p], 1e-150) ** 2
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
        second = ev.solve(vert2, need, exact_columns=np.flatnonzero(amp_cols[:vert2.shape[1]]),
                          zeta_start=_grid_damping_start(grid, x_grid, vert2))
        col = 0
        for name, qty, valid, f3q in qs:
            n_p = f3q.shape[1]
            cand = np.maximum(first[qty][:, col:col + n_p], second[qty][:, col:col + n_p])
            cand = np.where(valid, cand, -np.inf)
            out[name] = np.maximum(out[name], cand.max(axis=1))
            col += n_p
    if "damper_count" in metrics:
        out["damper_count"] = np.full(b, float(ev.nd))
    if {"fatigue_damage_per_year", "fatigue_life_years"} & set(metrics):
        dmg = _fatigue_damage(problem, grid, values["clamp_slope"])
        out["fatigue_damage_per_year"] = dmg
        out["fatigue_life_years"] = 1.0 / np.maximum(dmg, 1e-300)
    for name, val in out.items():
        if not np.all(np.isfinite(val)):
            raise NaNObjectiveError(f"metric {name} is not finite for some layouts")
    out["geometry_violation_m"] = geometry_violation_m(problem, layouts)
    return out


def band_spectra(problem: PlacementProblem, layouts: Layouts, grid_hz=None, wanted=QUANTITIES):
    """Per-frequency quantities ``(B, F)`` on a grid (for plots): dict with "frequency_hz".
    wanted: names of :data:`QUANTITIES` (and, for the EBM, :data:`EBM_POWERS`)."""
    grid = problem.frequency_grid_hz() if grid_hz is None else np.asarray(grid_hz, float)
    out = _Evaluator(problem, layouts).solve(grid[None, :], wanted)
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
    values = _Evaluator(problem, layouts).solve(grid[None, :], needed_quantities(problem, names))
    bands = problem.bands()
    out = {}
    for name in names:
        qty, band = split_metric(problem, name)
        lo, hi = bands[band]
        v = values[qty][:, (grid >= lo * (1 - 1e-12)) & (grid <= hi * (1 + 1e-12))]
        p = np.log(v.shape[1]) / np.log1p(error)
        vmax = v.max(axis=1, keepdims=True)
        out[name] = vmax[:, 0] * np.sum((v / vmax) ** p, axis=1) ** (1.0 / p)
        if not np.all(np.isfinite(out[name])):
            raise NaNObjectiveError(f"metric {name} is not finite")
    out["geometry_violation_m"] = geometry_violation_m(problem, layouts)
    return out
