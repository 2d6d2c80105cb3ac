"""Projects that persist, runs compared and deleted, unit changes, pick & place scenarios
(issue #15 items 1, 2, 4; the API and the store under it).

Store: ``rename`` keeps every version and the runs that refer to them; ``delete_name``
deletes every version but refuses (nothing deleted) while a run refers to one.  API: the
same through /api/{designs,paths,scenarios}/{rename,duplicate,delete} with 404 (no such
name), 409 (name taken, name used by runs) and 422 (bad names); /api/scenarios validated
by the package's scenario loader; DELETE /api/runs/{id}; POST /api/runs/compare;
POST /api/designs/convert checked against the inverse dynamics of both unit systems.
"""

from pathlib import Path

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InputError
from robopt.model import arm_from_dict
from robopt.store import Store
import webclient
from webclient import loopback_client

EX = Path(__file__).resolve().parents[1] / "examples"
# 1 ft = 0.3048 m exactly (international foot), 1 lb = 4.4482216152605 N exactly (NIST SP 811),
# so 1 lb·ft = 1.3558179483314004 N·m and 1 slug = 1 lb·s²/ft = 14.593902937206364 kg
FT, LBF = 0.3048, 4.4482216152605
SLUG, LBFT = LBF / FT, LBF * FT


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with loopback_client(tmp_path_factory.mktemp("projects") / "store.db", isolate=False) as c:
        yield c


@pytest.fixture(scope="module")
def ex(client):
    return client.get("/api/examples").json()


def wait(client, job_id, timeout=120):
    return webclient.wait(client, job_id, timeout)


# ----------------------------------------------------------------------------- the store
def test_store_rename_keeps_versions_and_runs(tmp_path):
    with Store(tmp_path / "s.db") as s:
        a1 = s.save_design("arm", {"link": [1.0]})
        a2 = s.save_design("arm", {"link": [2.0]})
        rid = s.start_run("analysis", a2)
        assert s.rename("design", "arm", "arm B") == 2
        assert [h["id"] for h in s.history("design", "arm B")] == [a1, a2]
        assert s.history("design", "arm") == []
        assert s.get_run(rid)["design"] == {"name": "arm B", "version": 2, "data": {"link": [2.0]}}
        s.save_design("other", {"link": [3.0]})
        with pytest.raises(InputError, match="taken"):
            s.rename("design", "arm B", "other")
        with pytest.raises(InputError, match="no such design"):
            s.rename("design", "nope", "x")
        with pytest.raises(InputError):
            s.rename("design", "other", "  ")
        assert s.history("design", "other")[0]["version"] == 1      # untouched by the refusals


def test_store_delete_name_refused_while_runs_refer(tmp_path):
    with Store(tmp_path / "s.db") as s:
        d = s.save_design("arm", {"link": [1.0]})
        s.save_design("arm", {"link": [2.0]})
        p = s.save_path("ellipse", {"type": "ellipse"})
        sc = s.save_scenario("station", {"belt": {}})
        rid = s.start_run("pickplace", d, p, scenario_id=sc)
        for kind, name in (("design", "arm"), ("path", "ellipse"), ("scenario", "station")):
            assert s.refs(kind, name) == [rid]
            with pytest.raises(InputError, match=f"used by 1 run.*{rid}"):
                s.delete_name(kind, name)
        assert len(s.history("design", "arm")) == 2                  # nothing deleted
        s.delete_run(rid)
        assert s.delete_name("design", "arm") == 2
        assert s.delete_name("scenario", "station") == 1
        assert s.names("design") == [] and s.names("scenario") == []
        with pytest.raises(InputError, match="no such path"):
            s.delete_name("path", "nope")


# ----------------------------------------------------------------------------- the API
def test_rename_duplicate_delete_designs_paths(client, ex):
    design = ex["designs"]["thesis-1984"]
    r = client.post("/api/designs", json={"design": design, "name": "arm A"})
    assert r.status_code == 201
    r = client.post("/api/designs/rename", json={"name": "arm A", "new_name": "arm B"})
    assert r.status_code == 200 and r.json()["name"] == "arm B" and r.json()["versions"] == 1
    names = [d["name"] for d in client.get("/api/designs").json()]
    assert "arm B" in names and "arm A" not in names
    r = client.post("/api/designs/duplicate", json={"name": "arm B", "new_name": "arm C"})
    assert r.status_code == 201
    got_b = client.get(f"/api/designs/{[d for d in client.get('/api/designs').json() if d['name'] == 'arm B'][0]['id']}").json()
    got_c = client.get(f"/api/designs/{r.json()['id']}").json()
    assert got_c["data"] == got_b["data"] and got_c["version"] == 1
    # 409: the name is taken; 404: no such name; 422: no usable new name
    r = client.post("/api/designs/rename", json={"name": "arm B", "new_name": "arm C"})
    assert r.status_code == 409 and r.json()["field"] == "new_name" and "exists" in r.json()["message"]
    r = client.post("/api/designs/duplicate", json={"name": "no such", "new_name": "x"})
    assert r.status_code == 404 and r.json()["field"] == "name" and "no such" in r.json()["value"]
    assert client.post("/api/designs/rename", json={"name": "arm B"}).status_code == 422
    r = client.post("/api/designs/rename", json={"name": "arm B", "new_name": "///"})
    assert r.status_code == 422 and r.json()["field"] == "new_name"
    r = client.post("/api/designs/rename", json={"name": "arm B", "new_name": "a\nb"})
    assert r.status_code == 422
    r = client.post("/api/designs/delete", json={"name": "arm C"})
    assert r.status_code == 200 and r.json()["deleted_versions"] == 1
    assert client.post("/api/designs/delete", json={"name": "arm C"}).status_code == 404
    # paths: the same routes
    pth = ex["paths"]["ellipse"]
    assert client.post("/api/paths", json={"path": pth, "name": "my ellipse"}).status_code == 201
    assert client.post("/api/paths/rename", json={"name": "my ellipse", "new_name": "ellipse 2"}).status_code == 200
    assert client.post("/api/paths/duplicate", json={"name": "ellipse 2", "new_name": "ellipse 3"}).status_code == 201
    assert {"ellipse 2", "ellipse 3"} <= {p["name"] for p in client.get("/api/paths").json()}
    assert client.post("/api/paths/delete", json={"name": "ellipse 3"}).status_code == 200


def test_scenarios_validated_saved_and_delete_refused_while_used(client, ex):
    sc = ex["scenarios"]["pickplace"]
    arm = ex["designs"]["pickplace-arm"]
    r = client.post("/api/scenarios/validate", json={"scenario": sc, "design": arm})
    assert r.status_code == 200 and r.json()["place"] == "conveyor2"
    # the loader's own messages: a negative belt speed, bin and conveyor 2 both, an unknown key
    bad = {**sc, "belt": {**sc["belt"], "speed": -1.0}}
    r = client.post("/api/scenarios/validate", json={"scenario": bad, "design": arm})
    assert r.status_code == 422 and r.json()["field"] == "belt.speed" and "> 0" in r.json()["allowed"]
    r = client.post("/api/scenarios", json={"scenario": {**sc, "bin": {"position": [1.9, 1.7]}}, "design": arm})
    assert r.status_code == 422 and r.json()["field"] == "bin/conveyor2"
    r = client.post("/api/scenarios", json={"scenario": {**sc, "belts": {}}, "design": arm})
    assert r.status_code == 422 and r.json()["field"] == "belts"
    binned = {k: v for k, v in sc.items() if k != "conveyor2"} | {"bin": {"position": [1.9, 1.7]}}
    r = client.post("/api/scenarios", json={"scenario": binned, "design": arm, "name": "to a bin"})
    assert r.status_code == 201
    sid = r.json()["id"]
    got = client.get(f"/api/scenarios/{sid}").json()
    assert got["name"] == "to a bin" and got["data"]["bin"] == {"position": [1.9, 1.7]} and "design" not in got["data"]
    assert "to a bin" in [s["name"] for s in client.get("/api/scenarios").json()]
    # a pick & place run refers to the scenario it ran: deleting that name is refused (409)
    j = client.post("/api/jobs", json={"kind": "pickplace", "design": arm, "scenario": binned,
                                       "scenario_name": "to a bin", "params": {"products": 5, "seed": 1}}).json()
    j = wait(client, j["id"])
    assert j["status"] == "done", j
    run = client.get(f"/api/runs/{j['run_id']}").json()
    assert run["scenario"]["name"] == "to a bin" and run["result"]["place"]["kind"] == "bin"
    r = client.post("/api/scenarios/delete", json={"name": "to a bin"})
    assert r.status_code == 409 and j["run_id"] in r.json()["runs"] and "delete those runs" in r.json()["message"]
    assert client.post("/api/scenarios/rename", json={"name": "to a bin", "new_name": "bin station"}).status_code == 200
    assert client.get(f"/api/runs/{j['run_id']}").json()["scenario"]["name"] == "bin station"
    assert client.delete(f"/api/runs/{j['run_id']}").status_code == 200
    assert client.post("/api/scenarios/delete", json={"name": "bin station"}).status_code == 200


def test_convert_units_same_arm_same_physics(client, ex):
    """The converted design is the same physical arm: at the same angles, speeds and
    accelerations its inverse-dynamics torques are the ft-slug-s ones × 1.3558179483314004
    (lb·ft -> N·m), and converting back gives the values again (12 significant digits)."""
    d = {**ex["designs"]["thesis-1984"], "web": {"speed": 0.5, "x": 2.5}, "gravity": [0.0, -32.174]}
    d["link"] = [{**lk, "torque_max": 20.0} for lk in d["link"]]
    r = client.post("/api/designs/convert", json={"design": d, "units": "m-kg-s"})
    assert r.status_code == 200, r.json()
    m = r.json()["design"]
    assert m["units"] == "m-kg-s"
    assert m["link"][0]["length"] == pytest.approx(d["link"][0]["length"] * FT, rel=1e-11)
    assert m["link"][1]["mass"] == pytest.approx(d["link"][1]["mass"] * SLUG, rel=1e-11)
    assert m["link"][2]["torque_max"] == pytest.approx(20.0 * LBFT, rel=1e-11)
    assert m["web"] == {"speed": pytest.approx(0.5 * FT), "x": pytest.approx(2.5 * FT)}
    assert m["gravity"][1] == pytest.approx(-32.174 * FT, rel=1e-11)
    a_ft, a_si = arm_from_dict(d), arm_from_dict(m)
    rng = np.random.default_rng(3)
    th, w, al = rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3), rng.uniform(-20, 20, 3)
    T_ft = np.asarray(inverse_dynamics(a_ft, th, w, al))
    T_si = np.asarray(inverse_dynamics(a_si, th, w, al))
    assert T_si == pytest.approx(T_ft * LBFT, rel=1e-9)
    back = client.post("/api/designs/convert", json={"design": m, "units": "ft-slug-s"}).json()["design"]
    for lk0, lk1 in zip(d["link"], back["link"]):
        for k in ("length", "mass", "inertia", "cg", "torque_max"):
            assert lk1[k] == pytest.approx(lk0[k], rel=1e-11)
    bad = {**d, "link": [{**d["link"][0], "cg": 99.0}, *d["link"][1:]]}
    r = client.post("/api/designs/convert", json={"design": bad, "units": "m-kg-s"})
    assert r.status_code == 422 and r.json()["field"] == "link[0].cg"
    r = client.post("/api/designs/convert", json={"design": d, "units": "furlong"})
    assert r.status_code == 422


def test_runs_deleted_and_compared(client, ex):
    arm, path = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
    ids = []
    for tm in (20.0, 10.0):
        j = client.post("/api/jobs", json={"kind": "plan", "design": arm, "path": path, "design_name": "cmp arm",
                                           "params": {"mode": "time_optimal", "torque_max": tm, "samples": 101}}).json()
        j = wait(client, j["id"])
        assert j["status"] == "done", j
        ids.append(j["run_id"])
    r = client.post("/api/runs/compare", json={"ids": ids})
    assert r.status_code == 200
    c = r.json()
    assert [v["id"] for v in c["views"]] == ids
    assert "params.torque_max" in c["differ"] and c["fields"]["params.torque_max"] == [20.0, 10.0]
    for rid, v in zip(ids, c["views"]):
        rec = client.get(f"/api/runs/{rid}").json()["result"]
        fig = {f["key"]: f for f in v["figures"]}
        assert fig["lap_time"]["value"] == rec["lap_time"] and fig["lap_time"]["unit"] == "s"
        assert fig["peak_torque.T12"]["value"] == pytest.approx(rec["peak_torque"][0]) and fig["peak_torque.T12"]["unit"] == "lb*ft"
        assert v["curves"]["torque_names"] == ["T12", "T23", "T34"]
        assert len(v["curves"]["t"]) == len(v["curves"]["torque"]) <= 400
        assert v["curves"]["t"][-1] == rec["t"][-1]
    # halving the torque bound slows the time-optimal lap by sqrt(2) (torques scale with speed², no
    # gravity/web): lap(10) / lap(20) = 1.41421 within the planners' grid error
    laps = [next(f["value"] for f in v["figures"] if f["key"] == "lap_time") for v in c["views"]]
    assert laps[1] / laps[0] == pytest.approx(np.sqrt(2), rel=5e-3)
    assert client.post("/api/runs/compare", json={"ids": [ids[0]]}).status_code == 422
    assert client.post("/api/runs/compare", json={"ids": [ids[0], ids[0]]}).status_code == 422
    r = client.post("/api/runs/compare", json={"ids": [ids[0], 999999]})
    assert r.status_code == 404 and r.json()["field"] == "run"
    assert client.delete(f"/api/runs/{ids[1]}").status_code == 200
    assert client.get(f"/api/runs/{ids[1]}").status_code == 422    # gone (the store's "no such run")
    assert client.delete(f"/api/runs/{ids[1]}").status_code == 404
    assert client.delete("/api/runs/0").status_code == 422
    # the design the run used is still there
    assert "cmp arm" in [d["name"] for d in client.get("/api/designs").json()]
