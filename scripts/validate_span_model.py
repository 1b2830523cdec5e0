"""Validation report of the span model against the thesis's published tables.

Prints the model beside Table 3.1 (lumped damper), Table 4.1 "Anal." and "Exp." (double-beam
damper, both tensions) and Table 2.2 (bare conductor, rows relabelled as the physics notes find).
The tables are the literal values used by tests/physics/span_model/test_modes.py.

Usage: python scripts/validate_span_model.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbopt.io.span_file import load_span  # noqa: E402
from sbopt.physics.span_model.conductor import bare_span_frequencies_hz  # noqa: E402
from sbopt.physics.span_model.modes import natural_frequencies_hz  # noqa: E402
from tests.physics.span_model.test_modes import (TABLE_2_2_BARE, TABLE_3_1_BARE, TABLE_3_1_PRESENT,  # noqa
                                      TABLE_4_1_ANAL, TABLE_4_1_EXP)

P = ROOT / "problems"


def main():
    span = load_span(P / "thesis-chapter3-lumped.toml")
    w = 2 * np.pi * natural_frequencies_hz(span, count=10)
    wb = 2 * np.pi * natural_frequencies_hz(span.with_dampers(()), count=10)
    print("Table 3.1 (rad/s): lumped damper at L/30, m = 1.627 kg/m")
    print(f"{'mode':>4} {'thesis':>10} {'sbopt':>10} {'diff %':>8} {'bare th.':>10} "
          f"{'bare sbopt':>10} {'diff %':>8}")
    for i in range(10):
        print(f"{i + 1:4d} {TABLE_3_1_PRESENT[i]:10.4f} {w[i]:10.4f} "
              f"{100 * (w[i] / TABLE_3_1_PRESENT[i] - 1):8.4f} {TABLE_3_1_BARE[i]:10.4f} "
              f"{wb[i]:10.4f} {100 * (wb[i] / TABLE_3_1_BARE[i] - 1):8.4f}")
    for tension, name in ((27840.0, "thesis-test-span-27840N.toml"),
                          (34800.0, "thesis-test-span-34800N.toml")):
        span = load_span(P / name)
        f = natural_frequencies_hz(span, count=20)
        fb = bare_span_frequencies_hz(span.conductor, span.length_m, tension, np.arange(1, 21))
        print(f"\nTable 4.1 at T = {tension / 1e3:g} kN (Hz), damper at "
              f"{span.dampers[0].position_m} m; Table 2.2 bare rows 7-20 read as bare modes 5-18")
        print(f"{'mode':>4} {'Anal.':>9} {'sbopt':>9} {'diff %':>7} {'Exp.':>9} {'Exp-sb %':>8}"
              f" {'T2.2 bare':>9} {'bare n':>6} {'sbopt':>9} {'diff %':>7}")
        for i in range(20):
            anal = TABLE_4_1_ANAL[tension][i]
            line = f"{i + 1:4d} {anal:9.4f} {f[i]:9.4f} {100 * (f[i] / anal - 1):7.3f}"
            if i >= 6:
                exp = TABLE_4_1_EXP[tension][i - 6]
                bare = TABLE_2_2_BARE[tension][i - 6]
                line += (f" {exp:9.4f} {100 * (exp / f[i] - 1):8.2f} {bare:9.4f} {i - 1:6d}"
                         f" {fb[i - 2]:9.4f} {100 * (bare / fb[i - 2] - 1):7.2f}")
            print(line)


if __name__ == "__main__":
    main()
