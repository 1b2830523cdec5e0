"""Bending strain of a conductor at a clamp, by the relations used in industry practice.

All strains are zero-to-peak and dimensionless (multiply by 1e6 for microstrain). The pinned
span model gives the free-loop slope ``theta`` at a suspension point; a real suspension clamp
holds the conductor, and the tensioned-beam boundary layer turns that slope into curvature
``sqrt(T/EI) theta`` (physics notes section 5).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "fymax_strain",
    "boundary_layer_strain",
    "poffenberger_swart_amplitude_m",
    "poffenberger_swart_strain",
    "curvature_strain",
    "legacy_thesis_strain",
    "POFFENBERGER_SWART_DISTANCE_M",
]

POFFENBERGER_SWART_DISTANCE_M = 0.089
"""Distance from the last point of contact at which Y_b is measured (IEEE practice), m."""


def fymax_strain(frequency_hz, antinode_amplitude_m, diameter_m, mass_per_length_kg_m,
                 bending_stiffness_n_m2):
    """``eps = pi d f y_max sqrt(m / EI)``; y_max zero-to-peak antinode amplitude (m), f Hz."""
    return (np.pi * diameter_m * np.asarray(frequency_hz) * np.asarray(antinode_amplitude_m)
            * np.sqrt(mass_per_length_kg_m / bending_stiffness_n_m2))


def boundary_layer_strain(slope_rad, diameter_m, tension_n, bending_stiffness_n_m2):
    """Exact clamp boundary layer: ``eps = (d/2) sqrt(T/EI) |theta|``; theta free-loop slope, rad."""
    return 0.5 * diameter_m * np.sqrt(tension_n / bending_stiffness_n_m2) * np.abs(slope_rad)


def poffenberger_swart_amplitude_m(slope_rad, tension_n, bending_stiffness_n_m2,
                                   distance_m=POFFENBERGER_SWART_DISTANCE_M):
    """Peak-to-peak displacement Y_b (m) at distance_m from a clamp, from the free-loop slope.

    Clamped tensioned-beam boundary layer: ``w = theta (x - (1 - exp(-p x)) / p)``,
    ``p = sqrt(T/EI)``; Y_b = 2 |w(distance_m)|.
    """
    p = np.sqrt(tension_n / bending_stiffness_n_m2)
    x = distance_m
    return 2.0 * np.abs(slope_rad) * (p * x - 1.0 + np.exp(-p * x)) / p


def poffenberger_swart_strain(amplitude_pp_m, wire_diameter_m, tension_n, bending_stiffness_n_m2,
                              distance_m=POFFENBERGER_SWART_DISTANCE_M):
    """Outer-wire strain from Y_b: ``sigma_a / E_a = d_a p^2 Y_b / (4 (exp(-p x) - 1 + p x))``.

    amplitude_pp_m: Y_b peak-to-peak at distance_m (m). wire_diameter_m: outer-layer wire d_a, m.
    Multiply by the wire's Young's modulus (Pa) for the Poffenberger-Swart stress.
    """
    p = np.sqrt(tension_n / bending_stiffness_n_m2)
    x = distance_m
    return wire_diameter_m * p**2 * np.asarray(amplitude_pp_m) / (4.0 * (np.exp(-p * x) - 1 + p * x))


def curvature_strain(curvature_per_m, diameter_m):
    """Outer-fibre strain from the conductor curvature w'' (1/m): ``eps = (d/2) |w''|``."""
    return 0.5 * diameter_m * np.abs(curvature_per_m)


def legacy_thesis_strain(frequency_hz, antinode_amplitude_m, diameter_m, mass_per_length_kg_m,
                         tension_n):
    """LEGACY, thesis Section 5.3: ``eps = pi D Y f sqrt(m/T)``, Y = peak-to-peak / D.

    This is the free-loop slope, not a strain; it overstates the clamp strain about 17x for
    Drake at 27.84 kN (physics notes section 5). Offered only to compare with the thesis.
    """
    y_pp_over_d = 2.0 * np.asarray(antinode_amplitude_m) / diameter_m
    return (np.pi * diameter_m * y_pp_over_d * np.asarray(frequency_hz)
            * np.sqrt(mass_per_length_kg_m / tension_n))
