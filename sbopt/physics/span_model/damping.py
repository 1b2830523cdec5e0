"""Conductor self-damping, expressed as a loss factor on T and EI.

Complex stiffness ``T (1 + i eta)``, ``EI (1 + i eta)`` with ``eta = 2 zeta`` gives every bare mode
the damping ratio ``zeta`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ConstantDamping", "ThesisSelfDamping", "DampingLaw"]


@dataclass(frozen=True)
class ConstantDamping:
    """A constant conductor damping ratio ``zeta`` (dimensionless, >= 0)."""

    ratio: float = 0.006
    amplitude_dependent = False

    def damping_ratio(self, frequency_hz, amplitude_pp_over_d, tension_n):
        """zeta (dimensionless); the arguments are ignored."""
        return np.full(np.shape(frequency_hz), float(self.ratio))

    def describe(self) -> str:
        return f"constant damping ratio zeta = {self.ratio:g}"


@dataclass(frozen=True)
class ThesisSelfDamping:
    """The thesis's regression, Eq 2.8: ``zeta = C f^alpha Y^beta / T^gamma``.

    f in Hz, Y = peak-to-peak amplitude / D (dimensionless), T in newtons (in kN it gives
    zeta ~ 2300). Fitted on Drake at 10-40 % RTS.
    """

    c: float = 20760.0
    alpha: float = 1.406
    beta: float = 0.298
    gamma: float = 1.835
    amplitude_dependent = True

    def damping_ratio(self, frequency_hz, amplitude_pp_over_d, tension_n):
        """zeta (dimensionless). frequency_hz: Hz. amplitude_pp_over_d: Y_pp/D. tension_n: N."""
        f = np.asarray(frequency_hz, dtype=float)
        y = np.asarray(amplitude_pp_over_d, dtype=float)
        return self.c * f**self.alpha * y**self.beta / float(tension_n) ** self.gamma

    def describe(self) -> str:
        return (
            f"thesis Eq 2.8 zeta = {self.c:g} f^{self.alpha:g} Y^{self.beta:g} / T^{self.gamma:g} "
            "(f Hz, Y peak-to-peak/D, T N)"
        )


DampingLaw = ConstantDamping | ThesisSelfDamping
