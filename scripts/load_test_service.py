"""Load test of `sbopt serve` on loopback: a bounded burst of submissions and status polls.

Starts a server (no workers, so only the API and the queue are measured) in a temporary data
folder, sends REQUESTS requests from CLIENTS threads (every fifth a sweep submission, the rest
status polls), and prints requests per second, latency percentiles, status codes, and checks
that no job was lost or duplicated. Only 127.0.0.1 is contacted.

Usage: python scripts/load_test_service.py [--requests 200] [--clients 20]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.service.conftest import Server, sweep_submission  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=200)
    ap.add_argument("--clients", type=int, default=20)
    args = ap.parse_args(argv)
    if not 1 <= args.requests <= 5000 or not 1 <= args.clients <= 100:
        raise SystemExit("keep the burst bounded: 1-5000 requests, 1-100 clients")
    data = Path(tempfile.mkdtemp())
    server = Server(data, workers=0).start()
    sub = sweep_submission()
    try:
        def one(i):
            t0 = time.perf_counter()
            if i % 5 == 0:
                code, body = server.request("POST", "/jobs", sub)
                kind = "submit"
            else:
                code, body = server.request("GET", "/jobs?status=queued&limit=50")
                kind = "poll"
            return kind, code, time.perf_counter() - t0, body

        t0 = time.perf_counter()
        with cf.ThreadPoolExecutor(args.clients) as pool:
            results = list(pool.map(one, range(args.requests)))
        wall = time.perf_counter() - t0
        codes = Counter(c for _, c, _, _ in results)
        print(f"{args.requests} requests from {args.clients} clients in {wall:.2f} s: "
              f"{args.requests / wall:.0f} requests/s; status codes {dict(codes)}")
        for kind in ("submit", "poll"):
            lat = np.array([t for k, _, t, _ in results if k == kind]) * 1e3
            print(f"{kind:6s}: n = {lat.size:4d}, latency p50 {np.percentile(lat, 50):6.1f} ms, "
                  f"p90 {np.percentile(lat, 90):6.1f} ms, p99 {np.percentile(lat, 99):6.1f} ms")
        ids = [b["id"] for k, c, _, b in results if k == "submit" and c == 201]
        _, listing = server.request("GET", "/jobs?limit=10000")
        stored = [j["id"] for j in listing["jobs"]]
        print(f"jobs accepted {len(ids)}, stored {len(stored)}, unique {len(set(stored))}, "
              f"lost {len(set(ids) - set(stored))}, 5xx {sum(v for c, v in codes.items() if c >= 500)}")
    finally:
        server.stop()


if __name__ == "__main__":
    main()
