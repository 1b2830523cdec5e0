"""One frequency point of the exact span model, compiled: what
:func:`sbopt.physics.span_model.batch.solve` and the fast amplitude bound of
:func:`sbopt.physics.span_model.beam.segment_max_abs` do with whole arrays, for one layout at one
frequency, with no temporaries. Each segment's exact dynamic stiffness
(:func:`sbopt.physics.span_model.beam.stiffness_from_half`), the block tridiagonal elimination of
the chain (:func:`sbopt.physics.span_model.batch.chain_solve`), the end curvatures and the antinode
amplitude's lower bound and its candidates. The passes over grids (:mod:`.grid_pass`,
:mod:`.fixed_point`, :mod:`.chain_roots`) inline these functions; numba compiles them (cached on
disk after the first call).

Scope: nodal loads (no distributed load). The array code stays the reference, and
tests/physics/span_model/test_batch.py holds the two together (objectives to 1e-9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import (_FAST, _NUMPY, _abs2, atan2, cexp, csqrt, recip,
                                               sincos)
from sbopt.physics.kernels.antinode_search import _search_work

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52", "antinode_search.py": "f4bd4d7aa7fe6cff"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails
until these are updated, and updating them changes this file, which invalidates its cache."""

__all__ = ["wavenumber_pass"]


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _work(n_seg):
    """The grid pass's work arrays: per node (inverse Schur complement q00 q01 q10 q11, the
    coupling block to the next node u00 u01 u10 u11, the eliminated load y0 y1, the solution
    x0 x1); per segment (scaled sin, cos, tanh(beta c), 1/ds, 1/da, exp(-2 beta c), then for
    the amplitude bound exp(i arg) of the larger of C+ and C-, b+, b-, 1 / (1 + exp(-2 beta
    c)), then the field coefficients a_s, b_s, a_a, b_a of
    :func:`sbopt.physics.span_model.beam._coefficients`); per segment (the circular part's scaling
    shift, its |C+|, |C-| scaled, the touching points' phase xi0 m); per touching point (its upper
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
    (:func:`sbopt.physics.span_model.batch.conductor_wavenumbers`): omega rad/s, loss_factor eta (on
    T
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
    there, as :func:`sbopt.physics.span_model.strain.loop_slope_rad`."""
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
    entries (:func:`sbopt.physics.span_model.beam.stiffness_from_half`, ``distinct=True``) d00, p01,
    d11,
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
