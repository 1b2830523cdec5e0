"""Free vibration of a span: complete natural frequencies (Wittrick-Williams) and mode shapes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.batch import conductor_wavenumbers
from sbopt.physics.span_model.beam import segment_field, segment_square_integral, wavenumbers
from sbopt.physics.span_model.conductor import bare_span_frequencies_hz
from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.span import Layout, Span, eigenvalue_count, global_stiffness, layout

__all__ = ["natural_frequencies_hz", "ModeSet", "modes", "field_at"]

TWO_PI = 2.0 * np.pi


def _bisect(span, lay, targets, lo, hi, rtol):
    """omega_k = inf{omega : J(omega) >= k} for every k in targets, by vectorised bisection."""
    lo = np.full(targets.shape, lo, dtype=float)
    hi = np.full(targets.shape, hi, dtype=float)
    while True:
        active = (hi - lo) > rtol * hi
        if not active.any():
            break
        mid = 0.5 * (lo[active] + hi[active])
        above = eigenvalue_count(span, lay, mid) >= targets[active]
        idx = np.flatnonzero(active)
        hi[idx[above]] = mid[above]
        lo[idx[~above]] = mid[~above]
    return 0.5 * (lo + hi)


def natural_frequencies_hz(span: Span, count: int | None = None,
                           max_frequency_hz: float | None = None,
                           min_frequency_hz: float = 0.0, rtol: float = 1e-12) -> np.ndarray:
    """Natural frequencies of the undamped span, Hz, ascending, none missed.

    count: the lowest ``count`` frequencies above min_frequency_hz; or max_frequency_hz: every
    frequency in ``(min_frequency_hz, max_frequency_hz]``. rtol: relative bracket width.
    """
    if (count is None) == (max_frequency_hz is None):
        raise ValueError("give exactly one of count and max_frequency_hz")
    lay = layout(span)
    w_lo = TWO_PI * max(min_frequency_hz, 1e-6)
    j_lo = int(eigenvalue_count(span, lay, w_lo))
    if max_frequency_hz is not None:
        if max_frequency_hz <= min_frequency_hz:
            raise ValueError("max_frequency_hz must exceed min_frequency_hz")
        w_hi = TWO_PI * max_frequency_hz
        j_hi = int(eigenvalue_count(span, lay, w_hi))
    else:
        if count < 1:
            raise ValueError("count must be >= 1")
        est = bare_span_frequencies_hz(span.conductor, span.length_m, span.tension_n,
                                       j_lo + count + 1)
        w_hi = TWO_PI * max(float(est), min_frequency_hz * 1.01)
        while (j_hi := int(eigenvalue_count(span, lay, w_hi))) < j_lo + count:
            w_hi *= 1.5
    targets = np.arange(j_lo + 1, j_hi + 1)
    if count is not None:
        targets = targets[:count]
    if targets.size == 0:
        return np.empty(0)
    return _bisect(span, lay, targets, w_lo, w_hi, rtol) / TWO_PI


def field_at(span: Span, lay: Layout, omega, nodal, x_m, loss_factor=0.0, derivatives=(0,)):
    """Conductor field at positions x_m (m) from nodal dofs ``(..., n)``.

    omega: rad/s, shape broadcastable with ``nodal[..., 0]``. Returns one array
    ``(..., P)`` per derivative order (m, rad, 1/m, 1/m^2 times the nodal units).
    At a node the segment to its right is used (the left one at x = L).
    """
    x = np.atleast_1d(np.asarray(x_m, dtype=float))
    if np.any((x < 0) | (x > span.length_m)):
        raise ValueError("field points must lie within the span")
    alpha, beta, _ = conductor_wavenumbers(span.conductor, span.tension_n, omega, loss_factor)
    nodal = np.asarray(nodal)
    seg = np.clip(np.searchsorted(lay.positions_m, x, side="right") - 1, 0,
                  len(lay.positions_m) - 2)
    out = [np.zeros(nodal.shape[:-1] + (x.size,), dtype=complex) for _ in derivatives]
    for s in np.unique(seg):
        sel = seg == s
        d = nodal[..., 2 * s : 2 * s + 4]
        vals = segment_field(lay.segment_lengths_m[s], alpha, beta, d,
                             x[sel] - lay.positions_m[s], derivatives)
        for o, v in zip(out, vals):
            o[..., sel] = v
    return out


@dataclass(frozen=True)
class ModeSet:
    """Natural frequencies and mass-normalised mode shapes of a span.

    frequencies_hz: ``(N,)``. nodal: ``(N, n)`` real nodal dofs (w m, theta rad) scaled to unit
    modal mass (kg). layout: the node layout the dofs refer to.
    """

    span: Span
    layout: Layout
    frequencies_hz: np.ndarray
    nodal: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        return TWO_PI * self.frequencies_hz

    def conductor_shape(self, x_m, derivative: int = 0) -> np.ndarray:
        """Conductor mode shapes ``(N, P)`` at x_m (m); derivative order 0..3."""
        return field_at(self.span, self.layout, self.omega, self.nodal, x_m,
                        derivatives=(derivative,))[0].real

    def clamp_dofs(self, damper_index: int) -> np.ndarray:
        """``(N, 2)`` clamp displacement (m) and slope (rad) of a damper."""
        node = self.layout.damper_nodes[damper_index]
        return self.nodal[:, 2 * node : 2 * node + 2]

    def arm_shape(self, damper_index: int, arm: str, xm_m) -> np.ndarray:
        """Absolute messenger displacement ``(N, P)`` (m) along an arm, xm from the clamp."""
        damper = self.span.dampers[damper_index]
        if not isinstance(damper, DoubleBeamDamper):
            raise ValueError(f"damper {damper_index} is not a double-beam damper")
        sign = self.span.inboard_sign(damper)
        (a_in, s_in), (a_out, s_out) = damper.arms(sign)
        a, sgn = {"inboard": (a_in, s_in), "outboard": (a_out, s_out)}[arm]
        cd = self.clamp_dofs(damper_index)
        root = np.stack([cd[:, 0], sgn * cd[:, 1]], axis=-1)
        xm = np.atleast_1d(np.asarray(xm_m, dtype=float))
        return a.shape(self.omega, root, xm).real

    def damper_mass_fraction(self) -> np.ndarray:
        """``(N, n_dampers)`` share of each mode's kinetic energy (modal mass) in each damper.

        The mass the damper moves in that mode (its arms, counterweights and clamp; closed form,
        :meth:`kinetic_mass` of the damper) over the unit modal mass. A mode with most of its
        energy in one damper is a damper mode.
        """
        out = np.empty((self.frequencies_hz.size, len(self.span.dampers)))
        for i, damper in enumerate(self.span.dampers):
            out[:, i] = damper.kinetic_mass(self.omega, self.clamp_dofs(i),
                                            self.span.inboard_sign(damper))
        return out

    def suspended_mass_displacement(self, damper_index: int) -> np.ndarray:
        damper = self.span.dampers[damper_index]
        if not isinstance(damper, LumpedDamper):
            raise ValueError(f"damper {damper_index} is not a lumped damper")
        return damper.suspended_displacement(self.omega, self.clamp_dofs(damper_index),
                                             undamped=True).real


def _modal_mass(span, lay, omega, vec):
    """Kinetic-energy mass (kg) of exact real mode shapes ``(N, n)``, in closed form.

    ``m sum_segments int w^2 dx`` plus each damper's :meth:`kinetic_mass`; this is
    ``-v^T dK/d(omega^2) v`` of the exact dynamic stiffness, without differencing K (a finite
    difference breaks down next to a segment's clamped-clamped pole).
    """
    c = span.conductor
    alpha, beta = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                              c.mass_per_length_kg_m)
    mass = np.zeros(omega.shape)
    for s, length in enumerate(lay.segment_lengths_m):
        mass += c.mass_per_length_kg_m * segment_square_integral(length, alpha, beta,
                                                                 vec[:, 2 * s : 2 * s + 4])
    for damper, node in zip(span.dampers, lay.damper_nodes):
        mass += damper.kinetic_mass(omega, vec[:, 2 * node : 2 * node + 2],
                                    span.inboard_sign(damper))
    return mass


def modes(span: Span, count: int | None = None, max_frequency_hz: float | None = None,
          min_frequency_hz: float = 0.0) -> ModeSet:
    """Natural frequencies and mass-normalised mode shapes (see :func:`natural_frequencies_hz`)."""
    f = natural_frequencies_hz(span, count=count, max_frequency_hz=max_frequency_hz,
                               min_frequency_hz=min_frequency_hz)
    omega = TWO_PI * f
    extra: tuple[float, ...] = ()
    for _attempt in range(2):
        lay = layout(span, extra)
        k = global_stiffness(span, lay, omega, undamped=True).real
        diag = np.abs(np.einsum("nii->ni", k))
        d = 1.0 / np.sqrt(np.maximum(diag, 1e-12 * diag.max(axis=-1, keepdims=True)))
        ks = k * d[:, :, None] * d[:, None, :]  # symmetric diagonal scaling
        lam, vec = np.linalg.eigh(ks)
        vecs = np.empty((f.size, lay.n_dofs))
        ok = np.ones(f.size, dtype=bool)
        i = 0
        while i < f.size:  # groups of (numerically) repeated frequencies share a null space
            j = i + 1
            while j < f.size and f[j] - f[i] <= 1e-9 * f[i]:
                j += 1
            order = np.argsort(np.abs(lam[i]))
            for r, n in enumerate(range(i, j)):
                vecs[n] = vec[n][:, order[r]] * d[n]
                ok[n] = abs(lam[n][order[r]]) < 1e-6
            i = j
        if ok.all():
            break
        # A mode with (near) zero displacement at every node: add interior nodes and retry.
        lengths = lay.segment_lengths_m
        extra = tuple(lay.positions_m[:-1] + 0.381966011 * lengths)
    else:
        raise RuntimeError("could not resolve the mode shapes of frequencies "
                           f"{f[~ok]} Hz (modes with no nodal motion)")
    mass = _modal_mass(span, lay, omega, vecs)
    if not np.all(np.isfinite(mass) & (mass > 0)):  # fail loudly, never NaN shapes
        raise RuntimeError(f"non-positive modal mass at {f[~(mass > 0)][:5]} Hz")
    vecs = vecs / np.sqrt(mass)[:, None]
    # sign convention: largest conductor displacement dof positive
    w_dofs = vecs[:, 0::2]
    flip = np.sign(w_dofs[np.arange(f.size), np.argmax(np.abs(w_dofs), axis=1)])
    flip[flip == 0] = 1.0
    return ModeSet(span, lay, f, vecs * flip[:, None])
