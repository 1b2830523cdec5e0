"""Throughput of the shipped example sweep (problems/line-example-sweep.toml, 12 cases) on this
machine: serial and on 2 worker processes, measured in the same run, in cases per hour.

Usage: python scripts/benchmark_sweep.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbopt.io.sweep_file import load_sweep  # noqa: E402
from sbopt.run.sweep import load_records, run_sweep  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    spec = load_sweep(ROOT / "problems" / "line-example-sweep.toml")
    tmp = Path(tempfile.mkdtemp())
    try:
        times = {}
        for label, jobs in (("serial", 1), (f"{args.jobs} processes", args.jobs)):
            t0 = time.perf_counter()
            run_sweep(spec, tmp / label.replace(" ", "-"), ROOT / "problems", n_jobs=jobs)
            times[label] = time.perf_counter() - t0
        a, b = (load_records(tmp / k.replace(" ", "-")) for k in times)
        same = all(a[k]["front"] == b[k]["front"] for k in a)
        n = len(spec.cases)
        for label, t in times.items():
            print(f"{label:12s}: {n} cases in {t:6.1f} s = {3600 * n / t:8.0f} cases/hour")
        serial, par = times.values()
        print(f"speed-up {serial / par:.2f}x; identical fronts: {same}")
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
