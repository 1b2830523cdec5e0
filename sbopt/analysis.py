"""Library API for span analyses, returning tables (pandas) that the CLI and service print.

The physics lives in :mod:`sbopt.physics`; this layer only chooses outputs, names columns with
their units and states the assumptions a result depends on.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sbopt.physics.aeolian import strouhal_frequency_hz, wind_speed_m_s
from sbopt.physics.conductor import bare_span_frequencies_hz
from sbopt.physics.dampers import DoubleBeamDamper
from sbopt.physics.damping import DampingLaw
from sbopt.physics.modes import modes
from sbopt.physics.response import PointForce, harmonic_response
from sbopt.physics.span import Span

__all__ = ["spectrum_table", "response_table", "default_band_hz", "assumptions"]


def default_band_hz(span: Span, wind_min_m_s=1.0, wind_max_m_s=7.0, strouhal_number=0.2):
    """Strouhal frequencies (Hz) of the wind band, default 1-7 m/s at S = 0.2."""
    f = strouhal_frequency_hz([wind_min_m_s, wind_max_m_s], span.conductor.diameter_m,
                              strouhal_number)
    return float(f[0]), float(f[1])


def assumptions(span: Span, damping: DampingLaw | None = None) -> dict[str, str]:
    """Modelling assumptions a forced result depends on, as readable text."""
    law = span.conductor_damping if damping is None else damping
    out = {"conductor_damping": law.describe(),
           "conductor_bending_stiffness": f"EI = {span.conductor.bending_stiffness_n_m2:g} N m^2",
           "supports": "pinned at both suspension points (strain at the clamps from the "
                       "exact boundary layer of the free-loop slope)"}
    for i, d in enumerate(span.dampers):
        if isinstance(d, DoubleBeamDamper):
            out[f"damper_{i}"] = (f"double-beam, messenger loss factor {d.messenger_loss_factor:g} "
                                  "(assumed unless calibrated)")
        else:
            out[f"damper_{i}"] = f"lumped, viscous {d.damping_n_s_per_m:g} N s/m"
    return out


def spectrum_table(span: Span, count: int | None = None, max_frequency_hz: float | None = None,
                   min_frequency_hz: float = 0.0) -> pd.DataFrame:
    """Natural frequencies with the share of modal mass in each damper."""
    ms = modes(span, count=count, max_frequency_hz=max_frequency_hz,
               min_frequency_hz=min_frequency_hz)
    table = pd.DataFrame({"mode": np.arange(1, ms.frequencies_hz.size + 1),
                          "frequency_hz": ms.frequencies_hz})
    if span.dampers:
        frac = ms.damper_mass_fraction()
        for i in range(frac.shape[1]):
            table[f"damper_{i}_mass_share"] = frac[:, i]
    return table


def bare_mode_count(span: Span, max_frequency_hz: float) -> int:
    """Number of bare-span modes up to max_frequency_hz (Hz); the rest are damper modes."""
    n = 1
    while bare_span_frequencies_hz(span.conductor, span.length_m, span.tension_n, n) \
            <= max_frequency_hz:
        n += 1
    return n - 1


def response_table(span: Span, frequency_hz, force_position_m: float | None = None,
                   force_amplitude_n: float = 1.0, damping: DampingLaw | None = None,
                   strouhal_number: float = 0.2) -> pd.DataFrame:
    """Forced response per frequency for one harmonic point force (default at mid-span).

    Columns carry units: amplitudes in m (zero-to-peak), strains in microstrain, powers in W.
    """
    x_f = 0.5 * span.length_m if force_position_m is None else float(force_position_m)
    r = harmonic_response(span, frequency_hz, PointForce(x_f, force_amplitude_n), damping)
    c = span.conductor
    table = pd.DataFrame({
        "frequency_hz": r.frequency_hz,
        "wind_speed_m_s": wind_speed_m_s(r.frequency_hz, c.diameter_m, strouhal_number),
        "force_point_amplitude_m": np.abs(r.displacement([x_f])[:, 0]),
        "antinode_amplitude_m": r.antinode_amplitude_m,
    })
    table["amplitude_over_diameter"] = table["antinode_amplitude_m"] / c.diameter_m
    bl = r.suspension_strain("boundary-layer") * 1e6
    fy = r.suspension_strain("fymax") * 1e6
    table["strain_x0_microstrain"] = bl[:, 0]
    table["strain_xL_microstrain"] = bl[:, 1]
    table["strain_fymax_microstrain"] = fy[:, 0]
    if c.outer_wire_diameter_m is not None:
        table["strain_poffenberger_swart_x0_microstrain"] = \
            r.suspension_strain("poffenberger-swart")[:, 0] * 1e6
    for i in range(len(span.dampers)):
        table[f"damper_{i}_clamp_strain_microstrain"] = r.damper_clamp_strain(i) * 1e6
        table[f"damper_{i}_power_w"] = r.damper_power_w(i)
        table[f"damper_{i}_clamp_force_n"] = np.abs(r.clamp_force(i)[:, 0])
    table["input_power_w"] = r.input_power_w
    table["conductor_power_w"] = r.conductor_power_w
    table["conductor_damping_ratio"] = r.damping_ratio
    table["damping_iterations"] = r.iterations
    return table
