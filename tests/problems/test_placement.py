"""Placement problems: band worst case, batching, baselines, geometry (issue 3)."""

import dataclasses

import numpy as np
import pytest

from sbopt.io.span_file import load_span
from sbopt.physics.span_model.damping import ThesisSelfDamping
from sbopt.physics.span_model.response import DistributedForce, PointForce, harmonic_response
from sbopt.problems import evaluator as ev_mod
from sbopt.problems import placement as pl
from sbopt.problems.baselines import baselines, evaluate_baselines, one_damper_sweep
from sbopt.problems.design_space import evaluate_designs, layouts_of, variables
from sbopt.problems.evaluate import evaluate_layouts
from sbopt.problems.placement import (Design, Excitation, Layouts, NaNObjectiveError,
                                      PlacementProblem, flipped)
from tests.conftest import PROBLEMS

TEST_SPAN = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
SPAN_366 = load_span(PROBLEMS / "thesis-366m-two-dampers.toml")
OBJS = ("max_clamp_strain_microstrain", "max_damper_clamp_strain_microstrain",
        "max_amplitude_over_diameter", "max_clamp_strain_high_microstrain")


def problem(span=TEST_SPAN, force=20.0, **kw):
    kw.setdefault("objectives", OBJS)
    return PlacementProblem(span.with_dampers(()), TEST_SPAN.dampers[0],
                            excitation=kw.pop("excitation", Excitation(amplitude_n=force)), **kw)


def random_layouts(p, n, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = p.position_bounds_m()
    return Layouts(rng.uniform(lo, hi, (n, 1)), rng.uniform(lo, hi, (n, 1)),
                   rng.integers(0, 2, (n, 1)), rng.integers(0, 2, (n, 1)))


@pytest.mark.parametrize("span,force", [(TEST_SPAN, 20.0), (SPAN_366, 370.9)],
                         ids=["27.25m", "366m"])
def test_worst_case_does_not_depend_on_the_grid(span, force):
    """Issue 3: refining the frequency grid 4x changes every band objective by under 1 %."""
    p = problem(span, force)
    lay = random_layouts(p, 40)
    base = evaluate_layouts(p, lay)
    fine = evaluate_layouts(p, lay, grid_hz=p.frequency_grid_hz(p.grid_factor / 4))
    for name in OBJS:
        assert np.max(np.abs(fine[name] / base[name] - 1)) < 0.01, name
    # without the peak refinement the plain grid misses peaks by several per cent
    plain = evaluate_layouts(p, lay, refine=False)
    assert np.max(np.abs(plain[OBJS[0]] / fine[OBJS[0]] - 1)) > 0.01


def _with_the_layout(span):
    """The span with the dampers of the layout (2.1 m from x = 0 flipped, 1.4 m from x = L)."""
    d = TEST_SPAN.dampers[0]
    return span.with_dampers((dataclasses.replace(flipped(d), position_m=2.1),
                              dataclasses.replace(d, position_m=27.25 - 1.4)))


def test_metrics_agree_with_the_single_span_response():
    """The batched metrics equal a direct single-span computation on the same grid."""
    p = problem(objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter",
                            "max_damper_clamp_strain_microstrain",
                            "max_damper_clamp_displacement_mm"))
    lay = Layouts(np.array([[2.1]]), np.array([[1.4]]), np.array([[1]]), np.array([[0]]))
    grid = p.frequency_grid_hz()
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)
    span = _with_the_layout(TEST_SPAN)
    r = harmonic_response(span, grid, PointForce(13.625, 20.0))
    strain = r.suspension_strain().max(axis=1).max() * 1e6
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(strain, rel=1e-9)
    amp = r.antinode_amplitude_m.max() / span.conductor.diameter_m
    assert got["max_amplitude_over_diameter"][0] == pytest.approx(amp, rel=1e-9)
    dcs = max(r.damper_clamp_strain(0).max(), r.damper_clamp_strain(1).max()) * 1e6
    assert got["max_damper_clamp_strain_microstrain"][0] == pytest.approx(dcs, rel=1e-6)
    disp = max(np.abs(r.clamp_dofs(i)[:, 0]).max() for i in (0, 1)) * 1e3
    assert got["max_damper_clamp_displacement_mm"][0] == pytest.approx(disp, rel=1e-9)


def test_distributed_excitation_agrees_with_the_single_span_response():
    p = problem(SPAN_366, excitation=Excitation(kind="distributed", amplitude_n_per_m=1.5),
                objectives=("max_clamp_strain_microstrain",))
    lay = Layouts(np.array([[2.7]]), np.array([[1.15]]), np.array([[0]]), np.array([[0]]))
    grid = p.frequency_grid_hz()[::7]
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)
    r = harmonic_response(SPAN_366, grid, DistributedForce(1.5))
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(
        r.suspension_strain().max() * 1e6, rel=1e-9)


def test_batch_results_do_not_depend_on_batch_composition():
    p = problem()
    lay = random_layouts(p, 12, seed=3)
    together = evaluate_layouts(p, lay)
    for i in (0, 5, 11):
        one = Layouts(lay.end_a_m[i:i + 1], lay.end_b_m[i:i + 1], lay.flip_a[i:i + 1],
                      lay.flip_b[i:i + 1])
        alone = evaluate_layouts(p, one)
        for name in OBJS:
            assert alone[name][0] == pytest.approx(together[name][i], rel=1e-12)


def test_damper_blocks_are_each_variants_own_clamp_stiffness():
    """The evaluator computes the end-B dampers as mirror images (S K S, S = diag(1, -1)) of
    the end-A ones: each block must equal that damper's own clamp stiffness, turned round or
    not, with its inboard arm towards mid-span (+1 at end A, -1 at end B)."""
    p = problem()
    lay = Layouts(np.array([[1.0], [1.2]]), np.array([[1.1], [0.9]]),
                  np.array([[0], [1]]), np.array([[1], [0]]))
    ev = ev_mod._Evaluator(p, lay)
    omega = 2.0 * np.pi * np.geomspace(5.0, 60.0, 40)[None, :]
    got = ev.blocks(omega)  # (2, F, 2 dampers, 2, 2)
    d, t = p.damper, flipped(p.damper)
    assert d.inboard != d.outboard  # an asymmetric damper, so turning it round matters
    expect = [[d.clamp_stiffness(omega[0], 1), t.clamp_stiffness(omega[0], -1)],
              [t.clamp_stiffness(omega[0], 1), d.clamp_stiffness(omega[0], -1)]]
    for b in range(2):
        for j in range(2):
            assert np.max(np.abs(got[b, :, j] - expect[b][j])) <= 1e-12 * np.max(
                np.abs(expect[b][j]))
    # and at frequencies of each layout's own (the peak refinement's)
    omega = 2.0 * np.pi * np.stack([np.geomspace(5.0, 60.0, 7), np.geomspace(6.0, 40.0, 7)])
    got = ev.blocks(omega)
    for b, (first, second) in enumerate([(d, t), (t, d)]):
        for j, (damper, sign) in enumerate([(first, 1), (second, -1)]):
            want = damper.clamp_stiffness(omega[b], sign)
            assert np.max(np.abs(got[b, :, j] - want)) <= 1e-12 * np.max(np.abs(want))


def test_self_damping_law_in_a_problem():
    p = problem(excitation=Excitation(amplitude_n=20.0, damping=ThesisSelfDamping()),
                objectives=("max_clamp_strain_microstrain",))
    lay = random_layouts(p, 3)
    m = evaluate_layouts(p, lay)["max_clamp_strain_microstrain"]
    assert np.all(np.isfinite(m)) and np.all(m > 0)


def test_symmetric_design_space_mirrors_the_ends():
    p = problem(design=Design(arrangement="symmetric", dampers_per_end=2, min_spacing_m=0.2))
    names = [v.name for v in variables(p)]
    assert names == ["s0", "s1", "fs0", "fs1"]
    (idx, lay), = layouts_of(p, [{"s0": 1.0, "s1": 2.5, "fs0": 1, "fs1": 0}])
    assert np.array_equal(lay.end_a_m, lay.end_b_m) and np.array_equal(lay.flip_a, lay.flip_b)


def test_count_variable_groups_designs():
    p = problem(design=Design(dampers_per_end=(1, 2)), objectives=("max_clamp_strain_microstrain",
                                                                    "damper_count"))
    assert [v.name for v in variables(p)][-1] == "n"
    designs = [{"a0": 1.0, "a1": 2.0, "b0": 1.2, "b1": 2.6, "fa0": 0, "fa1": 0, "fb0": 0,
                "fb1": 0, "n": n} for n in (1, 2, 1)]
    ev = evaluate_designs(p, designs)
    assert list(ev.metrics["damper_count"]) == [2.0, 4.0, 2.0]


def test_geometry_constraints():
    p = problem(design=Design(dampers_per_end=2, min_spacing_m=0.5))
    # heavy arm (0.30 m) turned towards the support at 0.2 m: reaches 0.1 m past it
    lay = Layouts(np.array([[0.2, 3.0]]), np.array([[1.0, 3.0]]), np.array([[1, 0]]),
                  np.array([[0, 0]]))
    assert evaluate_layouts(p, lay)["geometry_violation_m"][0] == pytest.approx(0.1)
    # two dampers 0.8 m apart at one end: arms 0.30 + 0.22 leave a 0.28 m gap < 0.5 m
    lay = Layouts(np.array([[1.0, 1.8]]), np.array([[1.0, 3.0]]), np.array([[0, 0]]),
                  np.array([[0, 0]]))
    assert evaluate_layouts(p, lay)["geometry_violation_m"][0] == pytest.approx(0.5 - 0.28)


def test_baselines_follow_the_rules():
    """EPRI 70/80 % of the 7 m/s loop; thesis variants; asymmetric pair; both loop forms."""
    p = problem()
    base = {b.name: b for b in baselines(p)}
    loop7 = pl.loop_length_m(p, 7.0, "string")
    assert loop7 == pytest.approx(np.sqrt(27840 / 1.628) / (2 * 0.2 * 7 / 0.028143))
    assert base["epri-70pct-string"].end_a_m[0] == pytest.approx(0.7 * loop7)
    assert base["epri-80pct-taut-beam"].end_b_m[0] == pytest.approx(
        0.8 * pl.loop_length_m(p, 7.0, "taut-beam"))
    asym = base["thesis-asymmetric-heavy-to-end-string"]
    assert asym.end_a_m[0] == pytest.approx(0.6 * pl.loop_length_m(p, 2.0, "string"))
    assert asym.end_b_m[0] == pytest.approx(0.9 * loop7)
    # the template has its heavy arm inboard: heavy-to-end means flipped
    assert asym.flip_a == (1,) and base["thesis-asymmetric-heavy-to-mid-string"].flip_a == (0,)
    assert len(base) == 14
    ev = evaluate_baselines(p)
    assert all(np.isfinite(m["max_clamp_strain_microstrain"]) for _, m in ev)


def test_one_damper_sweep_of_figures_5_1_to_5_3():
    p = problem(objectives=("max_amplitude_over_diameter",))
    res = one_damper_sweep(p, 2.0, np.linspace(0.1, 1.0, 10))
    assert res["position_m"][-1] == pytest.approx(pl.loop_length_m(p, 2.0, "string"))
    assert res["max_amplitude_over_diameter"].shape == (10,)


def test_nan_objectives_fail_loudly(monkeypatch):
    p = problem(objectives=("max_clamp_strain_microstrain",))
    orig = ev_mod._Evaluator.solve

    def bad(self, f, *args, **kw):
        out = orig(self, f, *args, **kw)
        out["clamp_strain"] = out["clamp_strain"] * np.nan
        return out

    monkeypatch.setattr(ev_mod._Evaluator, "solve", bad)
    with pytest.raises(NaNObjectiveError):
        evaluate_layouts(p, random_layouts(p, 2))


def test_problems_are_picklable():
    import pickle

    p = problem()
    q = pickle.loads(pickle.dumps(p))
    assert q == p


def test_clamp_motion_limit_below_10_hz_as_a_sub_band_constraint():
    """Vendor practice: 2 mm clamp motion below 10 Hz. 10 Hz is 1.41 m/s for Drake at S = 0.2:
    a sub-band [1, 1.41] m/s gives max_damper_clamp_displacement_below10hz_mm."""
    from sbopt.problems.placement import WindBand

    v10 = 10.0 * 0.028143 / 0.2
    p = problem(wind=WindBand(sub_bands=(("below10hz", 1.0, v10), ("above10hz", v10, 7.0))),
                objectives=("max_damper_clamp_displacement_below10hz_mm",
                            "max_damper_clamp_displacement_above10hz_mm",
                            "max_damper_clamp_displacement_mm"))
    assert "max_damper_clamp_displacement_below10hz_mm" in p.metric_names()
    m = evaluate_layouts(p, random_layouts(p, 4))
    both = np.maximum(m["max_damper_clamp_displacement_below10hz_mm"],
                      m["max_damper_clamp_displacement_above10hz_mm"])
    assert np.allclose(both, m["max_damper_clamp_displacement_mm"], rtol=0.01)


def test_ebm_excitation_matches_the_direct_energy_balance():
    """Issue 5: placement problems accept the EBM (one-way) as their excitation."""
    from sbopt.physics.wind.ebm import ebm_one_way
    from sbopt.physics.wind.self_damping import as_power_law
    from sbopt.physics.wind.wind_power import CURVES

    p = problem(SPAN_366, excitation=Excitation(kind="ebm", wind_power_curve="pon-1989",
                                                coupling="one-way"),
                objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter"))
    lay = Layouts(np.array([[2.7]]), np.array([[1.15]]), np.array([[0]]), np.array([[0]]))
    grid = p.frequency_grid_hz()[::9]
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)
    r = ebm_one_way(SPAN_366, grid, CURVES["pon-1989"],
                    as_power_law(p.excitation.damping, SPAN_366.conductor))
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(r.clamp_strain.max() * 1e6,
                                                                   rel=1e-6)
    assert got["max_amplitude_over_diameter"][0] == pytest.approx(
        r.amplitude_m.max() / SPAN_366.conductor.diameter_m, rel=1e-6)


def test_fatigue_metrics_of_a_layout():
    from sbopt.problems.placement import Fatigue

    p = problem(SPAN_366, excitation=Excitation(kind="ebm"), fatigue=Fatigue(2.0, 4.0),
                objectives=("fatigue_damage_per_year", "fatigue_life_years"))
    m = evaluate_layouts(p, random_layouts(p, 3))
    assert np.all(m["fatigue_damage_per_year"] > 0)
    assert np.allclose(m["fatigue_life_years"] * m["fatigue_damage_per_year"], 1.0)
    bare = problem(SPAN_366, excitation=Excitation(kind="ebm"), fatigue=Fatigue(2.0, 4.0),
                   objectives=("fatigue_damage_per_year",))
    far = Layouts(np.array([[4.6]]), np.array([[4.6]]), np.array([[1]]), np.array([[1]]))
    assert evaluate_layouts(bare, far)["fatigue_damage_per_year"][0] > 0


def test_bare_span_is_a_candidate_and_a_baseline():
    """Issue 10: "does this span need a damper at all?" A count range from 0 makes the bare
    span a design and a baseline; its metrics equal the bare span's own response."""
    p = problem(design=Design(dampers_per_end=(0, 2)),
                objectives=("max_clamp_strain_microstrain", "damper_count"))
    names = [b.name for b in baselines(p)]
    assert "bare-span" in names
    bare = Layouts(np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 0), np.int64),
                   np.zeros((1, 0), np.int64))
    grid = p.frequency_grid_hz()
    got = evaluate_layouts(p, bare, grid_hz=grid, refine=False)
    r = harmonic_response(TEST_SPAN.with_dampers(()), grid, PointForce(13.625, 20.0))
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(
        r.suspension_strain().max() * 1e6, rel=1e-9)
    assert got["damper_count"][0] == 0 and got["geometry_violation_m"][0] <= 0
    ev = evaluate_designs(p, [{"n": 0, "a0": 1.0, "b0": 1.0, "a1": 2.0, "b1": 2.0},
                              {"n": 1, "a0": 1.0, "b0": 1.0, "a1": 2.0, "b1": 2.0}])
    assert list(ev.metrics["damper_count"]) == [0.0, 2.0]
    # even a damper 1 m from each end cuts the worst case
    assert ev.objectives[0, 0] > 1.3 * ev.objectives[1, 0]


def test_clamped_supports_in_placement_agree_with_the_single_span_response():
    span = dataclasses.replace(TEST_SPAN, support_rotational_stiffness_n_m_per_rad=np.inf)
    p = problem(span, objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter"))
    lay = Layouts(np.array([[2.1]]), np.array([[1.4]]), np.array([[1]]), np.array([[0]]))
    grid = p.frequency_grid_hz()
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)
    r = harmonic_response(_with_the_layout(span), grid, PointForce(13.625, 20.0))
    assert np.all(r.support_slopes_rad == 0)  # clamped: the strain comes from the curvature
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(
        r.suspension_strain().max() * 1e6, rel=1e-9)
    assert got["max_amplitude_over_diameter"][0] == pytest.approx(
        r.antinode_amplitude_m.max() / span.conductor.diameter_m, rel=1e-9)


def test_refined_amplitude_is_exact_at_the_band_maximum():
    """The grid uses the fast lower bound of max |w| only to locate peaks; the reported band
    maximum is exact: equal to the single-span response on a very fine grid around it."""
    p = problem(objectives=("max_amplitude_over_diameter",))
    lay = Layouts(np.array([[2.1]]), np.array([[1.4]]), np.array([[1]]), np.array([[0]]))
    got = evaluate_layouts(p, lay)["max_amplitude_over_diameter"][0]
    exact_grid = evaluate_layouts(p, lay, grid_hz=p.frequency_grid_hz(p.grid_factor / 8),
                                  refine=False)["max_amplitude_over_diameter"][0]
    assert got >= exact_grid * (1 - 1e-6)
    assert got == pytest.approx(exact_grid, rel=2e-3)


def test_strain_convention_and_method_change_only_what_they_say():
    lay = random_layouts(problem(), 3)
    base = evaluate_layouts(problem(objectives=("max_clamp_strain_microstrain",)), lay)
    pp = evaluate_layouts(problem(objectives=("max_clamp_strain_microstrain",),
                                  strain_convention="peak-to-peak"), lay)
    assert np.allclose(pp["max_clamp_strain_microstrain"],
                       2 * base["max_clamp_strain_microstrain"], rtol=1e-12)
    sb = evaluate_layouts(problem(objectives=("max_clamp_strain_microstrain",),
                                  strain_method="solid-beam"), lay)
    assert not np.allclose(sb["max_clamp_strain_microstrain"],
                           base["max_clamp_strain_microstrain"], rtol=0.02)


@pytest.mark.parametrize("cname", ["cigre", "rawlins-1983"])
def test_coupled_ebm_excitation_matches_the_span_level_coupled_ebm(cname):
    """Issue 11: kind = "ebm" is the exact coupled form by default; the batched evaluator gives
    the span-level coupled EBM's strains, amplitudes, damper strains and damper power."""
    from sbopt.physics.wind.ebm import ebm_coupled
    from sbopt.physics.wind.self_damping import as_power_law
    from sbopt.physics.wind.wind_power import CURVES

    p = problem(SPAN_366, excitation=Excitation(kind="ebm", wind_power_curve=cname),
                objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter",
                            "max_damper_clamp_strain_microstrain", "max_damper_power_w"))
    assert p.excitation.coupling == "coupled"
    lay = Layouts(np.array([[2.7]]), np.array([[1.15]]), np.array([[0]]), np.array([[0]]))
    grid = p.frequency_grid_hz()[::7]
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)
    d = p.damper
    span = SPAN_366.with_dampers((dataclasses.replace(d, position_m=2.7),
                                  dataclasses.replace(d, position_m=SPAN_366.length_m - 1.15)))
    r = ebm_coupled(span, grid, CURVES[cname], as_power_law(p.excitation.damping,
                                                            SPAN_366.conductor))
    assert got["max_clamp_strain_microstrain"][0] == pytest.approx(r.clamp_strain.max() * 1e6,
                                                                   rel=1e-6)
    assert got["max_amplitude_over_diameter"][0] == pytest.approx(
        r.amplitude_m.max() / SPAN_366.conductor.diameter_m, rel=1e-6)
    assert got["max_damper_clamp_strain_microstrain"][0] == pytest.approx(
        r.damper_clamp_strain.max() * 1e6, rel=1e-6)
    assert got["max_damper_power_w"][0] == pytest.approx(r.damper_power_w.max(), rel=1e-6)


def test_damper_power_metric_equals_the_single_span_response():
    """max_damper_power_w (point force): the largest power one damper dissipates in the band,
    from the single-span response's damper_power_w of each damper (another code path)."""
    p = problem(objectives=("max_damper_power_w",))
    lay = Layouts(np.array([[2.1]]), np.array([[1.4]]), np.array([[1]]), np.array([[0]]))
    grid = p.frequency_grid_hz()
    got = evaluate_layouts(p, lay, grid_hz=grid, refine=False)["max_damper_power_w"][0]
    r = harmonic_response(_with_the_layout(TEST_SPAN), grid, PointForce(13.625, 20.0))
    want = max(r.damper_power_w(j).max() for j in range(2))
    assert got == pytest.approx(want, rel=1e-9) and got > 0


def test_rated_damper_power_is_a_constraint_with_its_safety_factor(tmp_path):
    """[constraints] damper_rated_power (W) with damper_power_safety_factor (default 1.5)
    becomes max_damper_power_w <= rated / factor; a factor without a rating is refused."""
    from sbopt.io.problem_file import load_problem
    from sbopt.io.span_file import SpanFileError

    base = (PROBLEMS / "thesis-366m-ebm.toml").read_text().replace(
        'span = "thesis-366m-two-dampers.toml"',
        f'span = "{(PROBLEMS / "thesis-366m-two-dampers.toml").as_posix()}"')
    f = tmp_path / "p.toml"
    f.write_text(base.replace("[constraints]", "[constraints]\ndamper_rated_power = 6.0"))
    prob = load_problem(f).problem
    assert ("max_damper_power_w", 4.0) in prob.constraints
    assert prob.damper_rated_power_w == 6.0 and prob.damper_power_safety_factor == 1.5
    f.write_text(base.replace("[constraints]", "[constraints]\ndamper_rated_power = 6.0\n"
                                               "damper_power_safety_factor = 2.0"))
    assert ("max_damper_power_w", 3.0) in load_problem(f).problem.constraints
    f.write_text(base.replace("[constraints]", "[constraints]\ndamper_power_safety_factor = 2"))
    with pytest.raises(SpanFileError, match="damper_rated_power"):
        load_problem(f)


def test_ebm_input_band_spans_the_curves_and_laws():
    """Issue 11 section 3: the chosen layout's worst case under each curve x law; the
    problem's own (curve, law) entry equals its nominal evaluation."""
    from sbopt.io.problem_file import load_problem
    from sbopt.physics.wind.self_damping import self_damping_law
    from sbopt.problems.evaluate import ebm_input_band

    p = load_problem(PROBLEMS / "thesis-366m-ebm.toml").problem
    p = dataclasses.replace(p, excitation=dataclasses.replace(
        p.excitation, damping=self_damping_law("noiseux-1991", p.span.conductor)))
    lay = Layouts(np.array([[2.7]]), np.array([[1.15]]), np.array([[0]]), np.array([[1]]))
    metric = "max_clamp_strain_microstrain"
    band = ebm_input_band(p, lay, metric, curves=["cigre", "rawlins-1983"],
                          laws=["noiseux-1991", "seppa-1971"])
    assert len(band) == 4 and set(band.curve) == {"cigre", "rawlins-1983"}
    own = band[(band.curve == "cigre") & (band.law == "noiseux-1991")][metric].iloc[0]
    assert own == pytest.approx(evaluate_layouts(p, lay, (metric,))[metric][0], rel=1e-12)
    # the inputs still move the answer (the field-calibrated laws agree at the calibration
    # point, so they spread less than laws anchored to one laboratory point did)
    assert band[metric].max() > 1.1 * band[metric].min()


def test_fatigue_life_with_the_coupled_ebm():
    """Fatigue (Miner, Weibull wind) works with the coupled EBM excitation."""
    from sbopt.problems.placement import Fatigue

    p = problem(SPAN_366, excitation=Excitation(kind="ebm"),
                objectives=("fatigue_life_years", "max_clamp_strain_microstrain"),
                fatigue=Fatigue())
    m = evaluate_layouts(p, random_layouts(p, 3))
    assert np.all(np.isfinite(m["fatigue_life_years"])) and np.all(m["fatigue_life_years"] > 0)


@pytest.mark.parametrize("coupling", ["coupled", "one-way"])
def test_ebm_amplitudes_at_the_wind_curves_limit_are_flagged(coupling):
    """Issue 11: where the wind still beats the losses at the end of its curve's valid range
    the amplitude stops there (a lower bound); placement outputs count those frequencies and
    the recommendation says so. A bare span with a weak self-damping law makes
    it happen (3e-3 of the thesis's k: zeta about 2e-5, just plausible); the thesis's law on the
    same span does not."""
    import warnings

    from sbopt.io.problem_file import parse_problem
    from sbopt.physics.wind.wind_power import curve
    from sbopt.run.optimise import baselines_table, summary

    doc = {"span": str(PROBLEMS / "thesis-test-span-27840N.toml"),
           "excitation": {"kind": "ebm", "wind_power_curve": "cigre", "coupling": coupling,
                          "damping": {"law": "power-law", "k": 3e-3 * 1.5e7, "l": 2.298,
                                      "m": 4.406, "n": 1.835}},
           "design": {"dampers_per_end": [0, 1]},
           "objectives": {"minimise": ["max_amplitude_over_diameter"]},
           "constraints": {"max_clamp_strain_microstrain": 150.0}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        weak = parse_problem(doc, "weak")
        doc["excitation"]["damping"] = {"law": "thesis-eq-2.8"}
        thesis = parse_problem(doc, "thesis")
    lay = next(b for b in baselines(weak.problem) if b.name == "bare-span").layouts()
    res = evaluate_layouts(weak.problem, lay)
    assert res["ebm_frequencies_at_curve_limit"][0] > 0
    # at the limit the amplitude is the curve's range end (1 D for CIGRE), no extrapolation
    assert res["max_amplitude_over_diameter"][0] == pytest.approx(
        curve("cigre").valid_range[1], rel=1e-6)
    assert evaluate_layouts(thesis.problem, lay)["ebm_frequencies_at_curve_limit"][0] == 0
    base = baselines_table(weak.problem)
    bare = base[base["name"] == "bare-span"]
    s = summary(weak, bare.iloc[:0], bare)  # the bare span is all there is to recommend
    assert s["recommendation"]["design"]["flags"]["ebm_frequencies_at_curve_limit"] > 0
    assert "lower bounds" in s["recommendation"]["reason"]


def test_amplitude_dependent_damping_matches_the_single_span_fixed_point():
    """Issue 16: the batched secant solution of the Eq 2.8 fixed point (thesis Eq 2.8,
    zeta from the antinode amplitude) equals the single-span response's own plain iteration
    run to 1e-13 (a separate code path), at every grid frequency, to 1e-8; and it is
    self-consistent: zeta = law(amplitude) to the documented tolerance."""
    law = ThesisSelfDamping()
    p = problem(objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter"),
                excitation=Excitation(amplitude_n=20.0, damping=law))
    lay = Layouts(np.array([[2.1]]), np.array([[1.4]]), np.array([[1]]), np.array([[0]]))
    grid = p.frequency_grid_hz()[::7]
    ev = ev_mod._Evaluator(p, lay)
    got = ev.solve(grid[None, :], {"amplitude_over_diameter", "clamp_strain"}, exact=True)
    span = _with_the_layout(TEST_SPAN)
    r = harmonic_response(span, grid, PointForce(13.625, 20.0), damping=law, tolerance=1e-13,
                          iteration="plain")
    amp = r.antinode_amplitude_m / span.conductor.diameter_m
    np.testing.assert_allclose(got["amplitude_over_diameter"][0], amp, rtol=1e-8)
    np.testing.assert_allclose(got["clamp_strain"][0], r.suspension_strain().max(axis=1) * 1e6,
                               rtol=1e-8)
    zeta = law.damping_ratio(grid, 2 * amp, span.tension_n)
    np.testing.assert_allclose(r.damping_ratio, zeta, rtol=1e-9)


def test_amplitude_dependent_grid_follows_the_local_bandwidth():
    """Issue 16: with Eq 2.8 the grid's step is grid_factor times the local damping ratio at
    the grid amplitude, not the band's smallest ratio everywhere. By default that amplitude is
    the bare span's resonant amplitude under the problem's force (the narrowest peak a layout
    can have): on the 366 m span with the thesis's 370.9 N, under 0.3x the frequencies of the
    grid at 0.01 D peak-to-peak (the grid of earlier releases, still there as
    grid_amplitude = 0.01). The worst case agrees with that small-amplitude grid refined 4x to 2e-3 (its own
    distance from it: 5e-4), and the small-amplitude grid with the uniform grid of its
    smallest ratio to 1e-3. A constant ratio keeps the uniform log grid exactly."""
    law = ThesisSelfDamping()
    p = problem(SPAN_366, 370.9, excitation=Excitation(amplitude_n=370.9, damping=law),
                objectives=("max_clamp_strain_microstrain", "max_amplitude_over_diameter"))
    small = dataclasses.replace(p, grid_amplitude=0.01)
    lo, hi = p.band_hz()
    for q in (p, small):
        grid = q.frequency_grid_hz()
        zeta = law.damping_ratio(grid, q.grid_amplitude_pp_over_d(grid), p.span.tension_n)
        ratio = np.diff(np.log(grid))
        assert np.all(ratio <= np.log1p(q.grid_factor * np.maximum(zeta[:-1], zeta[1:])) * 1.02)
        assert grid[0] == lo and grid[-1] == hi
    # the resonant amplitude: 2 A / D, A from zeta(A) A = F / (m L omega^2) (a power law)
    c = p.span.conductor
    f = np.array([lo, hi])
    k = law.damping_ratio(f, np.ones(2), p.span.tension_n)
    a = (370.9 / (c.mass_per_length_kg_m * p.span.length_m * (2 * np.pi * f) ** 2)
         / (k * (2 / c.diameter_m) ** law.beta)) ** (1 / (1 + law.beta))
    np.testing.assert_allclose(p.grid_amplitude_pp_over_d(f), 2 * a / c.diameter_m, rtol=1e-9)
    assert p.frequency_grid_hz().size < 0.3 * small.frequency_grid_hz().size
    zeta = law.damping_ratio(small.frequency_grid_hz(), 0.01, p.span.tension_n)
    uniform = np.geomspace(lo, hi, int(np.ceil(np.log(hi / lo) / np.log1p(
        p.grid_factor * zeta.min()))) + 1)
    lay = random_layouts(p, 12)
    base = evaluate_layouts(p, lay)
    old = evaluate_layouts(small, lay)
    fine = evaluate_layouts(small, lay, grid_hz=small.frequency_grid_hz(p.grid_factor / 4))
    flat = evaluate_layouts(small, lay, grid_hz=uniform)
    for name in p.objectives:
        assert np.max(np.abs(base[name] / fine[name] - 1)) < 2e-3, name
        assert np.max(np.abs(old[name] / fine[name] - 1)) < 1e-3, name
        assert np.max(np.abs(flat[name] / old[name] - 1)) < 1e-3, name
    c = problem(SPAN_366, 370.9)
    lo, hi = c.band_hz()
    g = c.frequency_grid_hz()
    np.testing.assert_array_equal(g, np.geomspace(lo, hi, g.size))


def test_resonant_grid_holds_on_an_optimised_front():
    """Issue 16: an optimised front equalises its peaks, the hardest case for a coarser grid.
    On the layouts of a short NSGA-II run on the 366 m span with Eq 2.8 (the 370.9 N point
    force), the worst case on the resonance grid agrees with the small-amplitude grid refined
    4x to 1e-3 (measured: 1.4e-4 here, 2.5e-4 on a 40 x 25 run's front, pinned and clamped; a
    grid 8x coarser misses by 2.3e-3)."""
    from sbopt.io.problem_file import load_problem
    from sbopt.solvers.nsga2 import run_nsga2
    from sbopt.solvers.settings import SolverSettings

    p = load_problem(PROBLEMS / "thesis-366m-point-force.toml").problem
    p = dataclasses.replace(p, excitation=dataclasses.replace(p.excitation,
                                                              damping=ThesisSelfDamping()))
    designs = list(run_nsga2(p, SolverSettings(population=16, generations=8, seed=2)).designs)
    small = dataclasses.replace(p, grid_amplitude=0.01, grid_factor=p.grid_factor / 4)
    base = evaluate_designs(p, designs).objectives
    fine = evaluate_designs(small, designs).objectives
    assert np.max(np.abs(base / fine - 1)) < 1e-3


def test_resonant_grid_amplitude_of_the_wind_lift():
    """A distributed wind lift q = rho v^2 D C_L / 2 (v = f D / St) drives odd mode n with
    2 q L / (n pi), n = 2 L f / c: the grid amplitude is the balance's resonant amplitude for
    that force (its physics held to the exact span model in tests/physics/wind/test_resonance.py);
    a number given for grid_amplitude is used as it is. The in-phase lift drives the 366 m span's
    modes to only 0.0002-0.006 D (zero-to-peak), whose peaks are narrower than at 0.01 D: the
    grid is finer than the small-amplitude one, as the physics asks."""
    from sbopt.io.problem_file import load_problem
    from sbopt.physics.wind.resonance import resonant_amplitude_m

    law = ThesisSelfDamping()
    p = load_problem(PROBLEMS / "thesis-366m-distributed.toml").problem
    p = dataclasses.replace(p, excitation=dataclasses.replace(p.excitation, damping=law))
    c, span = p.span.conductor, p.span
    f = np.array([7.0, 20.0, 45.0])
    v = f * c.diameter_m / p.wind.strouhal_number
    q = 0.5 * 1.225 * v**2 * c.diameter_m * 1.2
    n = 2 * span.length_m * f / np.sqrt(span.tension_n / c.mass_per_length_kg_m)
    a = resonant_amplitude_m(law, f, 2 * q * span.length_m / (n * np.pi), c, span.tension_n,
                             span.length_m)
    np.testing.assert_allclose(p.grid_amplitude_pp_over_d(f), 2 * a / c.diameter_m, rtol=1e-12)
    np.testing.assert_array_equal(dataclasses.replace(p, grid_amplitude=0.05)
                                  .grid_amplitude_pp_over_d(f), 0.05)
    assert np.all(p.grid_amplitude_pp_over_d(f) < 0.013)
    assert p.frequency_grid_hz().size > dataclasses.replace(
        p, grid_amplitude=0.01).frequency_grid_hz().size


def test_a_population_of_1000_layouts_stays_under_2_gb(tmp_path):
    """Issue 16: evaluation chunks a large population into batches, so 1000 layouts on the
    366 m problem need far less than 2 GB (peak resident memory of a fresh process)."""
    import subprocess
    import sys

    code = f"""
import resource, numpy as np
from sbopt.io.problem_file import load_problem
from sbopt.problems.design_space import evaluate_designs, variables
p = load_problem({str(PROBLEMS / "thesis-366m-point-force.toml")!r}).problem
rng = np.random.default_rng(0)
designs = [{{v.name: (float(rng.uniform(*v.bounds)) if v.kind == "real"
             else int(rng.integers(v.bounds[0], v.bounds[1] + 1))) for v in variables(p)}}
           for _ in range(1000)]
ev = evaluate_designs(p, designs)
assert np.all(np.isfinite(ev.objectives)) and ev.objectives.shape[0] == 1000
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, check=True)
    peak_kib = int(out.stdout.strip().splitlines()[-1])
    assert peak_kib * 1024 < 2 * 2**30, f"peak {peak_kib / 1024:.0f} MiB"


def test_eq28_refinement_starts_from_the_grid_fixed_points(monkeypatch):
    """With the thesis's Eq 2.8 the peak refinement's fixed point starts from the grid's
    (ln zeta interpolated between the grid points around each refined frequency): the same
    objectives (to 1e-9, both converged to 1e-10) in fewer iterations than from the law at
    0.1 D."""
    import sbopt.physics.kernels.fixed_point as ck

    objs = ("max_clamp_strain_microstrain", "max_amplitude_over_diameter")  # compiled path
    p = problem(SPAN_366, 370.9, objectives=objs)
    p = dataclasses.replace(p, excitation=dataclasses.replace(p.excitation,
                                                              damping=ThesisSelfDamping()))
    lay = random_layouts(p, 4, seed=5)
    passes, iterations = ck.fixed_point_exact_pass, []

    def counted(*args, **kwargs):
        out = passes(*args, **kwargs)
        iterations.append(out["iterations"].mean())
        return out

    monkeypatch.setattr(ck, "fixed_point_exact_pass", counted)
    started = evaluate_layouts(p, lay)
    with_start = list(iterations)
    iterations.clear()
    monkeypatch.setattr(ev_mod, "_grid_damping_start", lambda *a: None)
    plain = evaluate_layouts(p, lay)
    for name in objs:
        np.testing.assert_allclose(started[name], plain[name], rtol=1e-9, atol=0)
    assert len(with_start) == len(iterations) == 2  # the refinement's two passes
    assert np.mean(with_start) < 0.8 * np.mean(iterations)


def test_ebm_counts_amplitudes_below_the_curves_data_and_the_cigre_constant_share():
    """Issue 29 section 3: with Rawlins's tabulated curve (first point A/D = 0.03, EPRI Table
    A2.1-1) the damped 366 m span's small amplitudes lie below its data: placement counts those
    grid frequencies (equal to a count from the amplitudes themselves) and the recommendation
    says so. On the CIGRE curve the constant term's share of a bare span's input at its
    governing frequency is 0.2256 / (0.2256 + 0.1627 r + 101.62 r^2 - 99.73 r^3), the
    turbulence reduction cancelling (by hand at the amplitude placement found)."""
    from sbopt.io.problem_file import load_problem, parse_problem
    from sbopt.problems.evaluator import (BELOW_DATA, CONSTANT_SHARE, band_spectra,
                                          evaluate_nominal)
    from sbopt.run.optimise import ebm_caution

    p = load_problem(PROBLEMS / "thesis-366m-ebm.toml").problem
    p = dataclasses.replace(p, excitation=dataclasses.replace(
        p.excitation, wind_power_curve="rawlins-1983", turbulence_intensity=None))
    lay = Layouts(np.array([[2.7]]), np.array([[1.15]]), np.array([[0]]), np.array([[1]]))
    res = evaluate_nominal(p, lay, ("max_clamp_strain_microstrain",))
    amp = band_spectra(p, lay, wanted=("amplitude_over_diameter",))["amplitude_over_diameter"]
    # (the flag reads the largest loop's crest, the amplitude is the true max |w|: they agree
    # to a per cent or so, so the count is bracketed by the counts 1 % either side of 0.03)
    low, high = (int(np.sum((amp > 0) & (amp < 0.03 * q))) for q in (0.99, 1.01))
    assert 0 < low <= res[BELOW_DATA][0] <= high
    by_hand = int(res[BELOW_DATA][0])
    assert "first data point" in ebm_caution({BELOW_DATA: by_hand}, "rawlins-1983")
    doc = {"conductor": {"catalogue": "Drake"}, "damper": {"catalogue": "barry-4r"},
           "span": {"length": 300.0, "catenary_parameter": 1000.0},
           "excitation": {"kind": "ebm"}, "design": {"dampers_per_end": [0, 1]},
           "objectives": {"minimise": ["max_clamp_strain_microstrain"]}}
    bare_p = parse_problem(doc).problem
    bare = Layouts(np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 0), np.int64),
                   np.zeros((1, 0), np.int64))
    share = evaluate_nominal(bare_p, bare, ("max_clamp_strain_microstrain",))[CONSTANT_SHARE][0]
    spec = band_spectra(bare_p, bare, wanted=("clamp_strain", "amplitude_over_diameter"))
    r = spec["amplitude_over_diameter"][0, np.argmax(spec["clamp_strain"][0])]
    assert share == pytest.approx(
        0.2256 / (0.2256 + 0.1627 * r + 101.62 * r**2 - 99.73 * r**3), rel=1e-9)
    assert "constant term feeds" in ebm_caution({CONSTANT_SHARE: 0.6}, "cigre")
    assert ebm_caution({CONSTANT_SHARE: 0.4}, "cigre") == ""


def test_a_clamp_within_the_boundary_layer_of_the_support_is_infeasible():
    """Issue 30 section 2: a damper clamp within 0.2 m of a suspension clamp (inside the span's
    bending boundary layer, where the free loop is not established) is a geometric violation of
    (0.2 - distance) m, so no rule or layout there is recommended; a span file warns."""
    import warnings

    from sbopt.io.span_file import SpanFileWarning, parse_span
    from sbopt.problems.evaluator import geometry_violation_m
    from sbopt.problems.placement import MIN_CLAMP_DISTANCE_M

    from sbopt.io.problem_file import parse_problem

    lumped = {"model": "lumped", "clamp_mass": 0.5, "suspended_mass": 4.0,
              "stiffness": 60000.0, "damping": 50.0}  # no arms: only the new rule applies
    p = parse_problem({"conductor": {"catalogue": "Drake"},
                       "span": {"length": 50.0, "tension": 27840.0}, "damper": lumped,
                       "objectives": {"minimise": ["max_clamp_strain_microstrain"]}}).problem
    lay = Layouts(np.array([[0.15], [0.6]]), np.array([[0.6], [0.6]]),
                  np.zeros((2, 1), np.int64), np.zeros((2, 1), np.int64))
    v = geometry_violation_m(p, lay)
    assert v[0] == pytest.approx(MIN_CLAMP_DISTANCE_M - 0.15) and v[1] <= 0
    doc = {"conductor": {"catalogue": "Drake"}, "span": {"length": 50.0, "tension": 27840.0},
           "dampers": [{"catalogue": "barry-4r", "position": 0.12}]}
    with pytest.warns(SpanFileWarning, match="boundary layer"):
        parse_span(doc)
    doc["dampers"][0]["position"] = 0.4
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpanFileWarning)
        parse_span(doc)
