"""Fit a double-beam damper's messenger loss factor (and optionally its messenger stiffness) to a
measured forced-response curve (power or impedance against frequency, thesis Chapter 2 test).

Bounded nonlinear least squares (scipy) on the log of the measured quantity: the model is not
convex in these parameters, so cvxpy does not apply; a coarse scan over the loss factor gives
the start.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from sbopt.physics.damper_test import damper_test
from sbopt.physics.dampers import DoubleBeamDamper

__all__ = ["DamperFit", "fit_damper"]


@dataclass(frozen=True)
class DamperFit:
    """messenger_loss_factor, messenger_bending_stiffness_n_m2 (fitted or kept), residual RMS
    in log10, the fitted damper and its model curve."""

    messenger_loss_factor: float
    messenger_bending_stiffness_n_m2: float
    residual_log10_rms: float
    damper: DoubleBeamDamper
    model: np.ndarray


def _with(d: DoubleBeamDamper, eta, ei_scale):
    arms = {k: dataclasses.replace(getattr(d, k), messenger_bending_stiffness_n_m2=getattr(
        d, k).messenger_bending_stiffness_n_m2 * ei_scale) for k in ("inboard", "outboard")}
    return dataclasses.replace(d, messenger_loss_factor=eta, **arms)


def fit_damper(damper: DoubleBeamDamper, frequency_hz, measured, quantity: str = "power",
               velocity_m_s: float = 0.1, fit_stiffness: bool = False) -> DamperFit:
    """quantity: "power" (W at velocity_m_s) or "impedance" (|Z|, N s/m)."""
    if not isinstance(damper, DoubleBeamDamper):
        raise ValueError("only a double-beam damper has a messenger loss factor")
    f = np.asarray(frequency_hz, dtype=float)
    y = np.asarray(measured, dtype=float)
    if np.any(y <= 0) or np.any(~np.isfinite(y)):
        raise ValueError("measured values must be finite and > 0")

    def model(p):
        d = _with(damper, p[0], p[1] if fit_stiffness else 1.0)
        r = damper_test(d, f, velocity_m_s)
        return r.power_w if quantity == "power" else np.abs(r.impedance_n_s_m)

    def resid(p):
        return np.log10(np.maximum(model(p), 1e-300)) - np.log10(y)

    scan = np.geomspace(0.005, 1.0, 30)
    start = scan[int(np.argmin([np.sum(resid([e, 1.0]) ** 2) for e in scan]))]
    p0 = [start, 1.0] if fit_stiffness else [start]
    lo = [1e-4, 0.3][: len(p0)]
    hi = [2.0, 3.0][: len(p0)]
    sol = least_squares(resid, p0, bounds=(lo, hi), x_scale="jac")
    ei_scale = sol.x[1] if fit_stiffness else 1.0
    d = _with(damper, float(sol.x[0]), ei_scale)
    return DamperFit(float(sol.x[0]), d.inboard.messenger_bending_stiffness_n_m2,
                     float(np.sqrt(np.mean(sol.fun**2))), d, model(sol.x))
