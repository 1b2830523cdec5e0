"""Strain relations (physics notes section 5)."""

import numpy as np
import pytest

from sbopt.physics.beam import wavenumbers
from sbopt.physics.damping import ConstantDamping
from sbopt.physics.response import PointForce, harmonic_response
from sbopt.physics.span import Span
from sbopt.physics.strain import (boundary_layer_strain, fymax_strain, legacy_thesis_strain,
                                  poffenberger_swart_amplitude_m, poffenberger_swart_strain)
from tests.conftest import DRAKE

D, M, EI = DRAKE.diameter_m, DRAKE.mass_per_length_kg_m, DRAKE.bending_stiffness_n_m2
T = 27840.0


def test_fymax_equals_boundary_layer_for_a_string_loop():
    """For a free loop y0 sin(alpha x), theta = alpha y0 with alpha = 2 pi f sqrt(m/T), and the
    boundary-layer strain (d/2) sqrt(T/EI) theta is exactly pi d f y0 sqrt(m/EI)."""
    f, y0 = 30.0, 0.002
    theta = 2 * np.pi * f * np.sqrt(M / T) * y0
    assert boundary_layer_strain(theta, D, T, EI) == pytest.approx(fymax_strain(f, y0, D, M, EI))


def test_strain_methods_agree_on_a_bare_span():
    # light damping: with more, the loop amplitude decays away from the force (a travelling
    # component) and y_max (the largest loop) exceeds the loop at the clamp by ~zeta
    span = Span(DRAKE, 27.25, T, (), ConstantDamping(0.0005))
    f = np.linspace(10, 50, 9)
    r = harmonic_response(span, f, PointForce(13.625, 10.0))
    bl = r.suspension_strain("boundary-layer")[:, 0]
    fy = r.suspension_strain("fymax")[:, 0]
    # On a bare pinned span w = y0 sin(alpha x) exactly, so theta = alpha y0, while f y_max
    # assumes the string wavenumber k = 2 pi f sqrt(m/T): their ratio is alpha / k (EI makes
    # the loop longer, ~10 % at 45 Hz for Drake at 27.84 kN).
    alpha, _ = wavenumbers(2 * np.pi * f, T, EI, M)
    k = 2 * np.pi * f * np.sqrt(M / T)
    assert np.allclose(bl / fy, alpha.real / k, rtol=3e-4)


def test_legacy_thesis_strain_overstates_about_17_times():
    """Section 5.3's formula is the free-loop slope: ~17x the clamp strain for Drake at 27.84 kN."""
    f, y0 = 20.0, 0.001
    ratio = legacy_thesis_strain(f, y0, D, M, T) / fymax_strain(f, y0, D, M, EI)
    assert ratio == pytest.approx(2 * np.sqrt(EI / T) / D, rel=1e-12)
    assert 16.0 < ratio < 18.0


def test_poffenberger_swart_is_consistent_with_the_boundary_layer():
    """K Y_b from the clamped boundary-layer shape gives (d_a/2) p theta: the wire strain."""
    theta, d_a = 0.004, 0.00444
    yb = poffenberger_swart_amplitude_m(theta, T, EI)
    eps = poffenberger_swart_strain(yb, d_a, T, EI)
    assert eps == pytest.approx(0.5 * d_a * np.sqrt(T / EI) * theta, rel=1e-12)
    # Y_b at 89 mm is of the order of theta * 89 mm less the boundary layer
    assert 0 < yb < 2 * theta * 0.089
