"""sbopt as a shared HTTP service: the API (FastAPI) and its web pages, authentication and
limits, a persistent SQLite job queue and supervised worker processes running the same library
calls as the CLI."""
