"""HTML report: self-contained, and it renders in a real headless browser (issue 4)."""

import os
import re
import shutil
import subprocess

import pandas as pd
import pytest

from sbopt.cli.main import main
from sbopt.io.sweep_file import load_sweep
from sbopt.report.html import write_report
from sbopt.run.sweep import run_sweep
from tests.conftest import PROBLEMS
from tests.run.test_sweep import sweep_file

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def sweep_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    spec = load_sweep(sweep_file(tmp, {"span.length": [27.25, 33.0]}))
    out = tmp / "run"
    run_sweep(spec, out, tmp)
    return out


def test_report_is_self_contained(sweep_run):
    path = write_report(sweep_run)
    text = path.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert not re.search(r'(src|href)="(https?:)?//', text)  # nothing fetched from a network
    imgs = re.findall(r'<img[^>]*src="([^"]+)"', text)
    # one summary chart; per case: front, strain, layout, plateau and the convergence, which
    # a case whose best values never moved replaces by a sentence (issue 31)
    still = text.count("was found in the first generation and did not change")
    assert len(imgs) == 1 + 2 * 5 - still
    assert all(s.startswith("data:image/png;base64,") for s in imgs)
    assert "Sweep summary" in text and "best feasible rule" in text and "microstrain" in text
    assert text.index("Installation schedule") < text.index("Sweep summary")
    assert "2 of 2 cases done" in text


def test_report_of_a_single_optimisation(tmp_path, capsys):
    from tests.cli.test_optimise import small_problem

    prob = small_problem(tmp_path)
    assert main(["optimise", str(prob), "--out", str(tmp_path / "opt")]) == 0
    assert main(["report", str(tmp_path / "opt")]) == 0
    assert (tmp_path / "opt" / "report.html").stat().st_size > 10000
    assert main(["report", str(tmp_path)]) == 2


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="Debian's chromium is not installed (CI installs it)")
def test_report_renders_in_headless_chromium(sweep_run, tmp_path):
    path = write_report(sweep_run, tmp_path / "r.html")
    args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(args + ["--dump-dom", path.as_uri()], capture_output=True, text=True,
                         timeout=120)
    assert dom.returncode == 0
    still = dom.stdout.count("was found in the first generation and did not change")
    assert "<h1>sbopt sweep" in dom.stdout and dom.stdout.count("<img") == 11 - still
    shot = tmp_path / "shot.png"
    subprocess.run(args + ["--window-size=1200,1600", f"--screenshot={shot}", path.as_uri()],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 20000


# --- issue 13: what an engineer reads, rendered by a real browser -------------------------

REPRS = re.compile(r"np\.float64|np\.int64|\['|\{'|array\(|\bnan\b|\binf\b|None\b")


def _rendered_text(path, tmp_path):
    """The text a browser shows (headless Chromium's DOM, tags stripped); without Chromium
    (a developer machine without it) the HTML's own text."""
    html_text = path.read_text()
    if CHROMIUM:
        args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                "--disable-background-networking", f"--user-data-dir={tmp_path / 'profile'}",
                "--dump-dom", path.as_uri()]
        dom = subprocess.run(args, capture_output=True, text=True, timeout=120)
        assert dom.returncode == 0
        html_text = dom.stdout
    body = re.sub(r'<img[^>]*>', " ", html_text)
    body = re.sub(r"<style>.*?</style>", " ", body, flags=re.S)
    return html_text, re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", body))


@pytest.fixture(scope="module")
def line_run(tmp_path_factory):
    """The shipped line's base and its first three spans (tiny solver), as a line sweep."""
    tmp = tmp_path_factory.mktemp("line")
    rows = (PROBLEMS / "line-drake-spans.csv").read_text().splitlines()
    head = [r for r in rows if not r.startswith("#")][:4]
    (tmp / "spans.csv").write_text("\n".join(head) + "\n")
    text = (PROBLEMS / "line-drake-sweep.toml").read_text()
    text = text.replace('base = "line-drake-base.toml"',
                        f'base = "{PROBLEMS / "line-drake-base.toml"}"')
    text = text.replace('spans = "line-drake-spans.csv"', 'spans = "spans.csv"')
    text += '[[cases]]\n"solver.population" = 8\n"solver.generations" = 3\n'
    (tmp / "line.toml").write_text(text)
    out = tmp / "run"
    run_sweep(load_sweep(tmp / "line.toml"), out, tmp, n_jobs=2)
    return out


def test_shipped_line_report_reads_as_a_document(line_run, tmp_path):
    dom, text = _rendered_text(write_report(line_run, tmp_path / "line.html"), tmp_path)
    assert not REPRS.search(text), REPRS.search(text)
    assert "Installation schedule" in text and "3 of 3 cases done" in text
    assert text.count("Recommendation: 1 damper per end") == 3  # TB 273: dampers needed
    assert "T100" in text and "T103" in text  # ends named by the span list's towers
    assert "microstrain zero-to-peak" in text and "needs dampers" in text
    assert 'class="chosen"' in dom  # the recommended layout is marked in the tables
    assert "recommended" in text and "Why:" in text
    assert "{'sbopt'" not in dom and "sbopt 0." in text
    # issue 29: what the dampers buy, the life, the physics beside TB 273, the power split
    assert text.count("What the dampers buy: the bare span") == 3
    assert text.count("The energy balance and CIGRE TB 273 agree") == 3
    assert "On 3 of 3 spans the energy balance and CIGRE TB 273 agree" in text
    assert "self-damping dissipates" in text and "fatigue life" in text
    assert "Limit: 150 microstrain zero-to-peak" in text and "safe border line" in text
    sched = pd.read_csv(line_run / "schedule.csv")
    assert (sched["bare_span_strain_microstrain"] > 150).all()  # above the limit, bare
    assert (sched["worst_clamp_strain_microstrain"] < 150).all()  # within it, damped
    assert (sched["fatigue_life_years"] > 50).all() and (sched["bare_span_fatigue_life_years"]
                                                        < 1).all()
    assert sched["limit_source"].str.contains("zero-to-peak").all()
    assert "Distances along the line" in text  # issue 30: consistent distances per band


def test_line_report_speaks_as_an_engineer_writes(line_run, tmp_path):
    """Issue 31 section 2: headings in words and units, metric names in words in the "Why"
    lines, tower ids where the box names an end, one distance reference, no float noise, and
    how often the recommendation is a rule of thumb; checked on the Chromium-rendered text."""
    dom, text = _rendered_text(write_report(line_run, tmp_path / "line.html"), tmp_path)
    # the span list's first rows: S01,T100,T101,312,-5,1 and S02,T101,T102,355,-5,1
    assert "S01, T100-T101: 312 m, -5 deg C, terrain category 1" in text
    assert "S02, T101-T102: 355 m, -5 deg C, terrain category 1" in text
    whys = re.findall(r"Why: (.*?)(?= S0\d, T1|$)", text)
    assert len(whys) == 3
    for why in whys:
        assert "worst suspension-clamp strain" in why and "microstrain against the limit 150" \
            in why
        assert "_microstrain" not in why and "max_clamp" not in why  # no code names
    # one reference, the schedule's: the shipped line gives clamp_mouth_offset = 0.0
    ref = "clamp mouth (0 mm from the suspension point)"
    assert f"Distances from the {ref} at each end: T100:" in text
    assert f"distances are from the {ref} at each span end" in text
    assert "distances from the clamp mouth, mm (T100 | T101)" in text
    assert "from each clamp mouth" not in text and "from the clamps" not in text
    assert not re.search(r"\d\.\d{6,}", text)  # no float noise
    m = re.search(r"The recommendation equals the best rule of thumb in (\d) of 3 spans", text)
    assert m, "the summary says how often the optimum is a rule of thumb"
    import json as _json

    from sbopt.run.sweep import load_records

    recs = load_records(line_run).values()
    same = sum(r["recommendation"]["equals_rule"] is not None and r["recommendation"][
        "equals_rule"] == r["recommendation"]["best_rule"] for r in recs)
    assert int(m.group(1)) == same
    # the EBM input band once per conductor and tension band, at its least-margin span
    groups = _json.loads((line_run / "line.json").read_text())["groups"]
    assert text.count("How the recommended layout moves with the EBM inputs") == len(groups)


def test_report_number_words():
    from sbopt.report.figures import _styles
    from sbopt.report.words import _num

    assert _num(2.29e-13) == "0" and _num(-4e-12) == "0"  # rounding noise (issue 31)
    assert _num(0.0123) == "0.0123" and _num(1234.6, 4) == "1235"
    styles = _styles(30)
    assert len(set(styles)) == 30  # one marker and colour per series, never repeated


def test_convergence_plot_left_out_when_nothing_changed():
    from sbopt.report.figures import _fig_history

    flat = [{"generation": g, "best_damper_count": 2.0, "best_max_clamp_strain_microstrain": 55.0}
            for g in (1, 2, 3)]
    assert "did not change over the 3 generations" in _fig_history({"history": flat})
    moved = [dict(h, best_max_clamp_strain_microstrain=60.0 - h["generation"]) for h in flat]
    assert _fig_history({"history": moved}).startswith("<img")


def _problem(tmp_path, name, edit, minimise=None, extra=""):
    text = (PROBLEMS / "thesis-test-span-placement.toml").read_text()
    text = text.replace('span = "', f'span = "{PROBLEMS}/')
    text = text.replace("population = 40", "population = 10").replace(
        "generations = 25", "generations = 3")
    for old, new in edit:
        assert old in text
        text = text.replace(old, new)
    p = tmp_path / f"{name}.toml"
    p.write_text(text + extra)
    return p


@pytest.mark.parametrize("case", ["bare-span-enough", "all-rules-infeasible",
                                  "zero-objective", "one-design-front"])
def test_legitimate_edge_cases_render(tmp_path, case):
    """Nothing crashes on a legitimate result (issue 13's list), and the box says what to do."""
    edits = {
        # generous limit, the bare span a candidate, TB 273 only reported: no damper needed
        "bare-span-enough": ([("dampers_per_end = 1", "dampers_per_end = [0, 1]"),
                              ('minimise = ["max_clamp_strain_low_microstrain", '
                               '"max_clamp_strain_high_microstrain"]',
                               'minimise = ["damper_count", "max_clamp_strain_microstrain"]'),
                              ("max_clamp_strain_microstrain = 200.0",
                               "max_clamp_strain_microstrain = 5000.0")],
                             '\n[decision]\ntb273 = "report"\n',
                             "Recommendation: no damper Warning: CIGRE TB 273 says this span "
                             "needs dampers"),
        "all-rules-infeasible": ([("max_clamp_strain_microstrain = 200.0",
                                   "max_clamp_strain_microstrain = 1.0")], "",
                                 "No layout found meets every limit"),
        # the bare span dissipates nothing: a zero objective beside the rules
        "zero-objective": ([("dampers_per_end = 1", "dampers_per_end = [0, 1]"),
                            ('minimise = ["max_clamp_strain_low_microstrain", '
                             '"max_clamp_strain_high_microstrain"]',
                             'minimise = ["max_damper_power_w", "max_clamp_strain_microstrain"]'),
                            ("max_clamp_strain_microstrain = 200.0",
                             "max_clamp_strain_microstrain = 5000.0")],
                           '\n[decision]\ntb273 = "report"\n', "Recommendation:"),
        "one-design-front": ([('algorithm = "nsga2"', 'algorithm = "slsqp"\nobjective = '
                               '"max_clamp_strain_microstrain"\nstarts = 1\nmaxiter = 5'),
                              ('minimise = ["max_clamp_strain_low_microstrain", '
                               '"max_clamp_strain_high_microstrain"]',
                               'minimise = ["max_clamp_strain_microstrain"]')], "",
                             "Recommendation: 1 damper per end"),
    }
    edit, extra, expect = edits[case]
    prob = _problem(tmp_path, case, edit, extra=extra)
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{prob}"\n')
    out = tmp_path / "run"
    m = run_sweep(load_sweep(sweep), out, tmp_path)
    assert m["cases_done"] == 1, load_records_error(out)
    dom, text = _rendered_text(write_report(out), tmp_path)
    assert expect in text and not REPRS.search(text), (expect, REPRS.search(text))
    if case == "bare-span-enough":  # TB 273 needs dampers: a warning box, not a green one
        assert 'class="reco warn"' in dom


def load_records_error(out):
    from sbopt.run.sweep import load_records

    return [r.get("error") for r in load_records(out).values()]
