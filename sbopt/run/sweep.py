"""Overnight design sweeps: every case a full placement problem, run in parallel, resumable.

Each finished case is one JSON record written atomically to ``cases/<id>.json`` in the run
folder (appending a case is a rename), so a sweep killed at any moment (SIGKILL included) loses
at most the cases that were running, and running the same command again recomputes nothing
that finished. A case that fails is recorded with its error and the sweep goes on;
``retry_failed`` reruns those. When every case has a record, the case table, the fronts and the
baselines are consolidated into Parquet files and the manifest is marked complete.

Executors: joblib processes on this machine (default), or the futures of an existing Dask
distributed cluster (``scheduler`` address). The same sweep file and seeds give the same results
on either.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import sys
import time
import traceback
from pathlib import Path

import pandas as pd

from sbopt import __version__
from sbopt.io.sweep_file import SweepSpec
from sbopt.store.atomic import remove_stale_temporaries, write_text_atomic
from sbopt.store.locks import FolderLockedError, folder_lock
from sbopt.store.results import MANIFEST, RunExistsError, RunFolder

__all__ = ["run_case", "run_sweep", "load_records", "case_table", "consolidate", "record_text",
           "inputs_fingerprint", "folder_lock", "FolderLockedError"]


_WATCHING = set()  # parent pids this worker process already watches (one thread each)


def watch_parent(parent_pid: int, poll_s: float = 0.5) -> None:
    """In a worker process started by ``parent_pid``: exit as soon as that parent is gone.

    A sweep's main process killed outright (SIGKILL) cannot stop its joblib workers; without
    this they would run on (loky keeps idle workers for minutes), holding memory and slowing
    the resume. Does nothing in the parent itself or in a process it did not start (a Dask
    worker), so it is safe to call from any executor.
    """
    import threading

    if os.getpid() == parent_pid or os.getppid() != parent_pid or parent_pid in _WATCHING:
        return
    _WATCHING.add(parent_pid)

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(70)  # the parent died: nothing to report to

    threading.Thread(target=watch, name="sbopt-parent-watch", daemon=True).start()


def largest_first(cases: list[dict], base_dir) -> list[dict]:
    """The cases ordered by their estimated work, largest first (ties keep their order), so
    that a long span does not start last and hold one worker while the others wait. A case
    whose problem cannot be read keeps its place at the end (it fails quickly when run)."""
    from sbopt.io.problem_file import parse_problem
    from sbopt.run.estimate import estimate_problem

    def work(case):
        try:
            return estimate_problem(parse_problem(case["problem"], case["id"], base_dir)).solves
        except Exception:  # noqa: BLE001 - run_case reports the error with the case
            return -1.0

    sizes = [work(c) for c in cases]
    order = sorted(range(len(cases)), key=lambda i: -sizes[i])
    return [cases[i] for i in order]


def run_case(case: dict, base_dir: str, parent_pid: int | None = None) -> dict:
    """Solve one case; never raises: a failure is returned as a record with its error.

    parent_pid: the sweep's main process; a worker process it started exits when it dies
    (:func:`watch_parent`).

    A case whose optimisation finds no feasible layout is still "done": its recommendation
    is then the best rule of thumb, or the least violating layout with ``meets_limits``
    false, and ``infeasible`` says why.
    """
    from sbopt.io.problem_file import parse_problem
    from sbopt.run.optimise import alternatives_table, baselines_table, optimise, summary
    from sbopt.solvers.result import InfeasibleProblemError

    if parent_pid is not None:
        watch_parent(parent_pid)
    t0 = time.time()
    record = {"id": case["id"], "index": case["index"], "overrides": case["overrides"],
              "problem": case["problem"], "worker_pid": os.getpid()}
    if case.get("line"):
        record["line"] = case["line"]
    try:
        pf = parse_problem(case["problem"], case["id"], base_dir)
        infeasible = None
        try:
            result, front, base = optimise(pf)
            n_eval, seed = result.n_evaluations, result.seed
        except InfeasibleProblemError as exc:
            front, base = pd.DataFrame(), baselines_table(pf.problem)
            n_eval, seed, infeasible = None, pf.solver.seed, str(exc)
        line = case.get("line") or {}
        ends = (line.get("from_tower") or "start", line.get("to_tower") or "end")
        s = summary(pf, front, base, None if infeasible else alternatives_table(pf.problem,
                                                                                 result), ends)
        objs = list(pf.problem.objectives)
        first = objs[0]
        rec = s["recommendation"]
        chosen = rec["design"]
        rules = s["baselines"]
        feasible = [n for n in rules if rules[n]["feasible"]]
        best_rule = rec["best_rule"] or min(rules, key=lambda n: rules[n]["objectives"][first])
        limits = dict(pf.problem.constraints)
        failing = [n for n, b in rules.items() if not b["feasible"]]
        ref = rules[best_rule]["objectives"][first]
        gain = 100.0 * (1.0 - chosen["objectives"][first] / ref) if ref > 0 else None
        front_items = s["front"]
        record.update(
            status="done", objectives=objs, constraints=limits,
            best={k: min(d["objectives"][k] for d in front_items or [chosen]) for k in objs},
            chosen=chosen, recommendation={k: v for k, v in rec.items() if k != "design"},
            front=front_items, baselines=rules,
            best_rule={"name": best_rule, **rules[best_rule]},
            best_rule_is_feasible=bool(feasible),
            gain_over_best_rule_pct=gain, rules_failing=failing,
            conditions=s["conditions"], verdict=s["verdict"], plateau=s["plateau"],
            definitions=s["definitions"], infeasible=infeasible,
            history=list(result.history) if infeasible is None else [],
            n_evaluations=n_eval, seed=seed)
    except Exception as exc:  # recorded, the sweep goes on
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                      traceback=traceback.format_exc(limit=8))
    record["elapsed_s"] = round(time.time() - t0, 3)
    return record


def _log(folder: Path, text: str):
    line = f"{_dt.datetime.now().isoformat(timespec='seconds')} {text}\n".encode()
    fd = os.open(folder / "sweep.log", os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.write(fd, line)  # one write of a whole line
    finally:
        os.close(fd)


def _record_checksum(rec: dict) -> str:
    body = {k: v for k, v in rec.items() if k != "sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def record_text(rec: dict) -> str:
    """A case record as stored: its JSON with the SHA-256 of its content."""
    return json.dumps({**rec, "sha256": _record_checksum(rec)}, default=str)


def load_records(folder, bad: list | None = None) -> dict[str, dict]:
    """Every valid finished case record of a sweep folder, by id.

    A record that is not valid JSON, lacks a status, whose checksum does not match, or whose id
    is not its file name is left out (and its file name appended to ``bad``): a resume deletes
    and recomputes it.
    """
    out = {}
    cases = Path(folder) / "cases"
    if cases.is_dir():
        for p in sorted(cases.glob("case-*.json")):
            try:
                rec = json.loads(p.read_text(encoding="utf-8"))
                ok = (isinstance(rec, dict) and rec.get("id") == p.stem
                      and rec.get("status") in ("done", "failed")
                      and rec.get("sha256") in (None, _record_checksum(rec)))
            except (OSError, ValueError):
                ok = False
            if ok:
                out[p.stem] = rec
            elif bad is not None:
                bad.append(p.name)
    return out


def case_table(records: dict[str, dict]) -> pd.DataFrame:
    """One row per case: parameters, status, best objectives, chosen layout, best rule."""
    rows = []
    for rec in sorted(records.values(), key=lambda r: r["index"]):
        row = {"id": rec["id"], "index": rec["index"], "status": rec["status"],
               "elapsed_s": rec.get("elapsed_s")}
        if rec.get("line"):
            row["span_id"] = rec["line"]["span_id"]
        for k, v in rec["overrides"].items():
            row[k] = v if not isinstance(v, dict) else json.dumps(v, sort_keys=True)
        if rec["status"] == "done":
            for k, v in rec["best"].items():
                row[f"best_{k}"] = v
            reco = rec.get("recommendation", {})
            row["meets_limits"] = reco.get("meets_limits")
            row["margin"] = reco.get("margin")
            row["tb273_verdict"] = rec.get("conditions", {}).get("tb273_verdict")
            row["chosen_positions_m"] = rec["chosen"]["positions_m"]
            for flag, v in (rec["chosen"].get("flags") or {}).items():
                row[flag] = v
            verdict = rec.get("verdict") or {}
            if verdict:
                row["fatigue_life_years"] = verdict.get("fatigue_life_years")
                row["bare_span_max_clamp_strain_microstrain"] = verdict["bare_span"][
                    "max_clamp_strain_microstrain"]
                row["bare_span_fatigue_life_years"] = verdict["bare_span"]["fatigue_life_years"]
                row["ebm_agrees_with_tb273"] = verdict["bare_span"]["agrees_with_tb273"]
                row["self_damping_over_damper_power"] = verdict[
                    "self_damping_over_damper_power"]
            row["chosen_orientations"] = rec["chosen"]["orientations"]
            for k, v in rec["chosen"]["objectives"].items():
                row[f"chosen_{k}"] = v
            row["best_rule"] = rec["best_rule"]["name"]
            for k, v in rec["best_rule"]["objectives"].items():
                row[f"best_rule_{k}"] = v
            row["gain_over_best_rule_pct"] = rec["gain_over_best_rule_pct"]
            row["rules_failing"] = len(rec["rules_failing"])
            row["front_size"] = len(rec["front"])
            row["seed"] = rec.get("seed")
        else:
            row["error"] = rec.get("error")
        rows.append(row)
    return pd.DataFrame(rows)


LINE_FILE = "line.json"
"""The line-level decisions of a sweep (:mod:`sbopt.run.line`), beside its records."""


def line_view(records, base_dir) -> dict | None:
    """The line-level decisions of the records (None when no case is done), with the
    [decision] settings of the first done case."""
    from sbopt.io.problem_file import parse_problem
    from sbopt.run.line import line_decision

    done = [r for r in records if r["status"] == "done"]
    if not done:
        return None
    first = min(done, key=lambda r: r["index"])
    decision = parse_problem(first["problem"], first["id"], base_dir).decision
    return line_decision(done, base_dir, decision.common_distance, decision.tension_band_m)


def consolidate(folder: RunFolder, spec: SweepSpec, records: dict[str, dict], manifest: dict,
                base_dir=None):
    """Write cases / fronts / baselines / schedule tables and the line's decisions
    (``line.json``), and mark the manifest complete."""
    from sbopt.run.schedule import measured_from, schedule_table
    from sbopt.store.atomic import write_text_atomic

    line = line_view(records.values(), base_dir)
    if line is not None:
        write_text_atomic(folder.path / LINE_FILE, json.dumps(line, indent=1) + "\n")
    from sbopt.run.schedule import spreadsheet_safe, write_schedule_xlsx

    cases = case_table(records)
    folder.write_table("cases", cases, csv_table=spreadsheet_safe(cases))
    offset = spec.clamp_mouth_offset_m if spec.clamp_mouth_offset_given else None
    sched = schedule_table(records.values(), offset, line)
    folder.write_table("schedule", sched, csv_table=spreadsheet_safe(sched))
    write_schedule_xlsx(folder.path / "schedule.xlsx", sched, {
        "line": spec.name, "created": manifest.get("created", ""),
        "sbopt": __version__, "inputs (SHA-256)": manifest.get("inputs_sha256", ""),
        "distances measured from": measured_from(offset),
        "strains": "microstrain zero-to-peak, outer-layer wire at the clamp mouth, unless the "
                   "strain convention column says otherwise"})
    fronts, bases = [], []
    for rec in records.values():
        if rec["status"] != "done":
            continue
        for i, d in enumerate(rec["front"]):
            fronts.append({"id": rec["id"], "design": i, "positions_m": d["positions_m"],
                           "orientations": d["orientations"], "feasible": d["feasible"],
                           **d["objectives"]})
        for name, b in rec["baselines"].items():
            bases.append({"id": rec["id"], "name": name, "positions_m": b["positions_m"],
                          "orientations": b["orientations"], "feasible": b["feasible"],
                          **b["objectives"]})
    folder.write_table("fronts", pd.DataFrame(fronts), csv=False)
    folder.write_table("baselines", pd.DataFrame(bases), csv=False)
    done = sum(r["status"] == "done" for r in records.values())
    manifest.update(complete=True, finished=_dt.datetime.now(_dt.timezone.utc).isoformat(
        timespec="seconds"), cases_done=done, cases_failed=len(records) - done)
    folder.write_manifest(manifest)


def run_sweep(spec: SweepSpec, out, base_dir, n_jobs: int = 1, scheduler: str | None = None,
              retry_failed: bool = False, overwrite: bool = False, progress=None) -> dict:
    """Run (or resume) a sweep into the folder ``out``; returns the manifest.

    progress: callable(record, n_done, n_total) after each case.
    """
    folder = RunFolder(out)
    path = Path(out)
    manifest_path = path / MANIFEST
    inputs_sha = inputs_fingerprint(spec, base_dir)
    path.mkdir(parents=True, exist_ok=True)
    with folder_lock(path):
        return _run_locked(spec, folder, path, manifest_path, inputs_sha, base_dir, n_jobs,
                           scheduler, retry_failed, overwrite, progress)


def inputs_fingerprint(spec: SweepSpec, base_dir) -> str:
    """SHA-256 of the cases, of every file they name (damping-law files) and of sbopt's
    version: a resume that would mix inputs or code is refused."""
    h = hashlib.sha256(spec.digest.encode())
    h.update(__version__.encode())
    from sbopt.io.inputs import resolve_input
    from sbopt.io.span_file import SpanFileError

    for name in sorted(_named_files([c["problem"] for c in spec.cases])):
        h.update(name.encode())
        try:
            h.update(resolve_input(base_dir, name, "file").read_bytes())
        except (OSError, SpanFileError):
            h.update(b"<unreadable>")
    return h.hexdigest()


def _named_files(node) -> set[str]:
    out = set()
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "file" and isinstance(v, str):
                out.add(v)
            else:
                out |= _named_files(v)
    elif isinstance(node, list):
        for v in node:
            out |= _named_files(v)
    return out


def _run_locked(spec, folder, path, manifest_path, inputs_sha, base_dir, n_jobs, scheduler,
                retry_failed, overwrite, progress):
    if manifest_path.is_file():
        old = json.loads(manifest_path.read_text(encoding="utf-8"))
        same_sweep = old.get("kind") == "sweep" and old.get("sweep_sha256") == spec.digest
        if not same_sweep and not overwrite:
            if old.get("kind") == "sweep" and old.get("sweep_file") == spec.source:
                raise RunExistsError(
                    f"{path}: the sweep file or a file it reads (the base problem, span file, "
                    "span list, a damping-law or damper file) changed since its cases were "
                    "computed; resuming would mix them. Pass --overwrite to start again, or "
                    "restore the inputs")
            raise RunExistsError(f"{path} holds a different run; choose another --out or "
                                 "pass --overwrite")
        if same_sweep and old.get("inputs_sha256", inputs_sha) != inputs_sha and not overwrite:
            raise RunExistsError(
                f"{path}: a file the sweep reads (a damping-law file) or sbopt's version "
                f"({old.get('versions', {}).get('sbopt')} then, {__version__} now) changed "
                "since its cases were computed; resuming would mix them. Pass --overwrite to "
                "start again, or restore the inputs")
        if overwrite or not same_sweep or old.get("inputs_sha256", inputs_sha) != inputs_sha:
            # --overwrite starts again even for the same sweep (new code, a fresh run)
            for p in (path / "cases").glob("case-*.json"):
                p.unlink()
            for p in path.glob("*.parquet"):
                p.unlink()
            for p in path.glob("*.csv"):
                p.unlink()
            (path / "report.html").unlink(missing_ok=True)
    (path / "cases").mkdir(exist_ok=True)
    for d in (path, path / "cases"):  # a killed run may have left half-written temporaries
        remove_stale_temporaries(d)
    manifest = {"sbopt_run": True, "kind": "sweep", "name": spec.name, "complete": False,
                "sweep_file": spec.source, "sweep_sha256": spec.digest,
                "inputs_sha256": inputs_sha, "inputs": spec.raw,
                "base_dir": str(Path(base_dir).resolve()),
                "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "versions": {"sbopt": __version__},
                "cases": [{"id": c["id"], "overrides": c["overrides"],
                           **({"line": c["line"]} if c.get("line") else {})}
                          for c in spec.cases],
                "clamp_mouth_offset_m": spec.clamp_mouth_offset_m
                if spec.clamp_mouth_offset_given else None,
                "executor": f"dask {scheduler}" if scheduler else f"joblib n_jobs={n_jobs}"}
    folder.write_manifest(manifest)
    bad: list[str] = []
    records = load_records(path, bad)
    stray = [i for i in records if i not in {c["id"] for c in spec.cases}]
    for i in stray:
        del records[i]
    for name in bad + [f"{i}.json" for i in stray]:
        (path / "cases" / name).unlink(missing_ok=True)
    if bad or stray:
        _log(path, f"recomputing {len(bad)} invalid record(s) {bad}; ignoring "
                   f"{len(stray)} record(s) of other cases {stray}")
        print(f"warning: {path}: {len(bad)} invalid case record(s) will be recomputed"
              + (f"; {len(stray)} record(s) of cases not in this sweep are ignored"
                 if stray else ""), file=sys.stderr)
    todo = [c for c in spec.cases if c["id"] not in records
            or (retry_failed and records[c["id"]]["status"] == "failed")]
    _log(path, f"start: {len(spec.cases)} cases, {len(spec.cases) - len(todo)} already done, "
               f"{len(todo)} to run ({manifest['executor']})")
    t0 = time.time()
    from sbopt.io.inputs import JobFiles

    if not isinstance(base_dir, JobFiles):  # a job's folder stays confined in the workers
        base_dir = str(base_dir)
    n_done = len(spec.cases) - len(todo)

    def finished(rec):
        nonlocal n_done
        write_text_atomic(path / "cases" / f"{rec['id']}.json", record_text(rec))
        records[rec["id"]] = rec
        n_done += 1
        _log(path, f"{rec['id']} {rec['status']} in {rec['elapsed_s']} s"
                   + (f": {rec['error']}" if rec["status"] == "failed" else ""))
        if progress is not None:
            progress(rec, n_done, len(spec.cases))

    if len(todo) > 1 and (scheduler or n_jobs > 1):
        todo = largest_first(todo, base_dir)
    if todo:
        if scheduler:
            from dask.distributed import Client, as_completed

            with Client(scheduler) as client:
                futures = client.map(run_case, todo, base_dir=base_dir, pure=False)
                for fut in as_completed(futures):
                    finished(fut.result())
        elif n_jobs > 1:
            from joblib import Parallel, delayed

            me = os.getpid()
            for rec in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
                    delayed(run_case)(c, base_dir, me) for c in todo):
                finished(rec)
        else:
            for c in todo:
                finished(run_case(c, base_dir))
    manifest["run_seconds"] = round(time.time() - t0, 3)
    consolidate(folder, spec, records, manifest, base_dir)
    _log(path, f"complete: {manifest['cases_done']} done, {manifest['cases_failed']} failed")
    return manifest
