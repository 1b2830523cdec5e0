"""The wind and its energy balance: Strouhal frequency and loop lengths, wind power curves,
turbulence, self-damping laws, the energy balance method (one-way, two-way, and coupled to the
exact span model) and fatigue life. Builds on :mod:`sbopt.physics.span_model`."""
