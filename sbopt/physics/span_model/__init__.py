"""The span model: conductor, tension, span, dampers and supports; the exact segment, the span's
natural frequencies, modes and forced harmonic response, vectorised over frequencies and
layouts; clamp strain as the industry defines it. Imports only :mod:`sbopt.physics.kernels`."""
