"""Aeolian excitation: Strouhal frequency and loop lengths (thesis Section 5.2, corrected)."""

from __future__ import annotations

import numpy as np

__all__ = ["strouhal_frequency_hz", "wind_speed_m_s", "loop_length_string_m",
           "loop_length_taut_beam_m"]


def strouhal_frequency_hz(wind_speed_m_s, diameter_m, strouhal_number=0.2):
    """Vortex-shedding frequency ``f_s = S v / D``, Hz (thesis Eq 5.2).

    wind_speed_m_s: m/s. diameter_m: conductor diameter, m. strouhal_number: S (0.185-0.2).
    """
    return strouhal_number * np.asarray(wind_speed_m_s, dtype=float) / diameter_m


def wind_speed_m_s(frequency_hz, diameter_m, strouhal_number=0.2):
    """Wind speed (m/s) whose Strouhal frequency is frequency_hz (Hz)."""
    return np.asarray(frequency_hz, dtype=float) * diameter_m / strouhal_number


def loop_length_string_m(frequency_hz, tension_n, mass_per_length_kg_m):
    """Half wavelength of a taut string, ``sqrt(T/m) / (2 f)``, m.

    The thesis's quoted 4.6 / 2.3 / 1.32 m loops (2 / 4 / 7 m/s) are these.
    """
    return np.sqrt(tension_n / mass_per_length_kg_m) / (2.0 * np.asarray(frequency_hz, float))


def loop_length_taut_beam_m(frequency_hz, tension_n, mass_per_length_kg_m, bending_stiffness_n_m2):
    """Loop length of a tensioned beam, m: the positive root of thesis Eq 5.4.

    ``lambda = sqrt((a + sqrt(a^2 + pi^2 EI / (m f^2))) / 2)``, ``a = T / (4 m f^2)``
    (the printed Eq 5.5 drops m).
    """
    f = np.asarray(frequency_hz, dtype=float)
    m = mass_per_length_kg_m
    a = tension_n / (4.0 * m * f**2)
    return np.sqrt(0.5 * (a + np.sqrt(a**2 + np.pi**2 * bending_stiffness_n_m2 / (m * f**2))))
