"""The catalogues as datasheet tables: every entry parsed into its model, one row each.

Here, beside the parser, and not in :mod:`sbopt.catalogues` (data and a lookup), because
building a row parses the entry (:mod:`sbopt.io.span_file`), and the parser looks entries up in
the catalogue: imports stay one-way, catalogues <- parser <- tables."""

from __future__ import annotations

from sbopt.catalogues import _conductors, _dampers, conductor_entry

__all__ = ["conductor_table", "damper_table"]


def damper_table():
    """Every damper entry with what a datasheet gives (from the model), one row each."""
    import pandas as pd

    from sbopt.io.span_file import parse_damper_type
    from sbopt.physics.span_model.dampers import distinct_frequencies

    rows = []
    for code, raw in _dampers().items():
        d = parse_damper_type({"catalogue": code}, "catalogue", "damper.", 10.0)
        f = d.resonance_frequencies_hz(200.0)
        rows.append({"code": code, "name": raw["name"], "family": raw["family"],
                     "total_mass_kg": d.suspended_mass_kg,
                     "inboard_mass_kg": d.inboard.mass_kg,
                     "outboard_mass_kg": d.outboard.mass_kg,
                     "inboard_clamp_to_weight_m": d.inboard.messenger_length_m,
                     "outboard_clamp_to_weight_m": d.outboard.messenger_length_m,
                     "resonances_hz": ", ".join(f"{x:.1f}" for x in distinct_frequencies(f)),
                     "messenger_ei_n_m2": d.inboard.messenger_bending_stiffness_n_m2,
                     "messenger_loss_factor": d.messenger_loss_factor,
                     "source": raw["source"]})
    return pd.DataFrame(rows)


def conductor_table():
    """Every entry with its derived quantities, one row each (pandas DataFrame, SI units)."""
    import pandas as pd

    from sbopt.io.span_file import parse_span

    rows = []
    for code, raw in _conductors().items():
        e = conductor_entry(code)
        c = parse_span({"conductor": {"catalogue": code},
                        "span": {"length": 100.0, "tension": 1000.0}}, "catalogue").conductor
        rows.append({"code": code, "name": raw["name"], "family": raw["family"],
                     "diameter_mm": 1e3 * c.diameter_m, "mass_per_length_kg_m":
                     c.mass_per_length_kg_m, "rated_tensile_strength_kn":
                     1e-3 * c.rated_tensile_strength_n, "area_mm2": 1e6 * c.area_m2,
                     "ei_min_n_m2": c.min_bending_stiffness_n_m2,
                     "ei_max_n_m2": c.max_bending_stiffness_n_m2,
                     "bending_stiffness_n_m2": c.bending_stiffness_n_m2,
                     "elastic_modulus_gpa": (1e-9 * e["elastic_modulus"]
                                             if "elastic_modulus" in e else None),
                     "thermal_expansion_per_k": e.get("thermal_expansion"),
                     "other_grades_rts_kn": ", ".join(
                         f"{g} {1e-3 * v:.1f}" for g, v in raw.get("grades", {}).items()),
                     "source": raw["source"]})
    return pd.DataFrame(rows)
