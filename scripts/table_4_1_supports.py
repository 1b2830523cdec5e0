"""Thesis Table 4.1 "Exp." (measured frequencies, modes 7-20) against the model with pinned
supports, a suspension clamp whose strands slip and a full-stick clamp (issues 10 and 30):
which end condition fits the test span better?

Usage: python scripts/table_4_1_supports.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbopt.io.span_file import load_span  # noqa: E402
from sbopt.physics.span_model.modes import natural_frequencies_hz  # noqa: E402
from sbopt.physics.span_model.span import with_supports  # noqa: E402
from tests.physics.span_model.test_modes import TABLE_4_1_EXP  # noqa: E402

FILES = {27840.0: "thesis-test-span-27840N.toml", 34800.0: "thesis-test-span-34800N.toml"}


def main():
    print("| tension | supports | mean abs deviation | max abs deviation | mean deviation |")
    print("|---|---|---|---|---|")
    for tension, exp in TABLE_4_1_EXP.items():
        span = load_span(ROOT / "problems" / FILES[tension])
        for label, value in (("pinned", "pinned"), ("suspension clamp", "suspension-clamp"),
                             ("full-stick clamp", "clamped")):
            s = with_supports(span, value)
            dev = np.asarray(exp) / natural_frequencies_hz(s, count=20)[6:] - 1.0
            print(f"| {tension / 1e3:.2f} kN | {label} | {100 * np.mean(np.abs(dev)):.1f} % | "
                  f"{100 * np.max(np.abs(dev)):.1f} % | {100 * np.mean(dev):+.1f} % |")


if __name__ == "__main__":
    main()
