"""Fit a double-beam damper to what a test or a datasheet gives.

- :func:`fit_damper`: the messenger loss factor (and optionally the messenger stiffness) to a
  measured forced-response curve (power or impedance against frequency at a clamp velocity,
  the IEC 61897 / thesis Chapter 2 test).
- :func:`fit_datasheet`: the messenger stiffness EmIm and the counterweights' rotary inertias
  to the resonance frequencies a datasheet gives, with the counterweight masses and
  clamp-to-counterweight lengths (and the total mass, or the messenger's mass per length).

Bounded nonlinear least squares (scipy) on logs: the models are not convex in these
parameters, so cvxpy does not apply; a coarse scan gives the start.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from sbopt.physics.span_model.damper_test import damper_test
from sbopt.physics.span_model.dampers import DoubleBeamDamper, distinct_frequencies

__all__ = ["DamperFit", "fit_damper", "DatasheetFit", "fit_datasheet"]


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


@dataclass(frozen=True)
class DatasheetFit:
    """The fitted damper, its resonances (Hz, distinct, ascending) against the given ones and
    the residual (RMS of log10 of the frequency ratios)."""

    damper: DoubleBeamDamper
    resonances_hz: np.ndarray
    given_hz: np.ndarray
    residual_log10_rms: float


def fit_datasheet(resonances_hz, inboard_mass_kg: float, outboard_mass_kg: float,
                  inboard_length_m: float, outboard_length_m: float,
                  messenger_mass_per_length_kg_m: float, clamp_height_m: float,
                  messenger_loss_factor: float = 0.1) -> DatasheetFit:
    """A double-beam damper whose resonances (clamp held) match the datasheet's.

    resonances_hz: the datasheet's resonance frequencies, Hz: four for a 4R damper, two for a
    2R one (equal arms: inboard and outboard masses and lengths equal). Fitted: one messenger
    EmIm (N m^2, the same cable both sides) and each counterweight's rotary inertia (kg m^2).
    Masses kg, lengths m (clamp to counterweight centre).
    """
    from sbopt.physics.span_model.dampers import DamperArm

    given = np.sort(np.asarray(resonances_hz, dtype=float))
    if given.size not in (2, 4) or np.any(~np.isfinite(given)) or np.any(given <= 0):
        raise ValueError("resonance_frequencies: give 4 (a 4R damper) or 2 (a 2R damper) "
                         "positive frequencies in Hz")
    symmetric = (inboard_mass_kg == outboard_mass_kg and inboard_length_m == outboard_length_m)
    if given.size == 2 and not symmetric:
        raise ValueError("two resonances describe a symmetric (2R) damper: give equal inboard "
                         "and outboard masses and lengths, or four resonances")
    for name, v in (("inboard.mass", inboard_mass_kg), ("outboard.mass", outboard_mass_kg),
                    ("inboard.messenger_length", inboard_length_m),
                    ("outboard.messenger_length", outboard_length_m),
                    ("messenger_mass_per_length", messenger_mass_per_length_kg_m)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be > 0, got {v}")
    f_max = 3.0 * given[-1]

    def damper(p):
        ei, j_in, j_out = np.exp(p[0]), np.exp(p[1]), np.exp(p[-1])
        arm = lambda m, j, length: DamperArm(m, j, length, ei, messenger_mass_per_length_kg_m)
        return DoubleBeamDamper(0.0, clamp_height_m, arm(inboard_mass_kg, j_in, inboard_length_m),
                                arm(outboard_mass_kg, j_out, outboard_length_m),
                                messenger_loss_factor=messenger_loss_factor)

    def resid(p):
        f = distinct_frequencies(damper(p).resonance_frequencies_hz(f_max))
        out = np.full(given.size, 2.0)  # a missing resonance costs a factor 100
        n = min(f.size, given.size)
        out[:n] = np.log10(f[:n] / given[:n])
        return out

    # start: the cantilever-with-tip-mass closed form scale EI ~ (2 pi f1)^2 m L^3 / 3
    m_ref, l_ref = max(inboard_mass_kg, outboard_mass_kg), max(inboard_length_m,
                                                               outboard_length_m)
    ei0 = (2 * np.pi * given[0]) ** 2 * m_ref * l_ref**3 / 3.0
    best = None
    for ei_f in (0.5, 1.0, 2.0):
        for j_f in (0.1, 0.5, 2.0):
            p = [np.log(ei0 * ei_f), np.log(j_f * m_ref * l_ref**2 * 0.1)]
            if not symmetric:
                p.append(p[1])
            r = float(np.sum(resid(p) ** 2))
            if best is None or r < best[0]:
                best = (r, p)
    sol = least_squares(resid, best[1], x_scale=1.0, diff_step=1e-6)
    d = damper(sol.x)
    f = distinct_frequencies(d.resonance_frequencies_hz(f_max))[: given.size]
    return DatasheetFit(d, f, given, float(np.sqrt(np.mean(sol.fun**2))))
