"""The service's web interface: plain server-rendered HTML, a little JavaScript, no external
assets (office machines may have no internet).

- ``/ui``: the job list, refreshed every 2 s (status and progress bars);
- ``/ui/submit``: a form to submit a problem or a sweep with the files it names;
- ``/ui/jobs/{id}``: one job: status, progress, inputs, log, cancel, results, the report inline;
- ``/ui/login``: with an API token, the browser gives it once and gets a session (a random
  id in an HttpOnly, SameSite=Strict cookie, held server side, expiring; never the token);
  ``/ui/logout`` ends it. Every form carries a CSRF token equal to the ``sbopt_csrf`` cookie
  (:mod:`sbopt.service.security`);
- ``/docs``: the API described from its OpenAPI schema, rendered on the server.

The pages call the same functions as the JSON API (:func:`sbopt.service.app.create_app`).
"""

from __future__ import annotations

import html
import json

from fastapi import FastAPI, File, Form, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from starlette.concurrency import run_in_threadpool

__all__ = ["mount_ui"]

_CSS = """body{font-family:DejaVu Sans,Arial,sans-serif;margin:20px;color:#222;max-width:1150px}
h1{font-size:22px}h2{font-size:17px;border-bottom:1px solid #ccc}table{border-collapse:collapse;
font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f0f0f0}
.bar{background:#eee;width:160px;height:12px;display:inline-block;vertical-align:middle}
.bar span{background:#2a6;height:12px;display:block}.err{color:#b00;white-space:pre-wrap}
pre{background:#f7f7f7;padding:8px;overflow:auto;max-height:300px;font-size:12px}
nav a{margin-right:14px}iframe{width:100%;height:900px;border:1px solid #ccc}
.st-done{color:#070}.st-failed,.st-cancelled{color:#b00}.st-running{color:#05a}
form.inline{display:inline}button{padding:4px 12px}"""


def _page(title: str, body: str, script: str = "", status: int = 200, csrf: str = "",
          signed_in: bool = False) -> HTMLResponse:
    """A page; csrf: the token its forms carry (``<!--csrf-->`` in body, a marker no escaped
    text can hold, is replaced by the hidden field)."""
    field = f'<input type="hidden" name="csrf" value="{html.escape(csrf)}">' if csrf else ""
    out = f'<form class="inline" method="post" action="/ui/logout">{field}<button ' \
          'type="submit" id="signout">sign out</button></form>' if signed_in else ""
    resp = HTMLResponse(status_code=status, content=
        f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>"
        f"{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        "<nav><a href=\"/ui\">jobs</a><a href=\"/ui/submit\">submit</a>"
        f"<a href=\"/docs\">API</a>{out}</nav>"
        f"<h1>{html.escape(title)}</h1>{body.replace('<!--csrf-->', field)}"
        + (f"<script>{script}</script>" if script else "") + "</body></html>")
    return resp


def _count_words(pub: dict) -> str:
    """'3/4 cases (writing the report)': what the progress counts and, while the job runs,
    what it is doing."""
    p = pub["progress"]
    text = f'{p["done"]}/{p["total"]}' + (f' {p["unit"]}' if p.get("unit") else "")
    if p.get("stage") and pub["status"] in ("queued", "running"):
        text += f' ({p["stage"]})'
    return text


def _bar(done: int, total: int) -> str:
    pct = 0 if not total else int(100 * done / total)
    return (f'<span class="bar" title="{done} of {total}"><span style="width:{pct}%"></span>'
            f"</span> {done}/{total}")


_LIST_JS = """
async function refresh(){
  const r = await fetch('/jobs?limit=200', {credentials: 'same-origin'});
  if (!r.ok) return;
  const jobs = (await r.json()).jobs.reverse();
  const rows = jobs.map(j => {
    const pct = j.progress.total ? Math.floor(100 * j.progress.done / j.progress.total) : 0;
    const esc = s => String(s).replace(/[&<>"]/g, c => ({'&':'&amp;','<':'&lt;','>':'&gt;',
      '"':'&quot;'}[c]));
    return `<tr><td><a href="/ui/jobs/${esc(j.id)}">${esc(j.name)}</a></td><td>${esc(j.kind)}</td>`
      + `<td class="st-${esc(j.status)}">${esc(j.status)}</td><td><span class="bar">`
      + `<span style="width:${pct}%"></span></span> ${j.progress.done}/${j.progress.total}`
      + `${j.progress.unit ? ' ' + esc(j.progress.unit) : ''}`
      + `${j.progress.stage && j.status === 'running' ? ' (' + esc(j.progress.stage) + ')' : ''}</td>`
      + `<td>${esc(j.submitted_at)}</td></tr>`;
  });
  document.getElementById('jobs').innerHTML = rows.join('') ||
    '<tr><td colspan="5">no jobs yet</td></tr>';
}
refresh(); setInterval(refresh, 2000);
"""

_JOB_JS = """
const id = %s; let last = %s;
async function poll(){
  const r = await fetch('/jobs/' + id, {credentials: 'same-origin'});
  if (!r.ok) return;
  const j = await r.json();
  const pct = j.progress.total ? Math.floor(100 * j.progress.done / j.progress.total) : 0;
  document.getElementById('status').textContent = j.status;
  document.getElementById('status').className = 'st-' + j.status;
  document.getElementById('fill').style.width = pct + '%%';
  document.getElementById('count').textContent = j.progress.done + '/' + j.progress.total
    + (j.progress.unit ? ' ' + j.progress.unit : '')
    + (j.progress.stage && ['queued', 'running'].includes(j.status) ? ' (' + j.progress.stage + ')' : '');
  if (j.status !== last && ['done', 'failed', 'cancelled'].includes(j.status)) {
    location.reload(); return;
  }
  last = j.status;
}
if (!['done', 'failed', 'cancelled'].includes(last)) setInterval(poll, 1000);
"""


def mount_ui(app: FastAPI, store, accept, results_of, token: str | None, sessions, limiter):
    """Add the web pages to app (see the module docstring)."""
    import secrets

    from sbopt.service.jobs import JOB_ID, JobStore
    from sbopt.service.security import CSRF_COOKIE, SESSION_COOKIE

    def csrf_of(request: Request) -> str:
        """The CSRF token of this browser: its cookie's, or a new one."""
        have = request.cookies.get(CSRF_COOKIE, "")
        return have if len(have) >= 32 else secrets.token_urlsafe(32)

    def page(request: Request, title: str, body: str, script: str = "",
             status: int = 200) -> HTMLResponse:
        csrf = csrf_of(request)
        signed_in = token is not None and sessions.valid(request.cookies.get(SESSION_COOKIE))
        resp = _page(title, body, script, status, csrf, signed_in)
        resp.set_cookie(CSRF_COOKIE, csrf, httponly=True, samesite="strict", path="/",
                        secure=request.url.scheme == "https")
        return resp

    def csrf_ok(request: Request, given: str) -> bool:
        have = request.cookies.get(CSRF_COOKIE, "")
        return bool(have) and secrets.compare_digest(have.encode(), (given or "").encode())

    def refused(request: Request) -> HTMLResponse:
        return page(request, "Refused", '<p class="err">The form has no valid CSRF token: '
                    'reload the page and try again.</p>', status=403)

    @app.get("/", include_in_schema=False)
    def root():
        return RedirectResponse("/ui", status_code=303)

    @app.get("/ui/login", include_in_schema=False)
    def login_form(request: Request, error: str = ""):
        msg = f'<p class="err">{html.escape(error)}</p>' if error else ""
        return page(request, "sbopt: sign in", msg + (
            '<form method="post" action="/ui/login"><!--csrf--><label>API token <input '
            'type="password" name="token" id="token" size="40" '
            'autocomplete="current-password"></label> '
            '<button type="submit" id="signin">sign in</button></form>'))

    @app.post("/ui/login", include_in_schema=False)
    def login(request: Request, token_given: str = Form(..., alias="token"),
              csrf: str = Form("")):
        if token is None:
            return RedirectResponse("/ui", status_code=303)
        if not csrf_ok(request, csrf):
            return refused(request)
        client = request.client.host if request.client else "?"
        if limiter.blocked(client):
            return page(request, "sbopt: sign in", '<p class="err">Too many wrong tokens '
                        'from this address: wait a minute.</p>', status=429)
        if not secrets.compare_digest(token_given.encode("utf-8", "replace"), token.encode()):
            limiter.failed(client)
            return RedirectResponse("/ui/login?error=wrong+token", status_code=303)
        resp = RedirectResponse("/ui", status_code=303)
        resp.set_cookie(SESSION_COOKIE, sessions.start(), httponly=True, samesite="strict",
                        path="/", secure=request.url.scheme == "https",
                        max_age=int(sessions.seconds))
        return resp

    @app.post("/ui/logout", include_in_schema=False)
    def logout(request: Request, csrf: str = Form("")):
        if not csrf_ok(request, csrf):
            return refused(request)
        sessions.end(request.cookies.get(SESSION_COOKIE))
        resp = RedirectResponse("/ui/login" if token is not None else "/ui", status_code=303)
        resp.delete_cookie(SESSION_COOKIE, path="/")
        return resp

    @app.get("/ui", include_in_schema=False)
    def job_list(request: Request):
        return page(request, "sbopt jobs", (
            '<p><a href="/ui/submit">Submit a problem or a sweep</a>. The list refreshes every '
            "2 s.</p><table><thead><tr><th>name</th><th>kind</th><th>status</th>"
            "<th>progress</th><th>submitted</th></tr></thead><tbody id=\"jobs\">"
            "<tr><td colspan=\"5\">loading</td></tr></tbody></table>"), _LIST_JS)

    def _submit_form(request: Request, error: str = "") -> HTMLResponse:
        msg = f'<p class="err" id="error">{html.escape(error)}</p>' if error else ""
        return page(request, "Submit a job", msg + (
            '<form method="post" action="/ui/submit" enctype="multipart/form-data"><!--csrf-->'
            '<p><label>kind <select name="kind" id="kind"><option value="sweep">sweep</option>'
            '<option value="problem">problem</option></select></label></p>'
            '<p><label>the sweep or problem file (TOML) <input type="file" name="main" '
            'id="main" accept=".toml"></label></p>'
            '<p><label>the files it names (problem, span file, span list CSV, damping-law or '
            'damper files) <input type="file" name="files" id="files" multiple></label></p>'
            '<p><button type="submit" id="submit">submit</button></p></form>'
            "<p>The job is validated as the command line validates its files; a bad one is "
            "refused with the field and the fix, and nothing is queued.</p>"))

    @app.get("/ui/submit", include_in_schema=False)
    def submit_form(request: Request):
        return _submit_form(request)

    @app.post("/ui/submit", include_in_schema=False)
    async def submit(request: Request, kind: str = Form(...), main: UploadFile = File(...),
                     files: list[UploadFile] = File(default=[]), csrf: str = Form("")):
        if not csrf_ok(request, csrf):
            return refused(request)
        if kind not in ("problem", "sweep"):
            return _submit_form(request, "kind must be problem or sweep")
        from sbopt.service.security import read_uploads

        try:
            main_text = (await main.read()).decode("utf-8")
            texts = await read_uploads(files)
        except UnicodeDecodeError:
            return _submit_form(request, "files must be UTF-8 text")
        except ValueError as exc:
            return _submit_form(request, str(exc))
        resp = await run_in_threadpool(accept, kind, main_text, None, texts)
        body = json.loads(resp.body)
        if resp.status_code != 201:
            d = body.get("detail", {})
            return _submit_form(request, f"{d.get('field', '')}: {d.get('message', d)}")
        return RedirectResponse(f"/ui/jobs/{body['id']}", status_code=303)

    def _find(job_id):
        return store.get(job_id) if JOB_ID.match(job_id) else None

    @app.get("/ui/jobs/{job_id}", include_in_schema=False)
    def job_page(request: Request, job_id: str):
        job = _find(job_id)
        if job is None:
            return page(request, "No such job", "<p>There is no job with this id.</p>",
                        status=404)
        pub = JobStore.public(job, results_of(job_id))
        base = store.job_dir(job_id)
        parts = [f'<p>{html.escape(pub["kind"])}, submitted {html.escape(pub["submitted_at"])}'
                 f'; status <b id="status" class="st-{pub["status"]}">'
                 f'{html.escape(pub["status"])}</b>; progress <span class="bar">'
                 f'<span id="fill" style="width:'
                 f'{0 if not pub["progress"]["total"] else int(100 * pub["progress"]["done"] / pub["progress"]["total"])}%">'
                 f'</span></span> <span id="count">{html.escape(_count_words(pub))}</span>; '
                 f'attempts {pub["attempts"]}</p>']
        if pub.get("estimate"):
            parts.append(f'<p id="estimate">Estimated at submission: '
                         f'{html.escape(pub["estimate"])}.</p>')
        if pub["status"] in ("queued", "running"):
            parts.append(f'<form class="inline" method="post" action="/ui/jobs/{job_id}/cancel">'
                         '<!--csrf--><button type="submit" id="cancel">cancel</button></form>')
        if pub["error"]:
            parts.append(f'<p class="err">{html.escape(pub["error"])}</p>')
        if pub["results"]:
            parts.append("<h2>Results</h2><ul>" + "".join(
                f'<li><a href="/jobs/{job_id}/results/{n}">{html.escape(n)}</a></li>'
                for n in pub["results"]) + "</ul>")
        if "report.html" in pub["results"]:
            parts.append(f'<h2>Report</h2><iframe id="report" title="report" '
                         f'src="/ui/jobs/{job_id}/report"></iframe>')
        log = base / "run" / "sweep.log"
        if log.is_file():
            parts.append("<h2>Log</h2><pre id=\"log\">" + html.escape(
                log.read_text(encoding="utf-8", errors="replace")[-20000:]) + "</pre>")
        inp = base / "input"
        if inp.is_dir():
            parts.append("<h2>Inputs</h2>")
            for f in sorted(inp.iterdir(), key=lambda f: (f.name != "document.json", f.name)):
                if f.is_file() and f.stat().st_size < 200_000:
                    label = (f"the submitted {pub['kind']} (as JSON)" if f.name == "document.json"
                             else f.name)
                    parts.append(f"<h3>{html.escape(label)}</h3><pre>" + html.escape(
                        f.read_text(encoding="utf-8", errors="replace")) + "</pre>")
        return page(request, f"Job {pub['name']}", "\n".join(parts),
                    _JOB_JS % (json.dumps(job_id), json.dumps(pub["status"])))

    @app.post("/ui/jobs/{job_id}/cancel", include_in_schema=False)
    def cancel(request: Request, job_id: str, csrf: str = Form("")):
        if not csrf_ok(request, csrf):
            return refused(request)
        if _find(job_id) is not None:
            store.request_cancel(job_id)
        return RedirectResponse(f"/ui/jobs/{job_id}", status_code=303)

    @app.get("/ui/jobs/{job_id}/report", include_in_schema=False)
    def report(job_id: str):
        if _find(job_id) is None:
            return Response("no such job", status_code=404)
        path = store.job_dir(job_id) / "run" / "report.html"
        if not path.is_file():
            return Response("no report (yet)", status_code=404)
        return HTMLResponse(path.read_text(encoding="utf-8"))  # inline, not a download

    @app.get("/docs", include_in_schema=False)
    def docs(request: Request):
        spec = app.openapi()
        rows = []
        for path, ops in spec.get("paths", {}).items():
            for method, op in ops.items():
                params = ", ".join(f"{p['name']} ({p.get('in')})"
                                   for p in op.get("parameters", []))
                body = "request body" if "requestBody" in op else ""
                rows.append(f"<tr><td><code>{method.upper()}</code></td><td><code>"
                            f"{html.escape(path)}</code></td><td>"
                            f"{html.escape(op.get('summary', ''))}</td><td>"
                            f"{html.escape(', '.join(filter(None, [params, body])))}</td>"
                            f"<td>{html.escape(' '.join(op.get('responses', {})))}</td></tr>")
        return page(request, "sbopt API", (
            f"<p>{html.escape(spec['info'].get('description', ''))} Version "
            f"{html.escape(spec['info']['version'])}. The full description, for tools: "
            '<a href="/openapi.json">/openapi.json</a>. With an API token every request needs '
            "<code>Authorization: Bearer &lt;token&gt;</code>.</p><table><tr><th>method</th>"
            "<th>path</th><th>what</th><th>inputs</th><th>responses</th></tr>"
            + "".join(rows) + "</table>"))
