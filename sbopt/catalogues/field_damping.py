"""The field calibration of the self-damping laws: data, read from ``self_damping.toml``.

``scripts/calibrate_field_damping.py`` writes the file (rerun it after any change of the
energy balance); :mod:`sbopt.physics.wind.self_damping` reads it through
:func:`self_damping_calibration`. This module is a leaf: it imports nothing of sbopt.
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources

__all__ = ["self_damping_calibration", "CALIBRATION_FILE"]

CALIBRATION_FILE = "self_damping.toml"


@lru_cache(maxsize=None)
def self_damping_calibration() -> dict:
    """The calibration file's tables: ``calibration`` (the conditions) and ``laws`` (per law:
    l, m, n, k in SI units, the wind curve's log slope at the calibration amplitude)."""
    text = resources.files(__package__).joinpath(CALIBRATION_FILE).read_text(encoding="utf-8")
    return tomllib.loads(text)
