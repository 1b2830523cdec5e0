"""The coupled EBM's characteristic function, compiled: the log-determinant of the span's
dynamic stiffness at complex mass shifts (:func:`logdet_pass`), the secant iteration to its
roots (:func:`newton_pass`) and the starting points of that iteration (:func:`start_pass`),
as :mod:`sbopt.physics.wind.ebm_coupled` uses them. Compiled by numba (cached on disk).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import _FAST, _NUMPY, _abs2, _cabs, recip, sincos
from sbopt.physics.kernels.chain_point import _held, _schur, _segment, _wavenumbers

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52", "chain_point.py": "e0cec4cc440ecac5"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails
until these are updated, and updating them changes this file, which invalidates its cache."""

_LN2 = math.log(2.0)

__all__ = ["logdet_pass", "newton_pass", "start_pass"]


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _rescaled(z, log_scale):
    """z brought back to magnitude ~1 by a power of 2 when it leaves [1e-100, 1e100], its log
    added to log_scale: (z, log_scale) with the same z exp(log_scale)."""
    size = abs(z.real) + abs(z.imag)
    if 1e-100 < size < 1e100:
        return z, log_scale
    _, e = math.frexp(size)
    return z * math.ldexp(1.0, -e), log_scale + e * _LN2


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _logdet_row(lengths, r, omega_r, mu_r, tension, bending, mass, nodes, blocks, support):
    """The characteristic function ``(phase, log|.|)`` of row r at the mass shift mu_r
    (:func:`_det_row`)."""
    prod, log_abs, singular = _det_row(lengths, r, omega_r, mu_r, tension, bending, mass,
                                       nodes, blocks, support)
    size = math.sqrt(_abs2(prod))
    phase = 0j if singular else prod * (1.0 / size)
    return phase, -math.inf if singular else log_abs + math.log(size)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _det_row(lengths, r, omega_r, mu_r, tension, bending, mass, nodes, blocks, support):
    """The characteristic function of row r at the mass shift mu_r as ``(z, s, singular)``,
    its value z exp(s) (z kept near magnitude 1 by powers of 2, s real), singular where a
    Schur complement's determinant is 0.

    The same segments (:func:`_segment`) and block elimination as :func:`_point`, streamed:
    each node's block is assembled, constrained and eliminated as soon as its segments are
    known, in local variables (work arrays cost this, the coupled EBM's largest cost, 15 %).
    Held to the array reference by tests/physics/span_model/test_batch.py."""
    n_seg = lengths.shape[1]
    n = n_seg + 1
    nd = nodes.shape[1]
    clamped = math.isinf(support)
    elastic = (support > 0.0) and not clamped
    eib = complex(bending, 0.0)
    # the wavenumbers with the mass shift mu: (m omega^2 + mu) in the field equation
    al, be = _wavenumbers(complex(tension, 0.0), eib, mass * omega_r ** 2 + mu_r)
    ab = al * be
    k2 = al * al + be * be
    # the product of the factors, kept in range by powers of 2 (one log and one phase at the end)
    prod = 1.0 + 0j
    log_abs = 0.0
    r00 = r01 = r11 = 0j  # the previous segment's block at its right-hand node
    u00 = u01 = u10 = u11 = 0j  # its coupling block (left node, right node)
    q00 = q01 = q10 = q11 = 0j  # the inverse of the previous node's Schur complement
    singular = False  # (a flag, not an early return: one exit keeps the arrays unrefcounted)
    for i in range(n):
        a00, a01, a11 = r00, r01, r11
        v00 = v01 = v10 = v11 = 0j
        if i < n_seg:  # segment i, between nodes i and i + 1
            (d00, p01, d11, v00, m01, v11, _, _, _, _, _, _, shift,
             pf) = _segment(al, be, ab, k2, eib, 0.5 * lengths[r, i])
            v01, v10 = m01, -m01
            a00, a01, a11 = a00 + d00, a01 - p01, a11 + d11
            r00, r01, r11 = d00, p01, d11
            # the clamped-clamped functions cancel the segment's poles
            prod, log_abs = _rescaled(prod * pf, log_abs + 2.0 * shift)
        a10 = a01
        for j in range(nd):
            if nodes[r, j] == i:
                a00 += blocks[r, j, 0, 0]
                a01 += blocks[r, j, 0, 1]
                a10 += blocks[r, j, 1, 0]
                a11 += blocks[r, j, 1, 1]
        if i == 0 or i == n - 1:
            (a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10,
             v11) = _held(a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10, v11, i > 0,
                          elastic, clamped, support)
        # The end nodes' held rows and columns are zeros and ones (_held): the terms of the
        # elimination they take out are written out below, the same values as _schur's.
        if i == 0:  # a = [[1, 0], [0, a11]] (a11 = 1 if clamped)
            det = a11
            rr = recip(det)
            q00, q01, q10, q11 = 0j, 0j, 0j, rr  # (q00 = 1 only ever multiplies u00 = u01 = 0)
        elif i == n - 1:  # u00 = u10 = 0 and a = [[1, 0], [0, a11]]: only s11 is not 0 or 1
            if clamped:
                det = a11
            else:
                m10 = u01 * q00 + u11 * q10
                m11 = u01 * q01 + u11 * q11
                det = a11 - (m10 * u01 + m11 * u11)
        else:
            if i == 1:  # after the left end: u00 = u01 = 0, q01 = q10 = 0
                m01, m11 = u10 * q11, u11 * q11
                s00, s01 = a00 - m01 * u10, a01 - m01 * u11
                s10, s11 = a10 - m11 * u10, a11 - m11 * u11
            else:
                s00, s01, s10, s11 = _schur(a00, a01, a10, a11, u00, u01, u10, u11, q00, q01,
                                            q10, q11)[:4]
            det = s00 * s11 - s01 * s10
            rr = recip(det)
            q00, q01, q10, q11 = s11 * rr, -s01 * rr, -s10 * rr, s00 * rr
        singular = singular or det == 0.0
        prod, log_abs = _rescaled(prod * det, log_abs)
        u00, u01, u10, u11 = v00, v01, v10, v11
    return prod, log_abs, singular


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _logdet_pass(lengths, omega, mu, tension, bending, mass, nodes, blocks, support,
                 phase_out, log_out):
    for r in range(lengths.shape[0]):
        phase_out[r], log_out[r] = _logdet_row(lengths, r, omega[r], mu[r], tension, bending,
                                               mass, nodes, blocks, support)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _finite(z):
    return math.isfinite(z.real) and math.isfinite(z.imag)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _newton_pass(lengths, omega, mu0, scale, cap, tension, bending, mass, nodes, blocks,
                 support, rtol, max_iter, mu_out, ok_out, it_out):
    for r in range(lengths.shape[0]):
        mu = mu0[r]
        prev_mu = mu + 1e-7 * scale[r]  # a forward difference for the first step
        prev_z, prev_s, _ = _det_row(lengths, r, omega[r], prev_mu, tension, bending, mass,
                                     nodes, blocks, support)
        done = False
        it = 0
        while it < max_iter and not done:  # (no break: see _logdet_row)
            it += 1
            z, s_here, at_root = _det_row(lengths, r, omega[r], mu, tension, bending, mass,
                                          nodes, blocks, support)  # at_root: F = 0 exactly
            # F(mu) / F(mu_prev) from the scaled values and their scales (NaN where F(mu_prev)
            # was 0, which ends the iteration as the step's finiteness check does)
            ratio = z * recip(prev_z) * math.exp(s_here - prev_s)
            step = -(mu - prev_mu) * ratio * recip(ratio - 1.0)
            size = _cabs(step)
            if size > cap[r]:
                step = step * (cap[r] / size)
            if at_root or not _finite(step):
                step = 0j
            prev_mu, prev_z, prev_s = mu, z, s_here
            mu = mu + step
            if at_root or _cabs(step) <= rtol * scale[r] or not _finite(ratio):
                done = True
        mu_out[r] = mu
        ok_out[r] = done and _finite(mu)
        it_out[r] = it


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _start_pass(n_mode, rows_b, rows_f, positions, nodes, blocks, omega, spacing, tension,
                bending, mass, out):
    n_pos = positions.shape[1]
    for k in range(n_mode.shape[0]):
        b, f = rows_b[k], rows_f[k]
        bw = b if omega.shape[0] > 1 else 0
        bb = b if blocks.shape[0] > 1 else 0
        length = positions[b, n_pos - 1]
        a = n_mode[k] * math.pi / length
        w = omega[bw, f]
        mu0 = bending * a ** 4 + tension * a ** 2 - mass * w ** 2
        d = 0j
        for j in range(nodes.shape[1]):
            sn, cs = sincos(a * positions[b, nodes[b, j]])
            v0, v1 = sn, a * cs
            d += (v0 * (blocks[bb, f, j, 0, 0] * v0 + blocks[bb, f, j, 0, 1] * v1)
                  + v1 * (blocks[bb, f, j, 1, 0] * v0 + blocks[bb, f, j, 1, 1] * v1))
        d = d * (1.0 / (0.5 * length))
        cap = 0.5 * spacing[b, f]
        size = _cabs(d)
        if size > cap:
            d = d * (cap / max(size, 1e-300))
        out[k] = mu0 + d


def start_pass(n_mode, rows_b, rows_f, positions_m, damper_nodes, damper_blocks, omega,
               spacing, tension_n, bending_stiffness_n_m2, mass_per_length_kg_m):
    """The coupled EBM's secant starts (:func:`sbopt.physics.wind.resonant_shapes.coupled_shapes`,
    the same formula): bare pinned mode n_mode ``(R,)`` of layout rows_b at frequency column
    rows_f, its mass shift ``EI a^4 + T a^2 - m omega^2`` (N/m^2) moved by the dampers to
    first order, ``sum v^T D v / (L / 2)``, capped at half the spacing. positions_m ``(B,
    N)``; damper_nodes ``(B, nd)``; damper_blocks ``(B or 1, F, nd, 2, 2)``; omega ``(B or
    1, F)`` rad/s; spacing ``(B, F)`` N/m^2."""
    blocks = np.asarray(damper_blocks)
    if blocks.shape[0] > 1 and blocks.strides[0] == 0:  # one frequency grid's, broadcast
        blocks = blocks[:1]
    omega = np.asarray(omega, dtype=np.float64)
    if omega.shape[0] > 1 and omega.strides[0] == 0:
        omega = omega[:1]
    out = np.empty(np.shape(n_mode)[0], np.complex128)
    _start_pass(np.ascontiguousarray(n_mode, dtype=np.float64),
                np.ascontiguousarray(rows_b, dtype=np.int64),
                np.ascontiguousarray(rows_f, dtype=np.int64),
                np.ascontiguousarray(positions_m, dtype=np.float64),
                np.ascontiguousarray(damper_nodes, dtype=np.int64),
                np.ascontiguousarray(blocks, dtype=np.complex128), np.ascontiguousarray(omega),
                np.ascontiguousarray(spacing, dtype=np.float64), float(tension_n),
                float(bending_stiffness_n_m2), float(mass_per_length_kg_m), out)
    return out


def logdet_pass(lengths_m, omega, mass_shift, tension_n, bending_stiffness_n_m2,
                mass_per_length_kg_m, damper_nodes, damper_blocks, support_stiffness):
    """The coupled EBM's characteristic function per row, ``(phase, log|.|)`` ``(M,)``: the
    determinant of the chain on its free dofs times every segment's clamped-clamped functions
    and scaling (:func:`sbopt.physics.wind.resonant_shapes._characteristic`), undamped conductor
    with the row's mass shift. lengths_m ``(M, S)``; omega ``(M,)`` rad/s; mass_shift ``(M,)``
    N/m^2 (complex); damper_nodes ``(M, nd)``; damper_blocks ``(M, nd, 2, 2)``;
    support_stiffness N m/rad."""
    lengths = np.ascontiguousarray(lengths_m, dtype=np.float64)
    m = lengths.shape[0]
    nodes = np.ascontiguousarray(np.asarray(damper_nodes, dtype=np.int64).reshape(m, -1))
    blocks = np.ascontiguousarray(np.asarray(damper_blocks).reshape(m, -1, 2, 2),
                                  dtype=np.complex128)
    phase = np.empty(m, np.complex128)
    log_abs = np.empty(m, np.float64)
    _logdet_pass(lengths, np.ascontiguousarray(np.broadcast_to(omega, (m,)), dtype=np.float64),
                 np.ascontiguousarray(np.broadcast_to(mass_shift, (m,)), dtype=np.complex128),
                 float(tension_n), float(bending_stiffness_n_m2), float(mass_per_length_kg_m),
                 nodes, blocks, float(support_stiffness), phase, log_abs)
    return phase, log_abs


def newton_pass(lengths_m, omega, mu0, scale, cap, tension_n, bending_stiffness_n_m2,
                mass_per_length_kg_m, damper_nodes, damper_blocks, support_stiffness, rtol,
                max_iterations):
    """The coupled EBM's secant iteration for the resonant mass shift, per row on its own
    (:func:`sbopt.physics.wind.resonant_shapes._newton`, same steps): mu ``(M,)``, converged
    ``(M,)``
    and the iterations per row. lengths_m ``(M, S)``; omega, mu0, scale, cap ``(M,)``."""
    lengths = np.ascontiguousarray(lengths_m, dtype=np.float64)
    m = lengths.shape[0]
    real = lambda a: np.ascontiguousarray(np.broadcast_to(a, (m,)), dtype=np.float64)  # noqa
    nodes = np.ascontiguousarray(np.asarray(damper_nodes, dtype=np.int64).reshape(m, -1))
    blocks = np.ascontiguousarray(np.asarray(damper_blocks).reshape(m, -1, 2, 2),
                                  dtype=np.complex128)
    mu = np.empty(m, np.complex128)
    ok = np.empty(m, np.bool_)
    it = np.empty(m, np.int64)
    _newton_pass(lengths, real(omega),
                 np.ascontiguousarray(np.broadcast_to(mu0, (m,)), dtype=np.complex128),
                 real(scale), real(cap), float(tension_n), float(bending_stiffness_n_m2),
                 float(mass_per_length_kg_m), nodes, blocks, float(support_stiffness),
                 float(rtol), int(max_iterations), mu, ok, it)
    return mu, ok, it
