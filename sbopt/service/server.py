"""`sbopt serve`: the HTTP API (uvicorn) and N worker processes over one data folder."""

from __future__ import annotations

import ipaddress
import multiprocessing as mp
import os
import sys

from sbopt.service.jobs import JobStore

__all__ = ["serve", "is_loopback"]


def is_loopback(host: str) -> bool:
    if host in ("localhost",):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def serve(host: str, port: int, workers: int, data_dir: str, token: str | None):
    """Run until interrupted. Refuses a non-loopback address without an API token."""
    import uvicorn

    from sbopt.service.app import create_app
    from sbopt.service.worker import worker_main

    if not is_loopback(host) and not token:
        raise SystemExit(f"sbopt serve: refusing to listen on {host} without an API token; "
                         "pass --token or set SBOPT_API_TOKEN")
    store = JobStore(data_dir)
    requeued = store.requeue_orphans()
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=worker_main, args=(str(data_dir),), daemon=False)
             for _ in range(workers)]
    for p in procs:
        p.start()
    print(f"sbopt serve: http://{host}:{port} (data {data_dir}, {workers} worker(s), "
          f"{requeued} interrupted job(s) requeued, token {'on' if token else 'off'})",
          file=sys.stderr, flush=True)
    try:
        uvicorn.run(create_app(data_dir, token), host=host, port=port, log_level="warning")
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(timeout=30)
            if p.is_alive():
                p.kill()
    os._exit(0)
