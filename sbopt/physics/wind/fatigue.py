"""Fatigue of the outer aluminium wires at the suspension clamp: safe border line, Weibull wind
and Miner's rule (CIGRE/EPRI safe border line constants, from a secondary source).

Safe border line ``sigma_a = A N^b`` (MPa, Poffenberger-Swart idealised stress amplitude):
multi-layer ACSR ``450 N^-0.2`` up to 1.56e7 cycles, then ``263 N^-0.17``; single-layer ACSR
``730 N^-0.2`` up to 2e7, then ``430 N^-0.17``. Wind speeds follow a Weibull distribution
``F(v) = 1 - exp(-(v/c)^k)``; a vibration at frequency f for a fraction of the year gives
``f * 3600 * 8766 * fraction`` cycles. Miner's rule sums the damage ``n / N``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SAFE_BORDER_LINE", "cycles_to_failure", "weibull_fraction", "yearly_damage"]

# (A1, b1, N_knee, A2, b2), sigma in MPa
SAFE_BORDER_LINE = {"multi-layer": (450.0, -0.2, 1.56e7, 263.0, -0.17),
                    "single-layer": (730.0, -0.2, 2.0e7, 430.0, -0.17)}
HOURS_PER_YEAR = 8766.0


def cycles_to_failure(stress_mpa, layers: str = "multi-layer"):
    """Cycles N at which the safe border line reaches stress amplitude stress_mpa (MPa).

    The two published branches do not meet at the knee (450 N^-0.2 and 263 N^-0.17 differ by
    4 % there): between them N is held at the knee, so N(sigma) is monotone.
    """
    a1, b1, knee, a2, b2 = SAFE_BORDER_LINE[layers]
    s = np.maximum(np.asarray(stress_mpa, dtype=float), 1e-12)
    n1 = (s / a1) ** (1.0 / b1)
    n2 = (s / a2) ** (1.0 / b2)
    return np.where(s >= a1 * knee**b1, n1, np.maximum(n2, knee))


def weibull_fraction(v_lo_m_s, v_hi_m_s, shape: float, scale_m_s: float):
    """Fraction of time with wind speed in [v_lo, v_hi) m/s for a Weibull(k = shape, c = scale)."""
    cdf = lambda v: 1.0 - np.exp(-(np.asarray(v, float) / scale_m_s) ** shape)  # noqa: E731
    return cdf(v_hi_m_s) - cdf(v_lo_m_s)


def yearly_damage(frequency_hz, stress_mpa, wind_speed_m_s, shape: float, scale_m_s: float,
                  layers: str = "multi-layer", time_fraction: float = 1.0):
    """Miner damage per year (dimensionless) of vibrations along a band (arrays ``(..., F)``).

    Each frequency stands for the wind speeds halfway to its neighbours; time_fraction: share
    of those hours with aeolian vibration (steady, laminar wind).
    """
    v = np.asarray(wind_speed_m_s, dtype=float)
    edges = np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]])
    hours = weibull_fraction(edges[:-1], edges[1:], shape, scale_m_s) * HOURS_PER_YEAR \
        * time_fraction
    cycles = np.asarray(frequency_hz, dtype=float) * 3600.0 * hours
    return np.sum(cycles / cycles_to_failure(stress_mpa, layers), axis=-1)
