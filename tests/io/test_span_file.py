"""Span files: every shipped file loads; every kind of bad input is named with its fix."""

import copy
import math
import tomllib

import pytest

from sbopt.io.span_file import SpanFileError, SpanFileWarning, load_span, parse_span, span_to_dict
from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.damping import ThesisSelfDamping
from tests.conftest import PROBLEMS

ISSUE_EXAMPLE = """
[conductor]
name = "Drake ACSR 795 kcmil 26/7"
diameter = 0.028143
mass_per_length = 1.628
bending_stiffness = 1602.0
rated_tensile_strength = 139200.0

[span]
length = 27.25
tension = 27840.0

[[dampers]]
model = "double-beam"
position = 0.94
clamp_height = 0.05
messenger_bending_stiffness = 31.8
messenger_mass_per_length = 0.25
[dampers.inboard]
mass = 3.4
rotary_inertia = 0.0175
messenger_length = 0.30
[dampers.outboard]
mass = 1.46
rotary_inertia = 0.015
messenger_length = 0.22

[[dampers]]
model = "lumped"
position = 20.908
clamp_mass = 0.2
suspended_mass = 4.83
stiffness = 1356.96
damping = 0.0
"""


def base():
    return tomllib.loads(ISSUE_EXAMPLE)


def test_issue_schema_example_parses():
    span = parse_span(base())
    assert span.length_m == 27.25 and span.tension_n == 27840.0
    db, lp = span.dampers
    assert isinstance(db, DoubleBeamDamper) and isinstance(lp, LumpedDamper)
    assert db.inboard.mass_kg == 3.4 and db.outboard.messenger_length_m == 0.22
    assert db.inboard.messenger_bending_stiffness_n_m2 == 31.8
    assert db.messenger_loss_factor == 0.1 and db.clamp_mass_kg == 0.0  # documented defaults


SPAN_FILES = sorted(p for p in PROBLEMS.glob("*.toml")
                    if "conductor" in (d := tomllib.loads(p.read_text())) and "objectives" not in d)


@pytest.mark.parametrize("path", SPAN_FILES, ids=lambda p: p.name)
def test_shipped_span_files_load_and_round_trip(path):
    span = load_span(path)
    assert parse_span(span_to_dict(span)) == span


def test_thesis_damping_law_table():
    data = base()
    data["conductor_damping"] = {"law": "thesis-eq-2.8", "gamma": 1.9}
    law = parse_span(data).conductor_damping
    assert isinstance(law, ThesisSelfDamping) and law.gamma == 1.9 and law.c == 20760.0


def mutate(path, value):
    data = base()
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = keys[-1]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return data


DELETE = object()

CASES = [
    ("conductor.diametre", 0.03, "conductor.diametre", "unknown key"),
    ("conductor.diameter", DELETE, "conductor.diameter", "missing"),
    ("conductor.diameter", "28 mm", "conductor.diameter", "must be a number in m"),
    ("conductor.diameter", True, "conductor.diameter", "must be a number"),
    ("conductor.mass_per_length", math.nan, "conductor.mass_per_length", "finite"),
    ("conductor.bending_stiffness", -1.0, "conductor.bending_stiffness", "> 0"),
    ("span.length", -27.25, "span.length", "> 0"),
    ("span.length", math.inf, "span.length", "finite"),
    ("span.tension", 150000.0, "span.tension", "rated tensile strength"),
    ("span.sag", 1.0, "span.sag", "unknown key"),
    ("dampers.0.position", 30.0, "dampers[0].position", "inside the span"),
    ("dampers.0.position", 0.0, "dampers[0].position", "> 0 m"),
    ("dampers.1.position", 1.0, "dampers[1].position", "overlaps dampers[0]"),
    ("dampers.0.model", "stockbridge", "dampers[0].model", "one of"),
    ("dampers.0.inboard.mass", 0.0, "dampers[0].inboard.mass", "> 0"),
    ("dampers.0.inboard.colour", "red", "dampers[0].inboard.colour", "unknown key"),
    ("dampers.0.outboard", DELETE, "dampers[0].outboard", "missing table"),
    ("dampers.1.stiffness", DELETE, "dampers[1].stiffness", "missing"),
    ("dampers.1.damping", -2.0, "dampers[1].damping", ">= 0"),
    ("dampers.1.clamp_height", 0.05, "dampers[1].clamp_height", "unknown key"),
    ("dampers", {"model": "lumped"}, "dampers", "array of tables"),
    ("conductor_damping", {"law": "magic"}, "conductor_damping.law", "one of"),
    ("conductor_damping", {"law": "constant", "ratio": -0.1}, "conductor_damping.ratio", ">= 0"),
    ("extra", {}, "extra", "unknown key"),
    ("span.supports", "hinged", "span.supports", "one of"),
    ("span.supports", "elastic", "span.support_rotational_stiffness", "missing"),
    ("span.support_rotational_stiffness", 5000.0, "span.support_rotational_stiffness",
     'supports = "elastic" only'),
    ("conductor.layers", {"wires": 26}, "conductor.layers", "array of tables"),
    ("conductor.layers", [{"wires": 26, "wire_diameter": 0.004442}],
     "conductor.layers[0].youngs_modulus", "material of aluminium"),
    ("conductor.layers", [{"wires": 0, "wire_diameter": 0.004442, "material": "steel"}],
     "conductor.layers[0].wires", "whole number"),
    ("conductor.layers", [{"wires": 1, "wire_diameter": 0.01, "material": "steel"},
                          {"wires": 6, "wire_diameter": 0.01, "material": "steel"}],
     "conductor.layers", "outer diameter of 30.00 mm"),
    ("conductor.min_bending_stiffness", 2000.0, "conductor.bending_stiffness", "below EI_min"),
    ("dampers.1.suspended_mass", -1.0, "dampers[1].suspended_mass", ">= 0"),
]


@pytest.mark.parametrize("path,value,field,text", CASES, ids=[c[0] + ":" + c[3] for c in CASES])
def test_bad_input_names_the_field(path, value, field, text):
    with pytest.raises(SpanFileError) as err:
        parse_span(mutate(path, value), "span.toml")
    assert err.value.field == field
    assert text in str(err.value)
    assert str(err.value).startswith("span.toml: " + field)


def test_same_position_overlaps_for_lumped_dampers():
    data = base()
    data["dampers"][1]["position"] = 13.0
    data["dampers"].append(copy.deepcopy(data["dampers"][1]))
    with pytest.raises(SpanFileError, match="overlaps"):
        parse_span(data)


def test_far_end_damper_orientation():
    """A damper past mid-span has its inboard arm towards -x: its extent is mirrored."""
    data = base()
    data["dampers"][0]["position"] = 27.25 - 0.25  # outboard arm (0.22 m) towards x = L: fits
    parse_span(data)
    data["dampers"][0]["position"] = 27.25 - 0.2
    with pytest.warns(SpanFileWarning, match="beyond the span"):
        parse_span(data)


def test_arm_past_the_support_is_a_warning_not_an_error():
    """Parametric studies (messenger lengths up to 2 m at a 0.94 m clamp) need it."""
    data = base()
    data["dampers"][0]["position"] = 0.1
    with pytest.warns(SpanFileWarning, match=r"dampers\[0\]\.position.*beyond the span"):
        span = parse_span(data)
    assert span.dampers[0].position_m == 0.1


def test_supports_and_stranding_keys():
    data = base()
    data["span"]["supports"] = "clamped"
    assert math.isinf(parse_span(data).support_rotational_stiffness_n_m_per_rad)
    data["span"].update(supports="elastic", support_rotational_stiffness=2500.0)
    span = parse_span(data)
    assert span.support_rotational_stiffness_n_m_per_rad == 2500.0 and span.supports == "elastic"
    assert parse_span(span_to_dict(span)).support_rotational_stiffness_n_m_per_rad == 2500.0
    data["conductor"]["layers"] = [
        {"wires": 1, "wire_diameter": 0.003454, "material": "steel"},
        {"wires": 6, "wire_diameter": 0.003454, "youngs_modulus": 206.8e9},
        {"wires": 10, "wire_diameter": 0.004442, "material": "aluminium"},
        {"wires": 16, "wire_diameter": 0.004442, "material": "aluminium"}]
    data["conductor"].pop("outer_wire_diameter", None)
    c = parse_span(data).conductor
    assert c.min_bending_stiffness_n_m2 == pytest.approx(44.35, abs=0.01)
    assert c.outer_wire_diameter_m == 0.004442
    assert parse_span(span_to_dict(parse_span(data))).conductor == c


def test_plain_clamp_mass_is_accepted():
    """A lumped damper with zero suspended mass is a plain clamp mass."""
    data = base()
    data["dampers"][1]["suspended_mass"] = 0.0
    assert parse_span(data).dampers[1].suspended_mass_kg == 0.0


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[conductor\ndiameter = 1\n")
    with pytest.raises(SpanFileError, match="malformed TOML"):
        load_span(bad)
    with pytest.raises(SpanFileError, match="cannot read"):
        load_span(tmp_path / "absent.toml")


def _span_text(span_table):
    base = (PROBLEMS / "thesis-test-span-27840N.toml").read_text()
    head, rest = base.split("[span]", 1)
    tail = rest.split("[conductor_damping]", 1)[1]
    return head + "[span]\n" + span_table + "\n[conductor_damping]" + tail


@pytest.mark.parametrize("table,expected", [
    ("length = 27.25\ntension = 27840.0", 27840.0),
    ("length = 27.25\ntension_percent_rts = 20.0", 0.2 * 139200.0),
    ("length = 27.25\ncatenary_parameter = 1743.8", 1743.8 * 1.628 * 9.80665),
])
def test_tension_forms(tmp_path, table, expected):
    """Issue 12 section 2: exactly one of tension, % RTS or H/w, each against a hand value."""
    f = tmp_path / "s.toml"
    f.write_text(_span_text(table))
    assert load_span(f).tension_n == pytest.approx(expected, rel=1e-12)


def test_tension_from_temperature_and_bad_tension_forms(tmp_path):
    """temperature with [span.reference] through the change-of-state equation (hotter is
    slacker, the reference temperature gives the reference tension); two forms, none, a
    reference without temperature and a temperature without the conductor's modulus are
    refused naming the field."""
    from sbopt.physics.span_model.tension import change_of_state_tension

    cond = ("\n[conductor]\n", "\n[conductor]\nelastic_modulus = 69.0e9\n"
            "thermal_expansion = 19.3e-6\n")
    f = tmp_path / "s.toml"

    def text(table, with_props=True):
        t = _span_text(table)
        return t.replace(*cond) if with_props else t

    f.write_text(text("length = 27.25\ntemperature = 40.0\n[span.reference]\n"
                      "temperature = 15.0\ntension_percent_rts = 20.0"))
    span = load_span(f)
    assert span.tension_n < 27840.0
    assert span.tension_n == pytest.approx(change_of_state_tension(
        span.conductor, 27.25, 27840.0, 15.0, 40.0), rel=1e-12)
    f.write_text(text("length = 27.25\ntemperature = 15.0\nruling_span = 300.0\n"
                      "[span.reference]\ntemperature = 15.0\ntension = 27840.0"))
    assert load_span(f).tension_n == pytest.approx(27840.0, rel=1e-9)
    for table, field in (("length = 27.25\ntension = 1.0\ncatenary_parameter = 1000.0",
                          "span.tension"),
                         ("length = 27.25", "span.tension"),
                         ("length = 27.25\ntension = 27840.0\n[span.reference]\n"
                          "temperature = 1.0\ntension = 1.0", "span.reference"),
                         ("length = 27.25\ntension_percent_rts = 120.0",
                          "span.tension_percent_rts")):
        f.write_text(text(table))
        with pytest.raises(SpanFileError, match=field):
            load_span(f)
    f.write_text(text("length = 27.25\ntemperature = 40.0\n[span.reference]\n"
                      "temperature = 15.0\ntension = 27840.0", with_props=False))
    with pytest.raises(SpanFileError, match="conductor.elastic_modulus"):
        load_span(f)


def test_terrain_category(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(_span_text("length = 27.25\ntension = 27840.0\nterrain_category = 3"))
    assert load_span(f).terrain_category == 3
    f.write_text(_span_text("length = 27.25\ntension = 27840.0\nterrain_category = 7"))
    with pytest.raises(SpanFileError, match="span.terrain_category"):
        load_span(f)
