"""Calibrate the field self-damping default to CIGRE TB 273's undamped limit, and validate it.

``calibrate`` (writes ``sbopt/catalogues/self_damping.toml``, the default of every named
power law): for each published exponent set, the constant k at which the bare-span energy
balance, as sbopt computes it in placement (coupled form, the CIGRE curve with the turbulence
sbopt assigns to TB 273 terrain category 1, 1-7 m/s, the default frequency grid and peak
refinement), puts the worst outer-wire clamp strain (zero-to-peak, EI_min) of a 400 m Drake
span at H/w = 1000 m (TB 273's undamped limit in category 1) at the endurance level: the CIGRE
safe border line of multi-layer ACSR at 5e8 cycles, 263 N^-0.17 MPa, with E = 69 GPa. One
calibration per law; other conductors follow by the scaling rule of
:mod:`sbopt.physics.wind.self_damping`, which needs the wind curve's log slope at the calibration
amplitude (computed here too).

``validate`` prints the acceptance tables (markdown): for every catalogue conductor and TB 273
terrain category the H/w at which the bare span reaches the endurance level with the shipped
default, beside TB 273's 1000 / 1125 / 1225 / 1425 m; how it moves with span length; and, with
``--damped``, the H/w at which sbopt's recommended layout of the catalogue damper (1 and 2 per
end) reaches the same level, beside TB 273's damped limit C / (L D / m)^0.12.

Usage::

    python scripts/calibrate_field_damping.py calibrate [--check]
    python scripts/calibrate_field_damping.py validate [--damped] [--out FILE]
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbopt import __version__  # noqa: E402
from sbopt.catalogues import conductor_entry  # noqa: E402
from sbopt.io.problem_file import parse_problem  # noqa: E402
from sbopt.physics.wind.fatigue import SAFE_BORDER_LINE  # noqa: E402
from sbopt.physics.wind.self_damping import (FIELD_DEFAULT_LAW, LAW_EXPONENTS,  # noqa: E402
                                        PLAUSIBLE_DAMPING_RATIO, PowerLawSelfDamping,
                                        implied_damping_ratio, stranding_factor)
from sbopt.physics.wind.turbulence import TB273_TURBULENCE  # noqa: E402
from sbopt.physics.wind.wind_power import curve  # noqa: E402
from sbopt.problems.evaluate import evaluate_layouts  # noqa: E402
from sbopt.problems.placement import Layouts  # noqa: E402

OUT = ROOT / "sbopt" / "catalogues" / "self_damping.toml"

CONDITIONS = {"reference_conductor": "Drake", "span_length_m": 400.0,
              "catenary_parameter_m": 1000.0, "terrain_category": 1,
              "wind_power_curve": "cigre", "coupling": "coupled", "wind_speed_min_m_s": 1.0,
              "wind_speed_max_m_s": 7.0, "strouhal_number": 0.2, "strain_method": "outer-wire",
              "endurance_cycles": 5e8, "endurance_modulus_pa": 69e9}
TB273_UNDAMPED = {1: 1000.0, 2: 1125.0, 3: 1225.0, 4: 1425.0}
TB273_DAMPED_C = {1: 2615.0, 2: 2780.0, 3: 2860.0, 4: 3030.0}


def endurance_strain_microstrain() -> float:
    """The safe border line's strain amplitude at the endurance cycles (microstrain, 0-pk)."""
    *_, a2, b2 = SAFE_BORDER_LINE["multi-layer"]
    stress_pa = a2 * CONDITIONS["endurance_cycles"] ** b2 * 1e6
    return stress_pa / CONDITIONS["endurance_modulus_pa"] * 1e6


def problem_tables(conductor: str, length_m: float, hw_m: float, terrain: int,
                   damping: dict | None, dampers_per_end=None, damper="barry-4r",
                   solver=None) -> dict:
    """A placement problem's tables: the bare span (dampers_per_end None) or a search."""
    data = {"name": "calibration", "conductor": {"catalogue": conductor},
            "span": {"length": float(length_m), "catenary_parameter": float(hw_m),
                     "terrain_category": int(terrain)},
            "damper": {"catalogue": damper},
            "wind": {"speed_min": CONDITIONS["wind_speed_min_m_s"],
                     "speed_max": CONDITIONS["wind_speed_max_m_s"],
                     "strouhal_number": CONDITIONS["strouhal_number"]},
            "excitation": {"kind": "ebm", "wind_power_curve": CONDITIONS["wind_power_curve"],
                           "turbulence_intensity": "terrain",
                           "coupling": CONDITIONS["coupling"]},
            "objectives": {"minimise": ["max_clamp_strain_microstrain"],
                           "strain_method": CONDITIONS["strain_method"]}}
    if damping is not None:
        data["excitation"]["damping"] = damping
    if dampers_per_end is not None:
        data["design"] = {"dampers_per_end": dampers_per_end, "position_min": 0.5,
                          "position_max": 4.0, "orientation_variable": True}
        if isinstance(dampers_per_end, list):
            data["objectives"]["minimise"] = ["damper_count", "max_clamp_strain_microstrain"]
        data["solver"] = solver or {"algorithm": "nsga2", "population": 24,
                                    "generations": 10, "seed": 1}
    return data


def bare_worst(tables: dict) -> tuple[float, float]:
    """(worst clamp strain in microstrain, y/D of the balance at the worst grid frequency) of
    the bare span, as placement computes them."""
    pf = parse_problem(tables)
    bare = Layouts(np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 0), np.int64),
                   np.zeros((1, 0), np.int64))
    out = evaluate_layouts(pf.problem, bare, ("max_clamp_strain_microstrain",
                                              "max_amplitude_over_diameter"))
    return float(out["max_clamp_strain_microstrain"][0]), float(
        out["max_amplitude_over_diameter"][0])


def calibrate_law(name: str, target: float) -> dict:
    """k (SI) of one law and the curve's log slope at the calibration amplitude."""
    l_, m_, n_, _ = LAW_EXPONENTS[name]
    c = CONDITIONS

    def strain(log_k):
        law = {"law": "power-law", "k": float(np.exp(log_k)), "l": l_, "m": m_, "n": n_}
        return bare_worst(problem_tables(c["reference_conductor"], c["span_length_m"],
                                         c["catenary_parameter_m"], c["terrain_category"],
                                         law))

    # the bracket: the k whose implied damping ratio spans the plausible range
    ref = parse_problem(problem_tables(c["reference_conductor"], c["span_length_m"],
                                       c["catenary_parameter_m"], c["terrain_category"],
                                       {"law": "constant"})).problem.span.conductor
    unit = PowerLawSelfDamping(name, "", 1.0, l_, m_, n_, ref.mass_per_length_kg_m,
                               ref.diameter_m)
    z1 = implied_damping_ratio(unit, ref)
    lo, hi = PLAUSIBLE_DAMPING_RATIO
    log_k = brentq(lambda x: np.log(strain(x)[0] / target), np.log(1.001 * lo / z1),
                   np.log(0.999 * hi / z1), xtol=1e-9)
    worst, r = strain(log_k)
    # the curve's log slope where the bare span's balance sits at its worst (the largest
    # amplitude of the band is at its lowest frequency, where the worst strain is)
    wc = curve(c["wind_power_curve"], TB273_TURBULENCE[c["terrain_category"]])
    h = 1e-4
    slope = float((np.log(wc.reduced(r * (1 + h))) - np.log(wc.reduced(r * (1 - h))))
                  / (np.log1p(h) - np.log1p(-h)))
    return {"l": l_, "m": m_, "n": n_, "k": float(np.exp(log_k)),
            "worst_strain_microstrain": worst, "amplitude_over_diameter": r,
            "curve_log_slope": slope}


def write_calibration(laws: dict, target: float) -> str:
    from sbopt.io.span_file import parse_span

    c = CONDITIONS
    ref = parse_span({"conductor": {"catalogue": c["reference_conductor"]},
                      "span": {"length": c["span_length_m"],
                               "catenary_parameter": c["catenary_parameter_m"]}}).conductor
    lines = [
        "# The field calibration of the self-damping laws: written by",
        "# scripts/calibrate_field_damping.py (do not edit by hand; rerun it after any change",
        "# of the energy balance). Each law's k (SI: W/m per m^l Hz^m N^-n; y in m",
        "# zero-to-peak, f in Hz, T in N) makes the bare-span energy balance of the reference",
        "# span reach the endurance level at CIGRE TB 273's undamped limit; other conductors",
        "# follow by the scaling rule of sbopt.physics.wind.self_damping.",
        f'# sbopt {__version__}',
        "",
        "[calibration]",
        'target = "CIGRE TB 273 undamped limit (H/w = 1000 m, terrain category 1) at the '
        'endurance level"',
        f'reference_conductor = "{c["reference_conductor"]}"',
        f"reference_diameter_m = {ref.diameter_m!r}",
        f"reference_mass_per_length_kg_m = {ref.mass_per_length_kg_m!r}",
        f"reference_stranding = {stranding_factor(ref)!r}  # d_a sqrt(m / EI_min)",
        f"span_length_m = {c['span_length_m']!r}",
        f"catenary_parameter_m = {c['catenary_parameter_m']!r}",
        f"terrain_category = {c['terrain_category']}",
        f"turbulence_intensity = {TB273_TURBULENCE[c['terrain_category']]!r}  # tb273 model",
        f'wind_power_curve = "{c["wind_power_curve"]}"',
        f'coupling = "{c["coupling"]}"',
        f"wind_speed_min_m_s = {c['wind_speed_min_m_s']!r}",
        f"wind_speed_max_m_s = {c['wind_speed_max_m_s']!r}",
        f"strouhal_number = {c['strouhal_number']!r}",
        f'strain_method = "{c["strain_method"]}"',
        f"endurance_strain_microstrain = {target!r}",
        'endurance = "the CIGRE safe border line of multi-layer ACSR, 263 N^-0.17 MPa, at 5e8 '
        'cycles, E = 69 GPa"',
        f'default_law = "{FIELD_DEFAULT_LAW}"',
        ""]
    for name, v in laws.items():
        lines += [f'[laws."{name}"]', f"l = {v['l']!r}", f"m = {v['m']!r}", f"n = {v['n']!r}",
                  f"k = {v['k']!r}",
                  f"curve_log_slope = {v['curve_log_slope']!r}",
                  f"amplitude_over_diameter = {v['amplitude_over_diameter']!r}",
                  f"worst_strain_microstrain = {v['worst_strain_microstrain']!r}", ""]
    return "\n".join(lines)


def cmd_calibrate(args) -> int:
    target = endurance_strain_microstrain()
    c = CONDITIONS
    print(f"target: the bare {c['span_length_m']:g} m {c['reference_conductor']} span at H/w = "
          f"{c['catenary_parameter_m']:g} m, TB 273 terrain category {c['terrain_category']} "
          f"(Iu = {TB273_TURBULENCE[c['terrain_category']]:g}), {c['wind_power_curve']} curve, "
          f"{c['coupling']} EBM, {c['wind_speed_min_m_s']:g}-{c['wind_speed_max_m_s']:g} m/s: "
          f"worst outer-wire strain {target:.2f} microstrain zero-to-peak (the safe border line "
          "at 5e8 cycles, E = 69 GPa)")
    laws = {}
    for name in LAW_EXPONENTS:
        laws[name] = calibrate_law(name, target)
        v = laws[name]
        print(f"{name}: k = {v['k']:.4g} W m^-1 m^-{v['l']:g} Hz^-{v['m']:g} N^{v['n']:g}; "
              f"worst strain {v['worst_strain_microstrain']:.2f} microstrain at y/D = "
              f"{v['amplitude_over_diameter']:.3f}, curve log slope {v['curve_log_slope']:.3f}")
    text = write_calibration(laws, target)
    if args.check:
        import tomllib

        old = tomllib.loads(OUT.read_text(encoding="utf-8")) if OUT.exists() else {}
        new = tomllib.loads(text)
        same = set(old.get("laws", {})) == set(new["laws"]) and all(
            np.isclose(old["laws"][n]["k"], v["k"], rtol=1e-6) for n, v in new["laws"].items())
        print("the shipped calibration is current (k within 1e-6)" if same else
              "the shipped calibration differs from a fresh one")
        return 0 if same else 1
    tmp = OUT.with_suffix(".toml.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(OUT)
    print(f"wrote {OUT.relative_to(ROOT)}", file=sys.stderr)
    return 0


def hw_at_endurance(conductor: str, terrain: int, length_m: float, target: float,
                    lo=300.0, hi=6000.0) -> float:
    """H/w (m) at which the bare span's worst strain reaches the target (default law)."""
    def g(hw):
        return np.log(bare_worst(problem_tables(conductor, length_m, hw, terrain, None))[0]
                      / target)
    return float(brentq(g, lo, hi, xtol=0.5))


def damped_worst(conductor, terrain, length_m, hw, count, damper) -> float:
    """The worst strain (microstrain) of sbopt's recommended layout with count per end."""
    from sbopt.run.optimise import optimise, summary

    pf = parse_problem(problem_tables(conductor, length_m, hw, terrain, None,
                                      dampers_per_end=count, damper=damper))
    _, front, base = optimise(pf)
    reco = summary(pf, front, base)["recommendation"]["design"]
    return float(reco["objectives"]["max_clamp_strain_microstrain"])


def hw_damped(conductor, terrain, length_m, count, damper, target, hws) -> float | None:
    """H/w (m) at which the recommended layout reaches the target, interpolated in log on
    the grid hws (None: not reached within it)."""
    prev = None
    for hw in hws:
        v = damped_worst(conductor, terrain, length_m, hw, count, damper)
        if v >= target:
            if prev is None:
                return float(hw)
            (h0, v0) = prev
            t = np.log(target / v0) / np.log(v / v0)
            return float(np.exp(np.log(h0) + t * np.log(hw / h0)))
        prev = (hw, v)
    return None


def cmd_validate(args) -> int:
    warnings.simplefilter("ignore")
    target = endurance_strain_microstrain()
    c = CONDITIONS
    out = [f"Bare spans, {c['span_length_m']:g} m, the shipped default law "
           f"({FIELD_DEFAULT_LAW}, field k) and terrain turbulence (tb273), "
           f"{c['wind_speed_min_m_s']:g}-{c['wind_speed_max_m_s']:g} m/s, coupled EBM: the H/w "
           f"(m) at which the worst outer-wire strain reaches {target:.1f} microstrain "
           "zero-to-peak, against CIGRE TB 273's undamped limit (difference in %).", "",
           "| conductor | D mm | m kg/m | " + " | ".join(
               f"cat. {t} (TB 273 {TB273_UNDAMPED[t]:.0f})" for t in (1, 2, 3, 4)) + " |",
           "|---|---|---|---|---|---|---|"]
    worst = 0.0
    if args.conductors:
        names = args.conductors
    else:  # TB 273's rules were drawn up for ACSR and AAAC; ACSS (annealed aluminium, lower
        # strength: Lapwing ACSS reaches its RTS below H/w 6000 m) is left out
        from sbopt.io.catalogue_tables import conductor_table

        t = conductor_table()
        names = list(t.loc[t["family"].isin(("ACSR", "AAAC")), "code"])
    for name in names:
        e = conductor_entry(name)
        cells = []
        for t in (1, 2, 3, 4):
            hw = hw_at_endurance(name, t, c["span_length_m"], target)
            dev = 100.0 * (hw / TB273_UNDAMPED[t] - 1.0)
            worst = max(worst, abs(dev))
            cells.append(f"{hw:.0f} ({dev:+.1f} %)")
        out.append(f"| {e.get('name', name).split(' ')[0]} | {e['diameter'] * 1e3:.2f} | "
                   f"{e['mass_per_length']:.4g} | " + " | ".join(cells) + " |")
    out += ["", f"Largest difference: {worst:.1f} %.", "",
            "Span length (Drake, terrain category 1): H/w (m) at the endurance level.", "",
            "| span m | " + " | ".join(f"{L:g}" for L in args.lengths) + " |",
            "|---" * (len(args.lengths) + 1) + "|",
            "| H/w m | " + " | ".join(f"{hw_at_endurance('drake', 1, L, target):.0f}"
                                      for L in args.lengths) + " |"]
    if args.damped:
        out += ["", "Damped spans (terrain category 1): the H/w (m) at which sbopt's "
                "recommended layout (NSGA-II 24 x 10, 0.5-4 m from the clamp) reaches the "
                "same level, beside TB 273's damped limit 2615 / (L D / m)^0.12.", "",
                "| conductor | damper | span m | TB 273 damped | 1 per end | 2 per end |",
                "|---|---|---|---|---|---|"]
        hws = [1200, 1500, 1800, 2100, 2400, 2800, 3200, 3600, 4000]
        for name, damper in args.damped_pairs:
            e = conductor_entry(name)
            for length in args.damped_lengths:
                ldm = length * e["diameter"] / e["mass_per_length"]
                tb = TB273_DAMPED_C[1] / ldm ** 0.12
                cells = []
                for count in (1, 2):
                    hw = hw_damped(name, 1, length, count, damper, target, hws)
                    cells.append("beyond 4000" if hw is None else f"{hw:.0f}")
                out.append(f"| {e.get('name', name).split(' ')[0]} | {damper} | {length:g} | "
                           f"{tb:.0f} | " + " | ".join(cells) + " |")
    text = "\n".join(out) + "\n"
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text, encoding="utf-8")
    print(text, end="")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    cal = sub.add_parser("calibrate", help="compute every law's k and write the data file")
    cal.add_argument("--check", action="store_true",
                     help="only compare with the shipped file (exit 1 if it differs)")
    val = sub.add_parser("validate", help="print the TB 273 reproduction tables")
    val.add_argument("--conductors", nargs="*", help="catalogue names (default: all)")
    val.add_argument("--lengths", nargs="*", type=float,
                     default=[150.0, 250.0, 400.0, 550.0, 700.0])
    val.add_argument("--damped", action="store_true", help="also the damped table (slow)")
    val.add_argument("--damped-lengths", nargs="*", type=float, default=[250.0, 400.0, 550.0])
    val.add_argument("--out", help="also write the tables to this file")
    args = ap.parse_args(argv)
    if args.command == "validate":
        args.damped_pairs = [("partridge", "sbopt-4r-s"), ("drake", "barry-4r"),
                             ("falcon", "sbopt-4r-l")]
        return cmd_validate(args)
    return cmd_calibrate(args)


if __name__ == "__main__":
    raise SystemExit(main())
