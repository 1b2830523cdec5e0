"""run (see the README for the roadmap)."""
