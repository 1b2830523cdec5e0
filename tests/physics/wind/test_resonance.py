"""Single-mode resonant amplitude (sbopt.physics.wind.resonance), held to the exact span model."""

import numpy as np
import pytest

from sbopt.io.span_file import load_span
from sbopt.physics.wind import resonance
from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping
from sbopt.physics.span_model.response import DistributedForce, PointForce, harmonic_response
from tests.conftest import PROBLEMS

SPAN = load_span(PROBLEMS / "thesis-366m-two-dampers.toml").with_dampers(())
LAW = ThesisSelfDamping()


def _mode_hz(n):
    """Pinned tensioned beam: f_n = n c / (2 L) sqrt(1 + EI/T (n pi / L)^2) (exact)."""
    c = SPAN.conductor
    k = n * np.pi / SPAN.length_m
    return k / (2 * np.pi) * np.sqrt((SPAN.tension_n + c.bending_stiffness_n_m2 * k**2)
                                     / c.mass_per_length_kg_m)


def _peak(force, n):
    """The largest antinode amplitude (m) of the bare span near mode n, by the exact span
    model with its own Eq 2.8 fixed point: a scan, then a finer scan around its maximum."""
    f0 = _mode_hz(n)
    f = np.linspace(f0 * (1 - 0.02), f0 * (1 + 0.02), 81)
    for _ in range(3):
        a = harmonic_response(SPAN, f, force, damping=LAW, tolerance=1e-12).antinode_amplitude_m
        i = int(np.argmax(a))
        f = np.linspace(f[max(i - 1, 0)], f[min(i + 1, f.size - 1)], 41)
    return f[20], float(a.max())


@pytest.mark.parametrize("n", [9, 25, 41, 81, 121])
def test_point_force_peak_matches_the_exact_span_model(n):
    """A mid-span point force (the thesis's 370.9 N of Section 5.3) on odd modes n of the
    bare 366 m Drake span with Eq 2.8, against the exact span model's resonant antinode
    amplitude: the balance zeta(A) A = P / (m L omega^2) is its limit for a standing wave
    (within 0.5 % while q = zeta n pi / 2, the waves' decay over half the span, is below
    0.12), and below it, within the estimate (1 + q^2)^(1 / (2 (1 + beta))) of the other
    modes' in-phase share added in quadrature, as the band's upper modes decay (q up to 1.7
    at 22 Hz): so the bandwidth it gives the grid never exceeds the bare span's own."""
    f, exact = _peak(PointForce(SPAN.length_m / 2, 370.9), n)
    got = resonance.resonant_amplitude_m(LAW, f, resonance.point_force_modal_force_n(370.9, f),
                                         SPAN.conductor, SPAN.tension_n, SPAN.length_m)
    q = LAW.damping_ratio(f, 2 * exact / SPAN.conductor.diameter_m, SPAN.tension_n) * n * np.pi / 2
    assert exact >= got
    assert exact / got <= (1 + q**2) ** (0.5 / (1 + LAW.beta))
    if q < 0.12:
        assert got == pytest.approx(exact, rel=0.005)


def test_uniform_load_modal_force_matches_the_exact_span_model():
    """A uniform load q on an odd mode n drives it with 2 q L / (n pi) (mode 25, 4.5 Hz,
    where the standing wave barely decays: within 0.5 %)."""
    f, exact = _peak(DistributedForce(1.5), 25)
    p = resonance.uniform_load_modal_force_n(1.5, f, SPAN.tension_n, SPAN.conductor,
                                             SPAN.length_m)
    got = resonance.resonant_amplitude_m(LAW, f, p, SPAN.conductor, SPAN.tension_n,
                                         SPAN.length_m)
    assert got == pytest.approx(exact, rel=0.005)


def test_power_law_balance_in_closed_form():
    """For zeta = K Y^beta (Y = 2A/D) the balance has A^(1 + beta) = P / (m L omega^2 K (2/D)^beta);
    a constant ratio gives A = P / (zeta m L omega^2)."""
    c = SPAN.conductor
    f = np.geomspace(5.0, 50.0, 7)
    k = LAW.damping_ratio(f, np.ones(f.shape), SPAN.tension_n)
    rhs = 370.9 / (c.mass_per_length_kg_m * SPAN.length_m * (2 * np.pi * f) ** 2)
    want = (rhs / (k * (2 / c.diameter_m) ** LAW.beta)) ** (1 / (1 + LAW.beta))
    got = resonance.resonant_amplitude_m(LAW, f, 370.9, c, SPAN.tension_n, SPAN.length_m)
    np.testing.assert_allclose(got, want, rtol=1e-12)
    got = resonance.resonant_amplitude_m(ConstantDamping(0.006), f, 370.9, c, SPAN.tension_n,
                                         SPAN.length_m)
    np.testing.assert_allclose(got, rhs / 0.006, rtol=1e-12)
    with pytest.raises(ValueError, match="positive"):
        resonance.resonant_amplitude_m(LAW, [-1.0], 1.0, c, SPAN.tension_n, SPAN.length_m)
