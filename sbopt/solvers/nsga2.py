"""NSGA-II (pymoo) over mixed variables: continuous positions, binary orientations, an integer
damper count. The whole population is evaluated in batches; a joblib ``Parallel`` passed at the
call site spreads the batches over processes."""

from __future__ import annotations

import time

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2, binary_tournament
from pymoo.core.callback import Callback
from pymoo.core.mixed import (MixedVariableDuplicateElimination, MixedVariableMating,
                              MixedVariableSampling)
from pymoo.core.problem import Problem
from pymoo.core.variable import Binary, Integer, Real
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.optimize import minimize

from sbopt.problems.design_space import evaluate_designs, variables
from sbopt.problems.placement import PlacementProblem
from sbopt.solvers.result import InfeasibleProblemError, OptimisationResult
from sbopt.solvers.settings import SolverSettings

__all__ = ["run_nsga2"]


def _clean(design: dict) -> dict:
    out = {}
    for k, v in design.items():
        out[k] = bool(v) if isinstance(v, (bool, np.bool_)) else (
            int(v) if isinstance(v, (int, np.integer)) else float(v))
    return out


def layout_key(problem: PlacementProblem, design: dict) -> tuple:
    """What a design installs: its damper count and the positions and flips of the dampers
    in use (the variables of unused dampers do not change the layout)."""
    n_max = problem.design.count_range[1]
    n = int(design.get("n", n_max))
    ends = ("s",) if problem.design.arrangement == "symmetric" else ("a", "b")
    return (n,) + tuple((float(design[f"{e}{i}"]), int(design.get(f"f{e}{i}", 0)))
                        for e in ends for i in range(n))


class _PymooAdapter(Problem):
    """pymoo's view of a placement problem (solver side; the problem itself holds no runner)."""

    def __init__(self, problem: PlacementProblem, parallel=None, n_chunks=1):
        spec = {}
        for v in variables(problem):
            if v.kind == "real":
                spec[v.name] = Real(bounds=v.bounds)
            elif v.kind == "binary":
                spec[v.name] = Binary()
            else:
                spec[v.name] = Integer(bounds=tuple(int(b) for b in v.bounds))
        super().__init__(vars=spec, n_obj=len(problem.objectives),
                         n_ieq_constr=len(problem.constraints) + 1)
        self.problem, self.parallel, self.n_chunks = problem, parallel, n_chunks
        self.n_layouts = 0
        self._seen: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}  # this run's layouts

    def _evaluate(self, X, out, *args, **kwargs):
        designs = [_clean(x) for x in X]
        keys = [layout_key(self.problem, d) for d in designs]
        todo = {}
        for k, d in zip(keys, designs):  # a layout already evaluated in this run is reused
            if k not in self._seen and k not in todo:
                todo[k] = d
        if todo:
            ev = evaluate_designs(self.problem, list(todo.values()), self.parallel,
                                  self.n_chunks)
            for j, k in enumerate(todo):
                self._seen[k] = (ev.objectives[j], ev.constraints[j])
        self.n_layouts += len(todo)
        out["F"] = np.array([self._seen[k][0] for k in keys])
        out["G"] = np.array([self._seen[k][1] for k in keys])


class _History(Callback):
    def __init__(self, progress):
        super().__init__()
        self.rows, self.progress = [], progress

    def notify(self, algorithm):
        f = algorithm.opt.get("F")
        cv = algorithm.opt.get("CV")
        row = {"generation": int(algorithm.n_gen), "evaluations": int(algorithm.evaluator.n_eval),
               "front_size": int(len(f)), "feasible": bool(np.all(cv <= 0))}
        for i, name in enumerate(algorithm.problem.problem.objectives):
            row[f"best_{name}"] = float(np.min(f[:, i]))
        self.rows.append(row)
        if self.progress is not None:
            self.progress(row)


def _rule_designs(problem: PlacementProblem) -> list[dict]:
    """The rule-of-thumb layouts that fit the design space, as designs (initial members)."""
    from sbopt.problems.baselines import baselines

    lo, hi = problem.position_bounds_m()
    d = problem.design
    n_min, n_max = d.count_range
    out = []
    for b in baselines(problem):
        k = len(b.end_a_m)
        if not n_min <= k <= n_max or len(b.end_b_m) != k:
            continue
        if not all(lo <= x <= hi for x in b.end_a_m + b.end_b_m):
            continue
        if not d.orientation_variable and any(b.flip_a + b.flip_b):
            continue
        if d.arrangement == "symmetric":
            if b.end_a_m != b.end_b_m or b.flip_a != b.flip_b:
                continue
            x = {f"s{i}": float(b.end_a_m[i]) for i in range(k)}
            if d.orientation_variable:
                x.update({f"fs{i}": bool(b.flip_a[i]) for i in range(k)})
        else:
            x = {f"a{i}": float(b.end_a_m[i]) for i in range(k)}
            x.update({f"b{i}": float(b.end_b_m[i]) for i in range(k)})
            if d.orientation_variable:
                x.update({f"fa{i}": bool(b.flip_a[i]) for i in range(k)})
                x.update({f"fb{i}": bool(b.flip_b[i]) for i in range(k)})
        for i in range(k, n_max):  # unused slots of a count variable: fill inside the window
            for e in (("s",) if d.arrangement == "symmetric" else ("a", "b")):
                x[f"{e}{i}"] = hi
                if d.orientation_variable:
                    x[f"f{e}{i}"] = False
        if n_min != n_max:
            x["n"] = k
        out.append(x)
    return out


def run_nsga2(problem: PlacementProblem, settings: SolverSettings, parallel=None,
              n_chunks: int = 1, progress=None, seed_with_rules: bool = True
              ) -> OptimisationResult:
    """Pareto set of a placement problem. progress: callable(row) after each generation.

    seed_with_rules: start from the rule-of-thumb layouts that fit the design space (plus
    random members), so the front is never worse than the rules it is compared with.
    """
    from pymoo.core.population import Population

    adapter = _PymooAdapter(problem, parallel, n_chunks)
    dup = MixedVariableDuplicateElimination()
    sampling = MixedVariableSampling()
    if seed_with_rules:
        rules = _rule_designs(problem)[: max(0, settings.population - 2)]
        if rules:
            rest = MixedVariableSampling().do(adapter, settings.population - len(rules),
                                              random_state=np.random.default_rng(settings.seed))
            sampling = Population.merge(Population.new("X", np.array(rules, dtype=object)), rest)
    algorithm = NSGA2(pop_size=settings.population, sampling=sampling,
                      mating=MixedVariableMating(
                          selection=TournamentSelection(func_comp=binary_tournament),
                          eliminate_duplicates=dup),
                      eliminate_duplicates=dup)
    hist = _History(progress)
    t0 = time.perf_counter()
    res = minimize(adapter, algorithm, ("n_gen", settings.generations), seed=settings.seed,
                   callback=hist, verbose=False, save_history=False)
    elapsed = time.perf_counter() - t0
    opt = res.opt
    if opt is None or not np.all(opt.get("CV")[:, 0] <= 0):
        pop = res.pop if res.pop is not None else algorithm.pop
        least = float(np.min(pop.get("CV"))) if pop is not None else float("nan")
        raise InfeasibleProblemError(
            f"no feasible layout after {settings.generations} generations; the least "
            f"violation is {least:.4g} (constraints: "
            f"{', '.join(f'{n} <= {v:g}' for n, v in problem.constraints) or 'geometry only'})")
    designs = [_clean(x) for x in opt.get("X")]
    order = np.argsort(opt.get("F")[:, 0], kind="stable")
    designs = [designs[i] for i in order]
    ev = evaluate_designs(problem, designs)
    alternatives = None
    pop = res.pop
    if pop is not None and problem.uncertainty is None:  # (robust ties: by robust values)
        front_x = [tuple(sorted(d.items())) for d in designs]
        extra = [_clean(x) for x, cv in zip(pop.get("X"), pop.get("CV")[:, 0]) if cv <= 0]
        extra = [d for d in extra if tuple(sorted(d.items())) not in front_x]
        if extra:
            ea = evaluate_designs(problem, extra)
            alternatives = OptimisationResult("nsga2", extra, ea.objectives, ea.constraints,
                                              ea.metrics)
    return OptimisationResult("nsga2", designs, ev.objectives, ev.constraints, ev.metrics,
                              hist.rows, adapter.n_layouts, elapsed, settings.seed,
                              alternatives)
