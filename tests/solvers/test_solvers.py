"""NSGA-II and SLSQP on placement problems: agreement, reproducibility, constraints, parallel."""

import numpy as np
import pytest
from joblib import Parallel

from sbopt.problems.placement import Design, Excitation, PlacementProblem
from sbopt.solvers.nsga2 import run_nsga2
from sbopt.solvers.result import InfeasibleProblemError
from sbopt.solvers.settings import SolverSettings
from sbopt.solvers.slsqp import run_slsqp
from tests.problems.test_placement import TEST_SPAN

SMALL = SolverSettings(population=24, generations=12, seed=7)


def problem(objectives=("max_clamp_strain_low_microstrain", "max_clamp_strain_high_microstrain"),
            **kw):
    return PlacementProblem(TEST_SPAN.with_dampers(()), TEST_SPAN.dampers[0],
                            excitation=Excitation(amplitude_n=20.0), objectives=objectives, **kw)


def test_nsga2_is_reproducible_and_seeded():
    p = problem()
    a = run_nsga2(p, SMALL)
    b = run_nsga2(p, SMALL)
    assert a.designs == b.designs and np.array_equal(a.objectives, b.objectives)
    c = run_nsga2(p, SolverSettings(population=24, generations=12, seed=8))
    assert c.designs != a.designs
    # a Pareto set: no member dominates another
    f = a.objectives
    for i in range(len(f)):
        assert not np.any(np.all(f <= f[i], axis=1) & np.any(f < f[i], axis=1))
    assert len(a.history) == 12 and a.n_evaluations >= 24 * 12 * 0.9


def test_parallel_evaluation_gives_the_serial_result():
    p = problem()
    serial = run_nsga2(p, SolverSettings(population=16, generations=4, seed=3))
    with Parallel(n_jobs=2) as par:
        parallel = run_nsga2(p, SolverSettings(population=16, generations=4, seed=3), par, 2)
    assert serial.designs == parallel.designs
    assert np.allclose(serial.objectives, parallel.objectives, rtol=1e-12)


def test_slsqp_optimum_lies_on_or_under_the_nsga2_front():
    """Issue 3: SLSQP's single-objective optimum is no worse than the NSGA-II front's best."""
    p = problem(objectives=("max_clamp_strain_microstrain",))
    front = run_nsga2(p, SolverSettings(population=24, generations=15, seed=2))
    opt = run_slsqp(p, SolverSettings(algorithm="slsqp", starts=2, seed=2))
    assert opt.objectives[0, 0] <= front.objectives[:, 0].min() * 1.01
    # heavy counterweights towards the span ends, as the thesis found (Section 5.2.3)
    assert opt.designs[0]["fa0"] == 1 and opt.designs[0]["fb0"] == 1
    # about 154 microstrain on this case (independent check quoted in issue 7)
    assert 140 < opt.objectives[0, 0] < 165


def test_constraints_are_respected_and_infeasible_setups_fail_loudly():
    p = problem(constraints=(("max_clamp_strain_microstrain", 230.0),))
    res = run_nsga2(p, SMALL)
    assert np.all(res.constraints <= 0)
    assert np.all(res.metrics["max_clamp_strain_microstrain"] <= 230.0)
    impossible = problem(constraints=(("max_clamp_strain_microstrain", 1.0),))
    with pytest.raises(InfeasibleProblemError, match="no feasible layout"):
        run_nsga2(impossible, SolverSettings(population=8, generations=2, seed=1))
    with pytest.raises(InfeasibleProblemError):
        run_slsqp(problem(objectives=("max_clamp_strain_microstrain",),
                          constraints=(("max_clamp_strain_microstrain", 1.0),)),
                  SolverSettings(algorithm="slsqp", starts=1, maxiter=5))


def test_mixed_integer_damper_count():
    p = problem(objectives=("max_clamp_strain_microstrain", "damper_count"),
                design=Design(dampers_per_end=(1, 2), min_spacing_m=0.1))
    res = run_nsga2(p, SolverSettings(population=24, generations=10, seed=4))
    counts = set(res.metrics["damper_count"])
    assert counts <= {2.0, 4.0} and 2.0 in counts


def test_a_layout_is_evaluated_once_per_run(monkeypatch):
    """Designs that install the same dampers (they differ only in the variables of dampers not
    in use, e.g. every bare-span design) are one layout: evaluated once in a run, each given
    that evaluation."""
    import sbopt.solvers.nsga2 as nsga2

    p = problem(objectives=("max_clamp_strain_microstrain", "damper_count"),
                design=Design(dampers_per_end=(0, 2), min_spacing_m=0.1))
    base = {"a0": 1.0, "a1": 2.0, "b0": 1.5, "b1": 2.5, "fa0": 0, "fa1": 1, "fb0": 1, "fb1": 0}
    bare1, bare2 = dict(base, n=0), dict(base, n=0, a0=3.0, fb1=1)
    one1, one2 = dict(base, n=1), dict(base, n=1, a1=3.1, fa1=0)  # differ in damper 2 only
    two = dict(base, n=2)
    assert nsga2.layout_key(p, bare1) == nsga2.layout_key(p, bare2) == (0,)
    assert nsga2.layout_key(p, one1) == nsga2.layout_key(p, one2)
    assert nsga2.layout_key(p, one1) != nsga2.layout_key(p, two)
    assert nsga2.layout_key(p, one1) != nsga2.layout_key(p, dict(one1, fa0=1))
    seen = []
    real = nsga2.evaluate_designs
    monkeypatch.setattr(nsga2, "evaluate_designs",
                        lambda prob, ds, *a, **k: seen.append(len(ds)) or real(prob, ds, *a, **k))
    adapter = nsga2._PymooAdapter(p)
    out = {}
    adapter._evaluate([bare1, one1, bare2, one2, two], out)
    assert seen == [3] and adapter.n_layouts == 3
    f = out["F"]
    assert np.array_equal(f[0], f[2]) and np.array_equal(f[1], f[3])
    assert list(f[:, 1]) == [0.0, 2.0, 0.0, 2.0, 4.0]
    again = {}
    adapter._evaluate([two, bare2], again)  # both seen before: nothing evaluated
    assert seen == [3] and np.array_equal(again["F"], f[[4, 0]])
    direct = real(p, [one2]).objectives[0]
    np.testing.assert_array_equal(f[3], direct)
