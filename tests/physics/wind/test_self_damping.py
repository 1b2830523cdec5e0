"""Self-damping laws: units pinned (a dimension test each), thesis Eq 2.8 equivalence, the field
calibration against CIGRE TB 273's undamped limit (checked by a closed-form balance written out
here, not by sbopt's energy balance), the scaling rule, unit slips."""

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping
from sbopt.physics.span_model.response import PointForce, harmonic_response
from sbopt.physics.wind.self_damping import (LAW_EXPONENTS, SelfDampingWarning, as_power_law,
                                             check_plausible, convert_k, field_calibration,
                                             field_k, implied_damping_ratio, power_law,
                                             self_damping_law, thesis_power_law,
                                             warn_if_laboratory_law)
from sbopt.physics.span_model.span import Span
from tests.conftest import DRAKE

ALL = ["thesis-eq-2.8", *LAW_EXPONENTS]

# The published exponents (l, m, n) of P/L = k y^l f^m / T^n, written out from the literature
# as the domain's summary gives them (Tompkins: l 2.3-2.6, m 5-6, n 1.9, sbopt takes the
# midpoints; Claren & Diana: n 1.5-3, midpoint) -- not read from the module.
PUBLISHED = {"tompkins-1956": (2.45, 5.5, 1.9), "claren-diana-1969": (2.0, 4.0, 2.25),
             "seppa-1971": (2.5, 5.75, 2.8), "moecks-schmidt-1989": (2.45, 5.38, 2.4),
             "kraus-hagedorn-1991": (2.47, 5.38, 2.80), "noiseux-1991": (2.44, 5.63, 2.76),
             "politecnico-milano-2000": (2.43, 5.5, 2.0)}

# The endurance level of the calibration: the CIGRE safe border line of multi-layer ACSR
# (263 N^-0.17 MPa beyond the knee, EPRI Orange Book p. 3-30) at 5e8 cycles, E = 69 GPa.
ENDURANCE = 263.0 * 5e8 ** -0.17 / 69e3 * 1e6  # microstrain zero-to-peak
G = 9.80665


def cigre(r, iu):
    """The CIGRE reduced power (Foti & Martinelli 2018) with the turbulence reduction,
    written out: W m^-1 Hz^-3 m^-4 at r = y/D zero-to-peak."""
    return (0.2256 + 0.1627 * r + 101.62 * r**2 - 99.73 * r**3) / math.sqrt(1 + (iu / 0.09) ** 2)


def closed_form_worst(conductor, k, hw_m, iu, exponents=(2.44, 5.63, 2.76), v_min=1.0):
    """Worst outer-wire clamp strain (microstrain) of a bare span by hand: the classical
    balance per unit length at the band's lowest Strouhal frequency f = 0.2 v / D,
    f^3 D^4 P(r) = k (rD)^l f^m / T^n, then eps = (d_a/2) alpha y sqrt(T/EI_min + 2 alpha^2)
    (the exact clamped boundary layer with EI_min) with the taut-beam wavenumber alpha."""
    l_, m_, n_ = exponents
    d, mass = conductor.diameter_m, conductor.mass_per_length_kg_m
    t = hw_m * mass * G
    f = 0.2 * v_min / d
    net = lambda r: f**3 * d**4 * cigre(r, iu) - k * (r * d) ** l_ * f**m_ / t**n_  # noqa
    r = 0.68 if net(0.68) > 0 else brentq(net, 1e-5, 0.68)  # at the curve's end: saturate
    w = 2 * math.pi * f
    a2 = 2 * mass * w**2 / (t + math.sqrt(t**2 + 4 * conductor.bending_stiffness_n_m2 * mass
                                          * w**2))
    eps = 0.5 * conductor.outer_wire_diameter_m * math.sqrt(a2) * r * d * math.sqrt(
        t / conductor.min_bending_stiffness_n_m2 + 2 * a2)
    return eps * 1e6, r


@pytest.mark.parametrize("name", ALL)
def test_dimensions_of_each_law(name):
    """The same physical state in other units (y/D instead of m, kN instead of N) with k
    converted gives the same W/m; and the exponents act on y, f and T as published."""
    law = self_damping_law(name, DRAKE)
    y, f, t = 0.004, 23.0, 30000.0
    p = law.power_per_length_w_m(y, f, t)
    k2 = convert_k(law.k, law.l, law.n, DRAKE.diameter_m, to_y_over_d=True, to_kilonewton=True)
    assert k2 * (y / DRAKE.diameter_m) ** law.l * f**law.m / (t / 1000) ** law.n == \
        pytest.approx(p, rel=1e-12)
    assert law.power_per_length_w_m(2 * y, f, t) == pytest.approx(p * 2**law.l)
    assert law.power_per_length_w_m(y, 2 * f, t) == pytest.approx(p * 2**law.m)
    assert law.power_per_length_w_m(y, f, 2 * t) == pytest.approx(p * 2**-law.n)
    if name != "thesis-eq-2.8":
        assert (law.l, law.m, law.n) == PUBLISHED[name]


def test_published_exponents_written_out():
    assert {k: v[:3] for k, v in LAW_EXPONENTS.items()} == PUBLISHED


def test_thesis_eq_2_8_as_a_power_law():
    """zeta = P/L / (4 pi^3 m f^3 y^2) recovers Eq 2.8 exactly (thesis Eq 2.6 definition)."""
    law = thesis_power_law(DRAKE)
    f, ypp, t = np.array([10.0, 30.0]), np.array([0.05, 0.4]), 27840.0
    assert np.allclose(law.damping_ratio(f, ypp, t), ThesisSelfDamping().damping_ratio(f, ypp, t),
                       rtol=1e-12)
    assert (law.l, law.m, law.n) == pytest.approx((2.298, 4.406, 1.835))


def test_constant_ratio_is_an_exact_power_law_and_gives_the_same_response():
    law = as_power_law(ConstantDamping(0.004), DRAKE)
    assert (law.l, law.m, law.n) == (2.0, 3.0, 0.0)
    span = Span(DRAKE, 27.25, 27840.0)
    f = np.linspace(8, 40, 9)
    a = harmonic_response(span, f, PointForce(9.0, 5.0), damping=ConstantDamping(0.004))
    b = harmonic_response(span, f, PointForce(9.0, 5.0), damping=law)
    assert np.allclose(a.nodal, b.nodal, rtol=1e-6)


@pytest.mark.parametrize("name", list(LAW_EXPONENTS))
def test_field_k_puts_the_bare_reference_span_at_the_endurance_level(name):
    """The shipped k of each law, checked by the closed-form balance above (not by sbopt's
    EBM): the bare 400 m Drake span at TB 273's undamped limit (H/w = 1000 m, terrain
    category 1: Iu = 0.11) reaches the safe border line's 5e8-cycle level within 1 % (the
    placement's coupled balance takes the worst resonant root, a little above the classical
    one at the band's lowest frequency: 0.3 % for Noiseux's law)."""
    law = self_damping_law(name, DRAKE)
    eps, _ = closed_form_worst(DRAKE, law.k, 1000.0, 0.11, PUBLISHED[name])
    assert eps == pytest.approx(ENDURANCE, rel=0.01)
    assert "TB 273" in law.describe() and "400 m" in law.k_note


def test_field_k_is_far_below_the_laboratory_level():
    """The laboratory law dissipates about 25x the field default at the calibration point
    (y = 0.24 D, 7.1 Hz, H/w = 1000 m): the rig's losses of a 27.25 m span."""
    field = self_damping_law("noiseux-1991", DRAKE)
    lab = thesis_power_law(DRAKE)
    y, f, t = 0.24 * DRAKE.diameter_m, 0.2 / DRAKE.diameter_m, 1000.0 * 1.628 * G
    ratio = lab.power_per_length_w_m(y, f, t) / field.power_per_length_w_m(y, f, t)
    assert 15 < ratio < 40


def test_scaling_rule_by_hand_and_conductor_independent_limit():
    """k of another conductor by the rule written out here, k_ref (D/D_ref)^(1+m-l)
    (m/m_ref)^n (sigma/sigma_ref)^(l-s) with sigma = d_a sqrt(m/EI_min) and s the CIGRE
    curve's log slope at the calibration amplitude (computed here from the polynomial); then
    the closed-form balance puts ASTM B232 Penguin (4/0 6/1) and Falcon (1590 54/19) at the
    endurance level at H/w within 3 % of 1000 m, as TB 273 says (one limit for all)."""
    from sbopt.io.span_file import parse_span

    cal = field_calibration("noiseux-1991")
    _, r_cal = closed_form_worst(DRAKE, cal.k_reference, 1000.0, 0.11)
    h = 1e-5
    s = (math.log(cigre(r_cal * (1 + h), 0.11)) - math.log(cigre(r_cal * (1 - h), 0.11))) / (
        math.log1p(h) - math.log1p(-h))
    assert s == pytest.approx(cal.curve_log_slope, rel=2e-3)

    def sigma(c):
        return c.outer_wire_diameter_m * math.sqrt(c.mass_per_length_kg_m
                                                   / c.min_bending_stiffness_n_m2)

    for name in ("penguin", "falcon"):
        c = parse_span({"conductor": {"catalogue": name},
                        "span": {"length": 400.0, "tension": 20000.0}}).conductor
        k_hand = cal.k_reference * (c.diameter_m / DRAKE.diameter_m) ** (1 + 5.63 - 2.44) * (
            c.mass_per_length_kg_m / DRAKE.mass_per_length_kg_m) ** 2.76 * (
            sigma(c) / sigma(DRAKE)) ** (2.44 - s)
        k, note = field_k(cal, c)
        assert k == pytest.approx(k_hand, rel=1e-3)
        assert "scaled from Drake" in note
        hw = brentq(lambda hw: closed_form_worst(c, k, hw, 0.11)[0] - ENDURANCE, 500, 3000)
        assert hw == pytest.approx(1000.0, rel=0.03)


def test_terrain_steps_reproduce_tb273_undamped_limits():
    """With TB 273's typical intensities (0.11 / 0.18 / 0.25 / 0.35) the closed-form bare-span
    balance reaches the endurance level at H/w within 5 % of TB 273's 1000 / 1125 / 1225 /
    1425 m (EN 1991-1-4 at 15 m, 0.117 / 0.137 / 0.175 / 0.256, would put category 4 about
    11 % low)."""
    k = self_damping_law("noiseux-1991", DRAKE).k
    for iu, limit in ((0.11, 1000.0), (0.18, 1125.0), (0.25, 1225.0), (0.35, 1425.0)):
        hw = brentq(lambda hw: closed_form_worst(DRAKE, k, hw, iu)[0] - ENDURANCE, 500, 3000)
        assert hw == pytest.approx(limit, rel=0.05)


def test_laboratory_law_warns_on_a_line_span_and_eq_2_8_off_drake():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_if_laboratory_law(ThesisSelfDamping(), 27.25)  # the laboratory span itself
        warn_if_laboratory_law(self_damping_law("noiseux-1991", DRAKE), 366.0)
        law = self_damping_law("noiseux-1991", DRAKE)
    with pytest.warns(SelfDampingWarning, match="noiseux-1991"):
        warn_if_laboratory_law(thesis_power_law(DRAKE), 366.0)
    with pytest.warns(SelfDampingWarning, match="laboratory"):
        warn_if_laboratory_law(ThesisSelfDamping(), 61.0)
    assert f"k = {law.k:.4g} W m^-1 m^-2.44 Hz^-5.63 N^2.76" in law.describe()
    other = dataclasses.replace(DRAKE, diameter_m=0.0216, mass_per_length_kg_m=0.975)
    with pytest.warns(SelfDampingWarning, match="measured on Drake"):
        self_damping_law("thesis-eq-2.8", other)
    with warnings.catch_warnings():  # a field law scales to any conductor: no warning
        warnings.simplefilter("error")
        self_damping_law("noiseux-1991", other)


def test_implied_damping_ratio_by_hand():
    """zeta = (P/L) / (4 pi^3 m f^3 y^2) at 20 Hz, y = 0.1 D, T = 20 % RTS."""
    law = self_damping_law("noiseux-1991", DRAKE)
    y, f, t = 0.1 * DRAKE.diameter_m, 20.0, 0.2 * DRAKE.rated_tensile_strength_n
    p = law.k * y**2.44 * f**5.63 / t**2.76
    assert implied_damping_ratio(law, DRAKE) == pytest.approx(
        p / (4 * math.pi**3 * 1.628 * f**3 * y**2), rel=1e-12)


def test_k_units_convert_and_a_unit_slip_is_refused_with_the_ratio():
    field = self_damping_law("noiseux-1991", DRAKE)
    l_, m_, n_ = PUBLISHED["noiseux-1991"]
    k_kn = field.k / 1000.0**n_  # T in kN: T^-n = T_kN^-n 1000^-n
    k_yd = field.k * DRAKE.diameter_m**l_  # y as y/D
    assert power_law(k_kn, l_, m_, n_, DRAKE, "kN").k == pytest.approx(field.k, rel=1e-12)
    assert power_law(k_yd, l_, m_, n_, DRAKE, "y/D").k == pytest.approx(field.k, rel=1e-12)
    assert power_law(k_yd / 1000.0**n_, l_, m_, n_, DRAKE, "y/D, kN").k == pytest.approx(
        field.k, rel=1e-12)
    # the SI value typed where kN was meant: zeta far out of range, the hint names "SI"
    with pytest.raises(ValueError, match=r'zeta = .*outside the plausible 1e-05-0\.05.*'
                                         r'k_units = "SI" would give'):
        power_law(field.k, l_, m_, n_, DRAKE, "kN")
    with pytest.raises(ValueError, match="k_units must be one of"):
        power_law(field.k, l_, m_, n_, DRAKE, "kn")
    check_plausible(field, DRAKE)  # the shipped default is plausible


def test_every_law_says_what_it_is_and_where_its_k_comes_from():
    """What an output prints about the law, written out from the calibration record
    (sbopt/catalogues/self_damping.toml: the bare 400 m Drake span at H/w = 1000 m, terrain
    category 1, Iu = 0.11, cigre curve, coupled EBM, 1-7 m/s, 126.6 microstrain) and the
    scaling rule's exponents (D: 1 + m - l, m: n, sigma: l - s with the curve's log slope s)."""
    from tests.conftest import DRAKE_STRANDED, DRAKE_UNSTRANDED

    law = self_damping_law("noiseux-1991", DRAKE_UNSTRANDED)
    s = 1.6074558947662685
    conditions = (
        "calibrated to CIGRE TB 273's undamped limit: the bare 400 m Drake span at H/w = 1000 "
        "m, terrain category 1 (Iu = 0.11), cigre curve, coupled EBM, 1-7 m/s, reaches 126.6 "
        "microstrain zero-to-peak (outer wire, the CIGRE safe border line of multi-layer ACSR, "
        "263 N^-0.17 MPa, at 5e8 cycles, E = 69 GPa)")
    rule = f"scaled from Drake by (D/D_ref)^{1 + 5.63 - 2.44:.3g} (m/m_ref)^2.76"
    assert law.name == "noiseux-1991" and law.citation == "Noiseux 1991"
    assert law.k_note == (f"{conditions}; {rule} (no stranding data: the factor "
                          f"(sigma/sigma_ref)^{2.44 - s:.3g} is left out)")
    assert law.describe() == (
        f"noiseux-1991: P/L = k y^2.44 f^5.63 / T^2.76 (W/m; y m zero-to-peak, f Hz, T N), "
        f"k = {law.k:.4g} W m^-1 m^-2.44 Hz^-5.63 N^2.76; Noiseux 1991; k {law.k_note}")
    stranded = self_damping_law("noiseux-1991", DRAKE_STRANDED)
    assert stranded.k_note == (f"{conditions}; {rule} (sigma/sigma_ref)^{2.44 - s:.3g}, "
                               "sigma = d_a sqrt(m/EI_min)")
    assert stranded.k == pytest.approx(law.k, rel=1e-9)  # Drake is the reference
    thesis = self_damping_law("thesis-eq-2.8", DRAKE)
    assert (thesis.name, thesis.citation, thesis.k_note) == (
        "thesis-eq-2.8", "thesis Eq 2.8 (Drake, 10-40 % RTS, measured on a 27.25 m laboratory "
        "span)", "from the regression constant C (a laboratory level)")
    const = as_power_law(ConstantDamping(0.002), DRAKE)
    assert (const.name, const.citation, const.k_note) == (
        "constant-zeta-0.002", "constant damping ratio", "exact for a constant ratio")
    given = power_law(law.k / 1000.0**2.76, 2.44, 5.63, 2.76, DRAKE, "kN", name="mine",
                      citation="my rig")
    assert (given.name, given.citation) == ("mine", "my rig")
    assert given.k_note == f'given (as {law.k / 1000.0**2.76:.4g} with k_units = "kN", converted)'
    assert power_law(law.k, 2.44, 5.63, 2.76, DRAKE).k_note == "given"
    assert power_law(law.k, 2.44, 5.63, 2.76, DRAKE).name == "power-law"
    with pytest.raises(ValueError, match=r"^unknown self-damping law 'noiseux'; known: "
                                         r"thesis-eq-2\.8, tompkins-1956, claren-diana-1969, "
                                         r"seppa-1971, moecks-schmidt-1989, "
                                         r"kraus-hagedorn-1991, noiseux-1991, "
                                         r"politecnico-milano-2000$"):
        self_damping_law("noiseux", DRAKE)
    with pytest.raises(ValueError, match=r"^k_units must be one of 'SI', 'y/D', 'kN', "
                                         r"'y/D, kN', got 'kn'$"):
        power_law(law.k, 2.44, 5.63, 2.76, DRAKE, "kn")


def test_warnings_name_the_conductor_and_the_span():
    """The thesis law off Drake (more than 2 % in D or m) names both conductors and the way
    out; on a line span it names the span. Within 2 % of Drake it stays quiet."""
    other = dataclasses.replace(DRAKE, diameter_m=0.0216, mass_per_length_kg_m=0.975)
    with pytest.warns(SelfDampingWarning) as rec:
        self_damping_law("thesis-eq-2.8", other)
    assert str(rec[0].message) == (
        "the thesis's self-damping law (Eq 2.8) was measured on Drake (D = 28.14 mm, 1.628 "
        "kg/m), but this conductor has D = 21.60 mm, 0.975 kg/m: use the field default (law = "
        "\"noiseux-1991\", scaled to any conductor) or calibrate k with `sbopt calibrate "
        "self-damping`")
    for near in (dataclasses.replace(DRAKE, diameter_m=0.028143 * 1.019),
                 dataclasses.replace(DRAKE, mass_per_length_kg_m=1.628 * 0.981)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            self_damping_law("thesis-eq-2.8", near)
    for off in (dataclasses.replace(DRAKE, diameter_m=0.028143 * 1.021),
                dataclasses.replace(DRAKE, mass_per_length_kg_m=1.628 * 0.979)):
        with pytest.warns(SelfDampingWarning, match="measured on Drake"):
            self_damping_law("thesis-eq-2.8", off)
    with pytest.warns(SelfDampingWarning) as rec:
        warn_if_laboratory_law(ThesisSelfDamping(), 366.0)
    assert str(rec[0].message) == (
        "the thesis's self-damping law (Eq 2.8) was measured on a 27.25 m laboratory span, "
        "where the rig's losses count as conductor damping; on this 366 m span it overstates "
        "the self-damping about 25x and dampers hardly matter: use the field default (law = "
        "\"noiseux-1991\", k calibrated to CIGRE TB 273's undamped limit)")


def test_a_unit_slip_message_in_full():
    """The SI k typed with k_units = "kN": zeta at 20 Hz, y = 0.1 D, 20 % RTS, and the one
    unit system that would make it plausible; a k no unit system rescues says so. A ratio at
    either end of the plausible range is accepted."""
    field = self_damping_law("noiseux-1991", DRAKE)
    l_, m_, n_ = PUBLISHED["noiseux-1991"]
    t = 0.2 * DRAKE.rated_tensile_strength_n
    y, f = 0.1 * DRAKE.diameter_m, 20.0

    def zeta(k):
        return k * y**l_ * f**m_ / t**n_ / (4 * math.pi**3 * 1.628 * f**3 * y**2)

    k_si_from_kn = field.k * 1000.0**n_
    with pytest.raises(ValueError) as err:
        power_law(field.k, l_, m_, n_, DRAKE, "kN")
    assert str(err.value) == (
        f'k = {field.k:.4g} (k_units = "kN") implies a damping ratio zeta = '
        f"{zeta(k_si_from_kn):.3g} at 20 Hz, y = 0.1 D zero-to-peak, 20 % RTS: outside the "
        f'plausible 1e-05-0.05; the likely slip is the unit system: k_units = "SI" would give '
        f"zeta = {zeta(field.k):.3g}")
    no_rts = dataclasses.replace(DRAKE, rated_tensile_strength_n=None)
    with pytest.raises(ValueError) as err:
        power_law(field.k * 1e30, l_, m_, n_, no_rts)
    assert str(err.value).endswith("H/w = 1000 m: outside the plausible 1e-05-0.05; no unit "
                                   "system of k makes it plausible: check k and the exponents")
    t_hw = 1000.0 * 1.628 * 9.80665
    assert implied_damping_ratio(field, no_rts) == pytest.approx(
        field.k * y**l_ * f**m_ / t_hw**n_ / (4 * math.pi**3 * 1.628 * f**3 * y**2), rel=1e-12)
    for edge in (1e-5, 0.05):
        k_edge = field.k * edge / zeta(field.k)
        check_plausible(dataclasses.replace(field, k=k_edge * (1 + 1e-12 if edge < 0.01 else
                                                               1 - 1e-12)), DRAKE)


def test_conversions_and_any_law_as_a_power_law_by_hand():
    """convert_k is the identity by default; y as y/D multiplies k by D^l, T in kN divides it
    by 1000^n. A non-default Eq 2.8 (C = 10000, exponents 1.5 / 0.3 / 1.8) becomes the power
    law k = 4 pi^3 m C (2/D)^beta, l = 2 + beta, m = 3 + alpha, n = gamma; a y/D unit slip is
    reported with k as it was given."""
    from sbopt.physics.wind.self_damping import convert_k

    assert convert_k(7.0, 2.44, 2.76, 0.028) == 7.0
    assert convert_k(7.0, 2.44, 2.76, 0.028, to_y_over_d=True) == pytest.approx(
        7.0 * 0.028**2.44, rel=1e-15)
    assert convert_k(7.0, 2.44, 2.76, 0.028, to_kilonewton=True) == pytest.approx(
        7.0 / 1000.0**2.76, rel=1e-15)
    eq = ThesisSelfDamping(c=10000.0, alpha=1.5, beta=0.3, gamma=1.8)
    law = as_power_law(eq, DRAKE)
    assert (law.l, law.m, law.n) == pytest.approx((2.3, 4.5, 1.8))
    assert law.k == pytest.approx(4 * math.pi**3 * 1.628 * 10000.0 * (2 / 0.028143) ** 0.3,
                                  rel=1e-12)
    assert law.diameter_m == DRAKE.diameter_m and law.mass_per_length_kg_m == 1.628
    with pytest.raises(TypeError, match=r"^cannot express 'zeta' as a power law$"):
        as_power_law("zeta", DRAKE)
    field = self_damping_law("noiseux-1991", DRAKE)
    k_yd_typed = field.k * 1e9  # far off in every unit system
    import re

    with pytest.raises(ValueError, match="^" + re.escape(f'k = {k_yd_typed:.4g} (k_units = '
                                                         '"y/D") implies')):
        power_law(k_yd_typed, 2.44, 5.63, 2.76, DRAKE, "y/D")


def _via(function, *args):
    """A caller between the user's line and the function (as the problem parser is)."""
    return function(*args)


def test_warnings_point_at_the_users_line_and_the_laboratory_span_edge():
    import inspect
    import os

    # under mutmut each function is called through a trampoline (one more frame): the lines
    # are checked in the plain suite only
    plain = "MUTANT_UNDER_TEST" not in os.environ

    other = dataclasses.replace(DRAKE, diameter_m=0.0216, mass_per_length_kg_m=0.975)
    with pytest.warns(SelfDampingWarning) as rec:
        line = inspect.currentframe().f_lineno + 1
        self_damping_law("thesis-eq-2.8", other)
    assert not plain or (rec[0].filename, rec[0].lineno) == (__file__, line)
    with pytest.warns(SelfDampingWarning) as rec:
        line = inspect.currentframe().f_lineno + 1
        _via(warn_if_laboratory_law, ThesisSelfDamping(), 60.5)
    assert not plain or (rec[0].filename, rec[0].lineno) == (__file__, line)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_if_laboratory_law(ThesisSelfDamping(), 60.0)  # "over 60 m": 60 m itself is not


def test_field_calibration_refusals_in_full(monkeypatch):
    import tomllib

    import sbopt.physics.wind.self_damping as sd
    from sbopt.catalogues import field_damping

    shipped = tomllib.loads((Path(field_damping.__file__).parent / "self_damping.toml")
                            .read_text())
    with pytest.raises(ValueError) as err:
        field_calibration("nosuch")
    assert str(err.value) == ("no field calibration for 'nosuch'; calibrated: "
                              + ", ".join(shipped["laws"]))
    assert field_calibration("noiseux-1991").law == "noiseux-1991"
    monkeypatch.setitem(sd.LAW_EXPONENTS, "noiseux-1991", (2.44, 5.36, 2.76, "a slip"))
    with pytest.raises(ValueError) as err:
        field_calibration("noiseux-1991")
    assert str(err.value) == ("the field calibration of noiseux-1991 was made for other "
                              "exponents (rerun scripts/calibrate_field_damping.py)")


def test_a_k_given_in_si_that_is_plausible_in_kilonewtons():
    """The hint runs over every other unit system, also those after the one given; k_units
    defaults to SI."""
    field = self_damping_law("noiseux-1991", DRAKE)
    l_, m_, n_ = PUBLISHED["noiseux-1991"]
    slip = dataclasses.replace(field, k=field.k / 1000.0**n_)
    with pytest.raises(ValueError) as err:
        check_plausible(slip, DRAKE)
    assert '(k_units = "SI")' in str(err.value)
    assert 'the likely slip is the unit system: k_units = "kN" would give zeta = ' in str(
        err.value)
    assert power_law(field.k, l_, m_, n_, DRAKE).citation == ""
