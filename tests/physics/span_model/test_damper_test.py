"""Virtual damper test (thesis Chapter 2; IEC 61897 forced response)."""

import dataclasses

import numpy as np
import pytest

from sbopt.physics.span_model.damper_test import damper_test
from tests.conftest import thesis_damper


def test_four_resonances_of_the_asymmetric_damper():
    """Thesis Section 2.5: the tested asymmetric damper shows four resonances."""
    r = damper_test(thesis_damper(1.0), np.geomspace(3, 150, 2000))
    assert r.resonances_hz.size == 4


def test_equation_2_2_and_power():
    r = damper_test(thesis_damper(1.0), np.geomspace(10, 60, 50), velocity_m_s=0.1)
    assert np.allclose(r.c_eq_n_s_m, r.impedance_n_s_m.real, rtol=1e-12)
    assert np.allclose(r.power_w, 0.5 * r.c_eq_n_s_m * 0.1**2, rtol=1e-12)
    assert np.all(r.power_w > 0)


def test_rigid_body_limit_and_resonances_at_the_clamped_arm_frequencies():
    d = thesis_damper(1.0, loss_factor=0.01)
    total = d.suspended_mass_kg
    low = damper_test(d, [0.2])
    assert abs(low.impedance_n_s_m[0]) == pytest.approx(2 * np.pi * 0.2 * total, rel=2e-3)
    # with light damping the c_d peaks sit at the arms' clamped natural frequencies, where the
    # Wittrick-Williams internal count steps
    f = np.geomspace(3, 150, 20000)
    steps = f[1:][np.diff(d.internal_count(2 * np.pi * f)) > 0]
    r = damper_test(d, np.geomspace(3, 150, 4000))
    assert steps.size == r.resonances_hz.size == 4
    assert np.allclose(np.sort(r.resonances_hz), steps, rtol=0.02)
    heavy = dataclasses.replace(d, messenger_loss_factor=0.3)
    assert damper_test(heavy, [20.0]).power_w[0] > 0
