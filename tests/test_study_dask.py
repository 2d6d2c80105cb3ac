"""Design studies on the real engine (dask.distributed).

* NSGA-II on an embedded LocalCluster of 1 and of 2 worker processes, fixed
  seed: the same evaluations and the same front; the 2-worker run used two
  processes.
* A grid study on a separately started ``dask scheduler`` + ``dask worker``
  (subprocesses on loopback, free ports, cleaned up), run by the CLI in a
  subprocess that is killed mid-study; ``--resume`` finishes it without
  evaluating any finished point again, records failures with their reasons,
  and the best design it writes is accepted by ``robopt maxspeed``.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from robopt.cli import main
from robopt.store import Store
from robopt.study import load_study, log_path, run_study

EX = Path("examples").resolve()
BIN = Path(sys.executable).parent

CATALOGUE = """
[[motor]]
name = "A"
peak_torque = 10.0
continuous_torque = 8.0
no_load_speed = 80.0
mass = 0.03
rotor_inertia = 0.0002
price = 300.0

[[motor]]
name = "B"
peak_torque = 30.0
continuous_torque = 24.0
no_load_speed = 60.0
mass = 0.12
rotor_inertia = 0.001
price = 800.0
"""


def _study(tmp_path, body: str) -> Path:
    f = tmp_path / "s.toml"
    f.write_text(f'design = "{EX / "thesis-1984.toml"}"\n' + body + CATALOGUE)
    return f


NSGA = """
name = "nsga"
objectives = ["vmax_tool", "moving_mass", "motor_cost"]
[job]
path = "%s"
[[variable]]
name = "link[0].length"
min = 1.45
max = 1.75
[[variable]]
name = "link[1].length"
min = 1.1
max = 1.4
[[variable]]
name = "motor[0]"
choices = ["A", "B"]
[motors]
choice = "A"
[method]
kind = "nsga2"
population = 6
generations = 3
seed = 11
""" % (EX / "paths" / "ellipse.toml")


GRID = """
name = "grid"
objectives = ["vmax_tool", "moving_mass"]
[job]
path = "%s"
[[variable]]
name = "link[0].length"
values = [1.5, 1.6, 1.7]
[[variable]]
name = "link[1].length"
values = [1.2, 1.35]
[[variable]]
name = "link[2].cg"
values = [0.3, 0.6, 2.0]
[[variable]]
name = "motor"
choices = ["A", "B"]
[method]
kind = "grid"
""" % (EX / "paths" / "ellipse.toml")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)


def _lines(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    return out


@pytest.fixture(scope="module")
def external():
    """A `dask scheduler` and one `dask worker` (1 process, 1 thread) on loopback, free port."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        procs.append(subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1",
                                       "--port", str(port), "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", addr, "--nworkers", "1",
                                       "--nthreads", "1", "--host", "127.0.0.1",
                                       "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        from distributed import Client
        with Client(addr, timeout="30s") as c:
            c.wait_for_workers(1, timeout=60)
        yield addr
    finally:
        for p in reversed(procs):
            _stop(p)


def test_nsga2_same_on_1_worker_and_a_2_worker_local_cluster(tmp_path, external):
    """1 worker: the external cluster; 2 workers: the embedded LocalCluster (processes)."""
    st = load_study(_study(tmp_path, NSGA))
    runs = {1: run_study(st, store_path=tmp_path / "w1.db", scheduler=external,
                         out_dir=tmp_path / "out1"),
            2: run_study(st, store_path=tmp_path / "w2.db", workers=2, out_dir=tmp_path / "out2")}
    one, two = runs[1], runs[2]
    assert len(one.records) >= 6 and one.failed == 0
    assert [(r["key"], r["status"], r["objectives"]) for r in sorted(one.records, key=lambda r: r["key"])] \
        == [(r["key"], r["status"], r["objectives"]) for r in sorted(two.records, key=lambda r: r["key"])]
    assert [p["key"] for p in one.pareto_list()] == [p["key"] for p in two.pareto_list()] != []
    assert len({r["worker_pid"] for r in two.records}) == 2      # two worker processes ran it
    assert len({r["worker_pid"] for r in one.records}) == 1
    assert os.getpid() not in {r["worker_pid"] for r in two.records}
    # the front is non-dominated among the feasible designs (V* max, mass & cost min)
    ok = [r["objectives"] for r in one.records if r["status"] == "ok"]
    for p in one.pareto_list():
        o = p["objectives"]
        assert not any(q["vmax_tool"] >= o["vmax_tool"] and q["moving_mass"] <= o["moving_mass"]
                       and q["motor_cost"] <= o["motor_cost"] and q != o for q in ok)
    with Store(tmp_path / "w2.db") as s:
        (run,) = s.list_runs(kind="study")
        assert run["status"] == "done" and run["params"]["workers"] == 2
        assert run["summary"]["evaluated"] == len(two.records)
    assert (tmp_path / "out2" / "best.toml").exists()



def test_external_scheduler_kill_and_resume(tmp_path, capsys, external):
    addr = external
    if True:
        f = _study(tmp_path, GRID)
        st = load_study(f)
        total = 3 * 2 * 3 * 2
        db = tmp_path / "r.db"
        log = log_path(db, st)
        cli = subprocess.Popen([str(BIN / "robopt"), "study", str(f), "--scheduler", addr,
                                "--store", str(db), "--out", str(tmp_path / "out")],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               start_new_session=True)
        deadline = time.time() + 90
        while time.time() < deadline and cli.poll() is None and len(_lines(log)) < 10:
            time.sleep(0.01)
        assert cli.poll() is None, cli.stderr.read().decode()[-2000:]
        os.killpg(cli.pid, signal.SIGKILL)              # killed mid-study
        cli.wait(10)
        before = _lines(log)
        assert 10 <= len(before) < total
        assert main(["study", str(f), "--scheduler", addr, "--resume", "--store", str(db),
                     "--out", str(tmp_path / "out"), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
    after = _lines(log)
    keys = [r["key"] for r in after]
    assert len(keys) == len(set(keys)) == total       # nothing evaluated twice
    assert keys[:len(before)] == [r["key"] for r in before]
    assert out["evaluated"] == total and out["reused"] == len(before)
    # link[2].cg = 2.0 is beyond link 3's length: recorded as failed, with the reason
    failed = [r for r in after if r["status"] == "failed"]
    assert out["failed"] == len(failed) == total // 3
    assert all(r["point"]["link[2].cg"] == 2.0 and "cg" in r["reason"] for r in failed)
    assert out["pareto"] and all(set(p) >= {"design", "objectives"} for p in out["pareto"])
    best = out["best_design_file"]
    assert Path(best).exists()
    from PIL import Image
    files = out["files"]
    html = Path(files["report"]).read_text()
    for png in ("pareto_vmax_tool_moving_mass.png", "parallel.png"):
        with Image.open(tmp_path / "out" / png) as im:
            assert im.size[0] > 300
        assert f"alt='{png[:-4]}'" in html
    assert html.count("<tr>") == len(out["pareto"]) + 1
    import csv
    with open(files["table_csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == total and {r["status"] for r in rows} >= {"ok", "failed"}
    assert "vmax_tool [ft/s]" in rows[0] and "moving_mass [slug]" in rows[0]
    assert main(["maxspeed", best, "--path", str(EX / "paths" / "ellipse.toml"), "--json"]) == 0
    v = json.loads(capsys.readouterr().out)["v_max"]
    assert v == max(p["objectives"]["vmax_tool"] for p in out["pareto"])
    assert main(["runs", "list", "--store", str(db), "--kind", "study", "--json"]) == 0
    runs = json.loads(capsys.readouterr().out)
    runs = runs["runs"] if isinstance(runs, dict) else runs
    assert [r["status"] for r in runs][0] == "done" and len(runs) == 2
