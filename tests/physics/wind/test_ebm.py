"""Energy balance method: balance holds, one-way = two-way on a bare span, coupling effect."""

import numpy as np
import pytest

from sbopt.io.span_file import load_span
from sbopt.physics.wind.ebm import balance_amplitude, balance_from_table, ebm_one_way, ebm_two_way
from sbopt.physics.wind.self_damping import self_damping_law
from sbopt.physics.span_model.span import Span
from sbopt.physics.wind.wind_power import CURVES
from tests.conftest import DRAKE, PROBLEMS

TEST_SPAN = load_span(PROBLEMS / "thesis-test-span-27840N.toml")


def _beam_wavenumber(w, t, ei, m):
    """The tensioned beam's travelling wavenumber (1/m) at w rad/s, written out:
    alpha^2 = (-T + sqrt(T^2 + 4 EI m w^2)) / 2EI."""
    import math

    return math.sqrt((-t + math.sqrt(t * t + 4 * ei * m * w * w)) / (2 * ei))


def _outer_wire_strain(cond, t, alpha, y0):
    """(d_a/2) alpha y0 sqrt(T/EI_min + 2 alpha^2): the free loop's outer-wire clamp strain."""
    import math

    return 0.5 * cond.outer_wire_diameter_m * alpha * y0 * math.sqrt(
        t / cond.min_bending_stiffness_n_m2 + 2 * alpha**2)


def _fymax_strain(cond, f, y0):
    """pi d_a f y0 sqrt(m / EI_min): EPRI's f y_max strain."""
    import math

    return math.pi * cond.outer_wire_diameter_m * f * y0 * math.sqrt(
        cond.mass_per_length_kg_m / cond.min_bending_stiffness_n_m2)


@pytest.mark.parametrize("span_file", ["thesis-test-span-27840N.toml",
                                       "thesis-366m-two-dampers.toml"])
@pytest.mark.parametrize("cname", list(CURVES))
def test_power_balance_holds_at_the_amplitude(cname, span_file):
    """Where the wind can sustain vibration, input = self-damping + dampers at y0; where it
    cannot (the dampers out-dissipate the wind at every amplitude), y0 = 0."""
    span = load_span(PROBLEMS / span_file)
    law = self_damping_law("noiseux-1991", DRAKE)
    f = np.linspace(8, 48, 9)
    r = ebm_one_way(span, f, CURVES[cname], law)
    on = r.amplitude_m > 0
    out = r.self_damping_w + r.damper_power_w.sum(axis=1)
    assert np.allclose(r.wind_power_w[on], out[on], rtol=1e-8)
    if (~on).any():  # then the net power is negative at every amplitude
        from sbopt.physics.span_model.beam import wavenumbers
        from sbopt.physics.wind.ebm import _damper_power_coefficient

        fz = f[~on]
        w = 2 * np.pi * fz
        alpha = wavenumbers(w, span.tension_n, DRAKE.bending_stiffness_n_m2,
                            DRAKE.mass_per_length_kg_m)[0].real
        q = np.zeros((fz.size, len(span.dampers), 2), complex)
        for j, d in enumerate(span.dampers):
            near = d.position_m <= span.length_m / 2
            sj = d.position_m if near else span.length_m - d.position_m
            q[:, j] = np.column_stack([np.sin(alpha * sj), (1 if near else -1) * alpha *
                                       np.cos(alpha * sj)])
        cd = _damper_power_coefficient(span, w, q).sum(axis=1)[:, None]
        # below 1e-6 of the search range (2 D) an equilibrium counts as no vibration
        y = np.geomspace(1e-6 * 2 * DRAKE.diameter_m, 2 * DRAKE.diameter_m, 2000)[None, :]
        net = (CURVES[cname].power_w(y, fz[:, None], DRAKE.diameter_m, span.length_m)
               - span.length_m * law.power_per_length_w_m(y, fz[:, None], span.tension_n)
               - cd * y**2)
        assert np.all(net <= 0)
    if span_file.startswith("thesis-366m") and cname == "cigre":
        assert on.all()


@pytest.mark.parametrize("cname", ["cigre", "iec-61897", "rawlins-1983"])
def test_two_way_equals_one_way_on_a_bare_span(cname):
    """Without dampers the exact modes are the bare standing waves: both forms agree."""
    span = Span(DRAKE, 120.0, 27840.0)
    law = self_damping_law("thesis-eq-2.8", DRAKE)
    two = ebm_two_way(span, CURVES[cname], law, 7.0, 40.0)
    one = ebm_one_way(span, two.frequency_hz, CURVES[cname], law)
    assert np.allclose(two.amplitude_m, one.amplitude_m, rtol=1e-6)
    assert np.allclose(two.clamp_strain, one.clamp_strain, rtol=1e-5)


def test_two_way_coupling_raises_the_loaded_response():
    """The damper changes the wave it sits in; the one-way EBM overstates its effect and
    underestimates the loaded conductor (thesis Fig 4.9)."""
    law = self_damping_law("thesis-eq-2.8", DRAKE)
    span = load_span(PROBLEMS / "thesis-366m-two-dampers.toml")
    two = ebm_two_way(span, CURVES["cigre"], law, 7.1, 49.7)
    one = ebm_one_way(span, two.frequency_hz, CURVES["cigre"], law)
    assert two.amplitude_m.max() > 1.5 * one.amplitude_m.max()
    assert np.all(np.isfinite(two.damper_clamp_strain))


def test_tabulated_balance_equals_bisection():
    law = self_damping_law("seppa-1971", DRAKE)
    c = CURVES["diana-falco-1971"]
    f = np.linspace(7.0, 50.0, 30)
    cd = np.geomspace(1e-2, 1e3, 5)[:, None] * np.ones((1, f.size))
    table = balance_from_table(lambda y, fr: c.power_w(y, fr, DRAKE.diameter_m, 100.0),
                               lambda y, fr: 100.0 * law.power_per_length_w_m(y, fr, 27840.0),
                               cd, f, 2 * DRAKE.diameter_m)
    for i in range(cd.shape[0]):
        ref = balance_amplitude(
            lambda y: c.power_w(y, f[:, None], DRAKE.diameter_m, 100.0),
            lambda y: 100.0 * law.power_per_length_w_m(y, f[:, None], 27840.0) + cd[i][:, None]
            * y**2, np.full(f.size, 2 * DRAKE.diameter_m))
        assert np.allclose(table[i], ref, rtol=1e-6)


def test_two_way_on_a_clamped_bare_span_equals_the_classical_ebm():
    """Issue 10: supports in the two-way EBM. On a bare span with clamped ends the modes are the
    classical loops plus boundary layers: the amplitude equals the one-way EBM's and the clamp
    strain, from the loop slope extracted from the clamped end's curvature, agrees to 0.5 %
    (the first antinode bulges above the far-field loop by about 1/(beta L))."""
    law = self_damping_law("noiseux-1991", DRAKE)
    span = Span(DRAKE, 60.0, 27840.0, support_rotational_stiffness_n_m_per_rad=np.inf)
    two = ebm_two_way(span, CURVES["cigre"], law, 7.0, 40.0)
    one = ebm_one_way(span, two.frequency_hz, CURVES["cigre"], law)
    assert np.allclose(two.amplitude_m, one.amplitude_m, rtol=1e-8)
    assert np.allclose(two.clamp_strain, one.clamp_strain, rtol=5e-3)
    assert not np.allclose(two.clamp_strain, one.clamp_strain, rtol=1e-6)


def test_two_crossings_the_balance_is_the_larger_amplitude():
    """wind - loss = -(y - a)(y - b)(y - c): it crosses from + to - at a and again at c, both
    stable equilibria. The EBM takes the largest (the conservative envelope; the docstring of
    balance_amplitude): c, not a (issue 35: returning a survived the suite)."""
    a, b, c = 1e-3, 2e-3, 3e-3

    def wind(y):
        return np.full_like(y, 2.0)

    def loss(y):
        return 2.0 + (y - a) * (y - b) * (y - c) * 1e9

    y = balance_amplitude(wind, loss, np.array([5e-3]))
    assert y[0] == pytest.approx(c, rel=1e-9)


def test_one_way_with_dashpots_at_both_ends_against_a_hand_balance():
    """A dashpot to ground (c = 40 N s/m: a lumped damper with no clamp mass and a 1e12 kg
    suspended mass) at 1.5 m from each end of a 300 m Drake span. The one-way EBM is written
    out here: the free loop ``y sin(alpha s)`` (beam dispersion alpha^2 = (-T + sqrt(T^2 +
    4 EI m w^2)) / 2EI), damper power 1/2 c w^2 |W|^2, the balance solved by brentq; the clamp
    strain (d_a/2) alpha y sqrt(T/EI_min + 2 alpha^2) at both ends and the damper-clamp strain
    (D/2) alpha^2 |W|."""
    import math

    from scipy.optimize import brentq

    from sbopt.physics.span_model.dampers import LumpedDamper
    from tests.conftest import DRAKE_STRANDED

    c_ns, s, length, t = 40.0, 1.5, 300.0, 28000.0
    dampers = (LumpedDamper(s, 0.0, 1e12, 0.0, c_ns), LumpedDamper(length - s, 0.0, 1e12, 0.0,
                                                                   c_ns))
    cond = DRAKE_STRANDED
    span = Span(cond, length, t, dampers)
    law = self_damping_law("noiseux-1991", cond)
    curve = CURVES["cigre"]
    f = np.array([12.0, 25.0, 40.0])
    r = ebm_one_way(span, f, curve, law)
    ei, m, d = cond.bending_stiffness_n_m2, cond.mass_per_length_kg_m, cond.diameter_m
    assert (r.coupling, r.curve, r.law, r.strain_method) == ("one-way", "cigre", law.name,
                                                             "outer-wire")
    np.testing.assert_array_equal(r.frequency_hz, f)
    for i, fi in enumerate(f):
        w = 2 * math.pi * fi
        alpha = _beam_wavenumber(w, t, ei, m)
        damper = 0.5 * c_ns * w * w * math.sin(alpha * s) ** 2  # per y^2, one damper

        def net(y):
            return (float(curve.power_w(y, fi, d, length))
                    - length * float(law.power_per_length_w_m(y, fi, t)) - 2 * damper * y * y)

        y0 = brentq(net, 1e-5 * d, 0.99 * curve.valid_range[1] * d, xtol=1e-14)
        assert r.amplitude_m[i] == pytest.approx(y0, rel=1e-6)
        assert r.damper_power_w[i] == pytest.approx([damper * y0**2] * 2, rel=1e-5)
        assert r.self_damping_w[i] == pytest.approx(
            length * float(law.power_per_length_w_m(y0, fi, t)), rel=1e-5)
        assert r.wind_power_w[i] == pytest.approx(float(curve.power_w(y0, fi, d, length)),
                                                  rel=1e-5)
        wire = _outer_wire_strain(cond, t, alpha, y0)
        assert r.clamp_strain[i] == pytest.approx([wire, wire], rel=1e-5)
        assert r.fymax_strain[i] == pytest.approx(
            _fymax_strain(cond, fi, y0), rel=1e-5)
        assert r.damper_clamp_strain[i] == pytest.approx(
            [0.5 * d * alpha**2 * y0 * abs(math.sin(alpha * s))] * 2, rel=1e-5)
    assert not r.at_curve_limit.any() and not r.below_curve_data.any()


def test_range_flags_at_both_ends_of_the_curve():
    """A loop at the curve's last amplitude is flagged at_curve_limit; one below its first
    tabulated amplitude below_curve_data (Rawlins 1983: A/D 0.03 to 0.7)."""
    from sbopt.physics.wind.ebm import EBMResult

    curve = CURVES["rawlins-1983"]
    lo, hi = 0.03, 0.7
    assert curve.valid_range == (lo, hi)
    d = DRAKE.diameter_m
    a = np.array([0.0, 0.5 * lo * d, lo * d, 0.5 * hi * d, hi * d])
    z = np.zeros(a.size)
    r = EBMResult("one-way", curve.name, "x", z, a, z, z, z[:, None], z[:, None], z,
                  z[:, None]).flags(curve, d)
    assert r.at_curve_limit.tolist() == [False, False, False, False, True]
    assert r.below_curve_data.tolist() == [False, True, False, False, False]
    big = r.flags(curve, d, largest_loop_m=np.full(a.size, 2 * hi * d))
    assert big.at_curve_limit.all() and not big.below_curve_data.any()


@pytest.mark.parametrize("solver", ["bisection", "table"])
def test_balances_saturate_at_the_curve_end_and_find_sub_watt_roots(solver):
    """Powers written out: wind 0.5 y W, losses y^2 / r W (y in m), so the root is y = r / 2.
    With y_max = 1 m: r = 1 gives 0.5 m (a sub-watt balance); r = 3 puts the root beyond the
    curve's range, so the amplitude is the range end, 1 m; r = 0.01 puts it below 1e-6 y_max
    (no vibration). Row by row, and for the tabulated balance with c_d = 0."""
    from sbopt.physics.wind.ebm import balance_from_table

    r = np.array([1.0, 3.0, 1.2, 1e-7, 100.0, 1.96])
    # r = 100: the net power still rising at 1 m; r = 1.96: the root in the grid's last step
    want = np.array([0.5, 1.0, 0.6, 0.0, 1.0, 0.98])
    if solver == "bisection":
        got = balance_amplitude(lambda y: 0.5 * y, lambda y: y**2 / r[:, None],
                                np.ones(r.size))
    else:
        def ratio(f):  # frequencies 1, 2, 3, 4 Hz stand for the four rows
            return r[np.asarray(f, dtype=int) - 1]

        got = balance_from_table(lambda y, f: 0.5 * y + 0 * f, lambda y, f: y**2 / ratio(f),
                                 np.zeros((1, r.size)), np.arange(1.0, r.size + 1), 1.0)[0]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def test_two_way_with_dashpots_against_a_hand_balance_over_the_segments():
    """Dashpots to ground (no clamp mass, no spring: the undamped span is the bare pinned one)
    at 1.3 m and 1.7 m from the ends of a 120 m span: the two-way EBM's modes are the bare
    standing waves sin(n pi x / L). The balance is written out per segment (between the supports
    and the clamps): the wind and the self-damping of each segment at its own largest loop
    (y max|sin(alpha x)| on the short end segments, y in the middle), the dashpots' 1/2 c w^2
    (y sin(alpha s))^2, solved by brentq."""
    import math

    from scipy.optimize import brentq

    from sbopt.physics.span_model.dampers import LumpedDamper
    from tests.conftest import DRAKE_STRANDED

    length, t, c_ns = 120.0, 27840.0, 30.0
    s1, s2 = 1.3, 1.7
    cond = DRAKE_STRANDED
    span = Span(cond, length, t, (LumpedDamper(s1, 0.0, 1e12, 0.0, c_ns),
                                  LumpedDamper(length - s2, 0.0, 1e12, 0.0, c_ns)))
    law = self_damping_law("noiseux-1991", cond)
    curve = CURVES["cigre"]
    two = ebm_two_way(span, curve, law, 7.0, 40.0)
    assert two.coupling == "two-way" and two.strain_method == "outer-wire"
    m, ei, d = cond.mass_per_length_kg_m, cond.bending_stiffness_n_m2, cond.diameter_m
    n = np.arange(1, 200)
    bare = n / (2 * length) * np.sqrt(t / m * (1 + ei / t * (n * np.pi / length) ** 2))
    want_f = bare[(bare > 7.0) & (bare <= 40.0)]
    np.testing.assert_allclose(two.frequency_hz, want_f, rtol=1e-9)
    for i, fi in enumerate(two.frequency_hz):
        w = 2 * math.pi * fi
        alpha = _beam_wavenumber(w, t, ei, m)
        def loop(x):  # largest |sin| on [0, x]
            return 1.0 if alpha * x >= math.pi / 2 else math.sin(alpha * x)

        segs = [(s1, loop(s1)), (length - s1 - s2, 1.0), (s2, loop(s2))]

        def net(y):
            wind = sum(float(curve.power_w(y * r, fi, d, ls)) for ls, r in segs)
            self = sum(ls * float(law.power_per_length_w_m(y * r, fi, t)) for ls, r in segs)
            damp = 0.5 * c_ns * w * w * y * y * (math.sin(alpha * s1) ** 2
                                                  + math.sin(alpha * s2) ** 2)
            return wind - self - damp

        y0 = brentq(net, 1e-5 * d, 0.99 * curve.valid_range[1] * d, xtol=1e-14)
        assert two.amplitude_m[i] == pytest.approx(y0, rel=1e-6)
        assert two.damper_power_w[i] == pytest.approx(
            [0.5 * c_ns * w * w * (y0 * math.sin(alpha * x)) ** 2 for x in (s1, s2)], rel=1e-5)
        assert two.self_damping_w[i] == pytest.approx(
            sum(ls * float(law.power_per_length_w_m(y0 * r, fi, t)) for ls, r in segs), rel=1e-5)
        wire = _outer_wire_strain(cond, t, alpha, y0)
        assert two.clamp_strain[i] == pytest.approx([wire, wire], rel=1e-5)
        assert two.fymax_strain[i] == pytest.approx(
            _fymax_strain(cond, fi, y0), rel=1e-5)
        assert two.damper_clamp_strain[i] == pytest.approx(
            [0.5 * d * alpha**2 * y0 * abs(math.sin(alpha * x)) for x in (s1, s2)], rel=1e-5)


def test_coupled_on_a_clamped_bare_span_and_every_field_it_returns():
    """On a bare span with clamped ends (the coupled EBM then needs one free node of its own)
    the coupled balance at the exact modes is the two-way one (within 0.3 %: the two forms
    take the clamped end's boundary layer into the loop envelope differently); with dashpots
    every field is
    filled: the names, the frequencies asked for, the f y_max strain by hand, the damper-clamp
    strains per damper and the range flags per frequency."""
    import math

    from sbopt.physics.span_model.dampers import LumpedDamper
    from sbopt.physics.wind.ebm import ebm_coupled
    from tests.conftest import DRAKE_STRANDED

    law = self_damping_law("noiseux-1991", DRAKE_STRANDED)
    clamped = Span(DRAKE_STRANDED, 60.0, 27840.0,
                   support_rotational_stiffness_n_m_per_rad=np.inf)
    two = ebm_two_way(clamped, CURVES["cigre"], law, 7.0, 40.0)
    cpl = ebm_coupled(clamped, two.frequency_hz, CURVES["cigre"], law)
    np.testing.assert_allclose(cpl.amplitude_m, two.amplitude_m, rtol=3e-3)
    np.testing.assert_allclose(cpl.clamp_strain, two.clamp_strain, rtol=3e-3)
    span = Span(DRAKE_STRANDED, 120.0, 27840.0, (LumpedDamper(1.3, 0.0, 1e12, 0.0, 30.0),
                                                 LumpedDamper(118.0, 0.0, 1e12, 0.0, 30.0)))
    f = np.array([12.0, 24.0, 36.0])
    r = ebm_coupled(span, f, CURVES["rawlins-1983"], law)
    assert (r.coupling, r.curve, r.law, r.strain_method) == ("coupled", "rawlins-1983",
                                                             "noiseux-1991", "outer-wire")
    np.testing.assert_array_equal(r.frequency_hz, f)
    c = DRAKE_STRANDED
    np.testing.assert_allclose(r.fymax_strain, math.pi * c.outer_wire_diameter_m * f
                               * r.amplitude_m * math.sqrt(c.mass_per_length_kg_m
                                                           / c.min_bending_stiffness_n_m2),
                               rtol=1e-12)
    assert r.damper_clamp_strain.shape == (3, 2) and np.all(r.damper_clamp_strain > 0)
    assert r.damper_power_w.shape == (3, 2) and np.all(r.damper_power_w > 0)
    assert r.at_curve_limit.shape == (3,) and r.below_curve_data.shape == (3,)
    assert r.at_curve_limit.dtype == bool and r.below_curve_data.dtype == bool
    np.testing.assert_allclose(r.wind_power_w, r.self_damping_w + r.damper_power_w.sum(axis=1),
                               rtol=1e-6)


def test_the_tabulated_balance_starts_from_a_log_interpolation_and_polishes_to_the_root():
    """g(y) = (wind - self) / y^2 tabulated on a log grid: without polishing the amplitude is
    the log-linear interpolation of g = c_d between the two grid points that bracket the
    largest crossing (written out here); with it, the root of the exact balance (brentq), for
    several damper coefficients and frequencies at once."""
    from scipy.optimize import brentq

    from sbopt.physics.wind.ebm import balance_from_table

    def wind(y, f):
        return 3.0 * y**1.5 * f

    def self_loss(y, f):
        return 50.0 * y**2.5 * f**2

    f = np.array([1.0, 2.0])
    cd = np.array([[0.5, 1.0], [2.0, 4.0]])
    y_max, n = 1.0, 50
    grid = y_max * np.geomspace(1e-6, 1.0, n)
    raw = balance_from_table(wind, self_loss, cd, f, y_max, n_grid=n, polish=0)
    polished = balance_from_table(wind, self_loss, cd, f, y_max, n_grid=n)
    for b in range(2):
        for j, fj in enumerate(f):
            g = (wind(grid, fj) - self_loss(grid, fj)) / grid**2
            i = max(k for k in range(n - 1) if g[k] > cd[b, j] >= g[k + 1])
            t = (g[i] - cd[b, j]) / (g[i] - g[i + 1])
            x = np.exp(np.log(grid[i]) + t * (np.log(grid[i + 1]) - np.log(grid[i])))
            assert raw[b, j] == pytest.approx(x, rel=1e-12)
            root = brentq(lambda y: wind(y, fj) - self_loss(y, fj) - cd[b, j] * y * y,
                          grid[i], grid[i + 1], xtol=1e-15)
            assert polished[b, j] == pytest.approx(root, rel=1e-9)
            assert abs(raw[b, j] / root - 1) > 1e-6  # polishing did something


@pytest.mark.parametrize("method", ["outer-wire", "fymax", "legacy-thesis"])
def test_one_way_with_double_beam_dampers_at_both_ends(method):
    """Thesis dampers (a moment on the conductor as well as a force) at 1.2 m from x = 0 and
    1.5 m from x = L: each damper's power is 1/2 w Im(q^H D q) y0^2 with the free loop's clamp
    motion written here, q = (sin(alpha s), +-alpha cos(alpha s)) (the slope in x: + at x = 0,
    - at x = L), D the damper's own clamp stiffness; the clamp strain by the named method."""
    import math

    from tests.conftest import DRAKE_STRANDED, thesis_damper

    length, t = 300.0, 28000.0
    dampers = (thesis_damper(1.2), thesis_damper(length - 1.5))
    span = Span(DRAKE_STRANDED, length, t, dampers)
    law = self_damping_law("noiseux-1991", DRAKE_STRANDED)
    f = np.array([15.0, 30.0, 45.0])
    r = ebm_one_way(span, f, CURVES["cigre"], law, strain_method=method)
    c = DRAKE_STRANDED
    ei, m = c.bending_stiffness_n_m2, c.mass_per_length_kg_m
    for i, fi in enumerate(f):
        w = 2 * math.pi * fi
        alpha = _beam_wavenumber(w, t, ei, m)
        y0 = r.amplitude_m[i]
        for j, (d, s, sign) in enumerate(((dampers[0], 1.2, 1.0), (dampers[1], 1.5, -1.0))):
            q = np.array([math.sin(alpha * s), sign * alpha * math.cos(alpha * s)], complex)
            dm = d.clamp_stiffness(np.array([w]), span.inboard_sign(d))[0]
            power = 0.5 * w * np.imag(np.conj(q) @ dm @ q) * y0**2
            assert r.damper_power_w[i, j] == pytest.approx(power, rel=1e-9)
        if method == "outer-wire":
            want = _outer_wire_strain(c, t, alpha, y0)
        elif method == "fymax":
            want = _fymax_strain(c, fi, y0)
        else:
            want = math.pi * c.diameter_m * (2 * y0 / c.diameter_m) * fi * math.sqrt(m / t)
        assert r.clamp_strain[i] == pytest.approx([want, want], rel=1e-9)
    assert r.strain_method == method
    two = ebm_two_way(span, CURVES["cigre"], law, 14.0, 16.0, strain_method=method)
    assert two.strain_method == method and two.curve == "cigre" and two.law == law.name
    if method == "fymax":
        np.testing.assert_allclose(two.clamp_strain[:, 0], two.fymax_strain, rtol=1e-12)
    np.testing.assert_allclose(two.wind_power_w,
                               two.self_damping_w + two.damper_power_w.sum(axis=1), rtol=1e-6)


@pytest.mark.parametrize("scale", [1e-6, 1e3])
def test_balances_do_not_depend_on_the_unit_of_power(scale):
    """Wind, losses and damper coefficient all scaled by one factor (W to MW or mW): the same
    amplitudes. Written out: wind 0.5 y, self y^2 / r, damper c_d y^2, so y = 0.5 / (1/r + c_d)
    (capped at y_max = 1 m)."""
    r = np.array([1.0, 3.0, 1.2, 0.8])
    cd = np.array([[0.0, 0.5, 0.25, 1.0]])
    want = np.minimum(0.5 / (1 / r + cd[0]), 1.0)
    got = balance_amplitude(lambda y: scale * 0.5 * y,
                            lambda y: scale * (1 / r[:, None] + cd[0][:, None]) * y**2,
                            np.ones(r.size))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)

    def ratio(f):
        return r[np.asarray(f, dtype=int) - 1]

    table = balance_from_table(lambda y, f: scale * 0.5 * y + 0 * f,
                               lambda y, f: scale * y**2 / ratio(f), scale * cd,
                               np.arange(1.0, r.size + 1), 1.0)[0]
    np.testing.assert_allclose(table, want, rtol=1e-9, atol=0)


def test_a_balance_whose_wind_outgrows_the_losses_saturates_exactly():
    """Wind y^3, losses y^2 / 10 (W, y in m): beyond 0.1 m the wind wins ever more, so the
    amplitude is the curve's range end, 1 m, exactly (not the last grid point below it)."""
    for y_max in (1.0, 0.5):
        got = balance_amplitude(lambda y: y**3, lambda y: 0.1 * y**2, np.array([y_max]))
        assert got[0] == y_max
        table = balance_from_table(lambda y, f: y**3 + 0 * f, lambda y, f: 0.1 * y**2 + 0 * f,
                                   np.zeros((1, 1)), np.array([10.0]), y_max)
        assert table[0, 0] == y_max


def test_the_f_ymax_strain_is_nan_per_frequency_without_stranding_data():
    """A conductor given by D, m and EI alone has no outer wire: its f y_max strain is NaN at
    every frequency (an array of the frequencies' shape), the other results are numbers."""
    from sbopt.physics.span_model.conductor import Conductor

    plain = Conductor(DRAKE.diameter_m, DRAKE.mass_per_length_kg_m, DRAKE.bending_stiffness_n_m2,
                      DRAKE.rated_tensile_strength_n)
    span = Span(plain, 120.0, 27840.0)
    f = np.linspace(10.0, 30.0, 5)
    res = ebm_one_way(span, f, CURVES["cigre"], self_damping_law("noiseux-1991", DRAKE),
                      strain_method="solid-beam")
    assert res.fymax_strain.shape == (5,) and res.fymax_strain.dtype == float
    assert np.all(np.isnan(res.fymax_strain)) and np.all(res.amplitude_m > 0)


def test_the_two_way_f_ymax_strain_on_a_bare_span_is_the_one_way():
    """On a bare span the two-way EBM's modes are the one-way's standing waves: the same
    amplitude, and the same f y_max strain at both clamps."""
    from tests.conftest import DRAKE_STRANDED

    span = Span(DRAKE_STRANDED, 120.0, 27840.0)
    law = self_damping_law("noiseux-1991", DRAKE_STRANDED)
    two = ebm_two_way(span, CURVES["cigre"], law, 8.0, 30.0, strain_method="fymax")
    one = ebm_one_way(span, two.frequency_hz, CURVES["cigre"], law, strain_method="fymax")
    np.testing.assert_allclose(two.amplitude_m, one.amplitude_m, rtol=1e-6)
    assert two.clamp_strain.shape == (two.frequency_hz.size, 2)
    np.testing.assert_allclose(two.clamp_strain, one.clamp_strain, rtol=1e-6)
