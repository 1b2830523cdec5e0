"""Sweeps: expansion, parallel = serial, failures, resume, SIGKILL and restart, Dask (issue 4)."""

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from sbopt.io.span_file import SpanFileError
from sbopt.io.sweep_file import load_sweep, parse_sweep
from sbopt.run.sweep import load_records, run_sweep
from tests.conftest import PROBLEMS

TINY = {"solver.population": 8, "solver.generations": 2}


def sweep_file(tmp_path, grid, cases=(TINY,), name="s.toml"):
    lines = [f'base = "{PROBLEMS / "thesis-test-span-placement.toml"}"', "[grid]"]
    lines += [f'"{k}" = {json.dumps(v)}' for k, v in grid.items()]
    for c in cases:
        lines.append("[[cases]]")
        lines += [f'"{k}" = {json.dumps(v)}' for k, v in c.items()]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def fronts(folder):
    return {k: (r["status"], r.get("front")) for k, r in load_records(folder).items()}


def test_the_example_sweep_expands_to_12_full_problems():
    spec = load_sweep(PROBLEMS / "line-example-sweep.toml")
    assert len(spec.cases) == 12 and len({c["id"] for c in spec.cases}) == 12
    from sbopt.io.problem_file import parse_problem

    assert all("tension" not in c["problem"]["span"] for c in spec.cases)  # one tension form
    tensions = sorted({parse_problem(c["problem"], c["id"], PROBLEMS).problem.span.tension_n
                       for c in spec.cases})
    assert tensions == pytest.approx([0.15 * 139200, 0.20 * 139200, 0.25 * 139200])
    assert {c["problem"]["span"]["length"] for c in spec.cases} == {27.25, 40.0, 60.0, 80.0}
    assert load_sweep(PROBLEMS / "line-example-sweep.toml").digest == spec.digest


def test_bad_sweeps_fail_before_anything_runs(tmp_path):
    with pytest.raises(SpanFileError, match="span.length"):
        load_sweep(sweep_file(tmp_path, {"span.length": [-5.0]}))
    with pytest.raises(SpanFileError, match="unknown key"):
        load_sweep(sweep_file(tmp_path, {"span.colour": ["red"]}))
    with pytest.raises(SpanFileError, match="base"):
        parse_sweep({"grid": {}}, "x.toml")


def test_parallel_equals_serial_and_resume_recomputes_nothing(tmp_path):
    spec = load_sweep(sweep_file(tmp_path, {"span.length": [27.25, 35.0],
                                            "span.tension_percent_rts": [18.0, 22.0]}))
    a, b = tmp_path / "serial", tmp_path / "parallel"
    run_sweep(spec, a, tmp_path, n_jobs=1)
    run_sweep(spec, b, tmp_path, n_jobs=2)
    assert fronts(a) == fronts(b) and len(fronts(a)) == 4
    assert len({r["worker_pid"] for r in load_records(b).values()}) >= 1
    mtimes = {p.name: p.stat().st_mtime_ns for p in (a / "cases").iterdir()}
    m = run_sweep(spec, a, tmp_path, n_jobs=1)
    assert m["complete"] and {p.name: p.stat().st_mtime_ns for p in (a / "cases").iterdir()} \
        == mtimes
    assert "0 to run" in (a / "sweep.log").read_text().splitlines()[-2]


def test_infeasible_case_is_done_with_its_least_violating_layout(tmp_path):
    spec = load_sweep(sweep_file(tmp_path, {"constraints.max_clamp_strain_microstrain":
                                            [1.0, 400.0]}))
    out = tmp_path / "run"
    m = run_sweep(spec, out, tmp_path)
    assert m["cases_done"] == 2 and m["cases_failed"] == 0
    recs = sorted(load_records(out).values(), key=lambda r: r["index"])
    tight, loose = recs
    assert "no feasible layout" in tight["infeasible"] and tight["front"] == []
    assert tight["recommendation"]["meets_limits"] is False
    assert tight["recommendation"]["margin"] < -0.9  # 1 microstrain: violated many times over
    assert loose["recommendation"]["meets_limits"] is True and loose["infeasible"] is None
    sched = pd.read_csv(out / "schedule.csv")
    rows = sched[sched["span_id"] == tight["id"]]
    assert not rows["meets_limits"].any() and "no layout" in rows["note"].iloc[0]


def test_failed_cases_are_recorded_and_retried(tmp_path, monkeypatch):
    import sbopt.run.optimise as opt

    real = opt.optimise

    def flaky(pf, *a, **k):
        if dict(pf.problem.constraints)["max_clamp_strain_microstrain"] == 1.0:
            raise RuntimeError("simulated worker failure")
        return real(pf, *a, **k)

    monkeypatch.setattr(opt, "optimise", flaky)
    spec = load_sweep(sweep_file(tmp_path, {"constraints.max_clamp_strain_microstrain":
                                            [1.0, 400.0]}))
    out = tmp_path / "run"
    m = run_sweep(spec, out, tmp_path)
    assert m["cases_failed"] == 1 and m["cases_done"] == 1
    failed = [r for r in load_records(out).values() if r["status"] == "failed"]
    assert "simulated worker failure" in failed[0]["error"]
    sched = pd.read_csv(out / "schedule.csv")
    assert "case failed" in sched.loc[sched["span_id"] == failed[0]["id"], "note"].iloc[0]
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    run_sweep(spec, out, tmp_path, retry_failed=True)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    changed = {k for k in before if before[k] != after[k]}
    assert changed == {failed[0]["id"] + ".json"}


def test_sigkill_and_restart_lose_nothing_finished(tmp_path):
    sw = sweep_file(tmp_path, {"span.length": [27.25, 30.0, 33.0, 36.0, 39.0, 42.0]},
                    cases=({"solver.population": 12, "solver.generations": 6},))
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "sbopt", "sweep", str(sw), "--out", str(out), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        done = list((out / "cases").glob("case-*.json")) if (out / "cases").is_dir() else []
        if len(done) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p.name: (p.read_text(), p.stat().st_mtime_ns)
                for p in (out / "cases").glob("case-*.json")}
    assert 2 <= len(finished) < 6
    for text, _ in finished.values():
        json.loads(text)  # every record on disk is complete
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    records = load_records(out)
    assert len(records) == 6 and all(r["status"] == "done" for r in records.values())
    for name, (text, mtime) in finished.items():
        p = out / "cases" / name
        assert p.read_text() == text and p.stat().st_mtime_ns == mtime  # not recomputed
    assert not list(out.rglob(".*.tmp"))
    assert json.loads((out / "sbopt-run.json").read_text())["complete"]


def test_dask_local_cluster_gives_the_local_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(sweep_file(tmp_path, {"span.length": [27.25, 33.0]}))
    local = tmp_path / "local"
    run_sweep(spec, local, tmp_path, n_jobs=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_sweep(spec, tmp_path / "dask", tmp_path, scheduler=cluster.scheduler_address)
    assert fronts(local) == fronts(tmp_path / "dask")
    manifest = json.loads((tmp_path / "dask" / "sbopt-run.json").read_text())
    assert manifest["executor"].startswith("dask tcp://")


def _law_sweep(tmp_path, ratio):
    """A sweep whose span names a damping-law file (a file the cases read)."""
    span = (PROBLEMS / "thesis-test-span-27840N.toml").read_text().replace(
        'law = "constant"\nratio = 0.006', 'file = "law.toml"')
    (tmp_path / "span.toml").write_text(span)
    (tmp_path / "law.toml").write_text(f'[conductor_damping]\nlaw = "constant"\nratio = {ratio}\n')
    base = (PROBLEMS / "thesis-test-span-placement.toml").read_text().replace(
        'span = "thesis-test-span-27840N.toml"', 'span = "span.toml"')
    (tmp_path / "base.toml").write_text(base)
    sw = tmp_path / "s.toml"
    sw.write_text('base = "base.toml"\n[grid]\n"span.length" = [27.25, 30.0]\n[[cases]]\n'
                  '"solver.population" = 8\n"solver.generations" = 2\n')
    return sw


def test_resume_refuses_when_a_named_file_changed(tmp_path):
    """Issue 14: editing a damping-law file between a kill and a resume must not mix laws."""
    sw = _law_sweep(tmp_path, 0.006)
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, tmp_path)
    first = next(iter((out / "cases").glob("case-*.json")))
    first.unlink()  # as if killed before that case finished
    (tmp_path / "law.toml").write_text('[conductor_damping]\nlaw = "constant"\nratio = 0.01\n')
    from sbopt.store.results import RunExistsError

    with pytest.raises(RunExistsError, match="a damping-law or damper file"):
        run_sweep(load_sweep(sw), out, tmp_path)
    manifest = run_sweep(load_sweep(sw), out, tmp_path, overwrite=True)
    assert manifest["cases_done"] == 2  # all recomputed with the new law


def test_invalid_and_stray_records_are_recomputed_or_ignored(tmp_path, capsys):
    sw = sweep_file(tmp_path, {"span.length": [27.25, 30.0]})
    out = tmp_path / "run"
    run_sweep(load_sweep(sw), out, PROBLEMS)
    want = fronts(out)
    files = sorted((out / "cases").glob("case-*.json"))
    files[0].write_text(files[0].read_text()[:50])  # truncated
    rec = json.loads(files[1].read_text())
    rec["gain_over_best_rule_pct"] = 99.0  # edited: the checksum no longer matches
    files[1].write_text(json.dumps(rec))
    (out / "cases" / "case-9999-deadbeef.json").write_text(json.dumps({"id": "case-9999-deadbeef"}))
    assert load_records(out) == {}  # the bad ones and the stray one are left out
    capsys.readouterr()
    run_sweep(load_sweep(sw), out, PROBLEMS)
    assert "3 invalid case record(s) will be recomputed" in capsys.readouterr().err
    assert not (out / "cases" / "case-9999-deadbeef.json").exists()
    got = fronts(out)
    assert {k: got[k] for k in want} == want


def test_a_live_lock_refuses_and_a_stale_one_is_taken_over(tmp_path):
    from sbopt.run.sweep import FolderLockedError

    sw = sweep_file(tmp_path, {"span.length": [27.25]})
    out = tmp_path / "run"
    out.mkdir()
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (out / ".lock").write_text(str(sleeper.pid))
        with pytest.raises(FolderLockedError, match=f"pid {sleeper.pid}"):
            run_sweep(load_sweep(sw), out, PROBLEMS)
    finally:
        sleeper.kill()
        sleeper.wait()
    (out / ".lock").write_text(str(sleeper.pid))  # its owner is gone now
    assert run_sweep(load_sweep(sw), out, PROBLEMS)["cases_done"] == 1
    assert not (out / ".lock").exists()


def _children(pid):
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout.split()
    return [int(p) for p in out]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is gone for our purpose
        return "Z" not in open(f"/proc/{pid}/stat").read().split()[2]
    except OSError:
        return False


def test_killing_only_the_main_process_leaves_no_workers(tmp_path):
    """Issue 14: SIGKILL of the sweep's main process alone (not its group): its joblib worker
    processes notice their parent is gone and exit within seconds, instead of idling on."""
    sw = sweep_file(tmp_path, {"span.length": [27.25, 30.0, 33.0, 36.0, 39.0, 42.0]},
                    cases=({"solver.population": 12, "solver.generations": 8},))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "sbopt", "sweep", str(sw), "--out", str(out),
                             "--jobs", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    workers = []
    while time.time() < deadline:
        done = list((out / "cases").glob("case-*.json")) if (out / "cases").is_dir() else []
        workers = [p for p in _children(proc.pid) if _alive(p)]
        if done and len(workers) >= 2:
            break
        time.sleep(0.05)
    assert workers, "the sweep started no worker processes"
    os.kill(proc.pid, signal.SIGKILL)  # the main process only
    proc.wait()
    deadline = time.time() + 20
    while time.time() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.2)
    left = [p for p in workers if _alive(p)]
    for p in left:  # do not leave them behind even when the test fails
        os.kill(p, signal.SIGKILL)
    assert not left, f"{len(left)} worker(s) outlived their sweep"


def test_a_kill_during_overwrite_leaves_no_mix_of_two_sweeps(tmp_path):
    """Issue 14: --overwrite of a folder holding another finished sweep, killed part-way: the
    folder holds only the new sweep's finished cases, marked incomplete (no old tables, no old
    report), and the same command without --overwrite resumes it."""
    from sbopt.cli.main import main

    old = sweep_file(tmp_path, {"span.length": [27.25, 30.0]}, name="old.toml")
    out = tmp_path / "run"
    assert main(["sweep", str(old), "--out", str(out), "--jobs", "1"]) == 0
    assert main(["report", str(out)]) == 0
    old_ids = {p.name for p in (out / "cases").glob("case-*.json")}
    new = sweep_file(tmp_path, {"span.length": [31.0, 32.0, 33.0, 34.0, 35.0, 36.0]},
                     cases=({"solver.population": 12, "solver.generations": 6},), name="new.toml")
    cmd = [sys.executable, "-m", "sbopt", "sweep", str(new), "--out", str(out), "--jobs", "1"]
    proc = subprocess.Popen(cmd + ["--overwrite"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        ids = {p.name for p in (out / "cases").glob("case-*.json")} - old_ids
        if ids and not (out / "cases.csv").exists():
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    manifest = json.loads((out / "sbopt-run.json").read_text())
    assert manifest["sweep_file"] == str(new) and manifest["complete"] is False
    left = {p.name for p in (out / "cases").glob("case-*.json")}
    assert left and not (left & old_ids)
    assert not any((out / n).exists() for n in ("cases.csv", "cases.parquet", "schedule.csv",
                                                "report.html"))
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert len(load_records(out)) == 6 and json.loads(
        (out / "sbopt-run.json").read_text())["complete"] is True


def test_cases_run_largest_first():
    """Issue 33: the longest spans (the EBM's grid follows the mode spacing sqrt(T/m) / 2L, so
    a long span has the most frequencies to solve) start first, so one long span does not
    start last and hold a worker; equal work keeps the file's order, an unreadable case goes
    last."""
    from sbopt.run.sweep import largest_first

    spec = load_sweep(PROBLEMS / "line-drake-sweep.toml")
    ordered = largest_first(spec.cases, PROBLEMS)
    lengths = [c["problem"]["span"]["length"] for c in ordered]
    assert sorted(c["id"] for c in ordered) == sorted(c["id"] for c in spec.cases)
    assert lengths[0] == max(lengths) and lengths[-1] == min(lengths)
    assert lengths[: len(lengths) // 2] != sorted(lengths[: len(lengths) // 2])
    same = [dict(spec.cases[0], id=f"copy-{i}") for i in range(3)]
    assert [c["id"] for c in largest_first(same, PROBLEMS)] == ["copy-0", "copy-1", "copy-2"]
    broken = dict(spec.cases[0], problem={"span": "missing.toml"}, id="broken")
    assert largest_first([broken] + spec.cases[1:3], PROBLEMS)[-1]["id"] == "broken"
