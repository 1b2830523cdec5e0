"""Bending strain of a conductor at a suspension clamp, as the industry defines it.

The strain and stress limits engineers use (e.g. 150 microstrain, the safe border line) refer to
the bending of an OUTER-LAYER WIRE at the clamp mouth, where the strands slip and the conductor
bends with its minimum stiffness ``EI_min = sum n E pi d^4 / 64`` (each wire about its own
axis); a wire of diameter ``d_a`` carries ``eps_a = (d_a / 2) x curvature``. The span's global
dynamics use the span's EI; the local clamp strain uses EI_min.

All strains here are ZERO-TO-PEAK and dimensionless (multiply by 1e6 for microstrain); double
them for peak-to-peak. Every relation starts from the free-loop slope ``theta`` (rad, the
slope of the far-field standing wave at its node next to the clamp; :func:`loop_slope_rad`
extracts it exactly from the field at a pinned, clamped or elastically restrained end) or from
the antinode amplitude ``y_max`` (m, zero-to-peak). Methods (:data:`STRAIN_METHODS`):

- ``outer-wire`` (default): exact boundary layer of a tensioned beam clamped at the clamp mouth,
  ``eps_a = (d_a/2) theta sqrt(T/EI_min + 2 alpha^2)`` (``beta^2 - alpha^2 = T/EI`` exactly,
  ``alpha`` the span's wavenumber; ``sqrt(T/EI)`` alone is only its low-frequency limit);
- ``poffenberger-swart``: ``sigma_a = K Y_b``, Y_b the PEAK-TO-PEAK bending amplitude 89 mm from
  the last point of contact, ``K = E_a d_a p^2 / (4 (exp(-p x) - 1 + p x))``, ``p =
  sqrt(T/EI_min)``;
- ``fymax``: EPRI Orange Book eq 3.2-14, ``eps_a = pi d_a f y_max sqrt(m / EI_min)``;
- ``solid-beam`` (alias ``boundary-layer``, its name before outer wires were modelled): the outer
  fibre of a solid beam of diameter D with the span's EI, ``(D/2) theta sqrt(T/EI + 2 alpha^2)``,
  an idealisation that is NOT the quantity the limits refer to;
- ``legacy-thesis``: thesis Section 5.3, ``pi D Y f sqrt(m/T)`` (the free-loop slope, ~17x the
  solid-beam clamp strain for Drake at 27.84 kN; kept only to compare with the thesis).
"""

from __future__ import annotations

import numpy as np

SLIP_ZONE_NOTE = (
    "the outer-wire relations assume the strands slip over the clamp's boundary layer; a "
    "finite-element beam with a sharp step to EI_min gives a clamp strain 9-16 % higher at "
    "10 Hz when the slipped zone is confined to 5 cm (within 3 % for 10-20 cm), and 10-35 % "
    "higher at 45 Hz for any zone up to 40 cm (tests/physics/span_model/test_supports.py): an "
    "uncertainty of the strain, larger at high frequencies")
"""What the slipped zone's unknown length does to the clamp strain, stated with every strain
definition that rests on EI_min."""

__all__ = [
    "SLIP_ZONE_NOTE",
    "STRAIN_METHODS",
    "OUTER_WIRE_METHODS",
    "POFFENBERGER_SWART_DISTANCE_M",
    "canonical_method",
    "describe_method",
    "loop_slope_rad",
    "boundary_layer_curvature_per_m",
    "outer_wire_strain",
    "solid_beam_strain",
    "fymax_strain",
    "poffenberger_swart_amplitude_m",
    "poffenberger_swart_strain",
    "curvature_strain",
    "legacy_thesis_strain",
    "clamp_strain",
    "needs_amplitude",
]

POFFENBERGER_SWART_DISTANCE_M = 0.089
"""Distance from the last point of contact at which Y_b is measured (IEEE practice), m."""

STRAIN_METHODS = {
    "outer-wire": "outer-layer wire at the clamp mouth, exact clamped boundary layer with EI_min: "
                  "(d_a/2) theta sqrt(T/EI_min + 2 alpha^2), zero-to-peak",
    "poffenberger-swart": "outer-layer wire by Poffenberger-Swart: K Y_b, Y_b peak-to-peak at "
                          "89 mm, p = sqrt(T/EI_min), zero-to-peak",
    "fymax": "outer-layer wire by the EPRI f y_max relation: pi d_a f y_max sqrt(m/EI_min), "
             "zero-to-peak",
    "solid-beam": "solid-beam outer fibre (D/2) x exact clamped curvature with the span's EI "
                  "(an idealisation, not an outer-wire strain), zero-to-peak",
    "legacy-thesis": "LEGACY thesis Section 5.3 pi D Y f sqrt(m/T) (a free-loop slope, not a "
                     "strain)",
}
"""Strain methods and the definition printed with every output that uses them."""

ALIASES = {"boundary-layer": "solid-beam"}
OUTER_WIRE_METHODS = ("outer-wire", "poffenberger-swart", "fymax")


def canonical_method(method: str) -> str:
    """The method's canonical name; ValueError naming the known ones for an unknown name."""
    name = ALIASES.get(method, method)
    if name not in STRAIN_METHODS:
        raise ValueError(f"unknown strain method {method!r}; use "
                         + ", ".join(list(STRAIN_METHODS) + list(ALIASES)))
    return name


def describe_method(method: str, peak_to_peak: bool = False) -> str:
    """One-line definition of a method's strain, with its amplitude convention."""
    text = STRAIN_METHODS[canonical_method(method)]
    return text.replace("zero-to-peak", "PEAK-TO-PEAK (2x zero-to-peak)") if peak_to_peak else text


def loop_slope_rad(end_slope, end_curvature, alpha, beta):
    """Free-loop slope (rad, zero-to-peak) of the far-field wave next to a span end.

    end_slope: w'(0) (rad, complex), end_curvature: w''(0) (1/m, complex), both in the end's own
    coordinate s pointing into the span. alpha, beta: wavenumbers (1/m). Near the end the exact
    field is ``a sin(alpha s) - b cos(alpha s) + b exp(-beta s)`` with ``b = w''(0)/(alpha^2 +
    beta^2)`` and ``a alpha = w'(0) + b beta``; the slope of its far-field part has amplitude
    ``max_phi |p cos phi + q sin phi|`` with ``p = a alpha``, ``q = b alpha``. A pinned end
    gives ``|w'(0)|``, a clamped one ``|w''(0)| / sqrt(T/EI + 2 alpha^2)`` (undamped).
    """
    b = np.asarray(end_curvature) / (alpha * alpha + beta * beta)
    p = np.asarray(end_slope) + b * beta
    q = b * alpha
    return np.sqrt(0.5 * (np.abs(p) ** 2 + np.abs(q) ** 2 + np.abs(p * p + q * q)))


def boundary_layer_curvature_per_m(slope_rad, tension_n, bending_stiffness_n_m2, alpha):
    """Curvature (1/m) at a clamp of a tensioned beam: ``|theta| sqrt(T/EI + 2 alpha^2)``.

    slope_rad: free-loop slope theta, rad. alpha: the span's wavenumber, 1/m (real part used).
    """
    a2 = np.real(alpha) ** 2
    return np.abs(slope_rad) * np.sqrt(tension_n / bending_stiffness_n_m2 + 2.0 * a2)


def outer_wire_strain(slope_rad, outer_wire_diameter_m, tension_n, min_bending_stiffness_n_m2,
                      alpha):
    """``eps_a = (d_a/2) |theta| sqrt(T/EI_min + 2 alpha^2)``: outer-wire strain at the clamp.

    slope_rad: free-loop slope, rad. outer_wire_diameter_m: d_a, m. tension_n: N.
    min_bending_stiffness_n_m2: EI_min, N m^2. alpha: the span's wavenumber, 1/m.
    """
    return 0.5 * outer_wire_diameter_m * boundary_layer_curvature_per_m(
        slope_rad, tension_n, min_bending_stiffness_n_m2, alpha)


def solid_beam_strain(slope_rad, diameter_m, tension_n, bending_stiffness_n_m2, alpha):
    """``(D/2) |theta| sqrt(T/EI + 2 alpha^2)``: solid-beam outer fibre with the span's EI."""
    return 0.5 * diameter_m * boundary_layer_curvature_per_m(slope_rad, tension_n,
                                                             bending_stiffness_n_m2, alpha)


def fymax_strain(frequency_hz, antinode_amplitude_m, wire_diameter_m, mass_per_length_kg_m,
                 bending_stiffness_n_m2):
    """``eps = pi d f y_max sqrt(m / EI)``; y_max zero-to-peak antinode amplitude (m), f Hz.

    The EPRI relation takes d = d_a (outer wire, m) and EI = EI_min (N m^2).
    """
    return (np.pi * wire_diameter_m * np.asarray(frequency_hz) * np.asarray(antinode_amplitude_m)
            * np.sqrt(mass_per_length_kg_m / bending_stiffness_n_m2))


def poffenberger_swart_amplitude_m(slope_rad, tension_n, bending_stiffness_n_m2,
                                   distance_m=POFFENBERGER_SWART_DISTANCE_M):
    """PEAK-TO-PEAK displacement Y_b (m) at distance_m from a clamp, from the free-loop slope.

    Clamped tensioned-beam boundary layer: ``w = theta (x - (1 - exp(-p x)) / p)``,
    ``p = sqrt(T/EI)`` (EI = EI_min in practice); Y_b = 2 |w(distance_m)|.
    """
    p = np.sqrt(tension_n / bending_stiffness_n_m2)
    x = distance_m
    return 2.0 * np.abs(slope_rad) * (p * x - 1.0 + np.exp(-p * x)) / p


def poffenberger_swart_strain(amplitude_pp_m, wire_diameter_m, tension_n, bending_stiffness_n_m2,
                              distance_m=POFFENBERGER_SWART_DISTANCE_M):
    """Outer-wire strain (zero-to-peak) from Y_b: ``d_a p^2 Y_b / (4 (exp(-p x) - 1 + p x))``.

    amplitude_pp_m: Y_b peak-to-peak at distance_m (m). wire_diameter_m: d_a, m.
    bending_stiffness_n_m2: EI_min, N m^2. Times E_a (Pa): the Poffenberger-Swart stress.
    """
    p = np.sqrt(tension_n / bending_stiffness_n_m2)
    x = distance_m
    return wire_diameter_m * p**2 * np.asarray(amplitude_pp_m) / (4.0 * (np.exp(-p * x) - 1 + p * x))


def curvature_strain(curvature_per_m, diameter_m):
    """Fibre strain from the conductor curvature w'' (1/m) at distance d/2: ``(d/2) |w''|``."""
    return 0.5 * diameter_m * np.abs(curvature_per_m)


def legacy_thesis_strain(frequency_hz, antinode_amplitude_m, diameter_m, mass_per_length_kg_m,
                         tension_n):
    """LEGACY, thesis Section 5.3: ``eps = pi D Y f sqrt(m/T)``, Y = peak-to-peak / D.

    This is the free-loop slope, not a strain; it overstates the solid-beam clamp strain about
    17x for Drake at 27.84 kN. Offered only to compare with the thesis.
    """
    y_pp_over_d = 2.0 * np.asarray(antinode_amplitude_m) / diameter_m
    return (np.pi * diameter_m * y_pp_over_d * np.asarray(frequency_hz)
            * np.sqrt(mass_per_length_kg_m / tension_n))


def clamp_strain(method, conductor, tension_n, frequency_hz, alpha, loop_slope=None,
                 antinode_amplitude_m=None):
    """Suspension-clamp strain (zero-to-peak, dimensionless) by a named method.

    conductor: :class:`sbopt.physics.span_model.conductor.Conductor`. tension_n: N. frequency_hz:
    Hz. alpha: the span's wavenumber (1/m) at each frequency. loop_slope: free-loop slope (rad)
    for outer-wire, poffenberger-swart and solid-beam; antinode_amplitude_m: y_max (m) for
    fymax and legacy-thesis. Arrays broadcast together.
    """
    method = canonical_method(method)
    c, t = conductor, tension_n
    if method in OUTER_WIRE_METHODS and not c.has_outer_wire_data:
        raise ValueError(f"strain method {method!r} needs the conductor's stranding "
                         "(conductor.layers) or outer_wire_diameter and min_bending_stiffness; "
                         "add them or use strain_method = 'solid-beam'")
    if method == "outer-wire":
        return outer_wire_strain(loop_slope, c.outer_wire_diameter_m, t,
                                 c.min_bending_stiffness_n_m2, alpha)
    if method == "poffenberger-swart":
        yb = poffenberger_swart_amplitude_m(loop_slope, t, c.min_bending_stiffness_n_m2)
        return poffenberger_swart_strain(yb, c.outer_wire_diameter_m, t,
                                         c.min_bending_stiffness_n_m2)
    if method == "solid-beam":
        return solid_beam_strain(loop_slope, c.diameter_m, t, c.bending_stiffness_n_m2, alpha)
    if method == "fymax":
        return fymax_strain(frequency_hz, antinode_amplitude_m, c.outer_wire_diameter_m,
                            c.mass_per_length_kg_m, c.min_bending_stiffness_n_m2)
    return legacy_thesis_strain(frequency_hz, antinode_amplitude_m, c.diameter_m,
                                c.mass_per_length_kg_m, t)


def needs_amplitude(method: str) -> bool:
    """True when the method works from the antinode amplitude rather than the loop slope."""
    return canonical_method(method) in ("fymax", "legacy-thesis")
