"""Catalogues: cited conductor data shipped with sbopt (``conductors.toml`` beside this file).

An entry gives the conductor's diameter, mass, rated strength, stranding and source; from the
stranding follow EI_min, EI_max and the outer wire
(:class:`sbopt.physics.span_model.conductor.Conductor`) and, unless the entry gives them, the final
elastic modulus and the expansion coefficient by the rule of mixtures over the wires' areas::

    E = sum(E_i A_i) / A,   alpha = sum(alpha_i E_i A_i) / (E A)

with the stranded-wire values in :data:`WIRE_PROPERTIES` (typical design values for the
final, after-creep state: aluminium 55 GPa and 23e-6 /K, galvanised steel 190 GPa and
11.5e-6 /K; they give 73.9 GPa and 18.9e-6 /K for Drake 26/7, the values line design tables
use). ACSS entries (annealed aluminium, "aluminium-annealed") get neither: no citable final
modulus or expansion exists for them and their aluminium carries little stress above the
knee point, so a tension by temperature on ACSS asks for both. An ACSS entry is its standard
steel grade; ``grades`` gives the rated strength of the others, selected as
``<code>-<grade>``. The dynamics' bending stiffness, unless given, is EI_max from the stranding (the
thesis measured 1602 N m^2 on Drake, whose EI_max is 1604 N m^2).
"""

from __future__ import annotations

import difflib
import tomllib
from functools import lru_cache
from importlib import resources

__all__ = ["conductor_names", "conductor_entry", "UnknownEntryError", "WIRE_PROPERTIES",
           "derived_properties", "damper_names", "damper_entry"]
# the datasheet tables (each entry parsed into its model) are sbopt.io.catalogue_tables

WIRE_PROPERTIES = {"aluminium": (55.0e9, 23.0e-6), "aluminium-alloy": (55.0e9, 23.0e-6),
                   "steel": (190.0e9, 11.5e-6)}
"""Final modulus (Pa) and expansion (1/K) of a wire in a stranded conductor, by material."""


class UnknownEntryError(KeyError):
    """A catalogue name that is not in the catalogue (the message lists near matches)."""

    def __str__(self):
        return str(self.args[0])


@lru_cache(maxsize=None)
def _load(file: str) -> dict:
    text = resources.files(__package__).joinpath(file).read_text(encoding="utf-8")
    return tomllib.loads(text)


def _conductors() -> dict:
    return _load("conductors.toml")


def _dampers() -> dict:
    return _load("dampers.toml")


def _grade_codes(data: dict) -> dict[str, tuple[str, str]]:
    """'drake-acss-hs285' -> ('drake-acss', 'hs285'): the other steel grades of an entry."""
    return {f"{code}-{grade}": (code, grade) for code, e in data.items()
            for grade in e.get("grades", {})}


def _find(data: dict, name: str, what: str) -> str:
    key = str(name).strip().lower()
    for code, entry in data.items():
        if key in (code, entry["name"].lower()):
            return code
    if key in _grade_codes(data):
        return key
    choices = list(data) + [e["name"] for e in data.values()] + list(_grade_codes(data))
    near = difflib.get_close_matches(key, [c.lower() for c in choices], n=4, cutoff=0.5)
    hint = f"; did you mean {', '.join(near)}?" if near else ""
    raise UnknownEntryError(f"{name!r} is not in the {what} catalogue{hint} (list them with "
                            f"`sbopt catalogue {what}s`)")


def conductor_names() -> list[str]:
    """The catalogue's code words (lower case), each other steel grade of an ACSS entry as
    its own code (``drake-acss-high-strength``, ``drake-acss-hs285``)."""
    return list(_conductors()) + list(_grade_codes(_conductors()))


def conductor_entry(name: str) -> dict:
    """The span-file [conductor] keys of an entry, by code word or full name (any case); an
    ACSS entry's other steel grade by ``<code>-<grade>`` (its rated strength, the rest alike).

    Raises :class:`UnknownEntryError` naming the near matches.
    """
    data = _conductors()
    code = _find(data, name, "conductor")
    grade = None
    if code not in data:
        code, grade = _grade_codes(data)[code]
    entry = data[code]
    out = {k: v for k, v in entry.items() if k not in ("family", "source", "grades")}
    out["layers"] = [dict(layer) for layer in entry["layers"]]
    if grade is not None:
        out["rated_tensile_strength"] = float(entry["grades"][grade])
        words = grade.upper() if grade.startswith("hs") else grade
        out["name"] = entry["name"].split(" (")[0] + f" ({words} steel)"
    return derived_properties(out)


_DAMPER_META = ("name", "family", "source", "derived_from", "scale", "symmetric")


def damper_names() -> list[str]:
    """The damper catalogue's codes (lower case)."""
    return list(_dampers())


def damper_entry(name: str) -> dict:
    """The span-file damper keys (no position) of an entry, by code or full name (any case);
    family entries are derived by the similarity rule of ``dampers.toml``."""
    data = _dampers()
    entry = data[_find(data, name, "damper")]
    if "derived_from" not in entry:
        out = {k: v for k, v in entry.items() if k not in _DAMPER_META}
        out["inboard"], out["outboard"] = dict(entry["inboard"]), dict(entry["outboard"])
        return out
    base = damper_entry(entry["derived_from"])
    s = float(entry.get("scale", 1.0))
    arms = [base["inboard"], base["outboard"]]
    if entry.get("symmetric", False):
        mean = {k: 0.5 * (arms[0][k] + arms[1][k]) for k in arms[0]}
        arms = [mean, dict(mean)]
    scaled = [{"mass": a["mass"] * s, "rotary_inertia": a["rotary_inertia"] * s ** (5 / 3),
               "messenger_length": a["messenger_length"] * s ** (1 / 3)} for a in arms]
    return {"model": "double-beam", "clamp_height": base["clamp_height"] * s ** (1 / 3),
            "messenger_bending_stiffness": base["messenger_bending_stiffness"] * s,
            "messenger_mass_per_length": base["messenger_mass_per_length"] * s ** (2 / 3),
            "messenger_loss_factor": base["messenger_loss_factor"],
            "inboard": scaled[0], "outboard": scaled[1]}


def derived_properties(entry: dict) -> dict:
    """Fill elastic_modulus, thermal_expansion and bending_stiffness (unless given) of
    span-file [conductor] keys from their stranding; returns a new dict."""
    entry = dict(entry)
    import math

    from sbopt.physics.span_model.conductor import MATERIAL_MODULUS_PA, Conductor, WireLayer

    layers = entry["layers"]
    areas = [(lay["wires"] * math.pi * lay["wire_diameter"] ** 2 / 4.0, lay["material"])
             for lay in layers]
    area = sum(a for a, _ in areas)
    if all(m in WIRE_PROPERTIES for _, m in areas):  # not ACSS's annealed aluminium
        ea = sum(a * WIRE_PROPERTIES[m][0] for a, m in areas)
        entry.setdefault("elastic_modulus", ea / area)
        entry.setdefault("thermal_expansion",
                         sum(a * WIRE_PROPERTIES[m][0] * WIRE_PROPERTIES[m][1]
                             for a, m in areas) / ea)
    if "bending_stiffness" not in entry:
        c = Conductor(entry["diameter"], entry["mass_per_length"], 1.0, layers=tuple(
            WireLayer(lay["wires"], lay["wire_diameter"], MATERIAL_MODULUS_PA[lay["material"]],
                      lay["material"]) for lay in layers))
        entry["bending_stiffness"] = float(c.max_bending_stiffness_n_m2)
    return entry
