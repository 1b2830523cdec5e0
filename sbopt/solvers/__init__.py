"""Solvers and the decision: NSGA-II (pymoo) for Pareto fronts, SLSQP (scipy) for single
objectives, and the rule that picks the recommendation from a front and the rules of thumb
(:mod:`.decision`)."""
