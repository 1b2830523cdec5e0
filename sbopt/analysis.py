"""Library API for span analyses, returning tables (pandas) that the CLI and service print.

The physics lives in :mod:`sbopt.physics`; this layer only chooses outputs, names columns with
their units and states the assumptions a result depends on.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sbopt.physics.wind.aeolian import strouhal_frequency_hz, wind_speed_m_s
from sbopt.physics.span_model.dampers import DoubleBeamDamper
from sbopt.physics.span_model.damping import DampingLaw
from sbopt.physics.span_model.modes import modes
from sbopt.physics.span_model.response import DistributedForce, PointForce, harmonic_response
from sbopt.physics.span_model.span import Span, support_label
from sbopt.physics.span_model import strain as _strain

__all__ = ["spectrum_table", "mode_shape_table", "response_table", "default_band_hz",
           "assumptions"]


def default_band_hz(span: Span, wind_min_m_s=1.0, wind_max_m_s=7.0, strouhal_number=0.2):
    """Strouhal frequencies (Hz) of the wind band, default 1-7 m/s at S = 0.2."""
    f = strouhal_frequency_hz([wind_min_m_s, wind_max_m_s], span.conductor.diameter_m,
                              strouhal_number)
    return float(f[0]), float(f[1])


def assumptions(span: Span, damping: DampingLaw | None = None, strain_method="outer-wire",
                peak_to_peak: bool = False) -> dict[str, str]:
    """Modelling assumptions a forced result depends on, as readable text."""
    law = span.conductor_damping if damping is None else damping
    c = span.conductor
    ei = f"EI = {c.bending_stiffness_n_m2:g} N m^2 (span dynamics)"
    if c.min_bending_stiffness_n_m2 is not None:
        ei += f"; EI_min = {c.min_bending_stiffness_n_m2:.4g} N m^2 (clamp strain)"
    if c.max_bending_stiffness_n_m2 is not None:
        ei += f"; EI_max = {c.max_bending_stiffness_n_m2:.4g} N m^2 (no slip)"
    out = {"conductor_damping": law.describe(),
           "conductor_bending_stiffness": ei,
           "supports": f"{support_label(span)} at both "
                       "suspension points; clamp strain from the free-loop slope extracted "
                       "exactly from the field at the support",
           "strain": _strain.describe_method(strain_method, peak_to_peak)
           + ("" if _strain.canonical_method(strain_method) not in _strain.OUTER_WIRE_METHODS
              else f" (d_a = {c.outer_wire_diameter_m * 1e3:.4g} mm, "
              f"E_a = {c.outer_wire_youngs_modulus_pa / 1e9:.4g} GPa)"),
           "amplitudes": "antinode amplitude y_max = max |w(x)| over the span, zero-to-peak; "
                         "Y_b peak-to-peak at 89 mm from the clamp mouth"}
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


def mode_shape_table(span: Span, count: int | None = None,
                     max_frequency_hz: float | None = None, min_frequency_hz: float = 0.0,
                     points: int = 201) -> pd.DataFrame:
    """Mass-normalised mode shapes on a grid: one row per (mode, part, position).

    part: "conductor" (position x from x = 0, m) or "damper_<i>_<arm>" (position from the
    clamp along the arm, m); displacement in m per sqrt(kg) of modal mass.
    """
    ms = modes(span, count=count, max_frequency_hz=max_frequency_hz,
               min_frequency_hz=min_frequency_hz)
    x = np.linspace(0.0, span.length_m, points)
    frames = []
    w = ms.conductor_shape(x)
    for r in range(ms.frequencies_hz.size):
        frames.append(pd.DataFrame({"mode": r + 1, "frequency_hz": ms.frequencies_hz[r],
                                    "part": "conductor", "position_m": x,
                                    "displacement": w[r]}))
    for i, d in enumerate(span.dampers):
        if not isinstance(d, DoubleBeamDamper):
            continue
        for arm_name, arm in (("inboard", d.inboard), ("outboard", d.outboard)):
            xm = np.linspace(0.0, arm.messenger_length_m, 21)
            u = ms.arm_shape(i, arm_name, xm)
            for r in range(ms.frequencies_hz.size):
                frames.append(pd.DataFrame({"mode": r + 1,
                                            "frequency_hz": ms.frequencies_hz[r],
                                            "part": f"damper_{i}_{arm_name}",
                                            "position_m": xm, "displacement": u[r]}))
    return pd.concat(frames, ignore_index=True)


def bare_mode_count(span: Span, max_frequency_hz: float) -> int:
    """Number of modes of the bare span (same supports) up to max_frequency_hz (Hz); the rest
    of the span's modes are damper modes."""
    from sbopt.physics.span_model.modes import natural_frequencies_hz

    return int(natural_frequencies_hz(span.with_dampers(()),
                                      max_frequency_hz=max_frequency_hz).size)


def response_table(span: Span, frequency_hz, force_position_m: float | None = None,
                   force_amplitude_n: float = 1.0, damping: DampingLaw | None = None,
                   strouhal_number: float = 0.2,
                   distributed_n_per_m: float | None = None, strain_method: str = "outer-wire",
                   peak_to_peak: bool = False) -> pd.DataFrame:
    """Forced response per frequency for one harmonic point force (default at mid-span) or,
    with distributed_n_per_m, a uniform load along the span (N/m).

    Columns carry units: amplitudes in m (zero-to-peak), strains in microstrain (zero-to-peak,
    or peak-to-peak with peak_to_peak), Y_b in mm peak-to-peak, powers in W.
    strain_x0/xL: by strain_method (default the outer-layer wire with EI_min); the fymax,
    Poffenberger-Swart and Y_b columns need the conductor's stranding; strain_solid_beam is
    the idealised solid beam with the span's EI; damper_i_clamp_strain is the solid-beam fibre
    (D/2) |w''| of the span model at the damper clamp.
    """
    x_f = 0.5 * span.length_m if force_position_m is None else float(force_position_m)
    load = (PointForce(x_f, force_amplitude_n) if distributed_n_per_m is None
            else DistributedForce(distributed_n_per_m))
    r = harmonic_response(span, frequency_hz, load, damping)
    c = span.conductor
    table = pd.DataFrame({
        "frequency_hz": r.frequency_hz,
        "wind_speed_m_s": wind_speed_m_s(r.frequency_hz, c.diameter_m, strouhal_number),
        "force_point_amplitude_m": np.abs(r.displacement([x_f])[:, 0]),
        "antinode_amplitude_m": r.antinode_amplitude_m,
    })
    table["amplitude_over_diameter"] = table["antinode_amplitude_m"] / c.diameter_m
    k = 2e6 if peak_to_peak else 1e6  # microstrain in the asked convention
    main = r.suspension_strain(strain_method) * k
    table["strain_x0_microstrain"] = main[:, 0]
    table["strain_xL_microstrain"] = main[:, 1]
    if c.has_outer_wire_data:
        table["strain_fymax_microstrain"] = r.suspension_strain("fymax")[:, 0] * k
        table["strain_poffenberger_swart_x0_microstrain"] = \
            r.suspension_strain("poffenberger-swart")[:, 0] * k
        yb = r.bending_amplitude_pp_m()
        table["yb_x0_pp_mm"] = yb[:, 0] * 1e3
        table["yb_xL_pp_mm"] = yb[:, 1] * 1e3
    table["strain_solid_beam_x0_microstrain"] = r.suspension_strain("solid-beam")[:, 0] * k
    for i in range(len(span.dampers)):
        table[f"damper_{i}_clamp_strain_microstrain"] = r.damper_clamp_strain(i) * k
        table[f"damper_{i}_power_w"] = r.damper_power_w(i)
        table[f"damper_{i}_clamp_force_n"] = np.abs(r.clamp_force(i)[:, 0])
        for name, motion in r.counterweights(i).items():
            table[f"damper_{i}_{name}_displacement_m"] = np.abs(motion[:, 0])
    table["input_power_w"] = r.input_power_w
    table["conductor_power_w"] = r.conductor_power_w
    table["conductor_damping_ratio"] = r.damping_ratio
    table["damping_iterations"] = r.iterations
    return table


def ebm_tables(span: Span, curves=None, laws=None, couplings=("one-way", "two-way", "coupled"),
               wind_min_m_s=1.0, wind_max_m_s=7.0, strouhal_number=0.2,
               turbulence_intensity=None, strain_method="outer-wire", with_laws=False):
    """EBM for every (curve, law, coupling): (summary, detail) tables (and, with_laws, the
    power laws used).

    laws: names (:data:`sbopt.physics.wind.self_damping.NAMED_LAWS`, default all of them, the
    field default first) or law objects (a span file's own law, a given power law). Every
    coupling (one-way, undamped-mode two-way, exact coupled) is evaluated at the natural
    frequencies of the span with its dampers in the Strouhal band, so their amplitudes compare
    frequency by frequency. summary: the worst case per combination, with each coupling's
    worst strain over the one-way one (null with a note where the one-way EBM predicts no
    vibration); detail: one row per frequency. The thesis's laboratory law on a span of line
    length warns (:func:`sbopt.physics.wind.self_damping.warn_if_laboratory_law`).
    """
    from sbopt.physics.wind.ebm import ebm_coupled, ebm_one_way, ebm_two_way
    from sbopt.physics.span_model.modes import natural_frequencies_hz
    from sbopt.physics.wind.self_damping import (FIELD_DEFAULT_LAW, NAMED_LAWS, as_power_law,
                                                 self_damping_law, warn_if_laboratory_law)
    from sbopt.physics.wind.wind_power import CURVES, curve

    curves = list(CURVES) if curves is None else list(curves)
    laws = ([FIELD_DEFAULT_LAW, *[n for n in NAMED_LAWS if n != FIELD_DEFAULT_LAW]]
            if laws is None else list(laws))
    c = span.conductor
    law_objs = [self_damping_law(x, c) if isinstance(x, str) else as_power_law(x, c)
                for x in laws]
    from dataclasses import replace

    seen = set()
    for i, law in enumerate(law_objs):
        warn_if_laboratory_law(law, span.length_m)
        if law.name in seen:  # a span file's own law beside the named ones
            law_objs[i] = law = replace(law, name=f"{law.name} (span file)")
        seen.add(law.name)
    lo, hi = default_band_hz(span, wind_min_m_s, wind_max_m_s, strouhal_number)
    freqs = natural_frequencies_hz(span, max_frequency_hz=hi, min_frequency_hz=lo)
    detail, summary = [], []
    for cname in curves:
        wc = curve(cname, turbulence_intensity if cname.startswith("cigre") else None)
        for law in law_objs:
            lname = law.name
            results = {}
            if "one-way" in couplings:
                results["one-way"] = ebm_one_way(span, freqs, wc, law, strain_method)
            if "two-way" in couplings:
                results["two-way"] = ebm_two_way(span, wc, law, lo, hi, strain_method)
            if "coupled" in couplings:
                results["coupled"] = ebm_coupled(span, freqs, wc, law, strain_method)
            for coupling, r in results.items():
                t = pd.DataFrame({
                    "curve": cname, "law": lname, "coupling": coupling,
                    "frequency_hz": r.frequency_hz,
                    "wind_speed_m_s": wind_speed_m_s(r.frequency_hz, c.diameter_m,
                                                     strouhal_number),
                    "amplitude_over_diameter": r.amplitude_m / c.diameter_m,
                    "strain_x0_microstrain": r.clamp_strain[:, 0] * 1e6,
                    "strain_xL_microstrain": r.clamp_strain[:, 1] * 1e6,
                    "strain_fymax_microstrain": r.fymax_strain * 1e6,
                    "wind_power_w": r.wind_power_w, "self_damping_w": r.self_damping_w,
                    "amplitude_at_curve_limit": r.at_curve_limit,
                    "amplitude_below_curve_data": r.below_curve_data})
                for j in range(r.damper_power_w.shape[1]):
                    t[f"damper_{j}_power_w"] = r.damper_power_w[:, j]
                    t[f"damper_{j}_clamp_strain_microstrain"] = r.damper_clamp_strain[:, j] * 1e6
                detail.append(t)
                k = int(np.argmax(np.max(r.clamp_strain, axis=1)))
                summary.append({
                    "curve": cname, "law": lname, "coupling": coupling,
                    "self_damping_k": law.k, "self_damping_k_units": law.k_units,
                    "max_amplitude_over_diameter": float(t["amplitude_over_diameter"].max()),
                    "max_clamp_strain_microstrain": float(np.max(r.clamp_strain) * 1e6),
                    "at_frequency_hz": float(r.frequency_hz[k]),
                    "max_fymax_strain_microstrain": float(t["strain_fymax_microstrain"].max()),
                    "max_damper_clamp_strain_microstrain":
                        float(np.max(r.damper_clamp_strain) * 1e6)
                        if r.damper_clamp_strain.size else 0.0,
                    "max_damper_power_w": float(np.max(r.damper_power_w))
                    if r.damper_power_w.size else 0.0,
                    "curve_valid_range_a_over_d": "{:g}-{:g}".format(*wc.valid_range),
                    "frequencies_at_curve_limit": int(np.sum(r.at_curve_limit)),
                    "frequencies_below_curve_data": int(np.sum(r.below_curve_data))})
    summary = pd.DataFrame(summary)
    if "one-way" in couplings:
        one = summary[summary.coupling == "one-way"].set_index(["curve", "law"])
        o = one["max_clamp_strain_microstrain"]
        for other in [c for c in ("two-way", "coupled") if c in couplings]:
            key = other.replace("-", "_")
            t = summary[summary.coupling == other].set_index(["curve", "law"])[
                "max_clamp_strain_microstrain"]
            ratio = (t / o.where(o > 0)).rename(f"{key}_over_one_way_strain")  # NaN: n/a
            note = pd.Series(np.where(o > 0, "", np.where(
                t > 0, "n/a: the one-way EBM predicts no vibration (wind never beats the losses)",
                "n/a: neither coupling predicts vibration")), index=o.index,
                name=f"{key}_over_one_way_note")
            summary = summary.join(ratio, on=["curve", "law"]).join(note, on=["curve", "law"])
    detail = pd.concat(detail, ignore_index=True)
    return (summary, detail, law_objs) if with_laws else (summary, detail)


def damper_test_table(damper, frequency_hz, velocity_m_s=0.1):
    """Virtual forced-response test of one damper: (table, resonances Hz)."""
    from sbopt.physics.span_model.damper_test import damper_test

    r = damper_test(damper, frequency_hz, velocity_m_s)
    table = pd.DataFrame({
        "frequency_hz": r.frequency_hz, "clamp_force_n": np.abs(r.force_n),
        "impedance_n_s_m": np.abs(r.impedance_n_s_m),
        "impedance_phase_deg": np.degrees(np.angle(r.impedance_n_s_m)),
        "power_w": r.power_w, "c_eq_n_s_m": r.c_eq_n_s_m})
    return table, r.resonances_hz
