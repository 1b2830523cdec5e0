"""Robust placement (issue 7)."""

import dataclasses

import numpy as np
import pytest

from sbopt.io.problem_file import load_problem
from sbopt.problems.evaluate import evaluate_layouts
from sbopt.problems.placement import Layouts
from sbopt.problems.robust import Uncertainty, evaluate_robust, scenarios, sensitivity
from sbopt.solvers.nsga2 import run_nsga2
from sbopt.solvers.settings import SolverSettings
from sbopt.solvers.slsqp import run_slsqp
from tests.conftest import PROBLEMS
from tests.problems.test_placement import problem, random_layouts

WORST = "max_clamp_strain_microstrain"


def test_a_set_with_one_member_equals_the_nominal_evaluation():
    p = problem(objectives=(WORST,))
    lay = random_layouts(p, 5)
    res = evaluate_robust(p, lay, Uncertainty(), (f"robust_{WORST}",))
    assert np.array_equal(res[f"robust_{WORST}"], evaluate_layouts(p, lay, (WORST,))[WORST])
    assert np.all(res[f"spread_{WORST}"] == 0) and not res["fragile"].any()


def test_band_edge_sensitivity_of_the_issue_case():
    """Issue 7: the optimum sits on a resonance pulled to 6.99 Hz just below the band's 7.11 Hz
    edge; starting the band at 0.99 m/s takes that resonance in: +32 % (154 -> 203 microstrain
    in the solid-beam strain of issue 7, 146 -> 193 in the outer-wire strain). The ratio is the
    physics: both strains are proportional to the loop slope at nearly the same frequency."""
    p = problem(objectives=(WORST,))
    lay = Layouts(np.array([[2.377]]), np.array([[2.377]]), np.array([[1]]), np.array([[1]]))
    unc = Uncertainty((("speed_min", (0.99,)),))
    res = evaluate_robust(p, lay, unc, (f"robust_{WORST}",))
    assert res[f"robust_{WORST}"][0] / res[WORST][0] == pytest.approx(203 / 154, abs=0.03)
    old = evaluate_robust(dataclasses.replace(p, strain_method="solid-beam"), lay, unc,
                          (f"robust_{WORST}",))
    # the solid beam now carries the exact 2 alpha^2 term, which lifts its high-frequency peaks
    assert old[f"robust_{WORST}"][0] == pytest.approx(203, abs=3)


def test_support_fixity_moves_the_worked_optimum():
    """Physics notes 5: with clamped ends the worked optimum (which parks a mode just below the
    1 m/s band edge) moves up by about half (154 -> 238 microstrain in the issue); a stiff
    rotational spring behaves like the clamp, a soft one like the pin."""
    p = problem(objectives=(WORST,))
    lay = Layouts(np.array([[2.377]]), np.array([[2.377]]), np.array([[1]]), np.array([[1]]))
    unc = Uncertainty((("supports", (0.0, 1.0, 1e6, np.inf)),))
    res = evaluate_robust(p, lay, unc, (f"robust_{WORST}",))
    assert res[f"robust_{WORST}"][0] / res[WORST][0] == pytest.approx(238 / 154, abs=0.04)
    per = {}
    for k in (1.0, 1e6, np.inf):
        q = dataclasses.replace(p, span=dataclasses.replace(
            p.span, support_rotational_stiffness_n_m_per_rad=k))
        per[k] = evaluate_layouts(q, lay, (WORST,))[WORST][0]
    assert per[1.0] == pytest.approx(res[WORST][0], rel=0.01)
    assert per[1e6] == pytest.approx(per[np.inf], rel=0.01)


def test_robust_optimum_beats_the_fragile_nominal_optimum():
    """Issue 7: over the band-edge range, the robust optimum's worst case is no worse than the
    nominal optimum's, and the nominal optimum is flagged as fragile."""
    unc = Uncertainty((("speed_min", (0.95, 0.99)),), position_tolerance_m=0.01)
    nominal = problem(objectives=(WORST,))
    opt = run_slsqp(nominal, SolverSettings(algorithm="slsqp", starts=2, seed=2))
    robust = dataclasses.replace(problem(objectives=(f"robust_{WORST}",)), uncertainty=unc)
    rob = run_nsga2(robust, SolverSettings(population=16, generations=8, seed=3))
    from sbopt.problems.design_space import layouts_of

    (_, lay_nom), = layouts_of(robust, opt.designs)
    (_, lay_rob), = layouts_of(robust, rob.designs[:1])
    both = Layouts(*(np.vstack([getattr(lay_nom, k), getattr(lay_rob, k)])
                     for k in ("end_a_m", "end_b_m", "flip_a", "flip_b")))
    res = evaluate_robust(robust, both, unc, (f"robust_{WORST}",))
    assert res[f"robust_{WORST}"][1] <= res[f"robust_{WORST}"][0]
    assert res["fragile"][0] == 1.0


def test_scenarios_one_at_a_time_and_joint():
    unc = Uncertainty((("tension_percent_rts", (18.0, 22.0)), ("strouhal_number", (0.185,))))
    assert scenarios(unc) == [{}, {"tension_percent_rts": 18.0},
                              {"tension_percent_rts": 22.0}, {"strouhal_number": 0.185}]
    joint = scenarios(dataclasses.replace(unc, combination="joint"))
    assert len(joint) == 3 * 2  # each input at its nominal value too
    assert all(s in joint for s in scenarios(unc))


def test_percentile_is_no_larger_than_the_worst_case():
    p = problem(objectives=(WORST,))
    lay = random_layouts(p, 3)
    vals = (("tension_percent_rts", (17.0, 19.0, 21.0, 23.0)),)
    worst = evaluate_robust(p, lay, Uncertainty(vals), (f"robust_{WORST}",))
    pct = evaluate_robust(p, lay, Uncertainty(vals, percentile=60), (f"robust_{WORST}",))
    assert np.all(pct[f"robust_{WORST}"] <= worst[f"robust_{WORST}"] + 1e-12)


def test_sensitivity_rows():
    p = problem(objectives=(WORST,))
    lay = Layouts(np.array([[2.377]]), np.array([[2.377]]), np.array([[1]]), np.array([[1]]))
    unc = Uncertainty((("speed_min", (0.99,)), ("bending_stiffness", (1300.0,))),
                      position_tolerance_m=0.01)
    rows = sensitivity(p, lay, unc, (WORST,))
    inputs = [r["input"] for r in rows]
    assert inputs == ["nominal", "speed_min", "bending_stiffness", "position_tolerance",
                      "joint worst"]
    assert rows[-1][WORST] >= max(r[WORST] for r in rows[:-1]) - 1e-9


def test_the_shipped_robust_problem_parses():
    pf = load_problem(PROBLEMS / "thesis-test-span-robust.toml")
    u = pf.problem.uncertainty
    assert dict(u.values)["speed_min"] == (0.95, 0.99) and u.position_tolerance_m == 0.01
    assert "robust_max_clamp_strain_microstrain" in pf.problem.objectives


def test_corner_scenarios():
    unc = Uncertainty((("tension_percent_rts", (18.0, 20.0, 22.0)), ("strouhal_number", (0.185,))),
                      combination="corners")
    sc = scenarios(unc)
    assert len(sc) == 1 + 4 - 0 and {"tension_percent_rts": 18.0, "strouhal_number": 0.185} in sc
    assert {"tension_percent_rts": 22.0} in sc and {"tension_percent_rts": 20.0} not in sc


def test_damping_law_as_an_uncertain_choice():
    """Issue 7: the conductor damping law itself is uncertain (the choice of law alone moves
    results a lot; domain notes)."""
    from sbopt.physics.span_model.damping import ThesisSelfDamping
    from sbopt.physics.wind.self_damping import PowerLawSelfDamping
    from sbopt.problems.robust import scenario_problem

    p = problem(objectives=(WORST,))
    q = scenario_problem(p, {"damping_law": "noiseux-1991"})
    assert isinstance(q.excitation.damping, PowerLawSelfDamping)
    assert isinstance(scenario_problem(p, {"damping_law": "thesis-eq-2.8"}).excitation.damping,
                      ThesisSelfDamping)
    lay = Layouts(np.array([[2.377]]), np.array([[2.377]]), np.array([[1]]), np.array([[1]]))
    unc = Uncertainty((("damping_law", ("thesis-eq-2.8",)),))
    res = evaluate_robust(p, lay, unc, (f"robust_{WORST}",))
    law_alone = evaluate_layouts(scenario_problem(p, {"damping_law": "thesis-eq-2.8"}), lay,
                                 (WORST,))[WORST]
    assert res[f"robust_{WORST}"][0] == pytest.approx(max(res[WORST][0], law_alone[0]))


def test_suspension_clamp_scenario_follows_the_tension_and_the_shipped_set_uses_it():
    """Issue 30: the shipped robust set spans pinned (nominal) to the suspension clamp; in a
    tension scenario of a suspension-clamp span the spring follows the tension."""
    from sbopt.physics.span_model.span import suspension_clamp_stiffness, with_supports
    from sbopt.problems.robust import scenario_problem

    pf = load_problem(PROBLEMS / "thesis-test-span-robust.toml")
    assert dict(pf.problem.uncertainty.values)["supports"] == ("suspension-clamp",)
    p = pf.problem
    clamp = scenario_problem(p, {"supports": "suspension-clamp"})
    assert clamp.span.supports == "suspension-clamp"
    p2 = dataclasses.replace(p, span=with_supports(p.span, "suspension-clamp"))
    hot = scenario_problem(p2, {"tension": 20000.0})
    assert hot.span.support_rotational_stiffness_n_m_per_rad == pytest.approx(
        suspension_clamp_stiffness(p.span.conductor, 20000.0))


@pytest.mark.parametrize("minimise", [["damper_count", "robust_max_clamp_strain_microstrain"],
                                      ["max_clamp_strain_microstrain",
                                       "robust_max_clamp_strain_microstrain"]])
def test_robust_placement_with_a_free_damper_count_end_to_end(tmp_path, minimise):
    """Issue 30 section 3: a robust problem with dampers_per_end = [0, 2] optimises, is
    summarised (robust columns per damper count) and runs in a sweep, both with the damper
    count as an objective and without."""
    from sbopt.io.problem_file import load_problem
    from sbopt.io.sweep_file import load_sweep
    from sbopt.run.optimise import optimise, summary
    from sbopt.run.sweep import load_records, run_sweep

    text = (PROBLEMS / "thesis-test-span-robust.toml").read_text()
    for old, new in (('span = "', f'span = "{PROBLEMS}/'),
                     ("dampers_per_end = 1", "dampers_per_end = [0, 2]"),
                     ('minimise = ["max_clamp_strain_microstrain", '
                      '"robust_max_clamp_strain_microstrain"]',
                      "minimise = " + repr(minimise).replace("'", '"')),
                     ("population = 24", "population = 10"), ("generations = 12",
                                                              "generations = 2")):
        assert old in text, old
        text = text.replace(old, new)
    text += "\n[constraints]\nrobust_max_clamp_strain_microstrain = 400.0\n"
    (tmp_path / "p.toml").write_text(text)
    pf = load_problem(tmp_path / "p.toml")
    _, front, base = optimise(pf)
    s = summary(pf, front, base)
    counts = {len(it["ends"]) for it in s["front"]} | {len(b["ends"])
                                                        for b in s["baselines"].values()}
    assert len(counts) > 1  # layouts of several counts were summarised together
    assert s["recommendation"]["meets_limits"] and "robust" in s["recommendation"]["design"]
    sweep = tmp_path / "s.toml"
    sweep.write_text('base = "p.toml"\n[grid]\n"span.tension_percent_rts" = [18.0, 22.0]\n')
    out = tmp_path / "run"
    run_sweep(load_sweep(sweep), out, tmp_path)
    recs = load_records(out)
    assert len(recs) == 2 and all(r["status"] == "done" for r in recs.values()), [
        r.get("error") for r in recs.values()]
