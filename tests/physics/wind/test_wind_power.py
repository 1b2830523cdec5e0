"""Wind power input curves (domain notes; IEC 61897 Annex C check values; EPRI tables)."""

import math

import numpy as np
import pytest

from sbopt.physics.wind.wind_power import CURVES, TabulatedCurve, curve


def test_iec_61897_check_values():
    """Domain notes: 0.00603 at Y_pp/D = 0.01 and 0.371 at 0.1 (A/D = 0.005, 0.05)."""
    iec = CURVES["iec-61897"]
    assert iec.reduced(0.005) == pytest.approx(0.00603, rel=2e-3)
    assert iec.reduced(0.05) == pytest.approx(0.371, rel=2e-3)


@pytest.mark.parametrize("name", [n for n, c in CURVES.items() if isinstance(c, TabulatedCurve)])
def test_tabulated_curves_pass_through_their_points_and_are_log_linear(name):
    c = CURVES[name]
    a, p = np.array(c.points).T
    assert np.allclose(c.reduced(a), p, rtol=1e-12)
    mid = np.sqrt(a[0] * a[1])  # geometric midpoint: geometric mean of the two powers
    assert c.reduced(mid) == pytest.approx(np.sqrt(p[0] * p[1]), rel=1e-12)
    assert c.reduced(2 * a[-1]) < p[-1]  # falls beyond the table


def test_cigre_polynomial_and_turbulence_reduction():
    c = CURVES["cigre"]
    r = 0.3
    assert c.reduced(r) == pytest.approx(-99.73 * r**3 + 101.62 * r**2 + 0.1627 * r + 0.2256)
    turbulent = curve("cigre", turbulence_intensity=0.09)
    assert turbulent.reduced(r) == pytest.approx(c.reduced(r) / np.sqrt(2))
    with pytest.raises(ValueError):
        curve("pon-1989", turbulence_intensity=0.1)
    with pytest.raises(ValueError, match="known"):
        curve("nonesuch")


def test_power_scales_as_length_f3_d4():
    c = CURVES["diana-falco-1971"]
    p = c.power_w(0.003, 20.0, 0.03, 2.0)
    assert c.power_w(0.006, 20.0, 0.06, 2.0) == pytest.approx(p * 16)  # same A/D, D^4
    assert c.power_w(0.003, 40.0, 0.03, 3.0) == pytest.approx(p * 8 * 1.5)


def test_each_fit_stops_where_it_stops_being_data():
    """Issue 29 section 3: the CIGRE cubic -99.73 r^3 + 101.62 r^2 + 0.1627 r + 0.2256 peaks
    where its derivative 0.1627 + 203.24 r - 299.19 r^2 vanishes (r = 0.680, by the quadratic
    formula written out here) and falls beyond it; the IEC 61897 polynomial peaks at Y_pp/D =
    0.533 (A/D 0.267, a scan of its z(X)): each valid range ends there."""
    r_peak = (203.24 + math.sqrt(203.24**2 + 4 * 299.19 * 0.1627)) / (2 * 299.19)
    assert r_peak == pytest.approx(0.6801, abs=1e-4)
    for name in ("cigre", "cigre-zero-intercept"):
        assert CURVES[name].valid_range[1] == pytest.approx(r_peak, abs=1e-3)
        assert CURVES[name].reduced(0.9) < CURVES[name].reduced(0.68)  # falls beyond
    a = [-0.491949, -11.8029, -43.5532, -78.5876, -86.1199, -58.1808, -23.6082, -5.26705,
         -0.495885]
    x = np.linspace(-2.0, 0.3, 200_001)
    z = sum(c * x**i for i, c in enumerate(a))
    ypp_peak = 10 ** x[np.argmax(z)]
    assert ypp_peak == pytest.approx(0.533, abs=2e-3)
    assert CURVES["iec-61897"].valid_range[1] == pytest.approx(ypp_peak / 2, rel=0.01)


# --- issue 35: the curves' points written out from the literature, not read from the module -

EPRI_TABLES = {  # EPRI Reference Book (2009) Tables A2.1-1/2: (A/D, reduced power)
    "diana-falco-1971": [(.03, .23), (.06, .70), (.10, 1.8), (.20, 5.0), (.30, 9.0), (.40, 14),
                         (.50, 18), (.60, 20), (.70, 21), (.80, 20)],
    "rawlins-1983": [(.03, .18), (.06, .60), (.10, 1.6), (.20, 4.0), (.30, 6.5), (.40, 9.0),
                     (.50, 10.1), (.60, 10.7), (.70, 10.8)],
    "brika-laneville-1995": [(.01, .03), (.03, .17), (.06, .49), (.10, 1.1), (.20, 3.2),
                             (.30, 5.5), (.40, 6.0)],
    "carroll-1936": [(.03, .11), (.06, .40), (.10, .85)],
    "pon-1989": [(.01, .04), (.03, .20), (.06, .60), (.10, 1.5), (.20, 3.0), (.30, 4.5)],
}


@pytest.mark.parametrize("name", sorted(EPRI_TABLES))
def test_every_tabulated_curve_is_its_published_table(name):
    a, p = np.array(EPRI_TABLES[name]).T
    assert np.allclose(CURVES[name].reduced(a), p, rtol=1e-12)


def test_the_polynomial_curves_are_their_published_coefficients():
    """CIGRE (Foti & Martinelli 2018): 0.2256 + 0.1627 r + 101.62 r^2 - 99.73 r^3; IEC 61897
    Annex C: z = sum a_n X^n, X = log10(Y_pp/D), P = 10^z."""
    r = np.array([0.05, 0.2, 0.5])
    assert np.allclose(CURVES["cigre"].reduced(r),
                       0.2256 + 0.1627 * r + 101.62 * r**2 - 99.73 * r**3, rtol=1e-12)
    a = [-0.491949, -11.8029, -43.5532, -78.5876, -86.1199, -58.1808, -23.6082, -5.26705,
         -0.495885]
    x = np.log10(2 * r)
    assert np.allclose(CURVES["iec-61897"].reduced(r),
                       10 ** sum(c * x**n for n, c in enumerate(a)), rtol=1e-12)


@pytest.mark.parametrize("iu, factor", [(0.11, 0.63324), (0.25, 0.33872)])
def test_the_turbulence_reduction_at_two_intensities(iu, factor):
    """1/sqrt(1 + (Iu/0.09)^2) by hand: at Iu = 0.09 a square law and a linear one agree
    ((Iu/0.09)^2 = Iu/0.09), so the test needs other intensities (issue 35)."""
    from sbopt.physics.wind.wind_power import turbulence_reduction

    assert turbulence_reduction(iu) == pytest.approx(factor, abs=1e-5)
    r = 0.3
    assert curve("cigre", turbulence_intensity=iu).reduced(r) == pytest.approx(
        factor * CURVES["cigre"].reduced(r), rel=1e-4)


def test_power_by_hand_and_the_tabulated_curves_beyond_their_tables():
    """P = L f^3 D^4 x reduced(A/D) (W), by hand for the cigre polynomial at r = 0.3; a
    tabulated curve below its first point continues its first log-log segment, above its last
    falls as (A/D)^-2 (Rawlins 1983: 0.03 -> 0.18, 0.06 -> 0.60, ..., 0.70 -> 10.8)."""
    import math

    r, f, d, length = 0.3, 20.0, 0.028, 100.0
    poly = 0.2256 + 0.1627 * r + 101.62 * r**2 - 99.73 * r**3
    assert float(CURVES["cigre"].power_w(r * d, f, d, length)) == pytest.approx(
        length * f**3 * d**4 * poly, rel=1e-12)
    assert float(CURVES["cigre"].power_w(r * d, f, d)) == pytest.approx(
        f**3 * d**4 * poly, rel=1e-12)  # per metre by default
    raw = CURVES["rawlins-1983"]
    slope0 = math.log(0.60 / 0.18) / math.log(0.06 / 0.03)
    for x in (0.015, 0.001):
        assert float(raw.reduced(x)) == pytest.approx(0.18 * (x / 0.03) ** slope0, rel=1e-12)
    for x in (0.8, 1.5):
        assert float(raw.reduced(x)) == pytest.approx(10.8 * (x / 0.70) ** -2, rel=1e-12)
    assert float(raw.reduced(0.03)) == pytest.approx(0.18, rel=1e-12)
    assert float(raw.reduced(0.70)) == pytest.approx(10.8, rel=1e-12)
    assert float(raw.power_w(0.8 * d, f, d, length)) == pytest.approx(
        length * f**3 * d**4 * 10.8 * (0.8 / 0.7) ** -2, rel=1e-12)


def test_curve_lookup_and_its_errors():
    from sbopt.physics.wind.wind_power import curve

    assert curve("cigre", 0.11).turbulence_intensity == 0.11
    assert curve("cigre") is CURVES["cigre"]
    with pytest.raises(ValueError, match=r"^unknown wind power curve 'cigr'; known: cigre, "
                                         r"cigre-zero-intercept, iec-61897, diana-falco-1971, "
                                         r"rawlins-1983, brika-laneville-1995, carroll-1936, "
                                         r"pon-1989$"):
        curve("cigr")
    with pytest.raises(ValueError, match=r"^a turbulence intensity applies to the CIGRE curve "
                                         r"only$"):
        curve("rawlins-1983", 0.11)


def test_tabulated_curves_interpolate_log_log_inside_every_segment():
    """Between two tabulated points the reduced power is the log-log interpolation: at their
    geometric mean amplitude it is the geometric mean of their powers (the first and the last
    segment too, where the extrapolations begin)."""
    import math

    from sbopt.physics.wind.wind_power import CURVES, TabulatedCurve

    tabulated = [c for c in CURVES.values() if isinstance(c, TabulatedCurve)]
    assert tabulated
    for c in tabulated:
        pts = c.points
        for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:]):
            got = float(c.reduced(math.sqrt(x0 * x1)))
            assert got == pytest.approx(math.sqrt(y0 * y1), rel=1e-12), (c.name, x0)
