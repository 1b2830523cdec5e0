"""The placement evaluator's grid pass, compiled: one loop over layouts and frequencies that
solves each point (:mod:`.chain_point`) and keeps the end curvatures, the nodal motions and the
antinode amplitude (its bound, or the exact search of :mod:`.antinode_search`). The placement
evaluator's frequency grid is bound by this loop. Compiled by numba (cached on disk).

Scope: nodal loads (no distributed load). The array code
(:func:`sbopt.physics.span_model.batch.solve`) stays the reference;
tests/physics/span_model/test_batch.py holds the two together (objectives to 1e-9).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sbopt.physics.kernels.kernel_math import _FAST, _NUMPY
from sbopt.physics.kernels.antinode_search import _exact_amplitude
from sbopt.physics.kernels.chain_point import _damper_inputs, _pass_work, _point, _store

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52",
                    "antinode_search.py": "f4bd4d7aa7fe6cff",
                    "chain_point.py": "e0cec4cc440ecac5"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails
until these are updated, and updating them changes this file, which invalidates its cache."""

__all__ = ["grid_pass"]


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


def grid_pass(lengths_m, alpha, beta, ei, damper_nodes, damper_blocks, load,
              support_stiffness, amplitude=True, envelope=False, exact_columns=None,
              damper_variant=None):
    """Nodal solution ``(B, F, 2N)`` (m, rad), end curvatures ``(B, F, 2)`` (1/m, w'' at x = 0
    and x = L), the antinode amplitude's lower bound ``(B, F)`` (m) and the free-loop slopes
    next to the supports ``(B, F, 2)`` (rad, zero-to-peak) of a batch.

    lengths_m ``(B, S)`` segment lengths; alpha, beta, ei ``(B or 1, F)`` (1/m, N m^2, from
    :func:`sbopt.physics.span_model.batch.conductor_wavenumbers`, with a mass shift if any);
    damper_nodes ``(B, nd)``; damper_blocks ``(B or 1, F, nd, 2, 2)`` clamp stiffnesses;
    load ``(B or 1, F or 1, 2N)`` generalised nodal forces (N, N m; the held dofs' entries
    are ignored); support_stiffness N m/rad (0, inf or k). amplitude=False: no amplitude
    bound (NaN), which costs more than the rest. envelope=True (with the amplitude): also the
    loops' envelope of every segment, ``|C+|, |C-|`` ``(B, F, S, 2)`` and the shift
    ``(B, F, S)`` of :class:`sbopt.physics.wind.ebm_coupled.LoopEnvelope` (else empty arrays).
    exact_columns: with the amplitude, the frequency columns whose amplitude is exact (the
    largest |w(x)| over the span, as :func:`sbopt.physics.span_model.beam.span_max_abs`) instead of
    the lower bound (default none). damper_variant ``(B or 1, nd)``: the index along
    damper_blocks' third axis of each damper's block (default damper j's is block j), so a
    batch shares a few dampers' blocks ``(B or 1, F, V, 2, 2)`` without gathering them.
    """
    from sbopt.physics.kernels.search_settings import (_BL_POINTS, _CERTIFY_RTOL, _NEWTON_STEPS,
                                                       _STARTS)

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
