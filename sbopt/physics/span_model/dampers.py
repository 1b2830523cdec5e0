"""Stockbridge damper models as exact dynamic stiffnesses at the clamp.

Each damper acts on the conductor through the clamp degrees of freedom ``(W, theta)`` = clamp
displacement (m) and conductor slope (rad) at the clamp position.  ``clamp_stiffness`` gives the
2x2 complex dynamic stiffness ``D(omega)`` (N/m, N, N m) with the damper's internal degrees of
freedom condensed out, so the force the conductor exerts on the damper is ``D @ [W, theta]``.

- :class:`LumpedDamper`: thesis Chapter 3, clamp mass + suspended mass on a spring + dashpot.
- :class:`DoubleBeamDamper`: thesis Chapter 4 with the corrected clamp conditions of the physics
  notes (section 2): two cantilevered messenger arms from a rigid clamp of height h, each with a
  counterweight (mass, rotary inertia) at its tip; messenger loss factor ``eta_m`` as complex
  messenger stiffness ``EmIm (1 + i eta_m)`` (section 4).

``arm_sign`` conventions: ``+1`` means the inboard arm points towards +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.physics.span_model.beam import (clamped_clamped_count, segment_field,
                                           segment_square_integral, segment_stiffness, wavenumbers)

__all__ = ["DamperArm", "DoubleBeamDamper", "LumpedDamper", "Damper", "turned_round"]


_COMPILED_CLAMP = True
"""False: :meth:`DoubleBeamDamper.clamp_stiffness` on whole arrays (the reference, for tests);
True: frequency by frequency in :mod:`sbopt.physics.kernels.damper_kernel`."""


def _negative_count_sym2(a):
    """Number of negative eigenvalues of real symmetric 2x2 matrices ``(..., 2, 2)``."""
    a = np.real(a)
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] ** 2
    tr = a[..., 0, 0] + a[..., 1, 1]
    return np.where(det < 0, 1, np.where(tr < 0, 2, 0)).astype(np.int64)


@dataclass(frozen=True)
class DamperArm:
    """One messenger arm with its counterweight at the tip.

    mass_kg: counterweight mass, kg. rotary_inertia_kg_m2: counterweight rotary inertia about
    the messenger tip, kg m^2. messenger_length_m: free messenger length from clamp to tip, m.
    messenger_bending_stiffness_n_m2: EmIm, N m^2. messenger_mass_per_length_kg_m: kg/m.
    """

    mass_kg: float
    rotary_inertia_kg_m2: float
    messenger_length_m: float
    messenger_bending_stiffness_n_m2: float
    messenger_mass_per_length_kg_m: float

    @property
    def total_mass_kg(self) -> float:
        return self.mass_kg + self.messenger_mass_per_length_kg_m * self.messenger_length_m

    def _element(self, omega, loss_factor):
        ei = self.messenger_bending_stiffness_n_m2 * (1.0 + 1j * loss_factor)
        al, be = wavenumbers(omega, 0.0, ei, self.messenger_mass_per_length_kg_m)
        k = segment_stiffness(self.messenger_length_m, al, be, ei)
        k[..., 2, 2] -= omega**2 * self.mass_kg
        k[..., 3, 3] -= omega**2 * self.rotary_inertia_kg_m2
        return k, al, be

    def root_stiffness(self, omega, loss_factor):
        """Condensed 2x2 stiffness at the arm root in its own frame, and the tip map."""
        k, _, _ = self._element(omega, loss_factor)
        # tip dofs = tip_map @ root dofs, tip_map = -Ktt^-1 Ktr; written out elementwise
        # (batched 2x2 matmuls are slow in numpy)
        a, b, c = k[..., 2, 2], k[..., 2, 3], k[..., 3, 3]
        det = a * c - b * b
        i00, i01, i11 = c / det, -b / det, a / det
        tip_map = np.empty(k.shape[:-2] + (2, 2), dtype=complex)
        for r in (0, 1):
            tip_map[..., 0, r] = -(i00 * k[..., 2, r] + i01 * k[..., 3, r])
            tip_map[..., 1, r] = -(i01 * k[..., 2, r] + i11 * k[..., 3, r])
        root = np.empty_like(tip_map)
        for r in (0, 1):
            for q in (0, 1):
                root[..., r, q] = (k[..., r, q] + k[..., r, 2] * tip_map[..., 0, q]
                                   + k[..., r, 3] * tip_map[..., 1, q])
        return root, tip_map

    def internal_count(self, omega):
        """Natural frequencies below omega of the arm with its root clamped (undamped)."""
        k, al, be = self._element(omega, 0.0)
        return clamped_clamped_count(self.messenger_length_m, al, be) + _negative_count_sym2(
            k[..., 2:, 2:]
        )

    def kinetic_mass(self, omega, root_dofs):
        """``mm int u^2 + m u_tip^2 + I u_tip'^2`` (kg m^2 per unit dofs squared), undamped.

        root_dofs: real ``(..., 2)`` in the arm frame. Equals ``-q^T dD/d(omega^2) q`` of the
        condensed root stiffness (the element's exact dynamic stiffness has this derivative).
        """
        _, tip_map = self.root_stiffness(omega, 0.0)
        al, be = wavenumbers(omega, 0.0, self.messenger_bending_stiffness_n_m2 + 0j,
                             self.messenger_mass_per_length_kg_m)
        root = np.asarray(root_dofs, dtype=float)
        tip = np.einsum("...ij,...j->...i", tip_map.real, root)
        d = np.concatenate([root, tip], axis=-1)
        return (self.messenger_mass_per_length_kg_m
                * segment_square_integral(self.messenger_length_m, al, be, d)
                + self.mass_kg * tip[..., 0] ** 2 + self.rotary_inertia_kg_m2 * tip[..., 1] ** 2)

    def shape(self, omega, root_dofs, xm, loss_factor=0.0, derivative=0):
        """Absolute messenger displacement u(xm) (m), or its derivative of the given order
        (0..3), for root dofs ``(..., 2)`` in the arm frame; xm from the clamp, m."""
        _, tip_map = self.root_stiffness(omega, loss_factor)
        ei = self.messenger_bending_stiffness_n_m2 * (1.0 + 1j * loss_factor)
        al, be = wavenumbers(omega, 0.0, ei, self.messenger_mass_per_length_kg_m)
        root_dofs = np.asarray(root_dofs, dtype=complex)
        tip = np.einsum("...ij,...j->...i", tip_map, root_dofs)
        d = np.concatenate([root_dofs, tip], axis=-1)
        return segment_field(self.messenger_length_m, al, be, d, xm, (derivative,))[0]


@dataclass(frozen=True)
class DoubleBeamDamper:
    """Thesis Chapter 4 damper: rigid clamp of height h and two cantilevered messenger arms.

    position_m: clamp position from the span end at x = 0, m. clamp_height_m: h, m.
    inboard / outboard: the arms pointing towards mid-span / the nearer span end.
    clamp_mass_kg: Mc, kg (thesis: massless). clamp_rotary_inertia_kg_m2: Jc, kg m^2.
    messenger_loss_factor: eta_m of the messenger's complex stiffness (dimensionless), assumed
    (calibrate it from a damper test; the thesis's Chapter 4 forced model has none).
    """

    position_m: float
    clamp_height_m: float
    inboard: DamperArm
    outboard: DamperArm
    clamp_mass_kg: float = 0.0
    clamp_rotary_inertia_kg_m2: float = 0.0
    messenger_loss_factor: float = 0.1
    model = "double-beam"

    @property
    def suspended_mass_kg(self) -> float:
        """Md = m1 + m2 + mm (L1 + L2), kg."""
        return self.inboard.total_mass_kg + self.outboard.total_mass_kg

    def arms(self, inboard_sign: int):
        """``((arm, direction), ...)`` with direction +1 for an arm pointing towards +x."""
        return ((self.inboard, inboard_sign), (self.outboard, -inboard_sign))

    def clamp_stiffness(self, omega, inboard_sign: int, undamped: bool = False):
        """2x2 dynamic stiffness at ``(W, theta)``, shape ``omega.shape + (2, 2)``."""
        omega = np.asarray(omega, dtype=float)
        eta = 0.0 if undamped else self.messenger_loss_factor
        inertia = self.clamp_height_m**2 * self.suspended_mass_kg + self.clamp_rotary_inertia_kg_m2
        if _COMPILED_CLAMP:
            from sbopt.physics.kernels.damper_kernel import clamp_stiffness_pass

            return clamp_stiffness_pass(omega, [
                (sgn, arm.messenger_bending_stiffness_n_m2, eta,
                 arm.messenger_mass_per_length_kg_m, arm.messenger_length_m, arm.mass_kg,
                 arm.rotary_inertia_kg_m2) for arm, sgn in self.arms(inboard_sign)],
                self.clamp_mass_kg, inertia)
        d = np.zeros(omega.shape + (2, 2), dtype=complex)
        for arm, sgn in self.arms(inboard_sign):
            dr, _ = arm.root_stiffness(omega, eta)
            d[..., 0, 0] += dr[..., 0, 0]
            d[..., 0, 1] += sgn * dr[..., 0, 1]
            d[..., 1, 0] += sgn * dr[..., 1, 0]
            d[..., 1, 1] += dr[..., 1, 1]
        w2 = omega**2
        d[..., 0, 0] -= w2 * self.clamp_mass_kg
        d[..., 1, 1] -= w2 * inertia
        return d

    def internal_count(self, omega, inboard_sign: int = 1):
        """Natural frequencies below omega with the clamp held fixed (undamped)."""
        return self.inboard.internal_count(omega) + self.outboard.internal_count(omega)

    def resonance_frequencies_hz(self, max_frequency_hz: float = 200.0) -> np.ndarray:
        """The damper's resonances below max_frequency_hz (Hz): its natural frequencies with
        the clamp held (undamped), what a shaker test at constant clamp velocity shows as the
        peaks of c_d (IEC 61897; thesis Section 2.2). Four for an asymmetric (4R) damper, two
        for a symmetric (2R) one, where each arm's two coincide."""
        return resonances_from_count(self.internal_count, max_frequency_hz)

    def kinetic_mass(self, omega, clamp_dofs, inboard_sign: int):
        """Mass the damper moves in an undamped mode with real clamp dofs ``(..., 2)``, kg:
        ``Mc W^2 + (h^2 Md + Jc) theta^2 + sum over arms`` of :meth:`DamperArm.kinetic_mass`."""
        q = np.asarray(clamp_dofs, dtype=float)
        out = (self.clamp_mass_kg * q[..., 0] ** 2 + (self.clamp_height_m**2
               * self.suspended_mass_kg + self.clamp_rotary_inertia_kg_m2) * q[..., 1] ** 2)
        for arm, sgn in self.arms(inboard_sign):
            out = out + arm.kinetic_mass(omega, np.stack([q[..., 0], sgn * q[..., 1]], axis=-1))
        return out

    def arm_tips(self, omega, clamp_dofs, inboard_sign: int, undamped: bool = False):
        """Counterweight motion per arm: dict name -> ``(..., 2)`` absolute (u, u') at the tip.

        clamp_dofs: ``(..., 2)`` complex (W m, theta rad). u' is in the arm's outward frame.
        """
        omega = np.asarray(omega, dtype=float)
        eta = 0.0 if undamped else self.messenger_loss_factor
        out = {}
        for name, (arm, sgn) in zip(("inboard", "outboard"), self.arms(inboard_sign)):
            _, tip_map = arm.root_stiffness(omega, eta)
            root = np.stack([clamp_dofs[..., 0], sgn * clamp_dofs[..., 1]], axis=-1)
            out[name] = np.einsum("...ij,...j->...i", tip_map, root)
        return out


@dataclass(frozen=True)
class LumpedDamper:
    """Thesis Chapter 3 damper: clamp mass on the conductor, suspended mass on a spring.

    position_m: m from the span end at x = 0. clamp_mass_kg: Mc, kg. suspended_mass_kg: Md, kg.
    stiffness_n_per_m: k, N/m. damping_n_s_per_m: viscous c, N s/m.
    """

    position_m: float
    clamp_mass_kg: float
    suspended_mass_kg: float
    stiffness_n_per_m: float
    damping_n_s_per_m: float = 0.0
    model = "lumped"

    def _kappa(self, omega, undamped):
        c = 0.0 if undamped else self.damping_n_s_per_m
        return self.stiffness_n_per_m + 1j * omega * c

    def clamp_stiffness(self, omega, inboard_sign: int = 1, undamped: bool = False):
        omega = np.asarray(omega, dtype=float)
        kap = self._kappa(omega, undamped)
        w2 = omega**2
        d = np.zeros(omega.shape + (2, 2), dtype=complex)
        d[..., 0, 0] = kap - w2 * self.clamp_mass_kg - kap**2 / (kap - w2 * self.suspended_mass_kg)
        return d

    def internal_count(self, omega, inboard_sign: int = 1):
        omega = np.asarray(omega, dtype=float)
        return (omega**2 * self.suspended_mass_kg > self.stiffness_n_per_m).astype(np.int64)

    def kinetic_mass(self, omega, clamp_dofs, inboard_sign: int = 1):
        """``Mc W^2 + Md u_s^2`` (kg) for real clamp dofs ``(..., 2)`` of an undamped mode."""
        q = np.asarray(clamp_dofs, dtype=float)
        u = self.suspended_displacement(omega, q, undamped=True).real
        return self.clamp_mass_kg * q[..., 0] ** 2 + self.suspended_mass_kg * u**2

    def suspended_displacement(self, omega, clamp_dofs, undamped: bool = False):
        """Suspended-mass displacement (m) for clamp dofs ``(..., 2)``."""
        omega = np.asarray(omega, dtype=float)
        kap = self._kappa(omega, undamped)
        return kap * clamp_dofs[..., 0] / (kap - omega**2 * self.suspended_mass_kg)


Damper = DoubleBeamDamper | LumpedDamper


def turned_round(clamp_stiffness):
    """The ``(..., 2, 2)`` clamp stiffness of the same damper turned round (placed at the other
    end, its inboard arm towards the other side): theta changes sign, so it is S K S with
    S = diag(1, -1), the coupling terms negated (a new array)."""
    k = np.array(clamp_stiffness, copy=True)
    k[..., 0, 1] *= -1.0
    k[..., 1, 0] *= -1.0
    return k


def distinct_frequencies(frequency_hz, rel: float = 1e-4) -> np.ndarray:
    """Ascending frequencies with those within rel (relative) of the previous one merged (a
    symmetric damper's two arms share their resonances)."""
    out = []
    for x in np.sort(np.asarray(frequency_hz, dtype=float)):
        if not out or x - out[-1] > rel * x:
            out.append(float(x))
    return np.array(out)


def resonances_from_count(count, max_frequency_hz: float, tol_hz: float = 1e-7) -> np.ndarray:
    """Every natural frequency below max_frequency_hz (Hz, ascending, repeated ones repeated)
    from an eigenvalue count ``count(omega)`` (Wittrick-Williams): bisection, none missed."""
    grid = np.linspace(0.0, 2 * np.pi * max_frequency_hz, 801)[1:]
    counts = np.asarray(count(grid))
    out = []
    lo_w, lo_n = 1e-9, 0
    for w, n in zip(grid, counts):
        for j in range(lo_n, int(n)):  # roots j+1 .. n lie in (lo_w, w]
            a, b = lo_w, w
            while (b - a) / (2 * np.pi) > tol_hz:
                m = 0.5 * (a + b)
                if int(count(np.array([m]))[0]) > j:
                    b = m
                else:
                    a = m
            out.append(0.5 * (a + b) / (2 * np.pi))
        lo_w, lo_n = w, int(n)
    return np.array(out)
