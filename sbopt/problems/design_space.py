"""Decision variables of a placement problem and the batched evaluation of designs.

A design is a dict of named variables:
- ``a0, a1, ...`` distances (m) of the dampers at end A (x = 0) from that end and ``b0, ...``
  at end B; with a symmetric arrangement only ``s0, s1, ...`` (both ends mirror each other);
- ``fa0, ...`` / ``fb0, ...`` (or ``fs0, ...``) orientation flips, when orientation is a variable;
- ``n`` dampers per end, when the count is a variable (the first n positions are used).

:func:`evaluate_designs` groups designs by damper count, evaluates each group as one batch
(:func:`sbopt.problems.placement.evaluate_layouts`), optionally split into chunks run by a joblib
``Parallel`` passed in by the caller, and returns objective and constraint arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.problems.evaluate import evaluate_layouts
from sbopt.problems.placement import Layouts, PlacementProblem

__all__ = ["Variable", "variables", "layouts_of", "evaluate_designs", "Evaluation"]


@dataclass(frozen=True)
class Variable:
    """name; kind "real" (m), "binary" or "integer"; bounds (inclusive)."""

    name: str
    kind: str
    bounds: tuple[float, float]


def variables(problem: PlacementProblem) -> tuple[Variable, ...]:
    d = problem.design
    lo, hi = problem.position_bounds_m()
    n_min, n_max = d.count_range
    ends = ("s",) if d.arrangement == "symmetric" else ("a", "b")
    out = []
    for e in ends:
        out += [Variable(f"{e}{i}", "real", (lo, hi)) for i in range(n_max)]
    if d.orientation_variable:
        for e in ends:
            out += [Variable(f"f{e}{i}", "binary", (0, 1)) for i in range(n_max)]
    if n_min != n_max:
        out.append(Variable("n", "integer", (n_min, n_max)))
    return tuple(out)


def layouts_of(problem: PlacementProblem, designs) -> list[tuple[np.ndarray, Layouts]]:
    """Group designs (sequence of dicts) by damper count: ``[(indices, Layouts), ...]``."""
    d = problem.design
    n_min, n_max = d.count_range
    sym = d.arrangement == "symmetric"
    counts = np.array([int(x.get("n", n_max)) for x in designs])
    groups = []
    for n in range(n_min, n_max + 1):
        idx = np.flatnonzero(counts == n)
        if idx.size == 0:
            continue
        sel = [designs[i] for i in idx]

        def col(key_fmt, default=0.0):
            return np.array([[float(x.get(key_fmt.format(i), default)) for i in range(n)]
                             for x in sel]).reshape(len(sel), n)

        if sym:
            a = b = col("s{}")
            fa = fb = col("fs{}")
        else:
            a, b = col("a{}"), col("b{}")
            fa, fb = col("fa{}"), col("fb{}")
        groups.append((idx, Layouts(a, b, fa.astype(np.int64), fb.astype(np.int64))))
    return groups


@dataclass(frozen=True)
class Evaluation:
    """Objectives ``(P, n_obj)``, constraints ``(P, n_con)`` (feasible when <= 0), all metrics."""

    objectives: np.ndarray
    constraints: np.ndarray
    metrics: dict[str, np.ndarray]


def _take(lay: Layouts, sel) -> Layouts:
    return Layouts(lay.end_a_m[sel], lay.end_b_m[sel], lay.flip_a[sel], lay.flip_b[sel])


def evaluate_designs(problem: PlacementProblem, designs, parallel=None, n_chunks: int = 1,
                     batch_size: int = 64) -> Evaluation:
    """Evaluate designs (dicts) in batches; ``parallel`` is a ``joblib.Parallel`` or None.

    Constraint columns: each ``[constraints]`` entry as ``metric - limit``, then the geometric
    one (arms past a support, spacing) in metres.
    """
    designs = list(designs)
    tasks = []
    for idx, lay in layouts_of(problem, designs):
        size = max(1, min(batch_size, int(np.ceil(idx.size / max(1, n_chunks)))))
        for start in range(0, idx.size, size):
            tasks.append((idx[start:start + size], _take(lay, slice(start, start + size))))
    if parallel is None:
        results = [evaluate_layouts(problem, lay) for _, lay in tasks]
    else:
        from joblib import delayed

        results = parallel(delayed(evaluate_layouts)(problem, lay) for _, lay in tasks)
    metrics: dict[str, np.ndarray] = {}
    for (idx, _), res in zip(tasks, results):
        for key, val in res.items():
            metrics.setdefault(key, np.full(len(designs), np.nan))[idx] = val
    obj = np.column_stack([metrics[name] for name in problem.objectives])
    cons = [metrics[name] - limit for name, limit in problem.constraints]
    cons.append(metrics["geometry_violation_m"])
    return Evaluation(obj, np.column_stack(cons), metrics)
