"""problems (see the README for the roadmap)."""
