"""Sweep files (sbopt.io.sweep_file): the sweep's own keys, a sweep without a span list, the
case ids and the digest, the size cap, and the span list's edges (row and cell lengths, quotes,
ids, terrain categories, tension forms replacing one another). Messages are checked word for
word: they are what a line engineer reads when a file is wrong."""

import pytest

import sbopt.io.sweep_file as sweep_file
from sbopt.io.inputs import JobFiles
from sbopt.io.problem_file import parse_problem
from sbopt.io.span_file import SpanFileError
from sbopt.io.sweep_file import load_sweep, parse_sweep
from tests.conftest import PROBLEMS

BASE = PROBLEMS / "line-drake-base.toml"
ONE_ROW = "span_id,length_m,tension_n\nA,300,25000\n"


def write(tmp_path, text, csv=ONE_ROW, name="s.toml"):
    (tmp_path / "spans.csv").write_text(csv)
    p = tmp_path / name
    p.write_text(text.replace("BASE", str(BASE)))
    return p


def refusal(path):
    with pytest.raises(SpanFileError) as err:
        load_sweep(path)
    return err.value


LINE = 'base = "BASE"\n[line]\nspans = "spans.csv"\n'

BAD_SWEEPS = [
    ('colour = 1\nbase = "BASE"\n', "colour",
     "unknown key; allowed keys here are base, cases, grid, line, name, schedule (check the "
     "spelling)"),
    ('base = "BASE"\nschedule = 3\n', "schedule", "must be a table, got int"),
    ('base = "BASE"\nline = 3\n', "line", "must be a table, got int"),
    ('base = "BASE"\n[schedule]\noffset = 0.1\n', "schedule.offset",
     "unknown key; allowed keys here are clamp_mouth_offset (check the spelling)"),
    ('base = "BASE"\n[schedule]\nclamp_mouth_offset = "a"\n', "schedule.clamp_mouth_offset",
     "must be a number in m, got str 'a'"),
    ('base = "BASE"\n[schedule]\nclamp_mouth_offset = -0.1\n', "schedule.clamp_mouth_offset",
     "must be >= 0 m, got -0.1"),
    (LINE + "ruling_span = 0.5\n", "line.ruling_span",
     "0.5 m is below a span length (a ruling span is one) (at least 1 m); check the value and "
     "its unit"),
    (LINE + "ruling_span = 5000.5\n", "line.ruling_span",
     "5000.5 m is beyond a span length (a ruling span is one) (at most 5000 m); check the "
     "value and its unit"),
    (LINE + 'ruling_span = "x"\n', "line.ruling_span", "must be a number in m, got str 'x'"),
]


@pytest.mark.parametrize("text, field, message", BAD_SWEEPS)
def test_the_sweeps_own_keys_refused_in_full(tmp_path, text, field, message):
    p = write(tmp_path, text)
    err = refusal(p)
    assert err.field == field
    assert str(err) == f"{p}: {field}: {message}"


def test_an_unreadable_base_names_the_file_and_why(tmp_path):
    (tmp_path / "bad.toml").write_text("x = = 1")
    for name, why in (("nosuch.toml", "cannot read: no such file"),
                      ("bad.toml", "malformed TOML: Invalid value (at line 1, column 5)")):
        p = write(tmp_path, f'base = "{name}"\n')
        err = refusal(p)
        assert err.field == "base"
        assert str(err) == f"{p}: base: cannot read {tmp_path / name}: {why}"


def test_in_a_job_the_base_and_the_span_list_are_the_jobs_own_files(tmp_path):
    job = tmp_path / "job"
    job.mkdir()
    (job / "base.toml").write_text(BASE.read_text())
    (job / "spans.csv").write_text(ONE_ROW)
    spec = parse_sweep({"base": "base.toml", "line": {"spans": "spans.csv"}}, "job.toml",
                       JobFiles(job))
    assert [c["line"]["span_id"] for c in spec.cases] == ["A"]
    for data, field in (({"base": "../base.toml"}, "base"),
                        ({"base": "base.toml", "line": {"spans": "/etc/passwd"}}, "line.spans")):
        with pytest.raises(SpanFileError) as err:
            parse_sweep(data, "job.toml", JobFiles(job))
        assert str(err.value) == (
            f"job.toml: {field}: names a path, not one of the job's files: a job reads only its "
            "own uploads, named plainly (letters, digits, . _ -; no folders)")
    (job / "sub").mkdir()
    with pytest.raises(SpanFileError) as err:
        parse_sweep({"base": "base.toml", "line": {"spans": "sub"}}, "job.toml", JobFiles(job))
    assert str(err.value) == ("job.toml: line.spans: names 'sub', which is not one of the job's "
                              "files: upload it with the job")


def test_a_folder_as_span_list_is_refused_naming_the_sweep(tmp_path):
    p = write(tmp_path, 'base = "BASE"\n[line]\nspans = "."\n')
    err = refusal(p)
    assert err.field == "line.spans" and str(err).startswith(f"{p}: line.spans: ")


def test_parse_sweep_defaults_name_the_input_and_read_from_the_working_folder(monkeypatch):
    with pytest.raises(SpanFileError) as err:
        parse_sweep({"colour": 1})
    assert str(err.value).startswith("<input>: colour: unknown key")
    monkeypatch.chdir(PROBLEMS)
    spec = parse_sweep({"base": BASE.name})
    assert len(spec.cases) == 1 and spec.source == "<input>" and spec.name == "<input>"


def test_a_sweep_without_a_span_list(tmp_path):
    """A grid alone: one case per grid point, no line record, and a bad case named by the
    sweep file, its id and its overrides."""
    p = write(tmp_path, 'base = "BASE"\n[grid]\n"span.length" = [300.0, 320.0]\n')
    spec = load_sweep(p)
    assert [c["problem"]["span"]["length"] for c in spec.cases] == [300.0, 320.0]
    assert all("line" not in c for c in spec.cases)
    assert spec.raw == {"base": str(BASE), "grid": {"span.length": [300.0, 320.0]}}
    assert spec.source == str(p) and spec.name == "s"
    p.write_text(p.read_text().replace("320.0", "-1.0"))
    msg = str(refusal(p))
    assert msg.startswith(f"{p} [case-0001-") and msg.endswith(
        ': {"span.length": -1.0}]: span.length: must be > 0 m, got -1')


def test_a_grid_key_into_a_missing_table_reaches_the_problems_check(tmp_path):
    err = refusal(write(tmp_path, 'base = "BASE"\n[grid]\n"nosuch.x" = [1]\n'))
    assert err.field == "nosuch" and "unknown key; allowed keys here are conductor" in str(err)


def test_a_date_in_a_grid_is_refused_by_the_problems_check(tmp_path):
    err = refusal(write(tmp_path, 'base = "BASE"\n[grid]\n"solver.seed" = [1979-05-27]\n'))
    assert err.field == "solver.seed"
    assert str(err).endswith("must be a whole number >= 0, got datetime.date(1979, 5, 27)")


def test_case_ids_follow_the_overrides_not_their_order(tmp_path):
    a = load_sweep(write(tmp_path, LINE + '[grid]\n"solver.seed" = [1]\n"wind.speed_max" = [7.0]\n',
                         csv=ONE_ROW + "B,300,25000\n"))
    b = load_sweep(write(tmp_path, LINE + '[grid]\n"wind.speed_max" = [7.0]\n"solver.seed" = [1]\n',
                         csv=ONE_ROW + "B,300,25000\n"))
    assert [c["id"] for c in a.cases] == [c["id"] for c in b.cases]
    # rows with the same overrides differ by their span id
    assert a.cases[0]["id"][-8:] != a.cases[1]["id"][-8:]
    g = load_sweep(write(tmp_path, 'base = "BASE"\n[grid]\n"solver.seed" = [1, 2]\n'
                                   '"wind.speed_max" = [7.0]\n'))
    h = load_sweep(write(tmp_path, 'base = "BASE"\n[grid]\n"wind.speed_max" = [7.0]\n'
                                   '"solver.seed" = [1, 2]\n'))
    assert [c["id"] for c in g.cases] == [c["id"] for c in h.cases]
    assert g.cases[0]["id"][-8:] != g.cases[1]["id"][-8:]


def test_the_digest_ignores_key_order_and_follows_the_towers(tmp_path):
    towers = "span_id,length_m,tension_n,from_tower,to_tower\nA,300,25000,T1,T2\n"
    a = load_sweep(write(tmp_path, 'name = "x"\n' + LINE, csv=towers)).digest
    b = load_sweep(write(tmp_path, LINE.replace('base = "BASE"\n', 'base = "BASE"\nname = "x"\n'),
                         csv=towers)).digest
    assert a == b
    c = load_sweep(write(tmp_path, 'name = "x"\n' + LINE, csv=towers.replace("T2", "T3"))).digest
    assert c != a


def test_the_size_cap_counts_rows_times_cases_times_grid(tmp_path, monkeypatch):
    text = LINE + ('[grid]\n"solver.seed" = [1, 2]\n[[cases]]\n"span.terrain_category" = 1\n'
                   '[[cases]]\n"span.terrain_category" = 2\n')
    p = write(tmp_path, text, csv=ONE_ROW + "B,310,25000\n")
    monkeypatch.setattr(sweep_file, "MAX_CASES", 8)
    assert len(load_sweep(p).cases) == 8
    monkeypatch.setattr(sweep_file, "MAX_CASES", 7)
    err = refusal(p)
    assert err.field == "grid"
    assert str(err) == (f"{p}: grid: 8 cases ([[cases]] x the grid's combinations) exceed the "
                        "limit of 7 per sweep; split the line into several sweeps")


def test_the_clamp_mouth_offset_at_the_windows_start_is_refused_in_full(tmp_path):
    p = write(tmp_path, LINE + "[schedule]\nclamp_mouth_offset = 0.5\n")
    err = refusal(p)
    cid = load_sweep(write(tmp_path, LINE, name="t.toml")).cases[0]["id"]
    assert str(err) == (f"{p}: schedule.clamp_mouth_offset: 0.5 m reaches the installation "
                        f"window (from 0.5 m) of {cid}; the offset is the clamp mouth's distance "
                        "from the suspension point")
    p.write_text(p.read_text().replace("0.5", "0.49"))
    assert load_sweep(p).clamp_mouth_offset_m == 0.49


def row_refusal(tmp_path, csv):
    err = refusal(write(tmp_path, LINE, csv=csv))
    return err.field, str(err).split(": ", 2)[2]


def test_row_and_cell_lengths_at_their_caps(tmp_path):
    head = "span_id,length_m,tension_n\n"
    cap = sweep_file.MAX_CELL_CHARS * (len(sweep_file.LINE_COLUMNS) + 1)
    assert cap == 2400  # 200 characters x (11 columns + 1)
    row = ",".join(["x" * 199] * 12)
    row = row + "x" * (cap - len(row))
    assert row_refusal(tmp_path, head + row + "\n") == ("row 2, column (all)",
                                                        "12 cells for 3 columns")
    assert row_refusal(tmp_path, head + row + "x\n") == (
        "row 2, column (all)", "a row of 2401 characters; a cell holds at most 200")
    long = "0" * 197 + "300"
    spec = load_sweep(write(tmp_path, LINE, csv=head + f"A,{long},25000\n"))
    assert spec.cases[0]["overrides"]["span.length"] == 300.0
    assert row_refusal(tmp_path, head + f"A,0{long},25000\n") == (
        "row 2, column (all)", "a cell of 201 characters; at most 200")


def test_quotes(tmp_path):
    spec = load_sweep(write(tmp_path, LINE, csv='span_id,length_m,tension_n\n"A 1",300,25000\n'))
    assert spec.cases[0]["line"]["span_id"] == "A 1"
    assert row_refusal(tmp_path, 'span_id,length_m,tension_n\n"A""B,300,25000\n') == (
        "row 2, column (all)", "an unclosed quote: a cell may not hold a line break")


@pytest.mark.parametrize("column", ["span_id", "from_tower", "to_tower"])
def test_ids_at_their_cap(tmp_path, column):
    head = "span_id,length_m,tension_n,from_tower,to_tower\n"
    cells = {"span_id": "A", "from_tower": "T1", "to_tower": "T2"}
    cells[column] = "k" * 64
    row = lambda c: f"{c['span_id']},300,25000,{c['from_tower']},{c['to_tower']}\n"  # noqa: E731
    spec = load_sweep(write(tmp_path, LINE, csv=head + row(cells)))
    assert spec.cases[0]["line"][column] == "k" * 64
    cells[column] = "k" * 65
    assert row_refusal(tmp_path, head + row(cells)) == (
        f"row 2, column {column}",
        f"{'k' * 40!r}: an id is at most 64 printable characters (no control characters)")


def test_every_terrain_category_and_the_line_record(tmp_path):
    csv = "span_id,length_m,tension_n,terrain\n" + "".join(
        f"S{t},300,25000,{t}\n" for t in (1, 2, 3, 4))
    spec = load_sweep(write(tmp_path, LINE, csv="# towers not given\n" + csv))
    assert [c["overrides"]["span.terrain_category"] for c in spec.cases] == [1, 2, 3, 4]
    assert [c["line"] for c in spec.cases] == [
        {"span_id": f"S{t}", "row": t + 2, "from_tower": None, "to_tower": None}
        for t in (1, 2, 3, 4)]


def test_a_short_span_passes_the_rows_check_to_the_problems(tmp_path):
    """The row check refuses only lengths <= 0; a 0.5 m span is refused by the problem's
    own check (its installation windows overlap), named by row and case."""
    err = refusal(write(tmp_path, LINE, csv="span_id,length_m,tension_n\nA,0.5,25000\n"))
    assert err.field == "design.position_max"
    assert str(err).startswith(f"{tmp_path / 'spans.csv'} row 2 (span_id A) [case-0000-")


def test_one_tension_form_replaces_the_base_spans(tmp_path):
    """A base span given by temperature (with its reference and ruling span): a row's tension
    drops all three; a row's temperature keeps the base's reference; a grid temperature keeps
    the reference and the ruling span."""
    base = tmp_path / "base.toml"
    base.write_text(BASE.read_text().replace(
        "catenary_parameter = 1700.0",
        "temperature = 0.0\nruling_span = 380.0\n"
        "reference = {temperature = 15.0, catenary_parameter = 1700.0}"))
    text = f'base = "{base}"\n[line]\nspans = "spans.csv"\nruling_span = 390.0\n'
    spec = load_sweep(write(tmp_path, text, csv="span_id,length_m,tension_n,temperature_c\n"
                                                "A,300,25000,\nB,300,,-5\n"))
    a, b = (c["problem"]["span"] for c in spec.cases)
    assert a["tension"] == 25000.0
    assert not {"temperature", "reference", "ruling_span"} & set(a)
    assert b["temperature"] == -5.0 and b["ruling_span"] == 390.0
    assert b["reference"] == {"temperature": 15.0, "catenary_parameter": 1700.0}
    grid = load_sweep(write(tmp_path, f'base = "{base}"\n[grid]\n"span.temperature" = [5.0]\n',
                            name="g.toml")).cases[0]["problem"]["span"]
    assert (grid["temperature"], grid["ruling_span"]) == (5.0, 380.0)
    assert grid["reference"] == {"temperature": 15.0, "catenary_parameter": 1700.0}
    assert parse_problem(spec.cases[1]["problem"], "b").problem.span.tension_n > 0


def test_a_ruling_span_just_above_its_floor(tmp_path):
    text = LINE + "ruling_span = 1.5\n[line.reference]\ntemperature = 15.0\n" \
        "catenary_parameter = 1700.0\n"
    spec = load_sweep(write(tmp_path, text, csv="span_id,length_m,temperature_c\nA,300,5\n"))
    assert spec.cases[0]["problem"]["span"]["ruling_span"] == 1.5


def test_in_a_job_errors_name_the_jobs_files_and_the_base_reads_its_span_file(tmp_path):
    """A job's errors name its uploads by file name (never a server path); the base's own
    inputs (here a span file) are the job's files too."""
    job = tmp_path / "job"
    job.mkdir()
    text = BASE.read_text()
    start, end = text.index("[conductor]\n"), text.index("[damper]\n")
    (job / "span.toml").write_text(text[start:end])
    (job / "base.toml").write_text(text[:start] + 'span = "span.toml"\n' + text[end:])
    (job / "bad.toml").write_text("x = = 1")
    (job / "spans.csv").write_text("span_id,length_m,tension_n\nA,300,25000\n")
    spec = parse_sweep({"base": "base.toml", "line": {"spans": "spans.csv"}}, "job.toml",
                       JobFiles(job))
    assert spec.cases[0]["problem"]["conductor"] == {"catalogue": "Drake"}
    assert spec.cases[0]["problem"]["span"]["terrain_category"] == 1
    with pytest.raises(SpanFileError) as err:
        parse_sweep({"base": "bad.toml"}, "job.toml", JobFiles(job))
    assert str(err.value) == ("job.toml: base: cannot read bad.toml: malformed TOML: Invalid "
                              "value (at line 1, column 5)")
    (job / "base.toml").write_text(text[:start] + 'span = "bad.toml"\n' + text[end:])
    with pytest.raises(SpanFileError) as err:
        parse_sweep({"base": "base.toml"}, "job.toml", JobFiles(job))
    assert str(err.value).startswith("base.toml: span: cannot read the span file bad.toml: ")
    (job / "base.toml").write_text(text)
    (job / "spans.csv").write_text("span_id,length_m,tension_n\nA,-1,25000\n")
    with pytest.raises(SpanFileError) as err:
        parse_sweep({"base": "base.toml", "line": {"spans": "spans.csv"}}, "job.toml",
                    JobFiles(job))
    assert str(err.value) == "spans.csv: row 2, column length_m: must be > 0, got -1"


def test_an_indented_comment_before_the_header(tmp_path):
    spec = load_sweep(write(tmp_path, LINE, csv="   # towers T1-T2\n" + ONE_ROW))
    assert [c["line"]["span_id"] for c in spec.cases] == ["A"]


def test_a_date_in_a_line_sweeps_grid_and_as_its_name(tmp_path):
    err = refusal(write(tmp_path, LINE + '[grid]\n"solver.seed" = [1979-05-27]\n'))
    assert err.field == "solver.seed"
    spec = load_sweep(write(tmp_path, "name = 1979-05-27\n" + LINE))
    assert spec.name == "1979-05-27" and len(spec.digest) == 64


def test_a_temperature_row_on_a_base_without_a_span_table(tmp_path):
    text = BASE.read_text()
    start, end = text.index("[span]\n"), text.index("[damper]\n")
    base = tmp_path / "nospan.toml"
    base.write_text(text[:start] + text[end:])
    err = refusal(write(tmp_path, f'base = "{base}"\n[line]\nspans = "spans.csv"\n',
                        csv="span_id,length_m,temperature_c\nA,300,5\n"))
    assert err.field == "row 2, column temperature_c"
    assert "a temperature needs a reference condition" in str(err)
