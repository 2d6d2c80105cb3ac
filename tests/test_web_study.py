"""Design studies and MP4 animations as web jobs in worker processes (issue #15 items 5-6 of the
webcad15 task; #14 item 3 "progress and cancel in the web app").

The study runs in the job's worker process on an embedded Dask cluster (threads); its progress
arrives as server-sent events (one point per evaluation), it can be cancelled, its Pareto front is
recomputed here from the stored table (non-dominated sort written in this file), and the chosen
design saved for the design form reproduces its V* with robopt.planning.max_speed.  The MP4 is
decoded with imageio-ffmpeg's reader (frame count and size).
"""

import json
import time

import numpy as np
import pytest

from robopt.model import arm_from_dict
from robopt.paths import ArcLengthTable, path_from_dict
from robopt.planning import max_speed
import webclient
from webclient import loopback_client

STUDY = '''
name = "web-small"
design = "ignored: the design on screen"
objectives = ["vmax_tool", "moving_mass"]
select = "vmax_tool"
[catalogue]
file = "motors.toml"
[link_model]
kind = "given"
motors_carried = true
[job]
path = "ignored: the path on screen"
hold_deg = 0.0
samples = 201
grid = 200
[[variable]]
name = "link[0].length"
min = 1.45
max = 1.7
[[variable]]
name = "motor"
choices = ["S-10", "M-20", "L-40"]
[method]
kind = "grid"
steps = STEPS
'''
PEAK = {"S-10": 10.0, "M-20": 20.0, "L-40": 40.0}   # examples/motors.toml, lb·ft


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with loopback_client(tmp_path_factory.mktemp("study") / "store.db") as c:
        yield c


@pytest.fixture(scope="module")
def ex(client):
    return client.get("/api/examples").json()


def wait(client, job_id, timeout=180):
    return webclient.wait(client, job_id, timeout)


def _events(client, job_id):
    out = []
    with client.stream("GET", f"/api/jobs/{job_id}/events") as r:
        ev = None
        for line in r.iter_lines():
            if line.startswith("event:"):
                ev = line.split(":", 1)[1].strip()
            elif line.startswith("data:"):
                out.append((ev, json.loads(line.split(":", 1)[1])))
                if ev == "end":
                    break
    return out


def _front(rows, objs, senses):
    """Non-dominated rows (written here: a row is dominated if another is no worse in every
    objective and better in one)."""
    sign = np.array([-1.0 if s == "max" else 1.0 for s in senses])
    ok = [r for r in rows if r["status"] == "ok"]
    F = np.array([[r[o] for o in objs] for r in ok]) * sign
    keep = []
    for i in range(len(ok)):
        dom = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        if not dom.any():
            keep.append(ok[i]["key"])
    return sorted(keep)


def test_study_job_progress_pareto_and_chosen_design(client, ex):
    design, path = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
    body = {"kind": "study", "design": design, "path": path, "study": STUDY.replace("STEPS", "3"),
            "params": {"workers": 1}}
    j = client.post("/api/jobs", json=body)
    assert j.status_code == 202, j.json()
    events = _events(client, j.json()["id"])
    kinds = [e for e, _ in events]
    assert kinds[0] == "job" and kinds[-1] == "end"
    end = events[-1][1]
    assert end["status"] == "done", end
    pushed = events[0][1]["history"] + [p for e, d in events if e == "progress" for p in d["points"]]
    assert [p["iteration"] for p in pushed] == list(range(1, 10))          # 3 lengths x 3 motors
    assert all("design" in p["label"] for p in pushed)
    s = end["summary"]
    assert s["evaluated"] == 9 and s["pareto"] >= 1 and s["best_design_name"] == f"web-small best (run {end['run_id']})"
    rec = client.get(f"/api/runs/{end['run_id']}").json()
    assert rec["kind"] == "study" and rec["status"] == "done"
    res = rec["result"]
    objs = [o["name"] for o in res["objectives"]]
    assert objs == ["vmax_tool", "moving_mass"]
    assert sorted(p["key"] for p in res["pareto"]) == _front(res["table"], objs, [o["sense"] for o in res["objectives"]])
    # the chosen design: the fastest of the front, saved in the store, reproduces its V*
    best = res["best"]
    assert best["objectives"]["vmax_tool"] == max(p["objectives"]["vmax_tool"] for p in res["pareto"])
    saved = client.get(f"/api/designs/{s['best_design_id']}").json()
    assert saved["name"] == s["best_design_name"]
    arm = arm_from_dict(saved["data"])
    assert arm.links[0].length == pytest.approx(best["design"]["link[0].length"], rel=1e-12)
    r = max_speed(arm, ArcLengthTable(path_from_dict(path)), torque_max=np.full(3, PEAK[best["design"]["motor"]]),
                  samples=201, redundancy="tool", hold=np.radians([0.0]))
    assert r.v_max == pytest.approx(best["objectives"]["vmax_tool"], rel=1e-6)


def test_study_cancelled_from_the_web(client, ex):
    design, path = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
    j = client.post("/api/jobs", json={"kind": "study", "design": design, "path": path,
                                       "study": STUDY.replace("STEPS", "12"), "params": {}}).json()
    t0 = time.time()
    while client.get(f"/api/jobs/{j['id']}").json()["points"] < 2:
        assert time.time() - t0 < 60, "no progress"
        time.sleep(0.05)
    t1 = time.time()
    client.post(f"/api/jobs/{j['id']}/cancel")
    while client.get(f"/api/jobs/{j['id']}").json()["status"] == "running":
        time.sleep(0.02)
    assert time.time() - t1 < 1.5
    assert client.get(f"/api/jobs/{j['id']}").json()["status"] == "cancelled"
    assert client.get(f"/api/jobs/{j['id']}").json()["points"] < 36                # it stopped early


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace('file = "motors.toml"', 'file = "../../etc/passwd"'), "catalogue.file"),
    (lambda t: t + '\n[pickplace]\nscenario = "pickplace.toml"\n', "pickplace"),
    (lambda t: t.replace('name = "web-small"', 'name = "web small"'), "name"),
    (lambda t: t.replace("steps = 3", "steps = 0"), "method.steps"),
    (lambda t: "x = [", "study"),
])
def test_study_bad_input_refused_at_submission(client, ex, edit, field):
    before = len(client.get("/api/jobs").json())
    r = client.post("/api/jobs", json={"kind": "study", "design": ex["designs"]["thesis-1984"],
                                       "path": ex["paths"]["ellipse"], "study": edit(STUDY.replace("STEPS", "3"))})
    assert r.status_code == 422, r.json()
    assert r.json()["field"] == field, r.json()
    assert len(client.get("/api/jobs").json()) == before                           # nothing queued


def test_mp4_of_a_run(client, ex, tmp_path):
    import imageio_ffmpeg
    j = client.post("/api/jobs", json={"kind": "plan", "design": ex["designs"]["thesis-1984"], "path": ex["paths"]["ellipse"],
                                       "params": {"mode": "time_optimal", "torque_max": 20.0, "samples": 101}}).json()
    rid = wait(client, j["id"])["run_id"]
    r = client.get(f"/api/runs/{rid}/animation.mp4")
    assert r.status_code == 404 and "POST /api/jobs" in r.json()["message"]
    j = client.post("/api/jobs", json={"kind": "animation", "params": {"run_id": rid}})
    assert j.status_code == 202
    j = wait(client, j.json()["id"])
    assert j["status"] == "done", j
    r = client.get(f"/api/runs/{rid}/animation.mp4")
    assert r.status_code == 200 and r.headers["content-type"] == "video/mp4"
    assert r.content[4:8] == b"ftyp" and len(r.content) == j["summary"]["bytes"]
    f = tmp_path / "a.mp4"
    f.write_bytes(r.content)
    gen = imageio_ffmpeg.read_frames(str(f))
    meta = next(gen)
    frames = sum(1 for _ in gen)
    assert frames == j["summary"]["frames"] == 60 and meta["fps"] == pytest.approx(j["summary"]["fps"])
    assert meta["size"] == (500, 400)                                               # 5 x 4 in at 100 dpi
    # refused at submission: no such run, a run without an arm motion, a bad id
    assert client.post("/api/jobs", json={"kind": "animation", "params": {"run_id": 10**9}}).status_code == 404
    assert client.post("/api/jobs", json={"kind": "animation", "params": {"run_id": "1"}}).status_code == 422
    assert client.post("/api/jobs", json={"kind": "animation", "params": {}}).status_code == 422
    # deleting the run deletes its MP4
    assert client.delete(f"/api/runs/{rid}").status_code == 200
    assert client.get(f"/api/runs/{rid}/animation.mp4").status_code == 404
