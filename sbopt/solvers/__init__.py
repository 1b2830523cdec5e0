"""solvers (see the README for the roadmap)."""
