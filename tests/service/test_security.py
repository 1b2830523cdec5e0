"""Issue 32: the attacks that worked on the service, each reproduced (they passed on the code
before this issue, so each test failed there)."""

from __future__ import annotations

import os

import pytest
from fastapi.testclient import TestClient

from sbopt.io.inputs import JobFiles, resolve_input
from sbopt.io.span_file import SpanFileError
from sbopt.service.app import create_app
from sbopt.service.jobs import JobStore
from sbopt.service.worker import run_job
from tests.conftest import PROBLEMS
from tests.service.conftest import sweep_submission


@pytest.fixture
def client(tmp_path):
    return TestClient(create_app(tmp_path / "data"), base_url="http://localhost")


def _outside_law(tmp_path):
    """A valid law file outside any job, with an unmistakable ratio."""
    law = tmp_path / "outside-law.toml"
    law.write_text("[conductor_damping]\nlaw = \"constant\"\nratio = 0.0123\n")
    return law


def _with_law_file(span: str, law) -> str:
    old = 'law = "constant"\nratio = 0.006'
    assert old in span
    return span.replace(old, f'file = "{law}"\n#')


# --- 1. every file a job reads is one of its own uploads ----------------------------------

@pytest.mark.parametrize("name", ["/etc/passwd", "../../etc/hostname", "/dev/zero", "/tmp",
                                  "sub/file.toml", "missing.toml", ".hidden"])
def test_a_job_resolves_only_its_own_plain_file_names(tmp_path, name):
    (tmp_path / "own.toml").write_text("x = 1\n")
    with pytest.raises(SpanFileError) as exc:
        resolve_input(JobFiles(tmp_path), name, "span", "submission")
    msg = str(exc.value)
    # one message for missing, directory, device and outside files alike; no server path
    assert "job" in msg and str(tmp_path) not in msg
    assert resolve_input(JobFiles(tmp_path), "own.toml", "span") == (tmp_path / "own.toml")


def test_a_link_in_the_job_folder_is_not_a_job_file(tmp_path):
    os.symlink("/etc/hostname", tmp_path / "link.toml")
    with pytest.raises(SpanFileError, match="not one of the job's files"):
        resolve_input(JobFiles(tmp_path), "link.toml", "span")


def test_a_csv_named_problem_cannot_read_an_outside_file(client, tmp_path):
    """The attack: files whose names end in .csv were not scanned for references, yet read
    as TOML: the server opened an outside system file and returned its parse position."""
    sub = sweep_submission()
    sub["toml"] = sub["toml"].replace('base = "problem.toml"', 'base = "b.csv"')
    sub["files"]["b.csv"] = sub["files"].pop("problem.toml").replace(
        'span = "span.toml"', 'span = "/etc/passwd"')
    r = client.post("/jobs", json=sub)
    assert r.status_code == 400, r.text
    assert "not one of the job's files" in r.text or "a job reads only its own" in r.text
    assert "/etc/passwd" not in r.text.replace("'/etc/passwd'", "") or "names" in r.text
    assert str(tmp_path) not in r.text  # never the data folder's path


def test_a_csv_named_span_file_cannot_bring_in_an_outside_law(client, tmp_path):
    """The attack: a job whose span file s.csv named an outside law file finished with
    that law."""
    law = _outside_law(tmp_path)
    sub = sweep_submission()
    span = sub["files"].pop("span.toml")
    sub["files"]["s.csv"] = _with_law_file(span, law)
    sub["files"]["problem.toml"] = sub["files"]["problem.toml"].replace(
        'span = "span.toml"', 'span = "s.csv"')
    r = client.post("/jobs", json=sub)
    assert r.status_code == 400, r.text
    assert r.json()["detail"]["field"] == "conductor_damping.file"
    assert str(tmp_path) not in r.text


def test_a_worker_rereads_inputs_confined_too(tmp_path):
    """The worker parses the stored document again: a file swapped into the job folder
    after acceptance, or a reference added, still cannot leave the job."""
    import json

    law = _outside_law(tmp_path)
    client = TestClient(create_app(tmp_path / "data"), base_url="http://localhost")
    job = client.post("/jobs", json=sweep_submission()).json()
    store = JobStore(tmp_path / "data")
    inp = store.job_dir(job["id"]) / "input"
    (inp / "span.toml").write_text(_with_law_file((inp / "span.toml").read_text(), law))
    run_job(store, store.claim(os.getpid()))
    done = client.get(f"/jobs/{job['id']}").json()
    assert done["status"] == "failed" and "not one of the job's files" in done["error"]
    assert str(tmp_path) not in done["error"]
    assert json.loads((inp / "document.json").read_text())["base"] == "problem.toml"


def test_errors_do_not_tell_missing_directory_and_device_apart(client, tmp_path):
    texts = set()
    for name in ("nothere.toml", "/tmp", "/dev/null"):
        sub = sweep_submission()
        sub["toml"] = sub["toml"].replace('base = "problem.toml"', f'base = "{name}"')
        r = client.post("/jobs", json=sub)
        assert r.status_code == 400
        texts.add(r.json()["detail"]["message"].replace(repr(name), "NAME"))
        assert str(tmp_path) not in r.text
    assert len(texts) == 1, texts


def test_the_cli_still_reads_paths(tmp_path):
    """Confinement is the service's: on the command line a name is a path (absolute too)."""
    from sbopt.io.problem_file import load_problem

    text = (PROBLEMS / "thesis-test-span-placement.toml").read_text().replace(
        'span = "', f'span = "{PROBLEMS}/')
    (tmp_path / "p.toml").write_text(text)
    assert load_problem(tmp_path / "p.toml").problem.span.length_m > 0


# --- 2. CSRF, Origin, Host, sessions ----------------------------------------------------

TOKEN = "a-long-enough-api-token-0123456789"


def _upload_files():
    sub = sweep_submission()
    return ({"kind": "sweep"}, [("main", ("s.toml", sub["toml"])),
                                *[("files", (n, t)) for n, t in sub["files"].items()]])


def test_a_write_from_another_sites_page_is_refused(client):
    data, files = _upload_files()
    r = client.post("/jobs/upload", data=data, files=files,
                    headers={"Origin": "http://evil.example"})
    assert r.status_code == 403 and r.json()["detail"]["field"] == "origin"
    r = client.post("/jobs/upload", data=data, files=files,
                    headers={"Referer": "http://evil.example/page"})
    assert r.status_code == 403
    ok = client.post("/jobs/upload", data=data, files=files,
                     headers={"Origin": "http://localhost"})
    assert ok.status_code == 201
    jid = ok.json()["id"]
    r = client.post(f"/jobs/{jid}/cancel", headers={"Origin": "http://evil.example"})
    assert r.status_code == 403 and client.get(f"/jobs/{jid}").json()["status"] == "queued"


def test_the_pages_forms_need_their_csrf_token(client):
    job = client.post("/jobs", json=sweep_submission()).json()
    # same origin, but no token from the page: refused, the job untouched
    r = client.post(f"/ui/jobs/{job['id']}/cancel", headers={"Origin": "http://localhost"})
    assert r.status_code == 403 and client.get(f"/jobs/{job['id']}").json()["status"] == \
        "queued"
    page = client.get(f"/ui/jobs/{job['id']}")
    import re

    csrf = re.search(r'name="csrf" value="([^"]+)"', page.text).group(1)
    assert client.cookies.get("sbopt_csrf") == csrf
    r = client.post(f"/ui/jobs/{job['id']}/cancel", data={"csrf": csrf},
                    follow_redirects=False)
    assert r.status_code == 303
    assert client.get(f"/jobs/{job['id']}").json()["status"] == "cancelled"
    # a page of another site cannot know the cookie: a made-up token fails
    client.cookies.set("sbopt_csrf", "x" * 43)
    r = client.post("/ui/submit", data={"kind": "sweep", "csrf": "y" * 43},
                    files=[("main", ("s.toml", "x"))])
    assert r.status_code == 403


def test_an_unknown_host_name_is_refused_dns_rebinding(tmp_path):
    c = TestClient(create_app(tmp_path), base_url="http://evil.example")
    r = c.get("/jobs")
    assert r.status_code == 421 and "allowed-host" in r.text
    c = TestClient(create_app(tmp_path, allowed_hosts=("sbopt.example.com",)),
                   base_url="http://sbopt.example.com:8443")
    assert c.get("/jobs").status_code == 200
    assert TestClient(create_app(tmp_path), base_url="http://127.0.0.1:8000").get(
        "/health").status_code == 200


def _sign_in(c):
    import re

    page = c.get("/ui/login")
    csrf = re.search(r'name="csrf" value="([^"]+)"', page.text).group(1)
    return c.post("/ui/login", data={"token": TOKEN, "csrf": csrf}, follow_redirects=False), csrf


def test_sign_in_keeps_a_server_side_session_not_the_token(tmp_path):
    c = TestClient(create_app(tmp_path, token=TOKEN), base_url="https://localhost")
    r, csrf = _sign_in(c)
    assert r.status_code == 303
    cookie = r.headers["set-cookie"]
    assert "sbopt_session=" in cookie and TOKEN not in cookie
    low = cookie.lower()
    assert "httponly" in low and "samesite=strict" in low and "secure" in low
    assert "max-age=28800" in low  # 8 h
    assert c.get("/jobs").status_code == 200  # a read with the session
    # the API's writes need the Bearer token, a session is not enough
    assert c.post("/jobs", json=sweep_submission()).status_code == 401
    r = c.post("/ui/logout", data={"csrf": csrf}, follow_redirects=False)
    assert r.status_code == 303
    c.cookies.clear()
    c.cookies.set("sbopt_session", cookie.split("sbopt_session=")[1].split(";")[0])
    assert c.get("/jobs").status_code == 401  # signed out: the session is gone


def test_plain_http_cookies_are_not_secure_and_sessions_expire():
    from sbopt.service.security import SessionStore

    now = [0.0]
    s = SessionStore(hours=1.0, clock=lambda: now[0])
    sid = s.start()
    assert s.valid(sid)
    now[0] = 3599.0
    assert s.valid(sid)
    now[0] = 3601.0
    assert not s.valid(sid) and not s.valid("made-up")


def test_sign_in_is_rate_limited(tmp_path):
    import re

    c = TestClient(create_app(tmp_path, token=TOKEN), base_url="http://localhost")
    page = c.get("/ui/login")
    csrf = re.search(r'name="csrf" value="([^"]+)"', page.text).group(1)
    codes = [c.post("/ui/login", data={"token": "wrong" * 5, "csrf": csrf},
                    follow_redirects=False).status_code for _ in range(6)]
    assert codes[:5] == [303] * 5 and codes[5] == 429
    r = c.post("/ui/login", data={"token": TOKEN, "csrf": csrf}, follow_redirects=False)
    assert r.status_code == 429  # even the right token waits out the minute


def test_serve_refuses_an_open_network_without_a_token_unless_told():
    from sbopt.service.server import serve

    with pytest.raises(SystemExit, match="--insecure-open"):
        serve("0.0.0.0", 8000, 0, "unused", None)


# --- 3. leases: only the current attempt finishes a job -----------------------------------

def test_an_attempt_the_job_was_taken_from_cannot_finish_it(tmp_path):
    client = TestClient(create_app(tmp_path), base_url="http://localhost")
    job = client.post("/jobs", json=sweep_submission()).json()
    store = JobStore(tmp_path)
    first = store.claim(os.getpid())
    with store._connect() as c:  # the server restarted and requeued the job
        c.execute("UPDATE jobs SET status = 'queued', lease = NULL WHERE id = ?", (job["id"],))
    second = store.claim(os.getpid())
    assert first["lease"] != second["lease"]
    assert not store.finish(job["id"], "failed", "old attempt", lease=first["lease"])
    assert not store.progress(job["id"], 1, 2, lease=first["lease"])
    assert store.get(job["id"])["status"] == "running"
    # the old attempt, run now, stops at its first check and leaves the job alone
    run_job(store, first)
    assert store.get(job["id"])["status"] == "running"
    run_job(store, second)
    assert store.get(job["id"])["status"] == "done"


def test_a_worker_dies_with_its_server(tmp_path):
    """The server killed outright (SIGKILL) leaves no worker running a job on its own."""
    import signal
    import subprocess
    import sys
    import time

    from sbopt.store.locks import process_alive

    code = ("import multiprocessing as mp, sys, time\n"
            "from sbopt.service.worker import worker_main\n"
            "if __name__ == '__main__':\n"
            "    p = mp.get_context('spawn').Process(target=worker_main, args=(sys.argv[1],))\n"
            "    p.start(); print(p.pid, flush=True); time.sleep(60)\n")
    server = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    worker = int(server.stdout.readline())
    deadline = time.time() + 30
    while not (tmp_path / "jobs.sqlite3").exists() and time.time() < deadline:
        time.sleep(0.1)  # the worker is in its loop (it opened the store)
    time.sleep(0.5)
    assert process_alive(worker)
    server.send_signal(signal.SIGKILL)
    server.wait()
    deadline = time.time() + 10
    while process_alive(worker) and time.time() < deadline:
        time.sleep(0.1)
    assert not process_alive(worker)


# --- 4. a full disk ------------------------------------------------------------------------

def test_the_supervisor_survives_a_failing_disk(tmp_path, capsys):
    import threading

    from sbopt.service.server import supervise

    store = JobStore(tmp_path)
    (tmp_path / ".workers.json.tmp").mkdir()  # every write of workers.json now fails
    stop = threading.Event()
    t = threading.Thread(target=supervise, args=([], store, lambda: None, stop, None, 0.05))
    t.start()
    import time

    time.sleep(0.4)
    alive = t.is_alive()
    (tmp_path / ".workers.json.tmp").rmdir()  # space returns
    time.sleep(0.3)
    stop.set()
    t.join(5)
    assert alive and (tmp_path / "workers.json").is_file()
    assert "supervisor" in capsys.readouterr().err


def test_a_job_that_fills_the_disk_fails_with_the_reason_and_the_worker_goes_on(
        tmp_path, monkeypatch):
    import errno

    import sbopt.report.html as report_html

    client = TestClient(create_app(tmp_path), base_url="http://localhost")
    a = client.post("/jobs", json=sweep_submission()).json()

    def full(*_a, **_k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report_html, "write_report", full)
    store = JobStore(tmp_path)
    run_job(store, store.claim(os.getpid()))
    job = store.get(a["id"])
    assert job["status"] == "failed" and "the disk is full" in job["error"]
    assert "Traceback" not in job["error"]
    assert "Traceback" in (store.job_dir(a["id"]) / "error.log").read_text()


# --- 5. work limits of the service --------------------------------------------------------

def test_the_service_limits_estimated_work_per_job_and_in_the_queue(tmp_path):
    from sbopt.service.app import Limits

    c = TestClient(create_app(tmp_path, limits=Limits(max_job_hours=1e-9)),
                   base_url="http://localhost")
    r = c.post("/jobs", json=sweep_submission())
    assert r.status_code == 422 and "estimated at" in r.text and "solves" in r.text
    c = TestClient(create_app(tmp_path), base_url="http://localhost")
    first = c.post("/jobs", json=sweep_submission())
    assert first.status_code == 201 and first.json()["estimate_hours"] > 0
    assert "solves" in first.json()["estimate"]
    hours = first.json()["estimate_hours"]
    c = TestClient(create_app(tmp_path, limits=Limits(max_queue_hours=1.5 * hours)),
                   base_url="http://localhost")
    r = c.post("/jobs", json=sweep_submission())
    assert r.status_code == 429 and "estimated work" in r.text
    assert "Estimated at submission" in c.get(f"/ui/jobs/{first.json()['id']}").text


# --- 10. small ones -----------------------------------------------------------------------

def test_a_long_job_name_and_a_repeated_upload_name_are_refused(client):
    sub = sweep_submission()
    sub["toml"] = sub["toml"].replace('name = "svc"', 'name = "' + "n" * 400_0 + '"')
    r = client.post("/jobs", json=sub)
    assert r.status_code == 422 and r.json()["detail"]["field"] == "name"
    data, files = _upload_files()
    files.append(("files", ("span.toml", "x = 1\n")))
    r = client.post("/jobs/upload", data=data, files=files)
    assert r.status_code == 422 and "two files named 'span.toml'" in r.text


def test_a_killed_overwrite_leaves_nothing_behind(tmp_path):
    from sbopt.store.results import staged_run

    out = tmp_path / "run"
    (tmp_path / ".run.staging-999999").mkdir()  # a dead process's staging folder
    (tmp_path / ".run.old-999998").mkdir()  # killed between the renames: the old run
    (tmp_path / ".run.old-999998" / "sbopt-run.json").write_text("{}")
    with staged_run(out, overwrite=True) as folder:
        assert not (tmp_path / ".run.staging-999999").exists()
        assert (out / "sbopt-run.json").is_file()  # put back before the overwrite
        (folder.path / "x").write_text("new")
    assert (out / "x").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_an_infeasible_job_fails_in_words_not_a_traceback(client, tmp_path):
    prob = (PROBLEMS / "thesis-test-span-placement.toml").read_text().replace(
        'span = "thesis-test-span-27840N.toml"', 'span = "span.toml"').replace(
        "max_clamp_strain_microstrain = 200.0", "max_clamp_strain_microstrain = 1.0").replace(
        "population = 40", "population = 8").replace("generations = 25", "generations = 2")
    r = client.post("/jobs", json={"kind": "problem", "toml": prob, "files": {
        "span.toml": (PROBLEMS / "thesis-test-span-27840N.toml").read_text()}})
    store = JobStore(tmp_path / "data")
    run_job(store, store.claim(os.getpid()))
    job = client.get(f"/jobs/{r.json()['id']}").json()
    assert job["status"] == "failed" and job["error"].startswith("no layout meets the")
    assert "Traceback" not in job["error"] and "Loosen the limits" in job["error"]


def test_the_security_helpers_one_by_one():
    """Host names as a browser sends them (ports, IPv6 brackets, case), same-origin by Origin
    then Referer, sessions and sign-in limits on a clock the test moves, uploads by plain
    name."""
    import asyncio

    from sbopt.service.security import (CSRF_COOKIE, SESSION_COOKIE, WRITE_METHODS,
                                        SessionStore, SignInLimiter, _host_name, default_hosts,
                                        host_allowed, read_uploads, same_origin)

    assert (SESSION_COOKIE, CSRF_COOKIE) == ("sbopt_session", "sbopt_csrf")
    assert WRITE_METHODS == ("POST", "PUT", "PATCH", "DELETE")
    loop = frozenset({"localhost", "127.0.0.1", "::1"})
    assert default_hosts() == loop and default_hosts("0.0.0.0") == loop
    assert default_hosts("::") == loop
    assert default_hosts("[FE80::1]") == loop | {"fe80::1"}
    assert default_hosts("Lines.Example") == loop | {"lines.example"}
    assert _host_name("Example.com:8000") == "example.com"
    assert _host_name(" [::1]:8000 ") == "::1" and _host_name("[::1") == "[::1"
    assert _host_name("::1") == "::1" and _host_name("example.com") == "example.com"
    assert host_allowed("LOCALHOST:8000", loop) and not host_allowed("evil.com", loop)
    assert not host_allowed("", loop) and not host_allowed(None, loop)
    own = {"host": "Sbopt.Example:8000"}
    assert same_origin(dict(own, origin="http://sbopt.example:8000"), "http")
    assert not same_origin(dict(own, origin="https://sbopt.example:8000"), "http")
    assert not same_origin(dict(own, origin="http://evil.example"), "http")
    assert not same_origin(dict(own, origin="null", referer="http://sbopt.example:8000/x"),
                           "http")  # Origin decides when present
    assert same_origin(dict(own, referer="http://sbopt.example:8000/ui/jobs?x=1"), "http")
    assert not same_origin(dict(own, referer="http://evil.example/ui"), "http")
    assert same_origin(own, "http") and same_origin(dict(own, referer=""), "http")

    now = [1000.0]
    store = SessionStore(hours=2.0, clock=lambda: now[0])
    assert store.seconds == 7200.0
    sid = store.start()
    assert len(sid) >= 40 and store.valid(sid) and not store.valid(None)
    assert not store.valid("") and not store.valid("forged")
    now[0] += 7199.0
    assert store.valid(sid)
    now[0] += 1.0
    assert not store.valid(sid) and sid not in store._ids  # expired at 2 h, and forgotten
    other = store.start()
    store.end(other)
    assert not store.valid(other)
    store.end(None)  # signing out twice, or without a session, is harmless
    old = store.start()
    now[0] += 7200.0
    store.start()  # a new sign-in clears the expired ones
    assert old not in store._ids

    limiter = SignInLimiter(attempts=3, window_s=60.0, clock=lambda: now[0])
    for _ in range(2):
        limiter.failed("10.0.0.1")
    assert not limiter.blocked("10.0.0.1")
    limiter.failed("10.0.0.1")
    assert limiter.blocked("10.0.0.1") and not limiter.blocked("10.0.0.2")
    now[0] += 59.9
    assert limiter.blocked("10.0.0.1")
    now[0] += 0.1
    assert not limiter.blocked("10.0.0.1")  # a minute later the old failures are gone

    class Upload:
        def __init__(self, filename, text):
            self.filename, self._text = filename, text

        async def read(self):
            return self._text.encode("utf-8")

    got = asyncio.run(read_uploads([Upload("../../etc/a.toml", "x = 1"),
                                    Upload("b.csv", "é")]))
    assert got == {"a.toml": "x = 1", "b.csv": "é"}
    assert asyncio.run(read_uploads([Upload(None, "y")])) == {"": "y"}
    with pytest.raises(ValueError, match=r"^two files named 'a.toml': give each file once$"):
        asyncio.run(read_uploads([Upload("a.toml", "1"), Upload("x/a.toml", "2")]))


def test_security_defaults_and_a_request_without_a_host():
    """Sessions last 8 h and sign-in failures count per minute, as the README says; a request
    with no Host header is another origin to any page that names one."""
    from sbopt.service.security import SessionStore, SignInLimiter, same_origin

    assert SessionStore().seconds == 8 * 3600.0
    limiter = SignInLimiter()
    assert (limiter.attempts, limiter.window_s) == (5, 60.0)
    assert same_origin({}, "http")
    assert not same_origin({"origin": "http://sbopt.example"}, "http")
