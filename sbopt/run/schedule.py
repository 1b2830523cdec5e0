"""The installation schedule of a sweep: one row per damper a line crew installs.

Columns (a contract): ``span_id``, ``end`` (the tower id when the span list names towers,
else ``start`` / ``end``), ``damper`` (1, 2, ... outwards from that end),
``distance_from_clamp_m`` (from the suspension clamp's mouth: the model's distance from the
support minus the clamp-mouth offset; to the millimetre), ``orientation``
(``heavy-to-span-end`` / ``heavy-to-mid-span``; ``symmetric`` for a 2R damper),
``dampers_per_end``, ``worst_clamp_strain_microstrain``, ``limit_microstrain``,
``meets_limits``, ``tb273_verdict``; then ``strain_convention`` and ``note``; for energy
balance problems ``fatigue_life_years`` (the recommended layout's, :mod:`sbopt.problems.
verdict`), ``bare_span_strain_microstrain`` and ``bare_span_fatigue_life_years`` (what the
dampers buy) and ``limit_source`` (the limit's convention and what supports it); then
``damper_type`` (the catalogue or damper file's name), ``conductor``, ``span_length_m``,
``tension_n``, ``tension_percent_rts``, ``catenary_parameter_m`` and ``measured_from``
(``clamp mouth (... mm from the suspension point)`` with the ``[schedule]
clamp_mouth_offset`` used, or ``suspension point`` when the sweep gave none). A span that
needs no damper has one row with ``dampers_per_end`` 0 (an end without a damper likewise).
The layout is each case's recommendation (:mod:`sbopt.solvers.decision`). Text cells that a
spreadsheet would read as a formula are escaped when written (:func:`spreadsheet_safe`).
"""

from __future__ import annotations

import pandas as pd

__all__ = ["SCHEDULE_COLUMNS", "schedule_table", "worst_clamp_strain", "strain_convention",
           "spreadsheet_safe", "damper_type", "conductor_name", "measured_from",
           "write_schedule_xlsx", "SCHEDULE_UNITS"]

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
"""A text cell beginning with one of these is a formula to a spreadsheet (OWASP, CSV
injection): such cells are written with a leading apostrophe."""


def spreadsheet_safe(table: pd.DataFrame) -> pd.DataFrame:
    """A copy of table whose text cells cannot be read as formulas by a spreadsheet: a cell
    beginning with ``= + - @``, a tab or a carriage return gets a leading ``'`` (OWASP's CSV
    injection advice); numbers are left as they are."""
    out = table.copy()
    for col in out.columns:  # text cells only: a number is never a str
        out[col] = out[col].map(lambda v: "'" + v if isinstance(v, str) and
                                v.startswith(FORMULA_STARTS) else v)
    return out

SCHEDULE_COLUMNS = ("span_id", "end", "damper", "distance_from_clamp_m", "orientation",
                    "dampers_per_end", "worst_clamp_strain_microstrain", "limit_microstrain",
                    "meets_limits", "tb273_verdict", "strain_convention", "note",
                    "fatigue_life_years", "bare_span_strain_microstrain",
                    "bare_span_fatigue_life_years", "limit_source", "damper_type", "conductor",
                    "span_length_m", "tension_n", "tension_percent_rts", "catenary_parameter_m",
                    "measured_from")

_ORIENTATION = {"heavy-to-end": "heavy-to-span-end", "heavy-to-mid": "heavy-to-mid-span"}


def worst_clamp_strain(rec: dict) -> tuple[float | None, float | None]:
    """(worst suspension-clamp strain of the recommended layout, its limit), microstrain in the
    problem's convention: the constrained band maximum when there is one, else the largest
    clamp-strain metric the case computed; None where the case has none."""
    chosen = rec["chosen"]
    limits = rec.get("constraints", {})
    values = {**chosen.get("objectives", {}), **chosen.get("constraint_values", {})}
    name = "max_clamp_strain_microstrain"
    if name in values:
        return float(values[name]), limits.get(name)
    strains = [v for k, v in values.items()
               if k.startswith("max_clamp_strain") and k.endswith("_microstrain")]
    limit = next((v for k, v in limits.items() if k.startswith("max_clamp_strain")), None)
    return (max(strains) if strains else None), limit


def strain_convention(rec: dict) -> str:
    """The strain convention of a case record's problem (zero-to-peak unless it says)."""
    return rec.get("problem", {}).get("objectives", {}).get("strain_convention",
                                                            "zero-to-peak")


def _round_years(value):
    """A life in years to three significant figures (None stays None)."""
    if value is None:
        return None
    return float(f"{float(value):.3g}")


def _common_layouts(line: dict | None) -> dict[str, tuple[dict, dict]]:
    """span id -> (common design, its group) of a line decision with common distances."""
    out = {}
    for g in (line or {}).get("groups", []):
        if "common" in g:
            for sid in g["spans"]:
                out[sid] = (g["common"]["design"], g)
    return out


def damper_type(rec: dict) -> str:
    """The damper a case places, in words a buyer recognises: the catalogue name, the damper
    file's name, or its model where neither is given."""
    d = (rec.get("problem") or {}).get("damper") or {}
    return str(d.get("catalogue") or d.get("name") or f"{d.get('model', 'double-beam')} "
               "damper as given (no name)")


def conductor_name(rec: dict) -> str:
    """The conductor of a case: its catalogue name or the name its file gives."""
    c = (rec.get("problem") or {}).get("conductor") or {}
    return str(c.get("catalogue") or c.get("name") or "as given (no name)")


def measured_from(clamp_mouth_offset_m: float | None) -> str:
    """What the schedule's distances are measured from: the clamp mouth with the offset used,
    or the suspension point when no offset was given."""
    if clamp_mouth_offset_m is None:
        return "suspension point"
    return f"clamp mouth ({1e3 * clamp_mouth_offset_m:.0f} mm from the suspension point)"


def schedule_table(records, clamp_mouth_offset_m: float | None = 0.0,
                   line: dict | None = None) -> pd.DataFrame:
    """The schedule of sweep records (dicts, any order; sorted by case index).
    clamp_mouth_offset_m: the clamp mouth's distance from the suspension point (m), None when
    the sweep gave none (the distances are then from the suspension point, and say so). line:
    the sweep's line decisions (:mod:`sbopt.run.line`): with common distances each span of a
    group is scheduled with its group's common layout, its cost in margin in the note."""
    shared = _common_layouts(line)
    origin = measured_from(clamp_mouth_offset_m)
    clamp_mouth_offset_m = clamp_mouth_offset_m or 0.0
    rows = []
    for rec in sorted(records, key=lambda r: r["index"]):
        line = rec.get("line") or {}
        sid = line.get("span_id") or rec["id"]
        towers = (line.get("from_tower"), line.get("to_tower"))
        ends = {"x0": towers[0] or "start", "xL": towers[1] or "end"}
        if rec["status"] != "done":
            rows.append({"span_id": sid, "end": "", "damper": None,
                         "distance_from_clamp_m": None, "orientation": "",
                         "dampers_per_end": None, "meets_limits": False,
                         "tb273_verdict": "", "strain_convention": strain_convention(rec),
                         "note": f"case failed: {rec.get('error') or 'no error recorded'}"})
            continue
        chosen = rec["chosen"]
        rec_info = rec.get("recommendation", {})
        strain, limit = worst_clamp_strain(rec)
        common_note = ""
        if sid in shared:
            design, group = shared[sid]
            own = group["common"]["per_span"][sid]
            chosen = {**chosen, **{k: design[k] for k in ("positions_m", "distances_from_end_m",
                                                          "ends", "orientations")}}
            cost = None if own["own_margin"] is None else own["own_margin"] - own["margin"]
            common_note = (f"the common layout of {group['conductor']} at H/w "
                           f"{group['h_over_w_band_m'][0]:g}-{group['h_over_w_band_m'][1]:g} m"
                           + ("" if cost is None else
                              f" (margin {100 * own['margin']:.1f} %, " + (
                                  f"{100 * cost:.1f} % below the span's own)" if cost >= 0
                                  else f"{-100 * cost:.1f} % above the span's own)")))
            strain = own["values"].get("max_clamp_strain_microstrain", strain)
        cond = rec.get("conditions", {})
        common = {"worst_clamp_strain_microstrain": None if strain is None else
                  round(strain, 3), "limit_microstrain": limit,
                  "damper_type": damper_type(rec), "conductor": conductor_name(rec),
                  "span_length_m": (rec.get("problem") or {}).get("span", {}).get("length"),
                  "tension_n": None if cond.get("tension_n") is None else round(
                      cond["tension_n"]),
                  "tension_percent_rts": None if cond.get("tension_percent_rts") is None else
                  round(cond["tension_percent_rts"], 2),
                  "catenary_parameter_m": None if cond.get("catenary_parameter_m") is None
                  else round(cond["catenary_parameter_m"], 1),
                  "measured_from": origin,
                  "meets_limits": bool(rec_info.get("meets_limits", chosen["feasible"])),
                  "tb273_verdict": rec.get("conditions", {}).get("tb273_verdict", ""),
                  "strain_convention": strain_convention(rec)}
        verdict = rec.get("verdict") or {}
        if verdict:
            bare = verdict["bare_span"]
            life = (shared[sid][1]["common"]["per_span"][sid].get("fatigue_life_years")
                    if sid in shared else verdict["fatigue_life_years"])
            common.update(
                fatigue_life_years=_round_years(life),
                bare_span_strain_microstrain=round(bare["max_clamp_strain_microstrain"], 1),
                bare_span_fatigue_life_years=_round_years(bare["fatigue_life_years"]),
                limit_source=verdict.get("limit_source_short", verdict["limit_source"]))
        note = "" if common["meets_limits"] else "no layout found meets every limit"
        note = "; ".join(filter(None, [common_note, note]))
        flags = chosen.get("flags") or {}
        n_lim = flags.get("ebm_frequencies_at_curve_limit", 0)
        if n_lim:
            note = "; ".join(filter(None, [note, f"EBM amplitude at the wind curve's limit at "
                                                 f"{n_lim} frequencies: strain a lower bound"]))
        n_low = flags.get("ebm_frequencies_below_curve_data", 0)
        if n_low:
            note = "; ".join(filter(None, [note, f"largest loop below the wind curve's first "
                                                 f"data point at {n_low} frequencies"]))
        share = flags.get("ebm_cigre_constant_share", 0.0) or 0.0
        if share > 0.5:
            note = "; ".join(filter(None, [note, f"the CIGRE curve's constant term feeds "
                                                 f"{100 * share:.0f} % of the wind input where "
                                                 "the layout is worst"]))
        if not chosen["positions_m"]:
            rows.append({"span_id": sid, "end": "", "damper": None,
                         "distance_from_clamp_m": None, "orientation": "",
                         "dampers_per_end": 0, **common,
                         "note": note or "no damper needed (bare span meets the limits)"})
            continue
        for end in ("x0", "xL"):
            mine = sorted((d, o) for d, e, o in zip(chosen["distances_from_end_m"],
                                                    chosen["ends"], chosen["orientations"])
                          if e == end)
            if not mine:
                rows.append({"span_id": sid, "end": ends[end], "damper": None,
                             "distance_from_clamp_m": None, "orientation": "",
                             "dampers_per_end": 0, **common, "note": note})
            for k, (dist, orient) in enumerate(mine, start=1):
                rows.append({"span_id": sid, "end": ends[end], "damper": k,
                             "distance_from_clamp_m": round(dist - clamp_mouth_offset_m, 3),
                             "orientation": _ORIENTATION.get(orient, "symmetric"),
                             "dampers_per_end": len(mine), **common, "note": note})
    df = pd.DataFrame(rows, columns=list(SCHEDULE_COLUMNS))
    for col in ("damper", "dampers_per_end"):
        df[col] = df[col].astype("Int64")
    return df


SCHEDULE_UNITS = {"distance_from_clamp_m": "distance from clamp (m)",
                  "worst_clamp_strain_microstrain": "worst clamp strain (microstrain)",
                  "limit_microstrain": "limit (microstrain)",
                  "fatigue_life_years": "fatigue life (years)",
                  "bare_span_strain_microstrain": "bare span strain (microstrain)",
                  "bare_span_fatigue_life_years": "bare span fatigue life (years)",
                  "span_length_m": "span length (m)", "tension_n": "tension (N)",
                  "tension_percent_rts": "tension (% RTS)",
                  "catenary_parameter_m": "catenary parameter H/w (m)"}
"""Spreadsheet headers with units (schedule.xlsx); other columns keep their names."""


def write_schedule_xlsx(path, table: pd.DataFrame, meta: dict) -> None:
    """The schedule as a spreadsheet crews use (openpyxl): a header block (meta: line name,
    date, sbopt version, inputs' fingerprint, ...), then the rows under headers with units.
    Text cells are stored as text (never as formulas); written atomically."""
    import io as _io

    from openpyxl import Workbook
    from openpyxl.styles import Font

    from sbopt.store.atomic import write_bytes_atomic

    wb = Workbook()
    ws = wb.active
    ws.title = "schedule"
    r = 1
    for key, value in meta.items():
        ws.cell(r, 1, key).font = Font(bold=True)
        cell = ws.cell(r, 2, str(value))
        cell.data_type = "s"
        r += 1
    r += 1
    for j, col in enumerate(table.columns, start=1):
        ws.cell(r, j, SCHEDULE_UNITS.get(col, col.replace("_", " "))).font = Font(bold=True)
    for row in table.itertuples(index=False):
        r += 1
        for j, v in enumerate(row, start=1):
            if v is None or v is pd.NA or (isinstance(v, float) and v != v):
                continue
            cell = ws.cell(r, j, v.item() if hasattr(v, "item") else v)
            if isinstance(v, str):
                cell.data_type = "s"  # a text, even if it begins with "=" (no formula)
    ws.freeze_panes = ws.cell(r - len(table) + 1, 1) if len(table) else None
    buf = _io.BytesIO()
    wb.save(buf)
    write_bytes_atomic(path, buf.getvalue())
