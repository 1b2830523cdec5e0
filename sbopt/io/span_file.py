"""Span files: TOML in SI units, parsed into :class:`sbopt.physics.span_model.span.Span` with strict
checks.

Schema (a contract other tools rely on: extend it, never rename)::

    [conductor]            diameter (m), mass_per_length (kg/m), bending_stiffness (N m^2: the
                           EI of the span's dynamics), name, rated_tensile_strength (N),
                           layers = [{wires, wire_diameter (m), material | youngs_modulus (Pa)},
                           ...] from the core outwards (gives EI_min, EI_max, the outer wire),
                           outer_wire_diameter (m), outer_wire_youngs_modulus (Pa),
                           min_bending_stiffness (N m^2, EI_min) to give or override those
    [span]                 length (m); exactly one of tension (N, horizontal),
                           tension_percent_rts (%), catenary_parameter (H/w, m) or temperature
                           (deg C) with [span.reference] temperature (deg C) and tension (N) |
                           tension_percent_rts | catenary_parameter, ruling_span (m, default
                           the span); supports = "pinned" (default) | "suspension-clamp"
                           (the strands slip: k = sqrt(T EI_min) / (1 - sqrt(EI_min/EI))) |
                           "clamped" (full stick, a bound) | "elastic" with
                           support_rotational_stiffness (N m/rad); terrain_category 1-4
                           (CIGRE TB 273)
    [conductor]            also area (m^2, default from layers), elastic_modulus (Pa, final),
                           thermal_expansion (1/K): the change-of-state equation needs them
    [conductor_damping]    law = "constant" (ratio, default 0.006) | "thesis-eq-2.8" (c, alpha,
                           beta, gamma) | a named law (sbopt.physics.wind.self_damping: k field-
                           calibrated) | "power-law" (k, l, m, n, k_units = "SI" | "y/D" |
                           "kN" | "y/D, kN", name, citation); the energy balance's default
                           without one is the field default (noiseux-1991)
    [[dampers]]            model = "double-beam" | "lumped", position (m from x = 0), ...

Every problem raises :class:`SpanFileError` naming the field, what is allowed and the fix.

One module, about 690 lines, and kept whole: it is the span file's schema and its one
parser, each check beside the key it checks, so that a key, its unit and its message are read
together.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from pathlib import Path
from typing import Any

from sbopt.io.errors import SpanFileError
from sbopt.io.inputs import child_base, resolve_input, shown
from sbopt.physics.span_model.conductor import MATERIAL_MODULUS_PA, Conductor, WireLayer
from sbopt.physics.span_model.dampers import DamperArm, DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping
from sbopt.physics.span_model.span import SUPPORTS, Span

__all__ = ["SpanFileError", "SpanFileWarning", "load_span", "parse_span", "parse_damper_type",
           "span_to_dict", "read_toml", "load_toml", "TomlReadError", "SPAN_TABLES",
           "damper_to_table", "toml_table", "loads_toml", "damping_given"]

SPAN_TABLES = ("conductor", "span", "conductor_damping", "dampers")


class SpanFileWarning(UserWarning):
    """A span file is legal but odd (the CLI prints these as ``warning:`` lines)."""


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, field, message):
        raise SpanFileError(field, message, self.source)

    def table(self, data, key, path, required=True):
        value = data.get(key)
        if value is None:
            if required:
                self.fail(f"{path}{key}", f"missing table [{path}{key}]; add it")
            return {}
        if not isinstance(value, dict):
            self.fail(f"{path}{key}", f"must be a table, got {type(value).__name__}")
        return value

    def keys(self, data, path, allowed):
        for key in data:
            if key not in allowed:
                self.fail(f"{path}{key}", "unknown key; allowed keys here are "
                          + ", ".join(sorted(allowed)) + " (check the spelling)")

    def number(self, data, key, path, unit, *, required=True, default=None, minimum=0.0,
               strict=True, maximum=None, what=""):
        field = f"{path}{key}"
        if key not in data:
            if required:
                self.fail(field, f"missing; give a number in {unit}")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(field, f"must be a number in {unit}, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(field, f"must be finite (in {unit}), got {value}")
        if (strict and value <= minimum or not strict and value < minimum) and what \
                and minimum != 0.0:
            self.fail(field, f"{value:g} {unit} is below {what} (at least {minimum:g} {unit}); "
                      "check the value and its unit")
        if strict and value <= minimum:
            self.fail(field, f"must be > {minimum:g} {unit}, got {value:g}")
        if not strict and value < minimum:
            self.fail(field, f"must be >= {minimum:g} {unit}, got {value:g}")
        if maximum is not None and value > maximum:
            self.fail(field, f"{value:g} {unit} is beyond {what or 'the plausible range'} (at "
                      f"most {maximum:g} {unit}); check the value and its unit")
        return value

    def string(self, data, key, path, required=False, choices=None):
        field = f"{path}{key}"
        if key not in data:
            if required:
                self.fail(field, "missing" + (f"; one of {', '.join(choices)}" if choices else ""))
            return None
        value = data[key]
        if not isinstance(value, str):
            self.fail(field, f"must be a string, got {type(value).__name__}")
        if choices and value not in choices:
            self.fail(field, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
        return value


_ARM_KEYS = {"mass", "rotary_inertia", "messenger_length", "messenger_bending_stiffness",
             "messenger_mass_per_length"}
_DB_KEYS = {"model", "position", "name", "clamp_height", "messenger_bending_stiffness",
            "messenger_mass_per_length", "inboard", "outboard", "clamp_mass",
            "clamp_rotary_inertia", "messenger_loss_factor"}
_LUMPED_KEYS = {"model", "position", "name", "clamp_mass", "suspended_mass", "stiffness",
                "damping"}


def _arm(r: _Reader, data, path, ei, mm):
    r.keys(data, path, _ARM_KEYS)
    return DamperArm(
        mass_kg=r.number(data, "mass", path, "kg"),
        rotary_inertia_kg_m2=r.number(data, "rotary_inertia", path, "kg m^2", strict=False),
        messenger_length_m=r.number(data, "messenger_length", path, "m"),
        messenger_bending_stiffness_n_m2=r.number(data, "messenger_bending_stiffness", path,
                                                  "N m^2", required=ei is None, default=ei),
        messenger_mass_per_length_kg_m=r.number(data, "messenger_mass_per_length", path, "kg/m",
                                                required=mm is None, default=mm, strict=False),
    )


def _damper(r: _Reader, data, path, length, template=False):
    if not isinstance(data, dict):
        r.fail(path.rstrip("."), "each [[dampers]] entry must be a table")
    if "catalogue" in data:  # a catalogue damper, keys given beside it overriding it
        from sbopt.catalogues import UnknownEntryError, damper_entry

        name = r.string(data, "catalogue", path, required=True)
        try:
            entry = damper_entry(name)
        except UnknownEntryError as exc:
            r.fail(f"{path}catalogue", str(exc))
        given = {k: v for k, v in data.items() if k != "catalogue"}
        if given.get("model", entry["model"]) != entry["model"]:
            r.fail(f"{path}model", f"the catalogue damper {name!r} is a {entry['model']} model")
        for arm in ("inboard", "outboard"):  # an arm table overrides the entry's key by key
            if isinstance(given.get(arm), dict):
                given[arm] = {**entry[arm], **given[arm]}
        data = {**entry, **given}
    model = r.string(data, "model", path, required=True, choices=("double-beam", "lumped"))
    r.string(data, "name", path)  # a label for outputs (schedule.csv's damper_type)
    if template:  # a damper type to place: no position
        if "position" in data:
            r.fail(f"{path}position", "a damper type to place has no position; remove it")
        pos = 0.5 * length
    else:
        pos = r.number(data, "position", path, "m")
    if not 0.0 < pos < length:
        r.fail(f"{path}position", f"the clamp must lie inside the span, 0 < position < "
               f"{length:g} m; got {pos:g} m")
    if model == "lumped":
        r.keys(data, path, _LUMPED_KEYS)
        return LumpedDamper(
            position_m=pos,
            clamp_mass_kg=r.number(data, "clamp_mass", path, "kg", strict=False),
            suspended_mass_kg=r.number(data, "suspended_mass", path, "kg", strict=False),
            stiffness_n_per_m=r.number(data, "stiffness", path, "N/m"),
            damping_n_s_per_m=r.number(data, "damping", path, "N s/m", required=False,
                                       default=0.0, strict=False),
        )
    r.keys(data, path, _DB_KEYS)
    ei = r.number(data, "messenger_bending_stiffness", path, "N m^2", required=False)
    mm = r.number(data, "messenger_mass_per_length", path, "kg/m", required=False, strict=False)
    return DoubleBeamDamper(
        position_m=pos,
        clamp_height_m=r.number(data, "clamp_height", path, "m", strict=False),
        inboard=_arm(r, r.table(data, "inboard", path), f"{path}inboard.", ei, mm),
        outboard=_arm(r, r.table(data, "outboard", path), f"{path}outboard.", ei, mm),
        clamp_mass_kg=r.number(data, "clamp_mass", path, "kg", required=False, default=0.0,
                               strict=False),
        clamp_rotary_inertia_kg_m2=r.number(data, "clamp_rotary_inertia", path, "kg m^2",
                                            required=False, default=0.0, strict=False),
        messenger_loss_factor=r.number(data, "messenger_loss_factor", path, "(dimensionless)",
                                       required=False, default=0.1, strict=False),
    )


def _extent(damper, length):
    if isinstance(damper, LumpedDamper):
        return damper.position_m, damper.position_m
    toward_plus = damper.position_m <= 0.5 * length
    plus, minus = (damper.inboard, damper.outboard) if toward_plus else (damper.outboard,
                                                                          damper.inboard)
    return (damper.position_m - minus.messenger_length_m,
            damper.position_m + plus.messenger_length_m)


def _damping_law(r: _Reader, dt, path, conductor=None, base_dir=None):
    from sbopt.physics.wind.self_damping import (LAW_EXPONENTS, PowerLawSelfDamping,
                                                 self_damping_law)

    if "file" in dt:  # a data file written by `sbopt calibrate`, holding [conductor_damping]
        r.keys(dt, path, {"file"})
        name = dt["file"]
        if not isinstance(name, str):
            r.fail(f"{path}file", "must be a path (string)")
        target = resolve_input(base_dir, name, f"{path}file", r.source)
        label = shown(base_dir, target)
        try:
            other = load_toml(target)
        except TomlReadError as exc:
            r.fail(f"{path}file", f"cannot read {label}: {exc}")
        inner = other.get("conductor_damping")
        if not isinstance(inner, dict) or "file" in inner:
            r.fail(f"{path}file", f"{label} must hold a [conductor_damping] table (no file key)")
        return _damping_law(_Reader(label), inner, "conductor_damping.", conductor)

    named = tuple(LAW_EXPONENTS)
    law = r.string(dt, "law", path, choices=("constant", "thesis-eq-2.8", "power-law") + named)
    if law in (None, "constant"):
        r.keys(dt, path, {"law", "ratio"})
        ratio = r.number(dt, "ratio", path, "(dimensionless)", required=False, default=0.006,
                         strict=False)
        if ratio > 0.5:
            r.fail(f"{path}ratio", f"{ratio:g} is not a conductor damping ratio (typically "
                   "0.001-0.03, at most 0.5)")
        return ConstantDamping(ratio)
    if law == "thesis-eq-2.8":
        r.keys(dt, path, {"law", "c", "alpha", "beta", "gamma"})
        if conductor is not None:
            from sbopt.physics.wind.self_damping import warn_if_not_drake

            warn_if_not_drake(conductor)
        d0 = ThesisSelfDamping()
        return ThesisSelfDamping(*(r.number(dt, k, path, "(see thesis Eq 2.8)", required=False,
                                            default=getattr(d0, k), strict=False)
                                   for k in ("c", "alpha", "beta", "gamma")))
    if conductor is None:
        r.fail(f"{path}law", "power-law damping needs the conductor")
    if law in named:
        r.keys(dt, path, {"law"})
        return self_damping_law(law, conductor)
    from sbopt.physics.wind.self_damping import K_UNITS, power_law

    r.keys(dt, path, {"law", "k", "l", "m", "n", "name", "citation", "k_units"})
    units = r.string(dt, "k_units", path, choices=tuple(K_UNITS)) or "SI"
    try:
        return power_law(
            r.number(dt, "k", path, f"the units of k_units = \"{units}\" (SI: W/m per m^l "
                     "Hz^m N^-n, y in m zero-to-peak, f in Hz, T in N)"),
            r.number(dt, "l", path, "(dimensionless)"), r.number(dt, "m", path,
                                                                  "(dimensionless)"),
            r.number(dt, "n", path, "(dimensionless)", strict=False), conductor, units,
            r.string(dt, "name", path) or "power-law", r.string(dt, "citation", path) or "",
            "given in the file")
    except ValueError as exc:
        r.fail(f"{path}k", str(exc))


def damping_given(data) -> bool:
    """True when span-file tables give a [conductor_damping] law (else the forced response
    takes the constant default and the energy balance the field default)."""
    return isinstance(data, dict) and isinstance(data.get("conductor_damping"), dict)


def parse_span(data: dict[str, Any], source: str = "<input>", extra_tables=(),
               base_dir=None) -> Span:
    """Build a Span from parsed TOML/JSON tables; raises SpanFileError on any problem.

    extra_tables: further top-level keys the caller handles itself (problem files).
    """
    r = _Reader(source)
    if not isinstance(data, dict):
        r.fail("<root>", "must be a table of [conductor], [span] and [[dampers]]")
    r.keys(data, "", set(SPAN_TABLES) | set(extra_tables))
    ct = r.table(data, "conductor", "")
    conductor = _conductor(r, ct)
    st = r.table(data, "span", "")
    r.keys(st, "span.", {"length", "supports", "support_rotational_stiffness",
                         "terrain_category", "ruling_span", "reference", *TENSION_KEYS})
    length = r.number(st, "length", "span.", "m")
    tension = _tension(r, st, "span.", conductor, length)
    for key, value, top in (("span.length", length, MAX_SPAN_M),
                            ("span.tension", tension, MAX_TENSION_N)):
        if value > top:
            r.fail(key, f"{value:g} is beyond any overhead-line span (at most {top:g}); check "
                   "the value and its unit")
    rts = conductor.rated_tensile_strength_n
    if rts is not None and tension >= rts:
        r.fail("span.tension", f"{tension:g} N is not below the conductor's rated tensile "
               f"strength {rts:g} N; lower the tension (typical: 15-25 % RTS)")
    supports = r.string(st, "supports", "span.", choices=SUPPORTS) or "pinned"
    if supports == "elastic":
        k_support = r.number(st, "support_rotational_stiffness", "span.", "N m/rad")
    else:
        if "support_rotational_stiffness" in st:
            r.fail("span.support_rotational_stiffness", 'applies to supports = "elastic" only; '
                   'remove it or set supports = "elastic"')
        k_support = 0.0 if supports in ("pinned", "suspension-clamp") else math.inf
    if supports == "suspension-clamp" and conductor.min_bending_stiffness_n_m2 is None:
        r.fail("span.supports", '"suspension-clamp" needs the conductor\'s EI_min (the strands '
               "slip at the clamp): give conductor.layers or min_bending_stiffness")
    damping = _damping_law(r, r.table(data, "conductor_damping", "", required=False),
                           "conductor_damping.", conductor, base_dir)
    raw = data.get("dampers", [])
    if not isinstance(raw, list):
        r.fail("dampers", "must be an array of tables, written [[dampers]]")
    dampers = tuple(_damper(r, d, f"dampers[{i}].", length) for i, d in enumerate(raw))
    extents = [_extent(d, length) for d in dampers]
    for i, d in enumerate(dampers):
        gap = min(d.position_m, length - d.position_m)
        if gap < 0.2:
            warnings.warn(f"{source}: dampers[{i}].position: {gap:g} m from a support, inside "
                          "the span's bending boundary layer (about 0.2-0.35 m), where the "
                          "free loop the clamp strain is taken from is not established: the "
                          "clamp strain there is ill-defined (placement refuses such layouts)",
                          SpanFileWarning, stacklevel=2)
    for i, (lo, hi) in enumerate(extents):
        if lo < 0.0 or hi > length:  # legal in a model (parametric studies), not on a line
            warnings.warn(f"{source}: dampers[{i}].position: the damper's messenger arms reach "
                          f"from {lo:g} m to {hi:g} m, beyond the span [0, {length:g}] m; the "
                          "model allows it (the arm passes the support), a line does not",
                          SpanFileWarning, stacklevel=2)
    for a in range(len(dampers)):
        for b in range(a + 1, len(dampers)):
            (lo_a, hi_a), (lo_b, hi_b) = extents[a], extents[b]
            same = dampers[a].position_m == dampers[b].position_m
            if not (same or (lo_b < hi_a and lo_a < hi_b)):
                continue
            r.fail(f"dampers[{b}].position", f"overlaps dampers[{a}] (occupies "
                   f"{lo_a:g}-{hi_a:g} m, this one {lo_b:g}-{hi_b:g} m); separate them")
    terrain = st.get("terrain_category")
    if terrain is not None and (isinstance(terrain, bool) or terrain not in (1, 2, 3, 4)):
        r.fail("span.terrain_category", "must be a CIGRE TB 273 terrain category 1, 2, 3 or 4 "
               "(1: open and flat with snow or water ... 4: built-up, trees)")
    return Span(conductor, length, tension, dampers, damping, k_support, terrain,
                supports == "suspension-clamp")


TENSION_KEYS = ("tension", "tension_percent_rts", "catenary_parameter", "temperature")
"""The [span] keys that give the tension, exactly one of which is required."""


def _tension(r: _Reader, st, path: str, conductor: Conductor, length: float) -> float:
    """The horizontal tension (N) from exactly one of the TENSION_KEYS."""
    from sbopt.physics.span_model import tension as tn

    given = [k for k in TENSION_KEYS if k in st]
    if len(given) != 1:
        r.fail(f"{path}tension", "give exactly one of tension (N), tension_percent_rts (%), "
               "catenary_parameter (H/w, m) or temperature (deg C, with [span.reference]); "
               + (f"got {', '.join(given)}" if given else "got none"))
    key = given[0]
    if key != "temperature":
        for extra in ("reference", "ruling_span"):
            if extra in st:
                r.fail(f"{path}{extra}", "applies to a tension given by temperature only")
    if key == "tension":
        return r.number(st, "tension", path, "N")
    if key == "tension_percent_rts":
        pct = r.number(st, key, path, "%")
        if conductor.rated_tensile_strength_n is None:
            r.fail(f"{path}{key}", "needs conductor.rated_tensile_strength (N)")
        if not 0 < pct < 100:
            r.fail(f"{path}{key}", f"must lie in (0, 100) %, got {pct:g} (typical: 15-25 %)")
        return tn.tension_from_percent_rts(conductor, pct)
    if key == "catenary_parameter":
        return tn.tension_from_catenary_parameter(conductor, r.number(st, key, path, "m"))
    t2 = r.number(st, "temperature", path, "deg C", minimum=-80.0, strict=False)
    if t2 > 150.0:
        r.fail(f"{path}temperature", f"{t2:g} deg C is beyond a conductor's range (-80 to 150)")
    ref = r.table(st, "reference", path)
    r.keys(ref, f"{path}reference.", {"temperature", "tension", "tension_percent_rts",
                                      "catenary_parameter"})
    t1 = r.number(ref, "temperature", f"{path}reference.", "deg C", minimum=-80.0,
                  strict=False, maximum=150.0, what="a conductor's range (-80 to 150 deg C)")
    h1 = _tension(r, {k: v for k, v in ref.items() if k != "temperature"},
                  f"{path}reference.", conductor, length)
    ruling = r.number(st, "ruling_span", path, "m", required=False, minimum=1.0,
                      maximum=5000.0, what="a span length (a ruling span is one)") or length
    annealed = any(lay.material == "aluminium-annealed" for lay in conductor.layers)
    if annealed and (conductor.elastic_modulus_pa is None
                     or conductor.thermal_expansion_per_k is None):
        missing = [f for f, v in (("elastic_modulus", conductor.elastic_modulus_pa),
                                  ("thermal_expansion", conductor.thermal_expansion_per_k))
                   if v is None]
        r.fail(f"conductor.{missing[0]}",
               "ACSS (annealed aluminium wires) has no citable final elastic modulus or "
               "thermal expansion, and its aluminium carries little stress above the knee "
               "point, so the rule of mixtures that serves ACSR does not describe it: a "
               "tension from span.temperature needs conductor.elastic_modulus (Pa) and "
               "conductor.thermal_expansion (1/K) from the manufacturer's stress-strain data "
               "(missing: " + ", ".join(missing) + "); or give the tension itself (span."
               "tension, tension_percent_rts or catenary_parameter)")
    for field_, value in (("elastic_modulus", conductor.elastic_modulus_pa),
                          ("thermal_expansion", conductor.thermal_expansion_per_k),
                          ("area", conductor.area_m2)):
        if value is None:
            r.fail(f"conductor.{field_}", "a tension from span.temperature needs the "
                   "conductor's final elastic_modulus (Pa), thermal_expansion (1/K) and area "
                   "(m^2, or its stranding); give them or a catalogue conductor")
    return tn.change_of_state_tension(conductor, ruling, h1, t1, t2)


_CONDUCTOR_KEYS = {"name", "diameter", "mass_per_length", "bending_stiffness",
                   "rated_tensile_strength", "outer_wire_diameter", "outer_wire_youngs_modulus",
                   "min_bending_stiffness", "layers", "area", "elastic_modulus",
                   "thermal_expansion", "catalogue"}


def _layers(r: _Reader, ct):
    raw = ct.get("layers", [])
    if not isinstance(raw, list):
        r.fail("conductor.layers", "must be an array of tables {wires, wire_diameter, material "
               "or youngs_modulus}, from the core outwards")
    out = []
    for i, lt in enumerate(raw):
        path = f"conductor.layers[{i}]."
        if not isinstance(lt, dict):
            r.fail(path.rstrip("."), "must be a table {wires, wire_diameter, material or "
                   "youngs_modulus}")
        r.keys(lt, path, {"wires", "wire_diameter", "material", "youngs_modulus"})
        wires = lt.get("wires")
        if isinstance(wires, bool) or not isinstance(wires, int) or not 1 <= wires <= 200:
            r.fail(f"{path}wires", f"must be a whole number of wires 1-200, got {wires!r}")
        material = r.string(lt, "material", path) or ""
        modulus = r.number(lt, "youngs_modulus", path, "Pa", required=False)
        if modulus is None:
            if material not in MATERIAL_MODULUS_PA:
                r.fail(f"{path}youngs_modulus", "missing: give the wire's modulus in Pa, or a "
                       "material of " + ", ".join(MATERIAL_MODULUS_PA))
            modulus = MATERIAL_MODULUS_PA[material]
        out.append(WireLayer(wires, r.number(lt, "wire_diameter", path, "m"), modulus, material))
    return tuple(out)


def _conductor(r: _Reader, ct) -> Conductor:
    r.keys(ct, "conductor.", _CONDUCTOR_KEYS)
    p = "conductor."
    if "catalogue" in ct:  # a catalogue entry, any key given beside it overriding it
        from sbopt.catalogues import UnknownEntryError, conductor_entry

        name = r.string(ct, "catalogue", p, required=True)
        try:
            entry = conductor_entry(name)
        except UnknownEntryError as exc:
            r.fail("conductor.catalogue", str(exc))
        if "layers" in ct:  # a new stranding: what followed from the old one goes
            for key in ("elastic_modulus", "thermal_expansion", "bending_stiffness", "area"):
                entry.pop(key, None)
        ct = {**entry, **{k: v for k, v in ct.items() if k != "catalogue"}}
        if "layers" in ct and isinstance(ct["layers"], list) and all(
                isinstance(lay, dict) and lay.get("material") in (
                    "aluminium", "aluminium-alloy", "aluminium-annealed", "steel")
                and "youngs_modulus" not in lay for lay in ct["layers"]):
            from sbopt.catalogues import derived_properties

            try:
                ct = derived_properties(ct)
            except (KeyError, TypeError, ValueError):
                pass  # left to the checks below, which name the field
    conductor = Conductor(
        diameter_m=r.number(ct, "diameter", p, "m"),
        mass_per_length_kg_m=r.number(ct, "mass_per_length", p, "kg/m"),
        bending_stiffness_n_m2=r.number(ct, "bending_stiffness", p, "N m^2"),
        rated_tensile_strength_n=r.number(ct, "rated_tensile_strength", p, "N", required=False),
        name=r.string(ct, "name", p),
        outer_wire_diameter_m=r.number(ct, "outer_wire_diameter", p, "m", required=False),
        outer_wire_youngs_modulus_pa=r.number(ct, "outer_wire_youngs_modulus", p, "Pa",
                                              required=False),
        layers=_layers(r, ct),
        min_bending_stiffness_n_m2=r.number(ct, "min_bending_stiffness", p, "N m^2",
                                            required=False),
        area_m2=r.number(ct, "area", p, "m^2", required=False),
        elastic_modulus_pa=r.number(ct, "elastic_modulus", p, "Pa", required=False,
                                    minimum=1.0e10, maximum=3.0e11,
                                    what="a stranded conductor's final modulus (ACSR about "
                                         "60-90 GPa; give it in Pa)"),
        thermal_expansion_per_k=r.number(ct, "thermal_expansion", p, "1/K", required=False,
                                         minimum=1.0e-6, maximum=5.0e-5,
                                         what="a conductor's expansion coefficient (about "
                                              "11-23e-6 /K)"),
    )
    if conductor.diameter_m > MAX_DIAMETER_M:
        r.fail("conductor.diameter", f"{conductor.diameter_m:g} m is beyond any conductor (at "
               f"most {MAX_DIAMETER_M:g} m); give it in metres")
    sd = conductor.stranded_diameter_m
    if sd is not None and abs(sd / conductor.diameter_m - 1.0) > 0.03:
        r.fail("conductor.layers", f"the stranding gives an outer diameter of {sd * 1e3:.2f} mm, "
               f"not conductor.diameter = {conductor.diameter_m * 1e3:.2f} mm (more than 3 % "
               "apart); check the wire counts and diameters")
    ei_min = conductor.min_bending_stiffness_n_m2
    if ei_min is not None and ei_min > conductor.bending_stiffness_n_m2:
        r.fail("conductor.bending_stiffness", f"{conductor.bending_stiffness_n_m2:g} N m^2 is "
               f"below EI_min = {ei_min:g} N m^2 (all wires bending on their own axes); a "
               "stranded conductor lies between EI_min and EI_max")
    return conductor


def parse_damper_type(data, source: str, path: str, length_m: float):
    """A damper type (span-file damper keys without position) for placement problems."""
    return _damper(_Reader(source), data, path, length_m, template=True)


MAX_SPAN_M = 10_000.0
"""Longest span accepted, m (the longest crossings are about 5 km)."""
MAX_TENSION_N = 2.0e6
"""Largest tension accepted, N (above the RTS of any single conductor)."""
MAX_DIAMETER_M = 0.2
"""Largest conductor diameter accepted, m."""

MAX_TOML_BYTES = 1 << 20
"""Largest input file read (1 MiB): span, problem, sweep and damping-law files are small."""
MAX_TOML_DEPTH = 32
"""Deepest nesting of tables and arrays accepted."""


class TomlReadError(ValueError):
    """A TOML file cannot be read; the message says why and what to do."""


def _depth(value, limit, level=0):
    if level > limit:
        return level
    if isinstance(value, dict):
        return max([_depth(v, limit, level + 1) for v in value.values()] or [level])
    if isinstance(value, list):
        return max([_depth(v, limit, level + 1) for v in value] or [level])
    return level


def load_toml(path) -> dict:
    """The tables of a TOML file, or TomlReadError: not a regular file, larger than
    MAX_TOML_BYTES, not UTF-8 (a UTF-8 byte-order mark is accepted), malformed, or nested
    deeper than MAX_TOML_DEPTH."""
    path = Path(path)
    try:
        if not path.is_file():
            raise TomlReadError("cannot read: " + ("not a regular file" if path.exists()
                                                   else "no such file"))
        size = path.stat().st_size
        if size > MAX_TOML_BYTES:
            raise TomlReadError(f"{size} bytes, more than the {MAX_TOML_BYTES} a TOML input may "
                                "have")
        raw = path.read_bytes()
    except OSError as exc:
        raise TomlReadError(f"cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TomlReadError(f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                            f"{exc.start}); save the file as UTF-8") from None
    return loads_toml(text)


def loads_toml(text: str) -> dict:
    """TOML text to tables, or TomlReadError: malformed, or nested deeper than
    MAX_TOML_DEPTH (no RecursionError, however deep)."""
    if len(text) > MAX_TOML_BYTES:
        raise TomlReadError(f"{len(text)} characters, more than the {MAX_TOML_BYTES} a TOML "
                            "input may have")
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise TomlReadError(f"malformed TOML: {exc}") from None
    except RecursionError:
        raise TomlReadError(f"malformed TOML: nested deeper than {MAX_TOML_DEPTH} levels") \
            from None
    if _depth(data, MAX_TOML_DEPTH) > MAX_TOML_DEPTH:
        raise TomlReadError(f"nested deeper than {MAX_TOML_DEPTH} levels of tables and arrays")
    return data


def read_toml(path) -> dict:
    """The tables of a TOML file; SpanFileError if it cannot be read or is malformed."""
    try:
        return load_toml(path)
    except TomlReadError as exc:
        field = "<toml>" if str(exc).startswith(("malformed", "nested")) else "<file>"
        raise SpanFileError(field, str(exc), str(path)) from None


def load_span(path, base_dir=None) -> Span:
    """Read and validate a span file (TOML); the files it names are relative to its folder,
    or confined to the same job when base_dir is a :class:`sbopt.io.inputs.JobFiles`."""
    path = Path(path)
    return parse_span(read_toml(path), shown(base_dir, path),
                      base_dir=child_base(base_dir, path) if base_dir is not None
                      else path.parent)


def _arm_dict(arm: DamperArm):
    return {"mass": arm.mass_kg, "rotary_inertia": arm.rotary_inertia_kg_m2,
            "messenger_length": arm.messenger_length_m,
            "messenger_bending_stiffness": arm.messenger_bending_stiffness_n_m2,
            "messenger_mass_per_length": arm.messenger_mass_per_length_kg_m}


def damper_to_table(d) -> dict[str, Any]:
    """A damper type's problem-file [damper] table (no position)."""
    if isinstance(d, LumpedDamper):
        return {"model": "lumped", "clamp_mass": d.clamp_mass_kg,
                "suspended_mass": d.suspended_mass_kg, "stiffness": d.stiffness_n_per_m,
                "damping": d.damping_n_s_per_m}
    return {"model": "double-beam", "clamp_height": d.clamp_height_m,
            "clamp_mass": d.clamp_mass_kg, "clamp_rotary_inertia": d.clamp_rotary_inertia_kg_m2,
            "messenger_loss_factor": d.messenger_loss_factor,
            "inboard": _arm_dict(d.inboard), "outboard": _arm_dict(d.outboard)}


def toml_table(name: str, table: dict) -> str:
    """A flat TOML rendering of one table with sub-tables (numbers, strings, booleans)."""
    lines, subs = [f"[{name}]"], []
    for k, v in table.items():
        if isinstance(v, dict):
            subs.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in subs:
        lines.append(f"[{name}.{k}]")
        lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(v)


def span_to_dict(span: Span) -> dict[str, Any]:
    """The span-file tables of a Span (inverse of :func:`parse_span`)."""
    c = span.conductor
    cond = {"diameter": c.diameter_m, "mass_per_length": c.mass_per_length_kg_m,
            "bending_stiffness": c.bending_stiffness_n_m2,
            "outer_wire_youngs_modulus": c.outer_wire_youngs_modulus_pa}
    for key, val in (("name", c.name), ("rated_tensile_strength", c.rated_tensile_strength_n),
                     ("outer_wire_diameter", c.outer_wire_diameter_m),
                     ("min_bending_stiffness", c.min_bending_stiffness_n_m2)):
        if val is not None:
            cond[key] = val
    if c.layers:
        cond["layers"] = [{"wires": lay.wires, "wire_diameter": lay.wire_diameter_m,
                           "youngs_modulus": lay.youngs_modulus_pa,
                           **({"material": lay.material} if lay.material else {})}
                          for lay in c.layers]
    law = span.conductor_damping
    if isinstance(law, ConstantDamping):
        damping = {"law": "constant", "ratio": law.ratio}
    elif not isinstance(law, ThesisSelfDamping):
        damping = {"law": "power-law", "name": law.name, "citation": law.citation, "k": law.k,
                   "l": law.l, "m": law.m, "n": law.n}
    else:
        damping = {"law": "thesis-eq-2.8", "c": law.c, "alpha": law.alpha, "beta": law.beta,
                   "gamma": law.gamma}
    dampers = []
    for d in span.dampers:
        if isinstance(d, LumpedDamper):
            dampers.append({"model": "lumped", "position": d.position_m,
                            "clamp_mass": d.clamp_mass_kg, "suspended_mass": d.suspended_mass_kg,
                            "stiffness": d.stiffness_n_per_m, "damping": d.damping_n_s_per_m})
        else:
            dampers.append({"model": "double-beam", "position": d.position_m,
                            "clamp_height": d.clamp_height_m, "clamp_mass": d.clamp_mass_kg,
                            "clamp_rotary_inertia": d.clamp_rotary_inertia_kg_m2,
                            "messenger_loss_factor": d.messenger_loss_factor,
                            "inboard": _arm_dict(d.inboard), "outboard": _arm_dict(d.outboard)})
    k = span.support_rotational_stiffness_n_m_per_rad
    st = {"length": span.length_m, "tension": span.tension_n, "supports": span.supports}
    if span.supports == "elastic":
        st["support_rotational_stiffness"] = k
    return {"conductor": cond, "span": st,
            "conductor_damping": damping, "dampers": dampers}
