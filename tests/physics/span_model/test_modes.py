"""Natural frequencies and mode shapes: thesis tables, closed forms, FE reference, completeness."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from sbopt.io.span_file import load_span
from sbopt.physics.span_model.conductor import bare_span_frequencies_hz
from sbopt.physics.span_model.dampers import DamperArm, DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.modes import modes, natural_frequencies_hz
from sbopt.physics.span_model.span import Span, eigenvalue_count, layout
from tests.conftest import DRAKE, PROBLEMS, chapter3_damper, thesis_damper
from tests.reference.fe_model import FEModel

# Thesis Table 4.1, "Anal." columns (Hz), modes 1-20
TABLE_4_1_ANAL = {
    27840.0: [2.3953, 4.4008, 4.9556, 7.2560, 9.3722, 9.9441, 12.1634, 14.5642, 16.9498, 19.2874,
              21.5661, 23.8280, 26.1201, 28.3588, 30.3524, 32.4137, 34.8828, 37.5991, 40.4481,
              43.3869],
    34800.0: [2.6780, 4.5402, 5.4390, 8.0807, 9.6785, 10.8620, 13.5217, 16.1901, 18.8053, 21.2930,
              23.6093, 25.9045, 28.2907, 30.5914, 32.7797, 35.2503, 38.0422, 41.0131, 44.0936,
              47.2564],
}
# Thesis Table 4.1, "Exp." columns (Hz), modes 7-20
TABLE_4_1_EXP = {
    27840.0: [12.0956, 14.3910, 16.5942, 19.1878, 21.1717, 23.6302, 25.3417, 27.7020, 29.3096,
              31.4913, 33.8856, 36.6252, 39.3756, 42.6673],
    34800.0: [13.0749, 15.5104, 17.5942, 20.8396, 22.7073, 24.5587, 27.0885, 27.7641, 31.4490,
              34.0577, 36.5584, 40.0444, 42.6807, 45.7943],
}
# Thesis Table 2.2, bare-conductor columns (Hz), rows labelled modes 7-20
TABLE_2_2_BARE = {
    27840.0: [12.2330, 15.1490, 17.2000, 20.1180, 22.2010, 25.1050, 27.4090, 31.1070, 32.9240,
              34.3010, 36.1900, 38.9530, 41.5690, 44.9530],
    34800.0: [13.6720, 16.6780, 19.2800, 21.9522, 24.9180, 27.2153, 30.8245, 33.6452, 36.1602,
              38.9175, 42.2660, 44.2518, 47.2281, 50.0215],
}
# Thesis Table 3.1 (rad/s): "Present" and "Bare beam" columns
TABLE_3_1_PRESENT = [14.9825, 16.5774, 30.2624, 45.4512, 60.7353, 76.1411, 91.6983, 107.4380,
                     123.3925, 139.5951]
TABLE_3_1_BARE = [15.0866, 30.2077, 45.3978, 60.6911, 76.1214, 91.7220, 107.5255, 123.5638,
                  139.8682, 156.4688]


def _test_span(tension):
    name = "thesis-test-span-27840N.toml" if tension == 27840.0 else "thesis-test-span-34800N.toml"
    return load_span(PROBLEMS / name)


@pytest.mark.parametrize("tension", [27840.0, 34800.0])
def test_table_4_1_analytical_columns_within_0_1_percent(tension):
    """Thesis Table 4.1 "Anal.", 20 modes, inputs of physics notes section 1."""
    f = natural_frequencies_hz(_test_span(tension), count=20)
    rel = f / np.asarray(TABLE_4_1_ANAL[tension]) - 1.0
    assert np.max(np.abs(rel)) < 1e-3
    # the notes' finding: systematically slightly low (an input rounding)
    assert np.all(rel < 0)


def test_table_4_1_experimental_columns_reported_against_the_model():
    """Table 4.1 "Exp.": within 3.5 % at 27.84 kN; at 34.8 kN mostly within 5 %, all within 10 %
    (mode 14 is a likely mis-identified measurement; physics notes section 1)."""
    dev = {}
    for tension, exp in TABLE_4_1_EXP.items():
        f = natural_frequencies_hz(_test_span(tension), count=20)[6:]
        dev[tension] = np.abs(np.asarray(exp) / f - 1.0)
    assert dev[27840.0].max() < 0.035
    assert dev[34800.0].max() < 0.10
    assert np.count_nonzero(dev[34800.0] <= 0.05) >= 11  # "mostly": 11 of 14
    assert int(np.argmax(dev[34800.0])) + 7 == 14


def test_table_4_1_experimental_columns_fit_pinned_better_than_clamped_supports():
    """Issue 10: the test span was "locked solidly to an insulator clamp at each end", yet its
    measured frequencies (Table 4.1 "Exp.", modes 7-20) lie below the pinned model's and a
    clamped end raises every frequency: pinned fits better at both tensions (mean deviation
    2.0 % vs 3.4 % at 27.84 kN, 4.2 % vs 5.4 % at 34.8 kN; scripts/table_4_1_supports.py)."""
    for tension, exp in TABLE_4_1_EXP.items():
        mean = {}
        for k in (0.0, np.inf):
            span = dataclasses.replace(_test_span(tension),
                                       support_rotational_stiffness_n_m_per_rad=k)
            dev = np.asarray(exp) / natural_frequencies_hz(span, count=20)[6:] - 1.0
            assert np.all(dev < 0)  # every measured frequency below the model's
            mean[k] = np.mean(np.abs(dev))
        assert mean[0.0] < mean[np.inf] - 0.01


def test_table_2_2_bare_rows_are_bare_modes_5_to_18():
    """Table 2.2's bare rows labelled 7-20 fit bare modes 5-18 (physics notes section 1)."""
    for tension, bare in TABLE_2_2_BARE.items():
        fb = bare_span_frequencies_hz(DRAKE, 27.25, tension, np.arange(1, 21))
        as_labelled = np.mean(np.abs(np.asarray(bare) / fb[6:20] - 1))
        shifted = np.mean(np.abs(np.asarray(bare) / fb[4:18] - 1))
        assert shifted < 0.04 < 0.15 < as_labelled


def test_table_3_1_present_and_bare_columns():
    """Thesis Table 3.1 (rad/s), inputs of physics notes section 1 (m = 1.627, xi = 1/30)."""
    span = load_span(PROBLEMS / "thesis-chapter3-lumped.toml")
    w = 2 * np.pi * natural_frequencies_hz(span, count=10)
    assert np.max(np.abs(w / np.asarray(TABLE_3_1_PRESENT) - 1)) < 1e-5
    wb = 2 * np.pi * natural_frequencies_hz(span.with_dampers(()), count=10)
    assert np.max(np.abs(wb / np.asarray(TABLE_3_1_BARE) - 1)) < 1e-5
    # sqrt(k/Md) = 16.7603 rad/s is not itself a natural frequency (notes section 1)
    assert np.min(np.abs(w - 16.7603)) > 0.1


@settings(max_examples=25, deadline=None)
@given(length=st.floats(10.0, 1500.0), rts_fraction=st.floats(0.08, 0.4),
       n_modes=st.integers(1, 40))
def test_bare_span_equals_closed_form(length, rts_fraction, n_modes):
    """Bare pinned span against thesis Eq 4.44 (exact for a pinned tensioned beam)."""
    span = Span(DRAKE, length, rts_fraction * 139200.0)
    f = natural_frequencies_hz(span, count=n_modes)
    ref = bare_span_frequencies_hz(DRAKE, length, span.tension_n, np.arange(1, n_modes + 1))
    assert np.max(np.abs(f / ref - 1)) < 1e-9


_arm = st.builds(DamperArm, mass_kg=st.floats(0.3, 5.0), rotary_inertia_kg_m2=st.floats(0.0, 0.03),
                 messenger_length_m=st.floats(0.1, 0.5),
                 messenger_bending_stiffness_n_m2=st.floats(10.0, 80.0),
                 messenger_mass_per_length_kg_m=st.floats(0.05, 0.5))


@st.composite
def random_spans(draw, max_length=80.0):
    length = draw(st.floats(10.0, max_length))
    tension = draw(st.floats(0.1, 0.35)) * 139200.0
    n = draw(st.integers(0, 3))
    dampers = []
    slots = np.sort(draw(st.lists(st.floats(0.05, 0.95), min_size=n, max_size=n, unique=True)))
    for i, frac in enumerate(slots):
        pos = float(np.clip(frac * length, 1.0, length - 1.0))
        if dampers and pos - dampers[-1].position_m < 1.2:
            continue
        if draw(st.booleans()):
            dampers.append(DoubleBeamDamper(pos, draw(st.floats(0.0, 0.1)), draw(_arm), draw(_arm),
                                            clamp_mass_kg=draw(st.floats(0.0, 1.0))))
        else:
            dampers.append(LumpedDamper(pos, draw(st.floats(0.0, 1.0)), draw(st.floats(0.5, 6.0)),
                                        draw(st.floats(300.0, 5000.0))))
    support = draw(st.sampled_from([0.0, np.inf, None]))
    if support is None:  # an elastic support, N m/rad
        support = draw(st.floats(10.0, 1e5))
    return Span(DRAKE, length, tension, tuple(dampers),
                support_rotational_stiffness_n_m_per_rad=support)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(span=random_spans(), f_max=st.floats(5.0, 40.0))
def test_spectrum_is_complete_and_matches_fe_on_random_spans(span, f_max):
    """Wittrick-Williams count and frequencies against the FE reference (upper bounds), with
    pinned, clamped and elastic supports."""
    exact = natural_frequencies_hz(span, max_frequency_hz=f_max)
    # 4 messenger elements: enough for these frequencies; many very short stiff elements make
    # the dense generalized eigensolver lose ~1e-5 to round-off
    fe = FEModel(span, element_length_m=0.15, arm_elements=4).natural_frequencies_hz(f_max * 1.05)
    n = exact.size
    assert fe.size >= n
    if n:
        rel = fe[:n] / exact - 1
        # consistent-mass FE gives upper bounds, up to the round-off of its dense eigensolver
        # with stiff short messenger elements (~1e-6)
        assert np.all(rel > -1e-5)
        assert np.max(rel) < 2e-4
    # nothing beyond f_max in the FE list that the exact count missed
    assert np.all(fe[n:] > f_max * (1 - 2e-4))


def test_366m_span_two_dampers_complete_to_62_hz():
    """Issue 2 benchmark case: 304 frequencies up to 62 Hz, 296 bare-span modes + 8 damper modes,
    gaps down to 0.11 Hz; every one found by FE too (physics notes section 3)."""
    span = load_span(PROBLEMS / "thesis-366m-two-dampers.toml")
    exact = natural_frequencies_hz(span, max_frequency_hz=62.0)
    assert exact.size == 304
    bare = bare_span_frequencies_hz(DRAKE, 366.0, 27840.0, np.arange(1, 400))
    assert np.count_nonzero(bare <= 62.0) == 296
    assert 0.10 < np.min(np.diff(exact)) < 0.12
    fe = FEModel(span, element_length_m=0.15, arm_elements=8).natural_frequencies_hz(62.0)
    assert fe.size == 304
    assert np.max(np.abs(fe / exact - 1)) < 2e-5


def test_close_pairs_are_both_found():
    """Two identical absorbers 10 mm from each support barely couple through the conductor:
    their modes form a symmetric/antisymmetric pair about 2e-5 Hz apart. Both are found, the
    count steps by two across the pair, and the FE reference agrees."""
    span = Span(DRAKE, 100.0, 27840.0, (LumpedDamper(0.01, 0.0, 4.0, 4000.0),
                                         LumpedDamper(99.99, 0.0, 4.0, 4000.0)))
    f = natural_frequencies_hz(span, max_frequency_hz=8.0)
    gaps = np.diff(f)
    i = int(np.argmin(gaps))
    assert gaps[i] < 1e-4  # a genuinely close pair, relative gap ~ 4e-6
    lay = layout(span)
    lo, hi = 2 * np.pi * f[i] * (1 - 1e-8), 2 * np.pi * f[i + 1] * (1 + 1e-8)
    mid = np.pi * (f[i] + f[i + 1])
    j = eigenvalue_count(span, lay, np.array([lo, mid, hi]))
    assert list(np.diff(j)) == [1, 1]
    fe = FEModel(span, element_length_m=0.01, arm_elements=8).natural_frequencies_hz(8.0)
    assert fe.size == f.size
    assert abs((fe[i + 1] - fe[i]) / gaps[i] - 1) < 1e-3


def test_eigenvalue_count_is_monotone_and_steps_at_roots():
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    lay = layout(span)
    grid = 2 * np.pi * np.linspace(0.1, 60.0, 4000)
    j = eigenvalue_count(span, lay, grid)
    assert np.all(np.diff(j) >= 0)
    f = natural_frequencies_hz(span, max_frequency_hz=60.0)
    assert j[-1] == f.size


def test_mode_shapes_match_fe_eigenvectors():
    span = Span(DRAKE, 27.25, 27840.0, (thesis_damper(0.94), chapter3_damper(20.0)))
    ms = modes(span, count=12)
    fe = FEModel(span, element_length_m=0.05, arm_elements=12)
    import scipy.linalg as sla
    lam, vec = sla.eigh(fe.K.toarray(), fe.M.toarray(), subset_by_index=(0, 11))
    node_x = fe.x[1:-1]
    w_rows = [fe.node_dof(x) for x in node_x]
    exact = ms.conductor_shape(node_x)
    for r in range(12):
        a, b = exact[r], vec[w_rows, r]
        mac = (a @ b) ** 2 / ((a @ a) * (b @ b))
        assert mac > 0.99999
        # both mass-normalised: same amplitude up to sign
        assert abs(abs(a @ b) / (b @ b) - 1) < 1e-3


def _modal_mass_by_quadrature(span, ms, piece_m=0.25):
    """Kinetic-energy mass of each mode by Gauss quadrature: conductor (10 points per piece of
    about piece_m), messenger arms, counterweights (mass and rotary inertia) and clamp."""
    xg, wg = np.polynomial.legendre.leggauss(10)
    edges = np.unique(np.concatenate([np.linspace(0, span.length_m,
                                                  int(np.ceil(span.length_m / piece_m)) + 1),
                                      [d.position_m for d in span.dampers]]))
    a, b = edges[:-1, None], edges[1:, None]
    x = (0.5 * (b - a) * (xg + 1) + a).ravel()
    w = (0.5 * (b - a) * wg).ravel()
    total = span.conductor.mass_per_length_kg_m * (ms.conductor_shape(x) ** 2) @ w
    for i, d in enumerate(span.dampers):
        cd = ms.clamp_dofs(i)
        total += d.clamp_mass_kg * cd[:, 0] ** 2
        total += (d.clamp_height_m**2 * d.suspended_mass_kg
                  + d.clamp_rotary_inertia_kg_m2) * cd[:, 1] ** 2
        sign = span.inboard_sign(d)
        for (arm, sgn), name in zip(d.arms(sign), ("inboard", "outboard")):
            xa = 0.5 * arm.messenger_length_m * (xg + 1)
            u = ms.arm_shape(i, name, xa)
            total += arm.messenger_mass_per_length_kg_m * (u**2) @ (0.5 * arm.messenger_length_m * wg)
            root = np.stack([cd[:, 0], sgn * cd[:, 1]], axis=-1)
            tip = arm.shape(ms.omega, root, [arm.messenger_length_m]).real[:, 0]
            slope = arm.shape(ms.omega, root, [arm.messenger_length_m], derivative=1).real[:, 0]
            total += arm.mass_kg * tip**2 + arm.rotary_inertia_kg_m2 * slope**2
    return total


def test_mode_shapes_are_mass_orthonormal_by_quadrature():
    """Modal mass in closed form equals a quadrature of the kinetic energy: conductor,
    messenger arms, counterweights and clamp (h^2 Md) for every mode."""
    span = Span(DRAKE, 31.0, 30000.0, (thesis_damper(1.1, clamp_mass_kg=0.4), thesis_damper(29.5)))
    ms = modes(span, count=10)
    assert np.allclose(_modal_mass_by_quadrature(span, ms), 1.0, rtol=1e-9)


@pytest.mark.parametrize("supports", [0.0, np.inf, 3000.0], ids=["pinned", "clamped", "elastic"])
def test_mass_normalisation_on_a_1400m_span_to_1e_8(supports):
    """Issue 10: the finite difference of K(omega^2) broke down next to a segment's clamped-
    clamped pole (54 % wrong on a 1400 m span, NaN shapes at high mode numbers). The closed
    form is exact: unit modal mass by quadrature to 1e-8, high mode numbers included."""
    span = Span(DRAKE, 1400.0, 0.2 * 139200.0, (thesis_damper(2.5), thesis_damper(1398.9)),
                support_rotational_stiffness_n_m_per_rad=supports)
    for lo, hi in ((0.0, 0.6), (29.9, 30.0), (59.95, 60.0)):
        ms = modes(span, max_frequency_hz=hi, min_frequency_hz=lo)
        assert ms.frequencies_hz.size > 0 and np.all(np.isfinite(ms.nodal))
        assert np.allclose(_modal_mass_by_quadrature(span, ms, 0.1), 1.0, rtol=1e-8, atol=0)


def test_arm_shape_starts_at_the_clamp():
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    ms = modes(span, count=6)
    w_clamp = ms.conductor_shape([0.94])[:, 0]
    for arm in ("inboard", "outboard"):
        assert np.allclose(ms.arm_shape(0, arm, [0.0])[:, 0], w_clamp, atol=1e-12)
    # modes 2, 3, 5, 6 are damper modes (Figs 4.5: most of the motion in the messenger)
    share = ms.damper_mass_fraction()[:, 0]
    assert set(np.flatnonzero(share > 0.2) + 1) == {2, 3, 5, 6}


def test_natural_frequency_arguments_are_checked():
    span = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
    with pytest.raises(ValueError):
        natural_frequencies_hz(span)
    with pytest.raises(ValueError):
        natural_frequencies_hz(span, count=3, max_frequency_hz=10.0)
    with pytest.raises(ValueError):
        natural_frequencies_hz(span, count=0)
    band = natural_frequencies_hz(span, max_frequency_hz=20.0, min_frequency_hz=10.0)
    full = natural_frequencies_hz(span, max_frequency_hz=20.0)
    assert np.allclose(band, full[full > 10.0])


def test_1500m_span_to_200_hz():
    """Long span, high band: the bare count and frequencies follow Eq 4.44 in 195-200 Hz, and
    with dampers the spectrum does not depend on where extra nodes are put (exact segments)."""
    bare = Span(DRAKE, 1500.0, 0.25 * 139200.0)
    f = natural_frequencies_hz(bare, max_frequency_hz=200.0, min_frequency_hz=195.0)
    n = np.arange(1, 6000)
    ref = bare_span_frequencies_hz(DRAKE, 1500.0, bare.tension_n, n)
    ref = ref[(ref > 195.0) & (ref <= 200.0)]
    assert f.size == ref.size > 30
    assert np.max(np.abs(f / ref - 1)) < 1e-10
    span = bare.with_dampers((thesis_damper(3.0), thesis_damper(1497.0)))
    lay = layout(span)
    lay_extra = layout(span, [1.7, 400.0, 1111.1])
    w = 2 * np.pi * np.linspace(150.0, 200.0, 40)
    assert np.array_equal(eigenvalue_count(span, lay, w), eigenvalue_count(span, lay_extra, w))
