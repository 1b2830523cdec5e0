"""The coupled EBM's resonances: the mass shifts mu at which the span with its dampers
resonates at a given frequency, and its shape there.

The classical (one-way) EBM lets the bare conductor's standing wave drive the dampers. Here the
shape comes from the exact span model with the dampers in place, with no modal truncation and
no undamped-mode approximation:

**Excitation pattern.** Wind locked in to a vibrating conductor pushes in phase with the
conductor's own velocity, loop by loop; self-damping resists in phase with it too. Their net
is modelled, for the *shape* only, as a uniform distributed force ``mu w(x)`` that follows
the conductor's displacement (``mu`` complex, N/m^2): ``Im(mu)`` is the net input that keeps
the motion going against the dampers, ``Re(mu)`` a small uniform tuning of the inertia term
that puts the span exactly at resonance at the given frequency (lock-in). So the shape is the
null vector of the exact dynamic stiffness ``K(omega, mu)``: the free oscillation the wind
sustains. On a bare span it is the classical standing wave; with a light damper it tends to
it; where a damper sits near a node it is the true, locally distorted, partly travelling wave
the undamped modes miss. This is why it generalises the classical EBM: the classical method is
the limit in which the damper does not change the wave.

``mu`` is a root of ``det K(mu)`` times every segment's clamped-clamped functions (which
cancel its poles, so the function is entire), found by a secant iteration (a Newton step by
forward difference first) from the nearest resonance of the bare pinned span moved by the
dampers to first order; where the root lies more than half a mode spacing away a second start
one spacing over finds the nearer one. Typically five to seven determinants of the free-dof
matrix per start. The shape is then the null vector, by one inverse-iteration solve just
off the root.

**The worst root.** Several roots lie within a mode spacing of a frequency's own resonance
(the neighbouring modes, tuned by Re(mu)); the energy balance
(:func:`sbopt.physics.wind.ebm_coupled.coupled_balance`) finds every root within :data:`ROOT_WINDOW`
spacings (:func:`resonant_mass_shifts`: the nearest, then its neighbours from one spacing either
side, and every bare mode within reach where none converged) and takes the one whose balance strains
the clamp most, as classical practice takes the worst mode. The root set is tested against an
independent scan, the complex modes of a finite-element model nearest zero.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from sbopt.physics.span_model import batch as _batch
from sbopt.physics.span_model.beam import _half_quantities, stiffness_from_half, wavenumbers

__all__ = ["CoupledShapes", "coupled_shapes", "shapes_at", "resonant_mass_shifts", "ROOT_WINDOW",
           "NonConvergenceError"]


class NonConvergenceError(RuntimeError):
    """The coupled shape's Newton iteration did not converge."""


@dataclass(frozen=True)
class CoupledShapes:
    """Resonant shapes scaled to unit antinode amplitude (max |w| = 1 m).

    solution: the :class:`sbopt.physics.span_model.batch.BatchSolution` at the converged mass shift.
    mass_shift: ``(B, F)`` complex mu, N/m^2. iterations: Newton steps taken (the batch's).
    """

    solution: _batch.BatchSolution
    mass_shift: np.ndarray
    iterations: int


def _probe(n_dofs, held, shape):
    """A probe load ``shape + (n_dofs,)`` on every free dof (weights that no mode shape is
    orthogonal to; the same at every entry, so the grid pass takes it as ``(1, 1, n_dofs)``)."""
    b = np.zeros(shape + (n_dofs,), dtype=complex)
    free = [i for i in range(n_dofs) if i not in held]
    if not free:
        raise ValueError("the span has no free degree of freedom: add a node")
    weights = np.cos(np.arange(1, len(free) + 1) * 2.399963)  # golden angle: no cancellation
    b[..., free] = 1.0 + 0.5 * weights
    return b


def _characteristic(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                    support_stiffness, mu, method="compiled"):
    """``det K(mu)`` times every segment's clamped-clamped functions (which cancel its poles),
    an entire function of mu whose zeros are the resonant mass shifts, as ``(phase, log|.|)``
    (so ratios never overflow). The determinant on the free dofs comes from the block
    tridiagonal elimination of the chain: compiled per row (method "compiled", the default, for
    one frequency per row as the Newton iteration asks: :func:`sbopt.physics.kernels.chain_roots.
    logdet_pass`) or on whole arrays ("chain", :func:`sbopt.physics.span_model.batch.chain_logdet`);
    "dense" assembles K on the free dofs and takes LAPACK's slogdet (the reference)."""
    if method == "compiled" and np.shape(mu)[-1] == 1:
        from sbopt.physics.kernels.chain_roots import logdet_pass

        pos = np.asarray(positions_m, dtype=float)
        rows = pos.shape[0]
        nodes = np.asarray(damper_nodes, dtype=np.int64).reshape(rows, -1)
        blocks = np.broadcast_to(damper_blocks, (rows, 1, nodes.shape[1], 2, 2))
        phase, log_abs = logdet_pass(
            np.diff(pos, axis=-1), np.broadcast_to(omega, (rows, 1))[:, 0],
            np.broadcast_to(mu, (rows, 1))[:, 0], tension_n, conductor.bending_stiffness_n_m2,
            conductor.mass_per_length_kg_m, nodes, blocks[:, 0], support_stiffness)
        return phase[:, None], log_abs[:, None]
    if method in ("chain", "compiled"):
        k, _, half = _batch.segments(conductor, tension_n, positions_m, omega, 0.0, mu)
        phase, log_abs = _batch.chain_logdet(k, damper_nodes, damper_blocks, support_stiffness)
        _, shift, _, _, _, ds, da = half
        for s in range(ds.shape[0]):
            p = ds[s] * da[s]
            size = np.abs(p)
            phase, log_abs = phase * (p / size), log_abs + np.log(size) + 2.0 * shift[s]
        return phase, log_abs
    alpha, beta, ei = _batch.conductor_wavenumbers(conductor, tension_n, omega, 0.0, mu)
    positions_m = np.asarray(positions_m, dtype=float)
    n = positions_m.shape[-1]
    held = _batch.constrained_dofs(n, support_stiffness)
    index = np.full(2 * n, -1)
    free = [i for i in range(2 * n) if i not in held]
    index[free] = np.arange(len(free))
    lengths = np.diff(positions_m, axis=-1)
    k = np.zeros(np.shape(alpha) + (len(free), len(free)), dtype=complex)
    phase, log_abs = 1.0 + 0j, 0.0
    for s in range(n - 1):
        half = _half_quantities(lengths[:, s, None], alpha, beta)
        seg = stiffness_from_half(alpha, beta, ei, half)
        dofs = index[2 * s:2 * s + 4]
        keep = np.flatnonzero(dofs >= 0)
        k[..., dofs[keep][:, None], dofs[keep][None, :]] += seg[..., keep[:, None], keep[None, :]]
        _, shift, _, _, _, ds, da = half
        p = ds * da
        size = np.abs(p)
        phase, log_abs = phase * (p / size), log_abs + np.log(size) + 2.0 * shift
    nodes = np.asarray(damper_nodes, dtype=np.int64)
    if nodes.shape[-1]:
        blocks = np.broadcast_to(damper_blocks, np.shape(alpha) + np.shape(damper_blocks)[-3:])
        rows = np.arange(nodes.shape[0])
        for j in range(nodes.shape[-1]):
            i = index[2 * nodes[:, j]]  # interior nodes: both dofs free
            for p_ in (0, 1):
                for q_ in (0, 1):
                    k[rows, :, i + p_, i + q_] += blocks[:, :, j, p_, q_]
    if 0.0 < support_stiffness < np.inf:
        for dof in (1, 2 * n - 1):
            k[..., index[dof], index[dof]] += support_stiffness
    sign, logabs = np.linalg.slogdet(k)
    return phase * sign, log_abs + logabs


def _log_f(factors):
    """Complex log of the characteristic function from ``(phase, log|.|)`` (defined modulo
    2 pi i, which exp of a difference removes)."""
    phase, log_abs = factors
    return log_abs + 1j * np.angle(phase)  # |phase| = 1 (or 0 where log|.| = -inf)


_ARRAY_NEWTON = False
"""True: run the secant iteration on whole arrays (the reference path, for tests)."""


def _newton(conductor, tension_n, pos, nodes, blocks, w, support_stiffness, mu, scale, cap,
            rtol, max_iterations):
    """Secant iteration for the resonant mass shift from mu ``(B, F)`` (the first step
    Newton's, by a forward difference), each step at most cap (the bare span's resonance
    spacing, so a step never skips past the nearest roots); only moving entries are
    recomputed, flattened into one batch of single-frequency rows.
    Returns (mu, converged, iterations). Rows of one frequency each run compiled, row by row
    (:func:`sbopt.physics.kernels.chain_roots.newton_pass`, the same steps); the array iteration
    below is the reference."""
    if mu.ndim == 2 and mu.shape[1] == 1 and not _ARRAY_NEWTON:
        from sbopt.physics.kernels.chain_roots import newton_pass

        p = np.asarray(pos)
        rows = p.shape[0]
        out_mu, ok, its = newton_pass(
            np.diff(p.reshape(rows, -1), axis=-1), np.broadcast_to(w, (rows, 1))[:, 0],
            mu[:, 0], np.broadcast_to(scale, (rows, 1))[:, 0],
            np.broadcast_to(cap, (rows, 1))[:, 0], tension_n, conductor.bending_stiffness_n_m2,
            conductor.mass_per_length_kg_m, np.asarray(nodes).reshape(rows, -1),
            np.asarray(blocks).reshape(rows, -1, 2, 2), support_stiffness, rtol, max_iterations)
        return out_mu[:, None], ok[:, None], int(its.max()) if its.size else 0
    mu = mu.copy()
    h = 1e-7 * scale
    todo = np.ones(mu.shape, dtype=bool)
    prev_mu = mu + h
    prev_log = None
    for it in range(1, max_iterations + 1):
        sel = np.nonzero(todo)
        sub = (conductor, tension_n, pos[sel], nodes[sel], blocks[sel][:, None],
               w[sel][:, None], support_stiffness)
        with np.errstate(divide="ignore", invalid="ignore"):
            log_here = _log_f(_characteristic(*sub, mu[sel][:, None]))[:, 0]
            if prev_log is None:  # a forward difference for the first step
                prev_log = np.full(mu.shape, np.nan + 0j)
                prev_log[sel] = _log_f(_characteristic(*sub, prev_mu[sel][:, None]))[:, 0]
        at_root = np.isneginf(log_here.real)  # F = 0 exactly (a bare span)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            ratio = np.exp(log_here - prev_log[sel])  # F(mu) / F(mu_prev)
            step = -(mu[sel] - prev_mu[sel]) * ratio / (ratio - 1.0)
            size = np.abs(step)
            step = np.where(size > cap[sel], step * cap[sel] / size, step)
        step = np.where(at_root | ~np.isfinite(step), 0.0, step)
        prev_mu[sel], prev_log[sel] = mu[sel], log_here
        mu[sel] += step
        todo[sel] = ~(at_root | (np.abs(step) <= rtol * scale[sel])) & np.isfinite(ratio)
        if not todo.any():
            break
    converged = ~todo & np.isfinite(mu)
    return mu, converged, it


class _Roots:
    """The secant machinery of the resonant mass shifts of a batch (see the module docstring):
    shapes ``(B, F)``, the bare pinned span's resonance order and spacing at each frequency,
    starts from a bare mode moved by the dampers to first order, and the secant run."""

    def __init__(self, conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                 support_stiffness, rtol, max_iterations):
        self.conductor, self.t = conductor, tension_n
        self.positions = np.asarray(positions_m, dtype=float)
        omega = np.asarray(omega, dtype=float)
        b_count, n = self.positions.shape
        self.n = n
        self.shape = shape = (b_count, omega.shape[-1])
        self.w = np.broadcast_to(omega, shape)
        ei, t, m = conductor.bending_stiffness_n_m2, tension_n, conductor.mass_per_length_kg_m
        self.ei, self.m = ei, m
        self.length = self.positions[:, -1:]
        alpha = wavenumbers(self.w, t, ei, m)[0].real
        self.scale = m * self.w**2
        self.damper_blocks = damper_blocks
        self.blocks = np.broadcast_to(damper_blocks, shape + np.shape(damper_blocks)[2:])
        self.pos = np.broadcast_to(self.positions[:, None, :], shape + (n,))
        self.damper_nodes = damper_nodes
        self.nodes = np.broadcast_to(np.asarray(damper_nodes).reshape(b_count, 1, -1),
                                     shape + (np.shape(damper_nodes)[-1],))
        self.order = alpha * self.length / np.pi
        self.spacing = (4.0 * ei * alpha**3 + 2.0 * t * alpha) * np.pi / self.length
        self.support = support_stiffness
        self.rtol, self.max_iterations = rtol, max_iterations

    def take(self, a, rows):
        """a ``(B, F, ...)`` at rows, flat ``(R, ...)``; every entry where rows is None."""
        shape = self.shape
        if rows is None:
            return np.reshape(np.broadcast_to(a, shape + np.shape(a)[2:]),
                              (shape[0] * shape[1],) + np.shape(a)[2:])
        return a[rows]

    def start(self, n_mode, rows):
        """Mass shifts (N/m^2) of bare pinned modes n_mode ``(B, F)`` moved by the dampers to
        first order (``v^T D v / int v^2``, capped at half a spacing), flat at rows."""
        shape, take = self.shape, self.take
        if not _ARRAY_NEWTON:  # compiled, indexing the (B, F) arrays (no gathered copies)
            from sbopt.physics.kernels.chain_roots import start_pass

            rb, rf = (np.divmod(np.arange(shape[0] * shape[1]), shape[1]) if rows is None
                      else rows)
            n_flat = np.broadcast_to(n_mode, shape)
            n_flat = n_flat.ravel() if rows is None else n_flat[rows]
            return start_pass(n_flat, rb, rf, self.positions,
                              np.asarray(self.damper_nodes).reshape(shape[0], -1),
                              self.damper_blocks, self.w, self.spacing, self.t, self.ei, self.m)
        ei, t, m = self.ei, self.t, self.m
        a_n = take(np.broadcast_to(n_mode * np.pi / self.length, shape), rows)
        mu0 = (ei * a_n**4 + t * a_n**2 - m * take(self.w, rows) ** 2).astype(complex)
        if self.nodes.shape[-1]:
            xj = np.take_along_axis(take(self.pos, rows), take(self.nodes, rows), axis=-1)
            v = np.stack([np.sin(a_n[:, None] * xj), a_n[:, None] * np.cos(a_n[:, None] * xj)],
                         axis=-1)
            d_mu = np.einsum("rji,rjik,rjk->r", v, take(self.blocks, rows), v) / (
                0.5 * take(np.broadcast_to(self.length, shape), rows))
            cap = 0.5 * take(self.spacing, rows)
            size = np.abs(d_mu)
            mu0 = mu0 + np.where(size > cap, d_mu * cap / np.maximum(size, 1e-300), d_mu)
        return mu0

    def run(self, mu0, rows):
        """Secant iterations from mu0 (flat at rows): (mu, converged with a net input that is
        not negative, iterations)."""
        take = self.take
        sub = lambda a: take(a, rows)[:, None]  # noqa: E731  (R, 1, ...) rows
        mu, ok, it = _newton(self.conductor, self.t, sub(self.pos), sub(self.nodes),
                             sub(self.blocks), sub(self.w), self.support, mu0[:, None],
                             sub(self.scale), sub(self.spacing), self.rtol, self.max_iterations)
        mu, ok = mu[:, 0], ok[:, 0]
        return mu, ok & (mu.imag >= -1e-9 * take(self.scale, rows)), it


def shapes_at(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
              support_stiffness, mass_shift, exact=True, exact_columns=None,
              fields=True) -> CoupledShapes:
    """The resonant shapes at given roots mass_shift ``(B, F)`` (N/m^2), scaled to unit
    antinode amplitude: the null vector of K by one step of inverse iteration just off the
    root (exactly on it, as on a bare span, K is singular; the contamination is ~1e-12 of the
    mode spacing). exact, exact_columns, fields: as :func:`coupled_shapes`."""
    positions_m = np.asarray(positions_m, dtype=float)
    omega = np.asarray(omega, dtype=float)
    b_count, n = positions_m.shape
    shape = (b_count, omega.shape[-1])
    scale = conductor.mass_per_length_kg_m * np.broadcast_to(omega, shape) ** 2
    held = _batch.constrained_dofs(n, support_stiffness)
    solver = partial(_batch.solve_grid, envelope=True, exact=exact,
                     exact_columns=exact_columns) if not fields else _batch.solve
    sol = solver(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                 0.0, support_stiffness=support_stiffness, mass_shift=mass_shift + 1e-12 * scale,
                 nodal_load=_probe(2 * n, held, shape if fields else (1, 1)))
    amax = sol.antinode_amplitude(exact, exact_columns)
    if isinstance(sol, _batch.GridSolution):  # everything it carries scales with the shape
        inv = 1.0 / amax  # (numpy divides a complex array by a real one as by a complex one)
        sol = replace(sol, nodal=sol.nodal * inv[..., None],
                      end_curvature=sol.end_curvature * inv[..., None],
                      fast_amplitude=sol.fast_amplitude * inv,
                      crest=sol.crest * inv[..., None, None],
                      loop_slope=sol.loop_slope * inv[..., None])
    else:
        sol = replace(sol, nodal=sol.nodal / amax[..., None])
    return CoupledShapes(sol, mass_shift, 0)


def coupled_shapes(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                   support_stiffness=0.0, rtol=1e-10, max_iterations=30, exact=True,
                   exact_columns=None, fields=True) -> CoupledShapes:
    """Most nearly resonant exact shapes of a batch (shapes as in
    :mod:`sbopt.physics.span_model.batch`): the root nearest the frequency's own resonance (the
    energy balance takes the worst of the roots nearby: :func:`coupled_balance`).

    omega: ``(B or 1, F)`` rad/s. rtol: convergence of mu relative to ``m omega^2``. exact,
    exact_columns: as :meth:`sbopt.physics.span_model.batch.BatchSolution.antinode_amplitude`, for
    the normalisation (a lower bound elsewhere: every physical result of the balance is
    independent of it, only the reported antinode amplitude is not). fields=False: the shapes
    only need nodal values, end curvatures and the amplitude: the compiled grid pass solves
    for them (no segment matrices, so no curvature at inner nodes).
    A secant iteration on the entire characteristic function (:func:`_characteristic`), started
    as the module docstring says, the nearer root kept; the shape is then the null vector
    (inverse iteration from a probe load). Raises :class:`NonConvergenceError` if an entry
    has not converged in max_iterations.
    """
    rt = _Roots(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                support_stiffness, rtol, max_iterations)
    shape, order, spacing = rt.shape, rt.order, rt.spacing
    # Start: the nearest resonance of the bare pinned span, moved by the dampers to first
    # order (v^T D v / int v^2, capped at half a spacing). Where that root lies more than half
    # a spacing away (a damper pins the wave) or was not found, a second start from the
    # neighbouring bare resonance; the nearer root is kept. A start may wander off where the
    # net input would have to be negative: such roots are refused.
    n0 = np.maximum(np.round(order), 1.0)
    mu1, ok1, it = rt.run(rt.start(n0, None), None)  # every entry
    steps = it
    best = np.where(ok1, mu1, complex(np.nan, np.nan)).reshape(shape)
    again = ~ok1.reshape(shape) | (np.abs(best.real) > 0.5 * spacing)
    if again.any():
        rows = np.nonzero(again)
        # the loaded span's resonances lie about a spacing apart: start one over, towards 0
        # (from the neighbouring bare resonance where the first start failed)
        side = np.where(order >= n0, 1.0, -1.0)
        first = best[rows]
        guess = np.where(np.isfinite(first), first - np.sign(first.real) * spacing[rows],
                         rt.start(np.maximum(n0 + side, 1.0), rows))
        mu2, ok2, it = rt.run(guess, rows)
        steps = max(steps, it)
        cur = best[rows]
        better = ok2 & ~(np.abs(cur) <= np.abs(mu2))
        best[rows] = np.where(better, mu2, cur)
    if not np.all(np.isfinite(best)):
        bad = np.argwhere(~np.isfinite(best))[:3].tolist()
        raise NonConvergenceError(f"coupled EBM shape did not converge in {max_iterations} "
                                  f"steps at (layout, frequency) {bad}")
    out = shapes_at(conductor, tension_n, rt.positions, damper_nodes, damper_blocks, omega,
                    support_stiffness, best, exact, exact_columns, fields)
    return CoupledShapes(out.solution, best, steps)


ROOT_WINDOW = 1.0
"""The coupled EBM's candidate roots: those within this many mode spacings of the frequency's
own resonance (``|Re mu| <= window x spacing``); it takes the one with the largest clamp
strain, as classical practice takes the worst mode."""


def resonant_mass_shifts(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                         support_stiffness=0.0, window=ROOT_WINDOW, rtol=1e-10,
                         max_iterations=30):
    """Every resonant root of the coupled problem within the window, per (layout, frequency).

    Returns ``(mu (R, B, F), count (B, F), spacing (B, F))``: the roots (N/m^2) with
    ``|Re mu| <= window x spacing`` (spacing the bare span's resonance spacing in mu), padded
    with the first where an entry has fewer than R; count, how many are distinct. Starts: every
    bare pinned mode whose resonance lies within ``window + 1/2`` spacings (a damper moves a
    root by at most about half a spacing), each moved by the dampers to first order; a secant
    iteration from each; roots that need a negative net input are refused, duplicates merged.
    Where no root lies in the window (a damper pinning the wave) the nearest converged root
    stands in, and where none converged two more starts each side are tried before
    :class:`NonConvergenceError`.
    """
    rt = _Roots(conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega,
                support_stiffness, rtol, max_iterations)
    shape, order, spacing = rt.shape, rt.order, rt.spacing
    nan = complex(np.nan, np.nan)
    # the nearest root first (as coupled_shapes finds it), then its neighbours from one
    # spacing either side (the loaded span's roots lie about a spacing apart), as far as the
    # window reaches
    n0 = np.maximum(np.round(order), 1.0)
    mu, ok, _ = rt.run(rt.start(n0, None), None)
    near = np.where(ok, mu, nan).reshape(shape)
    redo = ~np.isfinite(near) | (np.abs(near.real) > 0.5 * spacing)
    if redo.any():  # as coupled_shapes: the neighbouring bare resonance
        rows = np.nonzero(redo)
        side = np.where(order >= n0, 1.0, -1.0)
        first = near[rows]
        guess = np.where(np.isfinite(first), first - np.sign(first.real) * spacing[rows],
                         rt.start(np.maximum(n0 + side, 1.0), rows))
        mu2, ok2, _ = rt.run(guess, rows)
        cur = near[rows]
        better = ok2 & ~(np.abs(cur) <= np.abs(mu2))
        near[rows] = np.where(better, mu2, np.where(np.isfinite(cur), cur, nan))
    found = [near]
    for sgn in (-1.0, 1.0):  # outwards on each side, a spacing at a time
        base = near
        for _ in range(int(np.ceil(float(window)))):
            rows = np.nonzero(np.isfinite(base))
            mu_k = np.full(shape, nan)
            if rows[0].size:
                mu, ok, _ = rt.run(base[rows] + sgn * spacing[rows], rows)
                mu_k[rows] = np.where(ok, mu, nan)
            found.append(mu_k)
            base = mu_k
    lost = ~np.isfinite(near)
    if lost.any():  # no start found the nearest root: every bare mode within reach
        rows = np.nonzero(lost)
        reach = float(window) + 0.5
        lo = np.maximum(np.ceil(order - reach), 1.0)
        hi = np.maximum(np.floor(order + reach), lo)
        for j in range(int(np.max((hi - lo)[rows])) + 1):
            mu_j = np.full(shape, nan)
            mu, ok, _ = rt.run(rt.start(np.minimum(lo + j, hi), rows), rows)
            mu_j[rows] = np.where(ok, mu, nan)
            found.append(mu_j)
    cand = np.stack(found)  # (J, B, F)
    tol = 1e-6 * spacing
    # merge duplicates (starts that led to the same root)
    for j in range(1, cand.shape[0]):
        dup = np.any(np.abs(cand[:j] - cand[j]) <= tol, axis=0)
        cand[j] = np.where(dup, complex(np.nan, np.nan), cand[j])
    inside = np.isfinite(cand) & (np.abs(cand.real) <= window * spacing * (1 + 1e-12))
    none_inside = ~inside.any(axis=0)
    if none_inside.any():  # the nearest converged root stands in
        dist = np.where(np.isfinite(cand), np.abs(cand), np.inf)
        near = np.argmin(dist, axis=0)
        has = np.isfinite(np.take_along_axis(dist, near[None], 0)[0])
        fill = none_inside & has
        inside[near[fill], *np.nonzero(fill)] = True
        lost = none_inside & ~has
        if lost.any():  # nothing converged: two more starts each side
            rows = np.nonzero(lost)
            extra = []
            for d in (-2.0, -1.0, 1.0, 2.0):
                n_mode = np.maximum(np.round(order) + d, 1.0)
                mu, ok, _ = rt.run(rt.start(n_mode, rows), rows)
                extra.append(np.where(ok, mu, complex(np.nan, np.nan)))
            extra = np.stack(extra)
            dist = np.where(np.isfinite(extra), np.abs(extra), np.inf)
            pick = np.argmin(dist, axis=0)
            mu_x = np.take_along_axis(extra, pick[None], 0)[0]
            if not np.all(np.isfinite(mu_x)):
                bad = np.argwhere(lost)[:3].tolist()
                raise NonConvergenceError(
                    f"coupled EBM shape did not converge in {max_iterations} steps from any "
                    f"start at (layout, frequency) {bad}")
            cand[0][rows] = mu_x
            inside[0][rows] = True
    count = inside.sum(axis=0)
    r_max = int(count.max())
    order_idx = np.argsort(~inside, axis=0, kind="stable")[:r_max]  # the kept ones first
    mu = np.take_along_axis(cand, order_idx, 0)
    keep = np.take_along_axis(inside, order_idx, 0)
    mu = np.where(keep, mu, mu[:1])  # pad with the first kept root
    return mu, count, spacing
