"""Problem files: shipped examples parse; bad input names the field (issue 3)."""

import copy
import tomllib

import pytest

from sbopt.io.problem_file import load_problem, parse_problem
from sbopt.io.span_file import SpanFileError
from sbopt.physics.span_model.damping import ThesisSelfDamping
from tests.conftest import PROBLEMS

SHIPPED = sorted(p for p in PROBLEMS.glob("*.toml")
                 if "span" in tomllib.loads(p.read_text()) and
                 isinstance(tomllib.loads(p.read_text())["span"], str))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_problems_parse(path):
    pf = load_problem(path)
    assert pf.problem.objectives and len(pf.digest) == 64
    lo, hi = pf.problem.position_bounds_m()
    assert 0 < lo < hi


def test_the_three_issue_problems_are_shipped():
    names = {p.stem for p in SHIPPED}
    assert {"thesis-test-span-placement", "thesis-366m-point-force",
            "thesis-366m-distributed"} <= names
    pf = load_problem(PROBLEMS / "thesis-366m-point-force.toml")
    assert pf.problem.excitation.amplitude_n == 370.9
    assert load_problem(PROBLEMS / "thesis-366m-distributed.toml").problem.excitation.kind == \
        "distributed"


def base():
    data = tomllib.loads((PROBLEMS / "thesis-test-span-placement.toml").read_text())
    return data


def parse(data):
    return parse_problem(data, "p.toml", PROBLEMS)


def test_inline_span_and_damper_type():
    span = tomllib.loads((PROBLEMS / "thesis-test-span-27840N.toml").read_text())
    data = base()
    del data["span"]
    data.update({k: span[k] for k in ("conductor", "span")})
    damper = copy.deepcopy(span["dampers"][0])
    del damper["position"]
    data["damper"] = damper
    data["excitation"]["damping"] = {"law": "thesis-eq-2.8"}
    pf = parse(data)
    assert pf.problem.span.length_m == 27.25
    assert isinstance(pf.problem.excitation.damping, ThesisSelfDamping)


BAD = [
    (lambda d: d.update(colour="red"), "colour", "unknown key"),
    (lambda d: d["objectives"].update(minimise=["max_fun"]), "objectives.minimise[0]",
     "unknown metric"),
    (lambda d: d["constraints"].update(max_joy=1.0), "constraints.max_joy", "unknown metric"),
    (lambda d: d["wind"]["sub_bands"].update(low=[0.5, 3.0]), "wind.sub_bands.low", "inside"),
    (lambda d: d["wind"].update(speed_max=0.5), "wind.speed_max", "must exceed"),
    (lambda d: d["excitation"].update(position=2.0), "excitation.position",
     "installation window"),
    (lambda d: d["excitation"].update(kind="gust"), "excitation.kind", "one of"),
    (lambda d: d["design"].update(dampers_per_end=[2, 1]), "design.dampers_per_end", "[min"),
    (lambda d: d["design"].update(arrangement="mirror"), "design.arrangement", "one of"),
    (lambda d: d["design"].update(position_max=0.2), "design.position_max", "empty"),
    (lambda d: d["solver"].update(algorithm="slsqp"), "solver.objective", "one objective"),
    (lambda d: d["solver"].update(population=2), "solver.population", ">= 4"),
    (lambda d: d.update(damper={"model": "lumped", "position": 1.0}), "damper.position",
     "no position"),
    (lambda d: d["objectives"].update(minimise=["damper_count"]), "objectives.minimise",
     "range"),
    (lambda d: d["design"].update(dampers_per_end=0), "design.dampers_per_end", "[0, 3]"),
    (lambda d: d["design"].update(dampers_per_end=[0, 0]), "design.dampers_per_end", "max >= 1"),
    (lambda d: d["objectives"].update(strain_method="outer"), "objectives.strain_method",
     "one of"),
    (lambda d: d["objectives"].update(strain_convention="rms"), "objectives.strain_convention",
     "one of"),
    (lambda d: d.update(uncertainty={"supports": ["hinged"]}), "uncertainty.supports",
     '"pinned", "suspension-clamp", "clamped"'),
    (lambda d: d["design"].update(position_min=0.1), "design.position_min",
     "boundary layer (sqrt(EI/T) = 0.24 m here)"),
    (lambda d: d["objectives"].update(grid_amplitude="large"), "objectives.grid_amplitude",
     '"resonance" or a number'),
    (lambda d: d["objectives"].update(grid_amplitude=50.0), "objectives.grid_amplitude",
     "[0.0001, 10]"),
]


@pytest.mark.parametrize("mutate,field,text", BAD, ids=[b[1] for b in BAD])
def test_bad_problem_names_the_field(mutate, field, text):
    data = base()
    mutate(data)
    with pytest.raises(SpanFileError) as err:
        parse(data)
    assert err.value.field == field and text in str(err.value)


def test_grid_amplitude_defaults_to_the_resonance():
    """objectives.grid_amplitude: "resonance" (default) or a peak-to-peak amplitude over D."""
    assert parse(base()).problem.grid_amplitude == "resonance"
    data = base()
    data["objectives"]["grid_amplitude"] = 0.01
    assert parse(data).problem.grid_amplitude == 0.01


def test_strain_keys_supports_and_a_count_range_from_zero():
    data = base()
    data["objectives"].update(strain_method="boundary-layer", strain_convention="peak-to-peak")
    data["design"]["dampers_per_end"] = [0, 3]
    data["uncertainty"] = {"supports": ["pinned", "clamped", 5000.0]}
    data["objectives"]["minimise"] = ["max_clamp_strain_microstrain",
                                      "robust_max_clamp_strain_microstrain"]
    p = parse(data).problem
    assert p.strain_method == "boundary-layer" and p.strain_convention == "peak-to-peak"
    assert p.design.count_range == (0, 3)
    assert dict(p.uncertainty.values)["supports"] == (0.0, float("inf"), 5000.0)


def test_outer_wire_default_needs_the_stranding():
    data = base()
    del data["span"]
    span = tomllib.loads((PROBLEMS / "thesis-test-span-27840N.toml").read_text())
    del span["conductor"]["layers"]
    data.update({k: span[k] for k in ("conductor", "span", "dampers")})
    with pytest.raises(SpanFileError, match="stranding") as err:
        parse(data)
    assert err.value.field == "objectives.strain_method"
    data["objectives"]["strain_method"] = "solid-beam"
    assert parse(data).problem.strain_method == "solid-beam"


def test_missing_span_file(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('span = "nowhere.toml"\n')
    with pytest.raises(SpanFileError, match="cannot read"):
        load_problem(p)


def _line_base():
    return tomllib.loads((PROBLEMS / "line-drake-base.toml").read_text())


@pytest.mark.parametrize("mutate,field,text", [
    (lambda d: d["excitation"].update(height_above_ground=15.0),
     "excitation.height_above_ground", "en-1991-1-4"),
    (lambda d: d["excitation"].update(turbulence_model="en-1991-1-4"),
     "excitation.height_above_ground", "mean height"),
    (lambda d: d["excitation"].update(turbulence_model="en-1991-1-4",
                                      height_above_ground=-3.0),
     "excitation.height_above_ground", "> 0"),
    (lambda d: d["excitation"].update(turbulence_model="windy"),
     "excitation.turbulence_model", "must be one of"),
    (lambda d: d["excitation"].update(turbulence_intensity="windy"),
     "excitation.turbulence_intensity", '"terrain"'),
    (lambda d: d["excitation"].update(turbulence_intensity=0.12, height_above_ground=15.0),
     "excitation.height_above_ground", "only with"),
    (lambda d: d["excitation"].update(turbulence_intensity=12.0),
     "excitation.turbulence_intensity", "fraction"),
    (lambda d: d["excitation"].update(wind_power_curve="rawlins-1983"),
     "excitation.turbulence_intensity", "cigre curves only"),
], ids=["height-with-tb273", "en-without-height", "negative-height", "unknown-model", "word",
        "height-with-number", "percent", "other-curve"])
def test_bad_turbulence_names_the_field(mutate, field, text):
    data = _line_base()
    mutate(data)
    with pytest.raises(SpanFileError) as err:
        parse(data)
    assert err.value.field == field and text in str(err.value)


def test_turbulence_from_terrain_equals_the_number_it_stands_for():
    """`turbulence_intensity = "terrain"` is TB 273's typical intensity of the span's category
    (0.25 for category 3) by default, or EN 1991-1-4 Eq 4.7 at the given height with
    turbulence_model = "en-1991-1-4"; stated in the outputs, and reduces the EBM's worst
    strain as the number does; the EBM's default without the key is "terrain"; 0 is smooth
    flow."""
    import numpy as np

    from sbopt.problems.evaluator import evaluate_nominal
    from sbopt.problems.placement import Layouts
    from sbopt.run.optimise import excitation_definition

    data = _line_base()
    data["span"]["terrain_category"] = 3
    data["design"]["dampers_per_end"] = 1
    data["objectives"]["minimise"] = ["max_clamp_strain_microstrain"]
    data["solver"] = {"algorithm": "slsqp"}
    terrain = parse(data).problem
    assert terrain.excitation.turbulence_intensity == 0.25
    text = excitation_definition(terrain)
    assert "TB 273 terrain category 3" in text and "typical" in text
    default = copy.deepcopy(data)
    del default["excitation"]["turbulence_intensity"]
    assert parse(default).problem.excitation.turbulence_intensity == 0.25
    en = copy.deepcopy(data)
    en["excitation"].update(turbulence_model="en-1991-1-4", height_above_ground=15.0)
    iu = 1 / np.log(15.0 / 0.05)  # TB 273 category 3 -> EN 1991-1-4 II, z0 = 0.05 m, 15 m
    assert parse(en).problem.excitation.turbulence_intensity == pytest.approx(iu, rel=1e-12)
    assert "EN 1991-1-4" in excitation_definition(parse(en).problem)
    numeric = copy.deepcopy(data)
    numeric["excitation"]["turbulence_intensity"] = 0.25
    smooth = copy.deepcopy(numeric)
    smooth["excitation"]["turbulence_intensity"] = 0.0
    layouts = Layouts(np.array([[1.2]]), np.array([[1.2]]), np.array([[1]]), np.array([[1]]))
    metric = "max_clamp_strain_microstrain"
    a = evaluate_nominal(terrain, layouts, (metric,))[metric]
    b = evaluate_nominal(parse(numeric).problem, layouts, (metric,))[metric]
    c = evaluate_nominal(parse(smooth).problem, layouts, (metric,))[metric]
    assert a == pytest.approx(b, rel=1e-12)
    assert a[0] < c[0]
    assert "smooth flow" in excitation_definition(parse(smooth).problem)
