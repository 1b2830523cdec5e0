"""Forced harmonic response: closed forms, power balance, FE reference, reciprocity, damping."""

import dataclasses
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from sbopt.io.span_file import load_span
from sbopt.physics.span_model.conductor import bare_span_frequencies_hz
from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.damping import ConstantDamping, ThesisSelfDamping
from sbopt.physics.span_model.modal import modal_displacement
from sbopt.physics.span_model.modes import modes
from sbopt.physics.span_model.response import DistributedForce, PointForce, harmonic_response
from sbopt.physics.span_model.span import Span
from tests.conftest import DRAKE, PROBLEMS, chapter3_damper, thesis_damper
from tests.physics.span_model.test_modes import random_spans
from tests.reference.fe_model import FEModel

M, EI = DRAKE.mass_per_length_kg_m, DRAKE.bending_stiffness_n_m2


def test_bare_span_matches_closed_form_modal_series():
    """Pinned bare span, hysteretic damping on T and EI: the exact response equals the modal
    series with sin(n pi x / L) modes and Eq 4.44 frequencies (independent closed form)."""
    length, tension, zeta, x_f = 27.25, 27840.0, 0.004, 9.1
    span = Span(DRAKE, length, tension, (), ConstantDamping(zeta))
    f = np.array([3.3, 11.0, 24.49, 48.0, 130.0])
    x = np.array([0.7, 9.1, 20.0])
    r = harmonic_response(span, f, PointForce(x_f, 10.0))
    n = np.arange(1, 20001)[:, None]
    wn = 2 * np.pi * bare_span_frequencies_hz(DRAKE, length, tension, n[:, 0])[:, None]
    w = 2 * np.pi * f[None, :]
    den = wn**2 * (1 + 2j * zeta) - w**2  # (n, F)
    phi_f = np.sin(n * np.pi * x_f / length)
    series = (2 / (M * length)) * 10.0 * np.einsum(
        "nf,np->fp", phi_f / den, np.sin(n * np.pi * x[None, :] / length))
    got = r.displacement(x)
    assert np.max(np.abs(got - series) / np.abs(series).max(axis=1, keepdims=True)) < 1e-7
    slope = (2 / (M * length)) * 10.0 * np.sum(phi_f * (n * np.pi / length) / den, axis=0)
    assert np.max(np.abs(r.support_slopes_rad[:, 0] - slope) / np.abs(slope)) < 1e-4


def _conductor_dissipation_by_quadrature(r):
    """1/2 omega eta int (T |w'|^2 + EI |w''|^2) dx, Gauss-Legendre per segment."""
    pos = r.layout.positions_m
    total = np.zeros(r.frequency_hz.size)
    alpha_max = 2 * np.pi * r.frequency_hz.max() * np.sqrt(M / r.span.tension_n)
    for a, b in zip(pos[:-1], pos[1:]):
        npts = int(min(4000, 64 + 12 * alpha_max * (b - a)))
        xg, wg = np.polynomial.legendre.leggauss(npts)
        x = 0.5 * (b - a) * (xg + 1) + a
        x = np.clip(x, a + 1e-12, b - 1e-12)
        w1 = r.displacement(x, 1)
        w2 = r.displacement(x, 2)
        dens = r.span.tension_n * np.abs(w1) ** 2 + EI * np.abs(w2) ** 2
        total += 0.5 * r.omega * r.loss_factor * (dens @ (0.5 * (b - a) * wg))
    return total


def _damper_dissipation_by_quadrature(r, i):
    d = r.span.dampers[i]
    q = r.clamp_dofs(i)
    if isinstance(d, LumpedDamper):
        z = d.suspended_displacement(r.omega, q)
        return 0.5 * d.damping_n_s_per_m * r.omega**2 * np.abs(z - q[:, 0]) ** 2
    assert isinstance(d, DoubleBeamDamper)
    total = np.zeros(r.frequency_hz.size)
    for arm, sgn in d.arms(r.span.inboard_sign(d)):
        xg, wg = np.polynomial.legendre.leggauss(64)
        xm = 0.5 * arm.messenger_length_m * (xg + 1)
        root = np.stack([q[:, 0], sgn * q[:, 1]], axis=-1)
        u2 = arm.shape(r.omega, root, xm, d.messenger_loss_factor, derivative=2)
        total += (0.5 * r.omega * d.messenger_loss_factor * arm.messenger_bending_stiffness_n_m2
                  * (np.abs(u2) ** 2 @ (0.5 * arm.messenger_length_m * wg)))
    return total


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(span=random_spans(max_length=120.0), zeta=st.floats(0.001, 0.03),
       f_lo=st.floats(3.0, 60.0), x_frac=st.floats(0.05, 0.95), c=st.floats(0.0, 200.0))
def test_power_balance_by_independent_quadrature(span, zeta, f_lo, x_frac, c):
    """Input power = conductor self-damping + every damper's dissipation; the dissipations are
    integrated from the fields (not from the dynamic stiffness matrices)."""
    dampers = tuple(LumpedDamper(d.position_m, d.clamp_mass_kg, d.suspended_mass_kg,
                                 d.stiffness_n_per_m, c) if isinstance(d, LumpedDamper) else d
                    for d in span.dampers)
    span = Span(span.conductor, span.length_m, span.tension_n, dampers, ConstantDamping(zeta))
    x_f = x_frac * span.length_m
    if any(abs(x_f - d.position_m) < 0.05 for d in dampers):
        x_f = 0.5 * (x_f + min(d.position_m for d in dampers)) if x_f > 1 else x_f + 0.3
    f = np.linspace(f_lo, f_lo * 1.3, 4)
    r = harmonic_response(span, f, PointForce(x_f, 5.0))
    p_in = r.input_power_w
    p_cond = _conductor_dissipation_by_quadrature(r)
    p_damp = sum(_damper_dissipation_by_quadrature(r, i) for i in range(len(dampers)))
    assert np.all(p_in > 0)
    assert np.allclose(p_cond + p_damp, p_in, rtol=1e-6)
    # and the matrix-based powers the library reports agree with the quadrature
    assert np.allclose(r.conductor_power_w, p_cond, rtol=1e-6)
    for i in range(len(dampers)):
        assert np.allclose(r.damper_power_w(i), _damper_dissipation_by_quadrature(r, i),
                           rtol=1e-6, atol=1e-12 * p_in.max())


@pytest.mark.parametrize("supports", [0.0, np.inf, 800.0], ids=["pinned", "clamped", "elastic"])
def test_forced_response_matches_fe(supports):
    span = Span(DRAKE, 27.25, 27840.0, (thesis_damper(0.94), chapter3_damper(20.0, 5.0)),
                ConstantDamping(0.006), support_rotational_stiffness_n_m_per_rad=supports)
    f = np.array([7.3, 15.0, 26.5, 33.3, 47.0])
    x_f = 13.625
    r = harmonic_response(span, f, PointForce(x_f, 20.0))
    fe = FEModel(span, 0.02, 16, extra_nodes_m=[x_f], conductor_loss_factor=0.012)
    u = fe.response(f, [(x_f, 20.0)])
    for x in (x_f, 0.94, 20.0):
        ref = u[:, fe.node_dof(x)]
        got = r.displacement([x])[:, 0]
        assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-4
    # the support slope (zero where clamped) and the counterweight motion
    if np.isinf(supports):
        assert np.all(r.support_slopes_rad == 0)
    else:
        assert np.allclose(r.support_slopes_rad[:, 0], u[:, fe.node_dof(0.0, which=1)],
                           rtol=1e-4)
    tip = r.counterweights(0)["inboard"][:, 0]
    ref_tip = u[:, int(np.flatnonzero(fe.free == fe.tips[0]["inboard"][0])[0])]
    assert np.allclose(tip, ref_tip, rtol=1e-4)


@settings(max_examples=20, deadline=None)
@given(span=random_spans(max_length=400.0), xa=st.floats(0.02, 0.98), xb=st.floats(0.02, 0.98),
       f_hz=st.floats(2.0, 150.0))
def test_reciprocity(span, xa, xb, f_hz):
    """Maxwell-Betti: w(x_b) for a unit force at x_a equals w(x_a) for a unit force at x_b."""
    a, b = xa * span.length_m, xb * span.length_m
    ra = harmonic_response(span, [f_hz], PointForce(a, 1.0))
    rb = harmonic_response(span, [f_hz], PointForce(b, 1.0))
    wab = ra.displacement([b])[0, 0]
    wba = rb.displacement([a])[0, 0]
    assert abs(wab - wba) <= 1e-8 * max(abs(wab), abs(wba)) + 1e-18


def test_long_span_high_frequency_is_stable():
    """1500 m span, up to 200 Hz, two dampers: finite response and an exact power balance."""
    span = Span(DRAKE, 1500.0, 0.25 * 139200.0, (thesis_damper(2.0), thesis_damper(1498.0)),
                ConstantDamping(0.02))
    f = np.linspace(1.0, 200.0, 300)
    r = harmonic_response(span, f, PointForce(700.3, 100.0))
    assert np.all(np.isfinite(r.nodal))
    bal = r.input_power_w - r.conductor_power_w - r.damper_power_w(0) - r.damper_power_w(1)
    assert np.max(np.abs(bal) / r.input_power_w) < 1e-8
    assert np.all(np.isfinite(r.antinode_amplitude_m))
    assert np.all(np.isfinite(r.displacement(np.linspace(0, 1500, 31))))


def test_thesis_self_damping_law_units():
    """Eq 2.8 with f in Hz, Y = Ypp/D, T in N: zeta = 0.006 at 26.5 Hz for Y = 0.051 at
    27.84 kN, and 0.002-0.025 over 10-50 Hz (physics notes section 4)."""
    law = ThesisSelfDamping()
    assert law.damping_ratio(26.5, 0.051, 27840.0) == pytest.approx(0.006, rel=0.02)
    z = law.damping_ratio(np.array([10.0, 50.0]), np.array([0.05, 0.3]), 27840.0)
    assert 0.001 < z[0] < 0.004 and 0.01 < z[1] < 0.03


def test_self_damping_fixed_point_converges_and_is_consistent():
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    law = ThesisSelfDamping()
    f = np.linspace(7.0, 50.0, 200)
    r = harmonic_response(span, f, PointForce(13.625, 20.0), damping=law)
    assert r.converged.all() and r.iterations.max() > 2
    y_pp_over_d = 2 * r.antinode_amplitude_m / DRAKE.diameter_m
    assert np.allclose(r.damping_ratio, law.damping_ratio(f, y_pp_over_d, span.tension_n),
                       rtol=1e-6)
    # the same response as a constant-damping solve at the converged ratio
    i = 57
    rc = harmonic_response(span, f[i:i + 1], PointForce(13.625, 20.0),
                           damping=ConstantDamping(float(r.damping_ratio[i])))
    assert np.allclose(rc.nodal[0], r.nodal[i], rtol=1e-9)


@pytest.mark.parametrize("support", [0.0, np.inf, 3000.0], ids=["pinned", "clamped", "elastic"])
@pytest.mark.parametrize("name,force", [("thesis-test-span-27840N", PointForce(13.625, 20.0)),
                                        ("thesis-366m-two-dampers", PointForce(183.0, 370.9))])
def test_secant_fixed_point_equals_the_plain_iteration(name, force, support):
    """Issue 16: the response's compiled secant iteration for Eq 2.8 (on the exact amplitude,
    certified by one exact search) reaches the fixed point of the plain iteration zeta <-
    law(A(zeta)) (a separate code path, run to 1e-13) to 1e-9 in zeta and the antinode
    amplitude, 1e-8 in the nodal solution, in far fewer solves."""
    span = load_span(PROBLEMS / f"{name}.toml")
    span = dataclasses.replace(span, support_rotational_stiffness_n_m_per_rad=support)
    law = ThesisSelfDamping()
    f = np.geomspace(6.0, 60.0, 150)
    a = harmonic_response(span, f, force, damping=law, tolerance=1e-11)
    b = harmonic_response(span, f, force, damping=law, tolerance=1e-13, iteration="plain")
    assert a.converged.all() and b.converged.all()
    np.testing.assert_allclose(a.damping_ratio, b.damping_ratio, rtol=1e-9)
    np.testing.assert_allclose(a.antinode_amplitude_m, b.antinode_amplitude_m, rtol=1e-9)
    assert np.abs(a.nodal - b.nodal).max() <= 1e-8 * np.abs(b.nodal).max()
    assert a.iterations.mean() < 0.6 * b.iterations.mean()
    with pytest.raises(ValueError, match="iteration"):
        harmonic_response(span, f[:2], force, damping=law, iteration="newton")


def test_modal_superposition_converges_to_direct_solution():
    """Thesis modal superposition with proportional (hysteretic) damping converges to the exact
    direct solution as modes are added (thesis Eqs 4.62-4.69, physics notes section 3)."""
    eta = 0.02
    span = Span(DRAKE, 27.25, 27840.0, (thesis_damper(0.94, loss_factor=eta),),
                ConstantDamping(eta / 2))
    ms = modes(span, count=400)
    f = np.linspace(8, 40, 40)
    forces = [PointForce(13.0, 20.0)]
    x = [5.0, 13.0]
    ref = harmonic_response(span, f, forces).displacement(x)
    errors = []
    for n in (25, 50, 100, 200, 400):
        u = modal_displacement(ms, f, forces, x, eta / 2, "hysteretic", n)
        errors.append(np.max(np.abs(u - ref)) / np.max(np.abs(ref)))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 2e-5


def test_modal_damping_misses_a_non_proportional_damper():
    """With the damper's own loss factor, diagonal (viscous) modal damping is only approximate:
    the physics notes' finding that decoupled modal damping can miss the exact response."""
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")  # eta_m = 0.1, zeta = 0.006
    ms = modes(span, count=200)
    f = np.linspace(8, 40, 300)
    ref = harmonic_response(span, f, PointForce(13.625, 20.0)).displacement([13.625])[:, 0]
    u = modal_displacement(ms, f, [PointForce(13.625, 20.0)], [13.625], 0.006, "viscous")[:, 0]
    assert np.max(np.abs(np.abs(u) / np.abs(ref) - 1)) > 0.1


@settings(max_examples=25, deadline=None)
@given(span=random_spans(max_length=120.0), xf=st.floats(0.05, 0.95), f_hz=st.floats(3.0, 120.0),
       zeta=st.floats(0.0005, 0.03), distributed=st.booleans())
def test_antinode_amplitude_is_the_true_maximum(span, xf, f_hz, zeta, distributed):
    """Issue 10: y_max is the largest |w(x)| over the span, never below a dense sampling of the
    exact field and within 1e-5 of it (the old envelope of the circular part overstated short
    support-damper segments by up to ~30 %)."""
    span = dataclasses.replace(span, conductor_damping=ConstantDamping(zeta))
    load = DistributedForce(1.0) if distributed else PointForce(xf * span.length_m, 1.0)
    r = harmonic_response(span, [f_hz], load)
    alpha = 2 * np.pi * f_hz * np.sqrt(DRAKE.mass_per_length_kg_m / span.tension_n)
    n = int(max(20_001, 2500 * span.length_m * alpha / np.pi))  # sampled peak within 1e-6
    x = np.linspace(0.0, span.length_m, n)
    x = np.union1d(x, r.layout.positions_m)
    dense = np.abs(r.displacement(x)[0]).max()
    got = r.antinode_amplitude_m[0]
    assert got >= dense * (1 - 1e-12)
    assert got <= dense * (1 + 1e-5)


def test_antinode_amplitude_of_a_short_end_segment_is_not_overstated():
    """Two dampers on the 27.25 m test span at 7.7 Hz: the old per-segment envelope pointed to
    an antinode outside the 0.94 m support-damper segment (+20 %); the true maximum does not."""
    span = Span(DRAKE, 27.25, 27840.0, (thesis_damper(0.94), thesis_damper(27.25 - 0.94)),
                ConstantDamping(0.006))
    r = harmonic_response(span, [7.7], PointForce(13.625, 20.0))
    w = np.abs(r.displacement(np.linspace(0, 27.25, 200_001))[0])
    assert r.antinode_amplitude_m[0] == pytest.approx(w.max(), rel=1e-6)


def test_input_validation():
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    with pytest.raises(ValueError, match="inside the span"):
        harmonic_response(span, [10.0], PointForce(30.0, 1.0))
    with pytest.raises(ValueError, match="> 0"):
        harmonic_response(span, [0.0, 10.0], PointForce(3.0, 1.0))
    with pytest.raises(ValueError, match="finite"):
        harmonic_response(span, [np.nan], PointForce(3.0, 1.0))


def test_clamp_jumps_equal_the_damper_force_and_moment():
    """At a damper clamp the conductor's shear and bending moment jump by exactly the force and
    moment of the damper model (physics notes section 2), and the damper-clamp strain is
    (d/2) max |w''| of the two sides."""
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    f = np.linspace(8.0, 45.0, 7)
    r = harmonic_response(span, f, PointForce(13.625, 20.0))
    a, h = span.dampers[0].position_m, 1e-9
    ei = EI * (1 + 1j * r.loss_factor)
    t = span.tension_n * (1 + 1j * r.loss_factor)
    w2 = [r.displacement([x], 2)[:, 0] for x in (a - h, a)]
    w3 = [r.displacement([x], 3)[:, 0] for x in (a - h, a)]
    w1 = [r.displacement([x], 1)[:, 0] for x in (a - h, a)]
    force, moment = r.clamp_force(0).T  # exerted by the conductor on the damper
    shear_jump = (ei * w3[1] - t * w1[1]) - (ei * w3[0] - t * w1[0])
    assert np.allclose(shear_jump, -force, rtol=1e-5)  # the damper pushes back
    assert np.allclose(ei * (w2[0] - w2[1]), -moment, rtol=1e-5)
    strain = 0.5 * DRAKE.diameter_m * np.maximum(np.abs(w2[0]), np.abs(w2[1]))
    assert np.allclose(r.damper_clamp_strain(0), strain, rtol=1e-6)


def test_distributed_load_matches_closed_form_series():
    """Uniform load q on a bare pinned span: modal force q L (1 - cos n pi) / (n pi)."""
    from sbopt.physics.span_model.response import DistributedForce

    length, tension, zeta, q = 50.0, 27840.0, 0.003, 2.5
    span = Span(DRAKE, length, tension, (), ConstantDamping(zeta))
    f = np.array([4.1, 13.2, 31.0])
    x = np.array([3.0, 25.0, 41.7])
    r = harmonic_response(span, f, DistributedForce(q))
    n = np.arange(1, 20001)[:, None]
    wn = 2 * np.pi * bare_span_frequencies_hz(DRAKE, length, tension, n[:, 0])[:, None]
    den = wn**2 * (1 + 2j * zeta) - (2 * np.pi * f[None, :]) ** 2
    modal_force = q * length * (1 - np.cos(n * np.pi)) / (n * np.pi)
    series = (2 / (M * length)) * np.einsum("nf,np->fp", modal_force / den,
                                            np.sin(n * np.pi * x[None, :] / length))
    assert np.max(np.abs(r.displacement(x) - series) / np.abs(series).max(axis=1,
                                                                        keepdims=True)) < 1e-6


def test_distributed_load_power_balance_with_dampers():
    from sbopt.physics.span_model.response import DistributedForce

    span = Span(DRAKE, 120.0, 27840.0, (thesis_damper(2.0), chapter3_damper(117.0, 30.0)),
                ConstantDamping(0.006))
    f = np.linspace(8.0, 40.0, 6)
    r = harmonic_response(span, f, [DistributedForce(1.3), PointForce(50.0, 3.0)])
    p_in = r.input_power_w
    p_out = (_conductor_dissipation_by_quadrature(r) + _damper_dissipation_by_quadrature(r, 0)
             + _damper_dissipation_by_quadrature(r, 1))
    assert np.allclose(p_out, p_in, rtol=1e-6)
    assert np.allclose(r.displacement([0.0, 120.0]), 0.0, atol=1e-15)  # pinned supports


def test_a_lumped_damper_without_suspended_mass_is_a_point_mass():
    """Issue 10: Md = 0 is legal (a plain clamp mass): D = -omega^2 Mc whatever the spring."""
    omega = 2 * np.pi * np.array([3.0, 17.0, 90.0])
    for k in (10.0, 5000.0):
        d = LumpedDamper(5.0, 0.4, 0.0, k, 2.0).clamp_stiffness(omega)
        assert np.allclose(d[:, 0, 0], -omega**2 * 0.4, rtol=1e-12)
        assert np.all(d[:, 1, :] == 0) and np.all(d[:, :, 1] == 0)
