"""Settings of the exact antinode search, shared by the array code
(:mod:`sbopt.physics.span_model.beam`) and the compiled kernels
(:mod:`sbopt.physics.kernels.antinode_search`, :mod:`sbopt.physics.kernels.fixed_point`), which
both import them from here (so neither imports the other for them)."""

_CERTIFY_RTOL = 1e-10
_NEWTON_STEPS = 6  # from a sampled local maximum (within 1/8 loop of its peak)
_STARTS = 6  # sampled local maxima refined per region
_BL_POINTS = 16  # samples across a boundary layer (4 / beta) at each end
