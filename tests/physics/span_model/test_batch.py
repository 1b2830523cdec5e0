"""The block tridiagonal chain solve and determinant and the compiled grid pass (issue 16)
against the assembled dense system and LAPACK: the same nodal solution and characteristic
function, and the same placement objectives to 1e-9, for point-force (constant and Eq 2.8
self-damping) and EBM problems on pinned, clamped and elastic supports."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import sbopt.physics.span_model.batch as batch
import sbopt.physics.span_model.dampers as dampers
import sbopt.physics.wind.ebm_coupled as ebm_coupled
import sbopt.physics.wind.resonant_shapes as resonant_shapes
from sbopt.io.problem_file import load_problem
from sbopt.physics.span_model.conductor import Conductor
from sbopt.physics.span_model.damping import ThesisSelfDamping
from sbopt.problems.design_space import evaluate_designs, variables
from tests.conftest import PROBLEMS

DRAKE = Conductor(diameter_m=0.028143, mass_per_length_kg_m=1.628, bending_stiffness_n_m2=1602.0)


@settings(max_examples=40, deadline=None)
@given(n_inner=st.integers(0, 5), support=st.sampled_from([0.0, np.inf, 2500.0]),
       seed=st.integers(0, 2**31 - 1), loss=st.floats(1e-4, 0.2))
def test_chain_equals_dense_on_random_chains(n_inner, support, seed, loss):
    rng = np.random.default_rng(seed)
    b, f, length = 3, 7, float(rng.uniform(5.0, 400.0))
    inner = np.sort(rng.uniform(0.01, 0.99, (b, n_inner)) * length, axis=1)
    positions = np.concatenate([np.zeros((b, 1)), inner, np.full((b, 1), length)], axis=1)
    if np.any(np.diff(positions, axis=1) < 1e-3):
        return
    omega = 2 * np.pi * np.sort(rng.uniform(3.0, 150.0, f))[None, :]
    nd = min(n_inner, 2)
    nodes = np.tile(np.arange(1, nd + 1), (b, 1))
    blocks = (rng.normal(size=(b, f, nd, 2, 2)) + 1j * rng.normal(size=(b, f, nd, 2, 2))) * 1e3
    blocks = blocks + np.swapaxes(blocks, -1, -2)  # a damper's clamp stiffness is symmetric
    loads = [(np.full(b, 1), 20.0)] if n_inner else []  # a point force at the first inner node
    nodal = rng.normal(size=(b, f, 2 * positions.shape[1])) * 1.0 + 0j
    held = list(batch.constrained_dofs(positions.shape[1], support))
    nodal[..., held] = 0.0
    kw = dict(point_loads=loads, support_stiffness=support, nodal_load=nodal)
    a = batch.solve(DRAKE, 28000.0, positions, nodes, blocks, omega, loss, **kw)
    d = batch.solve(DRAKE, 28000.0, positions, nodes, blocks, omega, loss, method="dense", **kw)
    assert np.allclose(a.seg, d.seg, rtol=1e-13, atol=0)
    free = [i for i in range(2 * positions.shape[1]) if i not in held]
    if not free:
        return
    # the solver's own quality is its backward error: the residual of the assembled free-dof
    # system relative to |K| |x| (1.5e-13 at worst over 2000 random chains, unpivoted)
    k = batch.assemble(DRAKE, 28000.0, positions, nodes, blocks, omega, loss, support)[0]
    k = k[..., free][..., free, :]
    rhs = nodal[..., free].copy()
    if n_inner:
        rhs[..., free.index(2)] += 20.0
    x = a.nodal[..., free]
    residual = np.abs(np.einsum("bfij,bfj->bfi", k, x) - rhs).max(axis=-1)
    assert np.all(residual <= 1e-11 * np.abs(k).max(axis=(-1, -2)) * np.abs(x).max(axis=-1))
    # so its answer differs from LAPACK's by no more than the conditioning allows (random,
    # unphysical damper blocks reach condition numbers of 1e9: there 1e-8 apart is right)
    cond = np.linalg.cond(k)
    gap = np.abs(a.nodal - d.nodal).max(axis=-1)
    assert np.all(gap <= 1e-12 * cond * np.abs(d.nodal).max(axis=-1))


@pytest.mark.parametrize("name", ["thesis-366m-point-force", "thesis-366m-ebm",
                                  "thesis-test-span-placement", "eq-2.8"])
@pytest.mark.parametrize("support", [0.0, np.inf, 3000.0], ids=["pinned", "clamped", "elastic"])
def test_placement_objectives_unchanged(name, support, monkeypatch):
    if name == "eq-2.8":  # amplitude-dependent self-damping: the fixed point on both paths
        p = load_problem(PROBLEMS / "thesis-test-span-placement.toml").problem
        p = dataclasses.replace(p, excitation=dataclasses.replace(
            p.excitation, damping=ThesisSelfDamping()))
    else:
        p = load_problem(PROBLEMS / f"{name}.toml").problem
    p = dataclasses.replace(p, span=dataclasses.replace(
        p.span, support_rotational_stiffness_n_m_per_rad=support))
    rng = np.random.default_rng(11)
    designs = [{v.name: (float(rng.uniform(*v.bounds)) if v.kind == "real"
                         else int(rng.integers(v.bounds[0], v.bounds[1] + 1)))
                for v in variables(p)} for _ in range(12)]
    chain = evaluate_designs(p, designs)
    solve, char = batch.solve, resonant_shapes._characteristic
    monkeypatch.setattr(batch, "solve", lambda *a, **k: solve(*a, **{**k, "method": "dense"}))

    def dense_grid(c, t, pos, nodes, blocks, omega, loss, point_loads=(), support_stiffness=0.0,
                   mass_shift=None, nodal_load=None, amplitude=True, envelope=False,
                   exact=False, exact_columns=None, damper_variant=None):
        if damper_variant is not None:  # each damper's own block, by plain fancy indexing
            rows = np.arange(len(pos))[:, None, None] if blocks.shape[0] > 1 else 0
            cols = np.arange(blocks.shape[1])[None, :, None]
            blocks = blocks[rows, cols, np.asarray(damper_variant)[:, None, :]]
        return solve(c, t, pos, nodes, blocks, omega, loss, point_loads, None, support_stiffness,
                     mass_shift, nodal_load, method="dense")

    monkeypatch.setattr(batch, "solve_grid", dense_grid)
    # Eq 2.8: the evaluator's own secant iteration on the dense solves, not the compiled one
    monkeypatch.setattr(batch, "solve_grid_fixed_point", lambda *a, **k: None)
    monkeypatch.setattr(resonant_shapes, "_ARRAY_NEWTON", True)
    monkeypatch.setattr(ebm_coupled, "_COMPILED_BALANCE", False)
    monkeypatch.setattr(batch, "_COMPILED_WAVENUMBERS", False)
    monkeypatch.setattr(dampers, "_COMPILED_CLAMP", False)
    monkeypatch.setattr(resonant_shapes, "_characteristic",
                        lambda *a, **k: char(*a, **{**k, "method": "dense"}))
    dense = evaluate_designs(p, designs)
    for m, ref in dense.metrics.items():
        assert np.allclose(chain.metrics[m], ref, rtol=1e-9, atol=0), m


@settings(max_examples=30, deadline=None)
@given(n_inner=st.integers(0, 4), support=st.sampled_from([0.0, np.inf, 2500.0]),
       seed=st.integers(0, 2**31 - 1))
def test_chain_determinant_equals_slogdet(n_inner, support, seed):
    """The coupled EBM's characteristic function from the chain's Schur complements equals
    the one from the assembled free-dof matrix and LAPACK's slogdet. To 1e-6 relative: the
    block elimination does not pivot, so where a segment sits near a pole of its stiffness
    (random blocks reach such points, one case in a few thousand) it loses digits LAPACK
    keeps. The function only serves the root search; the converged shapes and every placement
    objective are held to the dense path at 1e-9 by test_placement_objectives_unchanged."""
    rng = np.random.default_rng(seed)
    m, length = 5, float(rng.uniform(5.0, 400.0))
    inner = np.sort(rng.uniform(0.01, 0.99, (m, n_inner)) * length, axis=1)
    if support == np.inf and n_inner == 0:
        inner = np.full((m, 1), 0.4 * length)  # a clamped bare span has no free dof
    positions = np.concatenate([np.zeros((m, 1)), inner, np.full((m, 1), length)], axis=1)
    if np.any(np.diff(positions, axis=1) < 1e-3):
        return
    nd = min(inner.shape[1], 2)
    nodes = np.tile(np.arange(1, nd + 1), (m, 1))
    blocks = (rng.normal(size=(m, 1, nd, 2, 2)) + 1j * rng.normal(size=(m, 1, nd, 2, 2))) * 1e3
    blocks = blocks + np.swapaxes(blocks, -1, -2)
    omega = 2 * np.pi * rng.uniform(3.0, 150.0, (m, 1))
    mu = (rng.normal(size=(m, 1)) + 1j * rng.normal(size=(m, 1))) * 50.0
    args = (DRAKE, 28000.0, positions, nodes, blocks, omega, support, mu)
    d = resonant_shapes._log_f(resonant_shapes._characteristic(*args, method="dense"))
    for method in ("compiled", "chain"):
        a = resonant_shapes._log_f(resonant_shapes._characteristic(*args, method=method))
        assert np.allclose(a.real, d.real, rtol=0, atol=1e-6)
        assert np.allclose(np.exp(1j * (a.imag - d.imag)), 1.0, atol=1e-6)  # phase mod 2 pi


def _random_366m_layouts(seed, n):
    """The 366 m point-force problem, an evaluator on n random layouts of it, and the rng."""
    from sbopt.problems.design_space import layouts_of
    from sbopt.problems.evaluator import _Evaluator

    p = load_problem(PROBLEMS / "thesis-366m-point-force.toml").problem
    rng = np.random.default_rng(seed)
    designs = [{v.name: (float(rng.uniform(*v.bounds)) if v.kind == "real"
                         else int(rng.integers(v.bounds[0], v.bounds[1] + 1)))
                for v in variables(p)} for _ in range(n)]
    (_, lay), = layouts_of(p, designs)
    return p, _Evaluator(p, lay), rng


@pytest.mark.parametrize("loss,grid", [(0.012, "shared"), (0.2, "per layout")])
def test_grid_pass_equals_the_array_code(loss, grid):
    """The compiled grid pass against the array solution: nodal values, end curvatures and the
    amplitude's lower bound, on a batch of random layouts of the 366 m span, on the problem's
    grid or on random frequencies per layout (as the peak refinement asks). At loss factor 0.2
    the wave from the force dies out along the long segments; the touching point's phase taken
    from that wave's coefficient (then rounding noise) once put the compiled 'lower bound' 11 %
    above the true maximum (layout 12 at 78.5 Hz here): it must stay below the exact amplitude."""
    p, ev, rng = _random_366m_layouts(5, 20)
    omega = 2 * np.pi * (p.frequency_grid_hz()[None, :] if grid == "shared"
                         else np.sort(rng.uniform(3.0, 80.0, (20, 40)), axis=1))
    blocks = ev.blocks(omega)
    c, t = p.span.conductor, p.span.tension_n
    for support in (0.0, np.inf, 3000.0):
        args = (c, t, ev.positions, ev.damper_nodes, blocks, omega, loss,
                [(ev.force_node, 20.0)])
        ref = batch.solve(*args, None, support, method="dense")
        got = batch.solve_grid(*args, support)
        scale = np.abs(ref.nodal).max()
        assert np.abs(got.nodal - ref.nodal).max() <= 1e-12 * scale
        curv = ref.support_curvatures_per_m
        assert np.abs(got.support_curvatures_per_m - curv).max() <= 1e-10 * np.abs(curv).max() \
            + 1e-12 * np.abs(ref.nodal).max()
        amp = ref.antinode_amplitude(False)
        assert np.allclose(got.antinode_amplitude(False), amp, rtol=1e-12, atol=0)
        assert np.all(got.antinode_amplitude(False) <= ref.antinode_amplitude(True)
                      * (1 + 1e-12))
        slopes = ref.support_loop_slopes_rad  # (1e-18 rad where the wave has died out)
        assert np.allclose(got.support_loop_slopes_rad, slopes, rtol=1e-10,
                           atol=1e-10 * slopes.max())
        with pytest.raises(ValueError, match="lower bound"):
            got.antinode_amplitude(True)
        # without the amplitude's search: the same solution, and no amplitude to misread
        bare = batch.solve_grid(*args, support, amplitude=False)
        assert np.array_equal(bare.nodal, got.nodal)
        assert np.array_equal(bare.support_curvatures_per_m, got.support_curvatures_per_m)
        with pytest.raises(ValueError, match="amplitude=False"):
            bare.antinode_amplitude(False)


@pytest.mark.parametrize("support", [0.0, np.inf, 3000.0], ids=["pinned", "clamped", "elastic"])
def test_compiled_self_damping_fixed_point_is_its_fixed_point(support, monkeypatch):
    """The compiled Eq 2.8 fixed point (fixed_point.fixed_point_pass) against its definition:
    solved afresh at the damping ratio the law gives for the amplitude it returned, every point
    reproduces that amplitude and its nodal solution (to 1e-9). Its last step may be the line
    through the last two solves (linear_tol): the same results to 1e-9 as solving every step,
    with fewer solves."""
    import sbopt.physics.kernels.fixed_point as ck

    p, ev, _ = _random_366m_layouts(13, 10)
    law, c, t = ThesisSelfDamping(), p.span.conductor, p.span.tension_n
    p = dataclasses.replace(p, excitation=dataclasses.replace(p.excitation, damping=law))
    f = p.frequency_grid_hz()[None, :]
    blocks = ev.blocks(2 * np.pi * f)
    loads = [(ev.force_node, 370.9)]
    zeta0 = law.damping_ratio(f, np.full(f.shape, 0.1), t)
    passes, solves = ck.fixed_point_pass, {}

    def counted(*args, linear_tol=1e-10, **kwargs):
        out = passes(*args, linear_tol=linear_tol, **kwargs)
        solves[linear_tol] = out["iterations"].mean()
        return out

    runs = {}
    for lin in (0.0, 1e-10):
        monkeypatch.setattr(ck, "fixed_point_pass",
                            lambda *a, lin=lin, **k: counted(*a, linear_tol=lin, **k))
        runs[lin] = batch.solve_grid_fixed_point(c, t, ev.positions, ev.damper_nodes, blocks, f,
                                                 law, zeta0, loads, support)
    sol, amp = runs[1e-10]
    zeta = law.damping_ratio(f, 2 * amp / c.diameter_m, t)
    again = batch.solve_grid(c, t, ev.positions, ev.damper_nodes, blocks, 2 * np.pi * f,
                             2 * zeta, loads, support)
    np.testing.assert_allclose(again.antinode_amplitude(False), amp, rtol=1e-9, atol=0)
    assert np.abs(again.nodal - sol.nodal).max() <= 1e-9 * np.abs(sol.nodal).max()
    np.testing.assert_allclose(runs[0.0][1], amp, rtol=1e-9, atol=0)
    assert solves[1e-10] < 0.9 * solves[0.0]


@pytest.mark.parametrize("support", [0.0, np.inf, 3000.0], ids=["pinned", "clamped", "elastic"])
def test_compiled_exact_self_damping_fixed_point(support, monkeypatch):
    """The compiled Eq 2.8 fixed point on the exact antinode amplitude (the peak refinement's,
    fixed_point.fixed_point_exact_pass) against the secant iteration of the evaluator on the
    array code's solve and exact search (evaluator._damping_fixed_point): amplitude, nodal
    solution and damping ratio to 1e-8, at random per-layout frequencies over the band of
    the 366 m span. The compiled pass iterates on the polished touching points and certifies
    by one exact search; off resonance the largest |w| is often elsewhere and the exact search
    takes over, as it must for some points here."""
    import sbopt.physics.kernels.fixed_point as ck
    from sbopt.problems.evaluator import _damping_fixed_point

    p, ev, rng = _random_366m_layouts(17, 12)
    law, c, t = ThesisSelfDamping(), p.span.conductor, p.span.tension_n
    lo, hi = p.band_hz()
    f = np.sort(rng.uniform(lo, hi, (12, 30)), axis=1)
    f[:, :3] = p.frequency_grid_hz()[[40, 200, 400]]  # and a few shared ones
    omega = 2 * np.pi * f
    blocks = ev.blocks(omega)
    loads = [(ev.force_node, 370.9)]
    zeta0 = law.damping_ratio(f, np.full(f.shape, 0.1), t)
    passes, exact_solves = ck.fixed_point_exact_pass, []

    def counted(*args, **kwargs):
        out = passes(*args, **kwargs)
        exact_solves.append(out["exact_solves"])
        return out

    monkeypatch.setattr(ck, "fixed_point_exact_pass", counted)
    sol, amp = batch.solve_grid_fixed_point(c, t, ev.positions, ev.damper_nodes, blocks, f, law,
                                            zeta0, loads, support, tol=1e-10, exact=True)

    def solve_at(z, use_exact=True, columns=None):
        return batch.solve(c, t, ev.positions, ev.damper_nodes, blocks, omega, 2 * z, loads,
                           None, support)

    ref, ref_amp = _damping_fixed_point(solve_at, law, f, zeta0, c.diameter_m, t, True)
    np.testing.assert_allclose(amp, ref_amp, rtol=1e-8, atol=0)
    np.testing.assert_allclose(sol.antinode_amplitude(True), ref.antinode_amplitude(True),
                               rtol=1e-8, atol=0)
    assert np.abs(sol.nodal - ref.nodal).max() <= 1e-8 * np.abs(ref.nodal).max()
    np.testing.assert_allclose(sol.ei.imag / sol.ei.real, ref.ei.imag / ref.ei.real, rtol=1e-8)
    np.testing.assert_allclose(sol.support_loop_slopes_rad, ref.support_loop_slopes_rad,
                               rtol=1e-8, atol=1e-12 * ref.support_loop_slopes_rad.max())
    n = exact_solves[0]
    assert np.all(n >= 1) and 0.02 < np.mean(n > 1) < 0.9


@pytest.mark.parametrize("loss", [1e-4, 0.012, 0.2])
def test_grid_pass_exact_amplitude_equals_the_array_search(loss):
    """The grid pass's exact antinode amplitude (the peak refinement's, compiled) against the
    array code's span_max_abs on the same solution, to 1e-10, in the columns asked for; the
    others keep the lower bound, and a solution asked for other columns refuses to answer."""
    p, ev, rng = _random_366m_layouts(9, 16)
    omega = 2 * np.pi * np.sort(rng.uniform(3.0, 150.0, (16, 24)), axis=1)
    blocks = ev.blocks(omega)
    c, t = p.span.conductor, p.span.tension_n
    cols = np.sort(rng.choice(24, 10, replace=False))
    for support in (0.0, np.inf, 3000.0):
        args = (c, t, ev.positions, ev.damper_nodes, blocks, omega, loss,
                [(ev.force_node, 20.0)])
        ref = batch.solve(*args, None, support)
        got = batch.solve_grid(*args, support, exact=True)
        np.testing.assert_allclose(got.antinode_amplitude(True), ref.antinode_amplitude(True),
                                   rtol=1e-10, atol=0)
        part = batch.solve_grid(*args, support, exact=True, exact_columns=cols)
        amp = part.antinode_amplitude(True, cols)
        np.testing.assert_allclose(amp, ref.antinode_amplitude(True, cols), rtol=1e-10, atol=0)
        rest = np.setdiff1d(np.arange(24), cols)
        np.testing.assert_allclose(amp[:, rest], ref.antinode_amplitude(False)[:, rest],
                                   rtol=1e-12, atol=0)
        with pytest.raises(ValueError, match="other columns"):
            part.antinode_amplitude(True)
        with pytest.raises(ValueError, match="other columns"):
            got.antinode_amplitude(False)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), offset=st.sampled_from([0.0, 0.3]))
def test_compiled_segment_search_equals_the_array_search(seed, offset):
    """One segment's compiled exact maximum (antinode_search._exact_segment: the whole segment
    when short, else both end regions and, unless the convex bounds certify it, the middle)
    against the array code's _exact_max_abs, on segments from a fraction of a loop to 2 km,
    light to heavy damping, with and without a constant offset (which makes the middle need
    sampling)."""
    from sbopt.physics.span_model import beam
    from sbopt.physics.kernels.antinode_search import _exact_segment, _search_work

    rng = np.random.default_rng(seed)
    n = 12
    length = np.exp(rng.uniform(np.log(0.2), np.log(2000.0), n))
    eta = np.exp(rng.uniform(np.log(1e-4), np.log(0.3), n))
    a, b = beam.wavenumbers(2 * np.pi * rng.uniform(3.0, 150.0, n), 28000.0 * (1 + 1j * eta),
                            1602.0 * (1 + 1j * eta), 1.628)
    d = rng.normal(size=(n, 4)) + 1j * rng.normal(size=(n, 4))
    d[:, 1::2] *= a.real[:, None]
    c, shift, a_s, b_s, a_a, b_a = beam._coefficients(length, a, b, d)
    off = np.full(n, offset + 0j)
    ref = beam._exact_max_abs(c, shift, a, b, (a_s, b_s, a_a, b_a), off)
    work = _search_work(128, beam._STARTS)
    got = [_exact_segment(a[i], b[i], c[i], shift[i], a_s[i], b_s[i], a_a[i], b_a[i], off[i],
                          work, beam._STARTS, beam._NEWTON_STEPS, beam._BL_POINTS,
                          beam._CERTIFY_RTOL) for i in range(n)]
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_der=st.sampled_from([1, 2, 3]))
def test_compiled_field_points_equal_the_array_formula(seed, n_der):
    """The exact amplitude search's field evaluation, compiled, against the array formula,
    on segments up to 10 km (where both boundary-layer exponentials underflow inside and the
    circular part's scaling shift can pass 300)."""
    from sbopt.physics.span_model.beam import _field_xi, _field_xi_array

    rng = np.random.default_rng(seed)
    n, k = 6, 9
    omega = 2 * np.pi * rng.uniform(3.0, 150.0, n)
    alpha, beta, _ = batch.conductor_wavenumbers(DRAKE, 28000.0, omega, rng.uniform(0, 0.2))
    c = np.exp(rng.uniform(np.log(0.1), np.log(5000.0), n))
    shift = np.abs(np.imag(alpha) * c)
    coef = [rng.normal(size=n) + 1j * rng.normal(size=n) for _ in range(4)]
    xi = rng.uniform(-1.0, 1.0, (n, k)) * c[:, None]
    offset = rng.normal(size=n) * 0.1 + 0j
    ders = tuple(range(n_der))
    got = _field_xi(alpha, beta, c, shift, *coef, xi, offset, ders)
    ref = _field_xi_array(alpha, beta, c, shift, *coef, xi, offset, ders)
    for g, r in zip(got, ref):
        assert np.allclose(g, r, rtol=1e-12, atol=1e-12 * np.abs(r).max())


@pytest.mark.parametrize("shifted", [False, True])
def test_compiled_wavenumbers_equal_the_array_code(shifted, monkeypatch):
    """conductor_wavenumbers element by element (compiled) against beam.wavenumbers on whole
    arrays, with loss factors and a complex mass shift, broadcast shapes kept."""
    rng = np.random.default_rng(5)
    omega = 2 * np.pi * rng.uniform(0.5, 200.0, (6, 40))
    eta = rng.uniform(0.0, 0.1, (1, 40))
    mu = (rng.normal(size=(6, 40)) + 1j * rng.uniform(0, 1, (6, 40))) * 0.1 * 1.6 * omega**2 \
        if shifted else None
    fast = batch.conductor_wavenumbers(DRAKE, 28000.0, omega, eta, mu)
    monkeypatch.setattr(batch, "_COMPILED_WAVENUMBERS", False)
    ref = batch.conductor_wavenumbers(DRAKE, 28000.0, omega, eta, mu)
    for a, b in zip(fast, ref):
        assert a.shape == b.shape == omega.shape
        assert np.allclose(a, b, rtol=1e-14, atol=0)
