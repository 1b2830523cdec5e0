"""Exact coupled EBM (issue 11 section 1): against the classical EBM, an energy identity, a
finite-element complex-mode reference, and the undamped-mode form it replaces."""

from dataclasses import replace as dataclasses_replace

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from sbopt.io.span_file import load_span
from sbopt.physics.span_model.beam import segment_field
from sbopt.physics.span_model.dampers import LumpedDamper
from sbopt.physics.wind.ebm import ebm_coupled, ebm_one_way, ebm_two_way
from sbopt.physics.wind.resonant_shapes import coupled_shapes
from sbopt.physics.span_model.modes import natural_frequencies_hz
from sbopt.physics.wind.self_damping import self_damping_law
from sbopt.physics.span_model.span import Span, damper_blocks, layout
from sbopt.physics.wind.wind_power import CURVES
from tests.conftest import DRAKE, PROBLEMS
from tests.reference.fe_model import FEModel

TEST_SPAN = load_span(PROBLEMS / "thesis-test-span-27840N.toml")
LONG_SPAN = load_span(PROBLEMS / "thesis-366m-two-dampers.toml")
LAW = self_damping_law("noiseux-1991", DRAKE)


def _shapes(span, f_hz):
    lay = layout(span)
    w = 2 * np.pi * np.atleast_1d(f_hz)[None, :]
    return lay, coupled_shapes(span.conductor, span.tension_n, lay.positions_m[None, :],
                               np.asarray(lay.damper_nodes)[None, :], damper_blocks(span, w), w,
                               span.support_rotational_stiffness_n_m_per_rad)


@pytest.mark.parametrize("cname", ["cigre", "iec-61897", "rawlins-1983"])
def test_bare_span_equals_the_classical_ebm(cname):
    """No damper: the coupled shape is the standing wave, so y0 equals the one-way EBM's to
    rounding at every frequency, and the strain too at the span's natural frequencies."""
    span = Span(DRAKE, 120.0, 27840.0)
    f = np.linspace(8, 48, 7)
    one, cpl = ebm_one_way(span, f, CURVES[cname], LAW), ebm_coupled(span, f, CURVES[cname], LAW)
    assert np.allclose(cpl.amplitude_m, one.amplitude_m, rtol=1e-9)
    fn = natural_frequencies_hz(span, max_frequency_hz=40.0, min_frequency_hz=8.0)
    one, cpl = ebm_one_way(span, fn, CURVES[cname], LAW), ebm_coupled(span, fn, CURVES[cname], LAW)
    assert np.allclose(cpl.clamp_strain, one.clamp_strain, rtol=1e-6)


@pytest.mark.parametrize("iu", [0.11, 0.25])
def test_bare_span_in_turbulent_flow_equals_the_classical_ebm(iu):
    """The turbulence reduction reaches the coupled EBM as it reaches the one-way EBM (one
    function: issue 35 found a copy in the coupled EBM whose slip raised strains 4-7 %), and
    it lowers the amplitude against smooth flow."""
    from sbopt.physics.wind.wind_power import curve

    span = Span(DRAKE, 120.0, 27840.0)
    f = np.linspace(8, 48, 7)
    turbulent = curve("cigre", turbulence_intensity=iu)
    one, cpl = ebm_one_way(span, f, turbulent, LAW), ebm_coupled(span, f, turbulent, LAW)
    assert np.allclose(cpl.amplitude_m, one.amplitude_m, rtol=1e-9)
    smooth = ebm_one_way(span, f, CURVES["cigre"], LAW)
    assert np.all(one.amplitude_m < smooth.amplitude_m)


def test_the_f_ymax_strain_of_the_coupled_ebm_on_a_bare_span():
    """The amplitude-based strain (f y_max, Eq 2.27) of the coupled EBM equals the one-way
    EBM's on a bare span at its natural frequencies (same y0, same formula), and it is
    pi d_a sqrt(m / EI_min) f y_max by hand."""
    from tests.conftest import DRAKE_STRANDED
    from tests.physics.wind.test_ebm import _fymax_strain

    span = Span(DRAKE_STRANDED, 120.0, 27840.0)
    fn = natural_frequencies_hz(span, max_frequency_hz=40.0, min_frequency_hz=8.0)
    one = ebm_one_way(span, fn, CURVES["cigre"], LAW, strain_method="fymax")
    cpl = ebm_coupled(span, fn, CURVES["cigre"], LAW, strain_method="fymax")
    assert np.all(np.isfinite(cpl.clamp_strain)) and np.all(cpl.clamp_strain > 0)
    np.testing.assert_allclose(cpl.clamp_strain, one.clamp_strain, rtol=1e-6)
    hand = _fymax_strain(DRAKE_STRANDED, fn, cpl.amplitude_m)
    np.testing.assert_allclose(cpl.clamp_strain, np.stack([hand, hand], axis=-1), rtol=1e-6)


def test_a_light_damper_tends_to_the_classical_ebm():
    """A tiny lumped damper near a support (suspended mass, spring and dashpot scaled by s,
    tuned to 112 Hz, above the band): coupled -> one-way at the bare span's natural
    frequencies, amplitude and damper power, and the gap closes in proportion to s."""
    fn = natural_frequencies_hz(Span(DRAKE, 120.0, 27840.0), max_frequency_hz=40.0,
                                min_frequency_hz=8.0)
    gaps = []
    for s in (1e-3, 1e-4):
        tiny = LumpedDamper(position_m=2.0, clamp_mass_kg=0.0, suspended_mass_kg=s,
                            stiffness_n_per_m=5e5 * s, damping_n_s_per_m=10.0 * s)
        span = Span(DRAKE, 120.0, 27840.0, dampers=(tiny,))
        one = ebm_one_way(span, fn, CURVES["cigre"], LAW)
        cpl = ebm_coupled(span, fn, CURVES["cigre"], LAW)
        assert np.all(cpl.damper_power_w > 0)
        # damper power against its largest value (one mode has a node at the damper: 1e-28 W)
        gaps.append(max(np.max(np.abs(cpl.amplitude_m / one.amplitude_m - 1)),
                        np.max(np.abs(cpl.damper_power_w - one.damper_power_w))
                        / one.damper_power_w.max()))
    assert gaps[1] < 1e-3
    assert gaps[1] < 0.2 * gaps[0]


@pytest.mark.parametrize("span", [TEST_SPAN, LONG_SPAN], ids=["27.25m", "366m"])
@pytest.mark.parametrize("cname", list(CURVES))
def test_power_balance_closes(span, cname):
    """wind = self-damping + every damper at y0, to 1e-9 of the wind power."""
    f = np.linspace(8, 48, 9)
    r = ebm_coupled(span, f, CURVES[cname], LAW)
    on = r.amplitude_m > 0
    assert on.any() or cname != "cigre"
    out = r.self_damping_w + r.damper_power_w.sum(axis=1)
    assert np.allclose(r.wind_power_w[on], out[on], rtol=1e-9, atol=0)


def test_shape_is_a_free_oscillation_energy_identity():
    """The shape's own net distributed force mu w does the work the dampers dissipate:
    1/2 omega Im(mu) int |w|^2 dx = sum of 1/2 omega Im(q^H D q) (quadrature, 1e-6)."""
    f = np.array([12.0, 26.1, 41.0])
    lay, cs = _shapes(TEST_SPAN, f)
    sol = cs.solution
    omega = 2 * np.pi * f
    int_w2 = np.zeros(f.size)
    for s, length in enumerate(lay.segment_lengths_m):
        x = np.linspace(0, length, 200_001)
        w = segment_field(length, sol.alpha[0], sol.beta[0], sol.segment_dofs(s)[0], x)[0]
        int_w2 += np.trapezoid(np.abs(w) ** 2, x, axis=-1)
    d = TEST_SPAN.dampers[0]
    q = sol.nodal[0, :, 2 * lay.damper_nodes[0]:2 * lay.damper_nodes[0] + 2]
    dm = d.clamp_stiffness(omega, TEST_SPAN.inboard_sign(d))
    damper = 0.5 * omega * np.imag(np.einsum("fi,fij,fj->f", q.conj(), dm, q))
    assert np.allclose(0.5 * omega * cs.mass_shift[0].imag * int_w2, damper, rtol=1e-6)


def _fe_complex_mode(span, f_hz, element_m=0.01):
    """Independent FE reference: the mass shift mu nearest 0 with (K - w^2 M) v = mu Mc v, its
    damper power per antinode amplitude^2 (W/m^2) and its relative mass shift."""
    fe = FEModel(span, element_m)
    w = 2 * np.pi * f_hz
    a = (fe.K + 1j * fe.Ki - w * w * fe.M + 1j * w * fe.C).tocsc()
    mu, v = spla.eigs(a, k=1, M=fe.Mc, sigma=0.0, which="LM")
    v = v[:, 0]
    w_dofs = [i for i, dof in enumerate(fe.free) if dof % 2 == 0 and dof < 2 * fe.x.size]
    amax = np.abs(v[w_dofs]).max()
    power = 0.5 * w * np.real(np.conj(v) @ (fe.Ki @ v) + w * np.conj(v) @ (fe.C @ v))
    return mu[0], power / amax**2


@pytest.mark.parametrize("f_hz", [9.81, 26.11, 37.6, 55.8])
def test_matches_a_finite_element_complex_mode(f_hz):
    """27.25 m test span, messenger loss factor 0.1: the mass shift and the damper's power per
    antinode amplitude^2 agree with an independent FE complex mode (1 cm elements) to 0.5 %.
    At 26.11 Hz (a near-node at the damper) the undamped-mode two-way form is off by > 30x."""
    mu_fe, cd_fe = _fe_complex_mode(TEST_SPAN, f_hz)
    r = ebm_coupled(TEST_SPAN, [f_hz], CURVES["cigre"], LAW, window=0.0)  # the nearest root
    scale = DRAKE.mass_per_length_kg_m * (2 * np.pi * f_hz) ** 2
    assert abs(r.mass_shift[0] - mu_fe) / scale < 2e-4
    cd = r.damper_power_w[0, 0] / r.amplitude_m[0] ** 2
    assert cd == pytest.approx(cd_fe, rel=5e-3)
    if f_hz == 26.11:
        two = ebm_two_way(TEST_SPAN, CURVES["cigre"], LAW, 25.0, 27.0)
        cd_two = two.damper_power_w[0, 0] / two.amplitude_m[0] ** 2
        assert cd / cd_two > 30


def test_long_span_with_overlapping_modes_runs_without_special_cases():
    """366 m, two dampers, 400 frequencies over 6-48 Hz: every entry converges, amplitudes are
    finite and positive where the wind can sustain vibration, shifts stay within one mode
    spacing."""
    f = np.linspace(6, 48, 400)
    r = ebm_coupled(LONG_SPAN, f, CURVES["cigre"], LAW)
    assert np.all(np.isfinite(r.amplitude_m)) and np.all(r.amplitude_m > 0)
    assert np.all(np.isfinite(r.clamp_strain))
    rel = np.abs(r.mass_shift.real) / (DRAKE.mass_per_length_kg_m * (2 * np.pi * f) ** 2)
    assert rel.max() < 0.06
    assert np.all(r.mass_shift.imag > 0)  # the wind must feed the dampers


@pytest.mark.parametrize("form", [ebm_one_way, ebm_coupled])
def test_no_curve_is_extrapolated_above_its_range(form):
    """Issue 11 section 3: on a bare span with little self-damping (Carroll 1936's data end at
    A/D = 0.1) the wind beats the losses past the end of the data: the amplitude stops at the
    curve's limit and is flagged; no amplitude of any curve exceeds its range."""
    span = Span(DRAKE, 120.0, 27840.0)
    weak = dataclasses_replace(LAW, k=LAW.k * 1e-3)
    f = np.linspace(8, 40, 5)
    for name, c in CURVES.items():
        r = form(span, f, c, weak)
        lo, hi = c.valid_range
        assert np.all(r.amplitude_m <= hi * DRAKE.diameter_m * (1 + 1e-9)), name
        assert np.array_equal(r.at_curve_limit,
                              np.isclose(r.amplitude_m, hi * DRAKE.diameter_m, rtol=1e-9))
    r = form(span, f, CURVES["carroll-1936"], weak)
    assert r.at_curve_limit.all()
    assert np.allclose(r.amplitude_m, 0.1 * DRAKE.diameter_m)


def test_loop_sums_by_moments_equal_the_direct_sums():
    """The power-law self-damping and polynomial wind shortcuts of loop_power are exact."""
    from sbopt.physics.wind.ebm_coupled import loop_amplitudes, loop_power

    f = np.array([12.0, 26.1, 41.0])
    _, cs = _shapes(TEST_SPAN, f)
    env, wts = loop_amplitudes(cs.solution)
    fb = f[None, :]
    y = np.array([1e-4, 3e-3, 0.02, 0.035])[None, None, :] * np.ones((1, 3, 1))
    d, t = DRAKE.diameter_m, TEST_SPAN.tension_n
    for c in (CURVES["cigre"], CURVES["cigre-zero-intercept"]):
        fast = loop_power(lambda a, fa: c.power_w(a, fa, d), env, wts, fb, curve=c,
                          diameter_m=d)(y)
        slow = loop_power(lambda a, fa: c.power_w(a, fa, d), env, wts, fb)(y)
        assert np.allclose(fast, slow, rtol=1e-12)
    fast = loop_power(None, env, wts, fb, law=LAW, tension_n=t)(y)
    slow = loop_power(lambda a, fa: LAW.power_per_length_w_m(a, fa, t), env, wts, fb)(y)
    assert np.allclose(fast, slow, rtol=1e-12)


def test_compiled_starts_are_the_first_order_damper_shift():
    """chain_roots.start_pass against the perturbation formula written out here: the bare
    pinned mode's mass shift EI a^4 + T a^2 - m omega^2 plus sum_j v^T D_j v / (L / 2),
    v = (sin a x_j, a cos a x_j), capped at half the spacing; rows by (layout, column)."""
    from sbopt.physics.kernels.chain_roots import start_pass

    rng = np.random.default_rng(3)
    b, f, t, ei, m = 5, 30, 28000.0, DRAKE.bending_stiffness_n_m2, DRAKE.mass_per_length_kg_m
    length = rng.uniform(100.0, 400.0, b)
    x = np.sort(rng.uniform(0.5, 6.0, (b, 2)), axis=1)
    x[:, 1] = length - x[:, 1]
    positions = np.column_stack([np.zeros(b), x, length])
    nodes = np.tile([1, 2], (b, 1))
    omega = 2 * np.pi * np.sort(rng.uniform(5.0, 40.0, f))[None, :]
    blocks = (rng.normal(size=(1, f, 2, 2, 2)) + 1j * rng.normal(size=(1, f, 2, 2, 2))) * 50.0
    blocks = blocks + np.swapaxes(blocks, -1, -2)
    spacing = rng.uniform(5.0, 50.0, (b, f))
    rows_b, rows_f = np.nonzero(rng.random((b, f)) < 0.6)
    n_mode = rng.integers(1, 60, rows_b.size).astype(float)
    got = start_pass(n_mode, rows_b, rows_f, positions, nodes, blocks, omega, spacing, t, ei, m)
    capped = 0
    for k, (i, j) in enumerate(zip(rows_b, rows_f)):
        a = n_mode[k] * np.pi / length[i]
        want = ei * a**4 + t * a**2 - m * omega[0, j] ** 2
        shift = 0j
        for d in range(2):
            v = np.array([np.sin(a * x[i, d]), a * np.cos(a * x[i, d])])
            shift += v @ blocks[0, j, d] @ v
        shift /= 0.5 * length[i]
        if abs(shift) > 0.5 * spacing[i, j]:
            shift *= 0.5 * spacing[i, j] / abs(shift)
            capped += 1
        assert abs(got[k] - (want + shift)) <= 1e-12 * (abs(want) + abs(shift) + 1.0)
    assert 0 < capped < rows_b.size  # both branches


def _fe_roots(span, f_hz, element_m, k=6):
    """Independent root scan: the k mass shifts nearest 0 of the FE model (N/m^2)."""
    fe = FEModel(span, element_m)
    w = 2 * np.pi * f_hz
    a = (fe.K + 1j * fe.Ki - w * w * fe.M + 1j * w * fe.C).tocsc()
    return spla.eigs(a, k=k, M=fe.Mc, sigma=0.0, which="LM", return_eigenvectors=False)


ONE_DAMPER_366 = LONG_SPAN.with_dampers(LONG_SPAN.dampers[:1])  # the thesis damper at 2.7 m


@pytest.mark.parametrize("span,f_hz,element_m", [
    (ONE_DAMPER_366, 38.5, 0.02), (ONE_DAMPER_366, 39.1, 0.02),  # at / above its resonance
    (TEST_SPAN, 26.3, 0.01), (TEST_SPAN, 38.5, 0.01)], ids=["366m-38.5", "366m-39.1",
                                                             "27m-26.3", "27m-38.5"])
def test_every_root_in_the_window_and_the_worst_is_taken(span, f_hz, element_m, monkeypatch):
    """Issue 29 section 4: the coupled EBM finds every resonant root within one mode spacing of
    the frequency's own resonance (checked against an independent root scan: the FE complex
    modes nearest zero, 2 cm and 1 cm elements, to 1e-5 of m omega^2) and takes the one whose
    balance strains the clamp most (each root's strain computed on its own)."""
    from sbopt.physics.wind import ebm_coupled as module
    from sbopt.physics.wind.resonant_shapes import ROOT_WINDOW, resonant_mass_shifts

    lay = layout(span)
    w = np.array([[2 * np.pi * f_hz]])
    args = (span.conductor, span.tension_n, lay.positions_m[None, :],
            np.asarray(lay.damper_nodes)[None, :], damper_blocks(span, w), w,
            span.support_rotational_stiffness_n_m_per_rad)
    mu, count, spacing = resonant_mass_shifts(*args)
    found = np.unique(np.round(mu[:count[0, 0], 0, 0], 6))
    fe = _fe_roots(span, f_hz, element_m)
    sp = spacing[0, 0]
    fe_in = np.sort_complex(fe[np.abs(fe.real) <= ROOT_WINDOW * sp])
    scale = DRAKE.mass_per_length_kg_m * w[0, 0] ** 2
    assert found.size == fe_in.size >= 1
    assert np.max(np.abs(np.sort_complex(found) - fe_in)) / scale < 1e-5
    # each independent root's strain on its own; the default takes the largest
    curve = CURVES["cigre"]
    strains = []
    real = module.resonant_mass_shifts
    for root in fe_in:
        def only(*a, root=root, **k):
            m, c, s = real(*a, **k)
            exact = m[:1].copy()
            exact[0, 0, 0] = root
            return exact, np.ones_like(c), s
        monkeypatch.setattr(module, "resonant_mass_shifts", only)
        strains.append(ebm_coupled(span, [f_hz], curve, LAW).clamp_strain.max())
    monkeypatch.setattr(module, "resonant_mass_shifts", real)
    worst = ebm_coupled(span, [f_hz], curve, LAW).clamp_strain.max()
    assert worst == pytest.approx(max(strains), rel=1e-6)
    nearest = ebm_coupled(span, [f_hz], curve, LAW, window=0.0).clamp_strain.max()
    assert worst >= nearest * (1 - 1e-12)


def test_random_layouts_converge_at_field_damping():
    """Issue 29 section 4: random layouts (0-2 dampers per end, 0.3-8 m from the clamp, either
    orientation, pairs as close as 1 mm) on a 350 m Drake span at H/w = 1700 m with the
    catalogue 4R damper, CIGRE curve with terrain turbulence: the coupled EBM converges at the
    field self-damping default and at a constant 0.006, every strain finite."""
    from sbopt.io.problem_file import parse_problem
    from sbopt.problems.evaluate import evaluate_layouts
    from sbopt.problems.placement import Layouts

    rng = np.random.default_rng(29)
    for damping in ({"law": "noiseux-1991"}, {"law": "constant", "ratio": 0.006}):
        doc = {"conductor": {"catalogue": "Drake"},
               "span": {"length": 350.0, "catenary_parameter": 1700.0, "terrain_category": 1},
               "damper": {"catalogue": "barry-4r"},
               "excitation": {"kind": "ebm", "damping": damping},
               "design": {"dampers_per_end": [0, 2]},
               "objectives": {"minimise": ["max_clamp_strain_microstrain"]}}
        p = parse_problem(doc).problem
        for ka, kb in ((0, 0), (1, 0), (1, 1), (2, 1), (2, 2)):
            b = 6
            a = np.sort(rng.uniform(0.3, 8.0, (b, ka)), axis=1)
            z = np.sort(rng.uniform(0.3, 8.0, (b, kb)), axis=1)
            if ka == 2:
                a[0, 1] = a[0, 0] + 0.001  # two clamps a millimetre apart
            lay = Layouts(a, z, rng.integers(0, 2, (b, ka)), rng.integers(0, 2, (b, kb)))
            out = evaluate_layouts(p, lay, ("max_clamp_strain_microstrain",))
            assert np.all(np.isfinite(out["max_clamp_strain_microstrain"]))
            assert np.all(out["max_clamp_strain_microstrain"] > 0)


def test_the_flags_of_the_coupled_balance_on_a_bare_span():
    """On a bare span every loop has the antinode amplitude, so the share of the CIGRE curve's
    input fed by its constant term is the one-loop share c0 / P(y/D) (evaluator's formula),
    and the below-the-data flag is the one-way EBM's (amplitudes here above the first point)."""
    from sbopt.physics.wind.ebm_coupled import coupled_balance
    from sbopt.problems.evaluator import constant_share

    span = Span(DRAKE, 120.0, 27840.0)
    fn = natural_frequencies_hz(span, max_frequency_hz=40.0, min_frequency_hz=8.0)
    lay = layout(span)
    w = 2 * np.pi * fn[None, :]
    cigre = CURVES["cigre"]
    bal = coupled_balance(span.conductor, span.tension_n, lay.positions_m[None, :],
                          np.asarray(lay.damper_nodes, dtype=np.int64)[None, :],
                          damper_blocks(span, w), w,
                          span.support_rotational_stiffness_n_m_per_rad, cigre, LAW)
    y_over_d = bal.amplitude_m[0] / DRAKE.diameter_m
    share = constant_share(cigre, y_over_d)
    assert np.all(share > 0) and np.all(share < 1)
    np.testing.assert_allclose(bal.constant_share[0], share, rtol=1e-9)
    one = ebm_one_way(span, fn, cigre, LAW)
    assert not bal.below_curve_data.any() and not one.below_curve_data.any()
    assert np.all(y_over_d > cigre.valid_range[0])
