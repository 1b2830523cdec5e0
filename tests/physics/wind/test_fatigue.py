"""Safe border line, Weibull wind and Miner's rule (domain notes)."""

import numpy as np
import pytest

from sbopt.physics.wind.fatigue import cycles_to_failure, weibull_fraction, yearly_damage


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


def test_miner_damage_with_two_stresses_and_three_bins_by_hand():
    """Different stresses and frequencies in each bin (issue 35: equal stresses in both bins let
    a slip in the binning survive). Bins: [2, 2.5), [2.5, 3.5), [3.5, 4] m/s, each frequency its
    own; N from the safe border line written out (263 N^-0.17 beyond the knee)."""
    import math

    f = np.array([15.0, 25.0, 35.0])
    v = np.array([2.0, 3.0, 4.0])
    stress = np.array([8.0, 12.0, 9.0])  # MPa, all beyond the knee (< 263 * 1.56e7^-0.17)

    def cdf(x):
        return 1 - math.exp(-(x / 4.0) ** 2)

    def n(s):
        return (s / 263.0) ** (1 / -0.17)

    edges = [2.0, 2.5, 3.5, 4.0]
    hand = sum(fi * 3600 * (cdf(hi) - cdf(lo)) * 8766 / n(si)
               for fi, si, lo, hi in zip(f, stress, edges[:-1], edges[1:]))
    assert yearly_damage(f, stress, v, 2.0, 4.0) == pytest.approx(hand, rel=1e-12)


def test_small_stresses_and_rows_of_layouts_by_hand():
    """Below 1 MPa the line still follows 263 N^-0.17 (no floor at a realistic stress); rows of
    layouts ``(L, F)`` give one damage per row; the single-layer line reaches the damage."""
    assert cycles_to_failure(0.5) == pytest.approx((0.5 / 263.0) ** (1 / -0.17), rel=1e-12)
    assert cycles_to_failure(0.5, "single-layer") == pytest.approx(
        (0.5 / 430.0) ** (1 / -0.17), rel=1e-12)
    f = np.array([20.0, 30.0])
    v = np.array([2.0, 4.0])
    stress = np.array([[8.0, 9.0], [11.0, 5.0]])
    hours = [weibull_fraction(lo, hi, 2.0, 4.0) * 8766 for lo, hi in ((2, 3), (3, 4))]
    for layers, a2 in (("multi-layer", 263.0), ("single-layer", 430.0)):
        dmg = yearly_damage(f, stress, v, 2.0, 4.0, layers=layers)
        assert dmg.shape == (2,)
        for row in range(2):
            hand = sum(fi * 3600 * h / (s / a2) ** (1 / -0.17)
                       for fi, h, s in zip(f, hours, stress[row]))
            assert dmg[row] == pytest.approx(hand, rel=1e-12)
