"""The exact antinode amplitude search, compiled: the field at the search's points
(:func:`field_points`, as :func:`sbopt.physics.span_model.beam._field_xi`) and the search's
sampled maxima with their Newton polish (:func:`search_points`, as
:func:`sbopt.physics.span_model.beam._search_array`). Compiled by numba (cached on disk).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import _FAST, _NUMPY, _abs2, _cabs, cexp, recip, sincos

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails
until these are updated, and updating them changes this file, which invalidates its cache."""

__all__ = ["field_points", "search_points"]


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _field3(al, be, cc, sh, iden, e2sh, e2bc, a_s, b_s, a_a, b_a, off, x, nder):
    """w + off, w', w'' (the first nder; the others 0) of a segment at xi = x m from its
    centre (:func:`sbopt.physics.span_model.beam._field_xi`): e2sh = exp(-2 shift) (0: not used),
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
    :func:`sbopt.physics.span_model.beam._field_xi`. Per-entry coefficients ``(N,)``; xi ``(N, K)``
    m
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
    """xs[:k] = :func:`sbopt.physics.span_model.beam._region_points` of one entry (n_loop uniform
    points over [a, b] and n_bl across the boundary layer at a and/or b), sorted; returns k."""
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
    :func:`sbopt.physics.span_model.beam._exact_max_abs` does for one entry: the whole segment as
    one region when short; else both end regions (two loops and the boundary layer) and the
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
    amplitude; its lower bound is best), as :func:`sbopt.physics.span_model.beam.span_max_abs`: the
    exact search runs on the segments whose upper bound
    (:func:`sbopt.physics.span_model.beam.segment_bound`) exceeds the best lower bound."""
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
    centre, sorted, inside ``[lo, hi]``), as :func:`sbopt.physics.span_model.beam._search_array`:
    the n_starts best sampled local maxima (by the vertex of the parabola through their samples)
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
