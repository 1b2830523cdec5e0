"""The compiled energy balance of the coupled EBM (sbopt.physics.kernels.balance_kernel) against the
array reference it replaces (sbopt.physics.wind.ebm_coupled: LoopEnvelope.arrays summed, and
balance_loops on whole arrays), on real coupled shapes and on random sums of powers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbopt.physics.wind import ebm_coupled
from sbopt.physics.kernels.balance_kernel import balance_pass
from sbopt.physics.wind.ebm_coupled import PowerSum, balance_loops, loop_envelope, loop_power
from sbopt.physics.wind.self_damping import thesis_power_law
from sbopt.physics.wind.resonant_shapes import coupled_shapes
from sbopt.physics.span_model.span import damper_blocks, layout
from sbopt.physics.wind.wind_power import CURVES, PolynomialCurve
from tests.conftest import DRAKE
from tests.physics.wind.test_ebm_coupled import LONG_SPAN, TEST_SPAN, _shapes

LAW = thesis_power_law(DRAKE)


@pytest.mark.parametrize("span", [TEST_SPAN, LONG_SPAN], ids=["27 m", "366 m"])
def test_loop_moments_equal_the_gauss_sums(span):
    """The compiled moments of the loops' envelope equal the Gauss-point arrays summed (the
    rule's symmetry is used, so only rounding differs), for integer and non-integer powers."""
    f = np.linspace(6.0, 45.0, 23)
    _, cs = _shapes(span, f)
    envelope = loop_envelope(cs.solution)
    env, wts = envelope.arrays()
    exponents = (0.0, 1.0, 2.0, 3.0, LAW.l, 0.5)
    fast, e_max = envelope.moments(exponents)
    # segments on both of the kernel's rules (the short one where 3 |decay| c <= 0.05)
    k = 3.0 * np.abs(envelope.decay[..., None]) * envelope.half_length[:, None, :]
    assert np.any(k <= 0.05) and (span is TEST_SPAN or np.any(k > 0.05))
    for j, p in enumerate(exponents):
        ref = np.sum(env**p * wts, axis=(2, 3))
        assert np.allclose(fast[..., j], ref, rtol=1e-13, atol=0), p
    assert np.allclose(e_max, env.max(axis=(2, 3)), rtol=1e-14, atol=0)
    # kept: asking again (in another order) gives the same numbers without a new pass
    again, _ = envelope.moments((LAW.l, 2.0))
    assert np.array_equal(again, fast[..., [4, 2]])
    # the integral of a bare standing wave's envelope: the antinode amplitude over the span
    assert np.allclose(fast[..., 0], span.length_m, rtol=1e-12)


def _balance_inputs(span, f, curve):
    lay, cs = _shapes(span, f)
    sol = cs.solution
    w = 2 * np.pi * f[None, :]
    q = np.stack([sol.nodal[0, :, 2 * n:2 * n + 2] for n in lay.damper_nodes], axis=1)
    blocks = damper_blocks(span, w)[0]
    cd = 0.5 * w[0] * np.imag(np.einsum("fji,fjik,fjk->f", np.conj(q), blocks, q))
    d = span.conductor.diameter_m
    envelope = loop_envelope(sol)
    wind = loop_power(lambda a, fa: curve.power_w(a, fa, d), envelope, None, f[None, :],
                      curve=curve, diameter_m=d)
    loss = loop_power(None, envelope, None, f[None, :], law=LAW, tension_n=span.tension_n)
    top = curve.valid_range[1] * d / envelope.moments(())[1]
    return wind, loss, cd[None, :], top


@pytest.mark.parametrize("cname", ["cigre", "cigre-zero-intercept"])
@pytest.mark.parametrize("span", [TEST_SPAN, LONG_SPAN], ids=["27 m", "366 m"])
def test_compiled_balance_equals_the_array_iteration(span, cname, monkeypatch):
    """Same root as the array Illinois iteration, to 1e-12 relative, on real coupled shapes;
    with the losses scaled so that every row saturates at the curve's end (1e-9) or the wind
    loses everywhere (1e12: no root, 0 for the cigre curve, whose constant term feeds the
    smallest amplitudes)."""
    f = np.linspace(6.0, 45.0, 40)
    wind, loss, cd, top = _balance_inputs(span, f, CURVES[cname])
    assert isinstance(wind, PowerSum) and isinstance(loss, PowerSum)
    for scale in (1e-9, 1e-3, 1.0, 30.0, 1e12):
        scaled = PowerSum(scale * loss.coefficients, loss.exponents, loss.exact_to_m)
        fast = balance_loops(wind, scaled, scale * cd, top, n_grid=64)
        monkeypatch.setattr(ebm_coupled, "_COMPILED_BALANCE", False)
        ref = balance_loops(wind, scaled, scale * cd, top, n_grid=64)
        monkeypatch.setattr(ebm_coupled, "_COMPILED_BALANCE", True)
        assert np.allclose(fast, ref, rtol=1e-12, atol=0), scale
        if scale == 1e-9:
            assert np.array_equal(fast, top)
        elif scale == 1e12 and cname == "cigre":
            assert np.all(fast == 0.0)
        elif scale == 1.0:  # the law and dampers as they are: an equilibrium short of the end
            assert np.all((fast > 0) & (fast < top))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), l_=st.floats(2.0, 3.5))
def test_balance_pass_equals_the_array_iteration_on_random_sums(seed, l_):
    """Random cubic wind against y^l self-damping and a y^2 damper: the same largest root from
    + to -, the same saturation at y_max and the same 0 where there is none."""
    rng = np.random.default_rng(seed)
    rows = 50
    y_max = 10 ** rng.uniform(-3, -1, rows)
    wind = rng.normal(size=(rows, 4)) * 10 ** rng.uniform(-2, 3, (rows, 4))
    wind[:, 0] = np.abs(wind[:, 0])
    loss = 10 ** rng.uniform(0, 6, (rows, 1))
    cd = 10 ** rng.uniform(-2, 4, rows)
    exps = (0.0, 1.0, 2.0, 3.0)
    w_sum = PowerSum(wind[None], exps, np.full((1, rows), np.inf))
    l_sum = PowerSum(loss[None], (l_,), np.full((1, rows), np.inf))
    coef = np.concatenate([wind, -loss, -cd[:, None]], axis=1)
    fast = balance_pass(coef, exps + (l_, 2.0), y_max, 40, 80)
    with pytest.MonkeyPatch.context() as mp:  # the reference: PowerSum.__call__ in the arrays
        mp.setattr(ebm_coupled, "_COMPILED_BALANCE", False)
        ref = balance_loops(w_sum, l_sum, cd[None], y_max[None], n_grid=40)[0]
    assert np.allclose(fast, ref, rtol=1e-11, atol=0)


def test_polynomial_past_its_zero_uses_the_direct_sums(monkeypatch):
    """A polynomial wind curve whose zero lies inside its stated range is clipped at 0 there:
    PowerSum then sums those loops directly, and balance_loops takes the array iteration, so
    the result equals the direct loop sums' (the shortcut never crosses the zero)."""
    f = np.linspace(10.0, 40.0, 12)
    falling = PolynomialCurve("falling", "test only", (0.2, 0.1, 60.0, -120.0), 0.0, 1.0)
    wind, loss, cd, top = _balance_inputs(TEST_SPAN, f, falling)
    assert np.all(wind.exact_to_m < top)  # the zero (r = 0.54) is inside the range
    d = DRAKE.diameter_m
    _, cs = _shapes(TEST_SPAN, f)
    env, wts = loop_envelope(cs.solution).arrays()
    direct = loop_power(lambda a, fa: falling.power_w(a, fa, d), env, wts, f[None, :])
    y = top[..., None] * np.array([0.2, 0.6, 0.9, 1.0])
    assert np.allclose(wind(y), direct(y), rtol=1e-12)
    fast = balance_loops(wind, loss, cd, top, n_grid=64)
    ref = balance_loops(direct, loss, cd, top, n_grid=64)
    assert np.allclose(fast, ref, rtol=1e-12, atol=0)


def test_balance_takes_the_largest_crossing():
    """-(y - a)(y - b)(y - c) changes sign from + to - at a and at c: the balance is the larger,
    c (the stable amplitude the vibration grows to), on both paths, to rounding."""
    a, b, c = 1e-4, 1e-3, 4e-3
    coef = np.array([[a * b * c, -(a * b + a * c + b * c), a + b + c, -1.0]])
    exps = (0.0, 1.0, 2.0, 3.0)
    fast = balance_pass(coef, exps, np.array([1e-2]), 40, 80)
    with pytest.MonkeyPatch.context() as mp:  # the array iteration
        mp.setattr(ebm_coupled, "_COMPILED_BALANCE", False)
        ref = balance_loops(PowerSum(coef[None], exps, np.full((1, 1), np.inf)),
                            PowerSum(np.zeros((1, 1, 1)), (2.5,), np.full((1, 1), np.inf)),
                            np.zeros((1, 1)), np.full((1, 1), 1e-2), n_grid=40)
    assert fast[0] == pytest.approx(c, rel=1e-13)
    assert ref[0, 0] == pytest.approx(c, rel=1e-13)


def test_grid_pass_envelope_equals_the_array_coefficients():
    """The loops' envelope the compiled grid pass gives with the coupled shapes (|C+|, |C-|
    and the shift of every segment) equals the one from the segments' field coefficients."""
    from dataclasses import replace

    f = np.linspace(6.0, 45.0, 31)
    lay = layout(LONG_SPAN)
    w = 2 * np.pi * f[None, :]
    cs = coupled_shapes(LONG_SPAN.conductor, LONG_SPAN.tension_n, lay.positions_m[None, :],
                        np.asarray(lay.damper_nodes)[None, :], damper_blocks(LONG_SPAN, w), w,
                        LONG_SPAN.support_rotational_stiffness_n_m_per_rad, exact=False,
                        fields=False)
    sol = cs.solution
    assert sol.crest is not None
    fast = loop_envelope(sol)
    ref = loop_envelope(replace(sol, crest=None, crest_shift=None))
    for name in ("plus", "minus", "shift", "decay", "half_length"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-14 * np.abs(b).max()), name


@pytest.mark.parametrize("p", [-20.0, -7.5, 8.0, 0.5])
def test_balance_pass_root_of_a_steep_or_flat_power(p):
    """``(y / y0)^p - 1`` (p < 0) and ``1 - (y / y0)^p`` (p > 0) change sign from + to - at
    y0 exactly. For p = -20 the sum is so curved in log y that Newton's step from the regula
    falsi point leaves the grid bracket in most of these rows, and the pass bisects there
    (checked when this test was written); p = -7.5 is taken by exp and log, 8 by products; at
    p = 0.5 it barely moves across a bracket. The root to 1e-13 wherever y0 lies between two
    grid points."""
    y_max = np.full(7, 1e-2)
    y0 = y_max * 10 ** np.linspace(-5.9, -0.1, 7)
    sign = 1.0 if p < 0 else -1.0
    coef = np.stack([sign * y0 ** -p, -sign * np.ones(7)], axis=1)
    got = balance_pass(coef, (p, 0.0), y_max, 40, 80)
    assert np.allclose(got, y0, rtol=1e-13, atol=0)
