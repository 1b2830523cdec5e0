"""Placement problem files (TOML in SI units), parsed into a PlacementProblem and SolverSettings.

Schema (a contract: extend, never rename)::

    name = "..."                          optional
    span = "other.toml"                   a span file (relative to this file), or the span-file
                                          tables [conductor], [span], [conductor_damping] inline
    [damper]                              the damper type to place (span-file damper keys, no
                                          position), catalogue = "name", or file = "d.toml"
                                          (a [damper] table, e.g. from sbopt calibrate
                                          damper), keys beside either overriding; default:
                                          the span file's first damper
    [wind]                                speed_min, speed_max (m/s), strouhal_number,
                                          design_speeds = {low, medium, high} (m/s),
                                          [wind.sub_bands] name = [v_min, v_max] (m/s)
    [excitation]                          kind = "point-force" | "distributed" | "ebm",
                                          amplitude (N),
                                          position (m), amplitude_per_length (N/m),
                                          lift_coefficient, air_density (kg/m^3),
                                          [excitation.damping] like [conductor_damping]
                                          (ebm default: the field law noiseux-1991, k
                                          calibrated to CIGRE TB 273's undamped limit);
                                          ebm: wind_power_curve, turbulence_intensity
                                          (cigre curves: a number, 0 for smooth flow, or
                                          "terrain", the ebm default: from the span's TB 273
                                          category by turbulence_model = "tb273" (default)
                                          | "en-1991-1-4" with height_above_ground in m,
                                          sbopt.physics.wind.turbulence),
                                          coupling = "coupled" (default) | "one-way"
    [design]                              dampers_per_end (1-4, or [min, max] from 0: the
                                          bare span is then a candidate and a baseline),
                                          position_min,
                                          position_max (m), orientation_variable,
                                          arrangement = "free" | "symmetric", min_spacing (m),
                                          loop_length_form = "taut-beam" | "string"
    [objectives]                          minimise = [...metric names], strain_method
                                          ("outer-wire" default, "poffenberger-swart",
                                          "fymax", "solid-beam", "legacy-thesis"),
                                          strain_convention = "zero-to-peak" (default) |
                                          "peak-to-peak" (of strain metrics and their limits),
                                          grid_factor, grid_amplitude ("resonance" or a
                                          peak-to-peak amplitude over D), peaks_refined
    [constraints]                         metric = upper limit, ...; damper_rated_power (W)
                                          with damper_power_safety_factor (default 1.5):
                                          max_damper_power_w <= rated / factor
    [solver]                              algorithm = "nsga2" | "slsqp", population, generations,
                                          seed, starts, ftol, maxiter, objective, aggregate_error
    [fatigue]                             weibull_shape, weibull_scale (m/s), layers =
                                          "multi-layer" | "single-layer", time_fraction: the
                                          fatigue metrics, and the wind of every EBM
                                          recommendation's stated life (default
                                          sbopt.problems.verdict.DEFAULT_FATIGUE)
    [decision]                            how the recommended layout is chosen: rule =
                                          "fewest-then-margin" (default) | "knee",
                                          installation_tolerance (m, default 0.01: closer
                                          layouts are one design), tie_margin (fraction, 0.01),
                                          tb273 = "require" (default: at least one damper
                                          per end where CIGRE TB 273 says the span needs
                                          them) | "report", plateau (fraction, 0.1: ties
                                          are broken by the widest plateau within +-10 %
                                          of each distance), common_distance (false; a line
                                          sweep: one layout per conductor and tension
                                          band), tension_band (m of H/w, 100)

One module, about 650 lines, and kept whole: it is the problem file's schema and its one
parser, each check beside the key it checks.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from sbopt.io.inputs import JobFiles, child_base, resolve_input, shown
from sbopt.io.span_file import (SPAN_TABLES, TomlReadError, _damping_law, _Reader,
                                damping_given, load_span, load_toml, parse_damper_type,
                                parse_span, read_toml)
from sbopt.problems.placement import Design, Excitation, Fatigue, PlacementProblem, WindBand
from sbopt.solvers.settings import DecisionSettings, SolverSettings

__all__ = ["load_problem", "parse_problem", "ProblemFile", "inline_inputs"]

MAX_WIND_M_S = 30.0
"""Highest wind speed of a band accepted, m/s (aeolian vibration is a 1-7 m/s phenomenon)."""
MAX_SCENARIOS = 500
"""Most scenarios an uncertainty set may hold (each is a full evaluation of every layout)."""
MAX_POPULATION = 2000
"""Largest NSGA-II population accepted (a 100 x 100 run takes under a minute on 2 cores)."""
MAX_GENERATIONS = 2000
"""Most NSGA-II generations accepted."""

_TOP = {"name", "span", "damper", "wind", "excitation", "design", "objectives", "constraints",
        "solver", "fatigue", "uncertainty", "decision"}


class ProblemFile:
    """A parsed problem file: problem, solver settings, the raw tables and their hash."""

    def __init__(self, problem: PlacementProblem, solver: SolverSettings, raw: dict, digest: str,
                 source: str, base_dir=None, decision: DecisionSettings | None = None):
        self.problem, self.solver, self.raw, self.digest, self.source = (problem, solver, raw,
                                                                         digest, source)
        self.decision = decision or DecisionSettings()
        self.base_dir = base_dir if isinstance(base_dir, JobFiles) else Path(
            base_dir or ".").resolve()


def _read_table(r: _Reader, field: str, base, name: str, table: str) -> dict:
    target = resolve_input(base, name, field, r.source)
    label = shown(base, target)
    try:
        other = load_toml(target)
    except TomlReadError as exc:
        r.fail(field, f"cannot read {label}: {exc}")
    inner = other.get(table)
    if not isinstance(inner, dict) or "file" in inner:
        r.fail(field, f"{label} must hold a [{table}] table (no file key)")
    return inner


def _inline_law(r: _Reader, table, field: str, base):
    if isinstance(table, dict) and isinstance(table.get("file"), str) and len(table) == 1:
        return _read_table(r, field, base, table["file"], "conductor_damping")
    return table


def inline_inputs(data: dict, base_dir=None, source: str = "<input>") -> dict:
    """A problem's tables with every file it names read in: the span file (its conductor,
    span, damping and, unless [damper] is given, its first damper as the type to place),
    damping-law files and damper files. The result parses without reading any file, so a
    run folder that stores it never depends on files outside it."""
    import copy

    r = _Reader(source)
    out = copy.deepcopy(data)
    base = base_dir if isinstance(base_dir, JobFiles) else Path(base_dir or ".")
    if isinstance(out.get("span"), str):
        path = resolve_input(base, out["span"], "span", source)
        try:
            span = load_toml(path)
        except TomlReadError as exc:
            r.fail("span", f"cannot read the span file {shown(base, path)}: {exc}")
        del out["span"]
        if "conductor_damping" in span:
            span["conductor_damping"] = _inline_law(r, span["conductor_damping"],
                                                    "conductor_damping.file",
                                                    child_base(base, path))
        if "damper" not in out and isinstance(span.get("dampers"), list) and span["dampers"]:
            damper = dict(span["dampers"][0])
            damper.pop("position", None)
            out["damper"] = damper
        for key in ("conductor", "span", "conductor_damping"):
            if key in span:
                out[key] = span[key]
    if "conductor_damping" in out:
        out["conductor_damping"] = _inline_law(r, out["conductor_damping"],
                                               "conductor_damping.file", base)
    exc_t = out.get("excitation")
    if isinstance(exc_t, dict) and "damping" in exc_t:
        exc_t["damping"] = _inline_law(r, exc_t["damping"], "excitation.damping.file", base)
    dt = out.get("damper")
    if isinstance(dt, dict) and isinstance(dt.get("file"), str):
        inner = _read_table(r, "damper.file", base, dt["file"], "damper")
        out["damper"] = {"name": Path(dt["file"]).stem, **inner,
                         **{k: v for k, v in dt.items() if k != "file"}}
    return out


def _turbulence(r: _Reader, e, span, wind_curve, kind="ebm"):
    """[excitation] turbulence_intensity: a number, or "terrain" (from the span's TB 273
    terrain category by excitation.turbulence_model: "tb273", the default, or "en-1991-1-4"
    at excitation.height_above_ground m); the default for the EBM on a CIGRE curve is
    "terrain" (the field self-damping default is calibrated with it). Returns (Iu or None,
    source in words)."""
    from sbopt.physics.wind.turbulence import TURBULENCE_MODELS, turbulence_from_terrain

    field = "excitation.turbulence_intensity"
    height = r.number(e, "height_above_ground", "excitation.", "m", required=False,
                      maximum=300.0, what="an overhead conductor's height")
    model = r.string(e, "turbulence_model", "excitation.", choices=TURBULENCE_MODELS)
    value = e.get("turbulence_intensity")
    cigre = wind_curve.startswith("cigre")
    if value is not None and not cigre:
        r.fail(field, "applies to the cigre curves only (the other curves are measured data "
               "with their own turbulence)")
    if value is None and kind == "ebm" and cigre:
        value = "terrain"
    if isinstance(value, str) and value != "terrain":
        r.fail(field, f'must be a number (dimensionless, e.g. 0.15; 0 for smooth flow) or '
               f'"terrain", got {value!r}')
    if value == "terrain":
        model = model or "tb273"
        if model == "tb273" and height is not None:
            r.fail("excitation.height_above_ground", 'applies to turbulence_model = '
                   '"en-1991-1-4" only: the default "tb273" model takes CIGRE TB 273\'s '
                   "typical intensity of the terrain category and no height; remove it, or "
                   'add turbulence_model = "en-1991-1-4"')
        if model == "en-1991-1-4" and height is None:
            r.fail("excitation.height_above_ground", 'missing: turbulence_model = '
                   '"en-1991-1-4" needs the conductor\'s mean height above ground in m (the '
                   "attachment height less about 2/3 of the sag)")
        try:
            est = turbulence_from_terrain(span.terrain_category, height, model)
        except ValueError as exc:
            r.fail("excitation.height_above_ground" if height is not None else field, str(exc))
        return est.intensity, est.describe()
    if height is not None or model is not None:
        r.fail("excitation.height_above_ground" if height is not None else
               "excitation.turbulence_model", 'applies only with turbulence_intensity = '
               '"terrain"')
    iu = r.number(e, "turbulence_intensity", "excitation.", "(dimensionless)", required=False,
                  strict=False)
    if iu is not None and iu >= 1.0:
        r.fail(field, f"must be a fraction below 1 (0.15 means 15 %), got {iu:g}")
    if iu == 0.0:
        return iu, "smooth flow (Iu = 0 as given)"
    return iu, ("" if iu is None else f"Iu = {iu:.3g} as given")


def _bool(r: _Reader, data, key, path, default):
    if key not in data:
        return default
    if not isinstance(data[key], bool):
        r.fail(f"{path}{key}", f"must be true or false, got {data[key]!r}")
    return data[key]


def _int(r: _Reader, data, key, path, default, minimum=1, maximum=None):
    if key not in data:
        return default
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        r.fail(f"{path}{key}", f"must be a whole number >= {minimum}, got {v!r}")
    if maximum is not None and v > maximum:
        r.fail(f"{path}{key}", f"must be at most {maximum}, got {v!r}")
    return v


def _bounded(r: _Reader, data, key, path, default, lo, hi, what):
    v = r.number(data, key, path, "(dimensionless)", required=False, default=default)
    if not lo <= v <= hi:
        r.fail(f"{path}{key}", f"{what} must lie in [{lo:g}, {hi:g}], got {v:g}")
    return v


def _grid_amplitude(r: _Reader, o) -> float | str:
    """objectives.grid_amplitude: "resonance" (default) or a peak-to-peak amplitude over D."""
    v = o.get("grid_amplitude", "resonance")
    if v == "resonance":
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        r.fail("objectives.grid_amplitude", f'must be "resonance" or a number (peak-to-peak '
               f"amplitude over D, e.g. 0.01), got {v!r}")
    if not 1e-4 <= v <= 10.0:
        r.fail("objectives.grid_amplitude", f"the peak-to-peak amplitude over D must lie in "
               f"[0.0001, 10], got {v:g}")
    return float(v)


def parse_problem(data: dict[str, Any], source: str = "<input>", base_dir=None) -> ProblemFile:
    """Validate problem tables; ``span = "file"`` is resolved against base_dir."""
    r = _Reader(source)
    if not isinstance(data, dict):
        r.fail("<root>", "must be a table")
    r.keys(data, "", _TOP | set(SPAN_TABLES))
    if "span" in data and isinstance(data["span"], str):
        for key in ("conductor", "conductor_damping", "dampers"):
            if key in data:
                r.fail(key, "give the span either as span = \"file.toml\" or inline, not both")
        path = resolve_input(base_dir, data["span"], "span", source)
        span = load_span(path, base_dir)
        span_law_given = damping_given(load_toml(path))
    else:
        span = parse_span({k: v for k, v in data.items() if k in SPAN_TABLES}, source,
                          extra_tables=(), base_dir=base_dir)
        span_law_given = damping_given(data)
    length = span.length_m
    damper_text = ""
    if "damper" in data:
        dt = r.table(data, "damper", "")
        dsource = source
        if "file" in dt:  # a damper file written by `sbopt calibrate damper`
            if not isinstance(dt["file"], str):
                r.fail("damper.file", "must be a path (string)")
            target = resolve_input(base_dir, dt["file"], "damper.file", source)
            label = shown(base_dir, target)
            try:
                inner = load_toml(target)
            except TomlReadError as exc:
                r.fail("damper.file", f"cannot read {label}: {exc}")
            if not isinstance(inner.get("damper"), dict) or "file" in inner["damper"]:
                r.fail("damper.file", f"{label} must hold a [damper] table (no file key)")
            dt = {**inner["damper"], **{k: v for k, v in dt.items() if k != "file"}}
            dsource = f"{label} (via {source})"
            damper_text = target.read_text(encoding="utf-8")
        damper = parse_damper_type(dt, dsource, "damper.", length)
    elif span.dampers:
        damper = span.dampers[0]
    else:
        r.fail("damper", "missing: give [damper] (the damper type to place) or a span file "
               "with a damper")

    w = r.table(data, "wind", "", required=False)
    r.keys(w, "wind.", {"speed_min", "speed_max", "strouhal_number", "design_speeds",
                        "sub_bands"})
    w0 = WindBand()
    v_min = r.number(w, "speed_min", "wind.", "m/s", required=False, default=w0.speed_min_m_s)
    v_max = r.number(w, "speed_max", "wind.", "m/s", required=False, default=w0.speed_max_m_s)
    if v_max <= v_min:
        r.fail("wind.speed_max", f"must exceed wind.speed_min ({v_min:g} m/s)")
    if v_max > MAX_WIND_M_S:
        r.fail("wind.speed_max", f"{v_max:g} m/s is beyond aeolian vibration (vortex lock-in is "
               f"a light, steady wind; at most {MAX_WIND_M_S:g} m/s is accepted)")
    ds = w.get("design_speeds", dict(w0.design_speeds_m_s))
    if not isinstance(ds, dict) or not ds:
        r.fail("wind.design_speeds", "must be a table of name = speed (m/s)")
    design_speeds = tuple((k, r.number(ds, k, "wind.design_speeds.", "m/s")) for k in ds)
    sb = w.get("sub_bands", {n: [a, b] for n, a, b in w0.sub_bands})
    if not isinstance(sb, dict):
        r.fail("wind.sub_bands", "must be a table of name = [v_min, v_max] (m/s)")
    subs = []
    for k, v in sb.items():
        if (not isinstance(v, list) or len(v) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
                or not v_min <= v[0] < v[1] <= v_max):
            r.fail(f"wind.sub_bands.{k}", f"must be [v_min, v_max] inside [{v_min:g}, "
                   f"{v_max:g}] m/s with v_min < v_max, got {v!r}")
        subs.append((k, float(v[0]), float(v[1])))
    wind = WindBand(v_min, v_max, r.number(w, "strouhal_number", "wind.", "(dimensionless)",
                                           required=False, default=w0.strouhal_number),
                    design_speeds, tuple(subs))

    e = r.table(data, "excitation", "", required=False)
    r.keys(e, "excitation.", {"kind", "amplitude", "position", "amplitude_per_length",
                              "lift_coefficient", "air_density", "damping", "wind_power_curve",
                              "turbulence_intensity", "turbulence_model",
                              "height_above_ground", "coupling"})
    kind = r.string(e, "kind", "excitation.", choices=("point-force", "distributed", "ebm")) \
        or "point-force"
    from sbopt.physics.wind.wind_power import CURVES

    wind_curve = r.string(e, "wind_power_curve", "excitation.", choices=tuple(CURVES)) or "cigre"
    iu, iu_source = _turbulence(r, e, span, wind_curve, kind)
    coupling = r.string(e, "coupling", "excitation.", choices=("coupled", "one-way"))
    if coupling is not None and kind != "ebm":
        r.fail("excitation.coupling", 'applies to kind = "ebm" only')
    e0 = Excitation()
    pos = r.number(e, "position", "excitation.", "m", required=False)
    if pos is not None and not 0 < pos < length:
        r.fail("excitation.position", f"must lie inside the span (0, {length:g}) m")
    from sbopt.physics.wind.self_damping import (FIELD_DEFAULT_LAW, self_damping_law,
                                                 warn_if_laboratory_law)

    if "damping" in e:
        law = _damping_law(r, r.table(e, "damping", "excitation."), "excitation.damping.",
                           span.conductor, base_dir)
    elif kind == "ebm" and not span_law_given:  # the field default, calibrated to TB 273
        law = self_damping_law(FIELD_DEFAULT_LAW, span.conductor)
    else:
        law = span.conductor_damping
    warn_if_laboratory_law(law, length)
    excitation = Excitation(
        kind, r.number(e, "amplitude", "excitation.", "N", required=False,
                       default=e0.amplitude_n),
        pos, r.number(e, "amplitude_per_length", "excitation.", "N/m", required=False),
        r.number(e, "lift_coefficient", "excitation.", "(dimensionless)", required=False,
                 default=e0.lift_coefficient),
        r.number(e, "air_density", "excitation.", "kg/m^3", required=False,
                 default=e0.air_density_kg_m3), law, wind_curve, iu, coupling or "coupled",
        iu_source)

    d = r.table(data, "design", "", required=False)
    r.keys(d, "design.", {"dampers_per_end", "position_min", "position_max",
                          "orientation_variable", "arrangement", "min_spacing",
                          "loop_length_form"})
    count = d.get("dampers_per_end", 1)
    if isinstance(count, list):
        if (len(count) != 2 or not all(isinstance(c, int) and not isinstance(c, bool)
                                       for c in count) or not 0 <= count[0] <= count[1] <= 4
                or count[1] == 0):
            r.fail("design.dampers_per_end", f"must be a count 1-4 or a range [min, max] with "
                   f"0 <= min <= max <= 4 and max >= 1 (min 0: the bare span is a candidate and "
                   f"a baseline), got {count!r}")
        count = (count[0], count[1])
    else:
        if d.get("dampers_per_end") == 0:
            r.fail("design.dampers_per_end", "0 leaves nothing to place; to ask whether the "
                   "span needs a damper at all give a range, e.g. [0, 3]")
        count = _int(r, d, "dampers_per_end", "design.", 1)
        if count > 4:
            r.fail("design.dampers_per_end", "at most 4 dampers per span end")
    d0 = Design()
    design = Design(
        count, r.number(d, "position_min", "design.", "m", required=False,
                        default=d0.position_min_m),
        r.number(d, "position_max", "design.", "m", required=False),
        _bool(r, d, "orientation_variable", "design.", True),
        r.string(d, "arrangement", "design.", choices=("free", "symmetric")) or "free",
        r.number(d, "min_spacing", "design.", "m", required=False, default=0.0, strict=False),
        r.string(d, "loop_length_form", "design.", choices=("taut-beam", "string"))
        or "taut-beam")
    from sbopt.problems.placement import MIN_CLAMP_DISTANCE_M

    if design.position_min_m < MIN_CLAMP_DISTANCE_M:
        c_ = span.conductor
        layer = (c_.bending_stiffness_n_m2 / span.tension_n) ** 0.5
        r.fail("design.position_min", f"{design.position_min_m:g} m lets a damper sit within "
               f"{MIN_CLAMP_DISTANCE_M:g} m of the suspension clamp, inside the span's bending "
               f"boundary layer (sqrt(EI/T) = {layer:.2f} m here), where the free loop the "
               "clamp strain is taken from is not established (two reasonable definitions of "
               "its slope differ by up to 31 %): give at least "
               f"{MIN_CLAMP_DISTANCE_M:g} m")

    fatigue = None
    if "fatigue" in data:
        ft = r.table(data, "fatigue", "")
        r.keys(ft, "fatigue.", {"weibull_shape", "weibull_scale", "layers", "time_fraction"})
        f0 = Fatigue()
        fatigue = Fatigue(
            r.number(ft, "weibull_shape", "fatigue.", "(dimensionless)", required=False,
                     default=f0.weibull_shape),
            r.number(ft, "weibull_scale", "fatigue.", "m/s", required=False,
                     default=f0.weibull_scale_m_s),
            r.string(ft, "layers", "fatigue.", choices=("multi-layer", "single-layer"))
            or f0.layers,
            r.number(ft, "time_fraction", "fatigue.", "(dimensionless)", required=False,
                     default=1.0))
        if not 0 < fatigue.time_fraction <= 1:
            r.fail("fatigue.time_fraction", "must lie in (0, 1]")
        if not span.conductor.has_outer_wire_data:
            r.fail("fatigue", "needs the conductor's stranding (conductor.layers, or "
                   "outer_wire_diameter and min_bending_stiffness) for the Poffenberger-Swart "
                   "outer-wire stress")

    uncertainty = None
    if "uncertainty" in data:
        from sbopt.problems.robust import PARAMETERS, UNITS, Uncertainty

        ut = r.table(data, "uncertainty", "")
        r.keys(ut, "uncertainty.", set(PARAMETERS) | {"position_tolerance", "combination",
                                                      "percentile", "fragility_threshold"})
        values = []
        for key in PARAMETERS:
            if key not in ut:
                continue
            vals = ut[key]
            if key == "supports":
                from sbopt.physics.span_model.span import support_stiffness

                try:  # named supports stay names (a suspension clamp follows the tension)
                    ks = tuple(v if v == "suspension-clamp" else support_stiffness(v)
                               for v in vals) if isinstance(vals, list) \
                        and vals and not any(isinstance(v, bool) for v in vals) else None
                except (TypeError, ValueError):
                    ks = None
                if ks is None:
                    r.fail("uncertainty.supports", 'must be a list of "pinned", '
                           '"suspension-clamp", "clamped" or rotational stiffnesses in N m/rad '
                           '(>= 0), e.g. ["pinned", "suspension-clamp"]')
                if "suspension-clamp" in ks and span.conductor.min_bending_stiffness_n_m2 is None:
                    r.fail("uncertainty.supports", '"suspension-clamp" needs the conductor\'s '
                           "EI_min: give conductor.layers or min_bending_stiffness")
                values.append((key, ks))
                continue
            if key == "damping_law":
                from sbopt.physics.wind.self_damping import NAMED_LAWS as known

                if not isinstance(vals, list) or not vals or any(v not in known for v in vals):
                    r.fail("uncertainty.damping_law", "must be a list of law names: "
                           + ", ".join(known))
                values.append((key, tuple(vals)))
                continue
            if (not isinstance(vals, list) or not vals or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                    for v in vals)):
                r.fail(f"uncertainty.{key}", f"must be a list of positive numbers "
                       f"({UNITS[key] or 'dimensionless'})")
            rts = span.conductor.rated_tensile_strength_n
            if key == "tension_percent_rts" and (rts is None or max(vals) >= 100):
                r.fail(f"uncertainty.{key}", "needs conductor.rated_tensile_strength and "
                       "values below 100 %")
            if key == "tension" and rts is not None and max(vals) >= rts:
                r.fail(f"uncertainty.{key}", f"values must stay below the RTS {rts:g} N")
            if key == "speed_min" and max(vals) >= wind.speed_max_m_s:
                r.fail(f"uncertainty.{key}", "values must stay below wind.speed_max")
            if key == "speed_max" and min(vals) <= wind.speed_min_m_s:
                r.fail(f"uncertainty.{key}", "values must stay above wind.speed_min")
            values.append((key, tuple(float(v) for v in vals)))
        comb = r.string(ut, "combination", "uncertainty.",
                        choices=("one-at-a-time", "joint", "corners")) or "one-at-a-time"
        sizes = [len(v) for _, v in values]
        corner_options = [len(v) + 1 if k in ("supports", "damping_law") else 2
                          for k, v in values]
        n_scen = 1 + (sum(sizes) if comb == "one-at-a-time" else
                      float(np.prod([n + 1 for n in sizes])) - 1 if comb == "joint" else
                      float(np.prod(corner_options)) - 1)
        if n_scen > MAX_SCENARIOS:
            r.fail("uncertainty.combination", f"{comb!r} makes {n_scen:.0f} scenarios, more "
                   f"than the {MAX_SCENARIOS} accepted; use fewer values, 'corners' or "
                   "'one-at-a-time'")
        pct = r.number(ut, "percentile", "uncertainty.", "%", required=False)
        if pct is not None and not 50 <= pct <= 100:
            r.fail("uncertainty.percentile", "must lie in [50, 100]")
        uncertainty = Uncertainty(
            tuple(values), r.number(ut, "position_tolerance", "uncertainty.", "m",
                                    required=False, default=0.0, strict=False),
            comb, pct, r.number(ut, "fragility_threshold", "uncertainty.", "(fraction)",
                                required=False, default=0.1))

    o = r.table(data, "objectives", "", required=False)
    r.keys(o, "objectives.", {"minimise", "strain_method", "strain_convention", "grid_factor",
                              "grid_amplitude", "peaks_refined"})
    names = o.get("minimise", ["max_clamp_strain_microstrain"])
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        r.fail("objectives.minimise", "must be a non-empty list of metric names")
    from sbopt.physics.span_model.strain import (ALIASES, OUTER_WIRE_METHODS, STRAIN_METHODS,
                                                 canonical_method)

    method = r.string(o, "strain_method", "objectives.",
                      choices=tuple(STRAIN_METHODS) + tuple(ALIASES)) or "outer-wire"
    if (canonical_method(method) in OUTER_WIRE_METHODS
            and not span.conductor.has_outer_wire_data):
        r.fail("objectives.strain_method", f"{method!r} (the default) is the outer-layer wire "
               "strain and needs the conductor's stranding: add conductor.layers (or "
               "outer_wire_diameter and min_bending_stiffness), or choose strain_method = "
               "\"solid-beam\" (the idealised solid beam, not what strain limits refer to)")
    convention = r.string(o, "strain_convention", "objectives.",
                          choices=("zero-to-peak", "peak-to-peak")) or "zero-to-peak"
    c = dict(r.table(data, "constraints", "", required=False))
    rated = r.number(c, "damper_rated_power", "constraints.", "W", required=False)
    sf = r.number(c, "damper_power_safety_factor", "constraints.", "(dimensionless)",
                  required=False)
    if sf is not None and rated is None:
        r.fail("constraints.damper_power_safety_factor", "needs constraints.damper_rated_power "
               "(W, the power the damper is rated to dissipate)")
    if sf is not None and sf < 1.0:
        r.fail("constraints.damper_power_safety_factor", "must be >= 1 (1.5 is common)")
    sf = 1.5 if sf is None else sf
    c.pop("damper_rated_power", None)
    c.pop("damper_power_safety_factor", None)
    constraints = tuple((k, r.number(c, k, "constraints.", "(the metric's unit)"))
                        for k in c)
    if rated is not None:  # every damper's dissipation at most its rating over the factor
        if "max_damper_power_w" in c:
            r.fail("constraints.max_damper_power_w", "give either max_damper_power_w or "
                   "damper_rated_power (with damper_power_safety_factor), not both")
        constraints += (("max_damper_power_w", rated / sf),)
    problem = PlacementProblem(
        span=span.with_dampers(()), damper=damper, wind=wind, excitation=excitation,
        design=design, objectives=tuple(names), constraints=constraints,
        strain_method=method, strain_convention=convention,
        grid_factor=_bounded(r, o, "grid_factor", "objectives.", 0.5, 0.02, 5.0,
                             "the grid spacing in damping bandwidths"),
        grid_amplitude=_grid_amplitude(r, o),
        peaks_refined=_int(r, o, "peaks_refined", "objectives.", 3, maximum=20),
        name=str(data.get("name", Path(source).stem)), fatigue=fatigue,
        uncertainty=uncertainty, damper_rated_power_w=rated, damper_power_safety_factor=sf)
    known = set(problem.metric_names())
    for i, n in enumerate(names):
        if n not in known:
            r.fail(f"objectives.minimise[{i}]", f"unknown metric {n!r}; known: "
                   + ", ".join(sorted(known)))
    for k, _ in constraints:
        if k not in known:
            r.fail(f"constraints.{k}", "unknown metric; known: " + ", ".join(sorted(known)))
    if fatigue is None and any(n.startswith("fatigue_") for n in
                               list(names) + [k for k, _ in constraints]):
        r.fail("fatigue", "fatigue metrics need a [fatigue] table (weibull_shape, weibull_scale)")
    n_lo, n_hi = design.count_range
    if "damper_count" in names and n_lo == n_hi:
        r.fail("objectives.minimise", "damper_count is an objective only when "
               "design.dampers_per_end is a range [min, max]")
    lo, hi = problem.position_bounds_m()
    if hi <= lo:
        r.fail("design.position_max", f"the installation window [{lo:g}, {hi:g}] m is empty")
    reach = hi + max(_reach(damper))
    if kind == "point-force" and not (reach < problem.force_position_m < length - reach):
        r.fail("excitation.position", f"the force at {problem.force_position_m:g} m lies "
               f"inside the dampers' installation window (up to {reach:g} m from each end); "
               "move it or narrow design.position_max")
    if 2 * reach >= length:
        r.fail("design.position_max", "the installation windows of the two span ends overlap")

    s = r.table(data, "solver", "", required=False)
    r.keys(s, "solver.", {"algorithm", "population", "generations", "seed", "starts", "ftol",
                          "maxiter", "objective", "aggregate_error"})
    s0 = SolverSettings()
    algorithm = r.string(s, "algorithm", "solver.", choices=("nsga2", "slsqp")) or "nsga2"
    objective = r.string(s, "objective", "solver.")
    if objective is not None and objective not in known:
        r.fail("solver.objective", f"unknown metric {objective!r}")
    if algorithm == "slsqp" and any(n.startswith(("robust_", "spread_"))
                                    for n in list(names) + [k for k, _ in constraints]):
        r.fail("solver.algorithm", "robust objectives are optimised with nsga2")
    if algorithm == "slsqp" and objective is None and len(names) > 1:
        r.fail("solver.objective", "SLSQP optimises one objective: name it (solver.objective)")
    solver = SolverSettings(
        algorithm, _int(r, s, "population", "solver.", s0.population, 4, MAX_POPULATION),
        _int(r, s, "generations", "solver.", s0.generations, 1, MAX_GENERATIONS),
        _int(r, s, "seed", "solver.", s0.seed, 0), _int(r, s, "starts", "solver.", s0.starts),
        r.number(s, "ftol", "solver.", "(dimensionless)", required=False, default=s0.ftol),
        _int(r, s, "maxiter", "solver.", s0.maxiter), objective,
        r.number(s, "aggregate_error", "solver.", "(dimensionless)", required=False,
                 default=s0.aggregate_error))
    dt = r.table(data, "decision", "", required=False)
    r.keys(dt, "decision.", {"rule", "installation_tolerance", "tie_margin", "tb273",
                             "plateau", "common_distance", "tension_band"})
    from sbopt.solvers.decision import DECISION_RULES

    d0 = DecisionSettings()
    decision = DecisionSettings(
        r.string(dt, "rule", "decision.", choices=DECISION_RULES) or d0.rule,
        _bounded(r, dt, "installation_tolerance", "decision.", d0.tolerance_m, 0.0, 0.5,
                 "the installation tolerance (m)"),
        _bounded(r, dt, "tie_margin", "decision.", d0.tie_margin, 0.0, 0.5,
                 "the tie margin (a fraction of the limit)"),
        r.string(dt, "tb273", "decision.", choices=("require", "report")) or d0.tb273,
        _bounded(r, dt, "plateau", "decision.", d0.plateau, 0.0, 0.5,
                 "the plateau (a fraction of each damper's distance)"),
        _bool(r, dt, "common_distance", "decision.", d0.common_distance),
        r.number(dt, "tension_band", "decision.", "m (of H/w)", required=False,
                 default=d0.tension_band_m))
    canon = json.dumps(data, sort_keys=True, default=str) + damper_text
    if isinstance(data.get("span"), str):
        canon += resolve_input(base_dir, data["span"], "span", source).read_text(
            encoding="utf-8")
    digest = hashlib.sha256(canon.encode()).hexdigest()
    return ProblemFile(problem, solver, data, digest, source, base_dir, decision)


def _reach(damper):
    from sbopt.physics.span_model.dampers import DoubleBeamDamper

    if isinstance(damper, DoubleBeamDamper):
        return (damper.inboard.messenger_length_m, damper.outboard.messenger_length_m)
    return (0.0,)


def load_problem(path) -> ProblemFile:
    """Read and validate a problem file (TOML); raises SpanFileError naming the field."""
    path = Path(path)
    data = read_toml(path)
    return parse_problem(data, str(path), path.parent)
