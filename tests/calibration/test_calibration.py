"""Calibration recovers the known constants of the synthetic example data (issue 5)."""

import numpy as np
import pandas as pd
import pytest

from sbopt.calibration.damper import fit_damper
from sbopt.calibration.self_damping import fit_self_damping
from sbopt.io.span_file import load_span
from tests.conftest import PROBLEMS

POWER_LAW = {"k": 4.0e7, "l": 2.44, "m": 5.63, "n": 2.76}  # scripts/make_calibration_examples


def test_power_law_fit_recovers_the_generating_law():
    d = pd.read_csv(PROBLEMS / "calibration-self-damping-synthetic.csv", comment="#")
    fit = fit_self_damping("power-law", d.frequency_hz, d.amplitude_m, d.tension_n,
                           d.power_w_per_m)
    for k, v in POWER_LAW.items():
        lo, hi = fit.intervals[k]
        assert lo <= v <= hi, k
    assert fit.residual_log10_rms == pytest.approx(0.05 / np.log(10), rel=0.2)


def test_eq_2_8_fit_recovers_the_thesis_exponents():
    d = pd.read_csv(PROBLEMS / "calibration-eq28-synthetic.csv", comment="#")
    fit = fit_self_damping("eq-2.8", d.frequency_hz, d.amplitude_pp_over_d, d.tension_n,
                           d.damping_ratio)
    for k, v in {"alpha": 1.406, "beta": 0.298, "gamma": 1.835, "c": 20760.0}.items():
        lo, hi = fit.intervals[k]
        assert lo <= v <= hi, k


def test_bounds_and_identifiability():
    f = np.array([10.0, 20, 30, 40, 50])
    y = np.array([1e-3, 2e-3, 3e-3, 4e-3, 5e-3])
    t = np.full(5, 27840.0)
    with pytest.raises(ValueError, match="one tension"):
        fit_self_damping("power-law", f, y, t, y**2 * f**5)
    fit = fit_self_damping("power-law", f, y, t, 1e9 * y**2 * f**9, fixed={"n": 2.0})
    assert "m" in fit.active_bounds and fit.constants["m"] == pytest.approx(7.0)
    assert fit.constants["n"] == 2.0


def test_damper_loss_factor_recovered():
    d = pd.read_csv(PROBLEMS / "calibration-damper-synthetic.csv", comment="#")
    damper = load_span(PROBLEMS / "thesis-test-span-27840N.toml").dampers[0]
    fit = fit_damper(damper, d.frequency_hz, d.power_w)
    assert fit.messenger_loss_factor == pytest.approx(0.12, rel=0.03)
    both = fit_damper(damper, d.frequency_hz, d.power_w, fit_stiffness=True)
    assert both.messenger_bending_stiffness_n_m2 == pytest.approx(31.8, rel=0.03)
