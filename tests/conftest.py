"""Shared inputs: the thesis's conductor and damper (Table 2.1), built from cited data."""

from __future__ import annotations

from pathlib import Path

import pytest

from sbopt.physics.span_model.conductor import MATERIAL_MODULUS_PA, Conductor, WireLayer
from sbopt.physics.span_model.dampers import DamperArm, DoubleBeamDamper, LumpedDamper

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"

# Thesis Table 2.1 (Drake 795 kcmil 26/7 and the tested damper) with its ASTM B232 stranding:
# 7 steel wires of 0.1360 in (3.454 mm), 26 aluminium wires of 0.1749 in (4.442 mm)
_AL, _ST = MATERIAL_MODULUS_PA["aluminium"], MATERIAL_MODULUS_PA["steel"]
DRAKE = Conductor(
    diameter_m=0.028143, mass_per_length_kg_m=1.628, bending_stiffness_n_m2=1602.0,
    rated_tensile_strength_n=139200.0,
    layers=(WireLayer(1, 0.003454, _ST, "steel"), WireLayer(6, 0.003454, _ST, "steel"),
            WireLayer(10, 0.004442, _AL, "aluminium"), WireLayer(16, 0.004442, _AL, "aluminium")))
DRAKE_STRANDED = DRAKE
# ... and without stranding data (outer-wire strains cannot be computed for it)
DRAKE_UNSTRANDED = Conductor(diameter_m=0.028143, mass_per_length_kg_m=1.628,
                             bending_stiffness_n_m2=1602.0, rated_tensile_strength_n=139200.0)
HEAVY_ARM = DamperArm(3.4, 0.0175, 0.30, 31.8, 0.25)
LIGHT_ARM = DamperArm(1.46, 0.015, 0.22, 31.8, 0.25)


def thesis_damper(position_m, loss_factor=0.1, **kw):
    """The thesis damper with its heavy arm towards mid-span (physics notes section 1)."""
    return DoubleBeamDamper(position_m, 0.05, HEAVY_ARM, LIGHT_ARM,
                            messenger_loss_factor=loss_factor, **kw)


def chapter3_damper(position_m, damping=0.0):
    """Thesis Chapter 3 lumped damper with the inputs of physics notes section 1."""
    return LumpedDamper(position_m, 0.2, 1356.96 / 16.7603**2, 1356.96, damping)


@pytest.fixture
def drake():
    return DRAKE


# CI runs derandomised (reproducible) property tests; locally hypothesis explores freely.
import os  # noqa: E402

from hypothesis import settings  # noqa: E402

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
