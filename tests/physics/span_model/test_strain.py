"""Clamp strain as the industry defines it (outer-layer wire, EI_min), supports, loop slopes."""

import dataclasses
import math

import numpy as np
import pytest

from sbopt.physics.span_model.beam import wavenumbers
from sbopt.physics.span_model.damping import ConstantDamping
from sbopt.physics.span_model.modes import modes
from sbopt.physics.span_model.response import PointForce, harmonic_response
from sbopt.physics.span_model.span import Span
from sbopt.physics.span_model.strain import (boundary_layer_curvature_per_m, clamp_strain,
                                             fymax_strain, legacy_thesis_strain, loop_slope_rad,
                                             outer_wire_strain, poffenberger_swart_amplitude_m,
                                             poffenberger_swart_strain, solid_beam_strain)
from tests.conftest import DRAKE, DRAKE_STRANDED, DRAKE_UNSTRANDED

D, M, EI = DRAKE.diameter_m, DRAKE.mass_per_length_kg_m, DRAKE.bending_stiffness_n_m2
T = 27840.0


def test_drake_ei_min_from_its_stranding_by_hand():
    """26 x 4.442 mm aluminium (68.9 GPa) + 7 x 3.454 mm steel (206.8 GPa), n E pi d^4 / 64."""
    al = 26 * 68.9e9 * math.pi * 0.004442**4 / 64  # 34.23 N m^2
    st = 7 * 206.8e9 * math.pi * 0.003454**4 / 64  # 10.12 N m^2
    assert DRAKE_STRANDED.min_bending_stiffness_n_m2 == pytest.approx(al + st, rel=1e-12)
    assert DRAKE_STRANDED.min_bending_stiffness_n_m2 == pytest.approx(44.35, abs=0.01)
    assert DRAKE_STRANDED.outer_wire_diameter_m == 0.004442
    assert DRAKE_STRANDED.outer_wire_youngs_modulus_pa == 68.9e9
    # EI_max (no slip): the measured 1602 N m^2 lies between EI_min and EI_max (~1604)
    assert DRAKE_STRANDED.min_bending_stiffness_n_m2 < EI <= DRAKE_STRANDED.max_bending_stiffness_n_m2
    # concentric layers 1 + 6 steel, 10 + 16 aluminium give Drake's 28.14 mm to 0.05 %
    assert DRAKE_STRANDED.stranded_diameter_m == pytest.approx(0.028143, rel=5e-4)


def _ratio_at_modes(span):
    """Per mode: (frequency Hz, |w'(0)|, |w''(0)|, far-field loop amplitude).

    The loop amplitude is taken over the middle half of the span, away from the boundary
    layers (next to a clamped end the first antinode bulges ~2 % above the far field).
    """
    ms = modes(span, max_frequency_hz=150.0)
    x = np.linspace(0.25 * span.length_m, 0.75 * span.length_m, 20001)
    shape = ms.conductor_shape(x)
    return (ms.frequencies_hz, np.abs(ms.conductor_shape([0.0], 1)[:, 0]),
            np.abs(ms.conductor_shape([0.0], 2)[:, 0]), np.abs(shape).max(axis=1))


def test_boundary_layer_curvature_against_a_clamped_span_at_its_resonances():
    """The pinned span's boundary-layer curvature theta sqrt(T/EI + 2 alpha^2) against the exact
    curvature w''(0) of the same span with clamped ends, per unit antinode amplitude, at every
    resonance over 5-150 Hz (physics notes 5): they differ only by the clamped end's small
    frequency shift, while sqrt(T/EI) alone is 15-35 % low in the upper band."""
    pinned = Span(DRAKE, 27.25, T)
    clamped = dataclasses.replace(pinned, support_rotational_stiffness_n_m_per_rad=math.inf)
    fp, slope, _, yp = _ratio_at_modes(pinned)
    fc, _, curv, yc = _ratio_at_modes(clamped)
    n = min(fp.size, fc.size)
    keep = fp[:n] >= 5.0
    alpha = wavenumbers(2 * np.pi * fp[:n], T, EI, M)[0].real
    predicted = boundary_layer_curvature_per_m(slope[:n], T, EI, alpha) / yp[:n]
    exact = curv[:n] / yc[:n]
    rel = np.abs(predicted / exact - 1.0)[keep]
    # each clamped end moves the loop's node in by atan(alpha/beta)/alpha ~ 1/beta (0.24 m):
    # at the same mode number the clamped loops are ~2/(beta L) = 1.7-2 % shorter
    assert rel.max() < 0.021
    # with that shift taken out (the pinned loop slope per unit amplitude scaled to the clamped
    # mode's wavenumber) the relation is exact to the shapes' sampling
    alpha_c = wavenumbers(2 * np.pi * fc[:n], T, EI, M)[0].real
    shifted = boundary_layer_curvature_per_m(slope[:n] * alpha_c / alpha, T, EI, alpha_c) / yp[:n]
    assert np.abs(shifted / exact - 1.0)[keep].max() < 1e-3
    old = (np.sqrt(T / EI) * slope[:n] / yp[:n]) / exact
    upper = keep & (fp[:n] > 40.0)
    assert np.all(1.0 - old[upper] > 0.15)
    assert (1.0 - old[keep]).max() > 0.35  # and more at 150 Hz


def test_loop_slope_is_the_same_far_field_for_any_support():
    """The free-loop slope extracted at a pinned end (w') and at a clamped end (from w'') of
    the same bare span agree per unit antinode amplitude (the far field is the same loop)."""
    pinned = Span(DRAKE, 27.25, T)
    clamped = dataclasses.replace(pinned, support_rotational_stiffness_n_m_per_rad=math.inf)
    fp, slope, _, yp = _ratio_at_modes(pinned)
    fc, _, curv, yc = _ratio_at_modes(clamped)
    n = min(fp.size, fc.size)
    a, b = wavenumbers(2 * np.pi * fc[:n], T, EI, M)
    from_clamped = loop_slope_rad(0.0, curv[:n], a, b) / yc[:n]
    # the loop slope per unit amplitude is alpha: same mode number, slightly shifted frequency
    ap = wavenumbers(2 * np.pi * fp[:n], T, EI, M)[0].real
    assert np.allclose(slope[:n] / yp[:n] / ap, 1.0, rtol=2e-3)
    assert np.allclose(from_clamped / a.real, 1.0, rtol=2e-3)
    # a pinned end: the loop slope is w'(0) itself
    assert loop_slope_rad(0.01 + 0.002j, 0.0, a[3], b[3]) == pytest.approx(abs(0.01 + 0.002j))


def test_outer_wire_strain_is_fymax_for_a_string_loop():
    """For a free loop y0 sin(k x), k = 2 pi f sqrt(m/T): (d_a/2) k y0 sqrt(T/EI_min) is exactly
    the EPRI pi d_a f y0 sqrt(m/EI_min); the 2 alpha^2 term is what f y_max leaves out."""
    c = DRAKE_STRANDED
    f, y0 = 30.0, 0.002
    theta = 2 * np.pi * f * np.sqrt(M / T) * y0
    ow0 = outer_wire_strain(theta, c.outer_wire_diameter_m, T, c.min_bending_stiffness_n_m2, 0.0)
    fy = fymax_strain(f, y0, c.outer_wire_diameter_m, M, c.min_bending_stiffness_n_m2)
    assert ow0 == pytest.approx(fy, rel=1e-12)
    alpha = 2 * np.pi * f * np.sqrt(M / T)
    ow = outer_wire_strain(theta, c.outer_wire_diameter_m, T, c.min_bending_stiffness_n_m2, alpha)
    assert ow / ow0 == pytest.approx(np.sqrt(1 + 2 * alpha**2 * c.min_bending_stiffness_n_m2 / T))
    assert 1.0 < ow / ow0 < 1.02  # with EI_min the 2 alpha^2 term is small


def test_outer_wire_and_solid_beam_at_7_m_s_on_drake():
    """At the 7 m/s Strouhal frequency (49.7 Hz): the solid-beam fibre with EI = 1602 carries the
    2 alpha^2 term at +27 %; the outer wire with EI_min barely (<1 %)."""
    c = DRAKE_STRANDED
    f = 0.2 * 7.0 / D
    alpha = wavenumbers(2 * np.pi * f, T, EI, M)[0].real
    theta = 0.01
    sb = solid_beam_strain(theta, D, T, EI, alpha)
    assert sb / (0.5 * D * np.sqrt(T / EI) * theta) == pytest.approx(
        np.sqrt(1 + 2 * alpha**2 * EI / T), rel=1e-12)
    assert 1.2 < np.sqrt(1 + 2 * alpha**2 * EI / T) < 1.35
    ei_min = c.min_bending_stiffness_n_m2
    ow = outer_wire_strain(theta, c.outer_wire_diameter_m, T, ei_min, alpha)
    low = 0.5 * c.outer_wire_diameter_m * np.sqrt(T / ei_min) * theta
    assert 1.0 < ow / low < 1.01


def test_poffenberger_swart_is_the_low_frequency_outer_wire_strain():
    """K Y_b from the clamped boundary-layer shape with p = sqrt(T/EI_min) gives (d_a/2) p theta."""
    c = DRAKE_STRANDED
    theta, ei_min = 0.004, c.min_bending_stiffness_n_m2
    yb = poffenberger_swart_amplitude_m(theta, T, ei_min)
    eps = poffenberger_swart_strain(yb, c.outer_wire_diameter_m, T, ei_min)
    assert eps == pytest.approx(0.5 * c.outer_wire_diameter_m * np.sqrt(T / ei_min) * theta,
                                rel=1e-12)
    assert clamp_strain("poffenberger-swart", c, T, 30.0, 1.0, theta) == pytest.approx(eps)
    # Y_b (peak-to-peak at 89 mm) is twice theta times 89 mm less the boundary layer 1/p
    p = np.sqrt(T / ei_min)
    assert yb == pytest.approx(2 * theta * (0.089 - (1 - np.exp(-p * 0.089)) / p), rel=1e-12)
    # K = E_a d_a p^2 / (4 (exp(-px) - 1 + px)) by hand for Drake at 27.84 kN with EI_min =
    # 44.35 N m^2: p = 25.05 1/m, px = 2.230, K = 35.9 MPa per mm of Y_b
    k_mpa_per_mm = 68.9e3 * 4.442 * (27840 / 44.35 / 1e6) / (4 * (np.exp(-2.230) - 1 + 2.230))
    assert poffenberger_swart_strain(1e-3, c.outer_wire_diameter_m, T, ei_min) * 68.9e3 == \
        pytest.approx(k_mpa_per_mm, rel=2e-3)
    assert k_mpa_per_mm == pytest.approx(35.9, abs=0.1)


def test_legacy_thesis_strain_overstates_about_17_times():
    """Section 5.3's formula is the free-loop slope: ~17x the solid-beam strain for Drake."""
    f, y0 = 20.0, 0.001
    ratio = legacy_thesis_strain(f, y0, D, M, T) / fymax_strain(f, y0, D, M, EI)
    assert ratio == pytest.approx(2 * np.sqrt(EI / T) / D, rel=1e-12)
    assert 16.0 < ratio < 18.0


def test_response_strain_methods_on_a_bare_span():
    """On a lightly damped bare pinned span, outer-wire strain = (d_a/2) |w'(0)| sqrt(T/EI_min +
    2 alpha^2) from the response's own slope, and f y_max with EI_min follows the antinode."""
    span = Span(DRAKE_STRANDED, 27.25, T, (), ConstantDamping(0.0005))
    f = np.linspace(10, 50, 9)
    r = harmonic_response(span, f, PointForce(13.625, 10.0))
    c = DRAKE_STRANDED
    alpha = wavenumbers(2 * np.pi * f, T, EI, M)[0].real
    expected = (0.5 * c.outer_wire_diameter_m * np.abs(r.support_slopes_rad[:, 0])
                * np.sqrt(T / c.min_bending_stiffness_n_m2 + 2 * alpha**2))
    assert np.allclose(r.suspension_strain()[:, 0], expected, rtol=1e-9)
    fy = r.suspension_strain("fymax")[:, 0]
    assert np.allclose(fy, np.pi * c.outer_wire_diameter_m * f * r.antinode_amplitude_m
                       * np.sqrt(M / c.min_bending_stiffness_n_m2), rtol=1e-12)
    with pytest.raises(ValueError, match="stranding"):
        harmonic_response(Span(DRAKE_UNSTRANDED, 27.25, T), f,
                          PointForce(13.625)).suspension_strain()


def test_clamp_strain_dispatches_each_method_to_its_formula_by_hand():
    """Every named method (and the alias) reaches its own relation, written out here from the
    module docstring's definitions, with Drake's stranding (d_a 4.442 mm, EI_min 44.35 N m^2)
    at 27.84 kN, 20 Hz, theta = 2 mrad, y_max = 5 mm."""
    from sbopt.physics.span_model.strain import (canonical_method, curvature_strain,
                                                 describe_method, needs_amplitude)

    c = DRAKE_STRANDED
    f, theta, y = 20.0, 2e-3, 5e-3
    alpha = 2 * math.pi * f * math.sqrt(M / T)
    da, ei_min = c.outer_wire_diameter_m, c.min_bending_stiffness_n_m2
    ei = c.bending_stiffness_n_m2
    p = math.sqrt(T / ei_min)
    yb = 2 * theta * (p * 0.089 - 1 + math.exp(-p * 0.089)) / p
    hand = {
        "outer-wire": da / 2 * theta * math.sqrt(T / ei_min + 2 * alpha**2),
        "poffenberger-swart": da * p**2 * yb / (4 * (math.exp(-p * 0.089) - 1 + p * 0.089)),
        "solid-beam": D / 2 * theta * math.sqrt(T / ei + 2 * alpha**2),
        "boundary-layer": D / 2 * theta * math.sqrt(T / ei + 2 * alpha**2),
        "fymax": math.pi * da * f * y * math.sqrt(M / ei_min),
        "legacy-thesis": math.pi * D * (2 * y / D) * f * math.sqrt(M / T),
    }
    for method, value in hand.items():
        got = clamp_strain(method, c, T, f, alpha, loop_slope=theta, antinode_amplitude_m=y)
        assert float(got) == pytest.approx(value, rel=1e-12), method
    assert canonical_method("boundary-layer") == "solid-beam"
    assert [needs_amplitude(m) for m in hand] == [False, False, False, False, True, True]
    with pytest.raises(ValueError, match=r"unknown strain method 'wire'; use outer-wire, "
                                         r"poffenberger-swart, fymax, solid-beam, "
                                         r"legacy-thesis, boundary-layer"):
        canonical_method("wire")
    with pytest.raises(ValueError, match=r"'fymax' needs the conductor's stranding "
                                         r"\(conductor.layers\) or outer_wire_diameter and "
                                         r"min_bending_stiffness; add them or use "
                                         r"strain_method = 'solid-beam'"):
        clamp_strain("fymax", DRAKE_UNSTRANDED, T, f, alpha, antinode_amplitude_m=y)
    assert describe_method("fymax").endswith(", zero-to-peak")
    assert describe_method("fymax", peak_to_peak=True).endswith(
        ", PEAK-TO-PEAK (2x zero-to-peak)")
    assert describe_method("boundary-layer") == describe_method("solid-beam")
    assert curvature_strain(-0.02, 0.028) == pytest.approx(0.5 * 0.028 * 0.02, rel=1e-15)
