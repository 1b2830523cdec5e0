"""The decision rule (issue 13): fewest dampers meeting every limit, then margin, robust
tie-break, de-duplication, and the edge cases (nothing feasible, rules only, zero values)."""

import pytest

from sbopt.solvers.decision import dedupe, margin, recommend

LIMIT = {"max_clamp_strain_microstrain": 150.0}
OBJS = ["max_clamp_strain_microstrain"]


def item(dists, strain, feasible=None, orient="heavy-to-mid", robust=None):
    """Dampers at distances (m) from x = 0 (a) and x = L (b) of a 300 m span."""
    a, b = dists
    ends = ["x0"] * len(a) + ["xL"] * len(b)
    it = {"positions_m": list(a) + [300.0 - x for x in b],
          "distances_from_end_m": list(a) + list(b), "ends": ends,
          "orientations": [orient] * len(ends),
          "objectives": {"max_clamp_strain_microstrain": strain},
          "constraint_values": {"max_clamp_strain_microstrain": strain},
          "feasible": strain <= 150.0 if feasible is None else feasible}
    if robust is not None:
        it["robust"] = {"robust_max_clamp_strain_microstrain": robust}
    return it


def test_fewest_dampers_beat_a_larger_margin():
    """The case that prompted the rule: 2 per end for a 1.7 % gain when 1 per end met the
    limit with a wide margin."""
    one = item(([1.0], [1.0]), 100.0)
    two = item(([1.0, 2.0], [1.0, 2.0]), 98.3)
    r = recommend([two, one], {}, OBJS, LIMIT)
    assert r["design"] is one and r["dampers_per_end"] == [1, 1]
    assert r["margin"] == pytest.approx(50.0 / 150.0)
    assert "fewest dampers" in r["reason"] and "33.3 % margin" in r["reason"]


def test_then_the_largest_margin_and_robust_ties():
    objs = ["max_clamp_strain_low_microstrain"]

    def with_low(it, robust_low):
        it["objectives"] = {objs[0]: it["objectives"]["max_clamp_strain_microstrain"]}
        it["robust"] = {"robust_max_clamp_strain_low_microstrain": robust_low}
        return it

    a = with_low(item(([1.0], [1.0]), 120.0), 140.0)
    b = with_low(item(([1.5], [1.5]), 110.0), 149.0)
    c = with_low(item(([1.2], [1.2]), 110.5), 125.0)  # within the 1 % tie margin of b
    r = recommend([a, b, c], {}, objs, LIMIT)
    assert r["design"] is c  # tied on margin with b, better robust value
    r = recommend([a, b, c], {}, objs, LIMIT, tie_margin=0.0)
    assert r["design"] is b


def test_margins_are_robust_when_the_problem_has_an_uncertainty_set():
    """The nominal optimum that a small change of the inputs takes over the limit loses to a
    layout whose worst case over the set stays under it."""
    nominal_best = item(([2.3], [2.3]), 148.0, feasible=True, robust=229.0)
    robust_best = item(([2.77], [2.77]), 169.0, feasible=True, robust=183.0)
    limit = {"max_clamp_strain_microstrain": 200.0}
    r = recommend([nominal_best, robust_best], {}, OBJS, limit)
    assert r["design"] is robust_best
    assert r["margin"] == pytest.approx(17.0 / 200.0)
    assert "robust" in r["reason"] and "worst case over the uncertainty set" in r["reason"]
    # no limits: the lowest worst case of the first objective
    r = recommend([nominal_best, robust_best], {}, OBJS, {})
    assert r["design"] is robust_best and "worst case" in r["reason"]


def test_dedupe_merges_designs_within_the_installation_tolerance():
    a = item(([1.000], [2.000]), 100.0)
    near = item(([1.004], [2.006]), 99.0)
    far = item(([1.02], [2.0]), 98.0)
    flipped = item(([1.0], [2.0]), 97.0, orient="heavy-to-end")
    assert dedupe([a, near, far, flipped]) == [a, far, flipped]
    assert len(dedupe([a] * 40)) == 1


def test_nothing_feasible_gives_the_least_violating_and_says_so():
    worse = item(([1.0], [1.0]), 400.0)
    least = item(([2.0], [2.0]), 200.0)
    r = recommend([worse, least], {"rule": item(([1.1], [1.1]), 300.0)}, OBJS, LIMIT)
    assert r["design"] is least and r["meets_limits"] is False
    assert r["margin"] == pytest.approx(-50.0 / 150.0)
    assert "No layout found meets every limit" in r["reason"] and "33.3 % over" in r["reason"]


def test_a_feasible_rule_with_fewer_dampers_wins_and_equal_rules_are_named():
    front = [item(([1.0, 2.0], [1.0, 2.0]), 60.0)]
    rule = item(([1.08], [1.08]), 120.0)
    r = recommend(front, {"epri": rule}, OBJS, LIMIT)
    assert r["design"] is rule and r["equals_rule"] == "epri"
    assert "equals the rule of thumb 'epri'" in r["reason"]
    # better than the best feasible rule: by how much, on the governing quantity
    r = recommend([item(([1.5], [1.5]), 90.0)], {"epri": rule}, OBJS, LIMIT)
    assert r["improvement_pct"] == pytest.approx(25.0) and "25.0 % lower" in r["reason"]


def test_zero_valued_rules_and_no_constraints_do_not_divide_by_zero():
    bare = item(([], []), 0.0)
    r = recommend([bare], {"bare-span": bare}, OBJS, LIMIT)
    assert r["improvement_pct"] is None and r["dampers_per_end"] == [0, 0]
    assert r["reason"].startswith("no damper (bare span)")
    r = recommend([item(([1.0], [1.0]), 5.0)], {}, OBJS, {})
    assert r["margin"] is None and "No limits are given" in r["reason"]
    assert margin(bare, {}) == (None, None)


def test_a_minimum_per_end_from_tb273():
    bare = item(([], []), 30.0)
    one = item(([1.0], [1.0]), 29.0)
    r = recommend([bare, one], {}, OBJS, LIMIT, min_per_end=1, min_reason="TB 273 says so")
    assert r["design"] is one and "TB 273 says so" in r["reason"]
    r = recommend([bare], {}, OBJS, LIMIT, min_per_end=1, min_reason="TB 273")
    assert r["design"] is bare and "could not be applied" in r["reason"]


def test_knee_rule_uses_pymoo_and_falls_back_to_the_margin():
    objs = ["max_clamp_strain_low_microstrain", "max_clamp_strain_high_microstrain"]
    pts = [(10.0, 100.0), (20.0, 40.0), (22.0, 38.0), (30.0, 36.0), (100.0, 35.0)]
    front = []
    for k, (lo, hi) in enumerate(pts):
        it = item(([1.0 + 0.1 * k], [1.0]), max(lo, hi))
        it["objectives"] = dict(zip(objs, (lo, hi)))
        front.append(it)
    r = recommend(front, {}, objs, LIMIT, rule="knee")
    assert r["design"] in front[1:3]  # the bend of the front, not an extreme
    r = recommend(front[:2], {}, objs, LIMIT, rule="knee")  # too few for a knee: margin
    assert r["design"] is front[1]
    with pytest.raises(ValueError, match="decision rule"):
        recommend(front, {}, objs, LIMIT, rule="best")


def test_a_tie_goes_to_the_widest_plateau_and_says_so():
    """Issue 30 section 4: designs within the tie margin are decided by how much their
    governing value rises when their dampers move within the plateau (the caller's
    evaluation); outside the tie margin the margin decides alone."""
    best = item(([1.95], [1.95]), 100.0)
    flat = item(([1.07], [1.07]), 101.2)  # within 1 % of the limit of the best: a tie
    far = item(([3.0], [3.0]), 104.0)  # 2.7 % worse: not a tie
    rises = {id(best): 0.30, id(flat): 0.08, id(far): 0.0}
    asked = []

    def plateau(tied):
        asked.append(len(tied))
        return [rises[id(d)] for d in tied]

    r = recommend([best, flat, far], {}, OBJS, LIMIT, plateau=plateau)
    assert r["design"] is flat and asked == [2]
    assert "widest plateau" in r["reason"] and "8.0 %" in r["reason"]
    assert "2 designs tie within 1 % of the best margin" in r["reason"]
    assert recommend([best, flat, far], {}, OBJS, LIMIT)["design"] is best  # no plateau given


def test_reason_in_words_with_tower_ids():
    """Issue 31: the "Why" names the metric in words with its unit (not its code name) and the
    span ends by the towers the span list gives."""
    from sbopt.solvers.decision import metric_unit, metric_words

    one = item(([1.1], [1.08]), 55.7)
    r = recommend([one], {}, OBJS, LIMIT, ends=("T100", "T101"))
    assert r["reason"].startswith("1 + 1 damper(s), mm from the suspension point — T100: 1100 "
                                  "mm (heavy-to-mid); T101: 1080 mm (heavy-to-mid).")
    assert ("worst suspension-clamp strain 55.7 microstrain against the limit 150 microstrain "
            "(62.9 % margin)") in r["reason"]
    assert "max_clamp_strain" not in r["reason"]
    assert r["reason"].startswith(r["layout_words"])
    assert metric_words("max_clamp_strain_high_microstrain") == (
        "worst suspension-clamp strain, high wind band (microstrain)")
    assert metric_words("robust_max_clamp_strain_microstrain", unit=False) == (
        "worst suspension-clamp strain, worst over the uncertainty set")
    assert metric_unit("max_damper_power_w") == "W" and metric_unit("damper_count") == ""


def test_the_tb273_floor_holds_at_each_end_of_an_asymmetric_layout():
    """Where TB 273 needs a damper at each end, a 1 + 0 layout with a wide margin must lose to
    a 1 + 1 one (issue 35: min() -> max() over the ends survived)."""
    one_end = item(([1.0], []), 60.0)
    both = item(([1.0], [1.0]), 100.0)
    r = recommend([one_end, both], {}, OBJS, LIMIT, min_per_end=1, min_reason="TB 273")
    assert r["design"] is both and r["dampers_per_end"] == [1, 1]
    other_way = item(([], [1.0]), 60.0)
    r = recommend([other_way, both], {}, OBJS, LIMIT, min_per_end=1, min_reason="TB 273")
    assert r["design"] is both
    # and a rule of thumb with one damper at one end is no better
    r = recommend([both], {"one-end-rule": one_end}, OBJS, LIMIT, min_per_end=1,
                  min_reason="TB 273")
    assert r["design"] is both and r["best_rule"] is None


def test_rules_only_and_a_feasible_rule_where_no_optimised_design_is():
    """No optimised design (the optimiser found none, or the front was empty): the rules are
    decided by the same rule, fewest dampers then margin; an infeasible front loses to any
    feasible rule, whose margin and governing limit are then the answer's; rules that leave an
    end bare are out where TB 273 needs dampers at each end."""
    one = item(([1.1], [1.1]), 140.0)
    two = item(([1.1, 2.2], [1.1, 2.2]), 90.0)
    wide = item(([1.3], [1.3]), 100.0)
    lopsided = item(([1.2, 2.4], []), 50.0)
    rules = {"two": two, "one": one, "wide": wide, "lopsided": lopsided}
    r = recommend([], rules, OBJS, LIMIT, min_per_end=1, min_reason="TB 273")
    assert r["design"] is wide and r["meets_limits"] is True
    assert r["margin"] == pytest.approx(50.0 / 150.0)
    assert r["best_rule"] == "wide" and r["equals_rule"] == "wide"
    assert r["best_rule_margin"] == pytest.approx(50.0 / 150.0)
    assert r["governing_limit"] == "max_clamp_strain_microstrain"
    r = recommend([], rules, OBJS, LIMIT)  # without the floor: 2 dampers, the largest margin
    assert r["design"] is lopsided and r["dampers_per_end"] == [2, 0]
    bad_front = [item(([1.0], [1.0]), 180.0), item(([2.0], [2.0]), 170.0)]
    r = recommend(bad_front, {"one": one}, OBJS, LIMIT)
    assert r["design"] is one and r["meets_limits"] is True
    assert r["margin"] == pytest.approx(10.0 / 150.0)
    assert r["governing_limit"] == "max_clamp_strain_microstrain"
    assert r["improvement_pct"] == pytest.approx(0.0)
    assert "6.7 % margin" in r["reason"]
    # a rule with as many dampers and a larger margin than the optimised design wins too
    r = recommend([item(([1.0], [1.0]), 130.0)], {"wide": wide}, OBJS, LIMIT)
    assert r["design"] is wide
    # ...and one with the same margin does not displace it
    same = item(([1.7], [1.7]), 130.0)
    design = item(([1.0], [1.0]), 130.0)
    assert recommend([design], {"same": same}, OBJS, LIMIT)["design"] is design
    with pytest.raises(ValueError, match=r"^nothing to decide between: the front and the "
                                         r"rules are empty$"):
        recommend([], {}, OBJS, LIMIT)
    with pytest.raises(ValueError, match=r"^decision rule 'best': one of fewest-then-margin, "
                                         r"knee$"):
        recommend([one], {}, OBJS, LIMIT, rule="best")
    assert recommend([one], {}, OBJS, LIMIT)["reason"].endswith(
        "(6.7 % margin). No rule of thumb meets the limits.")


def test_metric_words_and_units_for_every_kind_of_metric():
    """Words as the report prints them (sbopt's metric names: max_<what>[_<band>]_<unit>,
    robust_ and spread_ prefixes)."""
    from sbopt.solvers.decision import metric_unit, metric_words

    table = {
        "max_clamp_strain_microstrain": "worst suspension-clamp strain (microstrain)",
        "max_clamp_strain_low_microstrain":
            "worst suspension-clamp strain, low wind band (microstrain)",
        "robust_max_clamp_strain_microstrain":
            "worst suspension-clamp strain, worst over the uncertainty set (microstrain)",
        "spread_max_clamp_strain_microstrain":
            "spread of the worst suspension-clamp strain (microstrain)",
        "max_damper_clamp_strain_microstrain": "worst damper-clamp strain (microstrain)",
        "max_amplitude_over_diameter": "largest antinode amplitude over D",
        "max_damper_clamp_displacement_mm": "largest damper-clamp displacement (mm)",
        "max_damper_power_w": "largest power one damper dissipates (W)",
        "damper_count": "number of dampers",
        "fatigue_life_years": "fatigue life (years)",
        "robust_fatigue_life_years": "fatigue life, worst over the uncertainty set (years)",
        "spread_fatigue_life_years": "spread of the fatigue life (years)",
        "fatigue_damage_per_year": "fatigue damage per year",
        "some_new_metric_mm": "some new metric (mm)",
        "plain_ratio": "plain ratio",
    }
    for name, words in table.items():
        assert metric_words(name) == words, name
        unit = words[words.rindex("(") + 1:-1] if words.endswith(")") else ""
        assert metric_unit(name) == unit, name
        bare = words[: words.rindex(" (")] if words.endswith(")") else words
        assert metric_words(name, unit=False) == bare, name


def test_margins_at_the_edges():
    """A limit of 0 counts in absolute terms; the smallest margin governs, the first of two
    equal ones; robust values are used only when asked; designs exactly at the installation
    tolerance apart are one design, a custom tolerance is honoured."""
    it = {"constraint_values": {"a": 3.0, "b": 6.0}, "robust": {"robust_a": 9.0}}
    assert margin(it, {"a": 0.0}) == (-3.0, "a")
    assert margin(it, {"a": 10.0, "b": 20.0}) == (pytest.approx(0.7), "a")
    assert margin(it, {"b": 20.0, "a": 10.0}) == (pytest.approx(0.7), "b")
    assert margin(it, {"a": 10.0, "b": 7.0}) == (pytest.approx(1 / 7), "b")
    assert margin(it, {"a": 10.0}) == (pytest.approx(0.7), "a")
    assert margin(it, {"a": 10.0}, robust=True) == (pytest.approx(0.1), "a")
    a = item(([1.0], [2.0]), 100.0)
    b = item(([1.0 + 0.0075], [2.0]), 100.0)
    assert dedupe([a, b], tolerance_m=0.0075 + 1e-12) == [a]
    assert dedupe([a, b], tolerance_m=0.005) == [a, b]
    assert len(recommend([a, b], {}, OBJS, LIMIT, tolerance_m=0.005)["design"]["ends"]) == 2


def test_every_reason_in_full():
    """The reason a report and a crew sheet print, sentence by sentence, for each branch of
    the rule: no limits (nominal and robust), none met, met by margin, robust margin or knee,
    the best rule beaten (with its gain, or without a value to compare), no rule feasible."""
    lay = ("1 + 2 damper(s), mm from the suspension point — start: 1000 mm (heavy-to-mid); "
           "end: 1500 mm (heavy-to-mid), 2500 mm (heavy-to-mid).")
    d = item(([1.0], [1.5, 2.5]), 120.0)
    r = recommend([d], {}, OBJS, {})
    assert r["reason"] == lay + (
        " No limits are given, so this is the lowest worst suspension-clamp strain "
        "(microstrain) found; give [constraints] for a recommendation that meets limits with "
        "the fewest dampers.")
    assert r["layout_words"] == lay
    rob = item(([1.0], [1.5, 2.5]), 120.0, robust=130.0)
    assert recommend([rob], {}, OBJS, {})["reason"] == lay + (
        " No limits are given, so this is the lowest worst case of the worst suspension-clamp "
        "strain (microstrain) over the uncertainty set; give [constraints] for a "
        "recommendation that meets limits with the fewest dampers.")
    over = item(([1.0], [1.5, 2.5]), 180.0)
    assert recommend([over], {}, OBJS, LIMIT)["reason"] == lay + (
        " No layout found meets every limit: this one violates them least (worst "
        "suspension-clamp strain 180 microstrain against the limit 150 microstrain, 20.0 % "
        "over). Add dampers, change the damper or the tension.")
    rule = item(([1.2], [1.2, 2.2]), 135.0)
    assert recommend([d], {"epri": rule}, OBJS, LIMIT)["reason"] == lay + (
        " The fewest dampers that meet every limit, then the largest margin: worst "
        "suspension-clamp strain 120 microstrain against the limit 150 microstrain (20.0 % "
        "margin). Best feasible rule of thumb: 'epri' with 10.0 % margin, 11.1 % lower worst "
        "suspension-clamp strain.")
    assert recommend([rob], {}, OBJS, LIMIT)["reason"] == lay + (
        " The fewest dampers that meet every limit, then the largest robust margin: worst "
        "suspension-clamp strain, worst case over the uncertainty set 130 microstrain "
        "against the limit 150 microstrain (13.3 % margin). No rule of thumb meets the "
        "limits.")
    objs = ["max_clamp_strain_low_microstrain", "max_clamp_strain_high_microstrain"]
    k = dict(d, objectives=dict(zip(objs, (1.0, 2.0))))
    assert recommend([k], {}, objs, LIMIT, rule="knee")["reason"] == lay + (
        " The fewest dampers that meet every limit, then the knee of the front: worst "
        "suspension-clamp strain 120 microstrain against the limit 150 microstrain (20.0 % "
        "margin). No rule of thumb meets the limits.")
    ratio = {"max_amplitude_over_diameter": 0.5}
    a = dict(d, constraint_values={"max_amplitude_over_diameter": 0.25},
             objectives={"max_amplitude_over_diameter": 0.25})
    assert recommend([a], {}, ["max_amplitude_over_diameter"], ratio)["reason"] == lay + (
        " The fewest dampers that meet every limit, then the largest margin: largest antinode "
        "amplitude over D 0.25 against the limit 0.5 (50.0 % margin). No rule of thumb meets "
        "the limits.")


def test_same_layout_at_its_default_and_a_custom_tolerance():
    from sbopt.solvers.decision import same_layout

    a = item(([1.0], [2.0]), 100.0)
    assert same_layout(a, item(([1.005], [2.0]), 90.0))  # 5 mm: one installation
    assert not same_layout(a, item(([1.02], [2.0]), 90.0))  # 20 mm: two
    assert same_layout(a, item(([1.25], [2.0]), 90.0), tolerance_m=0.25)  # exactly at it
    assert not same_layout(a, item(([1.0], [2.0]), 90.0, orient="heavy-to-end"))


def test_the_knee_does_not_depend_on_the_objectives_units_or_origin():
    """Normalised per objective: scaling one objective (mm vs m, 1000x or 1/1000) or shifting
    it, or adding a constant objective, leaves the knee where it was."""
    base = [(10.0, 100.0), (20.0, 40.0), (22.0, 38.0), (30.0, 36.0), (100.0, 35.0)]

    def front(pts, names):
        out = []
        for k, vals in enumerate(pts):
            it = item(([1.0 + 0.1 * k], [1.0]), 100.0)
            it["objectives"] = dict(zip(names, vals))
            out.append(it)
        return out

    objs = ["max_clamp_strain_low_microstrain", "max_clamp_strain_high_microstrain"]
    picks = []
    for tr in (lambda lo, hi: (lo, hi), lambda lo, hi: (1000 * lo, hi),
               lambda lo, hi: (lo / 1000, hi + 500), lambda lo, hi: (lo, hi / 1000)):
        f = front([tr(*p) for p in base], objs)
        picks.append(f.index(recommend(f, {}, objs, LIMIT, rule="knee")["design"]))
    three = objs + ["damper_count"]
    f = front([(lo, hi, 2.0) for lo, hi in base], three)
    picks.append(f.index(recommend(f, {}, three, LIMIT, rule="knee")["design"]))
    assert picks[0] in (1, 2) and picks == [picks[0]] * 5
    # three designs are enough for a knee; one objective is not
    f = front([(10.0, 100.0), (20.0, 40.0), (100.0, 35.0)], objs)
    assert recommend(f, {}, objs, LIMIT, rule="knee")["design"] is f[1]
    one = front([(p[1],) for p in base], objs[1:])
    for it, m in zip(one, (140.0, 120.0, 149.0, 130.0, 145.0)):
        it["constraint_values"] = {"max_clamp_strain_microstrain": m}
    assert recommend(one, {}, objs[1:], LIMIT, rule="knee")["design"] is one[1]  # margin
    # a front pymoo finds no knee on: the margin decides
    flat = front([(0.0, 100.0), (5.0, 50.0), (6.0, 49.0), (50.0, 45.0), (52.0, 6.0), (53.0, 5.0),
                  (100.0, 0.0)], objs)
    for it, m in zip(flat, (140.0, 120.0, 149.0, 130.0, 110.0, 145.0, 135.0)):
        it["constraint_values"] = {"max_clamp_strain_microstrain": m}
    assert recommend(flat, {}, objs, LIMIT, rule="knee")["design"] is flat[4]


def test_without_limits_the_lowest_first_objective_of_several():
    objs = ["max_clamp_strain_microstrain", "max_damper_power_w"]
    a, b = item(([1.0], [1.0]), 120.0), item(([2.0], [2.0]), 110.0)
    for it in (a, b):
        it["objectives"]["max_damper_power_w"] = 1.0
    assert recommend([a, b], {}, objs, {})["design"] is b
    # a robust value of the second objective only does not make the choice robust
    b["robust"] = {"robust_max_damper_power_w": 9.0}
    r = recommend([a, b], {}, objs, {})
    assert r["design"] is b and "uncertainty set" not in r["reason"]
    # robust values on some designs only: the nominal first objective decides
    b["robust"] = {"robust_max_clamp_strain_microstrain": 100.0}
    assert recommend([a, b], {}, objs, {})["design"] is b
    a["robust"] = {"robust_max_clamp_strain_microstrain": 90.0}
    assert recommend([a, b], {}, objs, {})["design"] is a


def test_robust_margins_decide_the_least_violating_the_rules_and_the_governing_limit():
    limits = {"max_clamp_strain_microstrain": 150.0, "max_damper_clamp_strain_microstrain": 150.0}

    def two(strain, damper_strain, rob, rob_damper, dists=([1.0], [1.0]), feasible=None):
        it = item(dists, strain, feasible=feasible)
        it["constraint_values"]["max_damper_clamp_strain_microstrain"] = damper_strain
        it["robust"] = {"robust_max_clamp_strain_microstrain": rob,
                        "robust_max_damper_clamp_strain_microstrain": rob_damper}
        return it

    # nothing feasible: nominally x violates least, over the set y does
    x = two(160.0, 100.0, 250.0, 100.0, feasible=False)
    y = two(170.0, 100.0, 180.0, 100.0, ([2.0], [2.0]), feasible=False)
    assert recommend([x, y], {}, OBJS, limits)["design"] is y
    # rules only: the robust margin picks the rule
    r1 = two(100.0, 100.0, 149.0, 100.0)
    r2 = two(120.0, 130.0, 125.0, 100.0, ([2.0], [2.0]))  # nominally its damper clamp governs
    r = recommend([], {"r1": r1, "r2": r2}, OBJS, limits)
    assert r["design"] is r2 and r["best_rule"] == "r2"
    # the best rule among feasible ones is robust too, and its gain is on robust values
    d = two(90.0, 100.0, 110.0, 100.0, ([3.0], [3.0]))
    r = recommend([d], {"r1": r1, "r2": r2}, OBJS, limits)
    assert r["design"] is d and r["best_rule"] == "r2"
    assert r["improvement_pct"] == pytest.approx(100 * (1 - 110.0 / 125.0))
    # an infeasible optimum yields to a feasible rule, governed by the robust values
    bad = two(140.0, 200.0, 140.0, 120.0, ([3.0], [3.0]), feasible=False)
    r = recommend([bad], {"r2": r2}, OBJS, limits)
    assert r["design"] is r2 and r["governing_limit"] == "max_clamp_strain_microstrain"


def test_rules_tied_on_margin_are_decided_by_the_first_objective():
    objs = ["max_damper_power_w"]
    r1 = item(([1.0], [1.0]), 100.0)
    r2 = item(([2.0], [2.0]), 101.0)  # within the 1 % tie margin of r1
    r1["objectives"], r2["objectives"] = {objs[0]: 5.0}, {objs[0]: 3.0}
    d = item(([1.0, 2.0], [1.0, 2.0]), 90.0)
    d["objectives"] = {objs[0]: 9.0}
    r = recommend([d], {"r1": r1, "r2": r2}, objs, LIMIT)
    assert r["best_rule"] == "r2" and r["design"] is r2  # fewer dampers than d
    assert recommend([d], {"r1": r1, "r2": r2}, objs, LIMIT, tie_margin=0.0)["best_rule"] == "r1"


def test_a_rule_at_the_limit_against_an_optimum_at_the_limit():
    """Margins of exactly 0 are margins, not missing values: an optimum and a rule both at the
    limit with as many dampers keep the optimum; a rule with a margin beats an optimum at the
    limit."""
    d = item(([1.0], [1.0]), 150.0)
    at = item(([2.0], [2.0]), 150.0)
    assert recommend([d], {"at": at}, OBJS, LIMIT)["design"] is d
    better = item(([2.0], [2.0]), 75.0)
    assert recommend([d], {"better": better}, OBJS, LIMIT)["design"] is better


def test_tolerance_merges_the_front_and_names_the_rule_it_equals():
    a = item(([1.0], [1.0]), 140.0)
    b = item(([1.1], [1.0]), 100.0)
    assert recommend([a, b], {}, OBJS, LIMIT)["design"] is b
    r = recommend([a, b], {"near": item(([1.15], [1.0]), 145.0)}, OBJS, LIMIT, tolerance_m=0.2)
    assert r["design"] is a and r["equals_rule"] == "near"
    assert r["rule"] == "fewest-then-margin"
    assert recommend([a, b], {}, OBJS, LIMIT, rule="knee")["rule"] == "knee"


def test_a_gain_against_a_rule_on_small_values():
    ratio = {"max_amplitude_over_diameter": 0.8}
    objs = ["max_amplitude_over_diameter"]

    def amp(dists, v):
        it = item(dists, 100.0)
        it["objectives"] = {objs[0]: v}
        it["constraint_values"] = {objs[0]: v}
        return it

    r = recommend([amp(([1.0], [1.0]), 0.2)], {"rule": amp(([2.0], [2.0]), 0.5)}, objs, ratio)
    assert r["improvement_pct"] == pytest.approx(60.0)
    # a rule whose value is 0 leaves no gain to state
    z = recommend([amp(([1.0], [1.0]), 0.0)], {"zero": amp(([2.0], [2.0]), 0.0)}, objs, ratio)
    assert z["improvement_pct"] is None
    assert z["reason"].endswith("Best feasible rule of thumb: 'zero' with 100.0 % margin.")


def test_a_floor_per_end_without_a_reason_and_a_tie_note_in_full():
    one = item(([1.0], [1.0]), 100.0)
    r = recommend([one], {}, OBJS, LIMIT, min_per_end=1)
    assert r["reason"].endswith("No rule of thumb meets the limits. At least 1 damper(s) per end.")
    best = item(([1.95], [1.95]), 100.0)
    mid = item(([1.5], [1.5]), 100.5)
    flat = item(([1.07], [1.07]), 101.2)
    rises = {id(best): 0.30, id(mid): 0.12, id(flat): 0.08}
    r = recommend([best, mid, flat], {}, OBJS, LIMIT, plateau=lambda t: [rises[id(d)] for d in t])
    assert r["design"] is flat
    assert r["reason"] == (
        "1 + 1 damper(s), mm from the suspension point — start: 1070 mm (heavy-to-mid); end: "
        "1070 mm (heavy-to-mid). The fewest dampers that meet every limit, then the largest "
        "margin: worst suspension-clamp strain 101 microstrain against the limit 150 "
        "microstrain (32.5 % margin). No rule of thumb meets the limits. 3 designs tie within "
        "1 % of the best margin: this one's governing value rises least when its dampers move "
        "within the plateau (8.0 %, the others 12.0-30.0 %), the widest plateau.")
    # no plateau, equal first objectives: the larger margin
    near = item(([1.2], [1.2]), 100.8)
    near["objectives"] = dict(best["objectives"])
    assert recommend([near, best], {}, OBJS, LIMIT)["design"] is best
    # equal rises: the larger margin
    even = recommend([best, flat], {}, OBJS, LIMIT, plateau=lambda t: [0.1] * len(t))
    assert even["design"] is best


def test_a_plateau_is_asked_only_about_a_tie():
    asked = []
    best, far = item(([1.95], [1.95]), 100.0), item(([3.0], [3.0]), 110.0)
    r = recommend([best, far], {}, OBJS, LIMIT, plateau=lambda t: asked.append(t) or [0.0])
    assert r["design"] is best and asked == [] and "tie" not in r["reason"]


def test_metric_words_of_the_fatigue_metrics():
    from sbopt.solvers.decision import metric_unit, metric_words

    assert metric_words("fatigue_life_years") == "fatigue life (years)"
    assert metric_words("fatigue_life_years", unit=False) == "fatigue life"
    assert metric_words("robust_fatigue_life_years") == (
        "fatigue life, worst over the uncertainty set (years)")
    assert metric_words("fatigue_damage_per_year") == "fatigue damage per year"
    assert [metric_unit(n) for n in ("fatigue_life_years", "max_damper_power_w",
                                     "max_damper_clamp_displacement_mm", "damper_count")] == [
        "years", "W", "mm", ""]
