"""service (see the README for the roadmap)."""
