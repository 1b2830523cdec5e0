"""HTML report: self-contained, and it renders in a real headless browser (issue 4)."""

import os
import re
import shutil
import subprocess

import pytest

from sbopt.cli.main import main
from sbopt.io.sweep_file import load_sweep
from sbopt.report.html import write_report
from sbopt.run.sweep import run_sweep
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
    assert len(imgs) == 1 + 2 * 3 and all(s.startswith("data:image/png;base64,") for s in imgs)
    assert "Sweep summary" in text and "best rule" in text and "microstrain" in text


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
    assert "<h1>sbopt sweep" in dom.stdout and dom.stdout.count("<img") == 7
    shot = tmp_path / "shot.png"
    subprocess.run(args + ["--window-size=1200,1600", f"--screenshot={shot}", path.as_uri()],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 20000
