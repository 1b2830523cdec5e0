"""Placement problems as data (:class:`sbopt.problems.placement.PlacementProblem`), the batched
evaluator of layouts over the wind band (nominal or over an uncertainty set, one entry point:
:func:`sbopt.problems.evaluate.evaluate_layouts`), the design space, the rules of thumb and the
TB 273 and EBM verdicts."""
