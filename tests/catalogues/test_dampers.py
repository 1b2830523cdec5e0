"""Damper catalogue (issue 12 section 1): entries, resonances against independent computations,
the family similarity rule, names and overrides."""

import json

import numpy as np
import pytest
import scipy.linalg as sla

from sbopt.catalogues import damper_entry, damper_names
from sbopt.io.catalogue_tables import damper_table
from sbopt.cli.main import main
from sbopt.io.span_file import SpanFileError, parse_damper_type, parse_span
from sbopt.physics.span_model.damper_test import damper_test
from tests.reference.fe_model import _kb, _me


def _damper(name, **over):
    return parse_damper_type({"catalogue": name, **over}, "test", "damper.", 10.0)


def _fe_cantilever(arm, n_el=40):
    """Natural frequencies (Hz) of one messenger arm clamped at its root with its counterweight
    at the tip: textbook Hermite elements (tests/reference), consistent mass."""
    le = arm.messenger_length_m / n_el
    n = 2 * (n_el + 1)
    k, m = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        s = slice(2 * e, 2 * e + 4)
        k[s, s] += _kb(arm.messenger_bending_stiffness_n_m2, le)
        m[s, s] += _me(arm.messenger_mass_per_length_kg_m, le)
    m[-2, -2] += arm.mass_kg
    m[-1, -1] += arm.rotary_inertia_kg_m2
    w2 = sla.eigh(k[2:, 2:], m[2:, 2:], eigvals_only=True)
    return np.sqrt(w2[:2]) / (2 * np.pi)


@pytest.mark.parametrize("name", ["barry-4r", "sbopt-4r-l", "sbopt-2r-m"])
def test_resonances_equal_an_fe_model_of_the_clamped_arms(name):
    d = _damper(name)
    fe = np.sort(np.concatenate([_fe_cantilever(d.inboard), _fe_cantilever(d.outboard)]))
    exact = d.resonance_frequencies_hz(3 * fe[-1])[:4]
    np.testing.assert_allclose(exact, fe, rtol=2e-4)


def test_resonances_are_the_shaker_test_peaks():
    """IEC 61897: the c_d peaks of a constant-velocity shaker test at light damping."""
    from dataclasses import replace

    d = replace(_damper("barry-4r"), messenger_loss_factor=0.002)
    peaks = damper_test(d, np.linspace(2.0, 60.0, 60000)).resonances_hz
    np.testing.assert_allclose(peaks, d.resonance_frequencies_hz(60.0), rtol=2e-4)
    assert peaks.size == 4  # a 4R damper (thesis Section 1.3: four resonances)


def test_family_follows_the_similarity_rule_exactly():
    base = _damper("barry-4r").resonance_frequencies_hz(100.0)
    for name, s in (("sbopt-4r-s", 0.6), ("sbopt-4r-l", 1.5)):
        f = _damper(name).resonance_frequencies_hz(100.0 * s ** -0.5)
        np.testing.assert_allclose(f[:4], base[:4] * s ** -0.5, rtol=1e-6)
    two = _damper("sbopt-2r-m")
    assert two.inboard == two.outboard and two.suspended_mass_kg == pytest.approx(
        _damper("barry-4r").suspended_mass_kg)


def test_table_lists_what_a_datasheet_gives(capsys):
    table = damper_table()
    assert set(table["code"]) == set(damper_names()) and len(table) >= 6
    fam = dict(zip(table["code"], table["resonances_hz"]))
    assert len(fam["barry-4r"].split(", ")) == 4 and len(fam["sbopt-2r-m"].split(", ")) == 2
    assert "Barry" in table.set_index("code").loc["barry-4r", "source"]
    assert main(["catalogue", "dampers", "--format", "json"]) == 0
    cols = json.loads(capsys.readouterr().out)  # column -> values, with the assumptions
    mass = dict(zip(cols["code"], cols["total_mass_kg"]))
    assert mass["sbopt-4r-l"] > 7 and "IEC 61897" in cols["assumptions"]["resonances"]


def test_names_any_case_overrides_and_near_matches():
    assert _damper("BARRY-4R") == _damper("Barry 4R damper (the thesis's tested asymmetric "
                                          "damper, for Drake)")
    d = _damper("barry-4r", messenger_loss_factor=0.05, inboard={"mass": 3.0})
    assert d.messenger_loss_factor == 0.05 and d.inboard.mass_kg == 3.0
    assert d.inboard.rotary_inertia_kg_m2 == damper_entry("barry-4r")["inboard"]["rotary_inertia"]
    with pytest.raises(SpanFileError, match="barry-4r") as err:
        _damper("bary-4r")
    assert "damper.catalogue" in str(err.value) and "sbopt catalogue dampers" in str(err.value)
    span = parse_span({"conductor": {"catalogue": "Drake"},
                       "span": {"length": 300.0, "tension_percent_rts": 20.0},
                       "dampers": [{"catalogue": "sbopt-2r-s", "position": 1.2}]}, "t")
    assert span.dampers[0].position_m == 1.2 and span.dampers[0].inboard.mass_kg == \
        pytest.approx(0.6 * 2.43)
    with pytest.raises(SpanFileError, match="double-beam"):
        _damper("barry-4r", model="lumped")
