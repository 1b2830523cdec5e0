"""The suspension clamp (issue 30 section 1): a clamp whose strands slip, as a rotational spring
k = sqrt(T EI_min) / (1 - sqrt(EI_min/EI)), against an independent finite-element beam with a
slipped zone of EI_min at clamped ends; the full-stick clamp and the pin as the bounds; what
the slipped zone's length does to the clamp strain."""

import dataclasses
import math

import numpy as np
import pytest

from sbopt.io.span_file import parse_span
from sbopt.physics.span_model.damping import ConstantDamping
from sbopt.physics.span_model.modes import natural_frequencies_hz
from sbopt.physics.span_model.response import PointForce, harmonic_response
from sbopt.physics.span_model.span import suspension_clamp_stiffness, with_supports
from tests.reference.fe_model import FEModel

# Drake (ASTM B232 26/7) at 27.84 kN on a 40 m span: short enough for 1 cm elements
SPAN = parse_span({"conductor": {"catalogue": "Drake"},
                   "span": {"length": 40.0, "tension": 27840.0}})
C = SPAN.conductor


def test_stiffness_by_hand():
    # EI_min = 7 x 206.8 GPa x pi 3.454^4 / 64 + 26 x 68.9 GPa x pi 4.442^4 / 64 = 44.35 N m^2
    ei_min = (7 * 206.8e9 * math.pi * 0.003454**4 + 26 * 68.9e9 * math.pi * 0.004442**4) / 64
    k = math.sqrt(27840.0 * ei_min) / (1 - math.sqrt(ei_min / C.bending_stiffness_n_m2))
    assert suspension_clamp_stiffness(C, 27840.0) == pytest.approx(k, rel=1e-9)
    assert 1.1e3 < math.sqrt(0.2 * 139_900 * ei_min) < 1.3e3  # "about sqrt(T EI_min)"


@pytest.mark.parametrize("slip_m", [0.05, 0.2])
def test_natural_frequencies_against_a_slipped_clamp_fe_model(slip_m):
    """Every natural frequency below 60 Hz (31 modes) of an FE beam clamped at both ends with a
    slipped zone of EI_min over slip_m at each (EI elsewhere, 4 mm elements in the zone) is
    reproduced by the suspension-clamp spring to 0.1 %; pinned ends are off by about 0.2 %,
    full-stick clamps (the span's EI into the clamp) by 1 %."""
    fe = FEModel(dataclasses.replace(SPAN, support_rotational_stiffness_n_m_per_rad=math.inf),
                 0.01, slip_zone=(slip_m, C.min_bending_stiffness_n_m2))
    f_fe = fe.natural_frequencies_hz(60.0)
    err = {}
    for name in ("suspension-clamp", "pinned", "clamped"):
        f = natural_frequencies_hz(with_supports(SPAN, name), max_frequency_hz=60.0)
        n = min(f.size, f_fe.size)
        assert abs(f.size - f_fe.size) <= 1
        err[name] = np.max(np.abs(f[:n] / f_fe[:n] - 1))
    assert err["suspension-clamp"] < 1e-3
    assert err["pinned"] > 1.5e-3 and err["clamped"] > 8e-3
    assert err["suspension-clamp"] < 0.5 * err["pinned"]


def test_the_spring_follows_the_tension():
    span = with_supports(SPAN, "suspension-clamp")
    assert span.supports == "suspension-clamp"
    higher = dataclasses.replace(span, tension_n=35000.0)
    assert higher.support_rotational_stiffness_n_m_per_rad == pytest.approx(
        suspension_clamp_stiffness(C, 35000.0))
    assert with_supports(span, "pinned").support_rotational_stiffness_n_m_per_rad == 0.0
    doc = {"conductor": {"catalogue": "Drake"},
           "span": {"length": 40.0, "tension": 27840.0, "supports": "suspension-clamp"}}
    parsed = parse_span(doc)
    assert parsed.suspension_clamp and parsed.support_rotational_stiffness_n_m_per_rad == \
        pytest.approx(suspension_clamp_stiffness(C, 27840.0))


def fe_clamp_strain_over_amplitude(slip_m, freqs, x_force=13.7, zeta=0.01):
    """FE: outer-wire strain at the clamp, (d_a/2)|w''(0)| from the first element's cubic in
    the slipped zone, over the antinode amplitude, for a point force."""
    fe = FEModel(dataclasses.replace(SPAN, support_rotational_stiffness_n_m_per_rad=math.inf),
                 0.01, slip_zone=(slip_m, C.min_bending_stiffness_n_m2),
                 extra_nodes_m=(x_force,), conductor_loss_factor=2 * zeta)
    sol = fe.response(freqs, [(x_force, 1.0)])
    h = fe.x[1] - fe.x[0]
    w1, t1 = sol[:, fe.node_dof(fe.x[1], 0)], sol[:, fe.node_dof(fe.x[1], 1)]
    curvature = np.abs((6 * w1 - 2 * h * t1) / h**2)
    ymax = np.abs(sol[:, [fe.node_dof(x, 0) for x in fe.x[1:-1]]]).max(axis=1)
    return 0.5 * C.outer_wire_diameter_m * curvature / ymax


def test_slipped_zone_length_is_a_stated_uncertainty_of_the_strain():
    """The outer-wire strain formula (the suspension-clamp model's free-loop slope, EI_min's
    boundary layer) against the FE beam's clamp curvature in a slipped zone, both per unit
    antinode amplitude: at 10 Hz a zone of 10-20 cm gives the formula within 3 %, one confined
    to 5 cm 9-16 % more (the physics notes' 9-13 %); at 45 Hz a sharp step to EI_min anywhere
    within 40 cm of the clamp gives 10-35 % more. sbopt states this in every strain definition
    (:data:`sbopt.physics.span_model.strain.SLIP_ZONE_NOTE`)."""
    from sbopt.physics.span_model.strain import SLIP_ZONE_NOTE

    freqs = np.array([10.3, 44.9])
    r = harmonic_response(with_supports(SPAN, "suspension-clamp"), freqs, PointForce(13.7, 1.0),
                          damping=ConstantDamping(0.01))
    formula = r.suspension_strain("outer-wire")[:, 0] / r.antinode_amplitude_m
    ratio = {s: fe_clamp_strain_over_amplitude(s, freqs) / formula for s in (0.05, 0.1, 0.2)}
    assert abs(ratio[0.1][0] - 1) < 0.03 and abs(ratio[0.2][0] - 1) < 0.03
    assert 1.09 < ratio[0.05][0] < 1.16
    assert all(1.10 < ratio[s][1] < 1.35 for s in ratio)
    assert "5 cm" in SLIP_ZONE_NOTE and "45 Hz" in SLIP_ZONE_NOTE
