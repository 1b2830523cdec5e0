"""Span lists (issue 12 section 4): a sweep file's [line] table, row by row, and every bad row
stopped with the row and the column named before anything runs."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from sbopt.io.problem_file import parse_problem
from sbopt.io.span_file import SpanFileError
from sbopt.io.sweep_file import load_sweep
from tests.conftest import PROBLEMS

BASE = PROBLEMS / "line-drake-base.toml"
DRAKE_M, DRAKE_RTS, G = 1.6280, 138785.0, 9.80665  # catalogue Drake (ASTM B232 / Southwire)


def line(tmp_path, csv, extra=""):
    (tmp_path / "spans.csv").write_text(csv)
    p = tmp_path / "line.toml"
    p.write_text(f'base = "{BASE}"\n{extra}\n[line]\nspans = "spans.csv"\n')
    return p


def tension_of(case):
    return parse_problem(case["problem"], case["id"]).problem.span.tension_n


def test_each_tension_form_against_a_hand_computation(tmp_path):
    spec = load_sweep(line(tmp_path, "span_id,length_m,tension_n,tension_percent_rts,"
                                     "catenary_parameter_m\nA,300,25000,,\nB,350,,20,\n"
                                     "C,400,,,1800\n"))
    a, b, c = spec.cases
    assert tension_of(a) == 25000.0
    assert tension_of(b) == pytest.approx(0.20 * DRAKE_RTS, rel=1e-12)
    assert tension_of(c) == pytest.approx(1800.0 * DRAKE_M * G, rel=1e-12)
    assert [x["line"]["span_id"] for x in spec.cases] == ["A", "B", "C"]
    assert parse_problem(b["problem"], "b").problem.span.length_m == 350.0


def test_temperature_rows_use_the_lines_ruling_span(tmp_path):
    """Change of state by hand (parabolic, elastic + thermal strain) on the list's ruling span
    sqrt(sum L^3 / sum L); conductor data as the catalogue derives them (rule of mixtures)."""
    lengths = [300.0, 400.0, 500.0]
    rows = "".join(f"S{i},{L},-5\n" for i, L in enumerate(lengths))
    sw = line(tmp_path, "span_id,length_m,temperature_c\n" + rows)
    sw.write_text(sw.read_text() + "[line.reference]\ntemperature = 15.0\n"
                  "catenary_parameter = 1700.0\n")
    spec = load_sweep(sw)
    ruling = math.sqrt(sum(L**3 for L in lengths) / sum(lengths))
    assert spec.cases[0]["problem"]["span"]["ruling_span"] == pytest.approx(ruling, abs=1e-3)
    # Drake 26/7: Al 26 x 4.442 mm (55 GPa, 23e-6), steel 7 x 3.454 mm (190 GPa, 11.5e-6)
    a_al, a_st = 26 * math.pi * 0.004442**2 / 4, 7 * math.pi * 0.003454**2 / 4
    area = a_al + a_st
    e = (55e9 * a_al + 190e9 * a_st) / area
    alpha = (55e9 * a_al * 23e-6 + 190e9 * a_st * 11.5e-6) / (e * area)
    w = DRAKE_M * G
    h1 = 1700.0 * w

    def f(h2):  # conductor length change = elastic + thermal strain (parabolic sag)
        return (h2 - h1) / (e * area) + alpha * (-5.0 - 15.0) - \
            w**2 * ruling**2 / 24 * (1 / h2**2 - 1 / h1**2)

    hand = brentq(f, 0.5 * h1, 3 * h1)
    for case in spec.cases:
        assert tension_of(case) == pytest.approx(hand, rel=2e-4)


@pytest.mark.parametrize("csv, where, words", [
    ("span_id,length_m,tension_n,colour\nA,300,25000,red\n", "column colour", "unknown column"),
    ("span_id,length_m\nA,300\n", "column tension_n", "no tension column"),
    ("span_id,tension_n\nA,25000\n", "column length_m", "missing column"),
    ("span_id,length_m,tension_n\nA,300,25000\nB,3x0,25000\n", "row 3, column length_m",
     "not a number"),
    ("span_id,length_m,tension_n\nA,-300,25000\n", "row 2, column length_m", "must be > 0"),
    ("span_id,length_m,tension_n\nA,nan,25000\n", "row 2, column length_m", "not a number"),
    ("span_id,length_m,tension_n\nA,300,25000\nA,310,25000\n", "row 3, column span_id",
     "repeats row 2"),
    ("span_id,length_m,tension_n,tension_percent_rts\nA,300,25000,20\n",
     "row 2, column tension_n, tension_percent_rts", "exactly one tension"),
    ("span_id,length_m,tension_n,terrain\nA,300,25000,5\n", "row 2, column terrain",
     "category 1-4"),
    ("span_id,length_m,tension_n,conductor\nA,300,25000,Drak\n", "row 2, column conductor",
     "drake"),
    ("span_id,length_m,tension_n,damper\nA,300,25000,barry4r\n", "row 2, column damper",
     "barry-4r"),
    ("span_id,length_m,tension_n,from_tower\nA,300,25000,T1\n", "column to_tower",
     "both from_tower and to_tower"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T1,\n",
     "row 2, column to_tower", "empty"),
    ("span_id,length_m,tension_n\nA,300\n", "row 2, column (all)", "2 cells for 3 columns"),
    ("span_id,length_m,temperature_c\nA,300,-5\n", "row 2, column temperature_c",
     "reference condition"),
    ("span_id,length_m,tension_n\nA,300,500000\n", "row 2 (span_id A)", "RTS"),
    ("# only a comment\n", "line.spans", "empty"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T1,T1\n",
     "row 2, column to_tower", "two different towers"),  # issue 35: a span to itself
    # issue 32: rows were lost or changed silently
    ("span_id,length_m,tension_n\nA,300,25000\n#B,310,25000\n", "row 3, column (all)",
     "comments go only before the header"),
    ('span_id,length_m,tension_n\n"A\nB",300,25000\n', "row 2, column (all)",
     "may not hold a line break"),
    ("span_id,length_m,tension_n\nA\x00,300,25000\n", "row 2, column span_id",
     "printable"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T\x071,T2\n",
     "row 2, column from_tower", "printable"),
    ("span_id,length_m,tension_n\nA,3_12,25000\n", "row 2, column length_m", "not a number"),
    ("span_id,length_m,tension_n\nA,300, inf\n", "row 2, column tension_n", "not a number"),
    ("span_id,length_m,tension_n\n" + "A" * 140_000 + ",300,25000\n", "row 2, column (all)",
     "at most 200"),
])
def test_bad_rows_name_the_row_and_the_column(tmp_path, csv, where, words):
    with pytest.raises(SpanFileError) as err:
        load_sweep(line(tmp_path, csv))
    msg = str(err.value)
    assert where in msg and words in msg, msg
    assert not list(tmp_path.glob("run*"))  # nothing ran


def test_comments_before_the_header_and_every_row_kept(tmp_path):
    spec = load_sweep(line(tmp_path, "# a line\n#another\nspan_id,length_m,tension_n\n"
                                     "A,300,25000\n\nB,3.1e2,25000\n"))
    assert [c["line"]["span_id"] for c in spec.cases] == ["A", "B"]
    assert spec.cases[1]["overrides"]["span.length"] == 310.0


def test_a_device_or_a_folder_as_span_list_is_refused_without_reading_it(tmp_path):
    for target in ("/dev/zero", str(tmp_path)):
        p = tmp_path / "line.toml"
        p.write_text(f'base = "{BASE}"\n[line]\nspans = "{target}"\n')
        with pytest.raises(SpanFileError, match="line.spans.*not a regular file"):
            load_sweep(p)


def test_catalogue_columns_and_terrain_reach_the_cases(tmp_path):
    spec = load_sweep(line(tmp_path, "span_id,length_m,tension_percent_rts,conductor,damper,"
                                     "terrain\nA,300,18,Tern,sbopt-4r-s,2\n"))
    prob = parse_problem(spec.cases[0]["problem"], "a").problem
    assert prob.span.conductor.diameter_m == pytest.approx(0.027)  # Tern 45/7
    assert prob.span.terrain_category == 2
    assert prob.damper.inboard.mass_kg == pytest.approx(0.6 * 3.4)


def test_clamp_mouth_offset_must_stay_short_of_the_window(tmp_path):
    with pytest.raises(SpanFileError, match="schedule.clamp_mouth_offset"):
        load_sweep(line(tmp_path, "span_id,length_m,tension_n\nA,300,25000\n",
                        "[schedule]\nclamp_mouth_offset = 0.6"))
    spec = load_sweep(line(tmp_path, "span_id,length_m,tension_n\nA,300,25000\n",
                           "[schedule]\nclamp_mouth_offset = 0.12"))
    assert spec.clamp_mouth_offset_m == 0.12


def test_shipped_line_parses_as_sixteen_spans_in_two_terrains():
    spec = load_sweep(PROBLEMS / "line-drake-sweep.toml")
    assert len(spec.cases) == 16
    probs = [parse_problem(c["problem"], c["id"]).problem for c in spec.cases]
    lengths = np.array([p.span.length_m for p in probs])
    assert 250 <= lengths.min() and lengths.max() <= 450
    assert {p.span.terrain_category for p in probs} == {1, 2}
    # each row's terrain sets its own turbulence (TB 273's typical 0.11 and 0.18)
    iu = {p.span.terrain_category: p.excitation.turbulence_intensity for p in probs}
    assert iu == {1: 0.11, 2: 0.18}
    assert spec.cases[0]["line"]["from_tower"] == "T100"
    assert spec.cases[-1]["line"]["to_tower"] == "T116"


BAD_LISTS = [
    ("", None, "line.spans", "SRC is empty; it needs a header row and one row per span"),
    ("span_id,length_m,tension_n\n", None, "line.spans", "SRC has a header but no span rows"),
    ("span_id,length_m,tension_n\n# dropped,300,25000\n", 2, "(all)",
     "begins with '#' after the header: comments go only before the header row, and a span "
     "id may not begin with '#'"),
    ('span_id,length_m,tension_n\n"A,300,25000\n', 2, "(all)",
     "an unclosed quote: a cell may not hold a line break"),
    ("span_id,length_m,tension_n,colour\nA,300,25000,red\n", 1, "colour",
     "unknown column; allowed: span_id, length_m, tension_n, tension_percent_rts, "
     "catenary_parameter_m, temperature_c, from_tower, to_tower, terrain, conductor, damper"),
    ("span_id,length_m,,tension_n\nA,300,,25000\n", 1, "(empty)",
     "unknown column; allowed: span_id, length_m, tension_n, tension_percent_rts, "
     "catenary_parameter_m, temperature_c, from_tower, to_tower, terrain, conductor, damper"),
    ("span_id,length_m,tension_n,tension_n\nA,300,1,2\n", 1, "header", "a column appears twice"),
    ("span_id,tension_n\nA,25000\n", 1, "length_m",
     "missing column (span_id and length_m are required)"),
    ("length_m,tension_n\n300,25000\n", 1, "span_id",
     "missing column (span_id and length_m are required)"),
    ("span_id,length_m\nA,300\n", 1, "tension_n",
     "no tension column: give one of tension_n, tension_percent_rts, catenary_parameter_m, "
     "temperature_c"),
    ("span_id,length_m,tension_n,from_tower\nA,300,25000,T1\n", 1, "to_tower",
     "give both from_tower and to_tower, or neither"),
    ("span_id,length_m,tension_n,to_tower\nA,300,25000,T1\n", 1, "from_tower",
     "give both from_tower and to_tower, or neither"),
    ("span_id,length_m,tension_n\nA,300\n", 2, "(all)", "2 cells for 3 columns"),
    ("span_id,length_m,tension_n\nA,3_00,25000\n", 2, "length_m",
     "'3_00' is not a number (digits, a decimal point, an optional exponent)"),
    ("span_id,length_m,tension_n\nA,1e999,25000\n", 2, "length_m", "'1e999' is not finite"),
    ("span_id,length_m,tension_n\nA,0,25000\n", 2, "length_m", "must be > 0, got 0"),
    ("span_id,length_m,tension_n\nA,300,-5\n", 2, "tension_n", "must be > 0, got -5"),
    ("span_id,length_m,tension_n\n,300,25000\n", 2, "span_id", "empty; every span needs an id"),
    ("span_id,length_m,tension_n\nA\x07,300,25000\n", 2, "span_id",
     "'A\\x07': an id is at most 64 printable characters (no control characters)"),
    ("span_id,length_m,tension_n\nA,300,25000\nA,310,25000\n", 3, "span_id", "'A' repeats row 2"),
    ("span_id,length_m,tension_n,tension_percent_rts\nA,300,25000,20\n", 2,
     "tension_n, tension_percent_rts",
     "give exactly one tension cell per row, got 2 (tension_n, tension_percent_rts)"),
    ("span_id,length_m,tension_n,tension_percent_rts\nA,300,,\n", 2,
     "tension_n, tension_percent_rts", "give exactly one tension cell per row, got 0 (none)"),
    ("span_id,length_m,temperature_c\nA,300,-5\n", 2, "temperature_c",
     "a temperature needs a reference condition: give [line.reference] (temperature and "
     "tension) in the sweep file or [span.reference] in the base span"),
    ("span_id,length_m,tension_n,terrain\nA,300,25000,5\n", 2, "terrain",
     "'5': a CIGRE TB 273 terrain category 1-4"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,,T2\n", 2, "from_tower",
     "empty; name both towers of every span"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T1,\n", 2, "to_tower",
     "empty; name both towers of every span"),
    ("span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T1,T1\n", 2, "to_tower",
     "a span joins two different towers"),
]


@pytest.mark.parametrize("csv, row, column, message", BAD_LISTS)
def test_every_bad_span_list_message_in_full(tmp_path, csv, row, column, message):
    """Each refusal names the file, the row and the column, and says what to do, word for
    word (a slip in a message would leave a line engineer guessing)."""
    with pytest.raises(SpanFileError) as err:
        load_sweep(line(tmp_path, csv))
    src = str(tmp_path / "spans.csv")
    if row is None:
        assert str(err.value) == f"{tmp_path / 'line.toml'}: line.spans: " + message.replace(
            "SRC", src)
    else:
        assert err.value.field == f"row {row}, column {column}"
        assert str(err.value) == f"{src}: row {row}, column {column}: {message}"


BAD_SWEEPS = [
    ('name = "x"\n', "base", "missing: the base problem file (a path)"),
    ('base = "BASE"\ngrid = 3\n', "grid", "must be a table of key = [values]"),
    ('base = "BASE"\n[grid]\n"span.length" = []\n', "grid.span.length",
     "must be a non-empty list of values"),
    ('base = "BASE"\ncases = 3\n', "cases", "must be an array of tables, written [[cases]]"),
    ('base = "BASE"\ncases = []\n', "cases",
     "an empty list: give at least one [[cases]] table, or leave cases out for the base "
     "problem alone"),
    ('base = "BASE"\n[line]\nspans = 3\n', "line.spans",
     'missing: the span list, a CSV path (e.g. spans = "spans.csv")'),
    ('base = "BASE"\n[line]\nspans = "spans.csv"\nreference = 3\n', "line.reference",
     "must be a table (temperature and a tension)"),
]


@pytest.mark.parametrize("text, field, message", BAD_SWEEPS)
def test_every_bad_sweep_message_in_full(tmp_path, text, field, message):
    (tmp_path / "spans.csv").write_text("span_id,length_m,tension_n\nA,300,25000\n")
    p = tmp_path / "s.toml"
    p.write_text(text.replace("BASE", str(BASE)))
    with pytest.raises(SpanFileError) as err:
        load_sweep(p)
    assert err.value.field == field
    assert str(err.value).endswith(f"{field}: {message}")


def test_a_grid_times_cases_times_spans_and_what_each_case_carries(tmp_path):
    """Every combination once, in order (spans, then [[cases]], then the grid), with its
    overrides applied on a deep copy of the base; one tension form replaces the others; the
    offset is remembered as given or not; the sweep's name defaults to the file's stem; the
    ids are stable and the digest follows the inputs."""
    sw = line(tmp_path, "span_id,length_m,tension_n\nA,300,25000\nB,320,26000\n",
              '[grid]\n"span.catenary_parameter" = [1500.0, 1600.0]\n'
              '[[cases]]\n"solver.seed" = 1\n[[cases]]\n"solver.seed" = 2\n')
    spec = load_sweep(sw)
    assert spec.name == "line" and len(spec.cases) == 2 * 2 * 2
    assert spec.clamp_mouth_offset_m == 0.0 and spec.clamp_mouth_offset_given is False
    got = [(c["line"]["span_id"], c["overrides"]["solver.seed"],
            c["overrides"]["span.catenary_parameter"]) for c in spec.cases]
    assert got == [(s, seed, hw) for s in "AB" for seed in (1, 2) for hw in (1500.0, 1600.0)]
    assert [c["index"] for c in spec.cases] == list(range(8))
    first = spec.cases[0]
    assert first["problem"]["span"]["catenary_parameter"] == 1500.0
    assert "tension" not in first["problem"]["span"]  # the grid's form replaced the row's
    assert first["problem"]["span"]["length"] == 300.0
    assert first["problem"]["solver"]["seed"] == 1
    assert first["id"].startswith("case-0000-") and len(first["id"]) == len("case-0000-") + 8
    again = load_sweep(sw)
    assert [c["id"] for c in again.cases] == [c["id"] for c in spec.cases]
    assert again.digest == spec.digest
    sw.write_text(sw.read_text().replace("1600.0", "1650.0"))
    assert load_sweep(sw).digest != spec.digest
    sw.write_text(sw.read_text() + '\nname = "my line"\n')
    with pytest.raises(SpanFileError):  # a key after a table belongs to the table
        load_sweep(sw)
    sw.write_text('name = "my line"\n' + sw.read_text().replace('\nname = "my line"\n', ""))
    assert load_sweep(sw).name == "my line"
    given = line(tmp_path, "span_id,length_m,tension_n\nA,300,25000\n",
                 "[schedule]\nclamp_mouth_offset = 0.0")
    assert load_sweep(given).clamp_mouth_offset_given is True


def test_a_grid_key_into_a_value_that_is_not_a_table(tmp_path):
    sw = line(tmp_path, "span_id,length_m,tension_n\nA,300,25000\n",
              '[grid]\n"span.length.x" = [1.0]\n')
    with pytest.raises(SpanFileError) as err:
        load_sweep(sw)
    assert str(err.value).endswith("grid.span.length.x: 'span.length.x': length is not a table")


def test_the_ruling_span_given_each_or_derived(tmp_path):
    """[line] ruling_span = 420 puts 420 m on every temperature row; "each" leaves each span
    its own (the change of state on its own length); out of 1-5000 m it is refused; rows with
    another tension form get none; negative and sub-degree temperatures are temperatures."""
    rows = "span_id,length_m,temperature_c,tension_n\nA,300,-5,\nB,50,0.5,\nC,400,,25000\n"
    ref = "[line.reference]\ntemperature = 15.0\ncatenary_parameter = 1700.0\n"

    def sweep(extra):
        sw = line(tmp_path, rows)
        sw.write_text(sw.read_text().replace('spans = "spans.csv"\n',
                                             f'spans = "spans.csv"\n{extra}') + ref)
        return sw

    spec = load_sweep(sweep("ruling_span = 420.0\n"))
    spans = [c["problem"]["span"] for c in spec.cases]
    assert [s.get("ruling_span") for s in spans] == [420.0, 420.0, None]
    assert [s.get("temperature") for s in spans] == [-5.0, 0.5, None]
    assert spans[1]["length"] == 50.0 and spans[2]["tension"] == 25000.0
    assert spans[0]["reference"] == {"temperature": 15.0, "catenary_parameter": 1700.0}
    each = [c["problem"]["span"].get("ruling_span") for c in load_sweep(sweep(
        'ruling_span = "each"\n')).cases]
    assert each == [None, None, None]
    derived = [c["problem"]["span"].get("ruling_span") for c in load_sweep(sweep("")).cases]
    lengths = [300.0, 50.0, 400.0]
    want = round(math.sqrt(sum(x**3 for x in lengths) / sum(lengths)), 3)
    assert derived == [want, want, None]
    for bad in ("0.5", "6000.0"):
        with pytest.raises(SpanFileError) as err:
            load_sweep(sweep(f"ruling_span = {bad}\n"))
        assert err.value.field == "line.ruling_span"
        assert "a span length (a ruling span is one)" in str(err.value)
    with pytest.raises(SpanFileError) as err:
        load_sweep(sweep("ruling = 400.0\n"))
    assert "line.ruling" in str(err.value)
