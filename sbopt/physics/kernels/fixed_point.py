"""Amplitude-dependent self-damping point by point, compiled: at every layout and frequency the
damping ratio is iterated to the fixed point of the response it gives
(:func:`fixed_point_pass` on the amplitude bound, :func:`fixed_point_exact_pass` on the exact
amplitude), as :func:`sbopt.physics.span_model.batch.solve_grid_fixed_point` does with arrays.
Compiled by numba (cached on disk).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import _FAST, _NUMPY, _cabs
from sbopt.physics.kernels.antinode_search import _exact_amplitude, _polish
from sbopt.physics.kernels.chain_point import (_damper_inputs, _pass_work, _point, _secant_step,
                                               _store, _touching_point, _wavenumbers, _work)

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52",
                    "antinode_search.py": "f4bd4d7aa7fe6cff",
                    "chain_point.py": "e0cec4cc440ecac5"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails
until these are updated, and updating them changes this file, which invalidates its cache."""

__all__ = ["fixed_point_pass", "fixed_point_exact_pass"]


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
    :func:`sbopt.physics.span_model.beam.span_max_abs`), at per-layout frequencies: each point
    iterates on the cheap polished touching points (:func:`_touching_polished`) to |residual| <=
    tol, then runs the exact search once at that solve; where the search finds nothing larger the
    point is done (the amplitude is then exact at the fixed point), else it goes on with an
    exact search at every step. omega ``(B or 1, P)`` rad/s; log_k ``(B or 1, P)``;
    log_zeta0 ``(B or 1, P)``; damper_blocks ``(B or 1, P, nd or V, 2, 2)`` (damper_variant
    as :func:`grid_pass`). Returns the arrays of :func:`fixed_point_pass` (famp the exact
    amplitude) and ``exact_solves`` per point."""
    from sbopt.physics.kernels.search_settings import (_BL_POINTS, _CERTIFY_RTOL, _NEWTON_STEPS,
                                                       _STARTS)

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
