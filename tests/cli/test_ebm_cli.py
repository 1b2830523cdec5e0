"""`sbopt ebm`, `sbopt damper-test`, `sbopt calibrate` (issue 5)."""

import json
import tomllib

import numpy as np
import pytest

from sbopt.cli.main import main
from sbopt.io.span_file import load_span
from sbopt.physics.wind.self_damping import NAMED_LAWS, PowerLawSelfDamping, self_damping_law
from sbopt.physics.wind.wind_power import CURVES
from tests.conftest import PROBLEMS


@pytest.mark.parametrize("span", ["thesis-test-span-27840N.toml",
                                  "thesis-366m-two-dampers.toml"])
def test_ebm_for_every_curve_and_law(span, capsys):
    """Issues 5 and 11: EBM amplitudes and strains for the test span and the 366 m span, for
    every wind power curve and damping law: one-way, two-way and exact coupled side by side."""
    assert main(["ebm", str(PROBLEMS / span), "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    n = len(CURVES) * (len(NAMED_LAWS) + 1) * 3  # the named laws and the span file's own
    assert len(obj["curve"]) == n
    assert set(obj["curve"]) == set(CURVES)
    assert set(obj["coupling"]) == {"one-way", "two-way", "coupled"}
    assert "coupled" in obj["assumptions"]["couplings"]
    strain = np.array(obj["max_clamp_strain_microstrain"])
    assert np.all(np.isfinite(strain)) and np.any(strain > 0)
    # no inf or NaN ratio: a missing ratio is null with the reason beside it
    for key in ("two_way", "coupled"):
        for ratio, note in zip(obj[f"{key}_over_one_way_strain"],
                               obj[f"{key}_over_one_way_note"]):
            assert (ratio is None) == note.startswith("n/a")
            assert ratio is None or np.isfinite(ratio)


def test_ebm_turbulence_from_terrain(tmp_path, capsys):
    """--turbulence terrain (the default): Iu from the span's TB 273 category, TB 273's typical
    value (0.35 for category 4) or by --turbulence-model en-1991-1-4 at --height (EN 1991-1-4
    Eq 4.7: 1 / ln(10 / 0.3) at 10 m in category 4); stated in the output, lowering the CIGRE
    curve's strain against smooth flow (--turbulence 0); bad uses exit 2."""
    text = (PROBLEMS / "thesis-test-span-27840N.toml").read_text()
    span = tmp_path / "span.toml"
    span.write_text(text.replace("[span]\n", "[span]\nterrain_category = 4\n", 1))
    base = ["ebm", str(span), "--curve", "cigre", "--law", "thesis-eq-2.8", "--coupling",
            "one-way", "--format", "json"]
    assert main([*base, "--turbulence", "0"]) == 0
    smooth = json.loads(capsys.readouterr().out)
    assert main(base) == 0
    rough = json.loads(capsys.readouterr().out)
    assert "category 4" in rough["assumptions"]["turbulence"]
    assert "Iu = 0.350" in rough["assumptions"]["turbulence"]
    assert "smooth flow" in smooth["assumptions"]["turbulence"]
    assert rough["max_clamp_strain_microstrain"][0] < smooth["max_clamp_strain_microstrain"][0]
    assert main([*base, "--turbulence", "0.35"]) == 0  # the same Iu by hand
    same = json.loads(capsys.readouterr().out)
    assert same["max_clamp_strain_microstrain"] == pytest.approx(
        rough["max_clamp_strain_microstrain"], rel=1e-12)
    assert main([*base, "--turbulence-model", "en-1991-1-4", "--height", "10"]) == 0
    en = json.loads(capsys.readouterr().out)
    assert main([*base, "--turbulence", str(1 / np.log(10 / 0.3))]) == 0
    assert json.loads(capsys.readouterr().out)["max_clamp_strain_microstrain"] == \
        pytest.approx(en["max_clamp_strain_microstrain"], rel=1e-12)
    for extra, msg in [(["--turbulence-model", "en-1991-1-4"], "--height"),
                       (["--height", "10"], "en-1991-1-4 only"),
                       (["--turbulence", "0.2", "--height", "10"], "only with"),
                       (["--turbulence", "15"], "fraction")]:
        assert main([*base, *extra]) == 2
        assert msg in capsys.readouterr().err
    plain = ["ebm", str(PROBLEMS / "thesis-test-span-27840N.toml"), "--curve", "cigre",
             "--law", "noiseux-1991", "--coupling", "one-way", "--format", "json"]
    assert main(plain) == 0  # no terrain category: 1, the most severe, assumed and said so
    assert "assumed" in json.loads(capsys.readouterr().out)["assumptions"]["turbulence"]


def test_ebm_runs_the_span_files_law_and_a_given_power_law(capsys):
    """--law span (the span file's [conductor_damping]) and --law power-law with --k in the
    units of --k-units; an implausible k exits 2 naming the damping ratio and the likely
    slip."""
    span = str(PROBLEMS / "thesis-366m-two-dampers.toml")  # constant zeta = 0.006
    base = ["ebm", span, "--curve", "cigre", "--coupling", "one-way", "--format", "json"]
    assert main([*base, "--law", "span"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["law"] == ["constant-zeta-0.006"]
    field = self_damping_law("noiseux-1991", load_span(span).conductor)
    assert main([*base, "--law", "noiseux-1991"]) == 0
    named = json.loads(capsys.readouterr().out)
    k_kn = field.k / 1000.0**2.76  # the same law with T in kN
    given = [*base, "--law", "power-law", "--k", repr(k_kn), "--l", "2.44", "--m", "5.63",
             "--n", "2.76"]
    assert main([*given, "--k-units", "kN"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["max_clamp_strain_microstrain"] == pytest.approx(
        named["max_clamp_strain_microstrain"], rel=1e-9)
    assert "converted" in obj["assumptions"]["self_damping power-law"]
    assert main(given) == 2  # k in kN read as SI: zeta ~ 1e-14
    err = capsys.readouterr().err
    assert "zeta =" in err and 'k_units = "kN" would give' in err
    assert main([*base, "--law", "power-law", "--k", "1"]) == 2
    assert main([*base, "--law", "noiseux-1991", "--k", "1"]) == 2


def test_ebm_detail_csv(tmp_path):
    out = tmp_path / "ebm.csv"
    assert main(["ebm", str(PROBLEMS / "thesis-test-span-27840N.toml"), "--curve", "cigre",
                 "--law", "noiseux-1991", "--detail", "--format", "csv", "--output",
                 str(out)]) == 0
    rows = [r for r in out.read_text().splitlines() if not r.startswith("#")]
    assert rows[0].startswith("curve,law,coupling,frequency_hz")
    assert len(rows) > 20
    assert main(["ebm", str(PROBLEMS / "thesis-test-span-27840N.toml"), "--curve",
                 "nonesuch"]) == 2


def test_damper_test_cli_with_plot(tmp_path, capsys):
    png = tmp_path / "d.png"
    assert main(["damper-test", str(PROBLEMS / "thesis-test-span-27840N.toml"), "--plot",
                 str(png), "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert len(obj["assumptions"]["resonances_hz"].split(",")) == 4
    assert png.stat().st_size > 1000
    assert main(["damper-test", str(PROBLEMS / "thesis-test-span-27840N.toml"),
                 "--damper", "3"]) == 2


def test_calibrate_self_damping_writes_a_file_a_span_can_name(tmp_path, capsys):
    out = tmp_path / "drake-damping.toml"
    assert main(["calibrate", "self-damping",
                 str(PROBLEMS / "calibration-self-damping-synthetic.csv"), "--out",
                 str(out)]) == 0
    table = tomllib.loads(out.read_text())["conductor_damping"]
    assert table["law"] == "power-law" and abs(table["l"] - 2.44) < 0.02
    span_text = (PROBLEMS / "thesis-test-span-27840N.toml").read_text()
    span_text = span_text.replace('law = "constant"\nratio = 0.006', f'file = "{out.name}"')
    span_file = tmp_path / "span.toml"
    span_file.write_text(span_text)
    law = load_span(span_file).conductor_damping
    assert isinstance(law, PowerLawSelfDamping) and law.k == pytest.approx(table["k"])
    capsys.readouterr()
    assert main(["response", str(span_file), "--points", "5", "--format", "json"]) == 0
    assert "calibrated" in json.loads(capsys.readouterr().out)["assumptions"]["conductor_damping"]


def test_calibrate_damper_and_errors(tmp_path, capsys):
    assert main(["calibrate", "damper", str(PROBLEMS / "calibration-damper-synthetic.csv"),
                 "--span", str(PROBLEMS / "thesis-test-span-27840N.toml")]) == 0
    text = capsys.readouterr().out
    eta = float(text.split("messenger_loss_factor = ")[1].split()[0])
    assert abs(eta - 0.12) < 0.004
    assert main(["calibrate", "damper", str(PROBLEMS / "calibration-damper-synthetic.csv")]) == 2
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,amplitude_m\n10,0.001\n")
    assert main(["calibrate", "self-damping", str(bad)]) == 2
    assert "missing column" in capsys.readouterr().err
