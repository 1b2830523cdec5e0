"""Screenshot of the service's web interface for the README and the manual (docs/service-screenshot.png).

Starts `sbopt serve` on a free loopback port with a temporary data folder, submits the shipped
example sweep through the web form in headless Chromium (Debian's, driven by Playwright),
waits for it to finish and captures the job page with its report inline.

Usage: python scripts/service_screenshot.py [--chromium /usr/bin/chromium]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.service.conftest import Server  # noqa: E402 (the tests' loopback server helper)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    problems = ROOT / "problems"
    with tempfile.TemporaryDirectory() as tmp:
        s = Server(Path(tmp) / "data").start()
        try:
            with sync_playwright() as p:
                b = p.chromium.launch(executable_path=args.chromium, args=["--no-sandbox"])
                page = b.new_page(viewport={"width": 1200, "height": 1300})
                page.goto(s.url + "/ui/submit")
                page.select_option("#kind", "sweep")
                page.set_input_files("#main", str(problems / "line-example-sweep.toml"))
                page.set_input_files("#files", [str(problems / "thesis-test-span-placement.toml"),
                                                str(problems / "thesis-test-span-27840N.toml")])
                page.click("#submit")
                page.wait_for_function("document.getElementById('status') && "
                                       "document.getElementById('status').textContent "
                                       "=== 'done'", timeout=600_000)
                page.wait_for_selector("#report")
                page.wait_for_timeout(1500)
                out = ROOT / "docs" / "service-screenshot.png"
                page.screenshot(path=str(out))
                b.close()
                print(f"written {out}")
        finally:
            s.stop()


if __name__ == "__main__":
    main()
