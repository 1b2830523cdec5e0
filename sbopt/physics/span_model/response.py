"""Forced harmonic response of a span, exact: the boundary-value problem solved per frequency.

A point force is a shear jump at its node; the global dynamic stiffness system is solved at every
forcing frequency at once (vectorised). With an amplitude-dependent self-damping law (thesis
Eq 2.8) the response is a fixed point in the damping ratio, iterated per frequency until it
converges; the iteration count and convergence flag are part of the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model import batch as _batch
from sbopt.physics.span_model.beam import (segment_field, segment_integral, segment_stiffness,
                                           span_max_abs)
from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper
from sbopt.physics.span_model.damping import DampingLaw
from sbopt.physics.span_model.modes import field_at
from sbopt.physics.span_model.span import Layout, Span, damper_blocks, layout
from sbopt.physics.span_model import strain as _strain

__all__ = ["PointForce", "DistributedForce", "HarmonicResponse", "harmonic_response",
           "NonConvergenceError"]

TWO_PI = 2.0 * np.pi


class NonConvergenceError(RuntimeError):
    """The amplitude-dependent damping fixed point did not converge."""


@dataclass(frozen=True)
class PointForce:
    """A harmonic point force ``F exp(i omega t)``: position_m (m from x = 0), amplitude_n (N,
    complex for a phase)."""

    position_m: float
    amplitude_n: complex = 1.0


@dataclass(frozen=True)
class DistributedForce:
    """A uniform harmonic load along the whole span, amplitude_n_per_m (N/m, complex), in phase
    everywhere (e.g. a wind lift ``0.5 rho v^2 D C_L``)."""

    amplitude_n_per_m: complex = 1.0


def _split(forces):
    points = tuple(f for f in forces if isinstance(f, PointForce))
    q = sum((f.amplitude_n_per_m for f in forces if isinstance(f, DistributedForce)), 0.0)
    return points, q


def _solve(span, lay, omega, eta, forces, amplitude=False):
    """Nodal solution ``(F, n)``, the particular displacement ``(F,)`` (m) and, with
    amplitude, the exact antinode amplitude ``(F,)`` (m; else None). Point forces alone go
    through the compiled grid pass (:func:`sbopt.physics.span_model.batch.solve_grid`)."""
    points, q = _split(forces)
    w = omega.reshape(1, -1)
    args = (span.conductor, span.tension_n, lay.positions_m[None, :],
            np.asarray(lay.damper_nodes, dtype=np.int64)[None, :], damper_blocks(span, w), w,
            np.reshape(eta, (1, -1)))
    loads = [(lay.node_of(f.position_m), f.amplitude_n) for f in points]
    support = span.support_rotational_stiffness_n_m_per_rad
    if q == 0.0:
        sol = _batch.solve_grid(*args, point_loads=loads, support_stiffness=support,
                                amplitude=amplitude, exact=amplitude)
        amp = sol.antinode_amplitude(True)[0] if amplitude else None
        return sol.nodal[0], np.zeros(omega.shape), amp
    sol = _batch.solve(*args, point_loads=loads, distributed_n_per_m=q,
                       support_stiffness=support)
    nodal, wp = sol.nodal[0], np.broadcast_to(sol.particular[0], omega.shape).copy()
    return nodal, wp, (_antinode(span, lay, omega, eta, nodal, wp) if amplitude else None)


def _conductor_wavenumbers(span, omega, eta):
    return _batch.conductor_wavenumbers(span.conductor, span.tension_n, omega, eta)


def _homogeneous(nodal, particular):
    d = np.array(nodal, dtype=complex, copy=True)
    d[..., 0::2] -= np.asarray(particular)[..., None]
    return d


def _antinode(span, lay, omega, eta, nodal, particular):
    """Largest |w(x)| over the span (m), exact
    (:func:`sbopt.physics.span_model.beam.span_max_abs`)."""
    al, be, _ = _conductor_wavenumbers(span, omega, eta)
    d = _homogeneous(nodal, particular)
    return span_max_abs(lay.segment_lengths_m, al, be,
                        [d[..., 2 * s : 2 * s + 4] for s in range(lay.segment_lengths_m.size)],
                        particular)


@dataclass(frozen=True)
class HarmonicResponse:
    """Steady harmonic response at each forcing frequency (complex amplitudes, zero-to-peak).

    frequency_hz: ``(F,)``. nodal: ``(F, n)`` nodal (w m, theta rad). loss_factor: conductor
    eta = 2 zeta used at each frequency. iterations / converged: of the damping fixed point (its
    solves per frequency).
    particular: ``(F,)`` constant particular displacement of a distributed load (m; 0 if none).
    """

    span: Span
    layout: Layout
    forces: tuple
    frequency_hz: np.ndarray
    nodal: np.ndarray
    loss_factor: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    damping: DampingLaw
    particular: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        return TWO_PI * self.frequency_hz

    @property
    def damping_ratio(self) -> np.ndarray:
        return 0.5 * self.loss_factor

    def displacement(self, x_m, derivative: int = 0) -> np.ndarray:
        """Conductor displacement (m) or its x-derivative at x_m (m), ``(F, P)`` complex."""
        out = field_at(self.span, self.layout, self.omega,
                       _homogeneous(self.nodal, self.particular), x_m,
                       loss_factor=self.loss_factor, derivatives=(derivative,))[0]
        return out + self.particular[:, None] if derivative == 0 else out

    @property
    def support_slopes_rad(self) -> np.ndarray:
        """``(F, 2)`` complex conductor slope w' at x = 0 and x = L, rad (0 where clamped)."""
        return self.nodal[:, [1, self.layout.n_dofs - 1]]

    @property
    def support_curvatures_per_m(self) -> np.ndarray:
        """``(F, 2)`` complex curvature w'' at x = 0 and x = L, 1/m."""
        return self.displacement([0.0, self.span.length_m], 2)

    @property
    def support_loop_slopes_rad(self) -> np.ndarray:
        """``(F, 2)`` free-loop slope (rad, zero-to-peak) next to each support, extracted
        exactly from the end slope and curvature for any support condition."""
        al, be, _ = _conductor_wavenumbers(self.span, self.omega, self.loss_factor)
        slope = self.support_slopes_rad * np.array([1.0, -1.0])
        return _strain.loop_slope_rad(slope, self.support_curvatures_per_m, al[:, None],
                                      be[:, None])

    @property
    def antinode_amplitude_m(self) -> np.ndarray:
        """``(F,)`` antinode amplitude y_max: the largest |w(x)| over the span (zero-to-peak), m."""
        return _antinode(self.span, self.layout, self.omega, self.loss_factor, self.nodal,
                         self.particular)

    def clamp_dofs(self, damper_index: int) -> np.ndarray:
        """``(F, 2)`` complex clamp displacement (m) and conductor slope (rad) at a damper."""
        node = self.layout.damper_nodes[damper_index]
        return self.nodal[:, 2 * node : 2 * node + 2]

    def clamp_force(self, damper_index: int) -> np.ndarray:
        """``(F, 2)`` complex force (N) and moment (N m) the conductor exerts on a damper."""
        damper = self.span.dampers[damper_index]
        d = damper.clamp_stiffness(self.omega, self.span.inboard_sign(damper))
        return np.einsum("fij,fj->fi", d, self.clamp_dofs(damper_index))

    def damper_power_w(self, damper_index: int) -> np.ndarray:
        """``(F,)`` mean power dissipated by a damper, W: ``1/2 Re(conj(v) . F)``."""
        q = self.clamp_dofs(damper_index)
        force = self.clamp_force(damper_index)
        return 0.5 * self.omega * np.imag(np.sum(np.conj(q) * force, axis=-1))

    def counterweights(self, damper_index: int) -> dict[str, np.ndarray]:
        """Counterweight (tip) motion of a double-beam damper: name -> ``(F, 2)`` (u m, u' rad);
        for a lumped damper ``{"suspended_mass": (F, 1)}`` displacement, m."""
        damper = self.span.dampers[damper_index]
        q = self.clamp_dofs(damper_index)
        if isinstance(damper, DoubleBeamDamper):
            return damper.arm_tips(self.omega, q, self.span.inboard_sign(damper))
        assert isinstance(damper, LumpedDamper)
        return {"suspended_mass": damper.suspended_displacement(self.omega, q)[:, None]}

    @property
    def input_power_w(self) -> np.ndarray:
        """``(F,)`` mean power the forces put in, W."""
        total = np.zeros(self.frequency_hz.shape)
        points, q = _split(self.forces)
        for force in points:
            w = self.nodal[:, 2 * self.layout.node_of(force.position_m)]
            total += 0.5 * self.omega * np.imag(force.amplitude_n * np.conj(w))
        if q != 0.0:
            al, be, _ = _conductor_wavenumbers(self.span, self.omega, self.loss_factor)
            d = _homogeneous(self.nodal, self.particular)
            integral = self.particular * self.span.length_m
            for s, length in enumerate(self.layout.segment_lengths_m):
                integral = integral + segment_integral(length, al, be, d[:, 2 * s : 2 * s + 4])
            total += 0.5 * self.omega * np.imag(q * np.conj(integral))
        return total

    @property
    def conductor_power_w(self) -> np.ndarray:
        """``(F,)`` mean power dissipated by conductor self-damping, W."""
        al, be, ei = _conductor_wavenumbers(self.span, self.omega, self.loss_factor)
        total = np.zeros(self.frequency_hz.shape)
        d = _homogeneous(self.nodal, self.particular)
        for s, length in enumerate(self.layout.segment_lengths_m):
            q = d[:, 2 * s : 2 * s + 4]
            k = segment_stiffness(length, al, be, ei)
            total += 0.5 * self.omega * np.einsum("fi,fij,fj->f", np.conj(q), k.imag, q).real
        return total

    # ---- strain (zero-to-peak, dimensionless) -------------------------------------------
    def suspension_strain(self, method: str = "outer-wire") -> np.ndarray:
        """``(F, 2)`` bending strain (zero-to-peak) at the suspension clamps at x = 0 and x = L.

        method: one of :data:`sbopt.physics.span_model.strain.STRAIN_METHODS` (default "outer-wire":
        the outer-layer wire with EI_min; "solid-beam" the idealised solid beam with the span's EI;
        "fymax", "poffenberger-swart", "legacy-thesis").
        """
        al, _, _ = _conductor_wavenumbers(self.span, self.omega, self.loss_factor)
        amp = None
        if _strain.needs_amplitude(method):
            amp = self.antinode_amplitude_m[:, None] * np.ones((1, 2))
            slope = None
        else:
            slope = self.support_loop_slopes_rad
        return _strain.clamp_strain(method, self.span.conductor, self.span.tension_n,
                                    self.frequency_hz[:, None], al[:, None], slope, amp)

    def bending_amplitude_pp_m(self) -> np.ndarray:
        """``(F, 2)`` Y_b: PEAK-TO-PEAK bending amplitude (m) 89 mm from each suspension clamp
        mouth (what field vibration recorders measure), from the free-loop slope with EI_min."""
        c = self.span.conductor
        if c.min_bending_stiffness_n_m2 is None:
            raise ValueError("Y_b needs the conductor's EI_min (conductor.layers or "
                             "min_bending_stiffness)")
        return _strain.poffenberger_swart_amplitude_m(self.support_loop_slopes_rad,
                                                      self.span.tension_n,
                                                      c.min_bending_stiffness_n_m2)

    def damper_clamp_strain(self, damper_index: int) -> np.ndarray:
        """``(F,)`` bending strain at a damper clamp: (d/2) max |w''| on either side."""
        lay, c = self.layout, self.span.conductor
        node = lay.damper_nodes[damper_index]
        al, be, _ = _conductor_wavenumbers(self.span, self.omega, self.loss_factor)
        curv = []
        dh = _homogeneous(self.nodal, self.particular)
        for s, xloc in ((node - 1, lay.segment_lengths_m[node - 1]), (node, 0.0)):
            d = dh[:, 2 * s : 2 * s + 4]
            curv.append(segment_field(lay.segment_lengths_m[s], al, be, d, np.array([xloc]),
                                      (2,))[0][:, 0])
        return _strain.curvature_strain(np.maximum(np.abs(curv[0]), np.abs(curv[1])),
                                        c.diameter_m)


def _compiled_fixed_point(span, lay, omega, f_hz, law, forces, tolerance, max_iterations):
    """The amplitude-dependent damping's fixed point by the compiled secant iteration on the
    exact antinode amplitude (:func:`sbopt.physics.span_model.batch.fixed_point_outputs`), for point
    forces and a law that is a power law in amplitude: ``(nodal (F, n), zeta (F,), solves per
    frequency (F,), converged (F,))``, or None where it does not apply."""
    points, q = _split(forces)
    if q != 0.0:
        return None
    w = omega.reshape(1, -1)
    zeta0 = law.damping_ratio(f_hz, np.full(f_hz.shape, 0.1), span.tension_n)  # Y = 0.1 D
    out = _batch.fixed_point_outputs(
        span.conductor, span.tension_n, lay.positions_m[None, :],
        np.asarray(lay.damper_nodes, dtype=np.int64)[None, :], damper_blocks(span, w),
        f_hz.reshape(1, -1), law, zeta0.reshape(w.shape),
        [(lay.node_of(f.position_m), f.amplitude_n) for f in points],
        span.support_rotational_stiffness_n_m_per_rad, tolerance, max_iterations, exact=True)
    if out is None:
        return None
    it = out["iterations"][0]
    return out["nodal"][0], np.exp(out["x"][0]), np.where(it > 0, it, max_iterations), it > 0


def harmonic_response(span: Span, frequency_hz, forces, damping: DampingLaw | None = None,
                      max_iterations: int = 100, tolerance: float = 1e-8,
                      require_convergence: bool = True,
                      iteration: str = "secant") -> HarmonicResponse:
    """Exact steady response to harmonic point forces at each frequency.

    frequency_hz: forcing frequencies, Hz (> 0). forces: PointForce / DistributedForce or a
    sequence of them (all at the same frequency). damping: conductor damping law (default: the
    span's). tolerance: relative change of zeta that ends the fixed-point iteration.
    require_convergence: raise NonConvergenceError if any frequency did not converge.
    iteration (amplitude-dependent laws): "secant" (default; compiled, for point forces and a
    law that is a power law in amplitude, else "plain") or "plain", the plain iteration
    ``zeta <- law(A(zeta))`` (linear convergence, about 15 steps for Eq 2.8), kept as the
    independent reference. Both stop within tolerance of the same fixed point.
    """
    if iteration not in ("secant", "plain"):
        raise ValueError(f"iteration must be 'secant' or 'plain', got {iteration!r}")
    if isinstance(forces, (PointForce, DistributedForce)):
        forces = (forces,)
    forces = tuple(forces)
    points, _ = _split(forces)
    for force in points:
        if not 0.0 < force.position_m < span.length_m:
            raise ValueError(f"force position {force.position_m} m must lie inside the span "
                             f"(0, {span.length_m}) m")
    f_hz = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if not np.all((f_hz > 0) & (f_hz < np.inf)):  # (NaN fails both)
        raise ValueError("frequencies must be finite and > 0 Hz")
    law = span.conductor_damping if damping is None else damping
    lay = layout(span, [force.position_m for force in points])
    omega = TWO_PI * f_hz
    d, t = span.conductor.diameter_m, span.tension_n
    iters = np.ones(f_hz.shape, dtype=np.int64)
    if not law.amplitude_dependent:
        eta = 2.0 * law.damping_ratio(f_hz, np.ones_like(f_hz), t)
        nodal, wp, _ = _solve(span, lay, omega, eta, forces)
        converged = np.ones(f_hz.shape, dtype=bool)
    elif iteration == "secant" and (fast := _compiled_fixed_point(
            span, lay, omega, f_hz, law, forces, tolerance, max_iterations)) is not None:
        nodal, zeta, iters, converged = fast
        wp = np.zeros(f_hz.shape)
        eta = 2.0 * zeta
        if require_convergence and not converged.all():
            bad = f_hz[~converged]
            raise NonConvergenceError(f"self-damping fixed point did not converge in "
                                      f"{max_iterations} iterations at {bad[:5]} Hz")
    else:
        zeta = law.damping_ratio(f_hz, np.full(f_hz.shape, 0.1), t)  # start at Y = 0.1 D
        nodal = np.empty(f_hz.shape + (lay.n_dofs,), dtype=complex)
        active = np.ones(f_hz.shape, dtype=bool)
        converged = np.zeros(f_hz.shape, dtype=bool)
        for it in range(1, max_iterations + 1):
            idx = np.flatnonzero(active)
            sol, _, amp = _solve(span, lay, omega[idx], 2.0 * zeta[idx], forces, True)
            nodal[idx] = sol
            y_pp = 2.0 * amp / d
            new = law.damping_ratio(f_hz[idx], np.maximum(y_pp, 1e-12), t)
            done = np.abs(new - zeta[idx]) <= tolerance * np.abs(new)
            zeta[idx] = new
            iters[idx] = it
            converged[idx[done]] = True
            active[idx[done]] = False
            if not active.any():
                break
        # the last update changed zeta: re-solve so nodal and zeta agree
        nodal, wp, _ = _solve(span, lay, omega, 2.0 * zeta, forces)
        eta = 2.0 * zeta
        if require_convergence and not converged.all():
            bad = f_hz[~converged]
            raise NonConvergenceError(f"self-damping fixed point did not converge in "
                                      f"{max_iterations} iterations at {bad[:5]} Hz")
    if not np.all(np.isfinite(nodal)):
        raise FloatingPointError("non-finite response (undamped resonance or singular system)")
    return HarmonicResponse(span, lay, forces, f_hz, nodal, np.broadcast_to(eta, f_hz.shape),
                            iters, converged, law, wp)
