"""Virtual forced-response test of a damper on a shaker (IEC 61897, IEEE 664; thesis Ch. 2).

The clamp is driven in translation at a constant velocity amplitude V (its rotation held, as on
a shaker table) over a frequency range. Outputs per frequency: the clamp force F (N), the
impedance ``Z = F / V`` (N s/m, magnitude and phase), the dissipated power
``P = 1/2 Re(Z) V^2`` (W, thesis Eq 2.1) and the equivalent viscous coefficient
``c_d = E_d omega / (pi V^2)`` with ``E_d = P / f`` (thesis Eqs 2.2-2.3), which equals Re(Z).
Resonances are the peaks of c_d (four for an asymmetric double-beam damper).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DamperTest", "damper_test"]


@dataclass(frozen=True)
class DamperTest:
    """frequency_hz, force_n (complex), impedance_n_s_m (complex), power_w, c_eq_n_s_m,
    resonances_hz (refined peaks of c_eq), velocity_m_s."""

    frequency_hz: np.ndarray
    force_n: np.ndarray
    impedance_n_s_m: np.ndarray
    power_w: np.ndarray
    c_eq_n_s_m: np.ndarray
    resonances_hz: np.ndarray
    velocity_m_s: float


def damper_test(damper, frequency_hz, velocity_m_s: float = 0.1) -> DamperTest:
    """Drive the clamp at velocity_m_s (m/s amplitude) at each frequency (Hz)."""
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if np.any(f <= 0) or not np.isfinite(velocity_m_s) or velocity_m_s <= 0:
        raise ValueError("frequencies and velocity must be > 0")
    omega = 2 * np.pi * f
    d00 = damper.clamp_stiffness(omega, 1)[:, 0, 0]
    disp = velocity_m_s / (1j * omega)
    force = d00 * disp
    z = force / velocity_m_s
    power = 0.5 * z.real * velocity_m_s**2
    energy = power / f
    c_eq = energy * omega / (np.pi * velocity_m_s**2)
    peaks = []
    for i in range(1, f.size - 1):
        if c_eq[i] >= c_eq[i - 1] and c_eq[i] > c_eq[i + 1]:
            x, y = f[i - 1:i + 2], c_eq[i - 1:i + 2]
            den = (x[0] - x[1]) * (x[0] - x[2]) * (x[1] - x[2])
            a = (x[2] * (y[1] - y[0]) + x[1] * (y[0] - y[2]) + x[0] * (y[2] - y[1])) / den
            b = (x[2]**2 * (y[0] - y[1]) + x[1]**2 * (y[2] - y[0]) + x[0]**2 * (y[1] - y[2])) / den
            peaks.append(-b / (2 * a) if a < 0 else f[i])
    return DamperTest(f, force, z, power, c_eq, np.asarray(peaks), float(velocity_m_s))
