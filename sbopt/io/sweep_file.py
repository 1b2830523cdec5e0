"""Sweep files: a base problem expanded over a grid and/or a list of parameter overrides.

Schema::

    name = "line-example"                 optional
    base = "thesis-test-span-placement.toml"   a problem file (relative to this file)
    [grid]                                full factorial over dotted keys of the problem
    "span.length" = [27.25, 40.0]         any key of the problem (or of its span file)
    "span.tension_percent_rts" = [15, 20] a tension form (tension, tension_percent_rts,
                                          catenary_parameter, temperature) replaces the
                                          span's other one
    [[cases]]                             optional explicit cases (each a table of overrides),
    "span.length" = 366.0                 combined with every grid point when both are given
    [line]                                optional: a line as a span list, one case per row
    spans = "spans.csv"                   (relative to this file), combined with the above
    ruling_span = 380.0                   m, for temperature rows; default the list's ruling
                                          span sqrt(sum L^3 / sum L) (one tension section),
                                          "each" for every span its own
    [line.reference]                      the reference condition of temperature rows
                                          (temperature and tension | tension_percent_rts |
                                          catenary_parameter), else the base span's
    [schedule]
    clamp_mouth_offset = 0.0              m, clamp mouth to suspension point (schedule.csv
                                          distances are from the clamp mouth)

spans.csv columns (a header row; '#' lines are comments): span_id, length_m and exactly one of
tension_n, tension_percent_rts, catenary_parameter_m, temperature_c; optional from_tower,
to_tower (both or neither), terrain (TB 273 category 1-4), conductor, damper (catalogue
names). A bad row stops the sweep with an error naming the row and the column.

Every case is a full problem: the base problem's tables with every file it names read in (span
file, damping-law and damper files: :func:`sbopt.io.problem_file.inline_inputs`) and the
overrides applied, then validated like a problem file. A case so needs no file to be re-read:
its record, and the report made from it, never depend on files outside the run folder.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from pathlib import Path

import numpy as np

from sbopt.io.inputs import JobFiles, child_base, read_input_text, resolve_input, shown
from sbopt.io.span_file import SpanFileError, TomlReadError, _Reader, load_toml, read_toml

MAX_CASES = 10_000

MAX_SPAN_LIST_BYTES = 5_000_000
"""Largest span list read (about 50 000 spans)."""
MAX_CELL_CHARS = 200
"""Longest cell of a span list."""
MAX_ID_CHARS = 64
"""Longest span or tower id."""
NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")
"""A number in a span list: plain decimal with an optional exponent (no "3_12", no "inf")."""
"""Most cases one sweep may hold (each is validated before anything runs)."""

__all__ = ["SweepSpec", "load_sweep", "parse_sweep", "SweepCase", "LINE_COLUMNS"]


class SweepCase(dict):
    """One case: ``{"id", "index", "overrides", "problem"}`` (the problem as TOML tables)."""


class SweepSpec:
    """A parsed sweep: its cases, raw tables, content hash and the schedule's clamp-mouth
    offset (m)."""

    def __init__(self, name, cases, raw, digest, source, clamp_mouth_offset_m,
                 clamp_mouth_offset_given):
        self.name, self.cases, self.raw, self.digest, self.source = (name, cases, raw, digest,
                                                                     source)
        self.clamp_mouth_offset_m = clamp_mouth_offset_m
        self.clamp_mouth_offset_given = bool(clamp_mouth_offset_given)


def _set(data, dotted, value, r: _Reader, where):
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        if k not in node:
            node[k] = {}
        if not isinstance(node[k], dict):
            r.fail(where, f"{dotted!r}: {k} is not a table")
        node = node[k]
    node[keys[-1]] = value


def parse_sweep(data: dict, source: str = "<input>", base_dir=None) -> SweepSpec:
    r = _Reader(source)
    if not isinstance(base_dir, JobFiles):
        base_dir = Path(base_dir or ".")
    r.keys(data, "", {"name", "base", "grid", "cases", "line", "schedule"})
    if not isinstance(data.get("base"), str):
        r.fail("base", "missing: the base problem file (a path)")
    base_path = resolve_input(base_dir, data["base"], "base", source)
    try:
        base = load_toml(base_path)
    except TomlReadError as exc:
        r.fail("base", f"cannot read {shown(base_dir, base_path)}: {exc}")
    from sbopt.io.problem_file import inline_inputs

    base = inline_inputs(base, child_base(base_dir, base_path), shown(base_dir, base_path))
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        r.fail("grid", "must be a table of key = [values]")
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            r.fail(f"grid.{k}", "must be a non-empty list of values")
    listed = data.get("cases", [{}])
    if not isinstance(listed, list) or not all(isinstance(c, dict) for c in listed):
        r.fail("cases", "must be an array of tables, written [[cases]]")
    if not listed:
        r.fail("cases", "an empty list: give at least one [[cases]] table, or leave cases out "
                        "for the base problem alone")
    rows = [None]
    if "line" in data:
        rows = _line_rows(r.table(data, "line", ""), base, base_dir, r)
    sched = r.table(data, "schedule", "", required=False)
    r.keys(sched, "schedule.", {"clamp_mouth_offset"})
    offset = r.number(sched, "clamp_mouth_offset", "schedule.", "m", required=False,
                      default=0.0, strict=False)
    keys = list(grid)
    n_cases = len(rows) * len(listed) * math.prod(len(grid[k]) for k in keys)
    if n_cases > MAX_CASES:
        r.fail("grid", f"{n_cases:.0f} cases ([[cases]] x the grid's combinations) exceed the "
               f"limit of {MAX_CASES} per sweep; split the line into several sweeps")
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*(grid[k] for k in keys))]
    cases = []
    from sbopt.io.problem_file import parse_problem

    for row, extra, combo in itertools.product(rows, listed, combos):
        overrides = {**(row["overrides"] if row else {}), **combo, **extra}
        problem = copy.deepcopy(base)
        for k, v in overrides.items():
            if k in _TENSION_OVERRIDES and isinstance(problem.get("span"), dict):
                # one tension form replaces the others (a span gives exactly one)
                drop = set(_TENSION_OVERRIDES) - {k}
                if k != "span.temperature":
                    drop |= {"span.reference", "span.ruling_span"}
                for other in drop:
                    problem["span"].pop(other.removeprefix("span."), None)
            _set(problem, k, v, r, f"grid.{k}")
        index = len(cases)
        key = json.dumps(overrides, sort_keys=True, default=str)
        if row:
            key = json.dumps({"span_id": row["line"]["span_id"], **overrides},
                             sort_keys=True, default=str)
        cid = f"case-{index:04d}-{hashlib.sha256(key.encode()).hexdigest()[:8]}"
        where = (f"{row['where']} [{cid}]" if row else f"{source} [{cid}: {key}]")
        # validate now: a bad case stops the sweep before anything is written
        pf = parse_problem(problem, where, base_path.parent)
        if offset >= pf.problem.position_bounds_m()[0]:  # the window starts beyond 0 m
            r.fail("schedule.clamp_mouth_offset", f"{offset:g} m reaches the installation "
                   f"window (from {pf.problem.position_bounds_m()[0]:g} m) of {cid}; the "
                   "offset is the clamp mouth's distance from the suspension point")
        case = SweepCase(id=cid, index=index, overrides=overrides, problem=problem)
        if row:
            case["line"] = row["line"]
        cases.append(case)
    digest = hashlib.sha256(json.dumps({"sweep": data, "cases": [c["problem"] for c in cases],
                                        "line": [c.get("line") for c in cases]},
                                       sort_keys=True, default=str).encode()).hexdigest()
    return SweepSpec(str(data.get("name", Path(source).stem)), cases, data, digest, source,
                     offset, "clamp_mouth_offset" in sched)


LINE_COLUMNS = ("span_id", "length_m", "tension_n", "tension_percent_rts", "catenary_parameter_m",
                "temperature_c", "from_tower", "to_tower", "terrain", "conductor", "damper")
"""The columns a span list may have."""
_TENSION_COLUMNS = {"tension_n": "span.tension", "tension_percent_rts": "span.tension_percent_rts",
                    "catenary_parameter_m": "span.catenary_parameter",
                    "temperature_c": "span.temperature"}


def _line_rows(line: dict, base: dict, base_dir, r: _Reader) -> list[dict]:
    """One {"overrides", "line", "where"} per row of the span list, every cell checked."""
    import csv

    r.keys(line, "line.", {"spans", "ruling_span", "reference"})
    if not isinstance(line.get("spans"), str):
        r.fail("line.spans", 'missing: the span list, a CSV path (e.g. spans = "spans.csv")')
    path = resolve_input(base_dir, line["spans"], "line.spans", r.source)
    text = read_input_text(path, "line.spans", r.source, MAX_SPAN_LIST_BYTES)
    src = shown(base_dir, path)

    def bad(lineno, column, message):
        raise SpanFileError(f"row {lineno}, column {column}", message, src)

    lines, started = [], False
    for i, ln in enumerate(text.splitlines()):
        if not ln.strip():
            continue
        if ln.lstrip().startswith("#"):
            if started:  # a dropped span would vanish from the schedule without a word
                bad(i + 1, "(all)", "begins with '#' after the header: comments go only "
                    "before the header row, and a span id may not begin with '#'")
            continue
        started = True
        lines.append((i + 1, ln))
    if not lines:
        r.fail("line.spans", f"{src} is empty; it needs a header row and one row per span")
    table = []
    for lineno, ln in lines:  # one physical line is one row: a quoted line break is refused
        if len(ln) > MAX_CELL_CHARS * (len(LINE_COLUMNS) + 1):
            bad(lineno, "(all)", f"a row of {len(ln)} characters; a cell holds at most "
                f"{MAX_CELL_CHARS}")
        if ln.count('"') % 2:
            bad(lineno, "(all)", "an unclosed quote: a cell may not hold a line break")
        # csv refuses nothing on one line (NUL is a character since Python 3.11; the row cap
        # is below its field limit): what it would refuse is checked above
        cells = next(csv.reader([ln]))
        for c in cells:
            if len(c) > MAX_CELL_CHARS:
                bad(lineno, "(all)", f"a cell of {len(c)} characters; at most {MAX_CELL_CHARS}")
        table.append(cells)
    header = [h.strip() for h in table[0]]

    for h in header:
        if h not in LINE_COLUMNS:
            bad(lines[0][0], h or "(empty)", "unknown column; allowed: " + ", ".join(LINE_COLUMNS))
    if len(set(header)) != len(header):
        bad(lines[0][0], "header", "a column appears twice")
    for need in ("span_id", "length_m"):
        if need not in header:
            bad(lines[0][0], need, "missing column (span_id and length_m are required)")
    forms = [c for c in _TENSION_COLUMNS if c in header]
    if not forms:
        bad(lines[0][0], "tension_n", "no tension column: give one of " + ", ".join(
            _TENSION_COLUMNS))
    if ("from_tower" in header) != ("to_tower" in header):
        bad(lines[0][0], "from_tower" if "to_tower" in header else "to_tower",
            "give both from_tower and to_tower, or neither")
    if len(table) < 2:
        r.fail("line.spans", f"{src} has a header but no span rows")
    reference = line.get("reference")
    if reference is not None and not isinstance(reference, dict):
        r.fail("line.reference", "must be a table (temperature and a tension)")
    base_span = base.get("span") if isinstance(base.get("span"), dict) else {}
    rows, seen = [], {}
    for (lineno, _), cells in zip(lines[1:], table[1:]):
        if len(cells) != len(header):
            bad(lineno, "(all)", f"{len(cells)} cells for {len(header)} columns")
        cell = {h: c.strip() for h, c in zip(header, cells)}

        def number(col, lo=None, positive=True):
            txt = cell[col]  # the header holds col (checked above)
            if not NUMBER.match(txt):  # float() would take "3_12" as 312 and " inf"
                bad(lineno, col, f"{txt!r} is not a number (digits, a decimal point, an "
                    "optional exponent)")
            v = float(txt)
            if not math.isfinite(v):
                bad(lineno, col, f"{txt!r} is not finite")
            if positive and v <= 0:
                bad(lineno, col, f"must be > 0, got {v:g}")
            return v

        sid = cell["span_id"]
        if not sid:
            bad(lineno, "span_id", "empty; every span needs an id")
        for c in ("span_id", "from_tower", "to_tower"):
            if c in cell and (not cell[c].isprintable() or len(cell[c]) > MAX_ID_CHARS):
                bad(lineno, c, f"{cell[c][:40]!r}: an id is at most {MAX_ID_CHARS} printable "
                    "characters (no control characters)")
        if sid in seen:
            bad(lineno, "span_id", f"{sid!r} repeats row {seen[sid]}")
        seen[sid] = lineno
        ov: dict = {"span.length": number("length_m")}
        given = [c for c in forms if cell[c]]
        if len(given) != 1:
            bad(lineno, ", ".join(forms), f"give exactly one tension cell per row, got "
                f"{len(given)} ({', '.join(given) or 'none'})")
        col = given[0]
        ov[_TENSION_COLUMNS[col]] = number(col, positive=col != "temperature_c")
        if col == "temperature_c":
            if reference is not None:
                ov["span.reference"] = dict(reference)
            elif "reference" not in base_span:
                bad(lineno, col, "a temperature needs a reference condition: give "
                    "[line.reference] (temperature and tension) in the sweep file or "
                    "[span.reference] in the base span")
        if "terrain" in cell and cell["terrain"]:
            t = cell["terrain"]
            if t not in ("1", "2", "3", "4"):
                bad(lineno, "terrain", f"{t!r}: a CIGRE TB 273 terrain category 1-4")
            ov["span.terrain_category"] = int(t)
        from sbopt.catalogues import UnknownEntryError, conductor_entry, damper_entry

        for col, entry in (("conductor", conductor_entry), ("damper", damper_entry)):
            if cell.get(col):
                try:
                    entry(cell[col])
                except UnknownEntryError as exc:
                    bad(lineno, col, str(exc))
                ov[col] = {"catalogue": cell[col]}
        towers = None
        if "from_tower" in cell:
            towers = (cell["from_tower"], cell["to_tower"])
            for c, v in zip(("from_tower", "to_tower"), towers):
                if not v:
                    bad(lineno, c, "empty; name both towers of every span")
            if towers[0] == towers[1]:
                bad(lineno, "to_tower", "a span joins two different towers")
        rows.append({"overrides": ov, "where": f"{src} row {lineno} (span_id {sid})",
                     "line": {"span_id": sid, "row": lineno, "from_tower": towers and towers[0],
                              "to_tower": towers and towers[1]}})
    ruling = line.get("ruling_span")
    temps = [x for x in rows if "span.temperature" in x["overrides"]]
    if ruling == "each":
        pass
    elif ruling is not None:
        ruling = r.number(line, "ruling_span", "line.", "m", minimum=1.0, maximum=5000.0,
                          what="a span length (a ruling span is one)")
        for x in temps:
            x["overrides"]["span.ruling_span"] = ruling
    elif temps:
        lengths = np.array([x["overrides"]["span.length"] for x in rows])
        value = float(np.sqrt(np.sum(lengths**3) / np.sum(lengths)))
        for x in temps:
            x["overrides"]["span.ruling_span"] = round(value, 3)
    return rows


_TENSION_OVERRIDES = ("span.tension", "span.tension_percent_rts", "span.catenary_parameter",
                      "span.temperature")


def load_sweep(path) -> SweepSpec:
    path = Path(path)
    data = read_toml(path)
    return parse_sweep(data, str(path), path.parent)
