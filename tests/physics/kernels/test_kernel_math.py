"""The compiled kernels' sine, cosine, exp, sqrt, atan2 and reciprocal
(sbopt.physics.kernels.kernel_math) against the C library's (Python's math and cmath), to a few ulp,
over the ranges the kernels use and beyond: the kernels' results are held to the array code
at 1e-9 by tests/physics/span_model/test_batch.py, these hold the functions themselves."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from numba import njit

from sbopt.physics.kernels.kernel_math import atan2, cexp, csqrt, recip, sincos

EPS = np.finfo(float).eps


@njit(cache=False, error_model="numpy")  # as the kernels (the inlined code takes it)
def _run(kind, a, b, out):
    for i in range(a.size):
        if kind == 0:
            s, c = sincos(a[i])
            out[i] = complex(s, c)
        elif kind == 1:
            out[i] = cexp(complex(a[i], b[i]))
        elif kind == 2:
            out[i] = csqrt(complex(a[i], b[i]))
        elif kind == 3:
            out[i] = atan2(a[i], b[i])
        else:
            out[i] = recip(complex(a[i], b[i]))


def _eval(kind, a, b=None):
    a = np.ascontiguousarray(a, dtype=float)
    b = np.zeros_like(a) if b is None else np.ascontiguousarray(b, dtype=float)
    out = np.empty(a.size, complex)
    _run(kind, a, b, out)
    return out


def _signed_magnitudes(rng, n, lo, hi):
    return rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(lo, hi, n)


@pytest.mark.parametrize("lo, hi", [(-12, 0), (0, 3), (3, 5.5)])
def test_sincos_within_two_ulp_of_the_c_library(lo, hi):
    """Up to 3e5 rad: the three-part reduction is exact there; beyond 1e5 rad it is the C
    library's own."""
    x = _signed_magnitudes(np.random.default_rng(1), 20000, lo, hi)
    got = _eval(0, x)
    sin = np.array([math.sin(v) for v in x])
    cos = np.array([math.cos(v) for v in x])
    assert np.all(np.abs(got.real - sin) <= 2 * EPS * np.maximum(np.abs(sin), 0.5))
    assert np.all(np.abs(got.imag - cos) <= 2 * EPS * np.maximum(np.abs(cos), 0.5))
    # the quadrant boundaries (the sign of sin(-0.0) is not kept: no kernel depends on it)
    edges = _eval(0, [0.0, -0.0, math.pi / 2, math.pi, -math.pi / 2])
    assert edges[0] == complex(0.0, 1.0) and edges[1] == complex(0.0, 1.0)
    assert abs(edges[2] - complex(1.0, math.cos(math.pi / 2))) < 2 * EPS
    assert abs(edges[3] - complex(math.sin(math.pi), -1.0)) < 2 * EPS
    nan = _eval(0, [math.nan, math.inf])
    assert np.all(np.isnan(nan.real)) and np.all(np.isnan(nan.imag))


def test_cexp_within_a_few_ulp_of_cmath():
    rng = np.random.default_rng(2)
    re = rng.uniform(-700.0, 700.0, 20000)
    im = _signed_magnitudes(rng, 20000, -8, 4)
    got = _eval(1, re, im)
    want = np.array([cmath.exp(complex(a, b)) for a, b in zip(re, im)])
    assert np.all(np.abs(got - want) <= 4 * EPS * np.abs(want))
    assert _eval(1, [-800.0], [1.0])[0] == 0j  # underflow to zero, as cmath


def test_csqrt_within_two_ulp_of_cmath_and_on_the_same_branch():
    rng = np.random.default_rng(3)
    re = _signed_magnitudes(rng, 20000, -10, 10)
    im = _signed_magnitudes(rng, 20000, -10, 10)
    re[:2000] = 0.0
    im[2000:4000] = rng.choice([0.0, -0.0], 2000)
    got = _eval(2, re, im)
    want = np.array([cmath.sqrt(complex(a, b)) for a, b in zip(re, im)])
    assert np.all(np.abs(got - want) <= 2 * EPS * np.abs(want))
    # the cut along the negative real axis: the sign of a zero imaginary part picks the side
    cut = _eval(2, [-4.0, -4.0], [0.0, -0.0])
    assert cut[0] == 2j and cut[1] == -2j
    assert _eval(2, [0.0], [0.0])[0] == 0j


def test_atan2_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(4)
    y = _signed_magnitudes(rng, 40000, -8, 8)
    x = _signed_magnitudes(rng, 40000, -8, 8)
    x[:100], y[100:200], x[200:210], y[210:220] = 0.0, 0.0, -0.0, -0.0
    got = _eval(3, y, x).real
    want = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    assert np.all(np.abs(got - want) <= EPS * np.maximum(np.abs(want), 1e-300) + 1e-300)
    assert np.array_equal(np.signbit(got), np.signbit(want))  # -0.0 and -pi where y = -0.0
    special = [(math.inf, 1.0), (1.0, math.inf), (math.nan, 1.0), (0.0, 0.0)]
    got = _eval(3, [a for a, _ in special], [b for _, b in special]).real
    want = [math.atan2(a, b) for a, b in special]
    assert got[0] == want[0] and got[1] == want[1] and math.isnan(got[2]) and got[3] == want[3]


def test_recip_within_three_ulp_and_without_an_exception_at_zero():
    rng = np.random.default_rng(5)
    re = _signed_magnitudes(rng, 20000, -100, 100)
    im = _signed_magnitudes(rng, 20000, -100, 100)
    got = _eval(4, re, im)
    want = np.array([1.0 / complex(a, b) for a, b in zip(re, im)])
    assert np.all(np.abs(got - want) <= 3 * EPS * np.abs(want))
    zero = _eval(4, [0.0], [0.0])[0]
    assert not np.isfinite(zero)
    # both sides of the one-division path's range (|z|^2 in 1e-290 .. 1e290) and far beyond
    for lo, hi in [(140, 150), (-150, -140), (280, 304), (-307, -280)]:
        re = _signed_magnitudes(rng, 2000, lo, hi)
        im = re * _signed_magnitudes(rng, 2000, -3, 3)
        got = _eval(4, re, im)
        want = np.array([1.0 / complex(a, b) for a, b in zip(re, im)])
        # (beyond 1e290 the reciprocal's parts reach subnormal numbers: a few of their ulp)
        assert np.all(np.abs(got - want) <= 3 * EPS * np.abs(want) + 1e-320), (lo, hi)


@pytest.mark.parametrize("module", ["chain_point", "grid_pass", "chain_roots", "antinode_search", "fixed_point",
                                    "balance_kernel", "damper_kernel"])
def test_inlined_sources_are_recorded_so_the_disk_cache_cannot_go_stale(module):
    """numba's cache knows a kernel file's own time stamp only: each kernel file records the
    hashes of the files it inlines, so a change there must change it too."""
    import hashlib
    import importlib
    from pathlib import Path

    mod = importlib.import_module(f"sbopt.physics.kernels.{module}")
    folder = Path(mod.__file__).parent
    for name, recorded in mod._INLINED_SOURCES.items():
        text = (folder / name).read_bytes().replace(b"\r\n", b"\n")  # (a Windows checkout)
        actual = hashlib.sha256(text).hexdigest()[:16]
        assert actual == recorded, (f"{name} changed: set _INLINED_SOURCES[{name!r}] in "
                                    f"{module}.py to {actual!r}")
