"""Mutation score of the modules that decide what a crew installs (issue 35).

mutmut (https://mutmut.readthedocs.io) changes one operator, constant or call at a time in a
module and runs the tests that reach the changed function; a mutant the tests do not notice
"survives". The modules and the tests that guard each are ``[tool.mutmut]`` in pyproject.toml
(``only_mutate``) and ``GUARDS`` below; install with ``pip install -e '.[mutation]'``. Each module runs in its own scratch copy of the tree
(mutmut writes a ``mutants/`` folder beside the code), so the working tree is not touched.

Prints, per module: mutants, killed (including timeouts), survived, not reached by any test,
and the score killed / (killed + survived + not reached): equivalent mutants are left out,
mutants no guarding test reaches count as survivors; then every survivor with its diff, unless it is
equivalent (``ACCEPTED`` and the float-coercion rule, each with its reason, counted apart). Exits 1 when
the overall score of non-equivalent mutants is under ``--goal`` (default 90 %).

Numba-compiled kernels (``@njit``) and other decorated functions are not mutated by mutmut;
their slips are the business of scripts/slip_check.py and the kernel-against-numpy tests.

Slow: hours for every module on 2 cores; not in CI. One module:
    python scripts/mutation_score.py --only sbopt/physics/span_model/tension.py
Usage: python scripts/mutation_score.py [--only PATH ...] [--jobs 2] [--goal 90] [--keep DIR]
                                       [--json FILE] [--sample N] [--seed 0]
       python scripts/mutation_score.py --from FILE [--no-survivors] [--check]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

GUARDS = {
    "sbopt/physics/span_model/strain.py": ["tests/physics/span_model/test_strain.py",
                                           "tests/physics/span_model/test_supports.py"],
    "sbopt/physics/span_model/span.py": ["tests/physics/span_model/test_span.py",
                                         "tests/physics/span_model/test_response.py",
                                         "tests/physics/span_model/test_supports.py",
                                         "tests/physics/span_model/test_modes.py"],
    "sbopt/physics/wind/ebm.py": ["tests/physics/wind/test_ebm.py", "tests/physics/wind/test_ebm_coupled.py"],
    "sbopt/physics/wind/ebm_coupled.py": ["tests/physics/wind/test_ebm_coupled.py",
                                          "tests/physics/span_model/test_batch.py",
                                          "tests/physics/kernels/test_balance_kernel.py"],
    "sbopt/physics/wind/resonant_shapes.py": ["tests/physics/wind/test_ebm_coupled.py",
                                              "tests/physics/span_model/test_batch.py",
                                              "tests/physics/kernels/test_balance_kernel.py"],
    "sbopt/physics/wind/self_damping.py": ["tests/physics/wind/test_self_damping.py",
                                           "tests/catalogues/test_field_damping.py"],
    "sbopt/physics/wind/wind_power.py": ["tests/physics/wind/test_wind_power.py"],
    "sbopt/physics/wind/turbulence.py": ["tests/physics/wind/test_turbulence.py"],
    "sbopt/physics/span_model/tension.py": ["tests/physics/span_model/test_tension.py"],
    "sbopt/physics/wind/fatigue.py": ["tests/physics/wind/test_fatigue.py"],
    "sbopt/problems/verdict.py": ["tests/problems/test_verdict.py"],
    "sbopt/solvers/decision.py": ["tests/solvers/test_decision.py"],
    "sbopt/run/schedule.py": ["tests/run/test_schedule.py"],
    "sbopt/io/sweep_file.py": ["tests/io/test_line_file.py", "tests/io/test_sweep_file.py"],
    "sbopt/store/atomic.py": ["tests/store/test_atomic.py"],
    "sbopt/service/security.py": ["tests/service/test_security.py"],
}
"""Module -> the test files that mirror it (mutmut runs, of these, the tests that reach the
mutated function)."""

SAMPLED = {"sbopt/physics/wind/ebm_coupled.py": 150, "sbopt/physics/wind/resonant_shapes.py": 150,
           "sbopt/run/schedule.py": 150}
"""Modules whose every mutant would take hours (each surviving mutant of the coupled EBM runs
its FE root scans, of the schedule a line sweep): a seeded random sample, whose score
estimates the module's."""

FORKSERVER = {"sbopt/run/schedule.py"}
"""Modules whose tests start worker processes (a line sweep on joblib's loky): each mutant's
process is forked from a clean server, not from the one that ran the stats (a loky executor
inherited by fork hangs)."""

ACCEPTED = [
    # (module, text of the original line, text of the mutated line, why it is equivalent)
    ("sbopt/physics/wind/fatigue.py", "1.0 - np.exp", "2.0 - np.exp",
     "the CDF's constant cancels in cdf(v_hi) - cdf(v_lo)"),
    ("sbopt/physics/wind/fatigue.py", "np.where(s >= a1", "np.where(s > a1",
     "at the knee stress both branches give N = N_knee"),
    ("sbopt/physics/span_model/span.py", "dataclasses.replace(d, position_m=0.0)", "replace(d,",
     "the cache key of a damper's block: the block does not depend on its position"),
    ("sbopt/physics/span_model/span.py", "same = [(s, k) for m, s, k in done", "same = None",
     "a cache: without it each block is computed afresh, the same block"),
    ("sbopt/physics/span_model/span.py", "np.zeros(omega.shape + (0, 2, 2), dtype=complex)", "np.zeros(",
     "a span without dampers: the empty block array is never read"),
    ("sbopt/physics/span_model/span.py", "damper.internal_count(omega, span.inboard_sign(damper))",
     "damper.internal_count(omega,",
     "a damper's internal count with its clamp held does not depend on which way it faces"),
    ("sbopt/physics/span_model/span.py", "j = np.zeros(omega.shape, dtype=np.int64)", "j = np.zeros(",
     "the count held as floats: the same whole numbers"),
    ("sbopt/physics/span_model/span.py", "np.linalg.eigvalsh(k) < 0.0", "np.linalg.eigvalsh(k) <= 0.0",
     "a grid frequency exactly on a natural frequency (probability zero) counted either way"),
    ("sbopt/physics/span_model/span.py", "damper.position_m <= 0.5 * self.length_m",
     "damper.position_m < 0.5 * self.length_m",
     "a damper exactly at mid-span: either end's convention is valid"),
    ("sbopt/physics/span_model/span.py", "abs(self.positions_m[idx] - x_m) > 1e-8",
     "abs(self.positions_m[idx] - x_m) >= 1e-8", "a tie at the lookup tolerance"),
    ("sbopt/physics/span_model/span.py", "if x - pos[-1] > 1e-9:", "if x - pos[-1] >= 1e-9:",
     "a tie at the 1 nm node-sharing tolerance"),
    ("sbopt/physics/wind/ebm.py", '_strain.clamp_strain("fymax", conductor, 0.0, f, 0.0, None, y0)',
     '_strain.clamp_strain("fymax"', "the f y_max strain uses neither the tension nor alpha"),
    ("sbopt/physics/wind/ebm.py", "axis=1), 0)", "axis=1), 1)",
     "rows without a crossing: the index is not used (their amplitude is 0)"),
    ("sbopt/physics/wind/ebm.py", "axis=-1), 0)", "axis=-1), 1)",
     "rows without a crossing: the index is not used (their amplitude is 0)"),
    ("sbopt/physics/wind/ebm.py", "for _ in range(60):", "for _ in range(61):",
     "one more step of a bisection converged to machine precision"),
    ("sbopt/physics/wind/ebm.py", "n_grid=400, polish=8):", "n_grid=40",
     "a finer search grid: the same root"),
    ("sbopt/physics/wind/ebm.py", "n_grid=400, polish=8):", "polish=9",
     "one more polishing step of a converged root"),
    ("sbopt/physics/wind/ebm.py", "np.where(hm > 0, mid, lo), np.where(hm > 0, hi, mid)", ">= 0",
     "a bisection midpoint exactly on the root (probability zero)"),
    ("sbopt/physics/span_model/tension.py", "lo, hi = 1e-3 * h1, 1e3 * h1", "lo, hi = ",
     "a wider or narrower bracket of the one root"),
    ("sbopt/physics/span_model/tension.py", "xtol=1e-13 * h1, rtol=1e-15", "brentq(residual, lo, hi,",
     "brentq's tolerance: the same root to machine precision"),
    ("sbopt/physics/span_model/tension.py", "if ld_m >= _DAMPED_CHART_MAX:", "if ld_m > _DAMPED_CHART_MAX:",
     "L D / m exactly 15 m^3/kg: the chart's edge either way"),
    ("sbopt/physics/span_model/tension.py", "elif hw <= damped:", "elif hw < damped:",
     "H/w exactly at the damped limit: either verdict"),
    ("sbopt/physics/span_model/tension.py", '.lstrip("; ")', '.lstrip("XX; XX")',
     "no note starts with X"),
    ("sbopt/problems/verdict.py", "empty.astype(np.int64)", "astype(None)",
     "the dtype of an empty array"),
    ("sbopt/problems/verdict.py", "problem.span.conductor), uncertainty=None)",
     "problem.span.conductor), )", "the verdict's metrics are the nominal ones with or "
     "without the uncertainty set (dropping it saves the scenarios' work; "
     "tests/problems/test_verdict.py checks the equality)"),
    ("sbopt/store/atomic.py", "secrets.token_hex(6)", "secrets.token_hex(",
     "the length of a random temporary name"),
    ("sbopt/store/atomic.py", 'text.encode("utf-8")', 'text.encode("UTF-8")',
     "codec names are case-insensitive"),
    ("sbopt/service/security.py", '.decode("utf-8")', '.decode("UTF-8")',
     "codec names are case-insensitive"),
    ("sbopt/store/atomic.py", "p.unlink(missing_ok=True)", "p.unlink(missing_ok=",
     "a temporary removed by another process between the listing and the unlink: a race "
     "no test can time"),
    ("sbopt/service/security.py", "secrets.token_urlsafe(32)", "secrets.token_urlsafe(",
     "32 bytes is also the default length; one more byte is as unguessable"),
    ("sbopt/service/security.py", 'h[1:h.find("]")]', 'h[1:h.rfind("]")]',
     "a Host has one closing bracket"),
    ("sbopt/service/security.py", 'h.rsplit(":", 1)[0] if h.count(":") == 1', 'split(":",',
     "with one colon every split is the same"),
    ("sbopt/service/security.py", 'h.rsplit(":", 1)[0] if h.count(":") == 1', 'rsplit(":", ',
     "with one colon every split is the same"),
    ("sbopt/service/security.py", "self._ids.pop(sid or \"\", None)", "self._ids.pop(sid or",
     "ending a session that does not exist does nothing either way"),
    ("sbopt/service/security.py", 'Path(f.filename or "").name if f.filename else ""',
     'Path(f.filename or ', "without a file name both branches give the empty name"),
    ("sbopt/service/security.py", "bind.strip(\"[]\").lower()", "bind.strip(\"XX[]XX\")",
     "a bind address holds no X"),
    ("sbopt/io/sweep_file.py", "pf = parse_problem(problem, where, base_path.parent)",
     "parse_problem(problem, where, ", "every file the base names is read in before "
     "(inline_inputs): the folder parse_problem is given is never read"),
    ("sbopt/solvers/decision.py", "np.argmin(np.linalg.norm(f[idx], axis=1))", "np.argmin(",
     "which of several knees is nearest the ideal point: pymoo gives one knee on such "
     "fronts (none of 3000 random 2-objective fronts gave two), so no test can reach it"),
    ("sbopt/solvers/decision.py", "np.where(span > 0, span, 1.0)", "np.where(span > 0, span, 2.0)",
     "a constant objective normalises to 0 whatever it is divided by"),
    ("sbopt/physics/span_model/span.py", "def global_stiffness(span: Span, lay: Layout, omega, loss_factor=0.0",
     "def global_stiffness(", "every caller passes undamped=True, where the loss factor is not "
     "read: the defaults are never used"),
    ("sbopt/physics/span_model/span.py", "np.broadcast_to(np.asarray(loss_factor, dtype=float), omega.shape)",
     "np.broadcast_to(", "the loss factor of an undamped stiffness (every caller's) is not read"),
    ("sbopt/physics/span_model/span.py", "np.asarray(lay.damper_nodes, dtype=np.int64)",
     "np.asarray(lay.damper_nodes, ", "node indices are Python ints already: int64 either way"),
    ("sbopt/physics/wind/ebm.py", "np.asarray(lay.damper_nodes, dtype=np.int64)",
     "np.asarray(lay.damper_nodes, ", "node indices are Python ints already: int64 either way"),
    ("sbopt/physics/wind/resonant_shapes.py", "b = np.zeros(shape + (n_dofs,), dtype=complex)",
     "b = np.zeros(shape + (n_dofs,), )", "the probe load is real: its dtype does not change "
     "the solves (the stiffness is complex)"),
    ("sbopt/physics/wind/ebm_coupled.py", "side = np.zeros(shape, dtype=np.int64)",
     "side = np.zeros(shape, )", "a side held as floats: the same +-1 and 0"),
    ("sbopt/physics/wind/resonant_shapes.py", "np.broadcast_to(cap, (rows, 1))[:, 0]",
     "np.broadcast_to(cap, (rows, 2))[:, 0]", "the first column of a broadcast is the same "
     "whatever the number of columns"),
    ("sbopt/physics/wind/ebm_coupled.py", "cd = np.zeros((rows, f_count, 0))",
     "cd = np.zeros((rows, f_count, 1))", "a bare span's extra damper coefficient is 0: it "
     "adds no power"),
    ("sbopt/physics/wind/resonant_shapes.py", "if mu.ndim == 2 and mu.shape[1] == 1 and not _ARRAY_NEWTON:",
     "if mu.ndim == 2 or mu.shape[1]", "the compiled and the array Newton give the same root "
     "(tests/physics/kernels/test_balance_kernel.py checks they agree); the mutant only picks the "
     "other one"),
    ("sbopt/physics/wind/resonant_shapes.py", "dup = np.any(np.abs(cand[:j] - cand[j]) <= tol, axis=0)",
     "< tol", "two candidate roots exactly the tolerance apart: probability zero"),
    ("sbopt/physics/wind/resonant_shapes.py", "for j in range(1, cand.shape[0]):",
     "for j in range(2, cand.shape[0]):", "a duplicate candidate root kept: the worst root "
     "taken from them is the same"),
    ("sbopt/physics/wind/resonant_shapes.py", "step = np.where(size > cap[sel], step * cap[sel] / size, step)",
     "size >= cap[sel]", "a Newton step exactly at its cap: the capped step is the step"),
    ("sbopt/physics/wind/ebm.py", "def balance_amplitude(wind, loss, y_max_m, n_grid=400):",
     "n_grid=401", "a finer search grid: the same root"),
    ("sbopt/physics/wind/ebm.py", "fields=True, n_grid=400)", "fields=True, ",
     "a finer search grid: the same root"),
    ("sbopt/physics/wind/ebm.py", "cross = (h[:, :-1] > 0) & (h[:, 1:] <= 0)", "(h[:, 1:] <= 1)",
     "the largest + to - change is also a change from + to below 1 W, and the last one; a "
     "drop below 1 W with no root after it ends at the curve's end, where the row saturates"),
    ("sbopt/physics/wind/ebm.py", "near_x0 = d.position_m <= 0.5 * span.length_m",
     "near_x0 = d.position_m < 0.5 * span.length_m",
     "a damper exactly at mid-span: either end's convention is valid"),
    ("sbopt/physics/wind/ebm.py", "above[..., -1] = False", "above[..., -1] = None",
     "None stored in a boolean array is False"),
    ("sbopt/physics/wind/ebm.py", "q = np.zeros((f.size, nd, 2), dtype=complex)",
     "q = np.zeros((f.size, nd, 2), ", "the one-way EBM's clamp motions come from the undamped "
     "(real) standing wave: a real array holds them exactly"),
    ("sbopt/physics/wind/ebm.py", "np.stack([ms.clamp_dofs(j) for j in range(nd)], axis=1).astype(complex)",
     ".astype(None)", "the two-way EBM's modes are undamped, so real: a real array holds "
     "them exactly"),
    ("sbopt/physics/wind/ebm.py", "np.zeros((f.size, 0, 2), complex)", "np.zeros((f.size, 0, ",
     "the dtype or last size of an array with no damper: nothing is read from it"),
    ("sbopt/physics/wind/ebm.py", "np.zeros((f.size, 0, 2), complex)", "np.zeros((f.size, 1, 2), complex)",
     "a bare span given one motionless pseudo-damper: it dissipates nothing"),
    ("sbopt/physics/wind/ebm.py", "ms.nodal[:, 2 * s:2 * s + 4])", "ms.nodal[:, 2 * s:",
     "segment_max_abs reads the first four dofs of the slice, the segment's own: a longer "
     "slice from the same start is the same"),
    ("sbopt/physics/wind/ebm.py", "t = np.clip((g0 - cd) / np.where(g0 != g1, g0 - g1, 1.0), 0.0, 1.0)",
     "t = np.clip(", "on a crossing interval g0 > c_d >= g1, so t is in [0, 1] unclipped and "
     "g0 != g1; the clip and the guard act only on saturated rows, which return y_max"),
    ("sbopt/physics/wind/ebm.py", "den = np.where(hlo != hhi, hlo - hhi, 1.0)", "hlo - hhi, 2.0)",
     "the bracket has h(lo) > 0 >= h(hi), so they never are equal; saturated rows return y_max"),
    ("sbopt/physics/wind/ebm.py", "x = np.clip(lo + (hi - lo) * hlo / den, lo, hi)", "x = np.clip(",
     "an Illinois step inside a bracket h(lo) > 0 >= h(hi) stays in it; saturated rows "
     "return y_max"),
    ("sbopt/physics/wind/ebm.py", "lay = layout(span, (0.381966 * span.length_m,))",
     "lay = layout(span, (0.381966 / span.length_m,))", "any interior node of a bare span: "
     "where it lies does not change the span"),
    ("sbopt/physics/wind/resonant_shapes.py", "np.asarray(blocks).reshape(rows, -1, 2, 2)",
     "np.asarray(blocks).reshape(-1, 2, 2)", "newton_pass reshapes the blocks to (rows, -1, 2, "
     "2) itself"),
    ("sbopt/physics/wind/ebm_coupled.py", "strain = _strain.clamp_strain(strain_method, conductor, t, f[..., None],",
     "strain = _strain.clamp_strain(strain_method, conductor, t, None,", "the slope-based "
     "strains (outer wire, solid beam, Poffenberger-Swart) do not use the frequency"),
    ("sbopt/physics/wind/resonant_shapes.py", "for dof in (1, 2 * n - 1):", "for dof in (1, 2 * n - 2):",
     "the last node's displacement is held, so its index is -1: the last free dof, which is "
     "the rotation 2n-1 itself"),
    ("sbopt/solvers/decision.py", "f = (f - f.min(axis=0)) / np.where", "f = (f + f.min(axis=0))",
     "a shift of the normalised objectives: pymoo's trade-off measure takes differences "
     "between designs, so the knee stays"),
    ("sbopt/solvers/decision.py", "f = (f - f.min(axis=0)) / np.where", "f.min(axis=None))",
     "a shift of the normalised objectives: pymoo's trade-off measure takes differences "
     "between designs, so the knee stays"),
    ("sbopt/solvers/decision.py", "if len(cands) < 3 or f.shape[1] < 2:",
     "if len(cands) < 3 and f.shape[1] < 2:", "pymoo finds no knee on one objective or on two "
     "designs either: the same fall-back to the margin"),
    ("sbopt/physics/wind/turbulence.py", 'TurbulenceEstimate(TB273_TURBULENCE[cat], int(cat), "tb273",',
     "TurbulenceEstimate(TB273_TURBULENCE[cat], int(cat), assumed_category",
     'the estimate\'s model defaults to "tb273"'),
    ("sbopt/physics/wind/self_damping.py", "SelfDampingWarning, stacklevel=3)", "SelfDampingWarning, ",
     "the warning's stack level: mutmut's trampoline adds a frame, so the line a warning "
     "names is checked in the plain suite only (tests/physics/wind/test_self_damping.py)"),
    ("sbopt/solvers/decision.py", 'notes[0][0].upper()', 'notes[0][0].lower()',
     "the tie note begins with a digit (the number of tied designs)"),
    ("sbopt/solvers/decision.py", 'raise ValueError(f"decision rule {rule!r}: one of',
     "raise ValueError(", "_pick's own refusal of an unknown rule: recommend refuses it "
     "first (its message is tested), _pick's catches a slip in a literal rule name"),
    ("sbopt/run/schedule.py", 'hasattr(v, "item")', 'hasattr(v, "ITEM")',
     "openpyxl writes numpy scalars as their values"),
    ("sbopt/run/schedule.py", '"dampers_per_end": None, "meets_limits": False,',
     '"DAMPERS_PER_END": None', "a key the table's fixed columns leave out: None and a "
     "missing value are one empty cell"),
    ("sbopt/run/schedule.py", '"dampers_per_end": None, "meets_limits": False,',
     'dampers_per_endXX": None', "a key the table's fixed columns leave out: None and a "
     "missing value are one empty cell"),
    ("sbopt/run/schedule.py", 'rows.append({"span_id": sid, "end": ends[end], "damper": None,',
     '"XXdamperXX": None', "a key the table's fixed columns leave out: None and a "
     "missing value are one empty cell"),
    ("sbopt/run/schedule.py", 'rows.append({"span_id": sid, "end": ends[end], "damper": None,',
     '"DAMPER": None', "a key the table's fixed columns leave out: None and a "
     "missing value are one empty cell"),
    ("sbopt/physics/wind/ebm.py", 'np.einsum("ni,nij,nj->n"', 'np.einsum("NI,NIJ,NJ->N"',
     "einsum subscripts in capitals: the same contraction"),
    ("sbopt/physics/wind/ebm.py", "reshape(1, -1)", "reshape(1, -2)",
     "numpy reads a negative size as 'the rest'"),
    ("sbopt/physics/span_model/span.py", "reshape(1, -1)", "reshape(1, -2)",
     "numpy reads a negative size as 'the rest'"),
    ("sbopt/physics/wind/resonant_shapes.py", "reshape(b_count, 1, -1)", "reshape(b_count, 1, -2)",
     "numpy reads a negative size as 'the rest'"),
    ("sbopt/physics/wind/ebm.py", "np.array([1.0, -1.0])", "/ np.array([1.0, -1.0])",
     "dividing by +-1 is multiplying by it"),
    ("sbopt/physics/wind/ebm.py", "y0[:, None] * np.ones((1, 2))", "y0[:, None] / np.ones((1, 2))",
     "dividing by ones is multiplying by them"),
    ("sbopt/physics/span_model/span.py", "k.shape[-2:]", "k.shape[+2:]",
     "the stiffness stack has 4 axes: its last two are axes 2 and 3"),
    ("sbopt/physics/wind/ebm_coupled.py", "axis=-1)", "axis=+1)",
     "on these 2-D arrays axis +1 is axis -1"),
    ("sbopt/physics/wind/ebm.py", "axis=-1),", "axis=+1),",
     "on these 2-D arrays axis +1 is axis -1"),
    ("sbopt/physics/wind/wind_power.py", "y = np.where(x < px[0], py[0] + slope0 * (x - px[0]), y)",
     "np.where(x < px[1]", "on the first segment the extrapolation's line is the "
     "interpolation's: the same power"),
    ("sbopt/physics/wind/wind_power.py", "np.where(x < px[0]", "np.where(x <= px[0]",
     "at the curve's first point both branches give its value"),
    ("sbopt/physics/wind/wind_power.py", "np.where(x > px[-1]", "np.where(x >= px[-1]",
     "at the curve's last point both branches give its value"),
]
"""Survivors judged equivalent, each with the reason (docs/validation.md lists them)."""

KNOWN = [
    # (module, text of the original line, text of the mutated line, why it is accepted)
    ("sbopt/physics/wind/ebm.py", "cross = (h[:, :-1] > 0) & (h[:, 1:] <= 0)", ">= 0",
     "a grid point exactly on the balance (h = 0 W): probability zero for computed powers"),
    ("sbopt/physics/wind/ebm.py", "cross = (h[:, :-1] > 0) & (h[:, 1:] <= 0)", "(h[:, 1:] < 0)",
     "a grid point exactly on the balance (h = 0 W): probability zero for computed powers"),
    ("sbopt/physics/wind/self_damping.py", '"; the likely slip is the unit system: " + ", ".join(hints)',
     '"XX, XX".join(hints)', "the separator between two hints: a k that two other unit "
     "systems would both make plausible is not in the tests (one system rescues each slip)"),
    ("sbopt/physics/wind/ebm.py", "pos = hx > 0", "pos = hx >= 0",
     "a polishing point exactly on the root: probability zero"),
    ("sbopt/physics/wind/ebm.py", "ends = ms.conductor_shape([0.0, span.length_m], 1) * np.array([1.0, -1.0])",
     "np.array([1.0, +1.0])", "the slope's sign at x = L: the clamp strain takes the loop "
     "slope's magnitude on the pinned ends tested (a rotational support would combine it "
     "with the curvature)"),
    ("sbopt/physics/wind/ebm.py", "left = ms.conductor_shape([x - 1e-7], 2)[:, 0]",
     "left = ms.conductor_shape([x + 1e-7], 2)[:, 0]", "the curvature just left of a damper "
     "clamp: equal to the right for a translational damper (the two-way tests' dashpots); only "
     "a clamp moment makes the sides differ"),
    ("sbopt/physics/wind/ebm.py", "above[..., -1] = False", "above[..., +1] = False",
     "clearing the grid's second point instead of its last: it only moves a root found between "
     "the grid's first points, at about 1e-6 y_max (nanometres, no vibration worth the name); "
     "saturated rows return y_max either way"),
    ("sbopt/physics/wind/ebm.py", "top = h[:, -1] > 0", "top = h[:, -1] >= 0",
     "the wind exactly equal to the losses at the curve's end: probability zero"),
    ("sbopt/physics/wind/ebm.py", "above = g[None, :, :] > cd[..., None]", ">= cd",
     "a tabulated balance exactly equal to a damper coefficient: probability zero"),
    ("sbopt/physics/wind/ebm.py", "at_curve_limit=a >= hi * diameter_m", "at_curve_limit=a > hi",
     "an amplitude exactly at the curve's limit (1e-9 below counts as at it): the saturated "
     "rows return it exactly and the test checks them; a tie elsewhere has probability zero"),
    ("sbopt/physics/wind/self_damping.py", "if abs(d - 1.0) > 0.02 or abs(m - 1.0) > 0.02:", ">= 0.02",
     "a conductor exactly 2 % off Drake in diameter or mass: not representable in floats "
     "from its catalogue values"),
    ("sbopt/physics/wind/self_damping.py", "lo <= zeta <= hi", "lo < zeta",
     "a damping ratio exactly at the end of the plausible range (the test checks 1e-12 "
     "inside): probability zero"),
    ("sbopt/physics/wind/self_damping.py", "lo <= zeta <= hi", "zeta < hi",
     "a damping ratio exactly at the end of the plausible range (the test checks 1e-12 "
     "inside): probability zero"),
    ("sbopt/physics/wind/self_damping.py", "if lo <= alt <= hi:", "if lo < alt",
     "a hint's damping ratio exactly at the end of the plausible range: probability zero"),
    ("sbopt/physics/wind/self_damping.py", "if lo <= alt <= hi:", "alt < hi",
     "a hint's damping ratio exactly at the end of the plausible range: probability zero"),
    ("sbopt/problems/verdict.py", "abs(zero_to_peak - 150.0) < 1e-9",
     "abs(zero_to_peak - 150.0) <= 1e-9", "a limit exactly 1e-9 from 150 microstrain"),
    ("sbopt/physics/span_model/span.py", "ratio = math.sqrt(min(ei_min / ei, 0.999999))",
     "ratio = math.sqrt(min(ei_min / ei, 1.99", "the cap applies only where EI_min reaches EI "
     "(a solid rod); every stranded conductor has EI_min < EI"),
    ("sbopt/physics/wind/resonant_shapes.py", 'raise ValueError("the span has no free degree of freedom',
     "raise ValueError(None)", "a span with no free node cannot come from a span file (the "
     "model always meshes the span): the message guards an internal call"),
    ("sbopt/physics/wind/resonant_shapes.py", "side = np.where(order >= n0, 1.0, -1.0)", "side = np.where(",
     "the side of the second start where the first failed: a heuristic (the neighbouring bare "
     "resonance below or above); on the tested spans either side converges to the same "
     "nearest root"),
    ("sbopt/physics/wind/resonant_shapes.py", "dist = np.where(np.isfinite(extra), np.abs(extra), np.inf)",
     "dist = np.where(", "the extra starts of a row whose first starts were all lost: no "
     "tested span loses one (if all four extra starts fail too, a NonConvergenceError names "
     "the rows)"),
    ("sbopt/physics/wind/resonant_shapes.py", "mu_x = np.take_along_axis(extra, pick[None], 0)[0]",
     "mu_x = np.take_along_axis(", "the extra starts of a row whose first starts were all "
     "lost: no tested span loses one (if all four extra starts fail too, a "
     "NonConvergenceError names the rows)"),
    ("sbopt/service/security.py", "own = f\"{scheme}://{headers.get('host', '').lower()}\"",
     "headers.get('host', 'XXXX')", "a request without a Host header whose Origin is "
     "'scheme://xxxx': browsers always send Host, so no browser request is judged otherwise"),
]
"""Survivors that are not equivalent but accepted, each with the reason: they stay in the
score's denominator and are listed (docs/validation.md lists the reasons)."""

_FLAG = re.compile(r"\b(required|strict|unit|index|suspension_clamp)=None\b")

_COERCION = re.compile(r",\s*(dtype=)?(float|None)\s*(?=\))|,\s*(?=\))")


def _lines(diff: str) -> tuple[list[str], list[str]]:
    """(original lines, mutated lines) of a diff."""
    return ([l[1:] for l in diff.splitlines() if l.startswith("-")],
            [l[1:] for l in diff.splitlines() if l.startswith("+")])


SPLIT = {"sbopt/physics/wind/ebm_coupled.py": ("sbopt/physics/wind/ebm_coupled.py",
                                             "sbopt/physics/wind/resonant_shapes.py")}
"""Modules split after a recorded run (issue 34 moved the coupled EBM's roots and shapes into
resonant_shapes.py): a recorded survivor of the old module is judged by the entries of every
module it became."""


def _listed(table, module: str, minus, plus) -> str | None:
    """The reason of the first (module, original text, mutated text, why) entry that matches."""
    modules = SPLIT.get(module, (module,))
    for mod, old, new, why in table:
        if mod in modules and any(old in l for l in minus) and any(new in l for l in plus):
            return why
    return None


def accepted_reason(module: str, diff: str) -> str | None:
    """Why a surviving mutant is equivalent, or None."""
    minus, plus = _lines(diff)
    why = _listed(ACCEPTED, module, minus, plus)
    if why:
        return why
    if (len(minus) == len(plus) == 1 and _FLAG.search(plus[0])
            and _FLAG.sub(lambda m: m.group(1) + "=False", plus[0]) == minus[0]):
        return ("None for False in a flag the callee tests for truth (required, strict, unit, "
                "index, suspension_clamp)")
    fingerprints = ('hashlib.sha256(json.dumps({"sweep"', '"line": [c.get("line") for c in cases]',
                    'key = json.dumps({"span_id"')
    if (module == "sbopt/io/sweep_file.py" and len(minus) == len(plus) == 1
            and any(f in minus[0] for f in fingerprints)
            and plus[0].replace("XX", "").lower() == minus[0].lower() and plus[0] != minus[0]):
        return ("the name of a key inside a fingerprint (the sweep's digest, a case id's hash): "
                "any fixed name fingerprints the same inputs")
    if minus and len(minus) == len(plus) and all(
            ("asarray(" in a or "array(" in a) and _COERCION.sub("", a) == _COERCION.sub("", b)
            for a, b in zip(minus, plus)):
        return ("float coercion dropped: the values the library passes are float arrays, "
                "or the next arithmetic makes them so")
    return None


def known_reason(module: str, diff: str) -> str | None:
    """Why a surviving (not equivalent) mutant is accepted, or None (not judged yet)."""
    return _listed(KNOWN, module, *_lines(diff))


_STATUS = re.compile(r"^\s*(\S+__mutmut_\d+):\s*(.+?)\s*$")


def configured_modules() -> list[str]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return list(data["tool"]["mutmut"]["only_mutate"])


def scratch_tree(dest: Path) -> None:
    """A copy of the tracked files (and the working tree's edits) at ``dest``."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def write_config(tree: Path, module: str) -> None:
    """The scratch pyproject's ``[tool.mutmut]``: one module, its guarding tests."""
    text = (tree / "pyproject.toml").read_text()
    start = text.index("[tool.mutmut]")
    end = text.find("\n[", start + 1)
    section = ("[tool.mutmut]\n"
               'source_paths = ["sbopt"]\n'
               f"only_mutate = [{json.dumps(module)}]\n"
               f"pytest_add_cli_args_test_selection = {json.dumps(GUARDS[module])}\n"
               'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]\n'
               'also_copy = ["problems", "scripts", "README.md"]\n'
               "use_git_change_detection = false\n"
               + ('process_isolation = "forkserver"\n' if module in FORKSERVER else ""))
    tail = "" if end < 0 else text[end:]
    (tree / "pyproject.toml").write_text(text[:start] + section + tail)


_DIFFS = ("import json, sys\n"
          "from mutmut.mutation.diff_apply import find_mutant, get_diff_for_mutant\n"
          "names = json.load(sys.stdin)\n"
          "print(json.dumps({n: get_diff_for_mutant(n, path=find_mutant(n).path) "
          "for n in names}))\n")
"""The diffs of many mutants in one process (``mutmut show`` starts one per mutant)."""


def _mutant_names(tree: Path, module: str) -> list[str]:
    meta = tree / "mutants" / (module + ".meta")
    return sorted(json.loads(meta.read_text())["exit_code_by_key"])


def run_module(module: str, jobs: int, keep: Path | None, sample: int | None = None,
               seed: int = 0) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="sbopt-mutmut-")) if keep is None else keep / \
        module.replace("/", "_")
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        scratch_tree(tmp)
        write_config(tmp, module)
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", NUMBA_CACHE_DIR=str(tmp / ".numba"))
        t0 = time.time()
        mutmut_run = [sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs)]
        chosen, total = None, None
        if sample:  # generate the mutants (a filter that matches none runs nothing), then draw
            subprocess.run(mutmut_run + ["__sbopt_generate_only__"], cwd=tmp, env=env,
                           capture_output=True, text=True)
            every = _mutant_names(tmp, module)
            total = len(every)
            chosen = every if total <= sample else sorted(random.Random(seed).sample(every,
                                                                                     sample))
        subset = chosen if chosen is not None and len(chosen) < total else []
        run = subprocess.run(mutmut_run + subset, cwd=tmp, env=env, capture_output=True,
                             text=True)
        elapsed = time.time() - t0
        listing = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"],
                                 cwd=tmp, env=env, capture_output=True, text=True)
        status = {}
        for line in listing.stdout.splitlines():
            m = _STATUS.match(line)
            if m:
                status[m.group(1)] = m.group(2)
        if chosen is not None:
            status = {n: st for n, st in status.items() if n in set(chosen)}
        if status and all(st == "not checked" for st in status.values()):
            raise RuntimeError(f"{module}: no mutant was run (did the guarding tests pass in "
                               f"the scratch tree?)\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}")
        if not status:
            raise RuntimeError(f"{module}: mutmut gave no results\n{run.stdout[-3000:]}\n"
                               f"{run.stderr[-3000:]}")
        survivors = [n for n, st in status.items() if st == "survived"]
        shown_diffs = subprocess.run(
            [sys.executable, "-c", _DIFFS], input=json.dumps(survivors), cwd=tmp, env=env,
            capture_output=True, text=True, check=True).stdout
        diffs = {name: "\n".join(l for l in d.splitlines() if l.startswith(("+", "-"))
                                 and not l.startswith(("+++", "---")))
                 for name, d in json.loads(shown_diffs).items()}
        accepted = {n: why for n, d in diffs.items() if (why := accepted_reason(module, d))}
        return {"module": module, "status": status, "diffs": diffs, "accepted": accepted,
                "seconds": elapsed, "sampled_from": total if chosen is not None and
                len(chosen) < total else None}
    finally:
        if keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


def tally(status: dict, accepted: dict) -> dict:
    t = {"mutants": len(status), "killed": 0, "survived": 0, "accepted": 0, "no tests": 0,
         "other": 0}
    for name, st in status.items():
        if st in ("killed", "timeout", "segfault"):
            t["killed"] += 1
        elif st == "survived":
            t["accepted" if name in accepted else "survived"] += 1
        elif st == "no tests":
            t["no tests"] += 1
        else:
            t["other"] += 1
    return t


def report(record: dict, goal: float, survivors: bool = True) -> int:
    """Print the table (and the survivors) of a run record; 0 when the score meets goal. The
    equivalent survivors are judged again by today's rules (ACCEPTED, the coercion rule)."""
    results = record["modules"]
    at = f" at {record['commit'][:10]}" if record.get("commit") else ""
    note = f"; {record['note']}" if record.get("note") else ""
    print(f"# mutmut {record.get('mutmut', '?')}{at} ({record.get('date', '?')}"
          f"{note}), {record.get('jobs', '?')} mutants at once")
    print(f"{'module':40s} {'mutants':>7s} {'killed':>6s} {'survived':>8s} {'equivalent':>10s}"
          f" {'no tests':>8s} {'score':>6s}")
    total_killed = total_judged = 0
    for r in results:
        r["accepted"] = {n: why for n, d in r["diffs"].items()
                         if (why := accepted_reason(r["module"], d))}
        t = tally(r["status"], r["accepted"])
        judged = t["killed"] + t["survived"] + t["no tests"] + t["other"]
        total_killed += t["killed"]
        total_judged += judged
        score = 100.0 * t["killed"] / judged if judged else float("nan")
        print(f"{r['module']:40s} {t['mutants']:7d} {t['killed']:6d} {t['survived']:8d} "
              f"{t['accepted']:10d} {t['no tests']:8d} {score:5.1f}%"
              + (f"  (random sample of {r['sampled_from']})" if r.get("sampled_from") else ""))
    score = 100.0 * total_killed / total_judged if total_judged else float("nan")
    print(f"# score: {total_killed} of {total_judged} non-equivalent mutants killed "
          f"({score:.1f} %); goal {goal:g} %")
    reasons: dict[str, int] = {}
    for r in results:
        for why in r["accepted"].values():
            reasons[why] = reasons.get(why, 0) + 1
    if reasons:
        print("# equivalent survivors, left out of the score:")
        for why, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
            print(f"#   {n:3d} x {why}")
    known: dict[str, int] = {}
    unjudged = 0
    for r in results:
        for name, diff in r["diffs"].items():
            if name not in r["accepted"] and r["status"].get(name) == "survived":
                why = known_reason(r["module"], diff)
                if why:
                    known[why] = known.get(why, 0) + 1
                else:
                    unjudged += 1
    if known:
        print("# survivors accepted, not equivalent (counted as survivors in the score):")
        for why, n in sorted(known.items(), key=lambda kv: -kv[1]):
            print(f"#   {n:3d} x {why}")
    print(f"# survivors not yet judged: {unjudged} (listed below, each with its diff)")
    if survivors:
        for r in results:
            for name, diff in r["diffs"].items():
                if name not in r["accepted"]:
                    why = known_reason(r["module"], diff)
                    print(f"\nSURVIVED {name}" + (f" (accepted: {why})" if why else "")
                          + f"\n{diff}")
            for name, st in r["status"].items():
                if st not in ("killed", "timeout", "segfault", "survived"):
                    print(f"\n{st.upper()} {name}")
    return 0 if total_judged and score >= goal else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", help="module paths (default: every configured one)")
    ap.add_argument("--jobs", type=int, default=2, help="mutants run at once")
    ap.add_argument("--goal", type=float, default=90.0, help="score goal, percent")
    ap.add_argument("--keep", type=Path, help="keep each module's scratch tree under this folder")
    ap.add_argument("--json", type=Path, help="write the run record to this JSON file (with "
                    "--only, the modules run replace theirs in an existing record)")
    ap.add_argument("--from", dest="source", type=Path,
                    help="print the table of a recorded run instead of running")
    ap.add_argument("--no-survivors", action="store_true", help="print the table only")
    ap.add_argument("--check", action="store_true", help="with --from: exit 1 when the score "
                    "is under --goal (a run always does)")
    ap.add_argument("--sample", type=int, help="run a random sample of this many mutants per "
                    "module (default all; SAMPLED marks the modules sampled by default)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sample")
    args = ap.parse_args(argv)
    if args.source:
        code = report(json.loads(args.source.read_text()), args.goal, not args.no_survivors)
        return code if args.check else 0
    modules = configured_modules()
    missing = sorted(set(modules) ^ set(GUARDS))
    if missing:
        ap.error(f"pyproject's only_mutate and GUARDS disagree on {missing}")
    chosen = args.only or modules
    unknown = [m for m in chosen if m not in GUARDS]
    if unknown:
        ap.error(f"--only: {unknown} are not configured; choose from {modules}")
    import importlib.metadata as md

    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    record = {"commit": commit, "date": time.strftime("%Y-%m-%d"), "jobs": args.jobs,
              "mutmut": md.version("mutmut"), "modules": []}
    if args.json and args.only and args.json.is_file():
        old = json.loads(args.json.read_text())
        record["modules"] = [r for r in old["modules"] if r["module"] not in chosen]
    for module in chosen:
        sample = args.sample or SAMPLED.get(module)
        r = run_module(module, args.jobs, args.keep, sample, args.seed)
        record["modules"].append(r)
        t = tally(r["status"], r["accepted"])
        print(f"# {module}: {t['mutants']} mutants, {t['killed']} killed, {t['survived']} "
              f"survived, {t['accepted']} equivalent, {t['no tests']} reached by no test "
              f"({r['seconds']:.0f} s)", flush=True)
        if args.json:  # after every module: a long run keeps what it finished
            order = {m: i for i, m in enumerate(modules)}
            record["modules"].sort(key=lambda x: order.get(x["module"], len(order)))
            tmp = args.json.with_suffix(".tmp")
            tmp.write_text(json.dumps(record, indent=1))
            os.replace(tmp, args.json)
    return report(record, args.goal, not args.no_survivors)


if __name__ == "__main__":
    sys.exit(main())
