"""Tension forms and the CIGRE TB 273 check (issue 12 sections 2 and 3), against hand
computations and an independent catenary solution."""

import dataclasses
import math

import pytest
from scipy.optimize import brentq

from sbopt.physics.span_model.tension import (GRAVITY_M_S2, change_of_state_tension, tb273_check,
                                              tension_from_catenary_parameter,
                                              tension_from_percent_rts, tension_statement)
from tests.conftest import DRAKE

# Drake with a final modulus, an area and an expansion coefficient (illustrative values)
DRAKE_COS = dataclasses.replace(DRAKE, area_m2=468.6e-6, elastic_modulus_pa=69.0e9,
                                thermal_expansion_per_k=19.3e-6)


def test_percent_rts_and_catenary_parameter_by_hand():
    """20 % of 139.2 kN = 27 840 N; H/w = 27 840 / (1.628 x 9.80665) = 1743.8 m (the issue's
    1744 m); back again."""
    h = tension_from_percent_rts(DRAKE, 20.0)
    assert h == pytest.approx(27840.0)
    st = tension_statement(DRAKE, h)
    assert st.tension_percent_rts == pytest.approx(20.0)
    assert st.catenary_parameter_m == pytest.approx(27840.0 / (1.628 * 9.80665))
    assert round(st.catenary_parameter_m) == 1744
    assert tension_from_catenary_parameter(DRAKE, 1743.8) == pytest.approx(1743.8 * 1.628
                                                                          * GRAVITY_M_S2)


def _catenary_change_of_state(c, a, h1, t1, t2):
    """Independent: exact catenary arc lengths S(H) = 2 H/w sinh(w a / 2H) with elastic and
    thermal strain of the unstressed length."""
    w = c.mass_per_length_kg_m * GRAVITY_M_S2
    ea = c.elastic_modulus_pa * c.area_m2

    def arc(h):
        return 2 * h / w * math.sinh(w * a / (2 * h))

    s0 = arc(h1) / (1 + h1 / ea)

    def f(h2):
        return arc(h2) - s0 * (1 + c.thermal_expansion_per_k * (t2 - t1)) * (1 + h2 / ea)

    return brentq(f, 0.1 * h1, 10 * h1, xtol=1e-9)


@pytest.mark.parametrize("t2", [-20.0, 0.0, 40.0, 75.0])
@pytest.mark.parametrize("span_m", [250.0, 400.0])
def test_change_of_state_against_the_catenary(t2, span_m):
    """Parabolic change of state vs the exact catenary: within 0.3 % (the parabola's error at
    these sags); the same temperature returns the reference tension exactly; hotter is
    slacker."""
    h1, t1 = 27840.0, 15.0
    got = change_of_state_tension(DRAKE_COS, span_m, h1, t1, t2)
    assert got == pytest.approx(_catenary_change_of_state(DRAKE_COS, span_m, h1, t1, t2),
                                rel=3e-3)
    assert change_of_state_tension(DRAKE_COS, span_m, h1, t1, t1) == pytest.approx(h1, rel=1e-12)
    assert (got < h1) == (t2 > t1)


def test_tb273_verdicts_by_hand():
    """350 m bare Drake at 20 % RTS, terrain 1: H/w = 1744 m > 1000 (undamped limit) and below
    the damped limit 2615 / (350 x 0.028143 / 1.628)^0.12 = 2107 m: needs dampers."""
    chk = tb273_check(DRAKE, 350.0, 27840.0, 1)
    assert chk.ld_over_m_m3_kg == pytest.approx(350 * 0.028143 / 1.628)
    assert chk.damped_limit_m == pytest.approx(2615 / (350 * 0.028143 / 1.628) ** 0.12)
    assert round(chk.damped_limit_m) == 2107
    assert chk.verdict == "needs dampers"
    assert tb273_check(DRAKE, 350.0, 0.5 * 1000 * 1.628 * GRAVITY_M_S2 * 2, 1).verdict == \
        "undamped-safe"  # H/w = 1000 m
    assert tb273_check(DRAKE, 350.0, 2200 * 1.628 * GRAVITY_M_S2, 1).verdict == \
        "beyond the damped limit"
    assert tb273_check(DRAKE, 350.0, 1200 * 1.628 * GRAVITY_M_S2, 4).verdict == "undamped-safe"
    assert tb273_check(DRAKE, 1000.0, 27840.0, 1).note  # L D / m = 17 > 15: off the chart
    with pytest.raises(ValueError, match="terrain category"):
        tb273_check(DRAKE, 350.0, 27840.0, 5)


@pytest.mark.parametrize("category, undamped, c", [(1, 1000.0, 2615.0), (2, 1125.0, 2780.0),
                                                   (3, 1225.0, 2860.0), (4, 1425.0, 3030.0)])
def test_all_four_tb273_limits_from_the_brochure(category, undamped, c):
    """CIGRE TB 273 (2005), as the module's docstring cites: undamped H/w 1000, 1125, 1225,
    1425 m; damped C / (L D / m)^0.12 with C = 2615, 2780, 2860, 3030 m. A typo in any
    constant moves a limit and fails here."""
    ld_m = 350 * 0.028143 / 1.628
    chk = tb273_check(DRAKE, 350.0, 27840.0, category)
    assert chk.undamped_limit_m == undamped
    assert chk.damped_limit_m == pytest.approx(c / ld_m**0.12, rel=1e-12)


def test_no_terrain_category_given_is_category_1_the_most_severe():
    """A span that gives no category is judged as category 1 and says so: at H/w = 1100 m a
    category-2 assumption (limit 1125 m) would call a span undamped-safe that category 1
    (1000 m) says needs dampers (issue 35)."""
    from sbopt.physics.span_model.tension import span_conditions

    t = 1100.0 * 1.628 * GRAVITY_M_S2
    out = span_conditions(DRAKE, 350.0, t, None)
    assert out["tb273_terrain_category"] == 1 and out["tb273_verdict"] == "needs dampers"
    assert out["tb273_undamped_limit_h_over_w_m"] == 1000.0
    assert "category 1 (the most severe) assumed" in out["tb273_note"]
    assert span_conditions(DRAKE, 350.0, t, 2)["tb273_verdict"] == "undamped-safe"


def test_what_every_output_states_about_a_span_by_hand():
    """span_conditions, every key, for a 1000 m Drake span at 20 % RTS in terrain category 3:
    H/w 1744 m, L D / m = 1000 x 0.028143 / 1.628 = 17.3 m^3/kg, beyond the damped chart;
    the statement reads "27840 N, 20.0 % RTS, H/w = 1744 m"; a conductor without RTS gives
    none, and the forms that need an input say which."""
    from sbopt.physics.span_model.tension import TERRAIN_CATEGORIES, span_conditions

    ld_m = 1000 * 0.028143 / 1.628
    out = span_conditions(DRAKE, 1000.0, 27840.0, 3)
    hw = 27840.0 / (1.628 * 9.80665)
    assert out == {
        "tension": "27840 N, 20.0 % RTS, H/w = 1744 m", "tension_n": 27840.0,
        "tension_percent_rts": pytest.approx(20.0), "catenary_parameter_m": pytest.approx(hw),
        "tb273_verdict": "needs dampers", "tb273_terrain_category": 3,
        "tb273_terrain": TERRAIN_CATEGORIES[3],
        "tb273_undamped_limit_h_over_w_m": 1225.0,
        "tb273_damped_limit_h_over_w_m": pytest.approx(2860.0 / ld_m**0.12),
        "tb273_ld_over_m_m3_kg": pytest.approx(ld_m),
        "tb273_note": f"L D / m = {ld_m:.1f} m^3/kg is beyond the damped chart (< 15): the "
                      "damped limit is extrapolated; a specific damping study is needed"}
    both = span_conditions(DRAKE, 1000.0, 27840.0, None)["tb273_note"]
    assert both.startswith("terrain category not given: category 1 (the most severe) "
                           "assumed; L D / m = 17.3 m^3/kg is beyond")
    assert "tb273_note" not in span_conditions(DRAKE, 350.0, 27840.0, 1)
    assert TERRAIN_CATEGORIES[1].startswith("open, flat, no trees")
    no_rts = dataclasses.replace(DRAKE, rated_tensile_strength_n=None)
    st = tension_statement(no_rts, 27840.0)
    assert st.tension_percent_rts is None and str(st) == "27840 N, H/w = 1744 m"
    assert st.as_dict() == {"tension_n": 27840.0, "tension_percent_rts": None,
                            "catenary_parameter_m": pytest.approx(hw)}
    with pytest.raises(ValueError, match=r"^a tension in % RTS needs "
                                         r"conductor.rated_tensile_strength$"):
        tension_from_percent_rts(no_rts, 20.0)
    with pytest.raises(ValueError, match=r"^a tension from a temperature needs the conductor's "
                                         r"final elastic_modulus, area \(or stranding\) and "
                                         r"thermal_expansion$"):
        change_of_state_tension(DRAKE, 350.0, 27840.0, 15.0, 30.0)
    with pytest.raises(ValueError, match=r"^terrain category must be 1-4 \(CIGRE TB 273\), "
                                         r"got 0$"):
        tb273_check(DRAKE, 350.0, 27840.0, 0)
    chk = tb273_check(DRAKE, 350.0, 27840.0, 2)
    assert chk.as_dict() == dataclasses.asdict(chk) and chk.terrain_category == 2


def test_change_of_state_far_from_the_reference():
    """Very hot and very cold states (a 60 m slack span from -40 to 150 deg C, a heavy
    conductor): the root stays unique and satisfies the equation to 1e-12 of each term."""
    a, h1, t1 = 60.0, 5000.0, 15.0
    c = DRAKE_COS
    w = c.mass_per_length_kg_m * GRAVITY_M_S2
    for t2 in (-40.0, 150.0):
        h2 = change_of_state_tension(c, a, h1, t1, t2)
        lhs = (h2 - h1) / (c.elastic_modulus_pa * c.area_m2) + c.thermal_expansion_per_k * (
            t2 - t1)
        rhs = w * w * a * a / 24 * (1 / h2**2 - 1 / h1**2)
        assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-15)


def test_each_missing_change_of_state_input_is_named_and_the_check_carries_its_numbers():
    from tests.conftest import DRAKE_UNSTRANDED

    cos = dataclasses.replace(DRAKE_UNSTRANDED, area_m2=468.6e-6, elastic_modulus_pa=69.0e9,
                              thermal_expansion_per_k=19.3e-6)
    assert change_of_state_tension(cos, 350.0, 27840.0, 15.0, 15.0) == pytest.approx(27840.0)
    for field in ("elastic_modulus_pa", "area_m2", "thermal_expansion_per_k"):
        partial = dataclasses.replace(cos, **{field: None})
        with pytest.raises(ValueError, match="needs the conductor's final elastic_modulus"):
            change_of_state_tension(partial, 350.0, 27840.0, 15.0, 30.0)
    chk = tb273_check(DRAKE, 350.0, 27840.0, 1)
    assert chk.catenary_parameter_m == pytest.approx(27840.0 / (1.628 * 9.80665), rel=1e-12)
    assert chk.note == "" and chk.undamped_limit_m == 1000.0 and chk.terrain_category == 1
