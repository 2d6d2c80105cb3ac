"""The project store: versions, runs, transactions, migration, a writer killed mid-run."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.store import SCHEMA_VERSION, Store, StoreError, create_schema_v1

SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture
def store(tmp_path):
    s = Store(tmp_path / "p.db")
    yield s
    s.close()


def test_new_store_is_wal_at_current_schema(store):
    assert store.schema_version == SCHEMA_VERSION
    assert store.journal_mode == "wal"


def test_designs_are_versioned_by_name(store):
    a = store.save_design("arm", {"link": [1.0]})
    assert store.save_design("arm", {"link": [1.0]}) == a  # same content: same version
    b = store.save_design("arm", {"link": [2.0]})
    assert b != a
    assert store.get_design("arm")["version"] == 2 and store.get_design("arm")["data"] == {"link": [2.0]}
    assert store.get_design("arm", 1)["data"] == {"link": [1.0]}
    assert [h["version"] for h in store.history("design", "arm")] == [1, 2]
    assert store.history("design", "arm")[0]["created"].endswith("+00:00")
    p = store.save_path("ellipse", {"type": "ellipse"})
    assert store.get_path(p)["name"] == "ellipse"
    assert store.names("design") == [{"name": "arm", "version": 2,
                                      "updated": store.get_design("arm")["created"]}]
    with pytest.raises(InputError):
        store.get_design("nope")


def test_run_lifecycle_and_large_result_compressed(store):
    d = store.save_design("arm", {"link": [1.0]})
    rid = store.start_run("analysis", d, None, {"samples": 201})
    assert store.get_run(rid)["status"] == "running" and store.get_run(rid)["result"] is None
    big = {"t": np.linspace(0, 1, 5000), "x": [float("nan"), 1.0]}
    store.finish_run(rid, big, cpu={"analysis": 0.25}, summary={"peak": 3.0})
    rec = store.get_run(rid)
    assert rec["status"] == "done" and rec["cpu"] == {"analysis": 0.25}
    assert rec["result"]["t"] == pytest.approx(np.linspace(0, 1, 5000).tolist())
    assert rec["result"]["x"] == [None, 1.0]  # non-finite stored as null
    assert rec["design"]["name"] == "arm" and rec["design"]["data"] == {"link": [1.0]}
    assert rec["result_bytes"] < 5000 * 8  # compressed
    raw = store.conn.execute("SELECT typeof(data) FROM results WHERE run_id = ?", (rid,)).fetchone()[0]
    assert raw == "blob"
    with pytest.raises(StoreError):
        store.finish_run(rid, {})  # already done
    f = store.start_run("synthesis")
    store.fail_run(f, "did not converge")
    assert store.get_run(f)["status"] == "failed" and store.get_run(f)["message"] == "did not converge"
    assert [r["id"] for r in store.list_runs()] == [f, rid]
    assert [r["id"] for r in store.list_runs("analysis")] == [rid]
    assert [r["id"] for r in store.list_runs(status="failed")] == [f]
    with pytest.raises(InputError):
        store.get_run(999)
    with pytest.raises(InputError):
        store.get_run("abc")


def test_run_context_manager_fails_on_exception(store):
    with pytest.raises(RuntimeError):
        with store.run("analysis") as r:
            raise RuntimeError("boom")
    assert store.get_run(r.id)["status"] == "failed" and "boom" in store.get_run(r.id)["message"]
    with store.run("analysis") as r2:
        r2.finish({"a": 1}, {"analysis": 0.1})
    assert store.get_run(r2.id)["status"] == "done"


def test_compare_and_export(store, tmp_path):
    d1 = store.save_design("arm", {"mass": 1.0})
    d2 = store.save_design("arm", {"mass": 2.0})
    a = store.start_run("analysis", d1, params={"samples": 5})
    store.finish_run(a, {"t": [0, 1], "theta_deg": [[0, 0], [1, 2]], "torque": [[1, 2], [3, 4]],
                         "torque_names": ["T12", "T23"]}, {"analysis": 0.1}, {"peak": 4})
    b = store.start_run("analysis", d2, params={"samples": 5})
    store.finish_run(b, {"desired": [[0, 0], [1, 1]], "generated": [[0, 0], [1, 1.5]],
                         "times": [0, 0.5]}, {"analysis": 0.2}, {"peak": 5})
    c = store.compare([a, b])
    assert c["fields"]["design.mass"] == [1.0, 2.0] and c["fields"]["params.samples"] == [5, 5]
    assert "design.mass" in c["differ"] and "params.samples" not in c["differ"]
    assert c["fields"]["design"] == ["arm v1", "arm v2"]
    files = store.export(a, tmp_path / "ex")
    names = sorted(p.name for p in files)
    assert names == ["run.json", "series.csv"]
    assert json.loads((tmp_path / "ex" / "run.json").read_text())["result"]["torque"] == [[1, 2], [3, 4]]
    lines = (tmp_path / "ex" / "series.csv").read_text().splitlines()
    assert lines[0] == "t,theta2_deg,theta3_deg,T12,T23" and len(lines) == 3
    files = store.export(b, tmp_path / "ex2")
    syn = (tmp_path / "ex2" / "synthesis.csv").read_text().splitlines()
    assert syn[0] == "k,t,XPU,XPG,YPU,YPG,error" and syn[2].endswith(",0.5")


def test_migration_from_version_1_keeps_data(tmp_path):
    path = tmp_path / "old.db"
    conn = sqlite3.connect(path, isolation_level=None)
    create_schema_v1(conn)
    conn.execute("INSERT INTO designs (name, version, created, digest, data) "
                 "VALUES ('arm', 1, '2024-01-01T00:00:00+00:00', 'x', '{\"m\": 1}')")
    conn.execute("INSERT INTO runs (kind, status, design_id, params, created, summary) "
                 "VALUES ('analysis', 'done', 1, '{}', '2024-01-01T00:00:01+00:00', '{\"peak\": 2}')")
    conn.execute("INSERT INTO results (run_id, size, data) VALUES (1, 9, '{\"a\": 1}')")
    conn.close()
    with Store(path) as s:
        assert s.schema_version == SCHEMA_VERSION
        rec = s.get_run(1)
        assert rec["status"] == "done" and rec["result"] == {"a": 1} and rec["summary"] == {"peak": 2}
        assert rec["cpu"] == {} and rec["design"]["data"] == {"m": 1}
        sc = s.save_scenario("fast", {"segments": 10})  # the table v2 added
        rid = s.start_run("analysis", 1, scenario_id=sc)
        s.finish_run(rid, {}, {"analysis": 1.0})
        assert s.get_run(rid)["cpu"] == {"analysis": 1.0}
    with Store(path) as s:  # reopening does not migrate twice
        assert s.schema_version == SCHEMA_VERSION and len(s.list_runs()) == 2


def test_refuses_newer_schema_and_foreign_files(tmp_path):
    p = tmp_path / "new.db"
    conn = sqlite3.connect(p)
    conn.execute("PRAGMA user_version = 99")
    conn.close()
    with pytest.raises(StoreError, match="newer"):
        Store(p)
    q = tmp_path / "other.db"
    conn = sqlite3.connect(q)
    conn.execute("CREATE TABLE foo (x)")
    conn.commit()
    conn.close()
    with pytest.raises(StoreError, match="not a robopt store"):
        Store(q)
    r = tmp_path / "text.db"
    r.write_text("hello, this is not sqlite" * 100)
    with pytest.raises(StoreError):
        Store(r)


CHILD = textwrap.dedent("""
    import sys, time
    from robopt.store import Store
    s = Store(sys.argv[1])
    d = s.save_design("arm", {"m": 1})
    for i in range(3):
        rid = s.start_run("analysis", d, params={"i": i})
        s.finish_run(rid, {"t": list(range(2000)), "i": i}, {"analysis": 0.01 * i}, {"i": i})
        print("done", rid, flush=True)
    rid = s.start_run("analysis", d, params={"i": 3})
    print("started", rid, flush=True)
    orig = Store._mark
    def slow_mark(self, c, *a, **k):
        orig(self, c, *a, **k)          # the 'done' update is written, not committed
        print("in-transaction", flush=True)
        time.sleep(60)
    Store._mark = slow_mark
    s.finish_run(rid, {"t": list(range(2000)), "i": 3}, {"analysis": 9.0}, {"i": 3})
""")


def test_writer_killed_mid_transaction_loses_nothing_committed(tmp_path):
    db = tmp_path / "k.db"
    env = dict(os.environ, PYTHONPATH=SRC)
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(db)], stdout=subprocess.PIPE,
                             text=True, env=env)
    lines = []
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        line = child.stdout.readline()
        if not line:
            break
        lines.append(line.split())
        if line.startswith("in-transaction"):
            break
    assert lines and lines[-1] == ["in-transaction"], lines
    os.kill(child.pid, signal.SIGKILL)
    child.wait(10)
    done = [int(x[1]) for x in lines if x[0] == "done"]
    started = int(next(x[1] for x in lines if x[0] == "started"))
    with Store(db, timeout=5) as s:
        for i, rid in enumerate(done):
            rec = s.get_run(rid)
            assert rec["status"] == "done" and rec["result"]["i"] == i and len(rec["result"]["t"]) == 2000
            assert rec["cpu"] == {"analysis": 0.01 * i}
        half = s.get_run(started)
        # the killed writer's run is marked 'abandoned' when the store is opened
        assert half["status"] == "abandoned" and half["result"] is None and half["cpu"] == {}
        assert [r["id"] for r in s.list_runs(status="done")] == sorted(done, reverse=True)
        assert s.abandoned == [started] and s.stale_runs() == [] and s.abandon_stale() == []
        rid = s.start_run("analysis")  # the write lock was released by the kill
        s.finish_run(rid, {"ok": True})
        assert s.conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


WRITER = textwrap.dedent("""
    import sys
    from robopt.store import Store
    s = Store(sys.argv[1])
    for i in range(15):
        rid = s.start_run("analysis", params={"w": sys.argv[2], "i": i})
        s.finish_run(rid, {"w": sys.argv[2], "i": i}, {"analysis": 0.0})
""")


def test_several_processes_write_one_store(tmp_path):
    db = tmp_path / "c.db"
    Store(db).close()
    env = dict(os.environ, PYTHONPATH=SRC)
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(db), str(w)], env=env) for w in range(3)]
    assert [p.wait(30) for p in procs] == [0, 0, 0]
    with Store(db) as s:
        runs = s.list_runs(limit=100)
        assert len(runs) == 45 and all(r["status"] == "done" for r in runs)


def test_outcome_status_from_the_stored_result(store):
    from robopt.store import outcome_status
    assert outcome_status({"converged": True}) == "done"
    assert outcome_status({"x": 1}, {"converged": False}) == "not converged"
    assert outcome_status({"within_bounds": False}) == "infeasible"
    assert outcome_status({"motor_check": [{"ok": True}, {"ok": False}]}) == "infeasible"
    assert outcome_status({"within_bounds": None, "converged": None}) == "done"
    rid = store.start_run("synthesis")
    assert store.finish_run(rid, {"converged": False}) == "not converged"
    rid2 = store.start_run("plan")
    store.finish_run(rid2, {"within_bounds": True}, status="infeasible")  # explicit wins
    assert [r["status"] for r in store.list_runs()] == ["infeasible", "not converged"]
    with pytest.raises(InputError, match="status"):
        store.finish_run(store.start_run("x"), {}, status="failed")


def test_migration_from_version_2_keeps_runs_and_allows_new_statuses(tmp_path):
    from robopt.store import MIGRATE_1_2
    path = tmp_path / "v2.db"
    conn = sqlite3.connect(path, isolation_level=None)
    create_schema_v1(conn)
    for stmt in MIGRATE_1_2.split(";"):
        if stmt.strip():
            conn.execute(stmt)
    conn.execute("PRAGMA user_version = 2")
    conn.execute("INSERT INTO designs (name, version, created, digest, data) VALUES ('a', 1, 'c', 'x', '{}')")
    for i, status in enumerate(("done", "failed", "running"), 1):
        conn.execute("INSERT INTO runs (kind, status, design_id, params, created, cpu) "
                     f"VALUES ('analysis', '{status}', 1, '{{}}', 'c{i}', '{{\"analysis\": {i}}}')")
        conn.execute(f"INSERT INTO results (run_id, size, data) VALUES ({i}, 8, '{{\"i\": {i}}}')")
    with pytest.raises(sqlite3.IntegrityError):  # the v2 CHECK refuses the new values
        conn.execute("UPDATE runs SET status = 'not converged' WHERE id = 1")
    conn.close()
    with Store(path) as s:
        assert s.schema_version == SCHEMA_VERSION == 3
        recs = [s.get_run(i) for i in (1, 2, 3)]
        assert [r["status"] for r in recs] == ["done", "failed", "running"]       # old values readable
        assert [r["result"] for r in recs] == [{"i": 1}, {"i": 2}, {"i": 3}]      # results not cascaded away
        assert recs[0]["cpu"] == {"analysis": 1} and recs[0]["design"]["name"] == "a"
        rid = s.start_run("synthesis", 1)
        s.finish_run(rid, {"converged": False})
        assert s.get_run(rid)["status"] == "not converged"
        s.delete_run(1)                                  # the cascade still works after the rebuild
        assert s.conn.execute("SELECT count(*) FROM results WHERE run_id = 1").fetchone()[0] == 0
        assert s.conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
