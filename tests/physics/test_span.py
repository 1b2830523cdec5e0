"""The span's damper blocks: each damper's own clamp stiffness, also where a damper repeats."""

import dataclasses

import numpy as np

from sbopt.physics.span import Span, damper_blocks
from tests.conftest import DRAKE, HEAVY_ARM, LIGHT_ARM, chapter3_damper, thesis_damper


def test_damper_blocks_are_each_dampers_own_clamp_stiffness():
    """damper_blocks computes a repeated damper once and takes the same damper turned round
    (the other end) as its mirror image; every block must still equal that damper's own
    clamp_stiffness at its own inboard sign, for identical, turned-round (arms swapped),
    different and lumped dampers."""
    length = 300.0
    swapped = dataclasses.replace(thesis_damper(0.0), inboard=LIGHT_ARM, outboard=HEAVY_ARM)
    dampers = (thesis_damper(1.2), thesis_damper(length - 1.2), thesis_damper(2.5),
               dataclasses.replace(swapped, position_m=length - 2.5),
               thesis_damper(length - 4.0, loss_factor=0.2), chapter3_damper(3.3),
               chapter3_damper(length - 3.3))
    span = Span(DRAKE, length, 28000.0, dampers)
    omega = 2 * np.pi * np.geomspace(3.0, 150.0, 200)
    got = damper_blocks(span, omega)
    assert got.shape == omega.shape + (len(dampers), 2, 2)
    for j, d in enumerate(dampers):
        own = d.clamp_stiffness(omega, span.inboard_sign(d))
        np.testing.assert_array_equal(got[..., j, :, :], own)
    assert np.any(got[..., 0, 0, 1] != got[..., 1, 0, 1])  # the mirror is not the identity
