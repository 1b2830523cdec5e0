"""Span analysis commands: modes, response, ebm, damper-test, calibrate."""

from __future__ import annotations

import io
import json
import sys

import numpy as np

from sbopt.analysis import assumptions, bare_mode_count, default_band_hz, response_table, \
    spectrum_table
from sbopt.cli.common import (MAX_MODES, UsageError, check_records, check_strain_method, count,
                              damping_option, emit, positive, read_csv, strain_options,
                              table_out)
from sbopt.io.span_file import load_span
from sbopt.store.atomic import write_bytes_atomic, write_text_atomic

MAX_FORCE_N = 1.0e4
"""Largest harmonic point force of `sbopt response` (N): the model is linear, so larger
forces only scale the output into overflow."""


def _cmd_modes(args) -> int:
    span = load_span(args.span)
    if args.count is None and args.max_frequency is None:
        raise UsageError("give --count N or --max-frequency HZ")
    if args.max_frequency is not None and args.max_frequency <= args.min_frequency:
        raise UsageError("--max-frequency must exceed --min-frequency")
    if args.max_frequency is not None:  # about 2 L f / c modes below f (c the string speed)
        c = np.sqrt(span.tension_n / span.conductor.mass_per_length_kg_m)
        n_est = 2.0 * span.length_m * (args.max_frequency - args.min_frequency) / c
        if n_est > MAX_MODES:
            raise UsageError(f"about {n_est:.0f} natural frequencies lie in that band, more than "
                             f"{MAX_MODES} at once; narrow it with --min-frequency")
    table = spectrum_table(span, count=args.count, max_frequency_hz=args.max_frequency,
                           min_frequency_hz=args.min_frequency)
    if args.shapes:
        from sbopt.analysis import mode_shape_table

        shapes = mode_shape_table(span, count=args.count, max_frequency_hz=args.max_frequency,
                                  min_frequency_hz=args.min_frequency)
        write_text_atomic(args.shapes, shapes.to_csv(index=False))
    if args.json:
        emit(json.dumps({"frequencies_hz": table["frequency_hz"].tolist()}) + "\n", args.output)
        return 0
    top = float(table["frequency_hz"].iloc[-1]) if len(table) else args.min_frequency
    n_bare = bare_mode_count(span, top)
    from sbopt.physics.span_model.span import support_label

    lines = [f"# {args.span}: {span.length_m:g} m, {span.tension_n:g} N, "
             f"{len(span.dampers)} damper(s), supports "
             f"{support_label(span)}",
             f"# {len(table)} natural frequencies (undamped, complete: Wittrick-Williams count)",
             f"# the bare span has {n_bare} modes up to {top:.4f} Hz",
             "# damper_i_mass_share: share of the mode's modal mass moving in damper i", ""]
    emit("\n".join(lines) + table.to_string(index=False, float_format=lambda v: f"{v:.6f}")
          + "\n", args.output)
    return 0


def _cmd_response(args) -> int:
    span = load_span(args.span)
    lo, hi = default_band_hz(span)
    f_lo = args.from_hz if args.from_hz is not None else lo
    f_hi = args.to_hz if args.to_hz is not None else hi
    if f_hi <= f_lo:
        raise UsageError("--to-hz must exceed --from-hz")
    if args.points < 1:
        raise UsageError("--points must be >= 1")
    x_f = 0.5 * span.length_m if args.force_position is None else args.force_position
    if not 0 < x_f < span.length_m:
        raise UsageError(f"--force-position must lie inside the span (0, {span.length_m:g}) m")
    freqs = np.linspace(f_lo, f_hi, args.points)
    if args.distributed is not None and (not np.isfinite(args.distributed) or
                                         args.distributed <= 0):
        raise UsageError("--distributed must be a positive load in N/m")
    check_strain_method(span, args.strain_method)
    if args.force_amplitude > MAX_FORCE_N:
        raise UsageError(f"--force-amplitude {args.force_amplitude:g} N: at most {MAX_FORCE_N:g} N "
                         "(the response is linear in the force; the thesis uses 1 N)")
    table = response_table(span, freqs, x_f, args.force_amplitude, args.damping,
                           distributed_n_per_m=args.distributed,
                           strain_method=args.strain_method, peak_to_peak=args.peak_to_peak)
    notes = assumptions(span, args.damping, args.strain_method, args.peak_to_peak)
    notes["force"] = (f"{args.force_amplitude:g} N harmonic point force at x = {x_f:g} m"
                      if args.distributed is None else
                      f"uniform {args.distributed:g} N/m along the span, in phase")
    if args.format == "json":
        body = {"assumptions": notes, **{k: table[k].tolist() for k in table.columns}}
        emit(json.dumps(body) + "\n", args.output)
    elif args.format == "csv":
        head = "".join(f"# {k}: {v}\n" for k, v in notes.items())
        emit(head + table.to_csv(index=False), args.output)
    else:
        head = "".join(f"# {k}: {v}\n" for k, v in notes.items())
        emit(head + table.to_string(index=False, float_format=lambda v: f"{v:.5g}") + "\n",
              args.output)
    return 0


def _span_conditions(span) -> dict:
    from sbopt.physics.span_model.tension import span_conditions

    c = span_conditions(span.conductor, span.length_m, span.tension_n, span.terrain_category)
    return {"tension": c["tension"], "tb273": f"{c['tb273_verdict']} (terrain category "
            f"{c['tb273_terrain_category']}, undamped limit H/w "
            f"{c['tb273_undamped_limit_h_over_w_m']:.0f} m, damped "
            f"{c['tb273_damped_limit_h_over_w_m']:.0f} m"
            + (f"; {c['tb273_note']}" if "tb273_note" in c else "") + ")"}


def _ebm_laws(args, span, span_law_given):
    """The self-damping laws of `sbopt ebm` (names or law objects) from --law."""
    from sbopt.physics.wind.self_damping import FIELD_DEFAULT_LAW, K_UNITS, NAMED_LAWS, power_law

    extra = [o for o in ("k", "l", "m", "n") if getattr(args, o) is not None]
    if args.law != "power-law" and (extra or args.k_units is not None):
        raise UsageError("--k, --l, --m, --n and --k-units apply only with --law power-law")
    if args.law == "all":
        return [FIELD_DEFAULT_LAW, *[n for n in NAMED_LAWS if n != FIELD_DEFAULT_LAW]] + (
            [span.conductor_damping] if span_law_given else [])
    if args.law == "span":
        if not span_law_given:
            raise UsageError("--law span: the span file gives no [conductor_damping] law (the "
                             f"energy balance's default is the field law {FIELD_DEFAULT_LAW})")
        return [span.conductor_damping]
    if args.law == "power-law":
        if len(extra) != 4:
            raise UsageError("--law power-law needs --k, --l, --m and --n (P/L = k y^l f^m / "
                             "T^n; --k-units says in which units k is given)")
        units = args.k_units or "SI"
        if units not in K_UNITS:
            raise UsageError(f"--k-units must be one of {', '.join(K_UNITS)}, got {units!r}")
        try:
            return [power_law(args.k, args.l, args.m, args.n, span.conductor, units,
                              note="given on the command line")]
        except ValueError as exc:
            raise UsageError(f"--k: {exc}") from None
    if args.law not in NAMED_LAWS:
        raise UsageError("--law must be all, span, power-law or one of " + ", ".join(NAMED_LAWS))
    return [args.law]


EBM_BALANCES_PER_S = 8000.0
"""Energy balances (a mode x a curve x a law x a coupling) per second on one process, measured
on a 400 m Drake span with every curve, law and coupling (a 2-core machine)."""
EBM_MAX_SECONDS = 60.0
"""Longest `sbopt ebm` run started without --allow-large (s)."""


def _ebm_seconds(span, args, n_curves: int, n_laws: int, n_couplings: int):
    """(estimated seconds, bare-span modes in the band) of an `sbopt ebm` run: the taut
    string's modes between the band's Strouhal frequencies."""
    import math

    c = math.sqrt(span.tension_n / span.conductor.mass_per_length_kg_m)
    band_hz = args.strouhal * (args.wind_max - args.wind_min) / span.conductor.diameter_m
    modes = band_hz * 2.0 * span.length_m / c + 1.0
    return modes * n_curves * n_laws * n_couplings / EBM_BALANCES_PER_S, modes


def _cmd_ebm(args) -> int:
    from sbopt.analysis import ebm_tables
    from sbopt.io.span_file import damping_given, load_toml
    from sbopt.physics.span_model.span import support_label
    from sbopt.physics.span_model.strain import describe_method
    from sbopt.physics.wind.wind_power import CURVES

    span = load_span(args.span)
    curves = None if args.curve == "all" else [args.curve]
    if curves and curves[0] not in CURVES:
        raise UsageError(f"--curve must be all or one of {', '.join(CURVES)}")
    laws = _ebm_laws(args, span, damping_given(load_toml(args.span)))
    couplings = {"all": ("one-way", "two-way", "coupled"),
                 "both": ("one-way", "two-way")}.get(args.coupling, (args.coupling,))
    if args.wind_max <= args.wind_min:
        raise UsageError("--wind-max must exceed --wind-min")
    check_strain_method(span, args.strain_method)
    iu, iu_note = _turbulence_option(span, args.turbulence, args.height, args.turbulence_model)
    seconds, modes = _ebm_seconds(span, args, len(curves or CURVES), len(laws), len(couplings))
    if seconds > EBM_MAX_SECONDS and not args.allow_large:
        raise UsageError(
            f"the energy balance is estimated at {seconds:.0f} s (about {modes:.0f} modes in "
            f"{args.wind_min:g}-{args.wind_max:g} m/s x {len(curves or CURVES)} curve(s) x "
            f"{len(laws)} law(s) x {len(couplings)} coupling(s), at {EBM_BALANCES_PER_S:g} "
            f"balances/s), over {EBM_MAX_SECONDS:g} s: narrow the wind band, choose --curve, "
            "--law or --coupling, or pass --allow-large to run it anyway")
    summary, detail, used = ebm_tables(span, curves, laws, couplings, args.wind_min,
                                       args.wind_max, args.strouhal, iu, args.strain_method,
                                       with_laws=True)
    notes = {"frequencies": "the natural frequencies of the span with its dampers in the "
                            f"Strouhal band {args.wind_min:g}-{args.wind_max:g} m/s",
             **{f"self_damping {law.name}": law.describe().split(": ", 1)[1] for law in used},
             "strain": describe_method(args.strain_method),
             "couplings": "one-way: the bare standing wave drives the dampers (classical); "
                          "two-way: the undamped modes with the dampers in (exact only as the "
                          "dampers' loss tends to 0); coupled: the exact damped resonant shape "
                          "with the dampers, loop amplitudes from its envelope, the worst of "
                          "the resonant roots within a mode spacing",
             "supports": support_label(span),
             **_span_conditions(span),
             "turbulence": iu_note,
             "curve_range": "no curve is extrapolated above its valid range of A/D (where its "
                            "data or fit stops): where the wind still beats the losses there "
                            "the amplitude is reported at that limit and counted in "
                            "frequencies_at_curve_limit (a lower bound: outside the curve's "
                            "data); frequencies_below_curve_data counts amplitudes below its "
                            "first point (its first segment extended)"}
    table_out(detail if args.detail else summary, args.format, args.output, notes)
    return 0


def _turbulence_option(span, text, height_m, model=None):
    """--turbulence (a number, or "terrain", the default, by --turbulence-model, with
    --height for en-1991-1-4) -> (Iu or None, note)."""
    from sbopt.physics.wind.turbulence import turbulence_from_terrain

    cigre = "applies to the cigre curves only (the others are measured with their own turbulence)"
    text = "terrain" if text is None else text
    if text == "terrain":
        model = model or "tb273"
        if model == "tb273" and height_m is not None:
            raise UsageError("--height applies with --turbulence-model en-1991-1-4 only (the "
                             "default tb273 model takes TB 273's typical intensity and no "
                             "height)")
        if model == "en-1991-1-4" and height_m is None:
            raise UsageError("--turbulence-model en-1991-1-4 needs --height: the conductor's "
                             "mean height above ground in m")
        try:
            est = turbulence_from_terrain(span.terrain_category, height_m, model)
        except ValueError as exc:
            raise UsageError(f"--turbulence: {exc}") from None
        return est.intensity, est.describe() + "; " + cigre
    if height_m is not None or model is not None:
        raise UsageError("--height and --turbulence-model apply only with --turbulence terrain")
    try:
        iu = float(text)
    except ValueError:
        raise UsageError(f"--turbulence must be a number (e.g. 0.15; 0 for smooth flow) or "
                         f"terrain, got {text!r}") from None
    if not 0 <= iu < 1:
        raise UsageError(f"--turbulence must be a fraction in [0, 1) (0.15 means 15 %), got {text}")
    if iu == 0:
        return iu, "smooth flow (Iu = 0 as given); " + cigre
    return iu, f"Iu = {iu:g} as given; " + cigre


def _cmd_damper_test(args) -> int:
    from sbopt.analysis import damper_test_table

    span = load_span(args.span)
    if not 0 <= args.damper < len(span.dampers):
        raise UsageError(f"--damper must be 0..{len(span.dampers) - 1} (the span has "
                         f"{len(span.dampers)} damper(s))")
    if args.to_hz <= args.from_hz or args.points < 3:
        raise UsageError("need --to-hz > --from-hz and --points >= 3")
    f = np.geomspace(args.from_hz, args.to_hz, args.points)
    table, res = damper_test_table(span.dampers[args.damper], f, args.velocity)
    notes = {"clamp": f"driven in translation at {args.velocity:g} m/s, rotation held",
             "resonances_hz": ", ".join(f"{x:.3f}" for x in res)}
    if args.plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            raise UsageError("--plot needs matplotlib (a dependency of sbopt): reinstall "
                             "sbopt") from None
        fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        ax[0].loglog(table.frequency_hz, table.c_eq_n_s_m)
        for x in res:
            ax[0].axvline(x, color="k", lw=0.6, ls=":")
        ax[0].set_ylabel("equivalent viscous c_d, N s/m")
        ax[1].semilogx(table.frequency_hz, table.impedance_phase_deg)
        ax[1].set_ylabel("impedance phase, deg")
        ax[1].set_xlabel("frequency, Hz")
        ax[0].set_title(f"Virtual damper test at {args.velocity:g} m/s (Eq 2.2)")
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120)
        write_bytes_atomic(args.plot, buf.getvalue())
    table_out(table, args.format, args.output, notes)
    return 0


def _calibrate_datasheet(args, digest, stamp) -> str:
    """`sbopt calibrate damper DATASHEET.toml`: a damper file from a datasheet."""
    from sbopt.calibration.damper import fit_datasheet
    from sbopt.io.span_file import _Reader, damper_to_table, read_toml, toml_table

    raw = read_toml(args.data)
    r = _Reader(args.data)
    r.keys(raw, "", {"datasheet"})
    ds = r.table(raw, "datasheet", "")
    r.keys(ds, "datasheet.", {"name", "resonance_frequencies", "clamp_height", "total_mass",
                              "messenger_mass_per_length", "messenger_loss_factor", "inboard",
                              "outboard"})
    arms = {}
    for arm in ("inboard", "outboard"):
        t = r.table(ds, arm, "datasheet.")
        r.keys(t, f"datasheet.{arm}.", {"mass", "messenger_length"})
        arms[arm] = (r.number(t, "mass", f"datasheet.{arm}.", "kg"),
                     r.number(t, "messenger_length", f"datasheet.{arm}.", "m"))
    length = arms["inboard"][1] + arms["outboard"][1]
    mm = r.number(ds, "messenger_mass_per_length", "datasheet.", "kg/m", required=False)
    total = r.number(ds, "total_mass", "datasheet.", "kg", required=False)
    if (mm is None) == (total is None):
        r.fail("datasheet.total_mass", "give exactly one of total_mass (kg; the messenger's mass "
               "per length follows) or messenger_mass_per_length (kg/m)")
    if mm is None:
        mm = (total - arms["inboard"][0] - arms["outboard"][0]) / length
        if mm <= 0:
            r.fail("datasheet.total_mass", f"{total:g} kg is not more than the counterweights' "
                   f"{arms['inboard'][0] + arms['outboard'][0]:g} kg")
    freqs = ds.get("resonance_frequencies")
    if not isinstance(freqs, list) or not all(isinstance(v, (int, float)) and not
                                              isinstance(v, bool) for v in freqs):
        r.fail("datasheet.resonance_frequencies", "must be a list of 4 (4R) or 2 (2R) "
               "frequencies in Hz")
    eta = r.number(ds, "messenger_loss_factor", "datasheet.", "(dimensionless)",
                   required=False, default=0.1)
    try:
        fit = fit_datasheet(freqs, arms["inboard"][0], arms["outboard"][0], arms["inboard"][1],
                            arms["outboard"][1], mm,
                            r.number(ds, "clamp_height", "datasheet.", "m"), eta)
    except ValueError as exc:
        raise UsageError(f"{args.data}: datasheet.{exc}") from None
    if fit.residual_log10_rms > 0.01:
        raise UsageError(
            f"{args.data}: no double-beam damper with these masses and lengths has the given "
            f"resonances (best {', '.join(f'{x:.2f}' for x in fit.resonances_hz)} Hz against "
            f"{', '.join(f'{x:.2f}' for x in fit.given_hz)}); check the datasheet values")
    name = ds.get("name", "datasheet damper")
    lines = [f"# sbopt calibrate damper {args.data} (sha256 {digest}, {stamp}): {name}",
             "# fitted to the datasheet's resonances (clamp held): " + ", ".join(
                 f"{m:.3f} Hz (given {g:g})" for m, g in zip(fit.resonances_hz, fit.given_hz)),
             f"# residual RMS {fit.residual_log10_rms:.2g} in log10; one messenger EI both sides"
             "; messenger_loss_factor "
             + ("given" if "messenger_loss_factor" in ds else "0.1 assumed: calibrate it from "
                "a power or impedance curve (sbopt calibrate damper CURVE.csv)"),
             '# use: [damper] file = "this file" in a problem',
             toml_table("damper", damper_to_table(fit.damper))]
    return "\n".join(lines)


def _cmd_calibrate(args) -> int:
    import datetime
    import hashlib
    from pathlib import Path

    if args.what == "damper" and str(args.data).lower().endswith(".toml"):
        digest = hashlib.sha256(Path(args.data).read_bytes()).hexdigest()
        text = _calibrate_datasheet(args, digest, datetime.date.today().isoformat())
        if args.out:
            write_text_atomic(args.out, text)
        sys.stdout.write(text)
        return 0
    data = read_csv(args.data, numeric=("frequency_hz", "amplitude_m", "tension_n",
                                        "power_w_per_m", "amplitude_pp_over_d", "damping_ratio",
                                        "power_w", "impedance_n_s_m"))
    check_records(data, args.data)
    digest = hashlib.sha256(Path(args.data).read_bytes()).hexdigest()
    stamp = datetime.date.today().isoformat()
    if args.what == "self-damping":
        from sbopt.calibration.self_damping import fit_self_damping

        form = args.form
        need = (["frequency_hz", "amplitude_m", "tension_n", "power_w_per_m"] if form ==
                "power-law" else ["frequency_hz", "amplitude_pp_over_d", "tension_n",
                                  "damping_ratio"])
        missing = [c for c in need if c not in data.columns]
        if missing:
            raise UsageError(f"{args.data}: missing column(s) {', '.join(missing)} for form "
                             f"{form} (needs {', '.join(need)})")
        fixed = {}
        for item in args.fix or []:
            k, _, v = item.partition("=")
            try:
                fixed[k] = float(v)
            except ValueError:
                raise UsageError(f"--fix takes NAME=VALUE, got {item!r}") from None
        try:
            fit = fit_self_damping(form, *(data[c].to_numpy() for c in need), fixed=fixed)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        cite = (f"sbopt calibrate self-damping {args.data} (sha256 {digest}, "
                f"{fit.n_records} records, {stamp}), residual RMS {fit.residual_log10_rms:.3g} "
                "in log10")
        if form == "power-law":
            table = {"law": "power-law", "name": "calibrated", "citation": cite,
                     **{k: fit.constants[k] for k in ("k", "l", "m", "n")}}
        else:
            table = {"law": "thesis-eq-2.8", **{k: fit.constants[k] for k in
                                                ("c", "alpha", "beta", "gamma")}}
        lines = [f"# {cite}"]
        for k, (lo, hi) in fit.intervals.items():
            lines.append(f"# {k} = {fit.constants[k]:.6g}, 95 % interval [{lo:.6g}, {hi:.6g}]")
        if fit.active_bounds:
            lines.append(f"# at a physical bound: {', '.join(fit.active_bounds)}")
        lines.append("[conductor_damping]")
        for k, v in table.items():
            lines.append(f"{k} = {json.dumps(v)}")
    else:
        from sbopt.calibration.damper import fit_damper

        if not args.span:
            raise UsageError("calibrate damper needs --span SPAN.toml (the damper to fit)")
        span = load_span(args.span)
        if not 0 <= args.damper < len(span.dampers):
            raise UsageError(f"--damper must be 0..{len(span.dampers) - 1}")
        col = "power_w" if args.quantity == "power" else "impedance_n_s_m"
        if "frequency_hz" not in data.columns or col not in data.columns:
            raise UsageError(f"{args.data}: needs columns frequency_hz and {col}")
        try:
            fit = fit_damper(span.dampers[args.damper], data["frequency_hz"].to_numpy(),
                             data[col].to_numpy(), args.quantity, args.velocity,
                             args.fit_stiffness)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        from sbopt.io.span_file import damper_to_table, toml_table

        lines = [f"# sbopt calibrate damper {args.data} (sha256 {digest}, {len(data)} records, "
                 f"{stamp}); residual RMS {fit.residual_log10_rms:.3g} in log10",
                 f"# fitted: messenger_loss_factor = {fit.messenger_loss_factor:.6g}"
                 + (f", messenger_bending_stiffness = {fit.messenger_bending_stiffness_n_m2:.6g}"
                    if args.fit_stiffness else ""),
                 '# use: [damper] file = "this file" in a problem, or paste the fitted keys '
                 "into a [[dampers]] entry",
                 toml_table("damper", damper_to_table(fit.damper)).rstrip("\n")]
    text = "\n".join(lines) + "\n"
    if args.out:
        write_text_atomic(args.out, text)
    sys.stdout.write(text)
    return 0


def register(sub) -> None:
    """Add this group's subcommands to the subparsers ``sub``."""
    m = sub.add_parser("modes", help="natural frequencies of a span (complete in the band)")
    m.add_argument("span", help="span file (TOML)")
    m.add_argument("--count", type=count, help="the lowest N natural frequencies")
    m.add_argument("--max-frequency", type=positive("--max-frequency"),
                   help="every natural frequency up to this limit, Hz")
    m.add_argument("--min-frequency", type=float, default=0.0,
                   help="start of the band, Hz (default 0)")
    m.add_argument("--json", action="store_true",
                   help='print one JSON object {"frequencies_hz": [...]}')
    m.add_argument("--output", help="write to this file (atomically) instead of stdout")
    m.add_argument("--shapes", help="also write the mass-normalised mode shapes of the "
                                    "conductor and every messenger arm to this CSV")
    m.set_defaults(run=_cmd_modes)

    r = sub.add_parser("response", help="forced response to a harmonic point force")
    r.add_argument("span", help="span file (TOML)")
    r.add_argument("--force-position", type=float, help="m from x = 0 (default mid-span)")
    r.add_argument("--force-amplitude", type=positive("--force-amplitude"), default=1.0,
                   help="N (default 1)")
    r.add_argument("--distributed", type=float,
                   help="instead of the point force: a uniform load along the span, N/m")
    r.add_argument("--from-hz", type=positive("--from-hz"),
                   help="first frequency, Hz (default Strouhal frequency at 1 m/s)")
    r.add_argument("--to-hz", type=positive("--to-hz"),
                   help="last frequency, Hz (default Strouhal frequency at 7 m/s)")
    r.add_argument("--points", type=int, default=500, help="number of frequencies (default 500)")
    r.add_argument("--damping", type=damping_option,
                   help="override the conductor damping: constant:ZETA or thesis-eq-2.8")
    strain_options(r, peak_to_peak=True)
    r.add_argument("--format", choices=("table", "csv", "json"), default="table")
    r.add_argument("--output", help="write to this file (atomically) instead of stdout")
    r.set_defaults(run=_cmd_response)

    e = sub.add_parser("ebm", help="energy balance method: amplitudes and strains per wind "
                                   "power curve and self-damping law: one-way, two-way "
                                   "(undamped modes) and exact coupled side by side")
    e.add_argument("span", help="span file (TOML)")
    e.add_argument("--curve", default="all", help="wind power curve (default all)")
    e.add_argument("--law", default="all",
                   help="self-damping law: all (default: the field laws, thesis-eq-2.8 and the "
                        "span file's own), span (the span file's [conductor_damping]), "
                        "power-law (with --k --l --m --n), or a name")
    e.add_argument("--k", type=float, help="--law power-law: k of P/L = k y^l f^m / T^n, in "
                                           "the units of --k-units")
    e.add_argument("--l", type=float, help="--law power-law: amplitude exponent l")
    e.add_argument("--m", type=float, help="--law power-law: frequency exponent m")
    e.add_argument("--n", type=float, help="--law power-law: tension exponent n")
    e.add_argument("--k-units", help='--law power-law: "SI" (default: W/m, y m zero-to-peak, '
                                     'f Hz, T N), "y/D", "kN" or "y/D, kN"')
    e.add_argument("--coupling", choices=("all", "both", "one-way", "two-way", "coupled"),
                   default="all", help="all (default), both = one-way and two-way, or one")
    e.add_argument("--wind-min", type=positive("--wind-min"), default=1.0, help="m/s")
    e.add_argument("--wind-max", type=positive("--wind-max"), default=7.0, help="m/s")
    e.add_argument("--strouhal", type=positive("--strouhal"), default=0.2)
    e.add_argument("--turbulence", help="turbulence intensity Iu on the CIGRE curves: terrain "
                   "(default: from the span's TB 273 terrain category, 1 if none, by "
                   "--turbulence-model), or a number (0.15 = 15 %%; 0 for smooth flow)")
    e.add_argument("--turbulence-model", choices=("tb273", "en-1991-1-4"),
                   help="with --turbulence terrain: tb273 (default: TB 273's typical intensity "
                        "of the category) or en-1991-1-4 (Eq 4.7 at --height)")
    e.add_argument("--height", type=positive("--height"),
                   help="m, the conductor's mean height above ground (--turbulence-model "
                        "en-1991-1-4)")
    e.add_argument("--detail", action="store_true", help="one row per frequency")
    e.add_argument("--allow-large", action="store_true",
                   help=f"run even when estimated over {EBM_MAX_SECONDS:g} s")
    strain_options(e)
    e.add_argument("--format", choices=("table", "csv", "json"), default="table")
    e.add_argument("--output", help="write to this file (atomically)")
    e.set_defaults(run=_cmd_ebm)

    t = sub.add_parser("damper-test", help="virtual forced-response test of a damper "
                                           "(IEC 61897 / IEEE 664)")
    t.add_argument("span", help="span file holding the damper")
    t.add_argument("--damper", type=int, default=0, help="damper index (default 0)")
    t.add_argument("--velocity", type=positive("--velocity"), default=0.1, help="m/s")
    t.add_argument("--from-hz", type=positive("--from-hz"), default=3.0)
    t.add_argument("--to-hz", type=positive("--to-hz"), default=150.0)
    t.add_argument("--points", type=int, default=400)
    t.add_argument("--plot", help="also write a PNG plot here")
    t.add_argument("--format", choices=("table", "csv", "json"), default="table")
    t.add_argument("--output", help="write to this file (atomically)")
    t.set_defaults(run=_cmd_damper_test)

    c = sub.add_parser("calibrate", help="fit a self-damping law or a damper to test data")
    c.add_argument("what", choices=("self-damping", "damper"))
    c.add_argument("data", help="CSV of test records ('#' lines are comments); for a damper "
                                "also a datasheet TOML ([datasheet] resonance_frequencies, "
                                "masses, lengths)")
    c.add_argument("--form", choices=("power-law", "eq-2.8"), default="power-law",
                   help="self-damping: P/L = k y^l f^m / T^n or thesis Eq 2.8")
    c.add_argument("--fix", action="append", help="hold an exponent, NAME=VALUE (repeatable)")
    c.add_argument("--span", help="damper: span file holding the damper to fit")
    c.add_argument("--damper", type=int, default=0)
    c.add_argument("--quantity", choices=("power", "impedance"), default="power")
    c.add_argument("--velocity", type=positive("--velocity"), default=0.1, help="m/s")
    c.add_argument("--fit-stiffness", action="store_true", help="also fit the messenger EI")
    c.add_argument("--out", help="write the cited data file (TOML) here")
    c.set_defaults(run=_cmd_calibrate)
