"""What a recommendation is worth (sbopt.problems.verdict, issue 29 section 5): the fatigue life
against a Miner sum written out here from the cited curves (not from sbopt's fatigue module or
its EBM), the bare span's verdict beside CIGRE TB 273, the self-damping against the dampers'
power, the limit's source."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from sbopt.io.problem_file import parse_problem
from sbopt.physics.wind.self_damping import self_damping_law
from sbopt.problems.verdict import DEFAULT_FATIGUE, bare_layouts, layout_verdict, limit_source
from tests.conftest import DRAKE

G = 9.80665


def _problem(hw, dampers=None):
    doc = {"conductor": {"catalogue": "Drake"},
           "span": {"length": 400.0, "catenary_parameter": hw, "terrain_category": 1},
           "damper": {"catalogue": "barry-4r"}, "excitation": {"kind": "ebm"},
           "design": {"dampers_per_end": [0, 1]},
           "objectives": {"minimise": ["max_clamp_strain_microstrain"]},
           "constraints": {"max_clamp_strain_microstrain": 150.0}}
    return parse_problem(doc).problem


def _miner_life_by_hand(hw, k):
    """Bare span, one loop per unit length, at 4000 frequencies over the 1-7 m/s band: the
    classical balance with the CIGRE curve (Iu = 0.11) and Noiseux's law, the free-loop slope
    alpha y, the Poffenberger-Swart stress sigma = E_a d_a p theta / 2 (its Y_b at 89 mm put
    back into K Y_b), the multi-layer safe border line (450 N^-0.2 to 1.56e7 cycles, then 263
    N^-0.17, N held at the knee between the branches), a Weibull(2, 4 m/s) year of 8766 h and
    Miner's sum; years."""
    d, mass, t = DRAKE.diameter_m, DRAKE.mass_per_length_kg_m, hw * DRAKE.mass_per_length_kg_m * G
    e_a, d_a = DRAKE.outer_wire_youngs_modulus_pa, DRAKE.outer_wire_diameter_m
    p = math.sqrt(t / DRAKE.min_bending_stiffness_n_m2)
    red = 1 / math.sqrt(1 + (0.11 / 0.09) ** 2)
    v = np.linspace(1.0, 7.0, 4000)
    f = 0.2 * v / d
    damage = 0.0
    edges = np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]])
    cdf = 1 - np.exp(-(edges / 4.0) ** 2)
    hours = np.diff(cdf) * 8766.0
    for fi, h in zip(f, hours):
        def net(r):
            wind = fi**3 * d**4 * red * (0.2256 + 0.1627 * r + 101.62 * r**2 - 99.73 * r**3)
            return wind - k * (r * d) ** 2.44 * fi**5.63 / t**2.76
        r = 0.68 if net(0.68) > 0 else brentq(net, 1e-7, 0.68)
        w = 2 * math.pi * fi
        alpha = math.sqrt(2 * mass * w**2 / (t + math.sqrt(t**2 + 4 * 1602.0 * mass * w**2)))
        sigma = e_a * d_a * p * alpha * r * d / 2 / 1e6  # MPa
        knee = 1.56e7
        n = (sigma / 450.0) ** -5.0 if sigma >= 450.0 * knee**-0.2 else max(
            (sigma / 263.0) ** (-1 / 0.17), knee)
        damage += fi * 3600.0 * h / n
    return 1.0 / damage


@pytest.mark.parametrize("hw", [1000.0, 1200.0])
def test_bare_span_life_against_a_miner_sum_by_hand(hw):
    """At TB 273's undamped limit the bare 400 m Drake span lasts about 170 years with the
    default wind, at H/w 1200 m a few years: sbopt's life within 10 % of the hand sum (4-5 %
    today) (the
    coupled balance takes the worst resonant root, up to ~1/n higher strain than the
    classical one between the span's natural frequencies, and the stress enters as its 5.9th
    power)."""
    k = self_damping_law("noiseux-1991", DRAKE).k
    by_hand = _miner_life_by_hand(hw, k)
    v = layout_verdict(_problem(hw), bare_layouts())
    life = v["fatigue_life_years"][0]
    assert life == pytest.approx(by_hand, rel=0.10)
    assert life <= by_hand * 1.01  # the worst root never lowers the strain
    if hw == 1000.0:
        assert 100 < life < 300
    else:
        assert 1 < life < 20
    assert v["self_damping_over_damper_power"] == [None]  # no damper


def test_default_fatigue_is_stated():
    assert (DEFAULT_FATIGUE.weibull_shape, DEFAULT_FATIGUE.weibull_scale_m_s,
            DEFAULT_FATIGUE.layers, DEFAULT_FATIGUE.time_fraction) == (2.0, 4.0, "multi-layer",
                                                                       1.0)


def test_limit_source_names_the_convention_and_the_safe_border_line():
    text = limit_source(150.0, "zero-to-peak", "outer-wire")
    assert "150 microstrain zero-to-peak" in text and "vendors' damping studies" in text
    assert "127 zero-to-peak at 5e8 cycles" in text
    assert "vendors" in limit_source(300.0, "peak-to-peak", "outer-wire")  # 150 zero-to-peak
    assert "not an outer-wire strain" in limit_source(150.0, "zero-to-peak", "solid-beam")
    short = limit_source(150.0, "zero-to-peak", "outer-wire", short=True)
    assert len(short) < 130 and "127" in short
    assert limit_source(None, "zero-to-peak", "outer-wire") == "no strain limit given"
    for near in (149.5, 150.5):  # a limit near 150 is as given, not the vendors' level
        assert "vendors" not in limit_source(near, "zero-to-peak", "outer-wire")
        assert "vendors" not in limit_source(near, "zero-to-peak", "outer-wire", short=True)


def test_shipped_line_story():
    """The shipped line's first span: the bare span is far above the 150 limit where TB 273
    says it needs dampers (the two agree), one catalogue damper per end brings it within the
    limit with a life over 50 years, and the self-damping dissipates no more than a few times
    the dampers' power where the layout is worst."""
    from sbopt.io.sweep_file import load_sweep
    from sbopt.run.optimise import optimise, summary
    from tests.conftest import PROBLEMS

    case = load_sweep(PROBLEMS / "line-drake-sweep.toml").cases[0]
    pf = parse_problem(case["problem"], case["id"], PROBLEMS)
    _, front, base = optimise(pf)
    s = summary(pf, front, base)
    v = s["verdict"]
    assert s["conditions"]["tb273_verdict"] == "needs dampers"
    assert v["bare_span"]["max_clamp_strain_microstrain"] > 150.0
    assert v["bare_span"]["agrees_with_tb273"] is True
    assert s["recommendation"]["meets_limits"] and s["recommendation"]["dampers_per_end"] == [
        1, 1]
    assert v["fatigue_life_years"] > 50.0 > v["bare_span"]["fatigue_life_years"]
    assert 0.1 < v["self_damping_over_damper_power"] < 5.0
    assert "exceeds the limit, and CIGRE TB 273" in s["recommendation"]["reason"]


def test_the_safe_border_line_follows_the_conductors_layers():
    """Penguin (ACSR 6/1: one layer of aluminium wires) takes the single-layer safe border
    line (730 N^-0.2 / 430 N^-0.17), Drake (26/7, two layers) the multi-layer one."""
    from sbopt.io.span_file import parse_span
    from sbopt.problems.verdict import default_fatigue, layers_of

    def conductor(name):
        return parse_span({"conductor": {"catalogue": name},
                           "span": {"length": 200.0, "tension": 10000.0}}).conductor

    assert layers_of(conductor("penguin")) == "single-layer"
    assert layers_of(conductor("drake")) == "multi-layer"
    assert default_fatigue(conductor("penguin")).layers == "single-layer"


def test_every_limit_source_and_fatigue_statement_in_full():
    """The words a report and a crew sheet print beside a limit and a life: 150 zero-to-peak
    on the outer wire is the vendors' damping-study level (IEC 61897's test level), any other
    value is "as given", a solid-beam strain is flagged, and every outer-wire limit sits beside
    the safe border line's 127 at 5e8 cycles; the fatigue inputs in words."""
    from sbopt.problems.placement import Fatigue
    from sbopt.problems.verdict import fatigue_statement

    sbl = ("; the CIGRE safe border line gives 127 zero-to-peak at 5e8 cycles (263 N^-0.17 MPa, "
           "E = 69 GPa)")
    vendors = ("; 150 zero-to-peak on the outer aluminium wire of multi-layer ACSR is the level "
               "vendors' damping studies use and IEC 61897's efficacy test level (not a life "
               "limit)")
    for method in ("outer-wire", "poffenberger-swart", "fymax"):
        assert limit_source(150.0, "zero-to-peak", method) == \
            "150 microstrain zero-to-peak as given" + vendors + sbl
        assert limit_source(300.0, "peak-to-peak", method) == \
            "300 microstrain peak-to-peak as given" + vendors + sbl
        assert limit_source(150.0, "peak-to-peak", method) == \
            "150 microstrain peak-to-peak as given" + sbl
        assert limit_source(200.0, "zero-to-peak", method) == \
            "200 microstrain zero-to-peak as given" + sbl
        assert limit_source(150.0, "zero-to-peak", method, short=True) == (
            "150 zero-to-peak, outer wire: the vendors' damping-study level (IEC 61897 test "
            "level); safe border line 127 at 5e8 cycles")
        assert limit_source(200.0, "zero-to-peak", method, short=True) == (
            "200 zero-to-peak, outer wire, as given; safe border line 127 at 5e8 cycles")
    for method in ("solid-beam", "legacy-thesis"):
        assert limit_source(150.0, "zero-to-peak", method) == (
            "150 microstrain zero-to-peak as given (not an outer-wire strain: limits refer to "
            "the outer wire)")
        assert limit_source(150.0, "zero-to-peak", method, short=True) == (
            "150 zero-to-peak, not an outer-wire strain, as given; safe border line 127 at "
            "5e8 cycles")
    assert limit_source(None, "zero-to-peak", "outer-wire", short=True) == "no strain limit given"
    head = ("CIGRE/EPRI safe border line (EPRI Orange Book p. 3-30) on the Poffenberger-Swart "
            "outer-wire stress (EI_min, zero-to-peak), Miner's rule; ")
    f = Fatigue(weibull_shape=2.5, weibull_scale_m_s=3.5, layers="single-layer",
                time_fraction=0.25)
    assert fatigue_statement(f, True) == head + (
        "single-layer safe border line; Weibull wind k = 2.5, c = 3.5 m/s (as given in "
        "[fatigue]); the EBM amplitude held for 25 % of the hours in the band")
    assert fatigue_statement(DEFAULT_FATIGUE, False) == head + (
        "multi-layer safe border line; Weibull wind k = 2, c = 4 m/s (sbopt's default: shape "
        "2 = Rayleigh, as IEC 61400-1 takes the normal wind; scale 4 m/s is an assumed "
        "light-wind site, give your site's); the EBM amplitude held for 100 % of the hours "
        "in the band")


def test_power_split_against_the_span_models_own_balance_and_no_verdict_when_forced():
    """The self-damping over the dampers' power at the governing frequency equals what the
    coupled EBM of the span with those dampers (sbopt.physics.wind.ebm, not the evaluator) gives at
    that frequency; a forced problem has none."""
    import dataclasses

    from sbopt.physics.wind.ebm import ebm_coupled
    from sbopt.physics.wind.wind_power import curve
    from sbopt.problems.placement import Layouts

    p = _problem(1300.0)
    lay = Layouts(np.array([[1.2]]), np.zeros((1, 0)), np.zeros((1, 1), np.int64),
                  np.zeros((1, 0), np.int64))
    v = layout_verdict(p, lay)
    f = v["governing_frequency_hz"][0]
    span = p.span.with_dampers([dataclasses.replace(p.damper, position_m=1.2)])
    cur = curve("cigre", p.excitation.turbulence_intensity)
    r = ebm_coupled(span, [f], cur, p.excitation.damping)
    want = r.self_damping_w[0] / r.damper_power_w[0].sum()
    assert 0.05 < want < 20
    # within 2 %: the band's values off the refined peaks come from the evaluator's fast pass
    assert v["self_damping_over_damper_power"][0] == pytest.approx(want, rel=2e-2)
    forced = dataclasses.replace(p, excitation=dataclasses.replace(p.excitation, kind="point"))
    assert layout_verdict(forced, lay) is None
    # a damper near the clamp takes well under a watt: the ratio is still stated
    near = Layouts(np.array([[0.6]]), np.zeros((1, 0)), np.zeros((1, 1), np.int64),
                   np.zeros((1, 0), np.int64))
    v = layout_verdict(p, near)
    span = p.span.with_dampers([dataclasses.replace(p.damper, position_m=0.6)])
    r = ebm_coupled(span, v["governing_frequency_hz"], cur, p.excitation.damping)
    assert 0.0 < r.damper_power_w[0].sum() < 1.0
    assert v["self_damping_over_damper_power"][0] == pytest.approx(
        r.self_damping_w[0] / r.damper_power_w[0].sum(), rel=2e-2)


def test_the_verdict_is_the_nominal_spans_even_with_an_uncertainty_set():
    """Life, strain and power split are stated for the span as given: an [uncertainty] table
    (tension 18-22 % RTS here) changes the decision's margins, not the verdict's numbers."""
    import dataclasses

    from sbopt.problems.placement import Layouts

    doc = {"conductor": {"catalogue": "Drake"},
           "span": {"length": 400.0, "catenary_parameter": 1300.0, "terrain_category": 1},
           "damper": {"catalogue": "barry-4r"}, "excitation": {"kind": "ebm"},
           "design": {"dampers_per_end": [0, 1]},
           "objectives": {"minimise": ["max_clamp_strain_microstrain"]},
           "constraints": {"max_clamp_strain_microstrain": 150.0},
           "uncertainty": {"messenger_loss_factor": [0.05, 0.2]}}
    robust = parse_problem(doc).problem
    assert robust.uncertainty is not None
    nominal = dataclasses.replace(robust, uncertainty=None)
    lay = Layouts(np.array([[1.2]]), np.zeros((1, 0)), np.zeros((1, 1), np.int64),
                  np.zeros((1, 0), np.int64))
    assert layout_verdict(robust, lay) == layout_verdict(nominal, lay)
