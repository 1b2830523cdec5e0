"""Conductor data, stranding and bare-conductor closed forms (thesis Eqs 4.44/5.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Conductor", "WireLayer", "bare_span_frequencies_hz", "MATERIAL_MODULUS_PA"]

MATERIAL_MODULUS_PA = {"aluminium": 68.9e9, "aluminium-alloy": 68.9e9,
                       "aluminium-annealed": 68.9e9, "steel": 206.8e9}
"""Elastic modulus of a single wire by material, Pa: hard-drawn 1350 aluminium and 6201 alloy
10.0e6 psi, galvanised steel core wire 30.0e6 psi (the usual handbook values; the EPRI
Orange Book uses E_a = 69 GPa for the outer aluminium wires). Annealed 1350-O aluminium (ACSS)
takes the same Young's modulus: annealing lowers the yield stress, not the modulus; what ACSS
lacks is a citable *stranded* final modulus (see :mod:`sbopt.catalogues`)."""


@dataclass(frozen=True)
class WireLayer:
    """One layer (or wire group) of a stranded conductor, from the core outwards.

    wires: number of wires. wire_diameter_m: m. youngs_modulus_pa: elastic modulus of one wire,
    Pa. material: a label ("aluminium", "steel", ...).
    """

    wires: int
    wire_diameter_m: float
    youngs_modulus_pa: float
    material: str = ""

    @property
    def min_bending_stiffness_n_m2(self) -> float:
        """n E pi d^4 / 64: every wire bending about its own axis, N m^2."""
        return self.wires * self.youngs_modulus_pa * np.pi * self.wire_diameter_m**4 / 64.0


def layer_radii_m(layers) -> tuple[float, ...] | None:
    """Lay radius (m) of each layer's wire centres, or None when the core is not one wire.

    Concentric layers touching each other: ``r_1 = 0`` for a single centre wire and
    ``r_i = r_{i-1} + (d_{i-1} + d_i) / 2``.
    """
    if not layers or layers[0].wires != 1:
        return None
    radii = [0.0]
    for prev, cur in zip(layers[:-1], layers[1:]):
        radii.append(radii[-1] + 0.5 * (prev.wire_diameter_m + cur.wire_diameter_m))
    return tuple(radii)


@dataclass(frozen=True)
class Conductor:
    """A stranded conductor.

    diameter_m: outer diameter D, m. mass_per_length_kg_m: m, kg/m.
    bending_stiffness_n_m2: EI of the span's dynamics, N m^2 (a stranded conductor lies between
    EI_min and EI_max; the thesis measured 1602 N m^2 for Drake). rated_tensile_strength_n: RTS,
    N (optional). layers: stranding from the core outwards (:class:`WireLayer`), from which
    EI_min, EI_max and the outer wire follow. outer_wire_diameter_m: d_a, m, and
    outer_wire_youngs_modulus_pa: E_a, Pa, of an outer-layer wire (default: the outer layer).
    min_bending_stiffness_n_m2: EI_min, N m^2 (default: sum of n E pi d^4 / 64 over the layers),
    the stiffness with which the conductor bends at a clamp mouth, where the strands slip.
    area_m2: metallic cross-section, m^2 (default: the wires' areas). elastic_modulus_pa: final
    (after creep) modulus of the whole conductor, Pa, and thermal_expansion_per_k: its linear
    expansion coefficient, 1/K: the change-of-state equation needs both.
    """

    diameter_m: float
    mass_per_length_kg_m: float
    bending_stiffness_n_m2: float
    rated_tensile_strength_n: float | None = None
    name: str | None = None
    outer_wire_diameter_m: float | None = None
    outer_wire_youngs_modulus_pa: float | None = None
    layers: tuple[WireLayer, ...] = ()
    min_bending_stiffness_n_m2: float | None = None
    area_m2: float | None = None
    elastic_modulus_pa: float | None = None
    thermal_expansion_per_k: float | None = None

    def __post_init__(self):
        layers = tuple(self.layers)
        object.__setattr__(self, "layers", layers)
        if layers and self.area_m2 is None:
            object.__setattr__(self, "area_m2", float(sum(
                layer.wires * np.pi * layer.wire_diameter_m**2 / 4.0 for layer in layers)))
        if layers:
            if self.outer_wire_diameter_m is None:
                object.__setattr__(self, "outer_wire_diameter_m", layers[-1].wire_diameter_m)
            if self.outer_wire_youngs_modulus_pa is None:
                object.__setattr__(self, "outer_wire_youngs_modulus_pa",
                                   layers[-1].youngs_modulus_pa)
            if self.min_bending_stiffness_n_m2 is None:
                object.__setattr__(self, "min_bending_stiffness_n_m2", float(
                    sum(layer.min_bending_stiffness_n_m2 for layer in layers)))
        if self.outer_wire_youngs_modulus_pa is None:
            object.__setattr__(self, "outer_wire_youngs_modulus_pa",
                               MATERIAL_MODULUS_PA["aluminium"])

    @property
    def max_bending_stiffness_n_m2(self) -> float | None:
        """EI_max (no slip, lay angle neglected), N m^2: every wire about the conductor axis,
        ``sum E n (pi d^4/64 + (pi d^2/4) r^2 / 2)``; None without a single-wire core."""
        radii = layer_radii_m(self.layers)
        if radii is None:
            return None
        return float(sum(
            layer.min_bending_stiffness_n_m2 + layer.youngs_modulus_pa * layer.wires
            * np.pi * layer.wire_diameter_m**2 / 4.0 * r**2 / 2.0
            for layer, r in zip(self.layers, radii)))

    @property
    def stranded_diameter_m(self) -> float | None:
        """Outer diameter implied by the stranding (m), or None when it cannot be computed."""
        radii = layer_radii_m(self.layers)
        if radii is None:
            return None
        return 2.0 * radii[-1] + self.layers[-1].wire_diameter_m

    @property
    def has_outer_wire_data(self) -> bool:
        """True when d_a and EI_min are known (the outer-wire strain relations need both)."""
        return self.outer_wire_diameter_m is not None and self.min_bending_stiffness_n_m2 is not None


def bare_span_frequencies_hz(conductor: Conductor, length_m: float, tension_n: float, modes):
    """Natural frequencies of the pinned-pinned bare span, Hz (thesis Eq 4.44, exact).

    modes: mode numbers n >= 1. ``f_n = n/(2L) sqrt(T/m + (n pi/L)^2 EI/m)``.
    """
    n = np.asarray(modes, dtype=float)
    m = conductor.mass_per_length_kg_m
    return n / (2.0 * length_m) * np.sqrt(
        tension_n / m + (n * np.pi / length_m) ** 2 * conductor.bending_stiffness_n_m2 / m
    )
