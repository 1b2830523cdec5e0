"""Exact dynamic stiffness of a uniform Euler-Bernoulli beam under axial tension.

The field equation is ``EI w'''' - T w'' - m omega^2 w = 0`` (time factor ``exp(i omega t)``).
Its solution on a segment of length ``l`` is written about the segment centre,
``xi = x - l/2``, as a symmetric part ``A cos(alpha xi) + B cosh(beta xi)/cosh(beta l/2)`` and an
antisymmetric part ``A sin(alpha xi) + B sinh(beta xi)/cosh(beta l/2)``.  The hyperbolic terms
are evaluated through ``exp(-beta (l/2 - |xi|))`` and the circular terms are scaled by
``exp(-|Im(alpha) l/2|)``, so nothing overflows for any span length or frequency (the global
sinh/cosh basis of the thesis overflows once ``beta L > 710``).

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
    "segment_max_abs",
    "segment_integral",
    "segment_square_integral",
]


def wavenumbers(omega, tension, bending_stiffness, mass_per_length):
    """Wavenumbers ``(alpha, beta)`` in 1/m of a tensioned beam.

    omega: circular frequency, rad/s (> 0). tension: N (may be complex, may be 0).
    bending_stiffness: N m^2 (may be complex). mass_per_length: kg/m.
    ``alpha^2 = 2 m omega^2 / (T + sqrt(T^2 + 4 EI m omega^2))`` avoids cancellation;
    ``beta^2 = alpha^2 + T/EI``.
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
    return stiffness_from_half(alpha, beta, bending_stiffness,
                               _half_quantities(length, alpha, beta))


def stiffness_from_half(alpha, beta, bending_stiffness, half, distinct=False):
    """:func:`segment_stiffness` from the segment's precomputed ``_half_quantities``.

    distinct: return only the six distinct entries ``(d00, p01, d11, o00, m01, o11)``, each a
    contiguous array (for whole-array elimination,
    :func:`sbopt.physics.span_model.batch.chain_solve`): ``K = [[d00, -p01, o00, m01], [-p01, d11,
    -m01, o11], [o00, -m01, d00, p01], [m01, o11, p01, d11]]`` (:func:`full_from_distinct`).
    """
    ei = np.asarray(bending_stiffness, dtype=complex)
    _, _, s, co, t, ds, da = half
    ab = alpha * beta
    k2 = alpha * alpha + beta * beta
    eis, eia = ei / ds, ei / da
    ts = t * s
    # symmetric half-stiffness, relates (w, w') at the +c end to (Q_w, Q_theta) there
    ss00 = -eis * ab * ts * k2
    ss01 = eis * ab * (beta * s - alpha * t * co)
    ss11 = eis * co * k2
    # antisymmetric half-stiffness
    sa00 = eia * ab * co * k2
    sa01 = -eia * ab * (beta * t * co + alpha * s)
    sa11 = eia * ts * k2
    shape = np.broadcast(ss00, sa00).shape
    if distinct:
        full = lambda a: np.broadcast_to(a, shape)  # noqa: E731
        return (full(0.5 * (ss00 + sa00)), full(0.5 * (ss01 + sa01)), full(0.5 * (ss11 + sa11)),
                full(0.5 * (ss00 - sa00)), full(0.5 * (ss01 - sa01)), full(0.5 * (sa11 - ss11)))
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


def full_from_distinct(distinct):
    """The ``(..., 4, 4)`` segment stiffness from its six distinct entries (see
    :func:`stiffness_from_half` with ``distinct=True``)."""
    d00, p01, d11, o00, m01, o11 = distinct
    k = np.empty(np.shape(d00) + (4, 4), dtype=complex)
    k[..., 0, 0] = k[..., 2, 2] = d00
    k[..., 0, 1] = k[..., 1, 0] = -p01
    k[..., 1, 1] = k[..., 3, 3] = d11
    k[..., 0, 2] = k[..., 2, 0] = o00
    k[..., 0, 3] = k[..., 3, 0] = m01
    k[..., 1, 2] = k[..., 2, 1] = -m01
    k[..., 1, 3] = k[..., 3, 1] = o11
    k[..., 2, 3] = k[..., 3, 2] = p01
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


def _coefficients(length, alpha, beta, dofs, half=None):
    """Half length c, trig scaling shift and the four field coefficients of a segment.

    ``w(xi) = a_s cos + a_a sin (scaled by exp(-shift)) + b_s cosh(beta xi)/cosh(beta c)
    + b_a sinh(beta xi)/cosh(beta c)``, xi from the segment centre. half: the segment's
    ``_half_quantities`` when already computed (they depend on length and wavenumbers only).
    """
    c, shift, s, co, t, ds, da = _half_quantities(length, alpha, beta) if half is None else half
    dofs = np.asarray(dofs)
    w1, r1, w2, r2 = dofs[..., 0], dofs[..., 1], dofs[..., 2], dofs[..., 3]
    ws, rs = 0.5 * (w1 + w2), 0.5 * (r2 - r1)
    wa, ra = 0.5 * (w2 - w1), 0.5 * (r1 + r2)
    a_s = (beta * t * ws - rs) / ds
    b_s = (alpha * s * ws + co * rs) / ds
    a_a = (beta * wa - t * ra) / da
    b_a = (s * ra - alpha * co * wa) / da
    return c, shift, a_s, b_s, a_a, b_a


def _field_xi(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset, derivatives):
    """w + offset and its xi-derivatives at per-entry points xi ``(..., K)``: compiled
    (:func:`sbopt.physics.kernels.antinode_search.field_points`) for flat entries ``(N,)`` and the
    leading derivatives, the array formula below otherwise (the reference)."""
    if (np.ndim(xi) == 2 and tuple(derivatives) in ((0,), (0, 1), (0, 1, 2))
            and all(np.ndim(a) <= 1 for a in (alpha, beta, c, shift, a_s, b_s, a_a, b_a))):
        from sbopt.physics.kernels.antinode_search import field_points

        return list(field_points(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset,
                                 len(derivatives)))
    return _field_xi_array(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset, derivatives)


def _field_xi_array(alpha, beta, c, shift, a_s, b_s, a_a, b_a, xi, offset, derivatives):
    """:func:`_field_xi` on whole arrays."""
    ex = lambda a: np.asarray(a)[..., None]  # noqa: E731
    al, be, cc = ex(alpha), ex(beta), ex(c)
    e1 = np.exp(1j * al * xi - ex(shift))
    e2 = np.exp(-1j * al * xi - ex(shift))
    cx, sx = 0.5 * (e1 + e2), (e1 - e2) / 2j
    den = 1.0 + np.exp(-2.0 * be * cc)
    ep = np.exp(be * (xi - cc)) / den
    em = np.exp(-be * (xi + cc)) / den
    ch, sh = ep + em, ep - em
    A_s, B_s, A_a, B_a = ex(a_s), ex(b_s), ex(a_a), ex(b_a)
    out = []
    for order in derivatives:
        trig_c = (cx, -al * sx, -al**2 * cx)[order]
        trig_s = (sx, al * cx, -al**2 * sx)[order]
        hyp_c = (ch, be * sh, be**2 * ch)[order]
        hyp_s = (sh, be * ch, be**2 * sh)[order]
        v = A_s * trig_c + B_s * hyp_c + A_a * trig_s + B_a * hyp_s
        out.append(v + ex(offset) if order == 0 else v)
    return out


from sbopt.physics.kernels.search_settings import (  # noqa: E402 (shared with the kernels)
    _BL_POINTS, _CERTIFY_RTOL, _NEWTON_STEPS, _STARTS)
_CHUNK_POINTS = 2_000_000  # samples evaluated at once


def _search(args, offset, lo, hi, xs):
    """Max |w + offset| over the sample points xs ``(N, K)`` inside ``[lo, hi]`` ``(N,)``, each
    sampled local maximum (the best _STARTS) polished by safeguarded Newton steps on
    ``Re(conj(w) w') = 0``. args: per-entry field coefficients ``(N,)``. Compiled
    (:func:`sbopt.physics.kernels.antinode_search.search_points`); :func:`_search_array` is the
    reference."""
    from sbopt.physics.kernels.antinode_search import search_points

    return search_points(*args, offset, lo, hi, xs, _STARTS, _NEWTON_STEPS)


def _search_array(args, offset, lo, hi, xs):
    """:func:`_search` on whole arrays (every start polished for all _NEWTON_STEPS)."""
    (w,) = _field_xi(*args, xs, offset, (0,))
    aw = np.abs(w)
    best = aw.max(axis=-1)
    n = aw.shape[1]
    peak = np.ones(aw.shape, dtype=bool)  # discrete local maxima along the sorted samples
    peak[:, 1:] &= aw[:, 1:] >= aw[:, :-1]
    peak[:, :-1] &= aw[:, :-1] >= aw[:, 1:]
    # rank the peaks by the vertex of the parabola through their three samples, and start
    # also from the first and last two peaks: the peak values of each family of loops follow
    # convex envelopes, so the largest of a long stretch sits at one of its ends
    est = aw.copy()
    y0, y1, y2 = aw[:, :-2], aw[:, 1:-1], aw[:, 2:]
    curv = 2.0 * y1 - y0 - y2
    with np.errstate(divide="ignore", invalid="ignore"):
        est[:, 1:-1] = np.where(curv > 0, y1 + (y0 - y2) ** 2 / (8.0 * curv), y1)
    k = min(_STARTS, n)
    top = np.argsort(-np.where(peak, est, -1.0), axis=-1)[:, :k]
    pos = np.arange(n)[None, :]
    first = np.sort(np.where(peak, pos, n - 1), axis=-1)[:, :2]
    last = np.sort(np.where(peak, pos, 0), axis=-1)[:, -2:]
    xt = np.take_along_axis(xs, np.concatenate([top, first, last], axis=-1), -1)
    step_cap = np.minimum(hi - lo, np.pi / np.real(args[0]))[:, None] / 8.0
    for _ in range(_NEWTON_STEPS):
        w, w1, w2 = _field_xi(*args, xt, offset, (0, 1, 2))
        best = np.maximum(best, np.abs(w).max(axis=-1))
        g1 = np.real(np.conj(w) * w1)
        g2 = np.abs(w1) ** 2 + np.real(np.conj(w) * w2)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = np.where(g2 < 0.0, -g1 / g2, 0.0)
        xt = np.clip(xt + np.clip(np.nan_to_num(newton), -step_cap, step_cap), lo[:, None],
                     hi[:, None])
    (w,) = _field_xi(*args, xt, offset, (0,))
    return np.maximum(best, np.abs(w).max(axis=-1))


def _region_points(a, b, beta_r, at_a, at_b, n_loop):
    """Sorted sample points ``(N, K)`` over ``[a, b]``: n_loop uniform ones (spacing about 1/8
    loop) and _BL_POINTS across the boundary layer at a (if at_a) and at b (if at_b)."""
    u = np.linspace(0.0, 1.0, n_loop)
    parts = [a[:, None] + (b - a)[:, None] * u[None, :]]
    v = np.linspace(0.0, 1.0, _BL_POINTS)[None, :]
    width = np.minimum(4.0 / beta_r, b - a)[:, None]
    if at_a:
        parts.append(a[:, None] + width * v)
    if at_b:
        parts.append(b[:, None] - width * v)
    return np.sort(np.concatenate(parts, axis=1), axis=1)


def _exact_max_abs(c, shift, alpha, beta, coef, offset):
    """Exact max |w + offset| over ``[-c, c]`` for flat entries ``(N,)`` (see segment_max_abs)."""
    a_s, b_s, a_a, b_a = coef
    args = (alpha, beta, c, shift, a_s, b_s, a_a, b_a)
    ar, ai, br = alpha.real, alpha.imag, beta.real
    period = np.pi / ar
    reach = 2.0 * period + 4.0 / br  # an end region: two loops and the boundary layer
    short = 2.0 * c <= 2.0 * reach
    best = np.zeros(c.shape)
    idx = np.flatnonzero(short)
    if idx.size:  # the whole segment is one region
        n = int(min(np.ceil((2.0 * c[idx] / (period[idx] / 8.0)).max()) + 2, 64))
        sub = [a[idx] for a in args]
        xs = _region_points(-c[idx], c[idx], br[idx], True, True, n)
        best[idx] = _search(sub, offset[idx], -c[idx], c[idx], xs)
    idx = np.flatnonzero(~short)
    if idx.size:
        sub = [a[idx] for a in args]
        cc, pp, bb, off = c[idx], period[idx], br[idx], offset[idx]
        rr = reach[idx]
        n = int(np.ceil((rr / (pp / 8.0)).max()) + 2)
        # both end regions in one search: [-c, -c + r] with its boundary layer at -c, and the
        # mirror image [-c, -c + r] of [c - r, c] (the field of the mirrored segment)
        two = lambda a: np.concatenate([a, a])  # noqa: E731
        mirrored = [two(a) for a in sub]
        mirrored[6] = np.concatenate([sub[6], -sub[6]])  # a_a -> -a_a
        mirrored[7] = np.concatenate([sub[7], -sub[7]])  # b_a -> -b_a
        ends = _search(mirrored, two(off), two(-cc), two(-cc + rr),
                       _region_points(two(-cc), two(-cc + rr), two(bb), True, False, n))
        found = np.maximum(ends[:idx.size], ends[idx.size:])
        # the middle, certified by the convex bounds at its ends
        lo, hi = -cc + rr, cc - rr
        acp = np.abs(0.5 * (sub[4] - 1j * sub[6]))
        acm = np.abs(0.5 * (sub[4] + 1j * sub[6]))
        aii, sh = ai[idx], shift[idx]
        den = np.abs(1.0 + np.exp(-2.0 * sub[1] * cc))
        bp, bm = np.abs(sub[5] + sub[7]), np.abs(sub[5] - sub[7])

        def bound(x):
            return ((acp * np.exp(-aii * x) + acm * np.exp(aii * x)) * np.exp(-sh),
                    (bp * np.exp(bb * (x - cc)) + bm * np.exp(-bb * (x + cc))) / den)

        (c_lo, h_lo), (c_hi, h_hi) = bound(lo), bound(hi)
        sup = np.maximum(c_lo, c_hi) + np.maximum(h_lo, h_hi) + np.abs(off)
        todo = np.flatnonzero(sup > found * (1.0 + _CERTIFY_RTOL))
        if todo.size:  # sample the middle (a constant offset, or a loose bound)
            nm = np.minimum(np.ceil((hi - lo)[todo] / (pp[todo] / 8.0)) + 2, 200_000)
            chunk = max(1, _CHUNK_POINTS // int(nm.max()))
            for i0 in range(0, todo.size, chunk):
                t = todo[i0:i0 + chunk]
                xs = _region_points(lo[t], hi[t], bb[t], False, False, int(nm[
                    i0:i0 + chunk].max()))
                found[t] = np.maximum(found[t], _search([a[t] for a in sub], off[t], lo[t],
                                                        hi[t], xs))
        best[idx] = found
    return best


def _fast_max_abs(c, shift, alpha, beta, coef, dofs, offset):
    """Lower bound of max |w + offset| for locating peaks: the end values and the field at the
    touching points of its circular part nearest each end (where the circular part equals its
    convex bound, so only the boundary-layer terms need exponentials)."""
    a_s, b_s, a_a, b_a = coef
    ar, ai = np.real(alpha), np.imag(alpha)
    period = np.pi / ar
    cp, cm = 0.5 * (a_s - 1j * a_a), 0.5 * (a_s + 1j * a_a)
    xi0 = (np.angle(cm) - np.angle(cp)) / (2.0 * ar)
    best = np.maximum(np.abs(dofs[..., 0] + offset), np.abs(dofs[..., 2] + offset))
    acp, acm = np.abs(cp), np.abs(cm)
    # the phase there from the larger of the two waves: where one has decayed to rounding
    # (a heavily damped long segment) its own phase, and so xi0, is noise, and the field is
    # the other wave's alone
    forward = acp >= acm
    phase = np.where(forward, np.angle(cp), np.angle(cm))
    turn = np.where(forward, ar, -ar)
    bp, bm = b_s + b_a, b_s - b_a
    e2 = np.exp(-2.0 * beta * c)
    den = 1.0 + e2
    scale = np.exp(-shift)
    for left, t in ((True, -c + np.mod(xi0 + c, period)), (False, c - np.mod(c - xi0, period))):
        t = np.clip(t, -c, c)
        mag = (acp * np.exp(-ai * t) + acm * np.exp(ai * t)) * scale
        circ = mag * np.exp(1j * (phase + turn * t))  # exact only where t was not clipped
        # the exponential of the nearer end directly, the other from it (t is within a loop of
        # that end, so the direct one never underflows)
        if left:
            em = np.exp(-beta * (t + c))
            ep = e2 / em
        else:
            ep = np.exp(beta * (t - c))
            em = e2 / ep
        hyp = (bp * ep + bm * em) / den
        inside = np.abs(t) < c
        best = np.maximum(best, np.where(inside, np.abs(circ + hyp + offset), 0.0))
    return best


def segment_max_abs(length, alpha, beta, dofs, offset=0.0, exact=True, half=None):
    """Largest ``|w(x) + offset|`` over a segment, m per unit of the nodal amplitudes.

    The antinode amplitude y_max (zero-to-peak) is the largest of these over the span's
    segments. dofs: ``(..., 4)`` homogeneous nodal amplitudes; offset: a constant displacement
    added to the field (the particular solution of a distributed load), broadcast with
    ``dofs[..., 0]``. The circular part of the field lies under the convex bound
    ``|C+| exp(-Im(alpha) xi) + |C-| exp(Im(alpha) xi)`` and touches it once per loop, the
    boundary-layer part under the convex ``|b+| exp(beta (xi - c)) + |b-| exp(-beta (xi + c))``.
    exact=False gives a cheap lower bound for locating peaks on a grid: the end values and the
    field at the circular part's touching points nearest each end.
    exact=True: each end region (two loops and the boundary layer; the whole segment when it is
    short) is sampled at 1/8 loop and across the boundary layer, the best sampled local maxima
    are polished by safeguarded Newton steps on ``Re(conj(w) w') = 0``, and the middle of a
    long segment is certified by the convex bounds; where they do not certify it (a large
    constant offset, or a loose bound) it is sampled and polished too. half: the segment's
    precomputed ``_half_quantities`` (optional).
    """
    c, shift, a_s, b_s, a_a, b_a = _coefficients(length, alpha, beta, dofs, half)
    dofs = np.asarray(dofs)
    if not exact:
        return _fast_max_abs(c, shift, alpha, beta, (a_s, b_s, a_a, b_a), dofs, offset)
    shape = np.broadcast(a_s, a_a, b_s, b_a, np.asarray(offset)).shape
    flat = lambda a: np.broadcast_to(np.asarray(a), shape).reshape(-1)  # noqa: E731
    ends = np.maximum(np.abs(flat(dofs[..., 0]) + flat(offset)),
                      np.abs(flat(dofs[..., 2]) + flat(offset)))
    found = _exact_max_abs(flat(c).astype(float), flat(shift).astype(float), flat(alpha),
                           flat(beta), tuple(flat(v) for v in (a_s, b_s, a_a, b_a)),
                           flat(offset))
    return np.maximum(ends, found).reshape(shape)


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


def segment_square_integral(length, alpha, beta, dofs):
    """``int_0^l w(x)^2 dx`` (m^3 per unit dofs squared) of an undamped segment, closed form.

    Real wavenumbers and real dofs (free vibration). Times the mass per length it is the
    segment's share of the modal mass, ``-d^T (dK/d omega^2) d`` of its exact dynamic stiffness.
    The symmetric and antisymmetric parts are orthogonal over the segment.
    """
    alpha, beta = np.real(alpha), np.real(beta)
    c, _, a_s, b_s, a_a, b_a = _coefficients(length, alpha + 0j, beta + 0j, dofs)
    a_s, b_s, a_a, b_a = (np.real(v) for v in (a_s, b_s, a_a, b_a))
    c = np.asarray(c, dtype=float)
    e = np.exp(-2.0 * beta * c)
    t = (1.0 - e) / (1.0 + e)
    sech2 = 4.0 * e / (1.0 + e) ** 2
    sa, ca = np.sin(alpha * c), np.cos(alpha * c)
    s2 = np.sin(2.0 * alpha * c) / (2.0 * alpha)
    k = alpha**2 + beta**2
    sym = (a_s**2 * (c + s2) + 4.0 * a_s * b_s * (alpha * sa + beta * ca * t) / k
           + b_s**2 * (c * sech2 + t / beta))
    anti = (a_a**2 * (c - s2) + 4.0 * a_a * b_a * (beta * sa - alpha * ca * t) / k
            + b_a**2 * (t / beta - c * sech2))
    return sym + anti


def segment_bound(length, alpha, beta, dofs, offset=0.0, half=None):
    """Upper bound (m) of ``|w(x) + offset|`` over the whole segment: the convex bounds of the
    circular and boundary-layer parts (see :func:`segment_max_abs`) at their larger end."""
    c, shift, a_s, b_s, a_a, b_a = _coefficients(length, alpha, beta, dofs, half)
    ai, br = np.imag(alpha), np.real(beta)
    acp, acm = np.abs(0.5 * (a_s - 1j * a_a)), np.abs(0.5 * (a_s + 1j * a_a))
    circ = np.maximum(acp * np.exp(ai * c) + acm * np.exp(-ai * c),
                      acp * np.exp(-ai * c) + acm * np.exp(ai * c)) * np.exp(-shift)
    den = np.abs(1.0 + np.exp(-2.0 * beta * c))
    e = np.exp(-2.0 * br * c)
    hyp = np.maximum(np.abs(b_s + b_a) + np.abs(b_s - b_a) * e,
                     np.abs(b_s + b_a) * e + np.abs(b_s - b_a)) / den
    return circ + hyp + np.abs(offset)


def span_max_abs(lengths, alpha, beta, segment_dofs, offset=0.0, halves=None):
    """Exact largest ``|w(x) + offset|`` (m) over a chain of segments, ``shape``.

    lengths: per segment, each broadcastable with the entry shape. segment_dofs: per segment,
    ``shape + (4,)`` homogeneous nodal amplitudes. The fast lower bound of every segment comes
    first; the exact search then runs, in one batch, only where a segment's upper bound
    (:func:`segment_bound`) exceeds the best of those lower bounds. halves: per segment, its
    precomputed ``_half_quantities`` broadcastable to the entry shape (optional).
    """
    shape = np.broadcast_shapes(*(np.shape(d)[:-1] for d in segment_dofs), np.shape(alpha),
                                np.shape(offset))
    full = lambda a: np.broadcast_to(np.asarray(a), shape)  # noqa: E731
    alpha, beta, offset = full(alpha), full(beta), full(offset)
    dofs = [np.broadcast_to(d, shape + (4,)) for d in segment_dofs]
    lens = [full(l) for l in lengths]
    halves = [None] * len(lens) if halves is None else halves
    best = np.zeros(shape)
    for l, d, h in zip(lens, dofs, halves):
        best = np.maximum(best, segment_max_abs(l, alpha, beta, d, offset, exact=False, half=h))
    parts, where = [], []
    for l, d, h in zip(lens, dofs, halves):
        todo = segment_bound(l, alpha, beta, d, offset, h) > best * (1.0 + _CERTIFY_RTOL)
        if todo.any():
            parts.append((l[todo], alpha[todo], beta[todo], d[todo], offset[todo]))
            where.append(np.flatnonzero(todo.reshape(-1)))
    if parts:  # every segment's remaining entries in one batched exact search
        cat = [np.concatenate([p[i] for p in parts]) for i in range(5)]
        exact = segment_max_abs(*cat)
        flat = best.reshape(-1)
        np.maximum.at(flat, np.concatenate(where), exact)
        best = flat.reshape(shape)
    return best
