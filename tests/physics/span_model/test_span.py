"""The span's damper blocks: each damper's own clamp stiffness, also where a damper repeats."""

import dataclasses

import numpy as np

from sbopt.physics.span_model.span import Span, damper_blocks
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

    from sbopt.physics.span_model.span import layout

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


def test_supports_by_name_and_number_with_their_words():
    """The suspension clamp's k = sqrt(T EI_min) / (1 - sqrt(EI_min / EI)) by hand for Drake
    (EI_min 44.35, EI 1602 N m^2) at 28 kN; names and numbers of supports, their words in
    outputs, and each refusal word for word."""
    import math

    import pytest

    from sbopt.physics.span_model.span import (support_kind, support_label, support_stiffness,
                                               suspension_clamp_stiffness, with_supports)
    from tests.conftest import DRAKE_UNSTRANDED

    ei_min, ei, t = DRAKE.min_bending_stiffness_n_m2, DRAKE.bending_stiffness_n_m2, 28000.0
    k = math.sqrt(t * ei_min) / (1 - math.sqrt(ei_min / ei))
    assert suspension_clamp_stiffness(DRAKE, t) == pytest.approx(k, rel=1e-12)
    span = Span(DRAKE, 300.0, t)
    assert support_stiffness("suspension-clamp", span) == pytest.approx(k, rel=1e-12)
    assert (support_stiffness("pinned"), support_stiffness("clamped"),
            support_stiffness(250.0), support_stiffness(0)) == (0.0, math.inf, 250.0, 0.0)
    assert [support_kind(x) for x in (0.0, math.inf, 250.0)] == ["pinned", "clamped", "elastic"]
    assert support_label(0.0) == "pinned"
    assert support_label(math.inf) == "clamped (full stick: the span's EI into the clamp, a bound)"
    assert support_label(250.0) == "elastic, k = 250 N m/rad"
    clamp = with_supports(span, "suspension-clamp")
    assert clamp.suspension_clamp and clamp.support_rotational_stiffness_n_m_per_rad == \
        pytest.approx(k, rel=1e-12)
    assert support_label(clamp) == (
        f"suspension clamp, strands slipping (k = sqrt(T EI_min) / (1 - sqrt(EI_min/EI)) = "
        f"{k:.4g} N m/rad)")
    pinned = with_supports(clamp, "pinned")
    assert not pinned.suspension_clamp and support_label(pinned) == "pinned"
    assert with_supports(span, 250.0).support_rotational_stiffness_n_m_per_rad == 250.0
    with pytest.raises(ValueError, match=r'^"suspension-clamp" needs the span \(its conductor '
                                         r'and tension\)$'):
        support_stiffness("suspension-clamp")
    with pytest.raises(ValueError, match=r"^supports must be 'pinned', 'clamped', "
                                         r"'suspension-clamp' or a rotational stiffness in "
                                         r"N m/rad, got 'fixed'$"):
        support_stiffness("fixed")
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match=r"^a rotational support stiffness must be >= 0 "
                                             r"N m/rad, got"):
            support_stiffness(bad)
    with pytest.raises(ValueError, match=r'^supports = "suspension-clamp" needs the '
                                         r"conductor's EI_min: give its stranding "
                                         r"\(conductor.layers\) or min_bending_stiffness$"):
        suspension_clamp_stiffness(dataclasses.replace(DRAKE_UNSTRANDED,
                                                       min_bending_stiffness_n_m2=None), t)
