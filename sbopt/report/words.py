"""The report's words and numbers: values formatted as an engineer reads them (3 significant
digits, mm, years), metric and rule names in words, a layout as a crew reads it (distance from
the suspension point or clamp mouth, counterweight orientation), HTML tables and case headings."""

from __future__ import annotations

import html

import numpy as np


def _num(v, digits: int = 3) -> str:
    """A number for people: 3 significant figures (no exponent below 1e6), n/a for None/NaN."""
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if v == 0 or abs(v) < 1e-9:  # rounding noise (a margin of 2.3e-13 %) is a zero
        return "0"
    text = f"{v:.{digits}g}"
    if "e" in text and abs(v) < 1e6:
        text = f"{v:.{max(0, digits - 1 - int(np.floor(np.log10(abs(v)))))}f}"
    return text


def _life(years) -> str:
    """A fatigue life for people."""
    from sbopt.run.optimise import _years

    return _years(years)


def _mm(distance_m: float) -> str:
    return f"{1e3 * float(distance_m):.0f}"


class _Reference:
    """What the report's distances are measured from: the schedule's reference throughout
    (the clamp mouth with the sweep's offset, or the suspension point when none was given)."""

    __slots__ = ("offset_m", "words", "given")

    def __init__(self, clamp_mouth_offset_m: float | None):
        from sbopt.run.schedule import measured_from

        self.given = clamp_mouth_offset_m is not None
        self.offset_m = float(clamp_mouth_offset_m or 0.0)
        self.words = measured_from(clamp_mouth_offset_m)

    def mm(self, distance_from_support_m: float) -> str:
        """A model distance from the support (m) as mm from the reference."""
        return _mm(float(distance_from_support_m) - self.offset_m)

    @property
    def short(self) -> str:
        return "clamp mouth" if self.given else "suspension point"


_SUSPENSION_POINT = _Reference(None)


def _table(header, rows, left=(0,), row_class=None) -> str:
    out = ["<table><tr>" + "".join(f'<th class="{"l" if i in left else ""}">{html.escape(h)}'
                                   "</th>" for i, h in enumerate(header)) + "</tr>"]
    for k, row in enumerate(rows):
        cells = []
        for i, v in enumerate(row):
            cls = "l" if i in left else ""
            if isinstance(v, tuple):  # (text, css class)
                v, extra = v
                cls += " " + extra
            text = v if isinstance(v, str) else _num(v)
            cells.append(f'<td class="{cls}">{html.escape(text)}</td>')
        rc = row_class[k] if row_class else ""
        out.append(f'<tr class="{rc}">' + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def _label(name: str) -> str:
    return name.replace("_microstrain", " (microstrain)").replace("_mm", " (mm)").replace(
        "_w", " (W)").replace("_", " ")


def _words(name: str, rec: dict | None = None) -> str:
    """A metric in words with its unit and, for strains, its convention."""
    from sbopt.solvers.decision import metric_words

    text = metric_words(name)
    if "strain" in name and rec is not None:
        from sbopt.run.schedule import strain_convention

        text = text.replace("(microstrain)", f"(microstrain, {strain_convention(rec)})")
    return text


def _rule_label(name: str) -> str:
    """Rule names with their loop-length form spelled out (the -string and -taut-beam
    variants of a rule are different layouts)."""
    for suffix, words in (("-string", " (string loops)"), ("-taut-beam", " (taut-beam loops)")):
        if name.endswith(suffix):
            return name[: -len(suffix)] + words
    return name


_ORIENTATION_WORDS = {"heavy-to-end": "heavy weight to the span end",
                      "heavy-to-mid": "heavy weight to mid-span"}


def _layout_text(item: dict, ends=("start", "end"), ref=_SUSPENSION_POINT) -> str:
    """'T100: 1083 mm, heavy weight to mid-span; T101: ...' (mm from ref at each end)."""
    parts = []
    for end, label in zip(("x0", "xL"), ends):
        ds = [f"{ref.mm(d)} mm, {_ORIENTATION_WORDS.get(o, o)}" for d, e, o in zip(
            item["distances_from_end_m"], item["ends"], item["orientations"]) if e == end]
        parts.append(f"{label}: " + (", ".join(ds) if ds else "none"))
    return "; ".join(parts)


def _strain_words(rec) -> str:
    from sbopt.run.schedule import strain_convention

    return f"microstrain {strain_convention(rec)}"


def _case_name(rec) -> str:
    line = rec.get("line") or {}
    if line.get("span_id"):
        towers = (f" ({line['from_tower']}-{line['to_tower']})" if line.get("from_tower")
                  else "")
        return f"span {line['span_id']}{towers}"
    return rec["id"]


_OVERRIDE_WORDS = {
    "span.length": lambda v: f"{_num(v, 4)} m",
    "span.temperature": lambda v: f"{_num(v, 3)} deg C",
    "span.terrain_category": lambda v: f"terrain category {v}",
    "span.tension": lambda v: f"tension {_num(v, 4)} N",
    "span.tension_percent_rts": lambda v: f"{_num(v, 3)} % RTS",
    "span.catenary_parameter": lambda v: f"H/w {_num(v, 4)} m",
}


def _override_text(k, v) -> str:
    """One override in words ("312 m", "-5 deg C", "terrain category 1"); others as key = value."""
    if k in _OVERRIDE_WORDS and isinstance(v, (int, float)):
        return _OVERRIDE_WORDS[k](v)
    if isinstance(v, dict):
        if set(v) == {"catalogue"}:
            return f"{k.split('.')[-1]} {v['catalogue']}"
        v = ", ".join(f"{kk} {vv}" for kk, vv in v.items())
    elif isinstance(v, float):
        v = _num(v, 4)
    return f"{k.split('.')[-1].replace('_', ' ')} = {v}"


_HEADING_ORDER = ("span.length", "span.temperature", "span.tension", "span.tension_percent_rts",
                  "span.catenary_parameter", "span.terrain_category")


def _case_heading(rec) -> str:
    """'S01, T100-T101: 312 m, -5 deg C, terrain category 1': the span and towers, then what
    the case changes, in words and units (solver settings and tension references left out)."""
    shown = {k: v for k, v in rec.get("overrides", {}).items()
             if not k.startswith(("solver.", "span.reference", "span.ruling_span"))}
    keys = [k for k in _HEADING_ORDER if k in shown] + [k for k in shown
                                                        if k not in _HEADING_ORDER]
    desc = ", ".join(_override_text(k, shown[k]) for k in keys)
    line = rec.get("line") or {}
    if line.get("span_id"):
        name = line["span_id"] + (f", {line['from_tower']}-{line['to_tower']}"
                                  if line.get("from_tower") else "")
    else:
        name = rec["id"]
    return f"{name}: {desc}" if desc else name


def _case_ends(rec):
    line = rec.get("line") or {}
    return (line.get("from_tower") or "start", line.get("to_tower") or "end")
