"""Web jobs isolated in worker processes, server-sent events, submission checks, Host/Origin checks.

Issue #17: a request that froze the server (a synthesis guess of twelve 1e308 with
starts 0) is refused at submission; a job made to hang on purpose (a pure-Python
busy loop that never reports progress, as the compiled integrator did) is
cancelled within 1 s while /api/health answers; a worker that dies marks its job
failed and the next job still runs; ``robopt serve`` ends within 2 s of SIGTERM
with a job running.  Issue #15.5: progress pushed as server-sent events.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from webclient import wait  # noqa: E402 - the shared job poller

from robopt.web import create_app

EX = Path(__file__).resolve().parents[1] / "examples"
LOCAL = "http://127.0.0.1:8000"


# --- job functions run in the worker processes (module level: they are pickled by name) ---
def stuck_job(job, seconds):
    """Never reports progress, never checks for cancel: only terminating the process stops it."""
    t_end = time.time() + seconds
    x = 0
    while time.time() < t_end:
        x += 1
    return None, {"x": x}


def crashing_job(job):
    os._exit(7)


def dying_job(job):
    os.kill(os.getpid(), signal.SIGKILL)


def counting_job(job, n):
    for i in range(n):
        job.report(i, 1.0 / (i + 1), 0.001 * i, "count")
        time.sleep(0.002)
    return None, {"n": n}


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    return create_app(tmp_path_factory.mktemp("jobs") / "store.db")


@pytest.fixture(scope="module")
def client(app):
    with TestClient(app, raise_server_exceptions=False, base_url=LOCAL) as c:
        yield c


@pytest.fixture(scope="module")
def ex(client):
    return client.get("/api/examples").json()


def test_ids_out_of_range_are_4xx_never_500(client, ex):
    huge, digits = "99999999999999999999", "9" * 5000
    for route in ("/api/runs/{}", "/api/runs/{}/download", "/api/designs/{}", "/api/paths/{}",
                  "/api/jobs/{}", "/api/jobs/{}/events"):
        for v in (huge, str(2**63), digits, "0", "-5", "1.5", "nan"):
            r = client.get(route.format(v))
            assert r.status_code in (404, 422), (route, v[:30], r.status_code)
            assert r.json()["message"]
    r = client.get(f"/api/runs/{2**63 - 1}")  # the largest id is a well-formed miss
    assert r.status_code in (404, 422) and r.json()["field"] != "run_id"
    d, p = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
    for key, other in (("design_id", {"path": p}), ("path_id", {"design": d})):
        for v in (2**63, 10**30, -1, 0, True, "1"):
            r = client.post("/api/jobs", json={"kind": "synthesize", key: v, **other})
            assert r.status_code == 422 and r.json()["field"] == key, (key, v, r.text[:200])
        raw = json.dumps({"kind": "synthesize", **other})[:-1] + f', "{key}": {digits}}}'
        r = client.post("/api/jobs", content=raw, headers={"content-type": "application/json"})
        assert 400 <= r.status_code < 500 and r.json()["message"], r.status_code
    for q in ("limit=99999999999999999999", f"limit={digits}", "limit=0", "kind=" + "x" * 100):
        r = client.get("/api/runs?" + q)
        assert r.status_code == 422, q[:30]
    assert client.get("/api/jobs/1?since=" + huge).status_code in (404, 422)


@pytest.mark.parametrize("kind,params,field", [
    ("synthesize", {"guess": [1e308] * 12, "starts": 0}, "guess"),   # froze the server (#17)
    ("synthesize", {"guess": [1e6] * 12}, "guess"),                  # 17 s per evaluation
    ("synthesize", {"guess": [10.0] * 11}, "guess"),                 # wrong size for 3 motors, K=1
    ("synthesize", {"starts": 11}, "starts"),
    ("synthesize", {"segments": 101}, "segments"),
    ("synthesize", {"segments": True}, "segments"),
    ("synthesize", {"segments": "20"}, "segments"),
    ("synthesize", {"torque_max": [0, 1, 1]}, "torque_max"),
    ("synthesize", {"torque_max": [20, 20]}, "torque_max"),
    ("plan", {"mode": "speed"}, "speed"),                                 # speed mode without a speed
    ("plan", {"mode": "speed", "speed": 1e308}, "speed"),
    ("plan", {"mode": "speed", "speed": 1.0, "ramp": 100.0}, "ramp"),       # > half the 4.9 ft lap
    ("plan", {"torque_max": 0}, "torque_max"),
    ("plan", {"torque_max": True}, "torque_max"),                           # was: 1.0 and `done`
    ("plan", {"torque_max": 20, "hold_deg": [1, 2, 3, 4, 5]}, "hold_deg"),  # 3 links: 1 held angle
    ("plan", {"torque_max": 20, "samples": 100000}, "samples"),
    ("maxspeed", {}, "torque_max"),                                         # no bounds in the design
    ("maxspeed", {"torque_max": [20, -1, 20]}, "torque_max"),
    ("maxspeed", {"torque_max": 20, "elbow": 2}, "elbow"),
    ("pickplace", {"products": 100000}, "products"),
    ("pickplace", {"products": 1.5}, "products"),
])
def test_job_params_refused_at_submission(client, ex, kind, params, field):
    body = {"kind": kind, "design": ex["designs"]["thesis-1984"], "params": params}
    if kind == "pickplace":
        body.update(design=ex["designs"]["pickplace-arm"], scenario=ex["scenarios"]["pickplace"])
    else:
        body["path"] = ex["paths"]["ellipse"]
    before = client.get("/api/jobs").json()
    r = client.post("/api/jobs", json=body)
    assert r.status_code == 422, (params, r.status_code, r.text[:300])
    e = r.json()
    assert e["field"].split(".")[0] == field, e
    assert e["message"] and "\n" not in e["message"]
    assert client.get("/api/jobs").json() == before  # nothing queued


def test_chunked_body_over_limit_is_413(client):
    def chunks():
        for _ in range(12):
            yield b" " * 100_000
    r = client.post("/api/designs/validate", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "too large" in r.json()["message"]
    small = (b for b in [b'{"design": ', b'{"link": 1}}'])
    r = client.post("/api/designs/validate", content=small, headers={"content-type": "application/json"})
    assert r.status_code == 422  # a small chunked body is read and validated as usual


def test_host_and_origin_checks(app, tmp_path):
    for host in ("127.0.0.1", "127.0.0.1:8000", "localhost", "localhost:1234", "[::1]:8000", "LOCALHOST."):
        c = TestClient(app, base_url=LOCAL)  # no `with`: the module's client runs the app's lifespan
        r = c.get("/api/health", headers={"host": host})
        assert r.status_code == 200, host
    c = TestClient(app, base_url=LOCAL)
    for host in ("evil.example", "evil.example:8000", "127.0.0.1.evil.example", "localhost.evil", "",
                 "0.0.0.0:8000", "[::2]"):
        r = c.get("/api/health", headers={"host": host})
        assert r.status_code == 400 and r.json()["field"] == "Host", host
        assert "--allow-host" in r.json()["allowed"]
    r = c.post("/api/designs/validate", json={}, headers={"origin": "http://evil.example"})
    assert r.status_code == 403 and r.json()["field"] == "Origin"
    assert c.get("/", headers={"origin": "null"}).status_code == 403
    assert c.get("/api/health", headers={"origin": "http://127.0.0.1:8000"}).status_code == 200
    # Starlette's in-process TestClient keeps its default name (peer "testclient", not a socket)
    assert TestClient(app).get("/api/health").status_code == 200
    exposed = create_app(tmp_path / "s.db", allow_hosts=["robot-lab.local"])
    with TestClient(exposed, base_url="http://robot-lab.local:8000") as c:
        assert c.get("/api/health").status_code == 200
        assert c.get("/api/health", headers={"host": "evil.example"}).status_code == 400


def test_stuck_job_cancelled_within_1s_and_api_answers(app, client):
    jobs = app.state.jobs
    job = jobs.submit("synthesize", stuck_job, "stuck", process=True, args=(120.0,))
    t0 = time.time()
    while job.status != "running" and time.time() - t0 < 20:
        time.sleep(0.01)
    assert job.status == "running" and job.pid
    time.sleep(0.3)  # the worker is spinning, holding its own GIL
    worst = 0.0
    for _ in range(20):
        t = time.perf_counter()
        r = client.get("/api/health")
        worst = max(worst, time.perf_counter() - t)
        assert r.status_code == 200 and r.json()["jobs_active"] >= 1
    assert worst < 2.0  # answers at all (no timing targets in tests; see bench/bench_web.py)
    t = time.time()
    r = client.post(f"/api/jobs/{job.id}/cancel")
    assert r.status_code == 200
    while not job.ended and time.time() - t < 5:
        time.sleep(0.01)
    took = time.time() - t
    assert job.status == "cancelled" and took <= 1.0, (job.status, took)
    with pytest.raises(ProcessLookupError):
        os.kill(job.pid, 0)  # the process is gone (reaped)


def test_crashed_worker_fails_its_job_only(app, client, ex):
    jobs = app.state.jobs
    runs_before = client.get("/api/runs").json()
    for fn in (crashing_job, dying_job):
        job = jobs.submit("synthesize", fn, "crash", process=True)
        j = wait(client, job.id, 30)
        assert j["status"] == "failed" and j["error"]["type"] == "WorkerDied", j
        assert ("code 7" if fn is crashing_job else "signal 9") in j["error"]["message"]
    assert client.get("/api/runs").json() == runs_before  # nothing lost, nothing half-written
    ok = jobs.submit("synthesize", counting_job, "after", process=True, args=(30,))
    j = wait(client, ok.id, 30)
    assert j["status"] == "done" and j["summary"] == {"n": 30}
    assert [p["iteration"] for p in j["history"]] == list(range(30))  # every point, in order


def _sse(lines):
    """Parse a server-sent-events body into [(event, data), ...]."""
    out, event, data = [], None, []
    for line in lines:
        if line == "":
            if data:
                out.append((event or "message", json.loads("\n".join(data))))
            event, data = None, []
        elif line.startswith("event:"):
            event = line[6:].strip()
        elif line.startswith("data:"):
            data.append(line[5:].strip())
    return out


def test_events_stream_thesis_synthesis(client, ex):
    body = {"kind": "synthesize", "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
            "params": {"segments": 20, "guess": "thesis"}}
    job = client.post("/api/jobs", json=body).json()
    with client.stream("GET", f"/api/jobs/{job['id']}/events") as r:
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/event-stream")
        events = _sse(list(r.iter_lines()))
    kinds = [e for e, _ in events]
    assert kinds[0] == "job" and kinds[-1] == "end" and kinds.count("end") == 1
    end = events[-1][1]
    assert end["status"] == "done" and end["run_id"] and end["summary"]["structural_error"] < 0.00077
    pushed = [p for e, d in events[:-1] if e == "progress" for p in d["points"]]
    points = events[0][1]["history"] + pushed
    assert points and end["points"] == len(points)  # every point once: the snapshot, then the pushes
    its = [p["iteration"] for p in points]
    assert its == sorted(its)
    polled = client.get(f"/api/jobs/{job['id']}").json()  # the polling endpoint still says the same
    assert polled["status"] == "done" and polled["history"] == points[-len(polled["history"]):]
    # a finished job: the stream sends the job and its end at once
    with client.stream("GET", f"/api/jobs/{job['id']}/events") as r:
        again = _sse(list(r.iter_lines()))
    assert [e for e, _ in again] == ["job", "end"]


def test_web_does_not_import_cli():
    import ast
    web = Path(__file__).resolve().parents[1] / "src" / "robopt" / "web"
    for f in web.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                mod = "." * node.level + (node.module or "")
                assert not mod.startswith("..cli") and not mod.startswith("robopt.cli"), (f.name, mod)
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith("robopt.cli") for a in node.names), f.name


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _descendants(pid):
    out, todo = [], [pid]
    while todo:
        kids = subprocess.run(["pgrep", "-P", str(todo.pop())], capture_output=True, text=True).stdout.split()
        out += [int(k) for k in kids]
        todo += kids
    return out


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_serve_ends_within_2s_of_sigterm_with_a_job_running(tmp_path, ex):
    import httpx
    port = _free_port()
    exe = Path(sys.executable).with_name("robopt")
    proc = subprocess.Popen([str(exe), "serve", "--port", str(port), "--store", str(tmp_path / "s.db")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    base = f"http://127.0.0.1:{port}"
    try:
        t0 = time.time()
        while True:
            try:
                if httpx.get(base + "/api/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            assert proc.poll() is None and time.time() - t0 < 30, proc.stderr.read() if proc.poll() else ""
            time.sleep(0.1)
        body = {"kind": "synthesize", "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
                "params": {"segments": 100, "terms": 4, "guess": "auto", "starts": 10, "polish": True}}
        job = httpx.post(base + "/api/jobs", json=body, timeout=10).json()
        while (j := httpx.get(f"{base}/api/jobs/{job['id']}", timeout=5).json())["status"] != "running":
            assert time.time() - t0 < 60
            time.sleep(0.05)
        worker = j["pid"]
        assert _alive(worker)
        for bad in ("evil.example", "testserver"):  # a real socket peer: TestClient's name is refused too
            assert httpx.get(base + "/api/health", headers={"host": bad}, timeout=5).status_code == 400
        # an open event stream must not hold the shutdown up
        stream = httpx.Client(timeout=10)
        ctx = stream.stream("GET", f"{base}/api/jobs/{job['id']}/events")
        resp = ctx.__enter__()
        next(resp.iter_lines())
        time.sleep(0.5)
        t = time.time()
        family = _descendants(proc.pid)
        assert len(family) >= 2  # the forkserver and the job's worker, at least
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)
        took = time.time() - t
        assert took <= 2.0, took
        stream.close()
        time.sleep(0.3)
        assert not _alive(worker)  # the job's worker was terminated by the shutdown
        # the fork server and resource tracker end by themselves once they see the server gone
        t_end = time.time() + 10.0
        while any(_alive(p) for p in family) and time.time() < t_end:
            time.sleep(0.05)
        left = [(p, Path(f"/proc/{p}/cmdline").read_bytes()[:200]) for p in family if _alive(p)]
        assert left == []  # nothing left behind
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_serve_refuses_a_bad_allow_host_in_one_line(capsys):
    from robopt.cli import main
    assert main(["serve", "--allow-host", "evil name/x", "--port", str(_free_port())]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and "--allow-host" in lines[0] and "evil name/x" in lines[0]
