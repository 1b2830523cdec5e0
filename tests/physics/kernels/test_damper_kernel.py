"""The compiled double-beam clamp stiffness (sbopt.physics.kernels.damper_kernel) against the array
code (sbopt.physics.span_model.dampers, the reference) and against the rigid-body limit in closed form."""

import dataclasses

import numpy as np
import pytest

import sbopt.physics.span_model.dampers as dampers
from tests.conftest import HEAVY_ARM, LIGHT_ARM, thesis_damper


def _both(damper, omega, sign, undamped, monkeypatch):
    fast = damper.clamp_stiffness(omega, sign, undamped=undamped)
    with monkeypatch.context() as m:
        m.setattr(dampers, "_COMPILED_CLAMP", False)
        ref = damper.clamp_stiffness(omega, sign, undamped=undamped)
    return fast, ref


@pytest.mark.parametrize("damper", [
    thesis_damper(0.0), thesis_damper(0.0, loss_factor=0.0),
    dataclasses.replace(thesis_damper(0.0, loss_factor=0.25), inboard=LIGHT_ARM,
                        outboard=HEAVY_ARM, clamp_mass_kg=0.8, clamp_rotary_inertia_kg_m2=2e-3),
], ids=["thesis", "no loss", "swapped, clamp inertia"])
@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("undamped", [False, True])
def test_compiled_clamp_stiffness_equals_the_array_code(damper, sign, undamped, monkeypatch):
    """3 Hz to 1 kHz, and with a messenger loss at the arms' resonances too (there the
    lossless stiffness is infinite: both codes give rounding noise)."""
    at = damper.resonance_frequencies_hz(900.0)
    lossy = damper.messenger_loss_factor > 0 and not undamped
    omega = 2 * np.pi * np.concatenate([np.geomspace(3.0, 1000.0, 3001), at if lossy else []])
    fast, ref = _both(damper, omega.reshape(1, -1), sign, undamped, monkeypatch)
    assert fast.shape == ref.shape == (1, omega.size, 2, 2)
    scale = np.abs(ref).max(axis=(-1, -2), keepdims=True)
    assert np.all(np.abs(fast - ref) <= 1e-11 * scale)
    assert np.all(fast[..., 0, 1] == fast[..., 1, 0])


def test_clamp_stiffness_tends_to_the_rigid_body_mass_matrix():
    """Far below the arms' first resonance each arm moves as a rigid body, so D -> -omega^2 M
    with M the damper's rigid mass matrix about the clamp: total mass, first moment and second
    moment (tip mass at L, messenger mu L at L/2, mu L^3/3, tip rotary inertia), plus h^2 Md
    on the rotation (closed form, to (f / f1)^2)."""
    d = thesis_damper(0.0)
    omega = 2 * np.pi * 0.01
    got = d.clamp_stiffness(np.array([omega]), 1)[0] / -omega**2
    m = np.zeros((2, 2))
    for arm, sgn in d.arms(1):
        mu, length = arm.messenger_mass_per_length_kg_m, arm.messenger_length_m
        m[0, 0] += arm.mass_kg + mu * length
        m[0, 1] += sgn * (arm.mass_kg * length + mu * length**2 / 2)
        m[1, 1] += arm.mass_kg * length**2 + arm.rotary_inertia_kg_m2 + mu * length**3 / 3
    m[1, 0] = m[0, 1]
    m[1, 1] += d.clamp_height_m**2 * d.suspended_mass_kg
    np.testing.assert_allclose(got.real, m, rtol=1e-5, atol=1e-6)
