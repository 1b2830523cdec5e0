"""Compiled energy balance of the coupled EBM, two passes:

- :func:`balance_pass`: per (layout, frequency) row, the largest root of a sum of powers
  ``sum_j c_j y^p_j`` (W) in the antinode scale y, as
  :func:`sbopt.physics.wind.ebm_coupled.balance_loops` finds it with whole arrays (the reference):
  the same log grid and the same bracket (the largest sign change from + to -), then Newton
  steps in log y (the derivative from the same powers, bisection where a step would leave the
  bracket) where the reference takes Illinois steps: about 4 evaluations a row instead of 8,
  the same root to rounding.
- :func:`loop_moments`: the integrals over the span of the powers of the loops' crest
  amplitudes, by the Gauss points of :meth:`sbopt.physics.wind.ebm_coupled.LoopEnvelope.arrays`
  (the reference).

Compiled by numba (cached on disk); tests/physics/kernels/test_balance_kernel.py holds both to their
references.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import _FAST

__all__ = ["balance_pass", "loop_moments"]

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails until
these are updated, and updating them changes this file, which invalidates its cache."""


def _exponents(exponents):
    """The exponents as float64 and, for each, itself where it is a whole number 0-8 (taken by
    products in the kernels) or -1 (taken by exp and log)."""
    p = np.ascontiguousarray(exponents, dtype=np.float64)
    whole = (p == np.round(p)) & (p >= 0) & (p <= 8)
    return p, np.where(whole, np.round(p), -1).astype(np.int64)


@njit(cache=True, inline="always", fastmath=_FAST)
def _net_slope(coef, r, exponents, integer, x, powers):
    """``sum_j coef[r, j] y^p_j`` at y = exp(x), integer exponents by products (powers: work),
    and its derivative in x, ``sum_j p_j coef[r, j] y^p_j``."""
    y = math.exp(x)
    powers[0] = 1.0
    for i in range(1, powers.shape[0]):
        powers[i] = powers[i - 1] * y
    out = 0.0
    slope = 0.0
    for j in range(exponents.shape[0]):
        if integer[j] >= 0:
            term = coef[r, j] * powers[integer[j]]
        else:
            term = coef[r, j] * math.exp(exponents[j] * x)
        out += term
        slope += exponents[j] * term
    return out, slope


@njit(cache=True, fastmath=_FAST)
def _balance_pass(coef, exponents, integer, y_max, log_ratio, grid_power, max_steps, out):
    n_rows, n_terms = coef.shape
    n_grid = log_ratio.shape[0]
    top_int = 0
    for j in range(n_terms):
        top_int = max(top_int, integer[j])
    powers = np.empty(top_int + 1, np.float64)
    h = np.empty(n_grid, np.float64)
    scaled = np.empty(n_terms, np.float64)
    for r in range(n_rows):
        ym = y_max[r]
        lym = math.log(ym)
        powers[0] = 1.0
        for i in range(1, powers.shape[0]):
            powers[i] = powers[i - 1] * ym
        for j in range(n_terms):
            scaled[j] = coef[r, j] * (powers[integer[j]] if integer[j] >= 0
                                      else math.exp(exponents[j] * lym))
        # the grid from the top down, only as far as the largest + to - change
        h_top = 0.0
        for j in range(n_terms):
            h_top += scaled[j] * grid_power[j, n_grid - 1]
        if h_top > 0.0:  # the wind still wins at the end of the curve's range
            out[r] = ym
            continue
        h[n_grid - 1] = h_top
        last = -1
        for k in range(n_grid - 2, -1, -1):
            s = 0.0
            for j in range(n_terms):
                s += scaled[j] * grid_power[j, k]
            h[k] = s
            if s > 0.0 and h[k + 1] <= 0.0:
                last = k
                break
        if last < 0:
            out[r] = 0.0
            continue
        lo, hi = lym + log_ratio[last], lym + log_ratio[last + 1]
        hlo, hhi = h[last], h[last + 1]
        # from the regula falsi point, Newton steps in x = log y (h' from the same powers),
        # kept inside the bracket (bisection where a step would leave it)
        den = hlo - hhi if hlo != hhi else 1.0
        x = min(max(lo + (hi - lo) * hlo / den, lo), hi)
        if not math.isfinite(x):
            x = 0.5 * (lo + hi)
        for _ in range(max_steps):
            hx, slope = _net_slope(coef, r, exponents, integer, x, powers)
            if hx == 0.0:
                break
            if hx > 0.0:
                lo = x
            else:
                hi = x
            step = -hx / slope
            if abs(step) <= 1e-12:  # converged: the error after it is ~ step^2
                x = min(max(x + step, lo), hi)
                break
            x_new = x + step
            if not (lo < x_new < hi):  # (also a NaN step)
                x_new = 0.5 * (lo + hi)
            x = x_new
            if hi - lo <= 1e-14:
                break
        out[r] = math.exp(x)


def balance_pass(coefficients, exponents, y_max_m, n_grid, max_steps):
    """Largest antinode scale y0 (m) where ``sum_j coefficients[r, j] y^exponents[j]`` (W)
    changes sign from + to -, per row ``(R,)``, on the log grid ``y_max geomspace(1e-6, 1,
    n_grid)`` and then by safeguarded Newton steps in log y to rounding (a step under 1e-12
    ends it: the error after it is of its square); y_max where the sum is still
    positive at y_max, 0 where it never changes sign. coefficients ``(R, J)`` W/m^p;
    exponents ``(J,)``; y_max_m ``(R,)`` m."""
    coef = np.ascontiguousarray(coefficients, dtype=np.float64)
    p, integer = _exponents(exponents)
    ratio = np.geomspace(1e-6, 1.0, n_grid)
    out = np.empty(coef.shape[0], np.float64)
    _balance_pass(coef, p, integer, np.ascontiguousarray(y_max_m, dtype=np.float64),
                  np.log(ratio), np.ascontiguousarray(ratio[None, :] ** p[:, None]),
                  int(max_steps), out)
    return out


@njit(cache=True, inline="always", fastmath=_FAST)
def _accumulate(e, w, exponents, integer, powers, out, b, f):
    """Add w e^p for every exponent p to out[b, f, :] (e >= 0; the others by the C library's
    pow: one call, where exp of p log e took two, and every call saves the registers)."""
    for i in range(1, powers.shape[0]):
        powers[i] = powers[i - 1] * e
    for j in range(exponents.shape[0]):
        if integer[j] >= 0:
            out[b, f, j] += w * powers[integer[j]]
        else:
            out[b, f, j] += w * math.pow(e, exponents[j])


@njit(cache=True, inline="always", fastmath=_FAST)
def _envelope_pair(ap, am, ai, sh, e2sh, xi):
    """The envelope ``ap exp(-ai x - sh) + am exp(ai x - sh)`` at x = xi and x = -xi: g1 g2 =
    exp(-2 shift) (e2sh), so one exponential serves both where neither that product nor g1
    underflows (|ai xi| <= shift, so g1 >= exp(-2 shift)); e2sh = 0: both directly."""
    g1 = math.exp(-ai * xi - sh)
    g2 = e2sh / g1 if e2sh > 0.0 and g1 > 1e-250 else math.exp(ai * xi - sh)
    return ap * g1 + am * g2, ap * g2 + am * g1


@njit(cache=True, fastmath=_FAST)
def _loop_moments(plus, minus, shift, decay, half_length, xg, wg, xs, ws, exponents, integer,
                  out, e_max):
    n_b, n_f, n_s = plus.shape
    n_j = exponents.shape[0]
    n_g = xg.shape[0]
    top_int = 0
    p_max = 0.0
    for j in range(n_j):
        top_int = max(top_int, integer[j])
        p_max = max(p_max, abs(exponents[j]))
    powers = np.empty(top_int + 1, np.float64)
    powers[0] = 1.0
    for b in range(n_b):
        for f in range(n_f):
            for j in range(n_j):
                out[b, f, j] = 0.0
            largest = 0.0
            ai = decay[b, f]
            for s in range(n_s):
                c = half_length[b, s]
                ap, am, sh = plus[b, f, s], minus[b, f, s], shift[b, f, s]
                e2sh = math.exp(-2.0 * sh) if sh < 300.0 else 0.0  # (_envelope_pair)
                # the powers of an envelope that varies by under 5 % (over the powers taken)
                # on the segment by the short rule (xs, ws: its error there ~ 3e-7 0.05^8
                # relative), the largest value at the long rule's points as always
                short = p_max * abs(ai) * c <= 0.05
                # the rules are symmetric (point n - 1 - k is minus point k, same weight): each
                # pair of points from one call. The envelope is convex (ap, am >= 0), so its
                # largest value at the points is at the outermost pair: on a short segment
                # that pair alone
                for k in range(1 if short else n_g // 2):
                    e, e_minus = _envelope_pair(ap, am, ai, sh, e2sh, c * xg[k])
                    largest = max(largest, e, e_minus)
                    if not short:
                        _accumulate(e, c * wg[k], exponents, integer, powers, out, b, f)
                        _accumulate(e_minus, c * wg[k], exponents, integer, powers, out, b, f)
                for k in range(xs.shape[0] // 2 if short else 0):
                    e, e_minus = _envelope_pair(ap, am, ai, sh, e2sh, c * xs[k])
                    _accumulate(e, c * ws[k], exponents, integer, powers, out, b, f)
                    _accumulate(e_minus, c * ws[k], exponents, integer, powers, out, b, f)
            e_max[b, f] = largest


_SHORT_GAUSS = np.polynomial.legendre.leggauss(4)
"""The 4-point Gauss-Legendre rule for the powers on a segment where the envelope is nearly
constant (:func:`loop_moments`)."""


def loop_moments(plus, minus, shift, decay, half_length, gauss, exponents):
    """``(moments (B, F, J), largest envelope (B, F))``: the integrals over the segments of
    the envelope ``plus exp(-decay xi - shift) + minus exp(decay xi - shift)`` raised to each
    of exponents ``(J,)``, by the Gauss-Legendre rule gauss = (points, weights) on each
    segment (an even number of points, symmetric), and its largest value at those points
    (the outermost pair's: the envelope is convex, plus and minus being >= 0).
    Where the powers vary by under 5 % over a segment (``max |p| |decay| c <= 0.05``, c its
    half length: the short end segments) they are integrated by a 4-point rule, exact there
    to about 1e-17 (the reference, :meth:`LoopEnvelope.arrays` summed, uses gauss throughout).
    plus, minus, shift ``(B, F, S)``; decay ``(B, F)`` 1/m; half_length ``(B, S)`` m."""
    order = np.argsort(gauss[0], kind="stable")  # ascending: the outermost pair first
    gauss = (np.asarray(gauss[0])[order], np.asarray(gauss[1])[order])
    if len(gauss[0]) % 2 or not np.allclose(gauss[0], -gauss[0][::-1], rtol=0, atol=1e-15):
        raise ValueError("loop_moments needs a symmetric rule with an even number of points")
    p, integer = _exponents(exponents)
    b, f, n_s = np.shape(plus)
    out = np.empty((b, f, p.size), np.float64)
    e_max = np.empty((b, f), np.float64)
    c64 = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    xs, ws = _SHORT_GAUSS
    _loop_moments(c64(plus), c64(minus), c64(shift), c64(decay), c64(half_length),
                  c64(gauss[0]), c64(gauss[1]), xs, ws, p, integer, out, e_max)
    return out, e_max
