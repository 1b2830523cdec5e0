"""Batched exact solution: many candidate layouts (B) at many frequencies (F) in one call.

The single-span functions of :mod:`sbopt.physics.span_model.span` and
:mod:`sbopt.physics.span_model.response` are the ``B = 1`` case of :func:`assemble`. A batch shares
the conductor, span length and tension and the number of nodes; node positions, damper nodes and
damper clamp stiffnesses vary per candidate.

Shapes: positions_m ``(B, N)`` ascending with ``0`` first and ``L`` last; damper_nodes ``(B, nd)``
node indices; damper_blocks ``(B or 1, F, nd, 2, 2)`` condensed clamp stiffnesses; omega
``(B or 1, F)`` rad/s; loss_factor broadcastable to omega.

A uniform distributed load ``q`` (N/m, complex) on the whole span is exact: the particular
solution ``w_p = -q / (m omega^2)`` is constant, so each segment contributes the equivalent nodal
load ``K_e [w_p, 0, w_p, 0]`` and its field is the homogeneous one of ``d - d_p`` plus ``w_p``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.beam import (_half_quantities, full_from_distinct, segment_max_abs,
                                           segment_stiffness, span_max_abs, stiffness_from_half,
                                           wavenumbers)
from sbopt.physics.span_model.strain import loop_slope_rad
from sbopt.physics.span_model.conductor import Conductor

__all__ = ["assemble", "segments", "chain_solve", "chain_logdet", "solve", "solve_grid",
           "solve_grid_fixed_point", "BatchSolution", "GridSolution"]


_COMPILED_WAVENUMBERS = True
"""False: :func:`conductor_wavenumbers` on whole arrays
(:func:`sbopt.physics.span_model.beam.wavenumbers`,
the reference, for tests)."""


def conductor_wavenumbers(conductor: Conductor, tension_n, omega, loss_factor, mass_shift=None):
    """``alpha, beta`` (1/m) and complex EI (N m^2) with loss factor eta on T and EI.

    mass_shift: optional complex ``mu`` (N/m^2) added to the inertia term, so the field equation
    reads ``EI w'''' - T w'' - (m omega^2 + mu) w = 0``: a uniform distributed force ``mu w``
    that follows the conductor's own motion (used by the coupled energy balance).
    """
    eta = np.asarray(loss_factor, dtype=float)
    omega = np.asarray(omega, dtype=float)
    if mass_shift is None and eta.shape == omega.shape:  # (a sweep's common case)
        shape = eta.shape
    else:
        shape = np.broadcast_shapes(np.shape(omega), eta.shape, np.shape(mass_shift))
        eta, omega = np.broadcast_to(eta, shape), np.broadcast_to(omega, shape)
    if _COMPILED_WAVENUMBERS and np.ndim(tension_n) == 0:
        from sbopt.physics.kernels.chain_point import wavenumber_pass

        shift = (np.zeros(shape, dtype=complex) if mass_shift is None
                 else np.broadcast_to(mass_shift, shape))
        return wavenumber_pass(omega, eta, shift, tension_n, conductor.bending_stiffness_n_m2,
                               conductor.mass_per_length_kg_m)
    t = tension_n * (1.0 + 1j * eta)
    ei = conductor.bending_stiffness_n_m2 * (1.0 + 1j * eta)
    m = conductor.mass_per_length_kg_m
    if mass_shift is not None:
        m = m + np.broadcast_to(mass_shift, shape) / omega**2
    alpha, beta = wavenumbers(omega, t, ei, m)
    return alpha, beta, ei


def assemble(conductor: Conductor, tension_n: float, positions_m, damper_nodes, damper_blocks,
             omega, loss_factor, support_stiffness=0.0, mass_shift=None):
    """Global dynamic stiffness ``(B, F, 2N, 2N)`` and segment stiffnesses ``(B, F, N-1, 4, 4)``.

    support_stiffness: rotational restraint at both supports, N m/rad (0 pinned, inf clamped).
    mass_shift: see :func:`conductor_wavenumbers` (N/m^2, broadcastable to ``(B, F)``).
    """
    positions_m = np.asarray(positions_m, dtype=float)
    omega = np.asarray(omega, dtype=float)
    b, n = positions_m.shape
    f = omega.shape[-1]
    alpha, beta, ei = conductor_wavenumbers(conductor, tension_n, omega, loss_factor, mass_shift)
    lengths = np.diff(positions_m, axis=-1)
    seg = segment_stiffness(lengths[:, None, :], alpha[..., None], beta[..., None], ei[..., None])
    seg = np.broadcast_to(seg, (b, f, n - 1, 4, 4))
    k = np.zeros((b, f, 2 * n, 2 * n), dtype=complex)
    for s in range(n - 1):
        k[:, :, 2 * s : 2 * s + 4, 2 * s : 2 * s + 4] += seg[:, :, s]
    nodes = np.asarray(damper_nodes, dtype=np.int64).reshape(b, -1)
    if nodes.shape[1]:
        blocks = np.broadcast_to(damper_blocks, (b, f) + np.shape(damper_blocks)[2:])
        rows = np.arange(b)
        for j in range(nodes.shape[1]):
            i = 2 * nodes[:, j]
            for p in (0, 1):
                for q in (0, 1):
                    k[rows, :, i + p, i + q] += blocks[:, :, j, p, q]
    for dof in constrained_dofs(n, support_stiffness):  # decouple: a unit diagonal
        k[..., dof, :] = 0.0
        k[..., :, dof] = 0.0
        k[..., dof, dof] = 1.0
    if 0.0 < support_stiffness < np.inf:
        k[..., 1, 1] += support_stiffness
        k[..., 2 * n - 1, 2 * n - 1] += support_stiffness
    return k, seg, (alpha, beta, ei, lengths)


def _chain_blocks(k, damper_nodes, damper_blocks, support_stiffness):
    """Node blocks of the chain system, decoupled at the held dofs (a unit diagonal, as in
    :func:`assemble`): diag ``(N, 2, 2, B, F)``, upper ``(N-1, 2, 2, B, F)`` (node i to i + 1;
    the lower blocks are their transposes) and the held ``(node, dof)`` pairs. k: the
    segments' six distinct stiffness entries, each ``(N-1, B, F)`` (:func:`segments`)."""
    d00, p01, d11, o00, m01, o11 = k
    n_seg, b, f = d00.shape
    n = n_seg + 1
    diag = np.zeros((n, 2, 2, b, f), dtype=complex)
    diag[:-1, 0, 0] += d00
    diag[1:, 0, 0] += d00
    diag[:-1, 1, 1] += d11
    diag[1:, 1, 1] += d11
    diag[:-1, 0, 1] -= p01
    diag[1:, 0, 1] += p01
    diag[:, 1, 0] = diag[:, 0, 1]
    upper = np.empty((n_seg, 2, 2, b, f), dtype=complex)
    upper[:, 0, 0], upper[:, 0, 1], upper[:, 1, 0], upper[:, 1, 1] = o00, m01, -m01, o11
    nodes = np.asarray(damper_nodes, dtype=np.int64).reshape(b, -1)
    if nodes.shape[1]:
        blocks = np.broadcast_to(damper_blocks, (b, f) + np.shape(damper_blocks)[-3:])
        rows = np.arange(b)
        for j in range(nodes.shape[1]):
            diag[nodes[:, j], :, :, rows] += np.moveaxis(blocks[:, :, j], 1, -1)
    held = [(0, 0), (n - 1, 0)] + ([(0, 1), (n - 1, 1)] if np.isinf(support_stiffness) else [])
    if 0.0 < support_stiffness < np.inf:
        diag[0, 1, 1] += support_stiffness
        diag[n - 1, 1, 1] += support_stiffness
    for node, c in held:
        diag[node, c, :] = 0.0
        diag[node, :, c] = 0.0
        diag[node, c, c] = 1.0
        if node < n - 1:
            upper[node, c, :] = 0.0
        if node > 0:
            upper[node - 1, :, c] = 0.0
    return diag, upper, held


def _eliminate(diag, upper, rhs=None):
    """Forward block elimination: per node the inverse Schur complement's entries, its
    determinant, and (with rhs ``(N, 2, B, F)``) the eliminated right-hand side."""
    n = diag.shape[0]
    inv, dets, y = [None] * n, [None] * n, [None] * n
    s00, s01, s10, s11 = diag[0, 0, 0], diag[0, 0, 1], diag[0, 1, 0], diag[0, 1, 1]
    if rhs is not None:
        y0, y1 = rhs[0, 0], rhs[0, 1]
    for i in range(n):
        if i:
            u = upper[i - 1]  # the lower block is its transpose (the system is symmetric)
            p00, p01, p10, p11 = inv[i - 1]
            m00 = u[0, 0] * p00 + u[1, 0] * p10  # m = U^T S^-1
            m01 = u[0, 0] * p01 + u[1, 0] * p11
            m10 = u[0, 1] * p00 + u[1, 1] * p10
            m11 = u[0, 1] * p01 + u[1, 1] * p11
            d = diag[i]
            s00 = d[0, 0] - (m00 * u[0, 0] + m01 * u[1, 0])
            s01 = d[0, 1] - (m00 * u[0, 1] + m01 * u[1, 1])
            s10 = d[1, 0] - (m10 * u[0, 0] + m11 * u[1, 0])
            s11 = d[1, 1] - (m10 * u[0, 1] + m11 * u[1, 1])
            if rhs is not None:
                q0, q1 = y[i - 1]
                y0 = rhs[i, 0] - (m00 * q0 + m01 * q1)
                y1 = rhs[i, 1] - (m10 * q0 + m11 * q1)
        det = s00 * s11 - s01 * s10
        r = 1.0 / det
        inv[i], dets[i] = (s11 * r, -s01 * r, -s10 * r, s00 * r), det
        if rhs is not None:
            y[i] = (y0, y1)
    return inv, dets, y


def chain_solve(k, damper_nodes, damper_blocks, load, support_stiffness=0.0):
    """Nodal solution ``(B, F, 2N)`` of the chain of segments, by block tridiagonal
    elimination with 2x2 node blocks: the same system as :func:`assemble` (supports, damper
    blocks), without forming it. k: the segments' six distinct stiffness entries, each
    ``(N-1, B, F)`` (:func:`segments`); load ``(B, F, 2N)`` (zero at the held dofs).
    Each 2x2 entry is a contiguous ``(B, F)`` array, so the elimination is a few dozen
    whole-array operations per node instead of a LAPACK call per tiny system."""
    b, f = k[0].shape[1:]
    diag, upper, held = _chain_blocks(k, damper_nodes, damper_blocks, support_stiffness)
    n = diag.shape[0]
    rhs = np.ascontiguousarray(np.moveaxis(load.reshape(b, f, n, 2), (2, 3), (0, 1)))
    for node, c in held:
        rhs[node, c] = 0.0
    inv, _, y = _eliminate(diag, upper, rhs)
    x = np.empty((b, f, n, 2), dtype=complex)
    x0 = x1 = None
    for i in range(n - 1, -1, -1):
        r0, r1 = y[i]
        if i < n - 1:
            u = upper[i]
            r0 = r0 - (u[0, 0] * x0 + u[0, 1] * x1)
            r1 = r1 - (u[1, 0] * x0 + u[1, 1] * x1)
        p00, p01, p10, p11 = inv[i]
        x0, x1 = p00 * r0 + p01 * r1, p10 * r0 + p11 * r1
        x[:, :, i, 0], x[:, :, i, 1] = x0, x1
    return x.reshape(b, f, 2 * n)


def chain_logdet(k, damper_nodes, damper_blocks, support_stiffness=0.0):
    """``(phase, log|det|)`` ``(B, F)`` of the chain system on its free dofs (the decoupled
    held dofs contribute 1): the product of the Schur complements' determinants."""
    diag, upper, _ = _chain_blocks(k, damper_nodes, damper_blocks, support_stiffness)
    _, dets, _ = _eliminate(diag, upper)
    phase, log_abs = 1.0 + 0j, 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        for d in dets:
            size = np.abs(d)
            phase = phase * np.where(size > 0, d / np.where(size > 0, size, 1.0), 0.0)
            log_abs = log_abs + np.log(size)
    return phase, log_abs


def constrained_dofs(n_nodes: int, support_stiffness=0.0) -> tuple[int, ...]:
    """Global dofs held at zero: both support displacements, and slopes when clamped."""
    dofs = (0, 2 * n_nodes - 2)
    return dofs + ((1, 2 * n_nodes - 1) if np.isinf(support_stiffness) else ())


def particular_displacement(conductor: Conductor, omega, load_n_per_m):
    """Constant particular solution ``-q / (m omega^2)`` (m) of a uniform load q (N/m)."""
    return -np.asarray(load_n_per_m) / (conductor.mass_per_length_kg_m * np.asarray(omega) ** 2)


@dataclass(frozen=True)
class BatchSolution:
    """Nodal solution of a batch and the quantities objectives are made of.

    nodal: ``(B, F, 2N)`` (w m, theta rad). particular: ``(B or 1, F)`` constant w_p, m.
    half: the segments' ``_half_quantities`` ``(N-1, B, F)`` from the solve, reused by the
    amplitude searches (None: recomputed).
    """

    nodal: np.ndarray
    seg: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    ei: np.ndarray
    lengths: np.ndarray
    particular: np.ndarray
    half: tuple | None = None

    def segment_half(self, s):
        """Segment s's ``_half_quantities`` (s an int), or None."""
        return None if self.half is None else tuple(h[s] for h in self.half)

    def segment_dofs(self, s):
        """Homogeneous nodal dofs ``(B, F, 4)`` of segment s (int or ``(B,)`` array)."""
        if np.ndim(s) == 0:
            d = self.nodal[..., 2 * int(s): 2 * int(s) + 4].copy()
            d[..., 0] -= self.particular
            d[..., 2] -= self.particular
            return d
        s = np.broadcast_to(np.asarray(s), (self.nodal.shape[0],))
        idx = 2 * s[:, None] + np.arange(4)[None, :]
        d = np.take_along_axis(self.nodal, idx[:, None, :].repeat(self.nodal.shape[1], 1), -1)
        d = d.copy()
        d[..., 0] -= self.particular
        d[..., 2] -= self.particular
        return d

    @property
    def support_slopes_rad(self):
        """``(B, F, 2)`` complex conductor slope w' at x = 0 and x = L (0 where clamped)."""
        return self.nodal[..., [1, self.nodal.shape[-1] - 1]]

    @property
    def support_curvatures_per_m(self):
        """``(B, F, 2)`` complex curvature w'' at x = 0 and x = L, from the end moments."""
        last = self.lengths.shape[1] - 1
        q0 = np.einsum("bfj,bfj->bf", self.seg[:, :, 0, 1, :], self.segment_dofs(0))
        ql = np.einsum("bfj,bfj->bf", self.seg[:, :, last, 3, :], self.segment_dofs(last))
        ei = np.broadcast_to(self.ei, q0.shape)
        return np.stack([-q0 / ei, ql / ei], axis=-1)

    @property
    def support_loop_slopes_rad(self):
        """``(B, F, 2)`` free-loop slope (rad, zero-to-peak) next to each support.

        Extracted exactly from the end slope and curvature (:func:`sbopt.physics.span_model.strain.
        loop_slope_rad`), so it means the same for pinned, clamped and elastic supports.
        """
        slope = self.support_slopes_rad * np.array([1.0, -1.0])  # into the span at each end
        return loop_slope_rad(slope, self.support_curvatures_per_m, self.alpha[..., None],
                              self.beta[..., None])

    def node_displacement(self, node):
        """``(B, F)`` complex displacement (m) at node (``(B,)`` indices)."""
        node = np.broadcast_to(np.asarray(node), (self.nodal.shape[0],))
        return self.nodal[np.arange(node.size), :, 2 * node]

    def node_curvature(self, node):
        """``(B, F)`` largest |w''| (1/m) of the two sides of an interior node (``(B,)``)."""
        node = np.broadcast_to(np.asarray(node), (self.nodal.shape[0],))
        rows = np.arange(node.size)
        left = self.seg[rows, :, node - 1]
        right = self.seg[rows, :, node]
        q_left = np.einsum("bfj,bfj->bf", left[..., 3, :], self.segment_dofs(node - 1))
        q_right = np.einsum("bfj,bfj->bf", right[..., 1, :], self.segment_dofs(node))
        ei = np.broadcast_to(self.ei, q_left.shape)
        return np.maximum(np.abs(q_left / ei), np.abs(q_right / ei))

    def segment_amplitudes_m(self, exact=True):
        """``(B, F, S)`` largest |w(x)| (m, zero-to-peak) in each segment, particular included."""
        wp = np.broadcast_to(self.particular, self.nodal.shape[:2])
        return np.stack([segment_max_abs(self.lengths[:, s, None], self.alpha, self.beta,
                                         self.segment_dofs(s), wp, exact, self.segment_half(s))
                         for s in range(self.lengths.shape[1])], axis=-1)

    def antinode_amplitude(self, exact=True, columns=None):
        """``(B, F)`` antinode amplitude y_max: the largest |w(x)| over the span, m.

        exact=False: a lower bound from the loops' touching points (see
        :func:`sbopt.physics.span_model.beam.segment_max_abs`), for locating peaks on a grid.
        columns: with exact, the frequency columns to make exact (default all); the others keep the
        lower bound.
        """
        if not exact or (columns is not None and len(columns) == 0):
            return self.segment_amplitudes_m(False).max(axis=-1)
        wp = np.broadcast_to(self.particular, self.nodal.shape[:2])
        n_seg = self.lengths.shape[1]
        if columns is None:
            return span_max_abs([self.lengths[:, s, None] for s in range(n_seg)], self.alpha,
                                self.beta, [self.segment_dofs(s) for s in range(n_seg)], wp,
                                [self.segment_half(s) for s in range(n_seg)])
        out = self.segment_amplitudes_m(False).max(axis=-1)
        cols = np.asarray(columns)
        pick = lambda a: np.broadcast_to(a, self.nodal.shape[:2])[:, cols]  # noqa: E731
        out[:, cols] = span_max_abs([self.lengths[:, s, None] for s in range(n_seg)],
                                    pick(self.alpha), pick(self.beta),
                                    [self.segment_dofs(s)[:, cols] for s in range(n_seg)],
                                    wp[:, cols])
        return out

    @property
    def antinode_amplitude_m(self):
        """``(B, F)`` antinode amplitude y_max (zero-to-peak): the true max of |w(x)|, m."""
        return self.antinode_amplitude(True)


def segments(conductor: Conductor, tension_n: float, positions_m, omega, loss_factor,
             mass_shift=None):
    """The segments' six distinct stiffness entries, each ``(N-1, B, F)``
    (:func:`sbopt.physics.span_model.beam.stiffness_from_half`), ``(alpha, beta, ei, lengths)``
    and the segments' ``_half_quantities`` ``(N-1, B, F)``."""
    positions_m = np.asarray(positions_m, dtype=float)
    b, n = positions_m.shape
    f = np.shape(omega)[-1]
    alpha, beta, ei = conductor_wavenumbers(conductor, tension_n, omega, loss_factor, mass_shift)
    lengths = np.diff(positions_m, axis=-1)
    al, be = alpha[None], beta[None]
    half = _half_quantities(lengths.T[:, :, None], al, be)
    k = tuple(np.broadcast_to(e, (n - 1, b, f))
              for e in stiffness_from_half(al, be, ei[None], half, distinct=True))
    return k, (alpha, beta, ei, lengths), half


def solve(conductor: Conductor, tension_n: float, positions_m, damper_nodes, damper_blocks,
          omega, loss_factor, point_loads=(), distributed_n_per_m=None,
          support_stiffness=0.0, mass_shift=None, nodal_load=None,
          method: str = "chain") -> BatchSolution:
    """Solve a batch for point loads and/or a uniform distributed load.

    support_stiffness: rotational restraint at both supports, N m/rad (0 pinned, inf clamped).
    point_loads: sequence of ``(node, amplitude_n)``, node ``(B,)`` indices or int, amplitude
    broadcastable to ``(B or 1, F)`` (N). distributed_n_per_m: broadcastable to omega, N/m.
    mass_shift: see :func:`conductor_wavenumbers`. nodal_load: optional ``(B, F, 2N)`` generalised
    nodal forces (N, N m) added to the load vector (zero at held dofs). method: "chain" (block
    tridiagonal elimination, :func:`chain_solve`) or "dense" (the assembled matrix and LAPACK:
    the reference the chain is tested against).
    """
    if distributed_n_per_m is not None and mass_shift is not None:
        raise ValueError("a distributed load with a mass shift is not supported")
    if method not in ("chain", "dense"):
        raise ValueError(f'method must be "chain" or "dense", got {method!r}')
    if method == "dense":
        k, seg, (alpha, beta, ei, lengths) = assemble(
            conductor, tension_n, positions_m, damper_nodes, damper_blocks, omega, loss_factor,
            support_stiffness, mass_shift)
    else:
        k_lead, (alpha, beta, ei, lengths), half = segments(
            conductor, tension_n, positions_m, omega, loss_factor, mass_shift)
        seg = np.moveaxis(full_from_distinct(k_lead), 0, 2)  # (B, F, S, 4, 4)
    b, f, n = seg.shape[0], seg.shape[1], 2 * (seg.shape[2] + 1)
    load = np.zeros((b, f, n), dtype=complex)
    rows = np.arange(b)
    if nodal_load is not None:
        load += nodal_load
    for node, amp in point_loads:
        node = np.broadcast_to(np.asarray(node), (b,))
        load[rows, :, 2 * node] += np.broadcast_to(amp, (b, f))
    wp = np.zeros((1, 1))
    if distributed_n_per_m is not None:
        wp = particular_displacement(conductor, omega, distributed_n_per_m)
        dp_col = np.zeros((4,))
        dp_col[[0, 2]] = 1.0
        for s in range(seg.shape[2]):
            load[..., 2 * s : 2 * s + 4] += (seg[:, :, s] @ dp_col) * wp[..., None]
        for dof in constrained_dofs(n // 2, support_stiffness):
            load[..., dof] = 0.0  # the supports take their share
    if method == "dense":
        nodal = np.linalg.solve(k, load[..., None])[..., 0]
    else:
        nodal = chain_solve(k_lead, damper_nodes, damper_blocks, load, support_stiffness)
    return BatchSolution(nodal, seg, alpha, beta, ei, lengths, np.broadcast_to(wp, (b, f)),
                         half if method == "chain" else None)


@dataclass(frozen=True)
class GridSolution(BatchSolution):
    """A batch solved by the compiled grid pass (:func:`solve_grid`): the nodal solution, the
    end curvatures and the antinode amplitude (its lower bound, exact in the columns the pass
    was asked for), without the segment matrices (so no field quantities: those need
    :func:`solve`)."""

    end_curvature: np.ndarray | None = None
    fast_amplitude: np.ndarray | None = None
    crest: np.ndarray | None = None  # (B, F, S, 2) the loops' |C+|, |C-| (scaled), if asked
    crest_shift: np.ndarray | None = None  # (B, F, S) their scaling shift
    loop_slope: np.ndarray | None = None  # (B, F, 2) rad, the free-loop slopes, if computed
    exact_mask: np.ndarray | None = None  # (F,) the columns whose amplitude is exact, if any

    @property
    def support_curvatures_per_m(self):
        return self.end_curvature

    @property
    def support_loop_slopes_rad(self):
        if self.loop_slope is None:
            return super().support_loop_slopes_rad
        return self.loop_slope

    def antinode_amplitude(self, exact=True, columns=None):
        if self.fast_amplitude is None:
            raise ValueError("this grid pass was run with amplitude=False")
        f = self.fast_amplitude.shape[1]
        want = _column_mask(f, exact, columns)
        have = np.zeros(f, bool) if self.exact_mask is None else self.exact_mask
        if not np.array_equal(want, have):
            raise ValueError("this grid pass gave exact amplitudes in other columns (else the "
                             "lower bound): run solve_grid with the columns wanted exact, or "
                             "batch.solve")
        return self.fast_amplitude


def _column_mask(n_columns, exact, columns):
    """``(F,)`` bool: the columns whose amplitude is exact (all with exact and no columns)."""
    mask = np.zeros(n_columns, bool)
    if exact:
        mask[slice(None) if columns is None else np.asarray(columns, dtype=np.int64)] = True
    return mask


def solve_grid(conductor: Conductor, tension_n: float, positions_m, damper_nodes, damper_blocks,
               omega, loss_factor, point_loads=(), support_stiffness=0.0, mass_shift=None,
               nodal_load=None, amplitude=True, envelope=False, exact=False,
               exact_columns=None, damper_variant=None) -> GridSolution:
    """:func:`solve` for point and nodal loads (no distributed load), by the compiled
    per-point loop of :mod:`sbopt.physics.kernels.grid_pass`: what a frequency grid needs (nodal
    solution, end curvatures, the amplitude's lower bound), several times faster than the
    array code. point_loads: ``(node, amplitude_n)`` pairs with scalar amplitudes (N).
    amplitude=False: no amplitude (asking the solution for one then raises), for a grid whose
    quantities are slopes and curvatures only: the amplitude's search costs more than the
    solve. envelope=True: also the loops' envelope per segment (``crest``, ``crest_shift``,
    for :func:`sbopt.physics.wind.ebm_coupled.loop_envelope`). exact (with the amplitude): the
    exact antinode amplitude (the largest |w(x)|, as :meth:`BatchSolution.antinode_amplitude`)
    in exact_columns (default all), the lower bound elsewhere. damper_variant ``(B, nd)``:
    each damper's index along damper_blocks' third axis (default its own, damper_blocks
    ``(B or 1, F, nd, 2, 2)``), so a batch passes its few dampers' blocks ungathered."""
    from sbopt.physics.kernels.grid_pass import grid_pass

    positions_m = np.asarray(positions_m, dtype=float)
    b, n = positions_m.shape
    alpha, beta, ei = conductor_wavenumbers(conductor, tension_n, omega, loss_factor,
                                            mass_shift)
    load = _grid_load(b, n, point_loads, nodal_load)
    lengths = np.diff(positions_m, axis=-1)
    mask = _column_mask(alpha.shape[-1], exact and amplitude, exact_columns)
    out = grid_pass(lengths, alpha, beta, ei, damper_nodes, damper_blocks, load,
                    support_stiffness, amplitude, envelope, np.flatnonzero(mask),
                    damper_variant=damper_variant)
    nodal, curv, famp, loop = out[:4]
    crest, crest_shift = out[4:] if envelope else (None, None)
    return GridSolution(nodal, None, alpha, beta, ei, lengths, np.zeros((1, 1)), None, curv,
                        famp if amplitude else None, crest, crest_shift, loop,
                        mask if mask.any() else None)


def _grid_load(b, n, point_loads, nodal_load=None):
    """The compiled passes' load ``(B or 1, F or 1, 2N)`` from point loads (scalar N) and an
    optional nodal load."""
    if nodal_load is not None:
        load = np.array(np.broadcast_to(nodal_load, np.shape(nodal_load)[:-1] + (2 * n,)),
                        dtype=complex)
    else:
        load = np.zeros((b if point_loads else 1, 1, 2 * n), dtype=complex)
    rows = np.arange(b)
    for node, amp in point_loads:
        if np.ndim(amp):
            raise ValueError("the grid pass takes point loads with scalar amplitudes")
        if load.shape[0] == 1 and b > 1:
            load = np.repeat(load, b, axis=0)
        load[rows, :, 2 * np.broadcast_to(np.asarray(node), (b,))] += amp
    return load


def power_law_in_amplitude(law, frequency_hz, tension_n):
    """``(ln K(f), exponent)`` when the law's damping ratio is ``K(f) Y^exponent`` in the
    peak-to-peak amplitude Y = 2 A / D (as the thesis's Eq 2.8 and every P/L = k y^l f^m / T^n
    law are), checked at three amplitudes; None otherwise."""
    f = np.ravel(frequency_hz)
    k = np.asarray(law.damping_ratio(f, np.ones(f.shape), tension_n), dtype=float)
    if not np.all(np.isfinite(k) & (k > 0)):
        return None
    ratio = np.asarray(law.damping_ratio(f, np.full(f.shape, np.e), tension_n)) / k
    exponent = float(np.log(ratio[0]))
    check = np.asarray(law.damping_ratio(f, np.full(f.shape, 0.01), tension_n))
    if not (np.allclose(np.log(ratio), exponent, rtol=0, atol=1e-12)
            and np.allclose(check, k * 0.01**exponent, rtol=1e-10, atol=0)):
        return None
    return np.log(k), exponent


def fixed_point_outputs(conductor: Conductor, tension_n: float, positions_m, damper_nodes,
                        damper_blocks, frequency_hz, law, zeta0, point_loads=(),
                        support_stiffness=0.0, tol=1e-10, max_iter=60, exact=False,
                        damper_variant=None):
    """The compiled passes' raw outputs for :func:`solve_grid_fixed_point` (a dict, with
    ``iterations`` -1 where a point did not converge), or None where they do not apply."""
    from sbopt.physics.kernels.fixed_point import fixed_point_exact_pass, fixed_point_pass

    f = np.asarray(frequency_hz, dtype=float)
    if f.ndim != 2 or (f.shape[0] != 1 and not exact):
        return None
    pl = power_law_in_amplitude(law, f, tension_n)
    if pl is None:
        return None
    positions_m = np.asarray(positions_m, dtype=float)
    b, n = positions_m.shape
    args = (conductor.bending_stiffness_n_m2, conductor.mass_per_length_kg_m)
    load = _grid_load(b, n, point_loads)
    if exact:
        return fixed_point_exact_pass(np.diff(positions_m, axis=-1), 2 * np.pi * f, tension_n,
                                      *args, pl[0].reshape(f.shape), pl[1],
                                      conductor.diameter_m, np.log(zeta0), damper_nodes,
                                      damper_blocks, load, support_stiffness, tol, max_iter,
                                      damper_variant=damper_variant)
    return fixed_point_pass(np.diff(positions_m, axis=-1), 2 * np.pi * f[0], tension_n, *args,
                            pl[0], pl[1], conductor.diameter_m, np.log(zeta0), damper_nodes,
                            damper_blocks, load, support_stiffness, tol, max_iter,
                            damper_variant=damper_variant)


def solve_grid_fixed_point(conductor: Conductor, tension_n: float, positions_m, damper_nodes,
                           damper_blocks, frequency_hz, law, zeta0, point_loads=(),
                           support_stiffness=0.0, tol=1e-10, max_iter=60, exact=False,
                           damper_variant=None):
    """The amplitude-dependent self-damping fixed point per layout and frequency, compiled:
    ``(GridSolution, amplitude m)``, or None when the law is not a power law in amplitude.
    exact=False (:func:`sbopt.physics.kernels.fixed_point.fixed_point_pass`): on the amplitude's
    lower bound, frequency_hz ``(1, F)`` shared by the batch, ascending. exact=True
    (:func:`sbopt.physics.kernels.fixed_point.fixed_point_exact_pass`): on the exact antinode
    amplitude, frequency_hz ``(B or 1, F)`` per layout, damper_blocks at those frequencies.
    zeta0 ``(B or 1, F)`` the start. damper_variant: as :func:`solve_grid`. Raises
    FloatingPointError where a point does not converge."""
    out = fixed_point_outputs(conductor, tension_n, positions_m, damper_nodes, damper_blocks,
                              frequency_hz, law, zeta0, point_loads, support_stiffness, tol,
                              max_iter, exact, damper_variant)
    if out is None:
        return None
    if np.any(out["iterations"] < 0):
        raise FloatingPointError("self-damping fixed point did not converge")
    lengths = np.diff(np.asarray(positions_m, dtype=float), axis=-1)
    sol = GridSolution(out["nodal"], None, out["alpha"], out["beta"], out["ei"], lengths,
                       np.zeros((1, 1)), None, out["curv"], out["famp"], loop_slope=out["loop"],
                       exact_mask=np.ones(out["famp"].shape[1], bool) if exact else None)
    return sol, out["famp"]
