"""Compiled (numba) passes below the models that call them: one frequency point of the span's
chain, the grid pass over layouts and frequencies, the self-damping fixed point, the exact
antinode search, the coupled EBM's roots and balance, and a damper's clamp stiffness. Each is
held to its array reference (:mod:`sbopt.physics.span_model.batch`,
:mod:`sbopt.physics.span_model.beam`) by the tests. Imports nothing else of sbopt."""
