"""report (see the README for the roadmap)."""
