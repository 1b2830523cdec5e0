"""The sbopt command: output contracts, exit codes, nothing written on bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from sbopt.cli.main import main
from sbopt.io.span_file import load_span
from sbopt.physics.span_model.modes import natural_frequencies_hz
from tests.conftest import PROBLEMS

TEST_SPAN = str(PROBLEMS / "thesis-test-span-27840N.toml")


def test_modes_json_is_exactly_one_object(capsys):
    assert main(["modes", TEST_SPAN, "--count", "20", "--json"]) == 0
    out = capsys.readouterr().out
    obj = json.loads(out)
    assert list(obj) == ["frequencies_hz"]
    f = np.asarray(obj["frequencies_hz"])
    assert f.size == 20 and np.all(np.diff(f) > 0)
    assert np.allclose(f, natural_frequencies_hz(load_span(TEST_SPAN), count=20), rtol=1e-12)


def test_modes_up_to_a_limit_and_table(capsys):
    assert main(["modes", str(PROBLEMS / "thesis-366m-two-dampers.toml"), "--max-frequency", "62",
                 "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["frequencies_hz"]) == 304
    assert main(["modes", TEST_SPAN, "--count", "6"]) == 0
    out = capsys.readouterr().out
    assert "frequency_hz" in out and "damper_0_mass_share" in out and "2.394" in out


@pytest.mark.parametrize("fmt", ["csv", "json", "table"])
def test_response_formats(tmp_path, fmt):
    out = tmp_path / f"r.{fmt}"
    assert main(["response", TEST_SPAN, "--points", "25", "--force-amplitude", "20",
                 "--format", fmt, "--output", str(out)]) == 0
    text = out.read_text()
    if fmt == "json":
        obj = json.loads(text)
        assert len(obj["frequency_hz"]) == 25
        assert "messenger loss factor 0.1" in obj["assumptions"]["damper_0"]
        assert all(p > 0 for p in obj["damper_0_power_w"])
    elif fmt == "csv":
        rows = [r for r in text.splitlines() if not r.startswith("#")]
        assert rows[0].startswith("frequency_hz,wind_speed_m_s")
        assert len(rows) == 26
        assert "strain_x0_microstrain" in rows[0]
    else:
        assert "damper_0_power_w" in text


def test_response_with_self_damping_law(capsys):
    assert main(["response", TEST_SPAN, "--points", "10", "--damping", "thesis-eq-2.8",
                 "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert "Eq 2.8" in obj["assumptions"]["conductor_damping"]
    assert max(obj["damping_iterations"]) > 1


def test_bad_span_file_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(open(TEST_SPAN).read().replace("length = 27.25", "length = -27.25"))
    out = tmp_path / "out.json"
    assert main(["modes", str(bad), "--count", "3", "--json", "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert "span.length" in err and "> 0" in err
    assert not out.exists()
    assert main(["response", str(bad), "--output", str(out)]) == 2
    assert not out.exists()


def test_bad_options_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["modes", TEST_SPAN, "--count", "-3"])
    assert e.value.code == 2
    assert main(["modes", TEST_SPAN]) == 2
    assert "--count" in capsys.readouterr().err
    assert main(["response", TEST_SPAN, "--force-position", "99"]) == 2
    with pytest.raises(SystemExit) as e:
        main(["response", TEST_SPAN, "--damping", "lots"])
    assert e.value.code == 2


def test_console_entry_point_runs():
    proc = subprocess.run([sys.executable, "-m", "sbopt", "modes", TEST_SPAN, "--count", "2",
                           "--json"], capture_output=True, text=True, check=True)
    assert len(json.loads(proc.stdout)["frequencies_hz"]) == 2
    proc = subprocess.run([sys.executable, "-m", "sbopt", "modes", "/nonexistent.toml",
                           "--count", "2"], capture_output=True, text=True)
    assert proc.returncode == 2 and "cannot read" in proc.stderr


def test_mode_shapes_csv_and_distributed_response(tmp_path, capsys):
    import pandas as pd

    shapes = tmp_path / "shapes.csv"
    assert main(["modes", TEST_SPAN, "--count", "4", "--json", "--shapes", str(shapes)]) == 0
    t = pd.read_csv(shapes)
    assert set(t["part"]) == {"conductor", "damper_0_inboard", "damper_0_outboard"}
    assert sorted(t["mode"].unique()) == [1, 2, 3, 4]
    c = t[(t.part == "conductor") & (t["mode"] == 1)]
    assert c.displacement.iloc[0] == pytest.approx(0, abs=1e-12)  # pinned supports
    assert c.displacement.iloc[-1] == pytest.approx(0, abs=1e-12)
    assert c.displacement.abs().max() > 0.1  # mass-normalised: ~ sqrt(2 / (m L))
    capsys.readouterr()
    assert main(["response", TEST_SPAN, "--points", "6", "--distributed", "0.5", "--format",
                 "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert "uniform 0.5 N/m" in obj["assumptions"]["force"]
    assert len(obj["damper_0_inboard_displacement_m"]) == 6
    assert main(["response", TEST_SPAN, "--distributed", "-1"]) == 2


def test_response_columns_conventions_and_warnings(tmp_path, capsys):
    """Issue 10: Y_b and the outer-wire columns, the strain definition in the header, peak-to-
    peak on request, a clamped span, and an arm past a support as a warning (exit 0)."""
    assert main(["response", TEST_SPAN, "--points", "4", "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert {"yb_x0_pp_mm", "strain_poffenberger_swart_x0_microstrain",
            "strain_solid_beam_x0_microstrain"} <= set(obj)
    assert "outer-layer wire" in obj["assumptions"]["strain"]
    assert "zero-to-peak" in obj["assumptions"]["strain"]
    assert main(["response", TEST_SPAN, "--points", "4", "--format", "json",
                 "--peak-to-peak"]) == 0
    pp = json.loads(capsys.readouterr().out)
    assert np.allclose(pp["strain_x0_microstrain"], 2 * np.asarray(obj["strain_x0_microstrain"]))
    assert "PEAK-TO-PEAK" in pp["assumptions"]["strain"]
    text = open(TEST_SPAN).read()
    span = tmp_path / "span.toml"
    span.write_text(text.replace('supports = "pinned"', 'supports = "clamped"')
                    .replace("position = 0.94", "position = 0.1"))
    assert main(["response", str(span), "--points", "3", "--format", "json"]) == 0
    out = capsys.readouterr()
    assert "warning:" in out.err and "beyond the span" in out.err
    assert json.loads(out.out)["assumptions"]["supports"].startswith("clamped")
