"""Sine, cosine, the complex exponential and atan2 for the compiled kernels (the other modules
of :mod:`sbopt.physics.kernels`), inlined where they are called, the complex reciprocal and
the complex magnitude.

numba calls the C library for ``math.sin``, ``math.cos``, ``cmath.exp`` and ``math.atan2``:
about 22-25 ns each on the machines we measure, a large share of a grid point's cost.
:func:`sincos` is fdlibm's
algorithm (Sun Microsystems, 1993; the ``__kernel_sin`` and ``__kernel_cos`` minimax
polynomials on [-pi/4, pi/4], the same coefficients as the C libraries derived from it) after
a three-part Cody-Waite reduction by pi/2: both values in a few nanoseconds, within 1 ulp of
the C library's (tests/physics/kernels/test_kernel_math.py checks 2 ulp absolute over the range).
The reduction is exact for ``|x| < 2**20 pi/2``; beyond ``1e5`` rad (and for NaN and
infinity) both call the C library. :func:`atan2` is fdlibm's ``atan`` (s_atan.c: the
reduction to |t| < 7/16 by atan(1/2) and atan(1), its 11-term polynomial) on
``min(|x|, |y|) / max(|x|, |y|)``, then the octant; the C library's for zeros, NaN and
infinity. :func:`csqrt` is the principal complex square root. :func:`recip` is ``1 / z`` in
real arithmetic (one division, ``conj(z) / |z|^2``, where ``|z|^2`` is far from overflow and
underflow, else scaled by ``|Re z| + |Im z|`` first; within 3 ulp), without the exception
numba's complex division raises at zero. None of them
has an exception path (numba's complex division, cmath.sqrt and cmath.exp have one): an
exception path in a kernel keeps numba from pruning the reference counting of its arrays,
two atomic operations per array and call.
"""

from __future__ import annotations

import math

from numba import njit

_FAST = {"contract", "arcp"}
"""numba's fastmath flags for every kernel: fused multiply-adds and division by a reciprocal
only (a last-bit change; no assumption about NaN, infinity or the sign of zero, which the
branch cuts of the complex square roots and the convergence tests rely on)."""
_NUMPY = "numpy"
"""numba's error model for every kernel: a division by zero gives inf or NaN (which the
callers' finiteness checks report) instead of raising. With no exception path in a kernel
(complex divisions go through :func:`recip`) numba can prune the reference counting of the
arrays its helpers take, two atomic operations per array and call."""

_TWO_OVER_PI = 6.36619772367581382433e-01
# pi/2 in three parts (fdlibm e_rem_pio2.c: pio2_1, pio2_2, pio2_3; 33 bits each, so n * part
# is exact for |n| < 2**20)
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
# fdlibm k_sin.c, k_cos.c
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11

# fdlibm s_atan.c: atan(0.5), atan(1) as hi + lo, and the polynomial's coefficients
_ATAN_HALF_HI, _ATAN_HALF_LO = 4.63647609000806093515e-01, 2.26987774529616870924e-17
_ATAN_ONE_HI, _ATAN_ONE_LO = 7.85398163397448278999e-01, 3.06161699786838301793e-17
_PI_2_HI, _PI_2_LO = 1.57079632679489655800e00, 6.12323399573676603587e-17
_PI_HI, _PI_LO = 3.1415926535897931160e00, 1.2246467991473531772e-16
_AT0, _AT1, _AT2 = 3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01
_AT3, _AT4, _AT5 = -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02
_AT6, _AT7, _AT8 = 6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02
_AT9, _AT10 = -3.65315727442169155270e-02, 1.62858201153657823623e-02

_LIMIT = 1e5
"""rad: beyond it (and for NaN, infinity) the C library's sin and cos."""

__all__ = ["sincos", "cexp", "csqrt", "atan2", "recip"]


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def sincos(x):
    """(sin x, cos x) of x (rad)."""
    if not abs(x) < _LIMIT:
        return math.sin(x), math.cos(x)
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    q = int(n) & 3
    sn = c if q & 1 else s
    cs = s if q & 1 else c
    if q & 2:
        sn = -sn
    if (q + 1) & 2:
        cs = -cs
    return sn, cs


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def cexp(z):
    """exp(z) of a complex z: exp(Re z) (cos Im z + i sin Im z) (where exp(Re z) overflows,
    inf or NaN parts: the kernels' exponents are never that large)."""
    m = math.exp(z.real)
    sn, cs = sincos(z.imag)
    return complex(m * cs, m * sn)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def csqrt(z):
    """The principal square root of a complex z (as ``cmath.sqrt``, the same branch cut:
    the sign of a zero imaginary part picks the side), within 2 ulp where ``|z|^2`` is
    finite; numba's calls the C library's hypot and can raise."""
    x, y = z.real, z.imag
    if x == 0.0 and y == 0.0:
        return complex(0.0, y)
    t = math.sqrt(0.5 * (abs(x) + math.sqrt(x * x + y * y)))
    if x >= 0.0:
        return complex(t, y / (2.0 * t))
    return complex(abs(y) / (2.0 * t), math.copysign(t, y))


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def atan2(y, x):
    """The angle (rad, in [-pi, pi]) of the point (x, y), as ``math.atan2``."""
    ax, ay = abs(x), abs(y)
    big, small = (ay, ax) if ay > ax else (ax, ay)
    if not (big > 0.0 and big < math.inf and small < math.inf):
        return math.atan2(y, x)
    t = small / big
    if t < 0.4375:
        hi = lo = 0.0
    elif t < 0.6875:
        hi, lo = _ATAN_HALF_HI, _ATAN_HALF_LO
        t = (2.0 * t - 1.0) / (2.0 + t)
    else:
        hi, lo = _ATAN_ONE_HI, _ATAN_ONE_LO
        t = (t - 1.0) / (t + 1.0)
    z = t * t
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    a = hi - ((t * (s1 + s2) - lo) - t)  # atan(small / big), in [0, pi / 4]
    if ay > ax:
        a = _PI_2_HI - (a - _PI_2_LO)
    if x < 0.0:
        a = _PI_HI - (a - _PI_LO)
    return -a if y < 0.0 or (y == 0.0 and math.copysign(1.0, y) < 0.0) else a


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def recip(z):
    """1 / z of a complex z (inf or NaN at 0, no exception). One division, conj(z) / |z|^2,
    where |z|^2 is far from overflow and underflow (the kernels' every case: a division's
    latency was a quarter of a grid point's solve with two); else scaled first."""
    s = z.real * z.real + z.imag * z.imag
    if 1e-290 < s < 1e290:
        d = 1.0 / s
        return complex(z.real * d, -z.imag * d)
    size = abs(z.real) + abs(z.imag)
    inv = 1.0 / size
    a, b = z.real * inv, z.imag * inv
    d = inv / (a * a + b * b)
    return complex(a * d, -b * d)


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _abs2(z):
    return z.real * z.real + z.imag * z.imag


@njit(cache=True, inline="always", fastmath=_FAST, error_model=_NUMPY)
def _cabs(z):
    """|z| as sqrt(Re^2 + Im^2): the C library's hypot (numba's abs) costs several times more,
    and no magnitude here comes near overflow."""
    return math.sqrt(_abs2(z))
