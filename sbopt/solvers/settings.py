"""Solver settings (the [solver] table of a problem file)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SolverSettings"]


@dataclass(frozen=True)
class SolverSettings:
    """algorithm: "nsga2" or "slsqp". population / generations: NSGA-II sizes. seed: random
    seed (NSGA-II, and the SLSQP start points). starts: SLSQP starts per discrete choice.
    ftol / maxiter: SLSQP. objective: the SLSQP objective (default the problem's first).
    aggregate_error: bound on the relative error of SLSQP's smooth worst-case aggregate."""

    algorithm: str = "nsga2"
    population: int = 100
    generations: int = 100
    seed: int = 1
    starts: int = 4
    ftol: float = 1e-7
    maxiter: int = 100
    objective: str | None = None
    aggregate_error: float = 0.01
