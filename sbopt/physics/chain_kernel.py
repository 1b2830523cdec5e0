"""Compiled grid pass of the exact span model: one loop over layouts and frequencies that does,
per point, what :func:`sbopt.physics.batch.solve` and the fast amplitude bound of
:func:`sbopt.physics.beam.segment_max_abs` do with whole arrays: each segment's exact dynamic
stiffness (:func:`sbopt.physics.beam.stiffness_from_half`), the block tridiagonal elimination
of the chain (:func:`sbopt.physics.batch.chain_solve`), the end curvatures and the antinode
amplitude's lower bound. Same formulas, no temporaries: the placement evaluator's frequency
grid is bound by this loop. Compiled by numba (cached on disk after the first call).

Also here, the same way: :func:`fixed_point_pass`, amplitude-dependent self-damping point by
point (:func:`sbopt.physics.batch.solve_grid_fixed_point`); :func:`logdet_pass` and
:func:`newton_pass`, the coupled EBM's characteristic function and its secant iteration
(:mod:`sbopt.physics.ebm_coupled`); :func:`field_points`, the field at the exact amplitude
search's points (:func:`sbopt.physics.beam._field_xi`), and :func:`search_points`, that
search's sampled maxima and their Newton polish (:func:`sbopt.physics.beam._search_array`).

Scope: nodal loads (no distributed load). The array code stays the reference, and
tests/physics/test_batch.py holds the two together (objectives to 1e-9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernel_math import _FAST, _NUMPY, atan2, cexp, csqrt, recip, sincos

_INLINED_SOURCES = {"kernel_math.py": "e300eb9f6dcb9914"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/test_kernel_math.py fails until
these are updated, and updating them changes this file, which invalidates its cache."""

_LN2 = math.log(2.0)

__all__ = ["wavenumber_pass", "grid_pass", "fixed_point_pass", "logdet_pass", "newton_pass",
           "start_pass", "field_points", "search_points"]


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _abs2(z):
    return z.real * z.real + z.imag * z.imag


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _cabs(z):
    """|z| as sqrt(Re^2 + Im^2): the C library's hypot (numba's abs) costs several times more,
    and no magnitude here comes near overflow."""
    return math.sqrt(_abs2(z))


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _work(n_seg):
    """The grid pass's work arrays: per node (inverse Schur complement q00 q01 q10 q11, the
    coupling block to the next node u00 u01 u10 u11, the eliminated load y0 y1, the solution
    x0 x1); per segment (scaled sin, cos, tanh(beta c), 1/ds, 1/da, exp(-2 beta c), then for
    the amplitude bound exp(i arg) of the larger of C+ and C-, b+, b-, 1 / (1 + exp(-2 beta
    c)), then the field coefficients a_s, b_s, a_a, b_a of
    :func:`sbopt.physics.beam._coefficients`); per segment (the circular part's scaling shift,
    its |C+|, |C-| scaled, the touching points' phase xi0 m); per touching point (its upper
    bound, position, circular envelope, segment, side: 0 nearest the left end, 1 the
    right)."""
    return (np.empty((n_seg + 1, 12), np.complex128), np.empty((n_seg, 14), np.complex128),
            np.empty((n_seg, 4), np.float64), np.empty((2 * n_seg, 5), np.float64))


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _wavenumbers(t, ei, mw2):
    """alpha, beta (1/m) of ``EI w^(4) - T w" - mw2 w = 0`` (as beam.wavenumbers)."""
    alpha2 = 2.0 * mw2 * recip(t + csqrt(t * t + 4.0 * ei * mw2))
    return csqrt(alpha2), csqrt(alpha2 + t * recip(ei))


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _wavenumber_pass(omega, eta, shift, tension, bending, mass, alpha, beta, ei):
    for k in range(omega.shape[0]):
        loss = complex(1.0, eta[k])
        eic = bending * loss
        alpha[k], beta[k] = _wavenumbers(tension * loss, eic,
                                         mass * omega[k] * omega[k] + shift[k])
        ei[k] = eic


def wavenumber_pass(omega, loss_factor, mass_shift, tension_n, bending_stiffness_n_m2,
                    mass_per_length_kg_m):
    """alpha, beta (1/m) and the complex EI (N m^2) of the conductor, element by element
    (:func:`sbopt.physics.batch.conductor_wavenumbers`): omega rad/s, loss_factor eta (on T
    and EI) and mass_shift (N/m^2, complex, added to m omega^2), all of one shape."""
    w = np.ascontiguousarray(omega, dtype=np.float64)
    shape = w.shape
    out = [np.empty(w.size, np.complex128) for _ in range(3)]
    _wavenumber_pass(w.ravel(), np.ascontiguousarray(loss_factor, dtype=np.float64).ravel(),
                     np.ascontiguousarray(mass_shift, dtype=np.complex128).ravel(),
                     float(tension_n), float(bending_stiffness_n_m2),
                     float(mass_per_length_kg_m), *out)
    return tuple(a.reshape(shape) for a in out)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _loop_slope(slope, curvature, al, be):
    """Free-loop slope (rad, zero-to-peak) next to a span end from w' (into the span) and w''
    there, as :func:`sbopt.physics.strain.loop_slope_rad`."""
    b = curvature * recip(al * al + be * be)
    p = slope + b * be
    q = b * al
    return math.sqrt(0.5 * (_abs2(p) + _abs2(q) + math.sqrt(_abs2(p * p + q * q))))


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _held(a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10, v11, has_left, elastic,
          clamped, support):
    """An end node's block a, its coupling from the left u and to the right v, with the
    support's rotational spring (if elastic) and w held (and theta if clamped): a unit
    diagonal, decoupled (as the array code)."""
    if elastic:
        a11 += support
    a00, a01, a10 = 1.0 + 0j, 0j, 0j
    v00 = v01 = 0j
    if has_left:
        u00 = u10 = 0j
    if clamped:
        a11 = 1.0 + 0j
        v10 = v11 = 0j
        if has_left:
            u01 = u11 = 0j
    return a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10, v11


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _schur(a00, a01, a10, a11, u00, u01, u10, u11, q00, q01, q10, q11):
    """A node's Schur complement ``a - u^T q u`` after the previous node's elimination (q the
    inverse of its complement, u the coupling between the two; the lower block is the
    transpose of the upper one), and the multiplier ``m = u^T q``."""
    m00 = u00 * q00 + u10 * q10
    m01 = u00 * q01 + u10 * q11
    m10 = u01 * q00 + u11 * q10
    m11 = u01 * q01 + u11 * q11
    return (a00 - (m00 * u00 + m01 * u10), a01 - (m00 * u01 + m01 * u11),
            a10 - (m10 * u00 + m11 * u10), a11 - (m10 * u01 + m11 * u11), m00, m01, m10, m11)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _segment(al, be, ab, k2, eib, c):
    """One segment of half length c (m): its exact dynamic stiffness as the six distinct
    entries (:func:`sbopt.physics.beam.stiffness_from_half`, ``distinct=True``) d00, p01, d11,
    o00, m01, o11, and its half quantities sin, cos (scaled by exp(-shift)), tanh(beta c),
    1/ds, 1/da, exp(-2 beta c), shift and the clamped-clamped product ds da."""
    zr, zi = al.real * c, al.imag * c
    shift = abs(zi)
    # exp(+-i z - shift): one sincos and one real exponential (the other is 1)
    sz, cz = sincos(zr)
    g = math.exp(-2.0 * shift)
    g1, g2 = (g, 1.0) if zi > 0 else (1.0, g)  # |exp(i z)|, |exp(-i z)| scaled
    e1 = complex(g1 * cz, g1 * sz)
    e2 = complex(g2 * cz, -g2 * sz)
    sh = (e1 - e2) * -0.5j
    ch = (e1 + e2) * 0.5
    if be.real * c > 373.0:  # exp(-2 beta c) is 0 in double precision: no sincos for it
        e, ep1, em1 = 0j, 1.0 + 0j, 1.0 + 0j
    else:
        e = cexp(-2.0 * be * c)
        ep1, em1 = 1.0 + e, 1.0 - e
    # ds, da times 1 + e (tanh(beta c) = (1 - e) / (1 + e)), and one reciprocal for the three
    # divisions (by 1 + e, ds, da)
    dsp = be * em1 * ch + al * ep1 * sh
    dap = be * ep1 * sh - al * em1 * ch
    pp = dsp * dap
    rr = recip(pp * ep1)
    inv1 = pp * rr  # 1 / (1 + e)
    t = em1 * inv1
    ep2 = ep1 * ep1
    ids, ida = ep2 * dap * rr, ep2 * dsp * rr
    ds, da = dsp * inv1, dap * inv1
    eis = eib * ids
    eia = eib * ida
    ts = t * sh
    ss00 = -eis * ab * ts * k2
    ss01 = eis * ab * da
    ss11 = eis * ch * k2
    sa00 = eia * ab * ch * k2
    sa01 = -eia * ab * ds
    sa11 = eia * ts * k2
    return (0.5 * (ss00 + sa00), 0.5 * (ss01 + sa01), 0.5 * (ss11 + sa11),
            0.5 * (ss00 - sa00), 0.5 * (ss01 - sa01), 0.5 * (sa11 - ss11),
            sh, ch, t, ids, ida, e, shift, ds * da)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _solve_point(lengths, b, al, be, eib, nodes, var, blocks, bb, f, load, bl, fl, support,
                 nw, sw, sf):
    """One layout b at one frequency f: fills the work arrays (:func:`_work`; the nodal
    solution in nw[:, 10:12]) and returns the end curvatures (1/m). Each node is assembled,
    constrained and eliminated as soon as its segments are known, in local variables, as
    :func:`_logdet_row` does."""
    n_seg = lengths.shape[1]
    n = n_seg + 1
    nd = nodes.shape[1]
    clamped = math.isinf(support)
    elastic = (support > 0.0) and not clamped
    ab = al * be
    k2 = al * al + be * be
    r00 = r01 = r11 = 0j  # the previous segment's block at its right-hand node
    u00 = u01 = u10 = u11 = 0j  # its coupling block (left node, right node)
    q00 = q01 = q10 = q11 = 0j  # the inverse of the previous node's Schur complement
    y0 = y1 = 0j  # the previous node's eliminated load
    first01 = first11 = first_m01 = first_o11 = 0j  # segment 0's moment row
    last01 = last11 = last_m01 = last_o11 = 0j  # the last segment's
    for i in range(n):
        a00, a01, a11 = r00, r01, r11
        v00 = v01 = v10 = v11 = 0j
        if i < n_seg:  # segment i, between nodes i and i + 1
            (d00, p01, d11, v00, m01, v11, sh, ch, t, ids, ida, e, shift,
             _) = _segment(al, be, ab, k2, eib, 0.5 * lengths[b, i])
            v01, v10 = m01, -m01
            a00, a01, a11 = a00 + d00, a01 - p01, a11 + d11
            r00, r01, r11 = d00, p01, d11
            sw[i, 0], sw[i, 1], sw[i, 2], sw[i, 3], sw[i, 4], sw[i, 5] = sh, ch, t, ids, ida, e
            sf[i, 0] = shift
            if i == 0:
                first01, first11, first_m01, first_o11 = p01, d11, m01, v11
            if i == n_seg - 1:
                last01, last11, last_m01, last_o11 = p01, d11, m01, v11
        a10 = a01
        for j in range(nd):
            if nodes[b, j] == i:
                v = var[b, j]
                a00 += blocks[bb, f, v, 0, 0]
                a01 += blocks[bb, f, v, 0, 1]
                a10 += blocks[bb, f, v, 1, 0]
                a11 += blocks[bb, f, v, 1, 1]
        g0, g1 = load[bl, fl, 2 * i], load[bl, fl, 2 * i + 1]
        if i == 0 or i == n - 1:
            (a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10,
             v11) = _held(a00, a01, a10, a11, u00, u01, u10, u11, v00, v01, v10, v11, i > 0,
                          elastic, clamped, support)
            g0 = 0j
            if clamped:
                g1 = 0j
        if i > 0:
            nw[i - 1, 4], nw[i - 1, 5], nw[i - 1, 6], nw[i - 1, 7] = u00, u01, u10, u11
        # The end nodes' held rows and columns are zeros and ones (_held): the terms of the
        # elimination they take out are written out (as in _det_row), the same values as
        # _schur's. (Written as one chain of branches: in an earlier form, the right end's
        # branch nested in the left end's, the machine code numba cached differed in the last
        # bits from the code run by the process that compiled it, cause not found;
        # tests/run/test_sweep.py caught it as serial and parallel fronts that differ.)
        if i == 0:  # a = [[1, 0], [0, a11]]
            y0, y1 = g0, g1
            rr = recip(a11)
            q00, q01, q10, q11 = a11 * rr, 0j, 0j, rr
        elif i == n - 1:  # the same, and u00 = u10 = 0
            m10 = u01 * q00 + u11 * q10
            m11 = u01 * q01 + u11 * q11
            s11 = a11 - (m10 * u01 + m11 * u11)
            y0, y1 = g0, g1 - (m10 * y0 + m11 * y1)
            rr = recip(s11)
            q00, q01, q10, q11 = s11 * rr, 0j, 0j, rr
        else:
            if i == 1:  # after the left end: u00 = u01 = 0, q01 = q10 = 0
                m01_, m11 = u10 * q11, u11 * q11
                s00, s01 = a00 - m01_ * u10, a01 - m01_ * u11
                s10, s11 = a10 - m11 * u10, a11 - m11 * u11
                y0, y1 = g0 - m01_ * y1, g1 - m11 * y1
            else:
                s00, s01, s10, s11, m00, m01_, m10, m11 = _schur(
                    a00, a01, a10, a11, u00, u01, u10, u11, q00, q01, q10, q11)
                y0, y1 = g0 - (m00 * y0 + m01_ * y1), g1 - (m10 * y0 + m11 * y1)
            rr = recip(s00 * s11 - s01 * s10)
            q00, q01, q10, q11 = s11 * rr, -s01 * rr, -s10 * rr, s00 * rr
        nw[i, 0], nw[i, 1], nw[i, 2], nw[i, 3] = q00, q01, q10, q11
        nw[i, 8], nw[i, 9] = y0, y1
        u00, u01, u10, u11 = v00, v01, v10, v11
    x0 = x1 = 0j
    for i in range(n - 1, -1, -1):
        r0, r1 = nw[i, 8], nw[i, 9]
        if i < n - 1:
            r0 = r0 - (nw[i, 4] * x0 + nw[i, 5] * x1)
            r1 = r1 - (nw[i, 6] * x0 + nw[i, 7] * x1)
        x0 = nw[i, 0] * r0 + nw[i, 1] * r1
        x1 = nw[i, 2] * r0 + nw[i, 3] * r1
        nw[i, 10], nw[i, 11] = x0, x1
    # end curvatures from the end segments' moment rows
    q0 = (-first01 * nw[0, 10] + first11 * nw[0, 11] - first_m01 * nw[1, 10]
          + first_o11 * nw[1, 11])
    ls = n_seg - 1
    ql = (last_m01 * nw[ls, 10] + last_o11 * nw[ls, 11] + last01 * nw[ls + 1, 10]
          + last11 * nw[ls + 1, 11])
    ieib = recip(eib)
    return -q0 * ieib, ql * ieib


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _bound(lengths, b, al, be, nw, sw, sf, cand, active=True):
    """The antinode amplitude's lower bound (m) of the point :func:`_solve_point` last solved
    (segment_max_abs, exact=False): the end values and the field at each segment's two
    touching points; a touching point is evaluated only where its upper bound (the circular
    part's envelope there plus the boundary layer's bound, two real exponentials) could beat
    the best so far, largest bound first. Fills the rest of sw and sf (:func:`_work`). NaN
    unless active (then no work). Its code keeps numba's reference-count pruning working:
    two halves, each using all its arrays to its one exit (loops without break or continue),
    and no branch around them (active sets the loops' length)."""
    best, n_cand = _candidates(lengths, b, al, be, nw, sw, sf, cand, active)
    amp = _best_candidate(lengths, b, al, be, sw, sf, cand, best, n_cand)
    return amp if active else math.nan


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _candidates(lengths, b, al, be, nw, sw, sf, cand, active):
    """The first half of :func:`_bound`: each segment's field coefficients (the rest of sw
    and sf, :func:`_work`) and its touching points with their upper bounds (in cand).
    Returns the largest squared end value and the number of touching points (0, 0 unless
    active)."""
    n_seg = lengths.shape[1] if active else 0
    ar, ai = al.real, al.imag
    period = math.pi / ar
    best = 0.0  # squared
    n_cand = 0
    for s in range(n_seg):
        c = 0.5 * lengths[b, s]
        w1, r1, w2, r2 = nw[s, 10], nw[s, 11], nw[s + 1, 10], nw[s + 1, 11]
        sh, ch, t, ids, ida, e2 = sw[s, 0], sw[s, 1], sw[s, 2], sw[s, 3], sw[s, 4], sw[s, 5]
        ws, rs = 0.5 * (w1 + w2), 0.5 * (r2 - r1)
        wa, ra = 0.5 * (w2 - w1), 0.5 * (r1 + r2)
        a_s = (be * t * ws - rs) * ids
        b_s = (al * sh * ws + ch * rs) * ids
        a_a = (be * wa - t * ra) * ida
        b_a = (sh * ra - al * ch * wa) * ida
        cp = 0.5 * (a_s - 1j * a_a)
        cm = 0.5 * (a_s + 1j * a_a)
        rel = cm * cp.conjugate()
        xi0 = atan2(rel.imag, rel.real) / (2.0 * ar)  # the touching points
        best = max(best, _abs2(w1), _abs2(w2))
        acp, acm = math.sqrt(_abs2(cp)), math.sqrt(_abs2(cm))
        sf[s, 1], sf[s, 2], sf[s, 3] = acp, acm, xi0
        bp, bm = b_s + b_a, b_s - b_a
        iden = recip(1.0 + e2)
        # exp(i arg) of the larger wave (see beam._fast_max_abs: the smaller one's phase can
        # be rounding noise)
        if acp >= acm:
            sw[s, 6] = cp * (1.0 / acp) if acp > 0.0 else 1.0 + 0j
        else:
            sw[s, 6] = cm * (1.0 / acm)
        sw[s, 7], sw[s, 8], sw[s, 9] = bp, bm, iden
        sw[s, 10], sw[s, 11], sw[s, 12], sw[s, 13] = a_s, b_s, a_a, b_a
        scale = math.exp(-sf[s, 0])
        abp, abm = math.sqrt(_abs2(bp)), math.sqrt(_abs2(bm))
        a_e2, a_iden = math.sqrt(_abs2(e2)), math.sqrt(_abs2(iden))
        for side in range(2):
            tt = _touching_point(xi0, c, period, side)
            if abs(tt) < c:
                ea = math.exp(-ai * tt)
                mag = (acp * ea + acm / ea) * scale  # |circular part| there
                if side == 0:
                    a_m = math.exp(-be.real * (tt + c))
                    a_p = a_e2 / a_m
                else:
                    a_p = math.exp(be.real * (tt - c))
                    a_m = a_e2 / a_p
                cand[n_cand, 0] = mag + (abp * a_p + abm * a_m) * a_iden
                cand[n_cand, 1] = tt
                cand[n_cand, 2] = mag
                cand[n_cand, 3], cand[n_cand, 4] = s, side
                n_cand += 1
    return best, n_cand


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _best_candidate(lengths, b, al, be, sw, sf, cand, best, n_cand):
    """The second half of :func:`_bound`: the field at the touching points, largest upper
    bound first, while one can beat best (squared); returns the bound (m)."""
    ar = al.real
    left = n_cand
    while left > 0:
        left -= 1
        top, k = -1.0, -1
        for q in range(n_cand):
            if cand[q, 0] > top:
                top, k = cand[q, 0], q
        if k < 0 or top * top * (1.0 + 1e-12) <= best:  # no touching point left can win
            left = 0
        else:
            cand[k, 0] = -1.0
            tt, mag = cand[k, 1], cand[k, 2]
            s = int(cand[k, 3])
            c = 0.5 * lengths[b, s]
            ph = ar * tt if sf[s, 1] >= sf[s, 2] else -ar * tt
            sp, cp_ = sincos(ph)
            circ = mag * sw[s, 6] * complex(cp_, sp)
            e2 = sw[s, 5]
            if cand[k, 4] == 0.0:  # the touching point nearest the segment's left end
                em = cexp(-be * (tt + c))
                ep = e2 * recip(em)
            else:
                ep = cexp(be * (tt - c))
                em = e2 * recip(ep)
            best = max(best, _abs2(circ + (sw[s, 7] * ep + sw[s, 8] * em) * sw[s, 9]))
    return math.sqrt(best)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _point(lengths, b, al, be, eib, nodes, var, blocks, bb, f, load, bl, fl, support, nw, sw,
           sf, cand, amplitude=True):
    """One layout b at one frequency f: :func:`_solve_point` (the work arrays filled, the
    nodal solution in nw[:, 10:12]), then the end curvatures and the amplitude's lower bound
    (:func:`_bound`; NaN unless amplitude: it costs more than the solve). Both are inlined,
    written so that numba prunes the reference counting of their arrays (else a point costs
    some twenty atomic reference-count updates, a tenth of its time): no exception path
    (:data:`_NUMPY`), no branch around an inlined call."""
    c0, c1 = _solve_point(lengths, b, al, be, eib, nodes, var, blocks, bb, f, load, bl, fl,
                          support, nw, sw, sf)
    return c0, c1, _bound(lengths, b, al, be, nw, sw, sf, cand, amplitude)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _pass_work(n_seg, search):
    """A pass's work arrays (:func:`_work`, then :func:`_search_work`) and its exact search's
    settings (starts, Newton steps, boundary-layer points) from ``search``."""
    nw, sw, sf, cand = _work(n_seg)
    n_starts, n_steps, n_bl = int(search[0]), int(search[1]), int(search[2])
    return nw, sw, sf, cand, _search_work(128, n_starts), n_starts, n_steps, n_bl


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _touching_point(xi0, c, period, side):
    """The touching point (m from the segment's centre, in [-c, c]) nearest the segment's left
    end (side 0) or right end (side 1): where the circular waves align, xi0 + k period."""
    if side == 0:
        u = xi0 + c
        tt = -c + (u - math.floor(u / period) * period)
    else:
        u = c - xi0
        tt = c - (u - math.floor(u / period) * period)
    return min(max(tt, -c), c)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _secant_step(x, r, g, px, pr, has_prev, slope, has_slope):
    """The self-damping fixed point's next iterate from x (residual r = x - g) and the last
    one (px, pr) if has_prev: a plain step to g until a slope is known, then the secant step
    with the residual's slope clipped to [0.2, 5]. Returns (next x, slope, has_slope)."""
    if has_prev:
        dx = x - px
        if abs(dx) > 1e-13:
            slope = (r - pr) / dx
            has_slope = True
        elif not has_slope:
            slope = 1.0
            has_slope = True
    return (g if not has_slope else x - r / min(max(slope, 0.2), 5.0)), slope, has_slope


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _store(nw, n, b, f, c0, c1, amp, al, be, nodal, curv, famp, loop_out):
    """Point (b, f)'s outputs from the work arrays :func:`_point` filled: nodal values, end
    curvatures, the amplitude and the free-loop slopes next to the supports."""
    for i in range(n):
        nodal[b, f, 2 * i] = nw[i, 10]
        nodal[b, f, 2 * i + 1] = nw[i, 11]
    curv[b, f, 0] = c0
    curv[b, f, 1] = c1
    famp[b, f] = amp
    loop_out[b, f, 0] = _loop_slope(nw[0, 11], c0, al, be)
    loop_out[b, f, 1] = _loop_slope(-nw[n - 1, 11], c1, al, be)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _grid_pass(lengths, alpha, beta, ei, nodes, var, blocks, load, support, amplitude, exact,
               search, nodal, curv, famp, crest_out, shift_out, loop_out):
    n_b, n_seg = lengths.shape
    n_f = alpha.shape[1]
    n = n_seg + 1
    nw, sw, sf, cand, work, n_starts, n_steps, n_bl = _pass_work(n_seg, search)
    for b in range(n_b):
        bw = b if alpha.shape[0] > 1 else 0
        bb = b if blocks.shape[0] > 1 else 0
        bl = b if load.shape[0] > 1 else 0
        for f in range(n_f):
            fl = f if load.shape[1] > 1 else 0
            c0, c1, amp = _point(lengths, b, alpha[bw, f], beta[bw, f], ei[bw, f], nodes,
                                 var, blocks, bb, f, load, bl, fl, support, nw, sw, sf, cand,
                                 amplitude)
            if amplitude and exact[f]:
                amp = _exact_amplitude(lengths, b, alpha[bw, f], beta[bw, f], sw, sf, amp, work,
                                       n_starts, n_steps, n_bl, search[3])
            _store(nw, n, b, f, c0, c1, amp, alpha[bw, f], beta[bw, f], nodal, curv, famp,
                   loop_out)
            if crest_out.shape[0]:  # the loops' envelope (only with the amplitude)
                for s in range(n_seg):
                    crest_out[b, f, s, 0] = sf[s, 1]
                    crest_out[b, f, s, 1] = sf[s, 2]
                    shift_out[b, f, s] = sf[s, 0]


def _damper_inputs(damper_nodes, damper_blocks, damper_variant, b, f):
    """The passes' damper arrays: nodes ``(B, nd)``, the block index of each damper
    ``(B, nd)`` (damper_variant, default damper j's own block j) and the blocks."""
    nodes = np.ascontiguousarray(np.asarray(damper_nodes, dtype=np.int64).reshape(b, -1))
    nd = nodes.shape[1]
    if nd == 0:
        return nodes, nodes.copy(), np.zeros((1, f, 0, 2, 2), np.complex128)
    blocks = np.ascontiguousarray(damper_blocks, dtype=np.complex128)
    if damper_variant is None:
        var = np.ascontiguousarray(np.broadcast_to(np.arange(nd), (b, nd)))
    else:
        var = np.ascontiguousarray(np.broadcast_to(damper_variant, (b, nd)), dtype=np.int64)
        if var.min() < 0 or var.max() >= blocks.shape[2]:
            raise ValueError(f"damper_variant must index the {blocks.shape[2]} blocks")
    return nodes, var, blocks


def grid_pass(lengths_m, alpha, beta, ei, damper_nodes, damper_blocks, load,
              support_stiffness, amplitude=True, envelope=False, exact_columns=None,
              damper_variant=None):
    """Nodal solution ``(B, F, 2N)`` (m, rad), end curvatures ``(B, F, 2)`` (1/m, w'' at x = 0
    and x = L), the antinode amplitude's lower bound ``(B, F)`` (m) and the free-loop slopes
    next to the supports ``(B, F, 2)`` (rad, zero-to-peak) of a batch.

    lengths_m ``(B, S)`` segment lengths; alpha, beta, ei ``(B or 1, F)`` (1/m, N m^2, from
    :func:`sbopt.physics.batch.conductor_wavenumbers`, with a mass shift if any);
    damper_nodes ``(B, nd)``; damper_blocks ``(B or 1, F, nd, 2, 2)`` clamp stiffnesses;
    load ``(B or 1, F or 1, 2N)`` generalised nodal forces (N, N m; the held dofs' entries
    are ignored); support_stiffness N m/rad (0, inf or k). amplitude=False: no amplitude
    bound (NaN), which costs more than the rest. envelope=True (with the amplitude): also the
    loops' envelope of every segment, ``|C+|, |C-|`` ``(B, F, S, 2)`` and the shift
    ``(B, F, S)`` of :class:`sbopt.physics.ebm_coupled.LoopEnvelope` (else empty arrays).
    exact_columns: with the amplitude, the frequency columns whose amplitude is exact (the
    largest |w(x)| over the span, as :func:`sbopt.physics.beam.span_max_abs`) instead of the
    lower bound (default none). damper_variant ``(B or 1, nd)``: the index along
    damper_blocks' third axis of each damper's block (default damper j's is block j), so a
    batch shares a few dampers' blocks ``(B or 1, F, V, 2, 2)`` without gathering them.
    """
    from sbopt.physics.search_settings import _BL_POINTS, _CERTIFY_RTOL, _NEWTON_STEPS, _STARTS

    lengths = np.ascontiguousarray(lengths_m, dtype=np.float64)
    b, n_seg = lengths.shape
    two = lambda a: np.ascontiguousarray(np.atleast_2d(a), dtype=np.complex128)  # noqa: E731
    alpha, beta, ei = two(alpha), two(beta), np.ascontiguousarray(
        np.broadcast_to(np.atleast_2d(ei), np.shape(np.atleast_2d(alpha))), dtype=np.complex128)
    f = alpha.shape[1]
    nodes, var, blocks = _damper_inputs(damper_nodes, damper_blocks, damper_variant, b, f)
    load = np.ascontiguousarray(load, dtype=np.complex128)
    if load.ndim != 3 or load.shape[-1] != 2 * (n_seg + 1):
        raise ValueError(f"load must be (B or 1, F or 1, {2 * (n_seg + 1)}), got {load.shape}")
    nodal = np.empty((b, f, 2 * (n_seg + 1)), np.complex128)
    curv = np.empty((b, f, 2), np.complex128)
    famp = np.empty((b, f), np.float64)
    if envelope and not amplitude:
        raise ValueError("the grid pass gives the loops' envelope only with the amplitude")
    crest = np.empty((b, f, n_seg, 2) if envelope else (0, 0, 0, 2), np.float64)
    shift = np.empty((b, f, n_seg) if envelope else (0, 0, 0), np.float64)
    loop = np.empty((b, f, 2), np.float64)
    exact = np.zeros(f, np.bool_)
    if exact_columns is not None:
        exact[np.asarray(exact_columns, dtype=np.int64)] = True
    search = np.array([_STARTS, _NEWTON_STEPS, _BL_POINTS, _CERTIFY_RTOL], np.float64)
    _grid_pass(lengths, alpha, beta, ei, nodes, var, blocks, load, float(support_stiffness),
               bool(amplitude), exact, search, nodal, curv, famp, crest, shift, loop)
    if envelope:
        return nodal, curv, famp, loop, crest, shift
    return nodal, curv, famp, loop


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
    Held to the array reference by tests/physics/test_batch.py."""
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
    """The coupled EBM's secant starts (:func:`sbopt.physics.ebm_coupled.coupled_shapes`, the
    same formula): bare pinned mode n_mode ``(R,)`` of layout rows_b at frequency column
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
    and scaling (:func:`sbopt.physics.ebm_coupled._characteristic`), undamped conductor with
    the row's mass shift. lengths_m ``(M, S)``; omega ``(M,)`` rad/s; mass_shift ``(M,)``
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


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _field3(al, be, cc, sh, iden, e2sh, e2bc, a_s, b_s, a_a, b_a, off, x, nder):
    """w + off, w', w'' (the first nder; the others 0) of a segment at xi = x m from its
    centre (:func:`sbopt.physics.beam._field_xi`): e2sh = exp(-2 shift) (0: not used),
    e2bc = exp(-2 beta c), iden = 1 / (1 + e2bc). Each pair of exponentials comes from one
    of them: the circular pair's product is e2sh, the boundary layer's is e2bc (the nearer
    end's computed, the other from it)."""
    ar, ai = al.real, al.imag
    sn, cs = sincos(ar * x)
    g1 = math.exp(-ai * x - sh)
    g2 = e2sh / g1 if e2sh > 0.0 and g1 > 1e-250 else math.exp(ai * x - sh)
    e1 = complex(g1 * cs, g1 * sn)
    e2 = complex(g2 * cs, -g2 * sn)
    cx = 0.5 * (e1 + e2)
    sx = -0.5j * (e1 - e2)
    if x < 0.0:
        em = cexp(-be * (x + cc))
        # far inside a long segment both are below 1e-290: 0 (no division by a denormal)
        ep = e2bc * recip(em) if abs(em.real) + abs(em.imag) > 1e-290 else 0j
    else:
        ep = cexp(be * (x - cc))
        em = e2bc * recip(ep) if abs(ep.real) + abs(ep.imag) > 1e-290 else 0j
    ep, em = ep * iden, em * iden
    chh, shh = ep + em, ep - em
    w = a_s * cx + b_s * chh + a_a * sx + b_a * shh + off
    w1 = w2 = 0j
    if nder > 1:
        w1 = -a_s * al * sx + b_s * be * shh + a_a * al * cx + b_a * be * chh
    if nder > 2:
        al2, be2 = al * al, be * be
        w2 = -a_s * al2 * cx + b_s * be2 * chh - a_a * al2 * sx + b_a * be2 * shh
    return w, w1, w2


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _field_points(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset, out):
    n, k = xi.shape
    nder = out.shape[0]
    for i in range(n):
        al, be, cc, sh = alpha[i], beta[i], c[i], shift[i]
        e2bc = cexp(-2.0 * be * cc)
        iden = recip(1.0 + e2bc)
        e2sh = math.exp(-2.0 * sh) if sh < 300.0 else 0.0  # 0: g2 directly (no denormals)
        for j in range(k):
            w, w1, w2 = _field3(al, be, cc, sh, iden, e2sh, e2bc, a_s[i], b_s[i], a_a[i],
                                b_a[i], offset[i], xi[i, j], nder)
            out[0, i, j] = w
            if nder > 1:
                out[1, i, j] = w1
            if nder > 2:
                out[2, i, j] = w2


def field_points(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset, n_derivatives):
    """A segment's field and its first derivatives at per-entry points: w + offset, w', w''
    (the first n_derivatives of them) ``(n_derivatives, N, K)``, as
    :func:`sbopt.physics.beam._field_xi`. Per-entry coefficients ``(N,)``; xi ``(N, K)`` m
    from each segment's centre; offset ``(N,)`` m."""
    xi = np.ascontiguousarray(xi, dtype=np.float64)
    n = xi.shape[0]
    cplx = lambda a: np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=np.complex128)  # noqa
    real = lambda a: np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=np.float64)  # noqa
    out = np.empty((n_derivatives,) + xi.shape, np.complex128)
    _field_points(cplx(alpha), cplx(beta), real(c), real(shift), cplx(a_s), cplx(b_s),
                  cplx(a_a), cplx(b_a), xi, cplx(offset), out)
    return out


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _search_one(al, be, cc, sh, as_, bs_, aa_, ba_, off, lo, hi, xs, k, aw, est, peak, xt,
                pick, n_starts, n_steps):
    """Max |w + off| of one segment's field over its k sorted sample points xs[:k] inside
    [lo, hi] (m from the centre): the sampled maximum, then the n_starts best sampled local
    maxima and the first and last two polished by Newton steps (:func:`search_points`).
    aw, est, peak: work arrays of at least k entries; xt, pick of n_starts + 4."""
    e2bc = cexp(-2.0 * be * cc)
    iden = recip(1.0 + e2bc)
    e2sh = math.exp(-2.0 * sh) if sh < 300.0 else 0.0
    m = min(n_starts, k)
    best = 0.0
    for j in range(k):
        w = _field3(al, be, cc, sh, iden, e2sh, e2bc, as_, bs_, aa_, ba_, off, xs[j], 1)[0]
        aw[j] = _cabs(w)
        best = max(best, aw[j])
    for j in range(k):
        p = True
        if j > 0:
            p = p and aw[j] >= aw[j - 1]
        if j < k - 1:
            p = p and aw[j] >= aw[j + 1]
        peak[j] = p
        est[j] = aw[j]
        if 0 < j < k - 1:
            y0, y1, y2 = aw[j - 1], aw[j], aw[j + 1]
            cv = 2.0 * y1 - y0 - y2
            if cv > 0:
                est[j] = y1 + (y0 - y2) ** 2 / (8.0 * cv)
    # the m best peaks by their parabola's vertex (non-peaks rank as -1)
    for q in range(m):
        bj, bv = -1, -math.inf
        for j in range(k):
            v = est[j] if peak[j] else -1.0
            taken = False
            for r in range(q):
                if pick[r] == j:
                    taken = True
            if not taken and v > bv:
                bj, bv = j, v
        pick[q] = bj
    # and the first two and last two peaks (the last sample / the first if fewer)
    f0 = f1 = k - 1
    l0 = l1 = 0
    for j in range(k):
        if peak[j]:
            if j < f0:
                f0, f1 = j, f0
            elif j < f1:
                f1 = j
            if j > l1:
                l0, l1 = l1, j
            elif j > l0:
                l0 = j
    pick[m], pick[m + 1], pick[m + 2], pick[m + 3] = f0, f1, l0, l1
    for q in range(m + 4):
        xt[q] = xs[pick[q]]
    cap = min(hi - lo, math.pi / al.real) / 8.0
    for q in range(m + 4):
        dup = False
        for r in range(q):
            if pick[r] == pick[q]:
                dup = True  # the same start polishes to the same point
        if dup:
            continue
        best = _polish(al, be, cc, sh, iden, e2sh, e2bc, as_, bs_, aa_, ba_, off, xt[q], lo, hi,
                       cap, n_steps, best)
    return best


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _polish(al, be, cc, sh, iden, e2sh, e2bc, as_, bs_, aa_, ba_, off, x, lo, hi, cap, n_steps,
            best):
    """max(best, |w + off| along up to n_steps safeguarded Newton steps on Re(conj(w) w') = 0
    from x (m from the segment's centre, kept in [lo, hi], each step at most cap m and taken
    only where |w|^2 is concave), and at the last point if it has not settled."""
    for _ in range(n_steps):
        w, w1, w2 = _field3(al, be, cc, sh, iden, e2sh, e2bc, as_, bs_, aa_, ba_, off, x, 3)
        best = max(best, _cabs(w))
        g1 = (w.conjugate() * w1).real
        g2 = _abs2(w1) + (w.conjugate() * w2).real
        step = -g1 / g2 if g2 < 0.0 else 0.0
        if math.isnan(step):
            step = 0.0
        step = min(max(step, -cap), cap)
        new = min(max(x + step, lo), hi)
        moved = abs(new - x)
        x = new
        if moved <= 1e-13 * cap:  # converged: the rest of the steps stay here
            return best
    return max(best, _cabs(_field3(al, be, cc, sh, iden, e2sh, e2bc, as_, bs_, aa_, ba_, off, x,
                                 1)[0]))


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _search_pass(alpha, beta, c, shift, a_s, b_s, a_a, b_a, offset, lo, hi, xs, n_starts,
                 n_steps, out):
    n, k = xs.shape
    aw, est, peak = np.empty(k), np.empty(k), np.empty(k, np.bool_)
    xt, pick = np.empty(n_starts + 4), np.empty(n_starts + 4, np.int64)
    for i in range(n):
        out[i] = _search_one(alpha[i], beta[i], c[i], shift[i], a_s[i], b_s[i], a_a[i], b_a[i],
                             offset[i], lo[i], hi[i], xs[i], k, aw, est, peak, xt, pick,
                             n_starts, n_steps)


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _search_work(size, n_starts):
    """The exact search's work arrays: sample points, |w| there, the parabola estimates, the
    peak flags (each ``size``), the starts and their sample indices (n_starts + 4)."""
    return (np.empty(size), np.empty(size), np.empty(size), np.empty(size, np.bool_),
            np.empty(n_starts + 4), np.empty(n_starts + 4, np.int64))


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _region_fill(xs, a, b, beta_r, at_a, at_b, n_loop, n_bl):
    """xs[:k] = :func:`sbopt.physics.beam._region_points` of one entry (n_loop uniform points
    over [a, b] and n_bl across the boundary layer at a and/or b), sorted; returns k."""
    step = 1.0 / (n_loop - 1)
    for j in range(n_loop):
        xs[j] = a + (b - a) * (j * step if j < n_loop - 1 else 1.0)
    k = n_loop
    width = min(4.0 / beta_r, b - a)
    vstep = 1.0 / (n_bl - 1)
    for side in range(2):
        if (side == 0 and not at_a) or (side == 1 and not at_b):
            continue
        for j in range(n_bl):
            v = j * vstep if j < n_bl - 1 else 1.0
            xs[k] = a + width * v if side == 0 else b - width * v
            k += 1
    for j in range(n_loop, k):  # insertion into the sorted uniform points
        x = xs[j]
        i = j - 1
        while i >= 0 and xs[i] > x:
            xs[i + 1] = xs[i]
            i -= 1
        xs[i + 1] = x
    return k


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _exact_segment(al, be, c, sh, a_s, b_s, a_a, b_a, off, work, n_starts, n_steps, n_bl,
                   rtol):
    """Exact max |w + off| over the inside of one segment of half length c (m), as
    :func:`sbopt.physics.beam._exact_max_abs` does for one entry: the whole segment as one
    region when short; else both end regions (two loops and the boundary layer) and the
    middle, sampled only where the convex bounds at its ends do not certify it."""
    xs, aw, est, peak, xt, pick = work
    period = math.pi / al.real
    br, ai = be.real, al.imag
    reach = 2.0 * period + 4.0 / br
    if 2.0 * c <= 2.0 * reach:
        n = int(min(math.ceil(2.0 * c / (period / 8.0)) + 2, 64))
        k = _region_fill(xs, -c, c, br, True, True, n, n_bl)
        return _search_one(al, be, c, sh, a_s, b_s, a_a, b_a, off, -c, c, xs, k, aw, est,
                           peak, xt, pick, n_starts, n_steps)
    n = int(math.ceil(reach / (period / 8.0)) + 2)
    k = _region_fill(xs, -c, -c + reach, br, True, False, n, n_bl)
    found = _search_one(al, be, c, sh, a_s, b_s, a_a, b_a, off, -c, -c + reach, xs, k, aw,
                        est, peak, xt, pick, n_starts, n_steps)
    # the end at +c: the same region of the mirrored segment (a_a, b_a change sign)
    found = max(found, _search_one(al, be, c, sh, a_s, b_s, -a_a, -b_a, off, -c, -c + reach,
                                   xs, k, aw, est, peak, xt, pick, n_starts, n_steps))
    lo, hi = -c + reach, c - reach
    acp = _cabs(0.5 * (a_s - 1j * a_a))
    acm = _cabs(0.5 * (a_s + 1j * a_a))
    den = _cabs(1.0 + cexp(-2.0 * be * c))
    bp, bm = _cabs(b_s + b_a), _cabs(b_s - b_a)
    circ = max(acp * math.exp(-ai * lo - sh) + acm * math.exp(ai * lo - sh),
               acp * math.exp(-ai * hi - sh) + acm * math.exp(ai * hi - sh))
    hyp = max(bp * math.exp(br * (lo - c)) + bm * math.exp(-br * (lo + c)),
              bp * math.exp(br * (hi - c)) + bm * math.exp(-br * (hi + c))) / den
    if circ + hyp + _cabs(off) > found * (1.0 + rtol):  # sample the middle too
        nm = int(min(math.ceil((hi - lo) / (period / 8.0)) + 2, 200_000))
        if nm > xs.size:
            xs, aw, est, peak = np.empty(nm), np.empty(nm), np.empty(nm), np.empty(nm, np.bool_)
        k = _region_fill(xs, lo, hi, br, False, False, nm, n_bl)
        found = max(found, _search_one(al, be, c, sh, a_s, b_s, a_a, b_a, off, lo, hi, xs, k,
                                       aw, est, peak, xt, pick, n_starts, n_steps))
    return found


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _exact_amplitude(lengths, b, al, be, sw, sf, best, work, n_starts, n_steps, n_bl, rtol):
    """The exact antinode amplitude (m) of the point :func:`_point` last solved (with the
    amplitude; its lower bound is best), as :func:`sbopt.physics.beam.span_max_abs`: the exact
    search runs on the segments whose upper bound (:func:`sbopt.physics.beam.segment_bound`)
    exceeds the best lower bound."""
    n_seg = lengths.shape[1]
    top = best
    for s in range(n_seg):
        acp, acm = sf[s, 1], sf[s, 2]
        g = math.exp(-2.0 * sf[s, 0])
        circ = max(acp, acm) + min(acp, acm) * g  # the circular part's bound at its larger end
        abp, abm = _cabs(sw[s, 7]), _cabs(sw[s, 8])
        hyp = (max(abp, abm) + min(abp, abm) * _cabs(sw[s, 5])) * _cabs(sw[s, 9])
        if circ + hyp > best * (1.0 + rtol):
            top = max(top, _exact_segment(al, be, 0.5 * lengths[b, s], sf[s, 0], sw[s, 10],
                                          sw[s, 11], sw[s, 12], sw[s, 13], 0j, work, n_starts,
                                          n_steps, n_bl, rtol))
    return top


def search_points(alpha, beta, c, shift, a_s, b_s, a_a, b_a, offset, lo, hi, xs, n_starts,
                  n_steps):
    """Max |w + offset| per entry over its sample points xs ``(N, K)`` (m from each segment's
    centre, sorted, inside ``[lo, hi]``), as :func:`sbopt.physics.beam._search_array`: the
    n_starts best sampled local maxima (by the vertex of the parabola through their samples)
    and the first and last two, each polished by up to n_steps safeguarded Newton steps on
    ``Re(conj(w) w') = 0`` (a start stops once its step falls below 1e-13 of the step cap,
    and a start picked twice runs once). Per-entry field coefficients ``(N,)``; m."""
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    n = xs.shape[0]
    cplx = lambda a: np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=np.complex128)  # noqa
    real = lambda a: np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=np.float64)  # noqa
    out = np.empty(n, np.float64)
    if n and xs.shape[1]:
        _search_pass(cplx(alpha), cplx(beta), real(c), real(shift), cplx(a_s), cplx(b_s),
                     cplx(a_a), cplx(b_a), cplx(offset), real(lo), real(hi), xs, int(n_starts),
                     int(n_steps), out)
    else:
        out[:] = 0.0
    return out


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _fixed_point_pass(lengths, omega, tension, bending, mass, log_k, exponent, diameter, x0,
                      nodes, var, blocks, load, support, tol, lin_tol, max_iter, nodal, curv,
                      famp, alpha_out, beta_out, ei_out, x_out, iterations, loop_out):
    n_b, n_seg = lengths.shape
    n_f = omega.shape[0]
    n = n_seg + 1
    nw, sw, sf, cand = _work(n_seg)
    p_nodal = np.empty((n, 2), np.complex128)  # the last solve's nodal values,
    p_c = np.empty(2, np.complex128)  # end curvatures (and p_amp its amplitude bound)
    p_amp = 0.0
    for b in range(n_b):
        bb = b if blocks.shape[0] > 1 else 0
        bl = b if load.shape[0] > 1 else 0
        bx = b if x0.shape[0] > 1 else 0
        last_slope = 1.0
        for f in range(n_f):
            fl = f if load.shape[1] > 1 else 0
            mw2 = mass * omega[f] ** 2
            # start from the neighbouring frequency's fixed point: on a grid that follows the
            # damping bandwidth the amplitude changes little from one point to the next
            px = pr = 0.0
            has_prev = False
            if f > 0 and iterations[b, f - 1] > 0:  # and its last secant slope
                x = x_out[b, f - 1]
                if f > 2 and iterations[b, f - 2] > 0 and iterations[b, f - 3] > 0:
                    # extrapolated through the last three (Lagrange, in omega)
                    w0, w1, w2, w = omega[f - 3], omega[f - 2], omega[f - 1], omega[f]
                    x = (x_out[b, f - 3] * (w - w1) * (w - w2) / ((w0 - w1) * (w0 - w2))
                         + x_out[b, f - 2] * (w - w0) * (w - w2) / ((w1 - w0) * (w1 - w2))
                         + x * (w - w0) * (w - w1) / ((w2 - w0) * (w2 - w1)))
                slope, has_slope = last_slope, True
            else:
                x = x0[bx, f]
                slope, has_slope = 0.0, False
            it = 0
            al = be = eic = 0j
            c0 = c1 = 0j
            amp = 0.0
            converged = False
            while it < max_iter:
                it += 1
                eta = 2.0 * math.exp(x)
                eic = bending * complex(1.0, eta)
                al, be = _wavenumbers(tension * complex(1.0, eta), eic, mw2)
                c0, c1, amp = _point(lengths, b, al, be, eic, nodes, var, blocks, bb, f, load,
                                     bl, fl, support, nw, sw, sf, cand)
                g = log_k[f] + exponent * math.log(max(2.0 * amp / diameter, 1e-12))
                r = x - g
                if abs(r) <= tol:
                    converged = True
                    last_slope = slope if has_slope else 1.0
                    break
                new, slope, has_slope = _secant_step(x, r, g, px, pr, has_prev, slope,
                                                     has_slope)
                if has_prev and abs(x - px) > 1e-13 and abs((new - x) * (new - px)) <= lin_tol:
                    # the next iterate is so close that every output there is the line
                    # through this solve and the last one, to (new - x)(new - px) times their
                    # second derivative in ln zeta: take it without a solve if its residual
                    # (from the interpolated amplitude) meets the tolerance
                    t = (new - x) / (x - px)
                    amp_new = amp + t * (amp - p_amp)
                    g_new = log_k[f] + exponent * math.log(max(2.0 * amp_new / diameter, 1e-12))
                    if abs(new - g_new) <= tol:
                        for i in range(n):
                            nw[i, 10] += t * (nw[i, 10] - p_nodal[i, 0])
                            nw[i, 11] += t * (nw[i, 11] - p_nodal[i, 1])
                        c0 += t * (c0 - p_c[0])
                        c1 += t * (c1 - p_c[1])
                        eta = 2.0 * math.exp(new)
                        eic = bending * complex(1.0, eta)
                        al, be = _wavenumbers(tension * complex(1.0, eta), eic, mw2)
                        amp, x = amp_new, new
                        converged = True
                        last_slope = slope
                        break
                for i in range(n):
                    p_nodal[i, 0], p_nodal[i, 1] = nw[i, 10], nw[i, 11]
                p_c[0], p_c[1], p_amp = c0, c1, amp
                px, pr, has_prev = x, r, True
                x = new
            iterations[b, f] = it if converged else -1
            _store(nw, n, b, f, c0, c1, amp, al, be, nodal, curv, famp, loop_out)
            alpha_out[b, f], beta_out[b, f], ei_out[b, f], x_out[b, f] = al, be, eic, x


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _touching_polished(lengths, b, al, be, nw, sw, sf, n_steps):
    """A lower bound on the antinode amplitude (m) of the point :func:`_point` last solved
    (with the amplitude): the largest nodal |w| and |w| at each segment's two touching points
    (where the circular waves align, next to each end), each polished by Newton steps to its
    local maximum (:func:`_polish`). Cheap, and equal to the exact amplitude wherever the
    largest local maximum of |w| is one of these, as it is at a resonance; the exact search
    (:func:`_exact_amplitude`) certifies it. Takes the field coefficients, exp(-2 beta c),
    1 / (1 + exp(-2 beta c)) and the touching points' phase from the work arrays
    :func:`_bound` filled."""
    n_seg = lengths.shape[1]
    ar = al.real
    period = math.pi / ar
    best = 0.0
    for i in range(n_seg + 1):
        best = max(best, _cabs(nw[i, 10]))
    for s in range(n_seg):
        c = 0.5 * lengths[b, s]
        a_s, b_s, a_a, b_a = sw[s, 10], sw[s, 11], sw[s, 12], sw[s, 13]
        e2bc, iden = sw[s, 5], sw[s, 9]
        sh, xi0 = sf[s, 0], sf[s, 3]
        e2sh = math.exp(-2.0 * sh) if sh < 300.0 else 0.0
        cap = min(2.0 * c, period) / 8.0
        for side in range(2):
            tt = _touching_point(xi0, c, period, side)
            best = _polish(al, be, c, sh, iden, e2sh, e2bc, a_s, b_s, a_a, b_a, 0j, tt, -c, c,
                           cap, n_steps, best)
    return best


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _fixed_point_exact_pass(lengths, omega, tension, bending, mass, log_k, exponent, diameter,
                            x0, nodes, var, blocks, load, support, tol, max_iter, search, nodal,
                            curv, famp, alpha_out, beta_out, ei_out, x_out, iterations,
                            exact_solves, loop_out):
    n_b, n_seg = lengths.shape
    n_p = omega.shape[1]
    n = n_seg + 1
    nw, sw, sf, cand, work, n_starts, n_steps, n_bl = _pass_work(n_seg, search)
    for b in range(n_b):
        bw = b if omega.shape[0] > 1 else 0
        bb = b if blocks.shape[0] > 1 else 0
        bl = b if load.shape[0] > 1 else 0
        bx = b if x0.shape[0] > 1 else 0
        for f in range(n_p):
            fb = f if blocks.shape[1] > 1 else 0
            fl = f if load.shape[1] > 1 else 0
            mw2 = mass * omega[bw, f] ** 2
            lk = log_k[bw, f]
            x = x0[bx, f]
            px = pr = 0.0
            has_prev = False
            slope, has_slope = 0.0, False
            certified = False  # False: on the polished touching points; True: exact searches
            al = be = eic = 0j
            c0 = c1 = 0j
            amp = 0.0
            it = 0
            n_exact = 0
            converged = False
            while it < max_iter:
                it += 1
                eta = 2.0 * math.exp(x)
                eic = bending * complex(1.0, eta)
                al, be = _wavenumbers(tension * complex(1.0, eta), eic, mw2)
                c0, c1, bound = _point(lengths, b, al, be, eic, nodes, var, blocks, bb, fb,
                                       load, bl, fl, support, nw, sw, sf, cand)
                amp = max(bound, _touching_polished(lengths, b, al, be, nw, sw, sf, n_steps))
                if certified:
                    amp = _exact_amplitude(lengths, b, al, be, sw, sf, amp, work, n_starts,
                                           n_steps, n_bl, search[3])
                    n_exact += 1
                g = lk + exponent * math.log(max(2.0 * amp / diameter, 1e-12))
                r = x - g
                if abs(r) <= tol and not certified:
                    # the exact search at this very solve: done if nothing beats the polished
                    # touching points, else on exact searches from here
                    top = _exact_amplitude(lengths, b, al, be, sw, sf, amp, work, n_starts,
                                           n_steps, n_bl, search[3])
                    n_exact += 1
                    certified = True
                    if top <= amp * (1.0 + 1e-13):
                        converged = True
                        break
                    amp = top
                    g = lk + exponent * math.log(max(2.0 * amp / diameter, 1e-12))
                    r = x - g
                    has_prev = False  # another function from here (the slope still holds)
                if abs(r) <= tol:
                    converged = True
                    break
                new, slope, has_slope = _secant_step(x, r, g, px, pr, has_prev, slope,
                                                     has_slope)
                px, pr, has_prev = x, r, True
                x = new
            iterations[b, f] = it if converged else -1
            exact_solves[b, f] = n_exact
            _store(nw, n, b, f, c0, c1, amp, al, be, nodal, curv, famp, loop_out)
            alpha_out[b, f], beta_out[b, f], ei_out[b, f], x_out[b, f] = al, be, eic, x


def fixed_point_exact_pass(lengths_m, omega, tension_n, bending_stiffness_n_m2,
                           mass_per_length_kg_m, log_k, exponent, diameter_m, log_zeta0,
                           damper_nodes, damper_blocks, load, support_stiffness, tol, max_iter,
                           damper_variant=None):
    """:func:`fixed_point_pass` on the exact antinode amplitude (the largest |w(x)|, as
    :func:`sbopt.physics.beam.span_max_abs`), at per-layout frequencies: each point iterates
    on the cheap polished touching points (:func:`_touching_polished`) to |residual| <= tol,
    then runs the exact search once at that solve; where the search finds nothing larger the
    point is done (the amplitude is then exact at the fixed point), else it goes on with an
    exact search at every step. omega ``(B or 1, P)`` rad/s; log_k ``(B or 1, P)``;
    log_zeta0 ``(B or 1, P)``; damper_blocks ``(B or 1, P, nd or V, 2, 2)`` (damper_variant
    as :func:`grid_pass`). Returns the arrays of :func:`fixed_point_pass` (famp the exact
    amplitude) and ``exact_solves`` per point."""
    from sbopt.physics.search_settings import _BL_POINTS, _CERTIFY_RTOL, _NEWTON_STEPS, _STARTS

    lengths = np.ascontiguousarray(lengths_m, dtype=np.float64)
    b, n_seg = lengths.shape
    omega = np.ascontiguousarray(np.atleast_2d(omega), dtype=np.float64)
    f = omega.shape[1]
    nodes, var, blocks = _damper_inputs(damper_nodes, damper_blocks, damper_variant, b, 1)
    load = np.ascontiguousarray(load, dtype=np.complex128)
    x0 = np.ascontiguousarray(np.atleast_2d(log_zeta0), dtype=np.float64)
    log_k = np.ascontiguousarray(np.atleast_2d(log_k), dtype=np.float64)
    out = dict(nodal=np.empty((b, f, 2 * (n_seg + 1)), np.complex128),
               curv=np.empty((b, f, 2), np.complex128), famp=np.empty((b, f)),
               alpha=np.empty((b, f), np.complex128), beta=np.empty((b, f), np.complex128),
               ei=np.empty((b, f), np.complex128), x=np.empty((b, f)),
               iterations=np.empty((b, f), np.int64), exact_solves=np.empty((b, f), np.int64),
               loop=np.empty((b, f, 2)))
    search = np.array([_STARTS, _NEWTON_STEPS, _BL_POINTS, _CERTIFY_RTOL], np.float64)
    _fixed_point_exact_pass(lengths, omega, float(tension_n), float(bending_stiffness_n_m2),
                            float(mass_per_length_kg_m), log_k, float(exponent),
                            float(diameter_m), x0, nodes, var, blocks, load,
                            float(support_stiffness), float(tol), int(max_iter), search,
                            *out.values())
    return out


def fixed_point_pass(lengths_m, omega, tension_n, bending_stiffness_n_m2, mass_per_length_kg_m,
                     log_k, exponent, diameter_m, log_zeta0, damper_nodes, damper_blocks, load,
                     support_stiffness, tol, max_iter, linear_tol=1e-10, damper_variant=None):
    """Amplitude-dependent self-damping per layout and frequency, each point on its own: the
    damping ratio zeta = K(f) Y^exponent (Y = 2 A / D, A the amplitude's lower bound) at its
    fixed point, by the secant steps of :func:`sbopt.problems.evaluator._damping_fixed_point`
    on ln zeta, to |residual| <= tol, each frequency started from the previous one's fixed
    point (the first from log_zeta0); where the next iterate x' lies so close to the last two,
    x and x_prev, that ``|(x' - x)(x' - x_prev)| <= linear_tol``, its outputs are the line
    through theirs (so good to about linear_tol relative) and it is taken without a solve if
    its residual meets tol. omega ``(F,)`` rad/s ascending; log_k ``(F,)`` ln K;
    log_zeta0 ``(B or 1, F)`` the start. Returns nodal ``(B, F, 2N)``, end curvatures
    ``(B, F, 2)``, the amplitude bound ``(B, F)`` m, alpha, beta, complex EI and ln zeta
    ``(B, F)`` at the fixed point, the iterations per point (-1: not converged) and the
    free-loop slopes next to the supports ``(B, F, 2)`` rad, as a dict. damper_variant: as
    :func:`grid_pass`."""
    lengths = np.ascontiguousarray(lengths_m, dtype=np.float64)
    b, n_seg = lengths.shape
    omega = np.ascontiguousarray(np.ravel(omega), dtype=np.float64)
    f = omega.size
    nodes, var, blocks = _damper_inputs(damper_nodes, damper_blocks, damper_variant, b, f)
    load = np.ascontiguousarray(load, dtype=np.complex128)
    x0 = np.ascontiguousarray(np.atleast_2d(log_zeta0), dtype=np.float64)
    out = dict(nodal=np.empty((b, f, 2 * (n_seg + 1)), np.complex128),
               curv=np.empty((b, f, 2), np.complex128), famp=np.empty((b, f)),
               alpha=np.empty((b, f), np.complex128), beta=np.empty((b, f), np.complex128),
               ei=np.empty((b, f), np.complex128), x=np.empty((b, f)),
               iterations=np.empty((b, f), np.int64), loop=np.empty((b, f, 2)))
    _fixed_point_pass(lengths, omega, float(tension_n), float(bending_stiffness_n_m2),
                      float(mass_per_length_kg_m), np.ascontiguousarray(log_k, np.float64),
                      float(exponent), float(diameter_m), x0, nodes, var, blocks, load,
                      float(support_stiffness), float(tol), float(linear_tol), int(max_iter),
                      *out.values())
    return out


def newton_pass(lengths_m, omega, mu0, scale, cap, tension_n, bending_stiffness_n_m2,
                mass_per_length_kg_m, damper_nodes, damper_blocks, support_stiffness, rtol,
                max_iterations):
    """The coupled EBM's secant iteration for the resonant mass shift, per row on its own
    (:func:`sbopt.physics.ebm_coupled._newton`, same steps): mu ``(M,)``, converged ``(M,)``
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
