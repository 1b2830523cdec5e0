"""Screenshots of the shipped line's report for the README and the manual (docs/report-screenshot.png: the
schedule and the summary; docs/report-case-screenshot.png: one span's recommendation box and
figures).

Writes the report of a solved run folder (default results/line-drake, which the README's
first example makes) and captures it in headless Chromium (Debian's, driven by Playwright).

Usage: python scripts/report_screenshot.py [--run results/line-drake] [--chromium PATH]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default=str(ROOT / "results" / "line-drake"))
    ap.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from sbopt.report.html import write_report

    t0 = time.perf_counter()
    report = write_report(args.run, jobs=2)
    took = time.perf_counter() - t0
    # the first heading, and the first case's (the headings after the schedule, the line's
    # distances and the summary)
    shots = {"report-screenshot.png": "0",
             "report-case-screenshot.png": "[...document.querySelectorAll('h2')].findIndex("
                                           "h => !/^(Installation|Distances along|Sweep)/"
                                           ".test(h.textContent))"}
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=args.chromium, args=["--no-sandbox"])
        page = b.new_page(viewport={"width": 1200, "height": 1500})
        page.goto(report.resolve().as_uri())
        for name, index in shots.items():
            page.evaluate("(() => { const h = document.querySelectorAll('h2')[" + index
                          + "]; window.scrollTo(0, h.getBoundingClientRect().top + "
                          "window.scrollY - 10); })()")
            out = ROOT / "docs" / name
            page.screenshot(path=str(out))
            print(f"written docs/{name}")
        b.close()
    size = report.stat().st_size / 1e6
    print(f"report: {report.relative_to(ROOT) if report.is_relative_to(ROOT) else report}, "
          f"{size:.1f} MB, written in {took:.0f} s on 2 processes")


if __name__ == "__main__":
    main()
