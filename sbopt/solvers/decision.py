"""Decision making: the one layout to recommend from a front and the rules of thumb.

The rule (used by reports, sweeps, ``schedule.csv`` and ``--json`` alike):

1. Designs within the installation tolerance of each other (same ends and orientations, every
   clamp within ``tolerance_m``, default 10 mm) are one design; the first is kept.
2. Feasible designs first: every ``[constraints]`` limit met and the geometry valid.
3. The fewest dampers.
4. Then the largest margin to the limits, ``min_j (limit_j - value_j) / limit_j`` (a fraction;
   0.2 = the governing quantity is 20 % under its limit), or, with ``rule = "knee"``, the knee
   of the front among those designs (pymoo's high trade-off points), falling back to the margin
   when the front is too small to have one.
5. Designs within ``tie_margin`` (default 0.01) of the best margin are a tie, broken by the
   widest plateau: the design whose governing value rises least when its dampers move within
   the plateau (``[decision] plateau``, default +-10 % of each distance; the caller evaluates
   it), else by the lowest robust value of the first objective when robust objectives exist.

When the designs carry robust values of the constrained metrics (a problem with an
``[uncertainty]`` table), margins are taken on those worst cases over the uncertainty set:
"robust if the problem asks for it". Feasibility stays the nominal one.

With no feasible design the least violating one is returned (``meets_limits`` false). With no
constraints at all "the fewest dampers meeting the limits" means nothing (the bare span would
always win), so the lowest first objective is returned and the reason says so.

Items are the summary dicts of :func:`sbopt.run.optimise.summary`: ``positions_m``,
``distances_from_end_m``, ``ends``, ``orientations``, ``objectives``, ``constraint_values``,
``feasible`` and optionally ``robust``.
"""

from __future__ import annotations

import math

__all__ = ["DECISION_RULES", "dedupe", "margin", "recommend", "same_layout", "damper_count",
           "metric_words", "metric_unit"]

DECISION_RULES = ("fewest-then-margin", "knee")
"""Decision rules: the default, and the knee of the front among the fewest-damper designs."""


_METRIC_WORDS = {
    "max_clamp_strain": "worst suspension-clamp strain",
    "max_damper_clamp_strain": "worst damper-clamp strain",
    "max_amplitude_over_diameter": "largest antinode amplitude over D",
    "max_damper_clamp_displacement": "largest damper-clamp displacement",
    "max_damper_power": "largest power one damper dissipates",
    "damper_count": "number of dampers",
    "fatigue_life": "fatigue life",
    "fatigue_damage_per_year": "fatigue damage per year",
}
_UNITS = {"_microstrain": "microstrain", "_mm": "mm", "_w": "W", "_years": "years"}


def metric_words(name: str, unit: bool = True) -> str:
    """A metric's name in words with its unit: ``max_clamp_strain_low_microstrain`` ->
    "worst suspension-clamp strain, low wind band (microstrain)"; robust_ and spread_
    metrics say so. unit=False leaves the unit out (see :func:`metric_unit`)."""
    prefix = after = ""
    if name.startswith("robust_"):
        name, after = name[len("robust_"):], ", worst over the uncertainty set"
    elif name.startswith("spread_"):
        name, prefix = name[len("spread_"):], "spread of the "
    suffix = next((s for s in _UNITS if name.endswith(s)), "")
    tail = f" ({_UNITS[suffix]})" if suffix and unit else ""
    name = name[: len(name) - len(suffix)]
    for stem, words in _METRIC_WORDS.items():
        if name == stem:
            return prefix + words + after + tail
        if name.startswith(stem + "_"):
            return prefix + words + f", {name[len(stem) + 1:]} wind band" + after + tail
    return prefix + name.replace("_", " ") + after + tail


def metric_unit(name: str) -> str:
    """The unit of a metric from its name's suffix ("microstrain", "mm", "W", "years"; "" for
    counts and ratios)."""
    return next((u for s, u in _UNITS.items() if name.endswith(s)), "")


def damper_count(item: dict) -> int:
    """Dampers in a layout (both ends)."""
    return len(item["positions_m"])


def _per_end(item: dict) -> tuple[int, int]:
    return item["ends"].count("x0"), item["ends"].count("xL")


def same_layout(a: dict, b: dict, tolerance_m: float = 0.01) -> bool:
    """Whether two layouts are one installation: same ends and orientations, every clamp within
    tolerance_m (m) of its counterpart."""
    if a["ends"] != b["ends"] or list(a["orientations"]) != list(b["orientations"]):
        return False
    return all(abs(p - q) <= tolerance_m for p, q in zip(a["positions_m"], b["positions_m"]))


def dedupe(items: list[dict], tolerance_m: float = 0.01) -> list[dict]:
    """Items with layouts within the installation tolerance merged (the first kept)."""
    out: list[dict] = []
    for it in items:
        if not any(same_layout(it, kept, tolerance_m) for kept in out):
            out.append(it)
    return out


def _value(item: dict, name: str, robust: bool) -> float:
    if robust:
        rob = (item.get("robust") or {}).get(f"robust_{name}")
        if rob is not None:
            return float(rob)
    return float(item["constraint_values"][name])


def margin(item: dict, constraints: dict[str, float],
           robust: bool = False) -> tuple[float | None, str | None]:
    """(smallest relative margin to a limit, the governing limit's name); (None, None) without
    constraints. A limit of 0 is taken in absolute terms. robust: use the worst case over the
    uncertainty set (``robust_<metric>``) where the item has it."""
    best, name = math.inf, None
    for n, limit in constraints.items():
        value = _value(item, n, robust)
        m = (limit - value) / abs(limit) if limit else -value
        if m < best:
            best, name = m, n
    return (None, None) if name is None else (float(best), name)


def _robust_key(item: dict, objectives: list[str]) -> float:
    """The first objective's worst case over the uncertainty set, else its nominal value."""
    rob = item.get("robust") or {}
    for k in (f"robust_{objectives[0]}", objectives[0]):
        if k in rob:
            return float(rob[k])
    return float(item["objectives"][objectives[0]])


def _knee(cands: list[dict], objectives: list[str]):
    import numpy as np
    from pymoo.mcdm.high_tradeoff import HighTradeoffPoints

    f = np.array([[c["objectives"][o] for o in objectives] for c in cands], float)
    if len(cands) < 3 or f.shape[1] < 2:
        return None
    span = f.max(axis=0) - f.min(axis=0)
    f = (f - f.min(axis=0)) / np.where(span > 0, span, 1.0)
    try:
        idx = HighTradeoffPoints().do(f)
    except Exception:  # pymoo finds no knee on degenerate fronts
        return None
    if idx is None or len(np.atleast_1d(idx)) == 0:
        return None
    idx = np.atleast_1d(idx)
    # several knees: the one nearest the ideal point
    return cands[int(idx[np.argmin(np.linalg.norm(f[idx], axis=1))])]


def _is_robust(items, constraints, objectives) -> bool:
    names = list(constraints) or objectives[:1]
    return any(f"robust_{n}" in (d.get("robust") or {}) for d in items for n in names)


def _pick(items, constraints, objectives, rule, tie_margin, min_per_end, robust,
          plateau=None, notes=None):
    """(item, margin, governing) by the rule, or None when items is empty. robust: margins on
    the worst case over the uncertainty set. plateau: callable(items) -> how much each item's
    governing value rises when its dampers move within the plateau (fractions), breaking a tie
    of margins in favour of the flattest; notes: a list the tie-break's words are appended
    to."""
    if rule not in DECISION_RULES:
        raise ValueError(f"decision rule {rule!r}: one of {', '.join(DECISION_RULES)}")
    items = [d for d in items if min(_per_end(d)) >= min_per_end]
    if not items:
        return None
    first = objectives[0]
    if not constraints:
        key = f"robust_{first}"
        if robust and all(key in (d.get("robust") or {}) for d in items):
            return min(items, key=lambda d: d["robust"][key]), None, None
        return min(items, key=lambda d: d["objectives"][first]), None, None

    def picked(d):
        return (d, *margin(d, constraints, robust))

    feasible = [d for d in items if d["feasible"]]
    if not feasible:  # the least violating
        return picked(max(items, key=lambda d: margin(d, constraints, robust)[0]))
    fewest = min(damper_count(d) for d in feasible)
    cands = [d for d in feasible if damper_count(d) == fewest]
    if rule == "knee":
        knee = _knee(cands, objectives)
        if knee is not None:
            return picked(knee)
    scored = [(margin(d, constraints, robust)[0], d) for d in cands]
    top = max(m for m, _ in scored)
    tied = [(m, d) for m, d in scored if m >= top - tie_margin]
    if plateau is not None and len(tied) > 1:
        rise = plateau([d for _, d in tied])
        order = sorted(range(len(tied)), key=lambda i: (rise[i], -tied[i][0]))
        best = order[0]
        if notes is not None:
            others = [rise[i] for i in order[1:]]
            notes.append(f"{len(tied)} designs tie within {100 * tie_margin:g} % of the best "
                         f"margin: this one's governing value rises least when its dampers "
                         f"move within the plateau ({100 * rise[best]:.1f} %, the others "
                         f"{100 * min(others):.1f}-{100 * max(others):.1f} %), the widest "
                         "plateau")
        return picked(tied[best][1])
    return picked(min(tied, key=lambda md: (_robust_key(md[1], objectives), -md[0]))[1])


def _layout_words(item: dict, ends=("start", "end")) -> str:
    a, b = _per_end(item)
    if a + b == 0:
        return "no damper (bare span)"
    parts = []
    for end, label in zip(("x0", "xL"), ends):
        ds = [f"{d * 1e3:.0f} mm ({o})" for d, e, o in zip(
            item["distances_from_end_m"], item["ends"], item["orientations"]) if e == end]
        if ds:
            parts.append(f"{label}: " + ", ".join(ds))
    return f"{a} + {b} damper(s), mm from the suspension point — " + "; ".join(parts)


def recommend(front: list[dict], baselines: dict[str, dict], objectives: list[str],
              constraints: dict[str, float], rule: str = "fewest-then-margin",
              tolerance_m: float = 0.01, tie_margin: float = 0.01, min_per_end: int = 0,
              min_reason: str = "", plateau=None, ends=("start", "end")) -> dict:
    """The recommended layout and why, from a front (list of items) and rules (name -> item).

    ends: the names of the span ends at x = 0 and x = L in the reason (tower ids).

    min_per_end: fewest dampers at each end a recommendation may have (1 where CIGRE TB 273
    says the span needs dampers), with min_reason saying why; designs with fewer are left
    out (when nothing is left, the constraint is dropped and the reason says so).

    Returns ``{"design", "rule", "meets_limits", "margin", "governing_limit",
    "dampers_per_end" ([start, end]), "best_rule", "best_rule_margin", "equals_rule",
    "improvement_pct", "reason", "layout_words"}`` (layout_words: the reason's first
    sentence, the layout in words). ``improvement_pct``: how much lower the governing
    quantity is than under the best feasible rule of thumb, % (None when there is no feasible
    rule or its value is 0).
    """
    if rule not in DECISION_RULES:
        raise ValueError(f"decision rule {rule!r}: one of {', '.join(DECISION_RULES)}")
    if not front and not baselines:
        raise ValueError("nothing to decide between: the front and the rules are empty")
    front = dedupe(list(front), tolerance_m)
    floor_note = ""
    if min_per_end and not any(min(_per_end(d)) >= min_per_end
                               for d in front + list(baselines.values())):
        floor_note = (f" No layout considered has {min_per_end} damper(s) at each end, so "
                      f"that minimum ({min_reason}) could not be applied.")
        min_per_end = 0
    robust = _is_robust(front + list(baselines.values()), constraints, objectives)
    notes: list[str] = []
    picked = _pick(front, constraints, objectives, rule, tie_margin, min_per_end, robust,
                   plateau, notes)
    if picked is None:  # no optimised design: the rules are all there is
        picked = _pick(list(baselines.values()), constraints, objectives, rule, tie_margin,
                       min_per_end, robust)
    design, m, governing = picked
    meets = bool(design["feasible"])
    feas_rules = {n: b for n, b in baselines.items() if b["feasible"]
                  and min(_per_end(b)) >= min_per_end}
    best_rule = best_rule_margin = None
    if feas_rules:
        br, brm, _ = _pick(list(feas_rules.values()), constraints, objectives,
                           "fewest-then-margin", tie_margin, 0, robust)
        best_rule = next(n for n, b in feas_rules.items() if b is br)
        best_rule_margin = brm
    # a rule better than every optimised design (e.g. fewer dampers) is the recommendation
    if best_rule is not None and meets:
        br = feas_rules[best_rule]
        if (damper_count(br), -(best_rule_margin or 0.0)) < (damper_count(design), -(m or 0.0)):
            design, m = br, best_rule_margin
    if best_rule is not None and not meets:
        design, m = feas_rules[best_rule], best_rule_margin
        meets = True
        governing = margin(design, constraints, robust)[1]
    equals = next((n for n, b in baselines.items() if same_layout(design, b, tolerance_m)),
                  None)
    improvement = None
    if best_rule is not None and governing is not None:
        rv = _value(feas_rules[best_rule], governing, robust)
        dv = _value(design, governing, robust)
        if rv > 0:
            improvement = 100.0 * (1.0 - dv / rv)
    a, b = _per_end(design)
    reason = _reason(design, meets, m, governing, constraints, objectives, best_rule,
                     best_rule_margin, equals, improvement, rule, robust, ends)
    if notes and picked is not None and picked[0] is design:
        reason += " " + notes[0][0].upper() + notes[0][1:] + "."
    if min_per_end:
        reason += f" At least {min_per_end} damper(s) per end" + (
            f": {min_reason}." if min_reason else ".")
    reason += floor_note
    return {"design": design, "rule": rule, "meets_limits": meets,
            "margin": m, "governing_limit": governing, "dampers_per_end": [a, b],
            "best_rule": best_rule, "best_rule_margin": best_rule_margin,
            "equals_rule": equals, "improvement_pct": improvement, "reason": reason,
            "layout_words": _layout_words(design, ends) + "."}


def _reason(design, meets, m, governing, constraints, objectives, best_rule, best_rule_margin,
            equals, improvement, rule, robust, ends) -> str:
    words = [_layout_words(design, ends) + "."]
    if not constraints:
        what = (f"the lowest worst case of the {metric_words(objectives[0])} over the "
                "uncertainty set" if robust else
                f"the lowest {metric_words(objectives[0])} found")
        words.append(f"No limits are given, so this is {what}; give [constraints] for a "
                     "recommendation that meets limits with the fewest dampers.")
        return " ".join(words)
    value = _value(design, governing, robust)
    limit = constraints[governing]
    unit = (" " + metric_unit(governing)) if metric_unit(governing) else ""
    governing = metric_words(governing, unit=False)
    if robust:
        governing = f"{governing}, worst case over the uncertainty set"
    if not meets:
        words.append(f"No layout found meets every limit: this one violates them least "
                     f"({governing} {value:.3g}{unit} against the limit {limit:.3g}{unit}, "
                     f"{-100 * m:.1f} % over). Add dampers, change the damper or the tension.")
        return " ".join(words)
    how = ("the knee of the front" if rule == "knee" else
           "the largest robust margin" if robust else "the largest margin")
    words.append(f"The fewest dampers that meet every limit, then {how}: {governing} "
                 f"{value:.3g}{unit} against the limit {limit:.3g}{unit} "
                 f"({100 * m:.1f} % margin).")
    if equals is not None:
        words.append(f"The optimum equals the rule of thumb {equals!r}.")
    elif best_rule is not None:
        gain = (f", {improvement:.1f} % lower {governing}" if improvement is not None
                else "")
        words.append(f"Best feasible rule of thumb: {best_rule!r} with "
                     f"{100 * best_rule_margin:.1f} % margin{gain}.")
    else:  # no rule of thumb is feasible (with the floor per end, where there is one)
        words.append("No rule of thumb meets the limits.")
    return " ".join(words)
