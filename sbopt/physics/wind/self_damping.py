"""Conductor self-damping power laws ``P/L = k y^l f^m / T^n``, named, cited, units pinned.

Pinned units for every law here: P/L in W/m, y the antinode amplitude zero-to-peak in m, f in Hz,
T in N; k then carries ``W m^-1 m^-l Hz^-m N^n``. Published uses of the same exponents quote k
with y in m or y/D and T in N or kN (:data:`K_UNITS`): :func:`convert_k` converts, and a k given
in a file or on the command line names its unit system and is checked for a unit slip
(:func:`check_plausible`).

**The level of k is a field-scale calibration.** The exponents are the published ones; the
constant k depends on the conductor and on how it was measured. Laboratory spans (the thesis's
27.25 m span measured by the power method) count every loss of the rig as conductor damping, so
their k is far too high for a line: on a 400 m span the thesis's law dissipates 7-18x a
damper's power and bare spans come out about 15x quieter than field experience. So each named
law's default k comes from ONE calibration against field experience, CIGRE TB 273's undamped
limit (``scripts/calibrate_field_damping.py``, whose output is
``sbopt/catalogues/self_damping.toml``): the bare-span energy balance as sbopt computes it
(coupled, CIGRE curve, TB 273 terrain category 1 turbulence Iu = 0.11, 1-7 m/s) puts the worst
outer-wire clamp strain of a 400 m Drake span at H/w = 1000 m at the endurance level, the CIGRE
safe border line at 5e8 cycles (263 N^-0.17 MPa = 8.73 MPa, 126.6 microstrain zero-to-peak with
E = 69 GPa). The turbulence reduction multiplies the wind power as 1/k multiplies the damping,
so the two are calibrated together: the default k belongs with the default terrain turbulence.

**Other conductors** get their k from a scaling rule, not from a fit per conductor: TB 273 says
the undamped limit H/w is the same for every conductor, and on a bare span the balance at the
band's lowest Strouhal frequency ``f = S v / D`` with ``T = (H/w) m g`` and the endurance strain
``eps = pi d_a f y sqrt(m / EI_min)`` fixed makes that so only if

    k ~ D^(1 + m - l) m_c^n sigma^(l - s),   sigma = d_a sqrt(m_c / EI_min),

with s the wind curve's log slope ``d ln P / d ln (y/D)`` at the calibration amplitude (1.61 for
the CIGRE curve at y/D = 0.24, so ``l - s = 0.83`` for Noiseux's law). Without stranding data the
sigma factor is left out (said so in the law's note). :func:`field_k` applies it.

The thesis's Eq 2.8 is itself of this form: a standing wave with damping ratio zeta dissipates
``P/L = 4 pi^3 zeta m f^3 y^2`` (zeta = E_diss / (4 pi E_kin,max), thesis Eq 2.6), so
``zeta = C f^alpha (2y/D)^beta / T^gamma`` is the power law ``l = 2 + beta, m = 3 + alpha,
n = gamma, k = 4 pi^3 m_c C (2/D)^beta``. It stays the law of laboratory spans: on a span longer
than :data:`LABORATORY_SPAN_M` it warns (:func:`warn_if_laboratory_law`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.conductor import Conductor
from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping

__all__ = ["PowerLawSelfDamping", "LAW_EXPONENTS", "self_damping_law", "thesis_power_law",
           "convert_k", "SelfDampingWarning", "DRAKE_REFERENCE", "FIELD_DEFAULT_LAW",
           "FieldCalibration", "field_calibration", "field_k", "K_UNITS", "power_law",
           "implied_damping_ratio", "check_plausible", "PLAUSIBILITY_POINT",
           "PLAUSIBLE_DAMPING_RATIO", "LABORATORY_SPAN_M", "warn_if_laboratory_law",
           "is_laboratory_law", "stranding_factor", "as_power_law", "NAMED_LAWS"]

DRAKE_REFERENCE = {"diameter_m": 0.028143, "mass_per_length_kg_m": 1.628}
"""The conductor the thesis measured its law on (Drake, thesis Table 2.1)."""

FIELD_DEFAULT_LAW = "noiseux-1991"
"""The default self-damping law of the energy balance (field-calibrated k)."""

LABORATORY_SPAN_M = 60.0
"""Spans longer than this (m) are line spans: a laboratory law (Eq 2.8) on them warns."""

PLAUSIBILITY_POINT = {"frequency_hz": 20.0, "amplitude_over_diameter": 0.1,
                      "tension_percent_rts": 20.0}
"""Where a given k's implied damping ratio is checked (y zero-to-peak over D; without an RTS
the tension is H/w = 1000 m times the weight)."""

PLAUSIBLE_DAMPING_RATIO = (1e-5, 0.05)
"""The range of conductor damping ratios a self-damping law may imply at PLAUSIBILITY_POINT."""

K_UNITS = {"SI": (False, False), "y/D": (True, False), "kN": (False, True),
           "y/D, kN": (True, True)}
"""Unit systems of a power law's k: (y taken as y/D, T taken in kN); P/L is in W/m and f in Hz
in all of them. "SI": y in m (zero-to-peak), T in N."""


class SelfDampingWarning(UserWarning):
    """A self-damping law is used outside what its constant was measured or calibrated on."""


def warn_if_not_drake(conductor: Conductor) -> None:
    """Warn when the thesis's Drake law (Eq 2.8) is used on another conductor."""
    d = conductor.diameter_m / DRAKE_REFERENCE["diameter_m"]
    m = conductor.mass_per_length_kg_m / DRAKE_REFERENCE["mass_per_length_kg_m"]
    if abs(d - 1.0) > 0.02 or abs(m - 1.0) > 0.02:
        warnings.warn(
            "the thesis's self-damping law (Eq 2.8) was measured on Drake (D = 28.14 mm, "
            f"1.628 kg/m), but this conductor has D = {conductor.diameter_m * 1e3:.2f} mm, "
            f"{conductor.mass_per_length_kg_m:.3f} kg/m: use the field default (law = "
            f"\"{FIELD_DEFAULT_LAW}\", scaled to any conductor) or calibrate k with `sbopt "
            "calibrate self-damping`", SelfDampingWarning, stacklevel=3)


# name: (l, m, n, citation): the published exponents, as summarised in the literature
LAW_EXPONENTS = {
    "tompkins-1956": (2.45, 5.5, 1.9, "Tompkins et al. 1956 (l 2.3-2.6, m 5-6: midpoints)"),
    "claren-diana-1969": (2.0, 4.0, 2.25, "Claren & Diana 1969 (n 1.5-3: midpoint)"),
    "seppa-1971": (2.5, 5.75, 2.8, "Seppa 1971"),
    "moecks-schmidt-1989": (2.45, 5.38, 2.4, "Moecks & Schmidt 1989"),
    "kraus-hagedorn-1991": (2.47, 5.38, 2.80, "Kraus & Hagedorn 1991"),
    "noiseux-1991": (2.44, 5.63, 2.76, "Noiseux 1991"),
    "politecnico-milano-2000": (2.43, 5.5, 2.0, "Politecnico di Milano 2000"),
}

NAMED_LAWS = ("thesis-eq-2.8", *LAW_EXPONENTS)
"""Every law a file or the command line may name."""


@dataclass(frozen=True)
class PowerLawSelfDamping:
    """``P/L = k y^l f^m / T^n`` (W/m; y m zero-to-peak, f Hz, T N) for one conductor.

    mass_per_length_kg_m and diameter_m: the conductor's, for the equivalent damping ratio.
    k_note: where k comes from (calibrated, measured, given).
    """

    name: str
    citation: str
    k: float
    l: float  # noqa: E741
    m: float
    n: float
    mass_per_length_kg_m: float
    diameter_m: float
    k_note: str = ""
    amplitude_dependent = True

    def power_per_length_w_m(self, amplitude_m, frequency_hz, tension_n):
        """Dissipated power per unit length, W/m."""
        y = np.asarray(amplitude_m, dtype=float)
        f = np.asarray(frequency_hz, dtype=float)
        return self.k * y**self.l * f**self.m / float(tension_n) ** self.n

    def damping_ratio(self, frequency_hz, amplitude_pp_over_d, tension_n):
        """Equivalent zeta = (P/L) / (4 pi^3 m f^3 y^2), y = Y_pp D / 2 (for forced responses)."""
        y = 0.5 * np.asarray(amplitude_pp_over_d, dtype=float) * self.diameter_m
        f = np.asarray(frequency_hz, dtype=float)
        return self.power_per_length_w_m(y, f, tension_n) / (
            4 * np.pi**3 * self.mass_per_length_kg_m * f**3 * y**2)

    @property
    def k_units(self) -> str:
        """Units of k: ``W m^-1 m^-l Hz^-m N^n`` with this law's exponents."""
        return f"W m^-1 m^-{self.l:g} Hz^-{self.m:g} N^{self.n:g}"

    def describe(self) -> str:
        return (f"{self.name}: P/L = k y^{self.l:g} f^{self.m:g} / T^{self.n:g} (W/m; y m "
                f"zero-to-peak, f Hz, T N), k = {self.k:.4g} {self.k_units}; {self.citation}; "
                f"k {self.k_note}")


def thesis_power_law(conductor: Conductor, law: ThesisSelfDamping | None = None):
    """The thesis's Eq 2.8 written as a self-damping power law for a conductor."""
    law = law or ThesisSelfDamping()
    k = 4 * np.pi**3 * conductor.mass_per_length_kg_m * law.c * (2.0 / conductor.diameter_m) ** \
        law.beta
    return PowerLawSelfDamping("thesis-eq-2.8", "thesis Eq 2.8 (Drake, 10-40 % RTS, measured "
                               "on a 27.25 m laboratory span)", float(k),
                               2.0 + law.beta, 3.0 + law.alpha, law.gamma,
                               conductor.mass_per_length_kg_m, conductor.diameter_m,
                               "from the regression constant C (a laboratory level)")


def stranding_factor(conductor: Conductor) -> float | None:
    """``sigma = d_a sqrt(m / EI_min)`` (m sqrt(kg/m / N m^2)), the conductor's strain per
    unit ``pi f y`` at a clamp; None without stranding data."""
    if not conductor.has_outer_wire_data:
        return None
    return float(conductor.outer_wire_diameter_m * np.sqrt(
        conductor.mass_per_length_kg_m / conductor.min_bending_stiffness_n_m2))


@dataclass(frozen=True)
class FieldCalibration:
    """One law's field calibration (``sbopt/catalogues/self_damping.toml``): k (SI) of the
    reference conductor, its diameter (m), mass (kg/m) and stranding factor sigma, the wind
    curve's log slope s at the calibration amplitude, and the conditions in words."""

    law: str
    l: float  # noqa: E741
    m: float
    n: float
    citation: str
    k_reference: float
    reference_conductor: str
    reference_diameter_m: float
    reference_mass_per_length_kg_m: float
    reference_stranding: float
    curve_log_slope: float
    conditions: str

    @property
    def exponents(self) -> dict[str, float]:
        """The scaling rule's exponents of D, m and sigma."""
        return {"diameter": 1.0 + self.m - self.l, "mass": self.n,
                "stranding": self.l - self.curve_log_slope}


def field_calibration(name: str) -> FieldCalibration:
    """A named law's field calibration, read from the shipped data file."""
    from sbopt.catalogues.field_damping import self_damping_calibration

    data = self_damping_calibration()
    try:
        entry = data["laws"][name]
    except KeyError:
        raise ValueError(f"no field calibration for {name!r}; calibrated: "
                         + ", ".join(data["laws"])) from None
    cal = data["calibration"]
    l_, m_, n_, cite = LAW_EXPONENTS[name]
    if (entry["l"], entry["m"], entry["n"]) != (l_, m_, n_):
        raise ValueError(f"the field calibration of {name} was made for other exponents "
                         "(rerun scripts/calibrate_field_damping.py)")
    conditions = (
        f"calibrated to CIGRE TB 273's undamped limit: the bare {cal['span_length_m']:g} m "
        f"{cal['reference_conductor']} span at H/w = {cal['catenary_parameter_m']:g} m, terrain "
        f"category {cal['terrain_category']} (Iu = {cal['turbulence_intensity']:g}), "
        f"{cal['wind_power_curve']} curve, {cal['coupling']} EBM, "
        f"{cal['wind_speed_min_m_s']:g}-{cal['wind_speed_max_m_s']:g} m/s, reaches "
        f"{cal['endurance_strain_microstrain']:.1f} microstrain zero-to-peak (outer wire, "
        f"{cal['endurance']})")
    return FieldCalibration(name, l_, m_, n_, cite, float(entry["k"]),
                            cal["reference_conductor"], float(cal["reference_diameter_m"]),
                            float(cal["reference_mass_per_length_kg_m"]),
                            float(cal["reference_stranding"]), float(entry["curve_log_slope"]),
                            conditions)


def field_k(calibration: FieldCalibration, conductor: Conductor) -> tuple[float, str]:
    """(k in SI, note) of a field-calibrated law for a conductor, by the scaling rule of the
    module docstring."""
    c, e = calibration, calibration.exponents
    k = c.k_reference * (conductor.diameter_m / c.reference_diameter_m) ** e["diameter"] * (
        conductor.mass_per_length_kg_m / c.reference_mass_per_length_kg_m) ** e["mass"]
    sigma = stranding_factor(conductor)
    rule = (f"scaled from {c.reference_conductor} by (D/D_ref)^{e['diameter']:.3g} "
            f"(m/m_ref)^{e['mass']:.3g}")
    if sigma is None:
        rule += " (no stranding data: the factor (sigma/sigma_ref)^" \
                f"{e['stranding']:.3g} is left out)"
    else:
        k *= (sigma / c.reference_stranding) ** e["stranding"]
        rule += f" (sigma/sigma_ref)^{e['stranding']:.3g}, sigma = d_a sqrt(m/EI_min)"
    return float(k), f"{c.conditions}; {rule}"


def self_damping_law(name: str, conductor: Conductor) -> PowerLawSelfDamping:
    """A named law for a conductor: "thesis-eq-2.8" (the laboratory law, warns on a conductor
    other than Drake) or a published exponent set with its field-calibrated k
    (:func:`field_k`)."""
    if name == "thesis-eq-2.8":
        warn_if_not_drake(conductor)
        return thesis_power_law(conductor)
    if name not in LAW_EXPONENTS:
        raise ValueError(f"unknown self-damping law {name!r}; known: " + ", ".join(NAMED_LAWS))
    cal = field_calibration(name)
    k, note = field_k(cal, conductor)
    return PowerLawSelfDamping(name, cal.citation, k, cal.l, cal.m, cal.n,
                               conductor.mass_per_length_kg_m, conductor.diameter_m, note)


def convert_k(k: float, l: float, n: float, diameter_m: float, *, to_y_over_d=False,  # noqa
              to_kilonewton=False) -> float:
    """k for the same law with y expressed as y/D and/or T in kN (P/L stays in W/m)."""
    out = k
    if to_y_over_d:
        out *= diameter_m**l  # y^l = (y/D)^l D^l
    if to_kilonewton:
        out /= 1000.0**n  # T^-n = (T_kN)^-n 1000^-n
    return out


def _from_units(k, l, n, diameter_m, units):  # noqa: E741
    """k (SI) from k given in a unit system of :data:`K_UNITS`."""
    y_over_d, kilonewton = K_UNITS[units]
    out = k
    if y_over_d:
        out /= diameter_m**l
    if kilonewton:
        out *= 1000.0**n
    return out


def _plausibility_tension(conductor: Conductor) -> tuple[float, str]:
    rts = conductor.rated_tensile_strength_n
    if rts is not None:
        return 0.01 * PLAUSIBILITY_POINT["tension_percent_rts"] * rts, "20 % RTS"
    return 1000.0 * conductor.mass_per_length_kg_m * 9.80665, "H/w = 1000 m"


def implied_damping_ratio(law: PowerLawSelfDamping, conductor: Conductor) -> float:
    """The damping ratio a power law implies at :data:`PLAUSIBILITY_POINT` (dimensionless)."""
    p = PLAUSIBILITY_POINT
    t, _ = _plausibility_tension(conductor)
    return float(law.damping_ratio(p["frequency_hz"], 2.0 * p["amplitude_over_diameter"], t))


def check_plausible(law: PowerLawSelfDamping, conductor: Conductor, units: str = "SI") -> None:
    """Raise ValueError when the law's implied damping ratio at PLAUSIBILITY_POINT lies outside
    PLAUSIBLE_DAMPING_RATIO, naming the ratio and the unit systems under which the given k
    would be plausible (the likely slip). units: the system k was given in."""
    lo, hi = PLAUSIBLE_DAMPING_RATIO
    zeta = implied_damping_ratio(law, conductor)
    if lo <= zeta <= hi:
        return
    _, where = _plausibility_tension(conductor)
    given = convert_k(law.k, law.l, law.n, conductor.diameter_m,
                      to_y_over_d=K_UNITS[units][0], to_kilonewton=K_UNITS[units][1])
    hints = []
    for other in K_UNITS:
        if other == units:
            continue
        k_si = _from_units(given, law.l, law.n, conductor.diameter_m, other)
        alt = implied_damping_ratio(_replace_k(law, k_si), conductor)
        if lo <= alt <= hi:
            hints.append(f'k_units = "{other}" would give zeta = {alt:.3g}')
    slip = ("; the likely slip is the unit system: " + ", ".join(hints)) if hints else (
        "; no unit system of k makes it plausible: check k and the exponents")
    raise ValueError(
        f"k = {given:.4g} (k_units = \"{units}\") implies a damping ratio zeta = {zeta:.3g} at "
        f"{PLAUSIBILITY_POINT['frequency_hz']:g} Hz, y = "
        f"{PLAUSIBILITY_POINT['amplitude_over_diameter']:g} D zero-to-peak, {where}: outside "
        f"the plausible {lo:g}-{hi:g}{slip}")


def _replace_k(law, k):
    from dataclasses import replace

    return replace(law, k=float(k))


def power_law(k: float, l: float, m: float, n: float, conductor: Conductor,  # noqa: E741
              units: str = "SI", name: str = "power-law", citation: str = "",
              note: str = "given") -> PowerLawSelfDamping:
    """A power law from k in the unit system ``units`` (:data:`K_UNITS`), converted to SI and
    checked (:func:`check_plausible`, ValueError)."""
    if units not in K_UNITS:
        raise ValueError(f"k_units must be one of {', '.join(repr(u) for u in K_UNITS)}, got "
                         f"{units!r}")
    k_si = _from_units(float(k), l, n, conductor.diameter_m, units)
    law = PowerLawSelfDamping(name, citation, k_si, float(l), float(m), float(n),
                              conductor.mass_per_length_kg_m, conductor.diameter_m,
                              note + ("" if units == "SI" else
                                      f" (as {k:.4g} with k_units = \"{units}\", converted)"))
    check_plausible(law, conductor, units)
    return law


def is_laboratory_law(law) -> bool:
    """True for the thesis's Eq 2.8, whether as a ratio or as its power law."""
    return isinstance(law, ThesisSelfDamping) or (
        isinstance(law, PowerLawSelfDamping) and law.name == "thesis-eq-2.8")


def warn_if_laboratory_law(law, length_m: float) -> None:
    """Warn when the laboratory law (Eq 2.8) is used on a span of line length."""
    if is_laboratory_law(law) and length_m > LABORATORY_SPAN_M:
        warnings.warn(
            f"the thesis's self-damping law (Eq 2.8) was measured on a 27.25 m laboratory span, "
            f"where the rig's losses count as conductor damping; on this {length_m:g} m span it "
            "overstates the self-damping about 25x and dampers hardly matter: use the field "
            f"default (law = \"{FIELD_DEFAULT_LAW}\", k calibrated to CIGRE TB 273's undamped "
            "limit)", SelfDampingWarning, stacklevel=3)


def as_power_law(law, conductor: Conductor) -> PowerLawSelfDamping:
    """Any conductor damping law as a power law for the EBM.

    A constant ratio zeta is ``P/L = 4 pi^3 zeta m f^3 y^2`` exactly (l = 2, m = 3, n = 0);
    the thesis's Eq 2.8 as :func:`thesis_power_law`; a power law is returned unchanged.
    """
    if isinstance(law, PowerLawSelfDamping):
        return law
    if isinstance(law, ThesisSelfDamping):
        return thesis_power_law(conductor, law)
    if isinstance(law, ConstantDamping):
        return PowerLawSelfDamping(
            f"constant-zeta-{law.ratio:g}", "constant damping ratio",
            4 * np.pi**3 * law.ratio * conductor.mass_per_length_kg_m, 2.0, 3.0, 0.0,
            conductor.mass_per_length_kg_m, conductor.diameter_m, "exact for a constant ratio")
    raise TypeError(f"cannot express {law!r} as a power law")
