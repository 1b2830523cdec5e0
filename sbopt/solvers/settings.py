"""Solver settings (the [solver] table of a problem file)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SolverSettings", "DecisionSettings"]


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


@dataclass(frozen=True)
class DecisionSettings:
    """How the recommended layout is chosen (:mod:`sbopt.solvers.decision`).

    rule: "fewest-then-margin" (default) or "knee". tolerance_m: installation tolerance, m:
    layouts closer than this are one design. tie_margin: margins (fractions of the limit)
    closer than this are a tie, broken by robustness. tb273: "require" (default: a span
    that CIGRE TB 273 says needs dampers gets at least one per end, whatever the EBM or the
    force model says) or "report" (the verdict is only stated). plateau: a tie is broken by
    the design whose governing value rises least when each damper moves by this fraction of
    its distance (the widest plateau). common_distance: in a line sweep, one layout for every
    span of a conductor and tension band (spans whose H/w lie in one band of tension_band_m
    metres), the best common one. """

    rule: str = "fewest-then-margin"
    tolerance_m: float = 0.01
    tie_margin: float = 0.01
    tb273: str = "require"
    plateau: float = 0.1
    common_distance: bool = False
    tension_band_m: float = 100.0
