"""Exact tensioned-beam segment: element stiffness, field, stability, clamped-clamped count."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sbopt.physics.span_model.beam import (clamped_clamped_count, segment_field, segment_max_abs,
                                           segment_square_integral, segment_stiffness, wavenumbers)
from tests.reference.fe_model import _kb, _kg, _me

T, EI, M = 27840.0, 1602.0, 1.628  # Drake at 20 % RTS (thesis Table 2.1)


def _global_basis(x, a, b):
    """Rows w, w', w'', w''' of the thesis's global basis sin, cos, sinh, cosh (Eq 4.25)."""
    return np.array([
        [np.sin(a * x), np.cos(a * x), np.sinh(b * x), np.cosh(b * x)],
        [a * np.cos(a * x), -a * np.sin(a * x), b * np.cosh(b * x), b * np.sinh(b * x)],
        [-a**2 * np.sin(a * x), -a**2 * np.cos(a * x), b**2 * np.sinh(b * x), b**2 * np.cosh(b * x)],
        [-a**3 * np.cos(a * x), a**3 * np.sin(a * x), b**3 * np.cosh(b * x), b**3 * np.sinh(b * x)],
    ])


def test_element_matches_global_basis_construction_on_a_short_segment():
    # Independent construction: K = Q A^-1 from the thesis's sinh/cosh basis (fine for short l).
    t, ei, length = T * (1 + 0.01j), EI * (1 + 0.01j), 3.7
    for f_hz in (5.0, 33.0, 80.0):
        a, b = wavenumbers(2 * np.pi * f_hz, t, ei, M)
        b0, bl = _global_basis(0.0, a, b), _global_basis(length, a, b)
        amat = np.array([b0[0], b0[1], bl[0], bl[1]])
        q = np.array([ei * b0[3] - t * b0[1], -ei * b0[2], -(ei * bl[3] - t * bl[1]), ei * bl[2]])
        ref = q @ np.linalg.inv(amat)
        k = segment_stiffness(length, a, b, ei)
        assert np.max(np.abs(k - ref)) < 1e-6 * np.max(np.abs(ref))


def test_element_tends_to_static_fe_stiffness_at_low_frequency():
    # At omega -> 0 the exact element equals the static Hermite stiffness (bending + geometric
    # stiffness are exact for the static cubic only when T = 0; with tension compare with a
    # fine FE condensation instead).
    length, n = 2.0, 64
    a, b = wavenumbers(2 * np.pi * 0.05, T, EI, M)
    k = segment_stiffness(length, a, b, EI).real
    h = length / n
    size = 2 * (n + 1)
    kg = np.zeros((size, size))
    for e in range(n):
        s = slice(2 * e, 2 * e + 4)
        kg[s, s] += _kb(EI, h) + _kg(T, h) - (2 * np.pi * 0.05) ** 2 * _me(M, h)
    ends = [0, 1, size - 2, size - 1]
    inner = [i for i in range(size) if i not in ends]
    cond = kg[np.ix_(ends, ends)] - kg[np.ix_(ends, inner)] @ np.linalg.solve(
        kg[np.ix_(inner, inner)], kg[np.ix_(inner, ends)])
    assert np.max(np.abs(cond - k)) < 1e-4 * np.max(np.abs(k))


@settings(max_examples=40, deadline=None)
@given(length=st.floats(0.2, 1500.0), f_hz=st.floats(0.5, 200.0), eta=st.floats(0.0, 0.1),
       split=st.floats(0.1, 0.9))
def test_element_is_symmetric_finite_and_consistent_under_subdivision(length, f_hz, eta, split):
    """Reciprocity (K = K^T) and exactness: two sub-segments condensed at their shared node give
    the same element, for spans up to 1500 m and 200 Hz (no overflow)."""
    t, ei = T * (1 + 1j * eta), EI * (1 + 1j * eta)
    a, b = wavenumbers(2 * np.pi * f_hz, t, ei, M)
    k = segment_stiffness(length, a, b, ei)
    assert np.all(np.isfinite(k))
    assert np.allclose(k, k.T, rtol=1e-12, atol=0)
    k1 = segment_stiffness(length * split, a, b, ei)
    k2 = segment_stiffness(length * (1 - split), a, b, ei)
    big = np.zeros((6, 6), dtype=complex)
    big[:4, :4] += k1
    big[2:, 2:] += k2
    ends, mid = [0, 1, 4, 5], [2, 3]
    cond = big[np.ix_(ends, ends)] - big[np.ix_(ends, mid)] @ np.linalg.solve(
        big[np.ix_(mid, mid)], big[np.ix_(mid, ends)])
    scale = np.abs(k).max()
    if eta > 0.0:  # undamped sub-segments can sit on a clamped-clamped resonance
        assert np.max(np.abs(cond - k)) < 1e-7 * scale


@settings(max_examples=30, deadline=None)
@given(length=st.floats(0.1, 800.0), f_hz=st.floats(0.5, 200.0), eta=st.floats(0.0, 0.05),
       dofs=st.lists(st.floats(-1, 1, allow_subnormal=False), min_size=4, max_size=4))
def test_field_reproduces_nodal_values_and_forces(length, f_hz, eta, dofs):
    t, ei = T * (1 + 1j * eta), EI * (1 + 1j * eta)
    a, b = wavenumbers(2 * np.pi * f_hz, t, ei, M)
    d = np.asarray(dofs, dtype=complex)
    w, wp, w2, w3 = segment_field(length, a, b, d, np.array([0.0, length]), (0, 1, 2, 3))
    scale = max(np.abs(d).max(), 1e-3)
    assert np.allclose([w[0], wp[0], w[1], wp[1]], d, atol=1e-9 * scale * max(1, abs(a) * length))
    # nodal forces from the field equal K d
    q = segment_stiffness(length, a, b, ei) @ d
    qf = np.array([ei * w3[0] - t * wp[0], -ei * w2[0], -(ei * w3[1] - t * wp[1]), ei * w2[1]])
    assert np.allclose(qf, q, rtol=1e-6, atol=1e-8 * np.abs(q).max())


def test_field_satisfies_the_differential_equation():
    length, f_hz, eta = 7.3, 41.0, 0.02
    t, ei = T * (1 + 1j * eta), EI * (1 + 1j * eta)
    w = 2 * np.pi * f_hz
    a, b = wavenumbers(w, t, ei, M)
    d = np.array([0.1, -0.3, 0.2 + 0.1j, 0.05])
    x = np.linspace(0.1, length - 0.1, 9)
    h = 1e-4
    # fourth derivative by central differencing of the exact third derivative
    w0, w2 = segment_field(length, a, b, d, x, (0, 2))
    w3p = segment_field(length, a, b, d, x + h, (3,))[0]
    w3m = segment_field(length, a, b, d, x - h, (3,))[0]
    w4 = (w3p - w3m) / (2 * h)
    resid = ei * w4 - t * w2 - M * w**2 * w0
    assert np.max(np.abs(resid)) < 1e-5 * np.max(np.abs(M * w**2 * w0))


def _fe_clamped_clamped_count(length, f_hz, tension, ei, m, n=200):
    h = length / n
    size = 2 * (n + 1)
    k, mm = np.zeros((size, size)), np.zeros((size, size))
    for e in range(n):
        s = slice(2 * e, 2 * e + 4)
        k[s, s] += _kb(ei, h) + _kg(tension, h)
        mm[s, s] += _me(m, h)
    free = np.arange(2, size - 2)
    import scipy.linalg as sla
    lam = sla.eigh(k[np.ix_(free, free)], mm[np.ix_(free, free)], eigvals_only=True)
    return int(np.count_nonzero(lam < (2 * np.pi * f_hz) ** 2))


@settings(max_examples=25, deadline=None)
@given(length=st.floats(0.3, 30.0), f_hz=st.floats(1.0, 150.0), tension=st.sampled_from([0.0, T]))
def test_clamped_clamped_count_matches_fe(length, f_hz, tension):
    """The J0 term of Wittrick-Williams against an independent FE eigenvalue count."""
    a, b = wavenumbers(2 * np.pi * f_hz, tension, EI, M)
    exact = int(clamped_clamped_count(length, a, b))
    fe = _fe_clamped_clamped_count(length, f_hz, tension, EI, M)
    if exact != fe:  # only allowed when an eigenvalue sits within the FE error of f
        fe_hi = _fe_clamped_clamped_count(length, f_hz * 1.001, tension, EI, M)
        fe_lo = _fe_clamped_clamped_count(length, f_hz * 0.999, tension, EI, M)
        assert fe_lo <= exact <= fe_hi
    assert exact >= 0


def test_max_abs_of_a_standing_wave_is_its_amplitude():
    # A bare pinned loop w = y0 sin(alpha x) on a segment that ends mid-loop: the maximum is
    # y0 when the segment holds an antinode, else the larger end value (closed form).
    a, b = wavenumbers(2 * np.pi * 30.0, T, EI, M)
    y0, ar = 0.004, a.real
    for length in (50.0, 0.3 * np.pi / ar):  # many loops; a segment shorter than half a loop
        d = np.array([0.0, y0 * ar, y0 * np.sin(ar * length), y0 * ar * np.cos(ar * length)])
        expected = y0 if length * ar > np.pi / 2 else y0 * np.sin(ar * length)
        assert segment_max_abs(length, a, b, d) == pytest.approx(expected, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(length=st.floats(0.2, 400.0), f_hz=st.floats(3.0, 150.0), eta=st.floats(0.0, 0.05),
       seed=st.integers(0, 10_000), offset=st.sampled_from([0.0, 0.3]))
def test_max_abs_against_dense_sampling(length, f_hz, eta, seed, offset):
    """Never below a dense sampling of the exact field and within 1e-5 of it (physics notes 5:
    the envelope of the circular part alone overstated short segments by up to ~30 %)."""
    rng = np.random.default_rng(seed)
    a, b = wavenumbers(2 * np.pi * f_hz, T * (1 + 1j * eta), EI * (1 + 1j * eta), M)
    d = rng.normal(size=4) + 1j * rng.normal(size=4)
    d[1::2] *= a.real  # slopes of the order of alpha times displacements
    n = int(min(2_000_000, max(20_000, 400 * length * a.real / np.pi)))
    x = np.linspace(0.0, length, n)
    dense = np.abs(segment_field(length, a, b, d, x)[0] + offset).max()
    got = segment_max_abs(length, a, b, d, offset)
    assert got >= dense * (1 - 1e-12)
    assert got <= dense * (1 + 1e-5)
    fast = segment_max_abs(length, a, b, d, offset, exact=False)
    assert fast <= got * (1 + 1e-12)  # the fast form is a lower bound


def test_compiled_search_equals_the_array_search():
    """The compiled exact-amplitude search (early Newton stop, a start picked twice polished
    once, the boundary layer's exponentials from the nearer end) finds what the array search
    finds, on random segments from a fraction of a loop to 400 m, with and without an offset,
    over the end regions' sample points the exact search uses."""
    from sbopt.physics.span_model import beam

    rng = np.random.default_rng(7)
    n = 400
    length = np.exp(rng.uniform(np.log(0.2), np.log(400.0), n))
    f_hz = rng.uniform(3.0, 150.0, n)
    eta = rng.uniform(0.0, 0.05, n)
    a, b = wavenumbers(2 * np.pi * f_hz, T * (1 + 1j * eta), EI * (1 + 1j * eta), M)
    d = rng.normal(size=(n, 4)) + 1j * rng.normal(size=(n, 4))
    d[:, 1::2] *= a.real[:, None]
    offset = np.where(rng.random(n) < 0.3, 0.3, 0.0)
    c, shift, a_s, b_s, a_a, b_a = beam._coefficients(length, a, b, d)
    args = (a, b, c, shift, a_s, b_s, a_a, b_a)
    period = np.pi / a.real
    reach = np.minimum(2.0 * period + 4.0 / b.real, 2.0 * c)
    xs = beam._region_points(-c, -c + reach, b.real, True, False, 40)
    got = beam._search(args, offset, -c, -c + reach, xs)
    ref = beam._search_array(args, offset, -c, -c + reach, xs)
    assert np.all(ref > 0)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("length,f_hz", [(0.5, 8.0), (3.3, 80.0), (40.0, 30.0), (1400.0, 120.0)])
def test_square_integral_against_quadrature(length, f_hz):
    a, b = wavenumbers(2 * np.pi * f_hz, T, EI, M)
    d = np.array([0.3, -1.1, 0.7, 0.4])
    x = np.linspace(0.0, length, 2_000_001)
    w = segment_field(length, a, b, d, x)[0].real
    assert segment_square_integral(length, a, b, d) == pytest.approx(np.trapezoid(w**2, x),
                                                                     rel=1e-8)
