"""Shared pieces of the sbopt commands: option types, output, strain options."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping
from sbopt.store.atomic import write_text_atomic

MAX_MODES = 20_000
"""Most natural frequencies asked for at once (--count)."""

__all__ = ["UsageError", "positive", "count", "damping_option", "emit", "table_out",
           "strain_options", "check_strain_method", "read_csv", "check_records",
           "parse_layout", "MAX_MODES", "PLAUSIBLE_RECORDS"]


class UsageError(ValueError):
    """A command-line value is invalid."""


def positive(name):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not np.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be finite and > 0, got {text!r}")
        return value
    return parse


def count(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--count must be a whole number, got {text!r}") from None
    if not 1 <= value <= MAX_MODES:
        raise argparse.ArgumentTypeError(f"--count must be 1-{MAX_MODES}, got {value}")
    return value


def damping_option(text):
    if text == "thesis-eq-2.8":
        return ThesisSelfDamping()
    if text.startswith("constant:"):
        try:
            ratio = float(text.split(":", 1)[1])
        except ValueError:
            ratio = -1.0
        if np.isfinite(ratio) and ratio >= 0:
            return ConstantDamping(ratio)
    raise argparse.ArgumentTypeError("--damping must be 'constant:ZETA' (e.g. constant:0.006) "
                                     f"or 'thesis-eq-2.8', got {text!r}")


def emit(text: str, output: str | None):
    if output:
        write_text_atomic(output, text)
    else:
        sys.stdout.write(text)


def table_out(table, fmt, output, notes=None, head=""):
    """A table as JSON (a missing value is null), CSV (an empty cell) or text ("n/a")."""
    notes = notes or {}
    if fmt == "json":
        def clean(values):
            return [None if isinstance(v, float) and v != v else v for v in values]

        body = {"assumptions": notes,
                **{k: clean(table[k].tolist()) for k in table.columns}}
        emit(json.dumps(body, allow_nan=False) + "\n", output)
    elif fmt == "csv":
        emit("".join(f"# {k}: {v}\n" for k, v in notes.items()) + table.to_csv(index=False),
             output)
    else:
        emit(head + "".join(f"# {k}: {v}\n" for k, v in notes.items())
             + table.to_string(index=False, float_format=lambda v: f"{v:.4g}", na_rep="n/a")
             + "\n", output)


def strain_options(p, peak_to_peak=False):
    from sbopt.physics.span_model.strain import ALIASES, STRAIN_METHODS

    p.add_argument("--strain-method", choices=tuple(STRAIN_METHODS) + tuple(ALIASES),
                   default="outer-wire",
                   help="suspension-clamp strain (default outer-wire: the outer-layer wire "
                        "with EI_min, exact clamped boundary layer)")
    if peak_to_peak:
        p.add_argument("--peak-to-peak", action="store_true",
                       help="strains peak-to-peak (2x zero-to-peak; the default is zero-to-peak)")


def check_strain_method(span, method):
    from sbopt.physics.span_model.strain import OUTER_WIRE_METHODS, canonical_method

    if canonical_method(method) in OUTER_WIRE_METHODS and not span.conductor.has_outer_wire_data:
        raise UsageError(f"--strain-method {method} (the default: the outer-layer wire) needs "
                         "the conductor's stranding: add conductor.layers to the span file (or "
                         "outer_wire_diameter and min_bending_stiffness), or pass "
                         "--strain-method solid-beam")


def read_csv(path, numeric=()):
    """A CSV file as a DataFrame; UsageError naming the file, and for a non-numeric cell in a
    ``numeric`` column its row (1 = the first data row) and column."""
    import pandas as pd

    try:
        data = pd.read_csv(path, comment="#")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read {path}: {exc}") from None
    for col in numeric:
        if col not in data.columns:
            continue
        values = pd.to_numeric(data[col], errors="coerce")
        bad = values.isna() & data[col].notna() | ~np.isfinite(values.fillna(0.0))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise UsageError(f"{path}: row {row + 1}, column {col}: {data[col].iloc[row]!r} is "
                             "not a finite number; fix or remove that record")
        data[col] = values
    return data


PLAUSIBLE_RECORDS = {"frequency_hz": (0.0, 2000.0, "Hz"), "tension_n": (0.0, 2.0e6, "N"),
                     "amplitude_m": (0.0, 1.0, "m"), "amplitude_pp_over_d": (0.0, 10.0, ""),
                     "damping_ratio": (0.0, 1.0, ""), "power_w_per_m": (0.0, 1e4, "W/m"),
                     "power_w": (0.0, 1e4, "W"), "impedance_n_s_m": (0.0, 1e6, "N s/m")}
"""Ranges a test record's values must lie in: (exclusive low, inclusive high, unit)."""


def check_records(data, path):
    """UsageError naming the row and column of the first implausible record value."""
    for col, (lo, hi, unit) in PLAUSIBLE_RECORDS.items():
        if col not in data.columns:
            continue
        v = data[col].to_numpy(dtype=float)
        bad = np.flatnonzero(~((v > lo) & (v <= hi)))
        if bad.size:
            row = int(bad[0])
            raise UsageError(f"{path}: row {row + 1}, column {col}: {v[row]:g} {unit} is outside "
                             f"the plausible range ({lo:g}, {hi:g}]; fix or remove that record")


def parse_layout(text):
    design = {}
    for part in text.split(","):
        k, sep, v = part.partition("=")
        if not sep:
            raise UsageError(f"--layout takes NAME=VALUE pairs (a0=2.4,b0=2.4,fa0=1,fb0=1), "
                             f"got {part!r}")
        try:
            design[k.strip()] = float(v)
        except ValueError:
            raise UsageError(f"--layout {k}: not a number: {v!r}") from None
    return design
