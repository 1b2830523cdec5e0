"""Conductor data and bare-conductor closed forms (thesis Eqs 4.44/5.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Conductor", "bare_span_frequencies_hz"]


@dataclass(frozen=True)
class Conductor:
    """A stranded conductor.

    diameter_m: outer diameter D, m. mass_per_length_kg_m: m, kg/m.
    bending_stiffness_n_m2: EI, N m^2 (a stranded conductor lies between EI_min and EI_max;
    state which one is used). rated_tensile_strength_n: RTS, N (optional).
    outer_wire_diameter_m: d_a of an outer-layer wire, m (optional; Poffenberger-Swart).
    outer_wire_youngs_modulus_pa: E_a of an outer-layer wire, Pa (default aluminium, 68.9 GPa).
    """

    diameter_m: float
    mass_per_length_kg_m: float
    bending_stiffness_n_m2: float
    rated_tensile_strength_n: float | None = None
    name: str | None = None
    outer_wire_diameter_m: float | None = None
    outer_wire_youngs_modulus_pa: float = 68.9e9


def bare_span_frequencies_hz(conductor: Conductor, length_m: float, tension_n: float, modes):
    """Natural frequencies of the pinned-pinned bare span, Hz (thesis Eq 4.44, exact).

    modes: mode numbers n >= 1. ``f_n = n/(2L) sqrt(T/m + (n pi/L)^2 EI/m)``.
    """
    n = np.asarray(modes, dtype=float)
    m = conductor.mass_per_length_kg_m
    return n / (2.0 * length_m) * np.sqrt(
        tension_n / m + (n * np.pi / length_m) ** 2 * conductor.bending_stiffness_n_m2 / m
    )
