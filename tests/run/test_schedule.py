"""schedule.csv (issue 12 section 4): one row per damper a crew installs, from a line sweep end
to end; the columns are a contract."""

import json

import pandas as pd
import pytest

from sbopt.cli.main import main
from sbopt.io.sweep_file import load_sweep
from sbopt.run.schedule import SCHEDULE_COLUMNS
from sbopt.run.sweep import load_records, run_sweep
from tests.conftest import PROBLEMS

BASE = PROBLEMS / "thesis-test-span-placement.toml"
CONTRACT = ["span_id", "end", "damper", "distance_from_clamp_m", "orientation",
            "dampers_per_end", "worst_clamp_strain_microstrain", "limit_microstrain",
            "meets_limits", "tb273_verdict"]


def _sweep(tmp_path, csv, extra=""):
    (tmp_path / "spans.csv").write_text(csv)
    p = tmp_path / "line.toml"
    p.write_text(f'base = "{BASE}"\n[line]\nspans = "spans.csv"\n[schedule]\n'
                 f'clamp_mouth_offset = 0.1\n[[cases]]\n"solver.population" = 10\n'
                 f'"solver.generations" = 3\n{extra}')
    return p


def test_line_sweep_end_to_end_writes_the_schedule(tmp_path, capsys):
    sw = _sweep(tmp_path, "span_id,from_tower,to_tower,length_m,tension_percent_rts,terrain\n"
                          "A1,T7,T8,27.25,20,1\nA2,T8,T9,33.0,20,2\nA3,T9,T10,40.0,18,1\n")
    out = tmp_path / "run"
    assert main(["sweep", str(sw), "--out", str(out), "--jobs", "2"]) == 0
    sched = pd.read_csv(out / "schedule.csv")
    assert list(sched.columns[: len(CONTRACT)]) == CONTRACT
    assert list(sched.columns) == list(SCHEDULE_COLUMNS)
    assert list(sched["span_id"]) == ["A1", "A1", "A2", "A2", "A3", "A3"]
    assert list(sched["end"]) == ["T7", "T8", "T8", "T9", "T9", "T10"]
    recs = {r["line"]["span_id"]: r for r in load_records(out).values()}
    for _, row in sched.iterrows():
        rec = recs[row["span_id"]]
        chosen = rec["chosen"]
        end = "x0" if row["end"] == rec["line"]["from_tower"] else "xL"
        dist = [d for d, e in zip(chosen["distances_from_end_m"], chosen["ends"]) if e == end]
        assert row["damper"] == 1 and row["dampers_per_end"] == 1 == len(dist)
        # from the clamp mouth, 0.1 m from the suspension point; to the millimetre
        assert row["distance_from_clamp_m"] == pytest.approx(round(dist[0] - 0.1, 3), abs=1e-9)
        assert row["orientation"] in ("heavy-to-span-end", "heavy-to-mid-span")
        assert row["worst_clamp_strain_microstrain"] == pytest.approx(
            chosen["constraint_values"]["max_clamp_strain_microstrain"], abs=5e-4)
        assert row["limit_microstrain"] == 200.0 and row["meets_limits"]
        assert row["tb273_verdict"] == rec["conditions"]["tb273_verdict"]
    assert json.loads((out / "sbopt-run.json").read_text())["cases"][0]["line"]["span_id"] == "A1"
    # a report at the top of which is the schedule, with the towers
    assert main(["report", str(out)]) == 0
    html = (out / "report.html").read_text()
    assert html.index("Installation schedule") < html.index("Sweep summary")
    assert "T10" in html and "span A3 (T9-T10)" in html


# a bare 27.25 m span far inside a generous limit: the optimisation would need no damper
BARE_ENOUGH = ('"design.dampers_per_end" = [0, 1]\n'
               '"constraints.max_clamp_strain_microstrain" = 5000.0\n'
               '"objectives.minimise" = ["damper_count", "max_clamp_strain_microstrain"]\n')
ONE_SPAN = "span_id,length_m,tension_percent_rts\nB1,27.25,20\n"


def test_a_span_needing_no_damper_gets_one_row(tmp_path):
    sw = _sweep(tmp_path, ONE_SPAN, BARE_ENOUGH + '"decision.tb273" = "report"\n')
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, tmp_path)
    sched = pd.read_csv(out / "schedule.csv")
    assert len(sched) == 1 and sched["dampers_per_end"].iloc[0] == 0
    assert pd.isna(sched["distance_from_clamp_m"].iloc[0]) and sched["meets_limits"].iloc[0]
    assert "no damper needed" in sched["note"].iloc[0]


def test_tb273_keeps_a_damper_where_the_ebm_would_not(tmp_path):
    """The same bare-span-enough case with TB 273 required (the default): one per end."""
    sw = _sweep(tmp_path, ONE_SPAN, BARE_ENOUGH)
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, tmp_path)
    sched = pd.read_csv(out / "schedule.csv")
    assert list(sched["dampers_per_end"]) == [1, 1]
    rec = next(iter(load_records(out).values()))
    assert "CIGRE TB 273" in rec["recommendation"]["reason"]


def test_report_needs_nothing_outside_the_run_folder(tmp_path):
    """Issue 13: the record carries its inputs; editing or deleting the span file after the
    run changes nothing in its report."""
    span = (PROBLEMS / "thesis-test-span-27840N.toml").read_text()
    (tmp_path / "span.toml").write_text(span)
    prob = BASE.read_text().replace('span = "thesis-test-span-27840N.toml"', 'span = "span.toml"')
    (tmp_path / "p.toml").write_text(prob)
    sw = tmp_path / "s.toml"
    sw.write_text('base = "p.toml"\n[[cases]]\n"solver.population" = 8\n'
                  '"solver.generations" = 2\n')
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, tmp_path)
    assert main(["report", str(out), "--out", str(tmp_path / "a.html")]) == 0
    (tmp_path / "span.toml").unlink()
    assert main(["report", str(out), "--out", str(tmp_path / "b.html")]) == 0
    strip = lambda t: t.split("</h1>", 1)[1]  # noqa: E731 (the header has no dates)
    assert strip((tmp_path / "a.html").read_text()) == strip((tmp_path / "b.html").read_text())


def test_crew_sheet_columns_formula_cells_and_the_xlsx(tmp_path):
    """Issue 31 section 1: the damper's and conductor's names, the span's length and tension
    in the three forms, what the distances are measured from; span and tower ids a
    spreadsheet would read as formulas are written as text (OWASP: a leading apostrophe) in
    schedule.csv and cases.csv; schedule.xlsx opens with openpyxl and holds the same rows
    under headers with units, with the line's name, date, version and inputs' fingerprint."""
    from openpyxl import load_workbook

    csv = ("span_id,from_tower,to_tower,length_m,tension_percent_rts,terrain\n"
           '"=HYPERLINK(""http://x"")",+T1,-T2,27.25,20,1\n@S2,-T2,T3,33.0,20,1\n')
    sw = _sweep(tmp_path, csv)
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, tmp_path)
    text = (out / "schedule.csv").read_text()
    assert "'=HYPERLINK" in text and ",'+T1," in text and ",'-T2," in text and "'@S2" in text
    assert "'=HYPERLINK" in (out / "cases.csv").read_text()
    sched = pd.read_csv(out / "schedule.csv")
    # the test span's damper has no catalogue name or file: its model, said so
    assert (sched["damper_type"] == "double-beam damper as given (no name)").all()
    assert (sched["conductor"] == "Drake ACSR 795 kcmil 26/7").all()
    assert sorted(set(sched["span_length_m"])) == [27.25, 33.0]
    rts = 139200.0  # the span file's rated tensile strength, N
    assert (sched["tension_n"] == round(0.2 * rts)).all()
    assert (sched["tension_percent_rts"] == 20.0).all()
    w = 1.628 * 9.80665
    assert sched["catenary_parameter_m"].iloc[0] == pytest.approx(0.2 * rts / w, abs=0.05)
    assert (sched["measured_from"] == "clamp mouth (100 mm from the suspension point)").all()
    wb = load_workbook(out / "schedule.xlsx")
    ws = wb["schedule"]
    meta = {ws.cell(r, 1).value: ws.cell(r, 2).value for r in range(1, 7)}
    assert meta["line"] == "line" and meta["sbopt"].startswith("0.")
    assert len(meta["inputs (SHA-256)"]) == 64 and meta["created"]
    header_row = next(r for r in range(1, 12) if ws.cell(r, 1).value == "span id")
    headers = [c.value for c in ws[header_row]]
    assert "distance from clamp (m)" in headers and "tension (% RTS)" in headers
    body = [[c.value for c in row] for row in ws.iter_rows(min_row=header_row + 1)]
    assert len(body) == len(sched)
    first = body[0]
    assert first[0] == '=HYPERLINK("http://x")'  # text, not a formula
    assert ws.cell(header_row + 1, 1).data_type == "s"
    col = headers.index("distance from clamp (m)")
    assert [r[col] for r in body] == pytest.approx(list(sched["distance_from_clamp_m"]))


def test_without_an_offset_the_distances_are_from_the_suspension_point(tmp_path):
    (tmp_path / "spans.csv").write_text(ONE_SPAN)
    p = tmp_path / "line.toml"
    p.write_text(f'base = "{BASE}"\n[line]\nspans = "spans.csv"\n[[cases]]\n'
                 '"solver.population" = 8\n"solver.generations" = 2\n')
    out = tmp_path / "run"
    run_sweep(load_sweep(p), out, tmp_path)
    sched = pd.read_csv(out / "schedule.csv")
    assert (sched["measured_from"] == "suspension point").all()


def test_the_schedules_orientation_follows_the_drawn_layout():
    """Issue 35: swapping the two orientation words turned every row of the shipped schedule
    the wrong way round and the suite passed. Drawn here from the thesis damper (Table 2.1:
    3.4 kg on a 0.30 m arm, 1.46 kg on 0.22 m): 0.25 m from the support only the layout whose
    0.22 m (light) arm points to the support fits, so its heavy weight points to mid-span; the
    model's geometry check says which flag that is, and the schedule must say
    heavy-to-mid-span for it and heavy-to-span-end for the other."""
    import numpy as np

    from sbopt.io.problem_file import load_problem
    from sbopt.problems.evaluator import geometry_violation_m
    from sbopt.problems.placement import Layouts
    from sbopt.run.optimise import describe_layout
    from sbopt.run.schedule import schedule_table

    pf = load_problem(PROBLEMS / "line-drake-base.toml")
    problem = pf.problem
    arms = sorted([problem.damper.inboard, problem.damper.outboard], key=lambda a: a.mass_kg)
    assert (arms[0].mass_kg, arms[0].messenger_length_m) == (1.46, 0.22)  # Table 2.1
    assert (arms[1].mass_kg, arms[1].messenger_length_m) == (3.4, 0.30)
    d = 0.25  # between the two arm lengths
    violation = {f: float(geometry_violation_m(problem, Layouts(
        np.array([[d]]), np.array([[d]]), np.array([[f]]), np.array([[f]])))[0]) for f in (0, 1)}
    fits = [f for f, v in violation.items() if v <= 0]
    assert len(fits) == 1  # exactly one way round fits
    words = {}
    for f in (0, 1):
        item = describe_layout(problem, [d], [d], [f], [f])
        rec = {"id": "c", "index": 0, "status": "done", "problem": {}, "constraints": {},
               "line": {"span_id": "S1", "from_tower": "T1", "to_tower": "T2"},
               "chosen": {**item, "objectives": {}, "constraint_values": {}, "feasible": True},
               "recommendation": {"dampers_per_end": [1, 1], "meets_limits": True}}
        words[f] = set(schedule_table([rec], None)["orientation"])
    assert words[fits[0]] == {"heavy-to-mid-span"}
    assert words[1 - fits[0]] == {"heavy-to-span-end"}


def _record(index=0, **over):
    """A done case record as a sweep writes it (the fields the schedule reads), by hand."""
    rec = {"id": f"case-{index}", "index": index, "status": "done",
           "line": {"span_id": f"S{index}", "from_tower": f"T{index}",
                    "to_tower": f"T{index + 1}"},
           "problem": {"conductor": {"catalogue": "Drake"}, "damper": {"catalogue": "barry-4r"},
                       "span": {"length": 350.0}, "objectives": {}},
           "constraints": {"max_clamp_strain_microstrain": 150.0},
           "conditions": {"tension_n": 27840.4, "tension_percent_rts": 20.014,
                          "catenary_parameter_m": 1743.84, "tb273_verdict": "needs dampers"},
           "chosen": {"positions_m": [1.2, 348.5, 347.3], "distances_from_end_m": [1.2, 1.5, 2.7],
                      "ends": ["x0", "xL", "xL"],
                      "orientations": ["heavy-to-end", "heavy-to-mid", "heavy-to-end"],
                      "objectives": {"max_clamp_strain_microstrain": 121.23456},
                      "constraint_values": {"max_clamp_strain_microstrain": 121.23456},
                      "feasible": True},
           "recommendation": {"meets_limits": True}}
    rec.update(over)
    return rec


def test_schedule_rows_from_hand_built_records():
    """Rows, per end outwards, distances from the clamp mouth (offset 0.1 m) to the mm, the
    crew's orientation words, the case's conditions rounded as the columns say, every note;
    a failed case and a bare span get one row each."""
    from sbopt.run.schedule import schedule_table

    flagged = _record(1, chosen={**_record()["chosen"], "flags": {
        "ebm_frequencies_at_curve_limit": 3, "ebm_frequencies_below_curve_data": 2,
        "ebm_cigre_constant_share": 0.6}}, recommendation={"meets_limits": False})
    bare = _record(2, chosen={**_record()["chosen"], "positions_m": [],
                              "distances_from_end_m": [], "ends": [], "orientations": []})
    failed = {"id": "case-3", "index": 3, "status": "failed", "error": "boom",
              "problem": {"objectives": {"strain_convention": "peak-to-peak"}}}
    t = schedule_table([failed, bare, flagged, _record(0)], clamp_mouth_offset_m=0.1)
    assert list(t["span_id"]) == ["S0", "S0", "S0", "S1", "S1", "S1", "S2", "case-3"]
    first = t.iloc[:3]
    assert list(first["end"]) == ["T0", "T1", "T1"]
    assert list(first["damper"]) == [1, 1, 2]
    assert list(first["distance_from_clamp_m"]) == [1.1, 1.4, 2.6]
    assert list(first["orientation"]) == ["heavy-to-span-end", "heavy-to-mid-span",
                                          "heavy-to-span-end"]
    assert list(first["dampers_per_end"]) == [1, 2, 2]
    row = first.iloc[0]
    assert (row["worst_clamp_strain_microstrain"], row["limit_microstrain"]) == (121.235, 150.0)
    assert (row["tension_n"], row["tension_percent_rts"], row["catenary_parameter_m"]) == (
        27840, 20.01, 1743.8)
    assert (row["damper_type"], row["conductor"], row["span_length_m"]) == (
        "barry-4r", "Drake", 350.0)
    assert row["measured_from"] == "clamp mouth (100 mm from the suspension point)"
    assert bool(row["meets_limits"]) is True
    assert (row["tb273_verdict"], row["strain_convention"], row["note"]) == (
        "needs dampers", "zero-to-peak", "")
    assert t.iloc[3]["note"] == (
        "no layout found meets every limit; EBM amplitude at the wind curve's limit at 3 "
        "frequencies: strain a lower bound; largest loop below the wind curve's first data "
        "point at 2 frequencies; the CIGRE curve's constant term feeds 60 % of the wind input "
        "where the layout is worst")
    assert not t.iloc[3]["meets_limits"]
    b = t.iloc[6]
    assert (b["end"], b["dampers_per_end"], b["note"]) == (
        "", 0, "no damper needed (bare span meets the limits)")
    f = t.iloc[7]
    assert (f["note"], f["strain_convention"], bool(f["meets_limits"])) == (
        "case failed: boom", "peak-to-peak", False)
    assert (f["end"], f["orientation"], f["tb273_verdict"]) == ("", "", "")
    assert pd.isna(f["damper"]) and pd.isna(f["dampers_per_end"])
    assert pd.isna(f["distance_from_clamp_m"])
    silent = schedule_table([{k: v for k, v in failed.items() if k != "error"}])
    assert silent.iloc[0]["note"] == "case failed: no error recorded"
    no_rec = {k: v for k, v in _record(5).items() if k != "recommendation"}
    assert schedule_table([no_rec]).iloc[0]["meets_limits"]  # the chosen's feasibility
    no_rec["chosen"] = {**no_rec["chosen"], "feasible": False}
    assert not schedule_table([no_rec]).iloc[0]["meets_limits"]
    assert str(t["damper"].dtype) == "Int64" and str(t["dampers_per_end"].dtype) == "Int64"
    one_end = _record(4, chosen={**_record()["chosen"], "positions_m": [1.2],
                                 "distances_from_end_m": [1.2], "ends": ["x0"],
                                 "orientations": ["symmetric"]},
                      line={"span_id": "S4"})
    t = schedule_table([one_end], clamp_mouth_offset_m=None)
    assert list(t["end"]) == ["start", "end"] and list(t["dampers_per_end"]) == [1, 0]
    assert list(t["span_id"]) == ["S4", "S4"]
    assert list(t["orientation"]) == ["symmetric", ""]
    assert t.iloc[0]["distance_from_clamp_m"] == 1.2
    assert t.iloc[0]["measured_from"] == "suspension point"


def test_schedule_helpers_by_hand():
    from sbopt.run.schedule import (conductor_name, damper_type, measured_from,
                                    strain_convention, worst_clamp_strain)

    assert damper_type({"problem": {"damper": {"name": "my 4R"}}}) == "my 4R"
    assert damper_type({"problem": {"damper": {"model": "lumped"}}}) == \
        "lumped damper as given (no name)"
    assert damper_type({}) == "double-beam damper as given (no name)"
    assert conductor_name({"problem": {"conductor": {"name": "Hawk"}}}) == "Hawk"
    assert conductor_name({"problem": None}) == "as given (no name)"
    assert measured_from(0.0) == "clamp mouth (0 mm from the suspension point)"
    assert measured_from(0.0625) == "clamp mouth (62 mm from the suspension point)"
    assert strain_convention({}) == "zero-to-peak"
    bands = {"chosen": {"objectives": {"max_clamp_strain_low_microstrain": 90.0,
                                       "max_clamp_strain_high_microstrain": 130.0,
                                       "max_damper_power_w": 4.0}},
             "constraints": {"max_damper_power_w": 9.0,
                             "max_clamp_strain_high_microstrain": 140.0}}
    assert worst_clamp_strain(bands) == (130.0, 140.0)
    assert worst_clamp_strain({"chosen": {"objectives": {"x": 1.0}}}) == (None, None)
    own = {"chosen": {"objectives": {"max_clamp_strain_microstrain": 80.0},
                      "constraint_values": {"max_clamp_strain_microstrain": 81.0}}}
    assert worst_clamp_strain(own) == (81.0, None)
    both = {"chosen": {"objectives": {"max_clamp_strain_high_microstrain": 95.0,
                                      "max_clamp_strain_microstrain": 100.0}},
            "constraints": {"max_clamp_strain_high_microstrain": 140.0,
                            "max_clamp_strain_microstrain": 150.0}}
    assert worst_clamp_strain(both) == (100.0, 150.0)  # the span's own limit, by name
    assert worst_clamp_strain({"chosen": {"constraint_values": {
        "max_clamp_strain_microstrain": 70.0}}}) == (70.0, None)


def test_the_xlsx_cells_by_hand(tmp_path):
    """The header block (bold keys, text values), the unit headers, text kept as text even
    when it starts with '=', empty cells left empty, panes frozen under the headers."""
    from openpyxl import load_workbook

    from sbopt.run.schedule import SCHEDULE_UNITS, write_schedule_xlsx

    table = pd.DataFrame({"span_id": ["=S1", "S2"], "distance_from_clamp_m": [1.25, None],
                          "dampers_per_end": pd.array([1, None], dtype="Int64"),
                          "tb273_verdict": ["needs dampers", "bare"]})
    path = tmp_path / "s.xlsx"
    write_schedule_xlsx(path, table, {"line": "L1", "sbopt": 1})
    ws = load_workbook(path).active
    assert ws.title == "schedule"
    assert [ws.cell(1, 1).value, ws.cell(1, 2).value, ws.cell(2, 1).value,
            ws.cell(2, 2).value] == ["line", "L1", "sbopt", "1"]
    assert ws.cell(1, 1).font.bold and ws.cell(2, 2).data_type == "s"
    assert ws.cell(3, 1).value is None  # a blank row before the table
    assert [ws.cell(4, j).value for j in range(1, 5)] == [
        "span id", SCHEDULE_UNITS["distance_from_clamp_m"], "dampers per end", "tb273 verdict"]
    assert ws.cell(4, 2).font.bold
    assert ws.cell(5, 1).value == "=S1" and ws.cell(5, 1).data_type == "s"
    assert (ws.cell(5, 2).value, ws.cell(5, 3).value) == (1.25, 1)
    assert ws.cell(6, 2).value is None and ws.cell(6, 3).value is None
    assert ws.cell(6, 4).value == "bare"  # a cell after empty ones is written
    assert ws.freeze_panes == "A5"
    write_schedule_xlsx(tmp_path / "empty.xlsx", table.iloc[:0], {})
    assert load_workbook(tmp_path / "empty.xlsx").active.freeze_panes is None


def test_schedule_verdict_columns_and_a_common_layout_by_hand():
    """An EBM case's verdict fills the life, bare-span and limit-source columns (lives to three
    significant figures, the short limit source); a span of a line group with a common layout
    is scheduled with the group's layout, its strain and life, and the cost in margin."""
    from sbopt.run.schedule import schedule_table

    verdict = {"bare_span": {"max_clamp_strain_microstrain": 401.26,
                             "fatigue_life_years": 0.012345},
               "fatigue_life_years": 1234.5, "limit_source": "the long words",
               "limit_source_short": "150 zero-to-peak, outer wire"}
    rec = _record(0, verdict=verdict)
    row = schedule_table([rec]).iloc[0]
    assert (row["fatigue_life_years"], row["bare_span_strain_microstrain"],
            row["bare_span_fatigue_life_years"], row["limit_source"]) == (
        1230.0, 401.3, 0.0123, "150 zero-to-peak, outer wire")
    no_short = dict(verdict)
    del no_short["limit_source_short"]
    assert schedule_table([_record(0, verdict=no_short)]).iloc[0]["limit_source"] == \
        "the long words"
    common = {"positions_m": [2.0, 348.0], "distances_from_end_m": [2.0, 2.0],
              "ends": ["x0", "xL"], "orientations": ["heavy-to-mid", "heavy-to-mid"]}
    line = {"groups": [{"spans": ["S0"], "conductor": "Drake", "h_over_w_band_m": [1700, 1800],
                        "common": {"design": common, "per_span": {"S0": {
                            "own_margin": 0.30, "margin": 0.25, "fatigue_life_years": 999.0,
                            "values": {"max_clamp_strain_microstrain": 112.5}}}}},
                       {"spans": ["S9"], "conductor": "Drake", "h_over_w_band_m": [1, 2]}]}
    t = schedule_table([rec], line=line)
    assert list(t["distance_from_clamp_m"]) == [2.0, 2.0]
    assert list(t["dampers_per_end"]) == [1, 1]
    assert list(t["worst_clamp_strain_microstrain"]) == [112.5, 112.5]
    assert list(t["fatigue_life_years"]) == [999.0, 999.0]
    assert t.iloc[0]["note"] == ("the common layout of Drake at H/w 1700-1800 m (margin 25.0 %, "
                                 "5.0 % below the span's own)")
    above = {**line["groups"][0]["common"]["per_span"]["S0"], "own_margin": 0.2}
    line["groups"][0]["common"]["per_span"]["S0"] = above
    assert schedule_table([rec], line=line).iloc[0]["note"] == (
        "the common layout of Drake at H/w 1700-1800 m (margin 25.0 %, 5.0 % above the span's "
        "own)")
    line["groups"][0]["common"]["per_span"]["S0"] = {**above, "own_margin": None}
    assert schedule_table([rec], line=line).iloc[0]["note"] == \
        "the common layout of Drake at H/w 1700-1800 m"
    unmet = {**rec, "recommendation": {"meets_limits": False}}
    assert schedule_table([unmet], line=line).iloc[0]["note"] == (
        "the common layout of Drake at H/w 1700-1800 m; no layout found meets every limit")
    line["groups"][0]["common"]["per_span"]["S0"] = {**above, "own_margin": 0.25}
    assert schedule_table([rec], line=line).iloc[0]["note"].endswith(
        "(margin 25.0 %, 0.0 % below the span's own)")
    no_value = {**above, "own_margin": 0.3, "margin": 0.2, "values": {}}
    line["groups"][0]["common"]["per_span"]["S0"] = no_value
    t = schedule_table([rec], line=line)
    assert t.iloc[0]["note"].endswith("(margin 20.0 %, 10.0 % below the span's own)")
    assert t.iloc[0]["worst_clamp_strain_microstrain"] == 121.235  # the case's own value
