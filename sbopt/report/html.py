"""Self-contained HTML report of a sweep (or a single optimisation) run folder.

One file, no network needed to view it: figures are PNGs (matplotlib) embedded as data URIs,
styles inline, no scripts. It reads only the run folder (each case record carries its inputs
with every file they named read in). For a sweep: the installation schedule first (per span
and end: dampers, distance from the clamp mouth in mm, orientation, worst strain against the
limit, TB 273), then a summary of the cases, then per case a recommendation box (the layout
chosen by :mod:`sbopt.solvers.decision` and why), the front with the recommendation and the
rules of thumb marked, clamp strain over the wind band (sub-bands shaded) against the limit,
a drawing of both span ends, the NSGA-II convergence and a table of layouts.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np

from sbopt.report.figures import (_fig_front, _fig_history, _fig_layout, _fig_plateau, _fig_strain,
                                  _img, _plain_log, _plt)
from sbopt.report.words import (_SUSPENSION_POINT, _case_ends, _case_heading, _case_name,
                                _layout_text, _life, _mm, _num, _Reference, _rule_label,
                                _strain_words, _table, _words)
from sbopt.store.atomic import write_text_atomic
from sbopt.store.results import MANIFEST

__all__ = ["write_report"]


CSS = """body{font-family:DejaVu Sans,Arial,sans-serif;margin:24px;color:#222;max-width:1200px}
h1{font-size:24px}h2{font-size:19px;border-bottom:1px solid #ccc;padding-top:12px}
h3{font-size:16px}table{border-collapse:collapse;font-size:13px;margin:8px 0}
td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f0f0f0}
td.l,th.l{text-align:left}.bad{color:#b00;font-weight:bold}.good{color:#070}
img{max-width:100%;height:auto;display:block;margin:6px 0}.note{color:#555;font-size:13px}
.reco{border:2px solid #2a6;background:#f3fbf5;padding:8px 14px;margin:10px 0}
.reco.fail{border-color:#b00;background:#fdf3f3}
.reco.warn{border-color:#d80;background:#fff8e6}tr.chosen td{background:#eef7ff;font-weight:bold}"""


"""Figures are PNGs at this resolution reduced to a palette of this many colours (line art
loses nothing visible; a 300-span report stays near 20 MB)."""


def _recommendation_box(rec, ends, ref=_SUSPENSION_POINT) -> str:
    from sbopt.run.schedule import worst_clamp_strain

    reco = rec.get("recommendation") or {}
    chosen = rec["chosen"]
    a, b = reco.get("dampers_per_end", [chosen["ends"].count("x0"), chosen["ends"].count("xL")])
    meets = reco.get("meets_limits", chosen["feasible"])
    strain, limit = worst_clamp_strain(rec)
    cond = rec.get("conditions", {})
    count = (f"{a} damper{'s' if a != 1 else ''} per end" if a == b
             else f"{a} at {ends[0]}, {b} at {ends[1]}")
    if a + b == 0:
        count = "no damper"
    lines = [f"<b>Recommendation: {html.escape(count)}</b>"]
    warn = (a + b == 0 and cond.get("tb273_verdict") not in (None, "undamped-safe"))
    if warn:
        lines.append(
            '<span class="bad">Warning: CIGRE TB 273 says this span needs dampers (H/w '
            f'{_num(cond.get("catenary_parameter_m"))} m over the undamped limit '
            f'{_num(cond.get("tb273_undamped_limit_h_over_w_m"))} m of terrain category '
            f'{cond.get("tb273_terrain_category")}); "no damper" rests on the energy balance '
            'alone ([decision] tb273 = "report"). Confirm it before leaving the span bare.'
            '</span>')
    if a + b:
        lines.append(f"Distances from the {html.escape(ref.words)} at each end: "
                     + html.escape(_layout_text(chosen, ends, ref)))
    if strain is not None:
        lim = f" against the limit {_num(limit)}" if limit else ""
        margin = reco.get("margin")
        lines.append(f"Worst suspension-clamp strain {_num(strain)} {_strain_words(rec)}{lim}"
                     + (f": margin {_num(100 * margin)} %" if margin is not None and limit
                        else "") + ".")
    if cond:
        lines.append(f"CIGRE TB 273: <b>{html.escape(cond.get('tb273_verdict', 'n/a'))}</b> "
                     f"(H/w {_num(cond.get('catenary_parameter_m'))} m; terrain category "
                     f"{cond.get('tb273_terrain_category', 'n/a')}).")
    verdict = rec.get("verdict") or {}
    if verdict:
        bare = verdict["bare_span"]
        lines.append(
            f"What the dampers buy: the bare span {_num(bare['max_clamp_strain_microstrain'])}"
            f" {_strain_words(rec)}, fatigue life {html.escape(_life(bare['fatigue_life_years']))}"
            f"; with them {_num(strain)}, fatigue life "
            f"<b>{html.escape(_life(verdict['fatigue_life_years']))}</b>.")
        agree = bare.get("agrees_with_tb273")
        if agree is not None:
            ebm = bare["ebm_verdict"]
            lines.append(
                ("The energy balance and CIGRE TB 273 agree: " if agree else
                 '<span class="bad">The energy balance and CIGRE TB 273 disagree: </span>')
                + f"the bare span {'exceeds' if ebm == 'needs dampers' else 'meets'} the "
                f"limit; TB 273 says {html.escape(cond.get('tb273_verdict', 'n/a'))}.")
        ratio = verdict.get("self_damping_over_damper_power")
        if ratio is not None:
            lines.append(f"At the governing frequency ({_num(verdict['governing_frequency_hz'])}"
                         f" Hz) the conductor's self-damping dissipates {_num(ratio)} times the "
                         "dampers' power.")
    if not meets:
        lines.append('<span class="bad">No layout found meets every limit.</span>')
    n_lim = (chosen.get("flags") or {}).get("ebm_frequencies_at_curve_limit", 0)
    if n_lim:
        lines.append(f'<span class="bad">At {n_lim} frequencies the EBM amplitude stopped at '
                     "the end of the wind curve's valid range: the strain there is a lower "
                     "bound.</span>")
    reason = reco.get("reason") or ""
    layout_words = reco.get("layout_words") or ""
    if layout_words and reason.startswith(layout_words):  # the box gives the layout above
        reason = reason[len(layout_words):].strip()
    if reason:
        lines.append(f'<span class="note">Why: {html.escape(reason)}</span>')
    kind = " fail" if not meets else " warn" if warn else ""
    return f'<div class="reco{kind}">' + "<br>".join(lines) + "</div>"


def _band_carriers(records, band_m: float) -> dict[str, str]:
    """case id -> the sentence introducing its input-band table: in each group of spans of one
    conductor and tension band (:func:`sbopt.run.line.group_key`), the span with the smallest
    margin carries the table for the group (the band's cost, a few seconds a span, is paid
    once per group rather than once per span)."""
    from sbopt.run.line import group_key

    groups: dict = {}
    for r in records:
        if r["status"] == "done" and r["problem"].get("excitation", {}).get("kind") == "ebm":
            groups.setdefault(group_key(r, band_m), []).append(r)
    out = {}
    for (cond, band), members in groups.items():
        def key(r):
            m = (r.get("recommendation") or {}).get("margin")
            return -math.inf if m is None else m
        worst = min(members, key=key)
        out[worst["id"]] = (
            "" if len(members) == 1 else
            f"This span has the smallest margin of the {len(members)} spans of {cond} with "
            f"H/w {band * band_m:g}-{(band + 1) * band_m:g} m; its table stands for them. ")
    return out


def _case_section(rec, folder, title, ref=_SUSPENSION_POINT, band_note: str | None = "",
                  band_at: str = "") -> str:
    """One case's section. band_note: the sentence before its input-band table (None: no table
    here; band_at then names the span that carries its group's table)."""
    from sbopt.io.problem_file import parse_problem

    parts = [f"<h2>{html.escape(title)}</h2>"]
    if rec["status"] != "done":
        return "\n".join(parts + [f'<p class="bad">failed: {html.escape(rec.get("error", ""))}'
                                  "</p>"])
    ends = _case_ends(rec)
    parts.append(_recommendation_box(rec, ends, ref))
    problem = parse_problem(rec["problem"], rec["id"], folder).problem
    from sbopt.physics.span_model.span import support_label
    from sbopt.run.optimise import (excitation_definition, strain_definition,
                                    strain_uncertainty)

    from sbopt.physics.span_model.tension import span_conditions

    sp = problem.span
    cond = span_conditions(sp.conductor, sp.length_m, sp.tension_n, sp.terrain_category)
    uncertainty = strain_uncertainty(problem)
    parts.append(f'<p class="note">Span {_num(sp.length_m, 4)} m. Strain: '
                 f'{html.escape(strain_definition(problem))}'
                 + (f' (uncertainty: {html.escape(uncertainty)})' if uncertainty else '')
                 + '. Supports: '
                 f'{html.escape(support_label(problem.span))}'
                 f'. Tension: {html.escape(cond["tension"])}. CIGRE TB 273 (terrain category '
                 f'{cond["tb273_terrain_category"]}): <b>{html.escape(cond["tb273_verdict"])}</b> '
                 f'(undamped limit H/w = {cond["tb273_undamped_limit_h_over_w_m"]:.0f} m, damped '
                 f'{cond["tb273_damped_limit_h_over_w_m"]:.0f} m)'
                 + (f'; {html.escape(cond["tb273_note"])}' if "tb273_note" in cond else "")
                 + f'. Excitation: {html.escape(excitation_definition(problem))}.</p>')
    objs = rec["objectives"]
    chosen = rec["chosen"]
    if rec.get("infeasible"):
        parts.append(f'<p class="bad">{html.escape(rec["infeasible"])}</p>')
    parts.append(_fig_front(rec))
    best = rec["best_rule"]
    items = [("recommended", chosen)]
    if best["name"] != (rec.get("recommendation") or {}).get("equals_rule"):
        items.append((f"best rule: {_rule_label(best['name'])}", best))
    epri = rec["baselines"].get("epri-80pct-string")
    if epri is not None and best["name"] != "epri-80pct-string":
        items.append((_rule_label("epri-80pct-string"), epri))
    parts.append(_fig_strain(problem, rec, items))
    parts.append(_fig_layout(problem, chosen, ref, ends))
    parts.append(_fig_plateau(rec, ref))
    if problem.excitation.kind == "ebm" and problem.span.conductor.has_outer_wire_data:
        if band_note is not None:
            parts.append(_ebm_band_section(problem, chosen, band_note))
        elif band_at:
            parts.append(f'<p class="note">How the layout moves with the EBM inputs (wind '
                         f'curves x self-damping laws): see {html.escape(band_at)}, the span '
                         'with the smallest margin of this conductor and tension band.</p>')
    parts.append(_fig_history(rec))
    robust = [k for k in (chosen.get("robust") or {}) if k.startswith("robust_")
              and k not in objs]
    header = ["layout", f"distances from the {ref.short}, mm ({ends[0]} | {ends[1]})",
              "orientation", *[_words(o, rec) for o in objs], *[_words(k, rec) for k in robust],
              *(["sensitivity"] if "fragile" in chosen else []), "meets limits"]

    def row_of(label, d):
        extra = [d["robust"][k] for k in robust]
        if "fragile" in chosen:
            if d.get("fragile"):
                extra.append(("FRAGILE", "bad"))
            else:
                extra.append(("stable", "good") if d["feasible"]
                             else ("stable, but over a limit", "bad"))
        dist = " | ".join(", ".join(ref.mm(x) for x, e in zip(d["distances_from_end_m"],
                                                            d["ends"]) if e == end) or "-"
                          for end in ("x0", "xL"))
        return [label, dist, ", ".join(d["orientations"]) or "-",
                *[d["objectives"][o] for o in objs], *extra,
                ("yes", "good") if d["feasible"] else ("no", "bad")]

    from sbopt.solvers.decision import same_layout

    shown = rec["front"][:8]
    rows = [row_of("recommended", chosen)]
    rows += [row_of(f"optimised {i + 1}", d) for i, d in enumerate(shown)]
    rows += [row_of(_rule_label(name), b) for name, b in sorted(
        rec["baselines"].items(), key=lambda kv: kv[1]["objectives"][objs[0]])]
    marks = ["chosen"] + ["chosen" if same_layout(d, chosen) else "" for d in shown] + [
        "chosen" if same_layout(b, chosen) else "" for _, b in sorted(
            rec["baselines"].items(), key=lambda kv: kv[1]["objectives"][objs[0]])]
    parts.append(f'<p class="note">Optimised layouts: {len(rec["front"])} distinct (layouts '
                 f'within the installation tolerance merged)'
                 + (f"; the table shows the first {len(shown)}" if len(shown) <
                    len(rec["front"]) else "") + "; highlighted rows are the recommended "
                 "layout.</p>")
    parts.append(_table(header, rows, left=(0, 1, 2), row_class=marks))
    if "fragile" in chosen:
        parts.append('<p class="note">robust: worst case over the uncertainty set (scenarios and '
                     'installation tolerance); FRAGILE: a value moves by more than the fragility '
                     'threshold within it; "stable" says nothing about the limits (see the last '
                     'column).</p>')
    return "\n".join(p for p in parts if p)


def _ebm_band_section(problem, chosen, note: str = "") -> str:
    """The chosen layout's worst clamp strain and fatigue life under every shipped wind curve x
    field self-damping law."""
    from sbopt.problems.evaluate import ebm_input_band
    from sbopt.run.optimise import layouts_from_items

    metric = "max_clamp_strain_microstrain"
    band = ebm_input_band(problem, layouts_from_items(problem, [chosen]),
                          (metric, "fatigue_life_years"))
    strain = band.pivot(index="law", columns="curve", values=metric)
    life = band.pivot(index="law", columns="curve", values="fatigue_life_years")
    lo, hi = float(band[metric].min()), float(band[metric].max())
    ex = problem.excitation
    rows = [[law, *[f"{_num(v)} / {_life(w)}" for v, w in zip(strain.loc[law], life.loc[law])]]
            for law in strain.index]
    return "\n".join([
        "<h3>How the recommended layout moves with the EBM inputs</h3>",
        f"<p>{html.escape(note)}Worst suspension-clamp strain (microstrain {problem.strain_convention}) / "
        f"fatigue life under each of the {strain.shape[1]} shipped wind power curves and "
        f"{strain.shape[0]} self-damping laws (published exponents, each k calibrated to CIGRE "
        f"TB 273's undamped limit): the strain ranges from <b>{_num(lo)}</b> to "
        f"<b>{_num(hi)}</b>. This problem uses {html.escape(ex.wind_power_curve)} with "
        f"{html.escape(ex.damping.describe())} ({html.escape(ex.coupling)} EBM). Curves stop "
        "at the end of their valid range.</p>",
        _table(["self-damping law", *strain.columns], rows, left=(0,))])


def _progress_words(records, manifest) -> str:
    planned = len(manifest.get("cases") or records)
    done = sum(r["status"] == "done" for r in records)
    failed = len(records) - done
    text = f"{done} of {planned} cases done"
    if failed:
        text += f", {failed} failed"
    if len(records) < planned:
        text += f" (a partial sweep: {planned - len(records)} not run yet; resume it with the " \
                "same command)"
    return text


def _schedule_section(records, manifest, line=None) -> str:
    from sbopt.run.schedule import measured_from, schedule_table

    offset = manifest.get("clamp_mouth_offset_m")
    sched = schedule_table(records, offset, line)
    from sbopt.run.schedule import strain_convention

    conv = {strain_convention(r) for r in records if r["status"] == "done"}
    import pandas as pd

    def cell(v, fmt=str):
        return "-" if v is None or v is pd.NA or (isinstance(v, float) and v != v) \
            or v == "" else fmt(v)

    rows = []
    for s in sched.to_dict("records"):
        ok = bool(s["meets_limits"])
        rows.append([str(s["span_id"]), cell(s["end"]), cell(s["damper"]),
                     cell(s.get("damper_type")),
                     cell(s["distance_from_clamp_m"], _mm), cell(s["orientation"]),
                     cell(s["dampers_per_end"]),
                     cell(s["worst_clamp_strain_microstrain"], _num),
                     cell(s["limit_microstrain"], _num),
                     ("yes", "good") if ok else ("NO", "bad"), cell(s["tb273_verdict"]),
                     cell(s.get("fatigue_life_years"), _life),
                     cell(s.get("bare_span_strain_microstrain"), _num),
                     str(s["note"] or "")])
    verdicts = [r.get("verdict") for r in records if r["status"] == "done" and r.get("verdict")]
    limit_note = ""
    if verdicts:
        limit_note = (f'<p class="note">Limit: {html.escape(verdicts[0]["limit_source"])}. '
                      f'Fatigue life: {html.escape(verdicts[0]["fatigue"])}.</p>')
    return "\n".join([
        "<h2>Installation schedule</h2>",
        f"<p>{html.escape(_progress_words(records, manifest))}. One row per damper to install "
        "(also in <code>schedule.csv</code>): the fewest dampers that meet every limit, then "
        "the largest margin (at least one per end where CIGRE TB 273 says the span needs "
        f"dampers). Distances in mm from the {html.escape(measured_from(offset))}; strains in "
        "microstrain "
        f"{html.escape(' / '.join(sorted(conv)) or 'zero-to-peak')}, outer-layer wire at the "
        "clamp mouth unless a case says otherwise.</p>",
        limit_note,
        _table(["span", "end", "damper", "damper type",
                f"distance from the {_Reference(offset).short} (mm)", "orientation",
                "dampers per end", "worst clamp strain", "limit", "meets limits",
                "TB 273", "fatigue life", "bare span strain", "note"], rows,
               left=(0, 1, 3, 5, 10, 11, 13))])


def _line_section(line, records, ref=_SUSPENSION_POINT) -> str:
    """Distances along the line: neighbouring spans of one conductor and tension band whose
    distances differ by more than 10 %, and the common layouts where they were asked for."""
    if not line or len(records) < 2:
        return ""
    words = {"x0": "start", "xL": "end"}
    rows, common = [], []
    for g in line["groups"]:
        band = f"{g['conductor']}, H/w {g['h_over_w_band_m'][0]:g}-{g['h_over_w_band_m'][1]:g} m"
        for f in g["spread"]:
            rows.append([band, " / ".join(f["spans"]), f"{words[f['end']]} damper {f['damper']}",
                         " / ".join(ref.mm(d) for d in f["distances_m"]),
                         (f"{f['difference_pct']:.0f} %", "bad")])
        if "common" in g:
            c = g["common"]
            lost = [v["own_margin"] - v["margin"] for v in c["per_span"].values()
                    if v["own_margin"] is not None]
            common.append(f"<li>{html.escape(band)} ({len(g['spans'])} spans): "
                          f"{html.escape(_layout_text(c['design'], ref=ref))}; smallest margin "
                          f"{_num(100 * c['margin'])} %"
                          + (f", at most {_num(100 * max(lost))} % of margin below a span's "
                             "own recommendation" if lost else "") + "</li>")
    parts = ["<h2>Distances along the line</h2>",
             f"<p>Spans of one conductor whose H/w lies in one band of "
             f"{line['tension_band_m']:g} m are expected to take one distance. "]
    if common:
        parts[-1] += ("One common layout per conductor and tension band was asked for "
                      "(<code>[decision] common_distance = true</code>); the schedule uses "
                      "it:</p><ul>" + "".join(common) + "</ul>")
    elif rows:
        parts[-1] += (f"Neighbouring spans whose recommended distances differ by more than "
                      f"{100 * line['spread_fraction']:.0f} % (<code>[decision] "
                      "common_distance = true</code> gives one layout per band, its cost in "
                      "margin stated):</p>")
        parts.append(_table(["conductor and tension band", "spans", "damper",
                             f"distances from the {ref.short} (mm)", "difference"], rows,
                            left=(0, 1, 2)))
    else:
        parts[-1] += ("Neighbouring spans of each band got distances within "
                      f"{100 * line['spread_fraction']:.0f} % of each other.</p>")
    return "\n".join(parts)


def _summary_section(records, manifest) -> str:
    from sbopt.run.schedule import worst_clamp_strain

    plt = _plt()
    done = [r for r in records if r["status"] == "done"]
    parts = [f"<h2>Sweep summary</h2><p>{html.escape(_progress_words(records, manifest))}.</p>"]
    if not done:
        return "\n".join(parts)
    def strain_of(r, item):
        return worst_clamp_strain({**r, "chosen": item})[0]

    with_strain = [r for r in done if strain_of(r, r["chosen"]) is not None]
    gains = np.array([r["recommendation"]["improvement_pct"] for r in done
                      if (r.get("recommendation") or {}).get("improvement_pct") is not None],
                     float)
    if gains.size:
        parts.append(f"<p>Against the best feasible rule of thumb of each case, the "
                     f"recommended layouts lower the governing limit's quantity by "
                     f"{_num(gains.mean())} % on average (range {_num(gains.min())} to "
                     f"{_num(gains.max())} %; negative: higher, where fewer dampers still meet "
                     "the limits).</p>")
    recos = [r.get("recommendation") or {} for r in done]
    same_best = sum(1 for c in recos if c.get("equals_rule") and
                    c.get("equals_rule") == c.get("best_rule"))
    same_any = sum(1 for c in recos if c.get("equals_rule"))
    parts.append(f"<p>The recommendation equals the best rule of thumb in {same_best} of "
                 f"{len(done)} {'spans' if any(r.get('line') for r in done) else 'cases'}"
                 + (f" (equals some rule of thumb in {same_any})" if same_any != same_best
                    else "") + ".</p>")
    if with_strain:
        fig, ax = plt.subplots(figsize=(9, 3.8))
        labels = [_case_name(r) if r.get("line") else _case_heading(r).split(": ", 1)[-1]
                  for r in with_strain]
        x = np.arange(len(with_strain))
        rule_vals = [strain_of(r, r["best_rule"]) for r in with_strain]
        bare_vals = [((r.get("verdict") or {}).get("bare_span") or {}).get(
            "max_clamp_strain_microstrain", np.nan) for r in with_strain]
        if np.any(np.isfinite(bare_vals)):
            ax.bar(x - 0.27, bare_vals, 0.27, color="0.75", label="bare span")
        ax.bar(x, [np.nan if v is None else v for v in rule_vals], 0.27, color="C7",
               label="best rule of thumb")
        ax.bar(x + 0.27, [strain_of(r, r["chosen"]) for r in with_strain], 0.27, color="C3",
               label="recommended")
        if np.any(np.isfinite(bare_vals)):
            ax.set_yscale("log")
            _plain_log(ax.yaxis)
        limits = {worst_clamp_strain(r)[1] for r in with_strain} - {None}
        for lim in limits:
            ax.axhline(lim, color="k", ls="--", lw=1, label=f"limit {_num(lim)}")
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
        ax.set_ylabel(f"worst clamp strain, {_strain_words(with_strain[0])}")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_title("Per case: the bare span, the best rule of thumb and the recommendation",
                     fontsize=10)
        parts.append(_img(fig))
    header = ["case", "span (m)", "tension", "TB 273", "bare span strain",
              "EBM agrees with TB 273", "recommended dampers per end", "worst clamp strain",
              "limit", "margin %", "fatigue life", "self-damping / damper power",
              "best feasible rule", "rules failing the limits"]
    rows = []
    for r in records:
        if r["status"] != "done":
            rows.append([_case_name(r), "", "", "", "", "", ("failed", "bad"), "", "", "", "",
                         "", "", ""])
            continue
        verdict = r.get("verdict") or {}
        bare = verdict.get("bare_span") or {}
        agree = bare.get("agrees_with_tb273")
        strain, limit = worst_clamp_strain(r)
        reco = r.get("recommendation") or {}
        a, b = reco.get("dampers_per_end", ["?", "?"])
        nfail = len(r["rules_failing"])
        length = r["problem"].get("span", {}).get("length")
        rows.append([_case_name(r), _num(length, 4) if length else "",
                     r.get("conditions", {}).get("tension", ""),
                     r.get("conditions", {}).get("tb273_verdict", ""),
                     bare.get("max_clamp_strain_microstrain"),
                     "n/a" if agree is None else (("yes", "good") if agree else ("NO", "bad")),
                     (f"{a}" if a == b else f"{a} / {b}",
                      "good" if reco.get("meets_limits", True) else "bad"),
                     strain, limit, None if reco.get("margin") is None
                     else 100 * reco["margin"],
                     _life(verdict["fatigue_life_years"]) if verdict else "n/a",
                     verdict.get("self_damping_over_damper_power"),
                     _rule_label(reco.get("best_rule") or "none feasible"),
                     (f"{nfail} of {len(r['baselines'])}", "bad" if nfail else "good")])
    agree_all = [((r.get("verdict") or {}).get("bare_span") or {}).get("agrees_with_tb273")
                 for r in done]
    known = [a for a in agree_all if a is not None]
    if known:
        parts.append(f"<p>On {sum(known)} of {len(known)} spans the energy balance and CIGRE "
                     "TB 273 agree on whether the bare span needs dampers.</p>")
    parts.append(_table(header, rows, left=(0, 2, 3, 12)))
    return "\n".join(parts)


def _optimise_as_record(folder: Path, manifest: dict) -> dict:
    """A single optimisation's run folder as a sweep case record (the same decision rule)."""
    import pandas as pd

    from sbopt.io.problem_file import parse_problem
    from sbopt.run.optimise import summary

    pf = parse_problem(manifest["inputs"], manifest["name"], folder)
    alt = folder / "alternatives.parquet"
    s = summary(pf, pd.read_parquet(folder / "front.parquet"),
                pd.read_parquet(folder / "baselines.parquet"),
                pd.read_parquet(alt) if alt.is_file() else None)
    objs = manifest["objectives"]
    reco = s["recommendation"]
    rules = s["baselines"]
    best = reco["best_rule"] or min(rules, key=lambda n: rules[n]["objectives"][objs[0]])
    history = []
    if (folder / "history.parquet").is_file():
        history = pd.read_parquet(folder / "history.parquet").to_dict("records")
    return {"id": manifest["name"], "index": 0, "status": "done", "problem": manifest["inputs"],
            "objectives": objs, "constraints": manifest["constraints"], "front": s["front"],
            "chosen": reco["design"], "recommendation": {k: v for k, v in reco.items()
                                                         if k != "design"},
            "baselines": rules, "best_rule": {"name": best, **rules[best]},
            "rules_failing": [n for n in rules if not rules[n]["feasible"]], "overrides": {},
            "conditions": s["conditions"], "verdict": s["verdict"],
            "plateau": s["plateau"], "history": history}


def _reference_words(manifest) -> str:
    return _Reference(manifest.get("clamp_mouth_offset_m")).words


def _versions_text(manifest) -> str:
    v = manifest.get("versions") or {}
    return ", ".join(f"{k} {val}" for k, val in v.items()) or "sbopt"


def _map(fn, tasks, jobs: int) -> list:
    """fn(*task) for each task, in order; on jobs worker processes when there is enough work."""
    if jobs <= 1 or len(tasks) < 4:
        return [fn(*t) for t in tasks]
    from joblib import Parallel, delayed

    return Parallel(n_jobs=jobs, backend="loky", batch_size="auto")(
        delayed(fn)(*t) for t in tasks)


def write_report(folder, out=None, jobs: int = 1) -> Path:
    """Write the report of a run folder; returns its path (default RUN/report.html).
    jobs: worker processes drawing the per-case sections (1: in this process)."""
    from sbopt.run.sweep import load_records

    folder = Path(folder)
    manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    out = Path(out) if out else folder / "report.html"
    if manifest.get("kind") == "sweep":
        from sbopt.run.sweep import LINE_FILE

        records = sorted(load_records(folder).values(), key=lambda r: r["index"])
        line_path = folder / LINE_FILE
        line = json.loads(line_path.read_text(encoding="utf-8")) if line_path.is_file() \
            else None
        sections = [_schedule_section(records, manifest, line),
                    _line_section(line, records, _Reference(manifest.get(
                        "clamp_mouth_offset_m"))),
                    _summary_section(records, manifest)]
        ref = _Reference(manifest.get("clamp_mouth_offset_m"))
        carriers = _band_carriers(records, (line or {}).get("tension_band_m", 100.0))
        from sbopt.run.line import group_key

        group_of = {}
        band_m = (line or {}).get("tension_band_m", 100.0)
        by_id = {r["id"]: r for r in records}
        for cid in carriers:
            group_of[group_key(by_id[cid], band_m)] = _case_heading(by_id[cid]).split(":")[0]

        def band_at(r):
            if r["status"] != "done" or r["id"] in carriers:
                return ""
            try:
                return group_of.get(group_key(r, band_m), "")
            except (KeyError, TypeError):
                return ""

        tasks = [(r, folder, _case_heading(r), ref, carriers.get(r["id"]), band_at(r))
                 for r in records]
        sections += _map(_case_section, tasks, jobs)
        title = f"sbopt sweep {manifest['name']}"
    else:
        rec = _optimise_as_record(folder, manifest)
        sections = [_case_section(rec, folder, manifest["name"])]
        title = f"sbopt run {manifest['name']}"
    body = "\n".join(sections)
    note = (f'<p class="note">Generated by {html.escape(_versions_text(manifest))} from the run '
            f'folder {html.escape(folder.name)} (created {html.escape(manifest.get("created", ""))}'
            '). Each case states which strain its figures are (by default the outer-layer wire '
            'at the suspension clamp mouth, zero-to-peak); distances are from the '
            f'{html.escape(_reference_words(manifest))} at each span end. Source of the models: O. Barry, Vibration Modeling and Analysis of a Single '
            'Conductor with Stockbridge Dampers, PhD thesis, University of Toronto, 2014.</p>')
    doc = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>"
           f"{html.escape(title)}</title><style>{CSS}</style></head><body>"
           f"<h1>{html.escape(title)}</h1>{note}{body}</body></html>\n")
    write_text_atomic(out, doc)
    return out
