"""Single-mode resonance of a taut span under amplitude-dependent self-damping.

A sine mode of a pinned span of length L (shape 1 at its antinodes, modal mass ``M = m L / 2``)
driven at resonance by a modal force P, with the span model's hysteretic damping (loss factor
``eta = 2 zeta`` on T and EI), reaches the antinode amplitude (zero-to-peak)
``A = P / (eta M omega^2) = P / (zeta m L omega^2)``. With a damping ratio that grows with
amplitude (the thesis's Eq 2.8, every ``P/L = k y^l f^m / T^n`` law with l > 1) that is the
balance ``zeta(A) A = P / (m L omega^2)``, solved here.

It bounds how narrow a resonance peak can be. A damper adds damping to a mode and lowers its
peak: with total ratio ``zeta_t = zeta(A_p) + zeta_d`` the peak is ``A_p = P / (zeta_t m L
omega^2)``, so ``zeta_t A_p = zeta(A) A`` and, ``zeta(A) A`` growing with A, ``A_p <= A`` and
``zeta_t >= zeta(A)``: no layout's peak of that mode is narrower than the bare span's own
(to the extent the dampers leave the mode's shape, mass and force as they are).

The balance is the exact span's limit for a standing wave, while ``q = zeta n pi / 2`` (the
waves' decay over half the span, n the mode number) is small. Where q nears 1 (the upper band
of a long span) the other modes' in-phase share adds to the resonant one in quadrature and
the exact amplitude is larger, by up to about ``(1 + q^2)^(1 / (2 (1 + beta)))`` for
``zeta ~ Y^beta``: the balance then gives a lower bound, and so a narrower bandwidth than the
span's own.
"""

from __future__ import annotations

import numpy as np

from sbopt.physics.span_model.conductor import Conductor

__all__ = ["resonant_amplitude_m", "point_force_modal_force_n", "uniform_load_modal_force_n"]


def resonant_amplitude_m(law, frequency_hz, modal_force_n, conductor: Conductor,
                         tension_n: float, length_m: float) -> np.ndarray:
    """Antinode amplitude (m, zero-to-peak) of a bare span's mode at resonance, per frequency.

    law: the conductor's damping law (``damping_ratio(f Hz, Y peak-to-peak / D, T N)``).
    frequency_hz: mode frequencies, Hz. modal_force_n: modal force P per frequency, N (the
    force's work on the mode shape normalised to 1 at its antinodes). tension_n: N. length_m:
    span length, m. Solves ``zeta(2A/D) A = P / (m L omega^2)`` by bisection on ln A over
    1e-6 D to 1e3 D (clipped there); the law's ``zeta A`` must grow with A.
    """
    f = np.asarray(frequency_hz, dtype=float)
    p = np.broadcast_to(np.asarray(modal_force_n, dtype=float), f.shape)
    if np.any(~np.isfinite(f) | (f <= 0)) or np.any(~np.isfinite(p) | (p < 0)):
        raise ValueError("frequencies must be positive and modal forces finite and >= 0")
    d = conductor.diameter_m
    target = p / (conductor.mass_per_length_kg_m * length_m * (2 * np.pi * f) ** 2)
    lo = np.full(f.shape, np.log(1e-6 * d))
    hi = np.full(f.shape, np.log(1e3 * d))
    for _ in range(60):  # the bracket shrinks 2^60-fold: far below rounding in ln A
        mid = 0.5 * (lo + hi)
        a = np.exp(mid)
        above = np.asarray(law.damping_ratio(f, 2 * a / d, tension_n)) * a > target
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    return np.exp(0.5 * (lo + hi))


def point_force_modal_force_n(amplitude_n: float, frequency_hz) -> np.ndarray:
    """Modal force (N) of a point force of amplitude_n N on the modes it drives hardest: at
    their antinodes, the whole force (a mid-span force on every odd mode)."""
    return np.full(np.shape(frequency_hz), float(amplitude_n))


def uniform_load_modal_force_n(load_n_per_m, frequency_hz, tension_n: float,
                               conductor: Conductor, length_m: float) -> np.ndarray:
    """Modal force (N) of a uniform load (N/m, per frequency) on an odd sine mode of a pinned
    span: ``2 q L / (n pi)`` with ``n = 2 L f / c`` the mode number of frequency f (Hz) and
    ``c = sqrt(T / m)`` the wave speed."""
    f = np.asarray(frequency_hz, dtype=float)
    c = np.sqrt(tension_n / conductor.mass_per_length_kg_m)
    n = 2.0 * length_m * f / c
    return 2.0 * np.asarray(load_n_per_m, dtype=float) * length_m / (n * np.pi)
