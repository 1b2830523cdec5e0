"""Safe border line, Weibull wind and Miner's rule (domain notes)."""

import numpy as np
import pytest

from sbopt.physics.fatigue import cycles_to_failure, weibull_fraction, yearly_damage


def test_safe_border_line_constants_and_knee():
    """Multi-layer ACSR 450 N^-0.2 to 1.56e7 cycles, then 263 N^-0.17 (MPa)."""
    n = 1e6
    assert cycles_to_failure(450 * n**-0.2) == pytest.approx(n, rel=1e-9)
    n = 1e9
    assert cycles_to_failure(263 * n**-0.17) == pytest.approx(n, rel=1e-9)
    assert cycles_to_failure(730 * 1e5**-0.2, "single-layer") == pytest.approx(1e5, rel=1e-9)
    s = np.geomspace(3, 60, 200)
    assert np.all(np.diff(cycles_to_failure(s)) <= 0)


def test_weibull_fractions_sum_to_one():
    edges = np.linspace(0, 60, 601)
    assert weibull_fraction(edges[:-1], edges[1:], 2.0, 4.0).sum() == pytest.approx(1.0)


def test_miner_damage_counts_cycles():
    """One frequency bin: damage = f * seconds in the bin / N(sigma)."""
    f = np.array([20.0, 20.0])
    v = np.array([2.0, 3.0])
    stress = np.array([10.0, 10.0])
    dmg = yearly_damage(f, stress, v, 2.0, 4.0, time_fraction=0.5)
    hours = weibull_fraction(2.0, 3.0, 2.0, 4.0) * 8766 * 0.5
    assert dmg == pytest.approx(20 * 3600 * hours / cycles_to_failure(10.0))
