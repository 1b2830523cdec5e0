"""Modal superposition (thesis Eqs 3.50 and 4.62-4.69): a second, approximate forced solver.

The exact modes of the undamped span (mass-normalised, :func:`sbopt.physics.span_model.modes.modes`)
are superposed with one of two diagonal damping models:

- ``"viscous"``: thesis Eq 4.68, ``q_r = F_r / (omega_r^2 - omega^2 + 2 i zeta omega_r omega)``;
- ``"hysteretic"``: ``q_r = F_r / (omega_r^2 (1 + i eta) - omega^2)``, exact when every stiffness
  (conductor T and EI, messenger EmIm) carries the same loss factor eta.

With truncation it converges to the direct solution (:mod:`sbopt.physics.span_model.response`) only
for proportional damping; a damper with its own loss factor is non-proportional and diagonal modal
damping then misses the exact response (a median 14 % and up to 250 % on the 585 kcmil
indoor case of thesis Section 3.3.2).
"""

from __future__ import annotations

import numpy as np

from sbopt.physics.span_model.modes import ModeSet

__all__ = ["modal_displacement"]


def modal_displacement(modeset: ModeSet, frequency_hz, forces, x_m, damping_ratio=0.0,
                       model: str = "viscous", n_modes: int | None = None) -> np.ndarray:
    """Conductor displacement ``(F, P)`` (m, complex) by modal superposition.

    frequency_hz: ``(F,)`` Hz. forces: sequence of objects with position_m (m) and
    amplitude_n (N). x_m: output positions (m). damping_ratio: zeta (scalar or per mode);
    for model "hysteretic" eta = 2 zeta. n_modes: use only the lowest n_modes.
    """
    n = modeset.frequencies_hz.size if n_modes is None else int(n_modes)
    if n > modeset.frequencies_hz.size:
        raise ValueError(f"only {modeset.frequencies_hz.size} modes available, asked for {n}")
    wr = modeset.omega[:n]
    w = 2.0 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))[:, None]
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), wr.shape)
    if model == "viscous":
        den = wr**2 - w**2 + 2j * zeta * wr * w
    elif model == "hysteretic":
        den = wr**2 * (1.0 + 2j * zeta) - w**2
    else:
        raise ValueError(f"unknown modal damping model {model!r}; use viscous or hysteretic")
    modal_force = np.zeros(n)
    for force in forces:
        phi = modeset.conductor_shape([force.position_m])[:n, 0]
        modal_force = modal_force + phi * force.amplitude_n
    q = modal_force[None, :] / den  # (F, n)
    shapes = modeset.conductor_shape(x_m)[:n]  # (n, P)
    return q @ shapes
