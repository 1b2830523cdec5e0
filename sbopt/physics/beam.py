"""Exact dynamic stiffness of a uniform Euler-Bernoulli beam under axial tension.

The field equation is ``EI w'''' - T w'' - m omega^2 w = 0`` (time factor ``exp(i omega t)``).
Its solution on a segment of length ``l`` is written about the segment centre,
``xi = x - l/2``, as a symmetric part ``A cos(alpha xi) + B cosh(beta xi)/cosh(beta l/2)`` and an
antisymmetric part ``A sin(alpha xi) + B sinh(beta xi)/cosh(beta l/2)``.  The hyperbolic terms
are evaluated through ``exp(-beta (l/2 - |xi|))`` and the circular terms are scaled by
``exp(-|Im(alpha) l/2|)``, so nothing overflows for any span length or frequency (the global
sinh/cosh basis of the thesis overflows once ``beta L > 710``; physics notes section 3).

Nodal degrees of freedom of a segment are ``[w(0), w'(0), w(l), w'(l)]`` (m, rad) and the
generalised nodal forces ``[Q_w(0), Q_theta(0), Q_w(l), Q_theta(l)]`` (N, N m) are the forces and
moments the nodes exert on the segment, so ``Q = K d`` with ``K`` symmetric.

Damping enters as complex ``T`` and ``EI`` (loss factor): ``T (1 + i eta)``, ``EI (1 + i eta)``.
All functions broadcast over leading dimensions (frequencies, segments).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "wavenumbers",
    "segment_stiffness",
    "segment_field",
    "clamped_clamped_count",
]


def wavenumbers(omega, tension, bending_stiffness, mass_per_length):
    """Wavenumbers ``(alpha, beta)`` in 1/m of a tensioned beam.

    omega: circular frequency, rad/s (> 0). tension: N (may be complex, may be 0).
    bending_stiffness: N m^2 (may be complex). mass_per_length: kg/m.
    ``alpha^2 = 2 m omega^2 / (T + sqrt(T^2 + 4 EI m omega^2))`` avoids cancellation
    (physics notes section 3); ``beta^2 = alpha^2 + T/EI``.
    """
    omega = np.asarray(omega)
    t = np.asarray(tension, dtype=complex)
    ei = np.asarray(bending_stiffness, dtype=complex)
    m_w2 = mass_per_length * omega**2
    alpha2 = 2.0 * m_w2 / (t + np.sqrt(t * t + 4.0 * ei * m_w2))
    beta2 = alpha2 + t / ei
    return np.sqrt(alpha2), np.sqrt(beta2)


def _scaled_trig(z, shift):
    """``(sin z, cos z) * exp(-shift)`` for complex z with ``|Im z| <= shift``."""
    e1 = np.exp(1j * z - shift)
    e2 = np.exp(-1j * z - shift)
    return (e1 - e2) / 2j, (e1 + e2) / 2.0


def _half_quantities(length, alpha, beta):
    c = 0.5 * np.asarray(length)
    z = alpha * c
    shift = np.abs(z.imag)
    s_hat, c_hat = _scaled_trig(z, shift)
    e = np.exp(-2.0 * beta * c)
    t = (1.0 - e) / (1.0 + e)  # tanh(beta c)
    ds = beta * t * c_hat + alpha * s_hat  # symmetric clamped-clamped function (scaled)
    da = beta * s_hat - alpha * t * c_hat  # antisymmetric clamped-clamped function (scaled)
    return c, shift, s_hat, c_hat, t, ds, da


def segment_stiffness(length, alpha, beta, bending_stiffness):
    """Exact 4x4 dynamic stiffness of a segment, shape ``(..., 4, 4)``.

    length: m. alpha, beta: wavenumbers from :func:`wavenumbers`, 1/m.
    bending_stiffness: N m^2 (complex when damped; the tension enters through alpha, beta).
    """
    ei = np.asarray(bending_stiffness, dtype=complex)
    _, _, s, co, t, ds, da = _half_quantities(length, alpha, beta)
    ab = alpha * beta
    a2, b2 = alpha * alpha, beta * beta
    # symmetric half-stiffness, relates (w, w') at the +c end to (Q_w, Q_theta) there
    ss00 = -ei * ab * t * s * (a2 + b2) / ds
    ss01 = ei * ab * (beta * s - alpha * t * co) / ds
    ss11 = ei * co * (a2 + b2) / ds
    # antisymmetric half-stiffness
    sa00 = ei * ab * co * (a2 + b2) / da
    sa01 = -ei * ab * (beta * t * co + alpha * s) / da
    sa11 = ei * t * s * (a2 + b2) / da
    shape = np.broadcast(ss00, sa00).shape
    k = np.empty(shape + (4, 4), dtype=complex)
    # K = 1/2 [[Rs Ss Rs + Ra Sa Ra, Rs Ss + Ra Sa], [Ss Rs + Sa Ra, Ss + Sa]],
    # Rs = diag(1, -1), Ra = diag(-1, 1)
    k[..., 0, 0] = 0.5 * (ss00 + sa00)
    k[..., 0, 1] = 0.5 * (-ss01 - sa01)
    k[..., 1, 1] = 0.5 * (ss11 + sa11)
    k[..., 0, 2] = 0.5 * (ss00 - sa00)
    k[..., 0, 3] = 0.5 * (ss01 - sa01)
    k[..., 1, 2] = 0.5 * (-ss01 + sa01)
    k[..., 1, 3] = 0.5 * (-ss11 + sa11)
    k[..., 2, 2] = 0.5 * (ss00 + sa00)
    k[..., 2, 3] = 0.5 * (ss01 + sa01)
    k[..., 3, 3] = 0.5 * (ss11 + sa11)
    for i, j in ((1, 0), (2, 0), (3, 0), (2, 1), (3, 1), (3, 2)):
        k[..., i, j] = k[..., j, i]
    return k


def segment_field(length, alpha, beta, dofs, x, derivatives=(0,)):
    """Displacement field and its x-derivatives inside a segment.

    length: m. alpha, beta: 1/m, shape ``S``. dofs: ``(..., 4)`` nodal ``[w0, w0', wl, wl']``
    broadcastable with ``S``. x: positions from the segment start, m, shape ``(P,)`` with
    ``0 <= x <= length``. Returns a list with one array ``S + (P,)`` per requested derivative
    order (0..3), in m, rad, 1/m, 1/m^2 per unit of the nodal amplitudes.
    """
    c, shift, s, co, t, ds, da = _half_quantities(length, alpha, beta)
    dofs = np.asarray(dofs)
    w1, r1, w2, r2 = dofs[..., 0], dofs[..., 1], dofs[..., 2], dofs[..., 3]
    ws, rs = 0.5 * (w1 + w2), 0.5 * (r2 - r1)
    wa, ra = 0.5 * (w2 - w1), 0.5 * (r1 + r2)
    a_s = (beta * t * ws - rs) / ds  # times cos(alpha xi) exp(-shift)
    b_s = (alpha * s * ws + co * rs) / ds  # times cosh(beta xi)/cosh(beta c)
    a_a = (beta * wa - t * ra) / da  # times sin(alpha xi) exp(-shift)
    b_a = (s * ra - alpha * co * wa) / da  # times sinh(beta xi)/cosh(beta c)

    ex = lambda a: a[..., None]  # noqa: E731
    xi = np.asarray(x, dtype=float) - ex(np.asarray(c))
    sx, cx = _scaled_trig(ex(alpha) * xi, ex(shift))
    den = 1.0 + np.exp(-2.0 * ex(beta) * ex(np.asarray(c)))
    ep = np.exp(ex(beta) * (xi - ex(np.asarray(c)))) / den
    em = np.exp(-ex(beta) * (xi + ex(np.asarray(c)))) / den
    ch, sh = ep + em, ep - em
    al, be = ex(alpha), ex(beta)
    out = []
    for order in derivatives:
        # d^n/dxi^n of cos, sin, cosh, sinh
        trig_c = (cx, -al * sx, -al**2 * cx, al**3 * sx)[order]
        trig_s = (sx, al * cx, -al**2 * sx, -al**3 * cx)[order]
        hyp_c = (ch, be * sh, be**2 * ch, be**3 * sh)[order]
        hyp_s = (sh, be * ch, be**2 * sh, be**3 * ch)[order]
        out.append(ex(a_s) * trig_c + ex(b_s) * hyp_c + ex(a_a) * trig_s + ex(b_a) * hyp_s)
    return out


def clamped_clamped_count(length, alpha, beta):
    """Number of natural frequencies below omega of the segment with both ends clamped.

    Real (undamped) wavenumbers only. This is the ``J0`` term of the Wittrick-Williams count:
    the clamped-clamped roots interlace with the pinned-pinned ones (``alpha l = j pi``) so that
    exactly one lies in each interval ``j pi < alpha l < (j + 1) pi`` for ``j >= 1``, giving
    ``J0 = i - (1 - (-1)^i sgn(Delta)) / 2`` with ``i = floor(alpha l / pi)`` and ``Delta`` the
    clamped-clamped determinant (the product of the symmetric and antisymmetric functions).
    """
    alpha = np.real(alpha)
    _, _, _, _, _, ds, da = _half_quantities(length, alpha + 0j, np.real(beta) + 0j)
    i = np.floor(alpha * np.asarray(length) / np.pi).astype(np.int64)
    sgn = np.sign(np.real(ds) * np.real(da))
    parity = np.where(i % 2 == 0, 1.0, -1.0)
    return (i - (1.0 - parity * sgn) / 2.0).astype(np.int64)


def segment_envelope(length, alpha, beta, dofs):
    """Standing-wave amplitude (m) of the circular part of a segment's field.

    The largest ``max_phi |p cos(phi) + q sin(phi)|`` of the local sinusoid, sampled at the
    segment's ends and centre (with damping the amplitude varies along the segment). This is
    the free-loop antinode amplitude ``y_max`` (zero-to-peak) used by the industry's
    ``f y_max`` strain relation and amplitude objectives; boundary-layer terms are excluded.
    dofs: ``(..., 4)`` nodal amplitudes; returns ``(...)``.
    """
    c, shift, s, co, t, ds, da = _half_quantities(length, alpha, beta)
    dofs = np.asarray(dofs)
    w1, r1, w2, r2 = dofs[..., 0], dofs[..., 1], dofs[..., 2], dofs[..., 3]
    ws, rs = 0.5 * (w1 + w2), 0.5 * (r2 - r1)
    wa, ra = 0.5 * (w2 - w1), 0.5 * (r1 + r2)
    a_s = (beta * t * ws - rs) / ds
    a_a = (beta * wa - t * ra) / da
    best = np.zeros(np.broadcast(a_s, a_a).shape)
    for frac in (-1.0, 0.0, 1.0):
        sx, cx = _scaled_trig(alpha * c * frac, shift)
        p = a_s * cx + a_a * sx
        q = -a_s * sx + a_a * cx
        env = np.sqrt(0.5 * (np.abs(p) ** 2 + np.abs(q) ** 2 + np.abs(p * p + q * q)))
        best = np.maximum(best, env)
    return best


def segment_integral(length, alpha, beta, dofs):
    """Integral of the homogeneous field over the segment, ``int_0^l w dx`` (m^2 per unit dofs).

    Only the symmetric part contributes: ``2 A sin(alpha c)/alpha + 2 B tanh(beta c)/beta``.
    """
    c, shift, s, co, t, ds, da = _half_quantities(length, alpha, beta)
    dofs = np.asarray(dofs)
    w1, r1, w2, r2 = dofs[..., 0], dofs[..., 1], dofs[..., 2], dofs[..., 3]
    ws, rs = 0.5 * (w1 + w2), 0.5 * (r2 - r1)
    a_s = (beta * t * ws - rs) / ds
    b_s = (alpha * s * ws + co * rs) / ds
    return 2.0 * a_s * s / alpha + 2.0 * b_s * t / beta
