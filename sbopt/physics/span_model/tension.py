"""Conductor tension as line engineers give it, and the CIGRE TB 273 safe design tension check.

Tension here is the horizontal component H of the conductor tension, N (the span model's T;
at the supports the tension exceeds it by w times the sag, under 1 % for usual spans). Forms:

- ``tension_percent_rts``: H = p / 100 * RTS.
- ``catenary_parameter`` C = H / w, m, with w = m g the weight per length (N/m).
- ``temperature``: the change-of-state equation from a reference condition (temperature and
  tension or catenary parameter) on the ruling span a (parabolic sag, elastic and thermal
  strain; the conductor's final modulus E, area A and expansion coefficient alpha):
  ``(H2 - H1) / (E A) + alpha (t2 - t1) = (w^2 a^2 / 24) (1 / H2^2 - 1 / H1^2)``
  (the length of the sagged conductor, ``a + w^2 a^3 / (24 H^2)``, equals its unstressed
  length stretched elastically and thermally). Its left side rises and its right side falls
  with H2, so the root is unique.

TB 273 (CIGRE Technical Brochure 273, "Overhead conductor safe design tension with respect to
aeolian vibrations", 2005): an undamped single conductor is safe below H/w = 1000, 1125, 1225,
1425 m in terrain categories 1-4; with dampers the limit is ``C / (L D / m)^0.12`` for
``L D / m < 15 m^3/kg``, C = 2615, 2780, 2860, 3030 m (the damped chart's fit, as transcribed
by secondary sources; verify against the brochure before relying on it).
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from sbopt.physics.span_model.conductor import Conductor

__all__ = ["span_conditions", "GRAVITY_M_S2", "TERRAIN_CATEGORIES", "weight_per_length_n_m",
           "tension_from_percent_rts", "tension_from_catenary_parameter",
           "change_of_state_tension", "TensionStatement", "tension_statement", "TB273Check",
           "tb273_check"]

GRAVITY_M_S2 = 9.80665

TERRAIN_CATEGORIES = {
    1: "open, flat, no trees, no obstruction, with snow cover, or near or across large "
       "bodies of water; flat desert",
    2: "open, flat, no obstruction, no snow; e.g. farmland without any obstruction",
    3: "open, flat or undulating with very few obstacles; e.g. open grass or farmland with few "
       "trees, hedgerows and other barriers; prairie, tundra",
    4: "built-up with some trees and buildings; e.g. residential suburbs, small towns, "
       "woodlands and shrubs, small fields with bushes, trees and hedges",
}
"""CIGRE TB 273 terrain categories (their wording, abridged)."""

_UNDAMPED_LIMIT_M = {1: 1000.0, 2: 1125.0, 3: 1225.0, 4: 1425.0}
_DAMPED_C_M = {1: 2615.0, 2: 2780.0, 3: 2860.0, 4: 3030.0}
_DAMPED_CHART_MAX = 15.0  # m^3/kg: the damped chart's range of L D / m


def weight_per_length_n_m(conductor: Conductor) -> float:
    """w = m g, N/m."""
    return conductor.mass_per_length_kg_m * GRAVITY_M_S2


def tension_from_percent_rts(conductor: Conductor, percent: float) -> float:
    """H (N) from a percentage of the rated tensile strength."""
    if conductor.rated_tensile_strength_n is None:
        raise ValueError("a tension in % RTS needs conductor.rated_tensile_strength")
    return percent / 100.0 * conductor.rated_tensile_strength_n


def tension_from_catenary_parameter(conductor: Conductor, catenary_parameter_m: float) -> float:
    """H (N) from the catenary parameter H/w (m)."""
    return catenary_parameter_m * weight_per_length_n_m(conductor)


def change_of_state_tension(conductor: Conductor, ruling_span_m: float, reference_tension_n: float,
                            reference_temperature_c: float, temperature_c: float) -> float:
    """H (N) at temperature_c (deg C) from a reference state (H1 N at t1 deg C), see above."""
    e, a, alpha = (conductor.elastic_modulus_pa, conductor.area_m2,
                   conductor.thermal_expansion_per_k)
    if e is None or a is None or alpha is None:
        raise ValueError("a tension from a temperature needs the conductor's final "
                         "elastic_modulus, area (or stranding) and thermal_expansion")
    w = weight_per_length_n_m(conductor)
    k = w * w * ruling_span_m**2 / 24.0
    h1 = reference_tension_n

    def residual(h2):
        return (h2 - h1) / (e * a) + alpha * (temperature_c - reference_temperature_c) \
            - k * (1.0 / h2**2 - 1.0 / h1**2)

    lo, hi = 1e-3 * h1, 1e3 * h1
    return float(brentq(residual, lo, hi, xtol=1e-13 * h1, rtol=1e-15))


@dataclass(frozen=True)
class TensionStatement:
    """The tension in the forms engineers use: N, % RTS (None without RTS), H/w in m."""

    tension_n: float
    tension_percent_rts: float | None
    catenary_parameter_m: float

    def as_dict(self) -> dict:
        return {"tension_n": self.tension_n, "tension_percent_rts": self.tension_percent_rts,
                "catenary_parameter_m": self.catenary_parameter_m}

    def __str__(self) -> str:
        rts = (f", {self.tension_percent_rts:.1f} % RTS" if self.tension_percent_rts is not None
               else "")
        return f"{self.tension_n:.0f} N{rts}, H/w = {self.catenary_parameter_m:.0f} m"


def tension_statement(conductor: Conductor, tension_n: float) -> TensionStatement:
    rts = conductor.rated_tensile_strength_n
    return TensionStatement(float(tension_n), None if rts is None else 100.0 * tension_n / rts,
                            float(tension_n / weight_per_length_n_m(conductor)))


@dataclass(frozen=True)
class TB273Check:
    """CIGRE TB 273 verdict for one span: H/w (m), L D / m (m^3/kg), the category's limits (m)
    and the verdict "undamped-safe", "needs dampers" or "beyond the damped limit"."""

    terrain_category: int
    catenary_parameter_m: float
    ld_over_m_m3_kg: float
    undamped_limit_m: float
    damped_limit_m: float | None
    verdict: str
    note: str = ""

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def tb273_check(conductor: Conductor, length_m: float, tension_n: float,
                terrain_category: int) -> TB273Check:
    """The TB 273 verdict for a single conductor span (see the module docstring)."""
    if terrain_category not in _UNDAMPED_LIMIT_M:
        raise ValueError(f"terrain category must be 1-4 (CIGRE TB 273), got {terrain_category!r}")
    hw = tension_n / weight_per_length_n_m(conductor)
    ld_m = length_m * conductor.diameter_m / conductor.mass_per_length_kg_m
    undamped = _UNDAMPED_LIMIT_M[terrain_category]
    damped = _DAMPED_C_M[terrain_category] / ld_m**0.12
    note = ""
    if ld_m >= _DAMPED_CHART_MAX:
        note = (f"L D / m = {ld_m:.1f} m^3/kg is beyond the damped chart (< 15): the damped "
                "limit is extrapolated; a specific damping study is needed")
    if hw <= undamped:
        verdict = "undamped-safe"
    elif hw <= damped:
        verdict = "needs dampers"
    else:
        verdict = "beyond the damped limit"
    return TB273Check(terrain_category, float(hw), float(ld_m), undamped, float(damped), verdict,
                      note)


def span_conditions(conductor: Conductor, length_m: float, tension_n: float,
                    terrain_category: int | None) -> dict:
    """What every output states about a span's tension: N, % RTS, H/w, and the TB 273 check
    (terrain category 1, the most severe, when none is given, and said so)."""
    st = tension_statement(conductor, tension_n)
    cat = 1 if terrain_category is None else int(terrain_category)
    chk = tb273_check(conductor, length_m, tension_n, cat)
    out = {"tension": str(st), **st.as_dict(),
           "tb273_verdict": chk.verdict, "tb273_terrain_category": cat,
           "tb273_terrain": TERRAIN_CATEGORIES[cat],
           "tb273_undamped_limit_h_over_w_m": chk.undamped_limit_m,
           "tb273_damped_limit_h_over_w_m": chk.damped_limit_m,
           "tb273_ld_over_m_m3_kg": chk.ld_over_m_m3_kg}
    if terrain_category is None:
        out["tb273_note"] = "terrain category not given: category 1 (the most severe) assumed"
    if chk.note:
        out["tb273_note"] = (out.get("tb273_note", "") + "; " + chk.note).lstrip("; ")
    return out
