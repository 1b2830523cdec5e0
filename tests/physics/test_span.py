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


def test_layout_nodes_and_lookups_by_hand():
    """Nodes at 0, the clamps, the extras and L (m); points within 1 nm share a node, a point
    next to L ends exactly at L; 0 and L are not inner points; a lookup off every node fails."""
    import pytest

    from sbopt.physics.span import layout

    length = 300.0
    span = Span(DRAKE, length, 28000.0, (thesis_damper(1.2), thesis_damper(length - 1.2)))
    lay = layout(span, [50.0, 50.0 + 1e-10, length - 1e-10])
    np.testing.assert_array_equal(lay.positions_m, [0.0, 1.2, 50.0, length - 1.2, length])
    assert lay.damper_nodes == (1, 3)
    assert lay.node_of(50.0) == 2 and lay.node_of(length) == 4
    with pytest.raises(ValueError, match=r"no node at x = 50.5 m"):
        lay.node_of(50.5)
    for bad in (0.0, length, -1.0, length + 1.0):
        with pytest.raises(ValueError, match=r"node outside the span \(0, 300\) m"):
            layout(span, [bad])
    assert span.inboard_sign(span.dampers[0]) == 1 and span.inboard_sign(span.dampers[1]) == -1
