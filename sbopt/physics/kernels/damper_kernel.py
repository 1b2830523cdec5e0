"""Compiled clamp stiffness of a double-beam Stockbridge damper, frequency by frequency.

What :meth:`sbopt.physics.span_model.dampers.DoubleBeamDamper.clamp_stiffness` does with whole
arrays: each messenger arm's exact segment stiffness (the chain kernel's segment,
:func:`sbopt.physics.kernels.chain_point._segment`, untensioned), its counterweight's mass and
rotary inertia at the tip, the tip condensed out, the two arms summed in the clamp's frame, and the
clamp's own inertia. A 1000-frequency response on the 27 m span spent half its time in the
array form (about 0.4 ms an arm). The array code stays the reference
(tests/physics/kernels/test_damper_kernel.py holds the two together).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbopt.physics.kernels.chain_point import _segment
from sbopt.physics.kernels.kernel_math import _FAST, _NUMPY, csqrt, recip

__all__ = ["clamp_stiffness_pass"]

_INLINED_SOURCES = {"kernel_math.py": "c9be80809c78ed52", "chain_point.py": "e0cec4cc440ecac5"}
"""sha256 (first 16 hex digits) of the files whose compiled functions or flags are inlined here.
numba's disk cache checks only this file's own time stamp, so a change to one of them alone
would leave stale machine code in the cache; tests/physics/kernels/test_kernel_math.py fails until
these are updated, and updating them changes this file, which invalidates its cache."""


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _arm_root(omega, ei, kappa, length, tip_mass, tip_inertia):
    """The arm's condensed 2x2 root stiffness (r00, r01, r11) in its own frame at omega rad/s:
    ``K_rr - K_rt K_tt^-1 K_tr`` of the segment ``[[d00, -p01, o00, m01], [-p01, d11, -m01,
    o11], [o00, -m01, d00, p01], [m01, o11, p01, d11]]`` (root dofs first) with the tip's
    ``omega^2 (mass, inertia)`` taken off its diagonal. The messenger is untensioned, so both
    wavenumbers are ``sqrt(omega) kappa``, kappa = (m / EI)^(1/4) (principal roots, as
    :func:`sbopt.physics.span_model.beam.wavenumbers` gives at T = 0)."""
    w2 = omega * omega
    al = math.sqrt(omega) * kappa
    d00, p01, d11, o00, m01, o11 = _segment(al, al, al * al, 2.0 * al * al, ei, 0.5 * length)[:6]
    a = d00 - w2 * tip_mass
    c = d11 - w2 * tip_inertia
    rd = recip(a * c - p01 * p01)
    i00, i01, i11 = c * rd, -p01 * rd, a * rd  # K_tt^-1
    # K_rt = [[o00, m01], [-m01, o11]], K_tr its transpose
    x00 = i00 * o00 + i01 * m01  # K_tt^-1 K_tr
    x01 = -i00 * m01 + i01 * o11
    x10 = i01 * o00 + i11 * m01
    x11 = -i01 * m01 + i11 * o11
    r00 = d00 - (o00 * x00 + m01 * x10)
    r01 = -p01 - (o00 * x01 + m01 * x11)
    r11 = d11 - (-m01 * x01 + o11 * x11)
    return r00, r01, r11


@njit(cache=True, fastmath=_FAST, error_model=_NUMPY)
def _clamp_pass(omega, arms, signs, clamp_mass, clamp_inertia, out):
    for f in range(omega.shape[0]):
        w2 = omega[f] * omega[f]
        out[f, 0, 0] = -w2 * clamp_mass
        out[f, 0, 1] = out[f, 1, 0] = 0j
        out[f, 1, 1] = -w2 * clamp_inertia
    for j in range(arms.shape[0]):
        ei = complex(arms[j, 0], arms[j, 1])
        kappa = csqrt(csqrt(arms[j, 2] * recip(ei)))
        sign = signs[j]
        for f in range(omega.shape[0]):
            r00, r01, r11 = _arm_root(omega[f], ei, kappa, arms[j, 3], arms[j, 4], arms[j, 5])
            out[f, 0, 0] += r00
            out[f, 0, 1] += sign * r01
            out[f, 1, 0] += sign * r01
            out[f, 1, 1] += r11


def clamp_stiffness_pass(omega, arms, clamp_mass_kg, clamp_inertia_kg_m2):
    """``omega.shape + (2, 2)`` clamp stiffness (N/m, N, N m) of a damper at omega (rad/s).

    arms: per arm ``(direction, EI, eta, mass per length, length, tip mass, tip rotary
    inertia)`` in N m^2, -, kg/m, m, kg, kg m^2, direction +1 for an arm pointing towards +x.
    clamp_inertia_kg_m2: what the clamp's rotation carries besides the arms (h^2 Md + Jc)."""
    w = np.asarray(omega, dtype=float)
    table = np.array([[ei, ei * eta, mu, length, m, i] for _, ei, eta, mu, length, m, i in arms],
                     dtype=float).reshape(-1, 6)
    signs = np.array([a[0] for a in arms], dtype=float)
    out = np.empty((w.size, 2, 2), np.complex128)
    _clamp_pass(np.ascontiguousarray(w.ravel()), table, signs, float(clamp_mass_kg),
                float(clamp_inertia_kg_m2), out)
    return out.reshape(w.shape + (2, 2))
