"""The web API (robopt.web) through FastAPI's TestClient: validation, jobs, store, safety."""

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from fastapi.testclient import TestClient  # noqa: E402

from robopt.web import create_app  # noqa: E402
from webclient import loopback_client, wait  # noqa: E402,F401 - wait: the shared job poller
from robopt.web.jobs import JobCancelled, JobQueue, QueueFull  # noqa: E402

EX = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with loopback_client(tmp_path_factory.mktemp("web") / "store.db") as c:
        yield c


@pytest.fixture(scope="module")
def ex(client):
    return client.get("/api/examples").json()




def test_health_openapi_and_page(client):
    assert client.get("/api/health").json()["ok"] is True
    spec = client.get("/openapi.json").json()
    for route in ("/api/jobs", "/api/jobs/{job_id}", "/api/designs/validate", "/api/paths/preview",
                  "/api/runs/{run_id}/download"):
        assert route in spec["paths"]
    page = client.get("/")
    assert page.status_code == 200 and "sketchpad" in page.text
    assert "http://" not in page.text and "https://" not in page.text  # nothing from a CDN
    for asset in ("app.js", "style.css"):
        r = client.get(f"/static/{asset}")
        assert r.status_code == 200 and "https://" not in r.text


def test_design_validation_same_message_as_cli(client, ex):
    d = ex["designs"]["thesis-1984"]
    ok = client.post("/api/designs/validate", json={"design": d}).json()
    assert ok["ok"] and ok["n"] == 3 and abs(ok["reach"] - 3.503) < 1e-9
    bad = {**d, "link": [dict(lk) for lk in d["link"]]}
    bad["link"][1]["cg"] = 5.0
    r = client.post("/api/designs/validate", json={"design": bad})
    assert r.status_code == 422
    e = r.json()
    assert e["field"] == "link[1].cg" and e["value"] == 5.0
    assert e["allowed"] == "must lie on the link, in [0, length = 1.17]"
    from robopt.errors import InputError
    from robopt.model import arm_from_dict
    with pytest.raises(InputError) as cli:
        arm_from_dict(bad, source="design")
    assert e["message"] == str(cli.value)
    r = client.post("/api/designs/validate", json={"design": {**d, "web": {"speed": "fast"}}})
    assert r.status_code == 422 and r.json()["field"] == "web.speed"
    saved = client.post("/api/designs", json={"design": d, "name": "../../etc/passwd"}).json()
    assert "/" not in saved["name"] and saved["version"] >= 1


def test_paths_preview_import_sketch(client, ex):
    r = client.post("/api/paths/preview", json={"path": ex["paths"]["ellipse"], "samples": 21})
    p = r.json()
    assert r.status_code == 200 and len(p["points"]) == 21 and p["closed"]
    assert abs(p["points"][0][0] - 3.5) < 1e-12
    expr = {"type": "expression", "x": "2.6 + 0.5*cos(2*pi*u)", "y": "0.5*sin(2*pi*u)"}
    assert client.post("/api/paths/preview", json={"path": expr}).status_code == 200
    for evil in ("__import__('os').system('touch /tmp/robopt-pwned')", "().__class__", "open('x')",
                 "u.__class__", "lambda: 1"):
        r = client.post("/api/paths/preview", json={"path": {**expr, "x": evil}})
        assert r.status_code == 422, evil
        assert r.json()["field"] == "x" and r.json()["message"]
    assert not Path("/tmp/robopt-pwned").exists()
    r = client.post("/api/paths/preview", json={"path": {"type": "csv", "file": "/etc/passwd"}})
    assert r.status_code == 422 and r.json()["field"] == "file"
    r = client.post("/api/paths/preview", json={"path": {"type": "svg", "file": "../../x.svg"}})
    assert r.status_code == 422
    svg = client.post("/api/paths/import", json={"format": "svg", "text": "M 3.5 0 L 2 0.5 L 1.5 0"}).json()
    assert abs(svg["length"] - (1.5811388 + 0.7071068)) < 1e-3
    # a whole SVG document (as a drawing program saves it): its paths, the groups' transforms
    # applied — the line M 0 0 L 1 0 moved by translate(3 0) and scaled by 0.5: (1.5, 0) to (2, 0)
    doc = ('<svg xmlns="http://www.w3.org/2000/svg"><g transform="scale(0.5)">'
           '<path transform="translate(3 0)" d="M 0 0 L 1 0"/></g></svg>')
    svg = client.post("/api/paths/import", json={"format": "svg", "text": doc}).json()
    assert abs(svg["length"] - 0.5) < 1e-12 and abs(svg["points"][0][0] - 1.5) < 1e-12
    bad = client.post("/api/paths/import", json={"format": "svg", "text": doc.replace("scale(0.5)", "zoom(2)")})
    assert bad.status_code == 422 and bad.json()["field"] == "transform"
    csv = client.post("/api/paths/import", json={"format": "csv", "text": "x,y\n3.5,0\n3,0.5\n2.5,0\n"}).json()
    assert len(csv["dict"]["points"]) == 3
    bad = client.post("/api/paths/import", json={"format": "csv", "text": "x,y\n1,zz\n"})
    assert bad.status_code == 422 and bad.json()["field"] == "line 2"
    sketch = {"polylines": [[[3.5, 0.0], [3.0, 0.5]], [[2.5, 0.5], [2.0, 0.0]]], "curve": "polyline",
              "scale": "1 grid unit = 0.1 ft"}
    saved = client.post("/api/paths", json={"path": sketch, "name": "sketch"})
    assert saved.status_code == 201
    rec = client.get(f"/api/paths/{saved.json()['id']}").json()
    assert rec["data"]["polylines"] == sketch["polylines"]


def test_synthesis_job_thesis_ellipse_and_run(client, ex):
    body = {"kind": "synthesize", "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
            "design_name": "thesis", "path_name": "ellipse", "params": {"segments": 20, "guess": "thesis"}}
    r = client.post("/api/jobs", json=body)
    assert r.status_code == 202
    j = wait(client, r.json()["id"])
    assert j["status"] == "done", j["error"]
    assert j["history"] and j["history"][-1]["iteration"] >= 1
    assert j["summary"]["converged"] and j["summary"]["structural_error"] < 0.00077
    run = client.get(f"/api/runs/{j['run_id']}").json()
    res = run["result"]
    assert run["kind"] == "synthesis" and run["status"] == "done"  # the CLI's run kind
    assert len(res["synthesis"]["point_errors"]) == 21
    assert len(res["anim"]["t"]) == len(res["anim"]["joints"]) and len(res["anim"]["joints"][0]) == 4
    d = client.get(f"/api/runs/{j['run_id']}/download")
    assert d.status_code == 200
    assert d.headers["content-disposition"] == f'attachment; filename="robopt-run-{j["run_id"]}.json"'
    assert any(x["id"] == j["run_id"] for x in client.get("/api/runs").json())


def test_synthesis_job_in_strokes(client, ex):
    # a 10-tooth zig-zag (tests/suites/synthesis_corners.py): one model misses it, the run
    # is synthesised in 20 strokes; the run records the piecewise model and animates it
    pts = [[1.5 + k * 0.07, -0.9 + (0.25 if k % 2 else 0.0)] for k in range(21)]
    body = {"kind": "synthesize", "design": ex["designs"]["thesis-1984"],
            "path": {"type": "polyline", "points": pts}, "params": {"segments": 20}}
    j = wait(client, client.post("/api/jobs", json=body).json()["id"])
    assert j["status"] == "done", j["error"]
    assert j["summary"]["converged"] and j["summary"]["structural_error"] <= 1e-3
    res = client.get(f"/api/runs/{j['run_id']}").json()["result"]
    model = res["torque_model"]
    assert model["type"] == "strokes" and len(model["pieces"]) == 20
    assert res["synthesis"]["model"] == "strokes" and res["synthesis"]["x"] is None
    # the animation is the piecewise model's motion: it ends on the last generated point
    assert np.allclose(res["anim"]["ee"][-1], res["synthesis"]["generated"][-1], atol=2e-3)


@pytest.mark.parametrize("kind,params", [
    ("plan", {"mode": "time_optimal", "torque_max": [20, 20, 20]}),
    ("plan", {"mode": "speed", "speed": 1.0, "ramp": 0.3}),
    ("maxspeed", {"torque_max": 20}),
])
def test_planning_jobs(client, ex, kind, params):
    body = {"kind": kind, "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
            "params": params}
    j = wait(client, client.post("/api/jobs", json=body).json()["id"])
    assert j["status"] == "done", j["error"]
    res = client.get(f"/api/runs/{j['run_id']}").json()["result"]
    assert res["lap_time"] > 0 and len(res["torque"]) == len(res["t"])
    if kind == "maxspeed":
        assert abs(res["v_max"] - 1.79963) < 1e-3


def test_pickplace_job(client, ex):
    body = {"kind": "pickplace", "design": ex["designs"]["pickplace-arm"], "scenario": ex["scenarios"]["pickplace"],
            "params": {"products": 60, "seed": 1}}
    j = wait(client, client.post("/api/jobs", json=body).json()["id"])
    assert j["status"] == "done", j["error"]
    res = client.get(f"/api/runs/{j['run_id']}").json()["result"]
    assert res["summary"]["products"] == 60 and len(res["catches"]) == res["summary"]["caught"]
    assert res["place"]["kind"] == "conveyor2" and res["arm_path"]["joints"]
    bad = {**body, "scenario": {**ex["scenarios"]["pickplace"], "belt": {"x": 2.5}}}
    r = client.post("/api/jobs", json=bad)
    assert r.status_code == 422 and r.json()["field"].startswith("belt.")


def test_job_validation_at_the_door(client, ex):
    d, p = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
    r = client.post("/api/jobs", json={"kind": "synthesize", "design": d, "path": p, "params": {"segments": 1}})
    assert r.status_code == 422 and r.json()["field"] == "segments"
    r = client.post("/api/jobs", json={"kind": "synthesize", "design": d, "path": p, "params": {"bogus": 1}})
    assert r.status_code == 422 and r.json()["field"] == "bogus"
    r = client.post("/api/jobs", json={"kind": "rm -rf", "design": d, "path": p})
    assert r.status_code == 422 and r.json()["field"] == "kind"
    r = client.post("/api/jobs", json={"kind": "plan", "design": d, "path": p,
                                       "params": {"mode": "time_optimal"}})
    # no torque bounds anywhere: refused at submission (was: a failed job)
    assert r.status_code == 422 and r.json()["field"] == "torque_max"
    r = client.post("/api/jobs", json={"kind": "synthesize", "design": d, "path_id": 999999})
    assert r.status_code == 422 and r.json()["field"] == "path"


def test_size_limit_traversal_and_garbage(client, ex):
    big = b'{"design": {"name": "' + b"x" * 1_100_000 + b'"}}'
    r = client.post("/api/designs/validate", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "too large" in r.json()["message"]
    for url in ("/api/runs/../../etc/passwd", "/api/runs/..%2F..%2Fetc%2Fpasswd/download",
                "/static/../app.py", "/static/..%2Fapp.py", "/static/%2e%2e/%2e%2e/store.py",
                "/api/runs/1%2F..%2F2/download", "/api/runs/-1/download", "/api/runs/99999/download"):
        r = client.get(url)
        assert 400 <= r.status_code < 500, (url, r.status_code)
        assert "def create_app" not in r.text and "root:" not in r.text
    garbage = [b"", b"{", b"null", b"[]", b'"x"', b"{" * 5000 + b"}" * 5000, b"\xff\xfe\x00",
               b'{"design": 1}', b'{"design": {"link": "many"}}', b'{"design": {"link": [1, 2]}}',
               b'{"design": {"link": [{"length": 1e400, "mass": 1, "inertia": 1, "cg": 0}]}}',
               b'{"path": {"type": "ellipse", "center": [1], "axes": [1, 1]}}',
               b'{"path": {"type": "expression", "x": "u" , "y": "' + b"(" * 3000 + b'"}}',
               b'{"kind": "synthesize", "design": {}, "params": []}']
    for url in ("/api/designs/validate", "/api/paths/preview", "/api/jobs", "/api/paths/import"):
        for g in garbage:
            r = client.post(url, content=g, headers={"content-type": "application/json"})
            assert 400 <= r.status_code < 500, (url, g[:40], r.status_code, r.text[:200])
            assert "message" in r.json()
    assert client.post("/api/designs/validate", json={"design": ex["designs"]["thesis-1984"]}).status_code == 200


def test_queue_bounded_and_cancel():
    q = JobQueue(workers=1, max_queued=1)
    gate = threading.Event()

    def slow(job):
        for i in range(2000):
            job.report(i, 1.0 / (i + 1), 0.0)
            if gate.wait(0.01):
                break
        return None, {"i": i}
    a = q.submit("x", slow)
    b = q.submit("x", slow)
    with pytest.raises(QueueFull):
        q.submit("x", slow)
    q.cancel(b.id)
    assert b.status == "cancelled"
    t0 = time.time()
    while a.progress is None and time.time() - t0 < 5:
        time.sleep(0.01)
    q.cancel(a.id)
    while a.status == "running" and time.time() - t0 < 5:
        time.sleep(0.01)
    assert a.status == "cancelled"
    gate.set()
    q.shutdown()
    assert issubclass(JobCancelled, Exception)


def test_cancel_synthesis_through_api_and_429(tmp_path, ex):
    app = create_app(tmp_path / "s.db", workers=1, max_queued=0)
    with TestClient(app, raise_server_exceptions=False, base_url="http://127.0.0.1:8000") as c:
        body = {"kind": "synthesize", "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
                "params": {"segments": 40, "guess": "auto", "starts": 10, "polish": True}}
        first = c.post("/api/jobs", json=body).json()
        r = c.post("/api/jobs", json=body)
        assert r.status_code == 429 and "at most 1" in r.json()["message"]
        assert c.get("/api/health").status_code == 200  # the server answers while the job runs
        assert c.get(f"/api/jobs/{first['id']}").json()["status"] in ("queued", "running")
        c.post(f"/api/jobs/{first['id']}/cancel")
        j = wait(c, first["id"], timeout=30)
        # 40 segments, 10 starts, polish: far longer than the cancel takes to arrive
        assert j["status"] == "cancelled"
        assert c.post("/api/jobs/12345/cancel").status_code == 422


def test_plan_job_on_the_moving_web(client, ex):
    """Issue #11: a time-optimal plan of a seam on the moving web from the web app, with the
    tip relative to the web stored; maxspeed's window stored too."""
    import copy

    import numpy as np
    design = copy.deepcopy(ex["designs"]["thesis-1984"])
    design.setdefault("web", {})["speed"] = 0.3
    path = {"type": "ellipse", "center": [2.5, 0.0], "axes": [0.85, 0.7], "frame": "web",
            "name": "seam on the web"}
    body = {"kind": "plan", "design": design, "path": path,
            "params": {"mode": "time_optimal", "torque_max": [20, 20, 20], "samples": 61}}
    j = wait(client, client.post("/api/jobs", json=body).json()["id"])
    assert j["status"] == "done", j["error"]
    res = client.get(f"/api/runs/{j['run_id']}").json()["result"]
    assert res["web_speed"] == 0.3 and res["end"] == "web"
    rel = np.array(res["ee_rel"])
    f = ((rel[:, 0] - 2.5) / 0.85) ** 2 + (rel[:, 1] / 0.7) ** 2
    assert np.abs(f - 1).max() < 1e-9
    assert np.abs(np.array(res["torque"])).max() <= 20 * 1.005
    body = {"kind": "maxspeed", "design": design, "path": path, "params": {"torque_max": 20}}
    j = wait(client, client.post("/api/jobs", json=body).json()["id"])
    assert j["status"] == "done", j["error"]
    res = client.get(f"/api/runs/{j['run_id']}").json()["result"]
    lo, hi = res["window"]
    assert lo < hi and abs(hi - res["v_max"]) < 1e-12
