"""`robopt report` and `robopt runs export` for EVERY run kind, from real runs.

Each kind is run through the CLI with --store into tmp_path (the web app's kinds through
FastAPI's TestClient, as tests/test_web_api.py does), then reported and exported through
the CLI.  The checks read the written files back and compare them with the stored record:
series.csv holds the record's own series (one row per time sample, motors T12, T23, T34),
sizing.csv its sizing table, synthesis.csv its desired/generated points; the HTML page
holds the run's kind, its sections and units.  Sources of truth: the stored result itself
(the export must be a faithful copy), nothing hard-coded.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np
import pytest

from robopt.cli import main
from robopt.store import Store

from reference import EXAMPLES, X_THESIS

D = str(EXAMPLES / "thesis-1984.toml")
ELLIPSE = str(EXAMPLES / "paths" / "ellipse.toml")
LINE = str(EXAMPLES / "paths" / "line.toml")
HALF = str(EXAMPLES / "paths" / "half-circle.toml")
X = ",".join(map(str, X_THESIS))

# label -> the command line (each gets --store DB --json)
CLI_RUNS = {
    "simulate": ["simulate", D, "--fourier", X, "--t-end", "0.2", "--samples", "11"],
    "synthesize": ["synthesize", D, "--path", ELLIPSE, "--segments", "6", "--starts", "0"],
    "maxspeed": ["maxspeed", D, "--path", ELLIPSE, "--torque-max", "20", "--samples", "401"],
    "plan-speed": ["plan", D, "--path", ELLIPSE, "--speed", "1.5", "--ramp", "0.5", "--hold-deg", "0",
                   "--samples", "101"],
    "plan-time-optimal": ["plan", D, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                          "--hold-deg", "0", "--samples", "150"],
    "plan-min-time-free": ["plan", D, "--path", ELLIPSE, "--min-time-free", "--torque-max", "20",
                           "--samples", "21"],
    "playback": ["playback", D, "--path", HALF, "--speed", "3", "--samples", "61", "--noise", "0",
                 "--controllers", "open,computed", "--torque-max", "40"],
    "pickplace": ["pickplace", str(EXAMPLES / "pickplace.toml"), "--products", "20", "--seed", "3",
                  "--search-products", "0"],
}
KIND_OF = {"simulate": "analysis", "synthesize": "synthesis", "maxspeed": "maxspeed",
           "plan-speed": "plan", "plan-time-optimal": "plan", "plan-min-time-free": "plan",
           "playback": "playback", "pickplace": "pickplace"}
WEB_RUNS = {
    "web-synthesize": {"kind": "synthesize", "params": {"segments": 6, "guess": "thesis"}},
    "web-plan-time-optimal": {"kind": "plan", "params": {"mode": "time_optimal", "torque_max": [20, 20, 20]}},
    "web-plan-speed": {"kind": "plan", "params": {"mode": "speed", "speed": 1.0, "ramp": 0.3}},
    "web-maxspeed": {"kind": "maxspeed", "params": {"torque_max": 20}},
    "web-pickplace": {"kind": "pickplace", "params": {"products": 20, "seed": 1}},
}


@pytest.fixture(scope="module")
def cli_store(tmp_path_factory):
    """Every CLI kind run once into one store, plus the demo's own store: {label: (db, id)}."""
    base = tmp_path_factory.mktemp("kinds")
    db = str(base / "cli.db")
    ids = {}
    for label, argv in CLI_RUNS.items():
        code = main(argv + ["--store", db, "--json"])
        assert code in (0, 1), (label, code)
        with Store(db) as st:
            ids[label] = (db, st.list_runs(limit=1)[0]["id"])
    # a design study (docs/studies.md): the example on a 2-step grid, in a copy of examples/
    import shutil
    ex = base / "examples"
    shutil.copytree(EXAMPLES, ex)
    study = ex / "study.toml"
    study.write_text(study.read_text().replace("steps = 3 ", "steps = 2 "))
    assert main(["study", str(study), "--workers", "1", "--store", db, "--out", str(base / "study"),
                 "--no-report", "--json"]) == 0
    with Store(db) as st:
        ids["study"] = (db, st.list_runs(kind="study", limit=1)[0]["id"])
    demo = base / "demo"
    assert main(["demo", "--segments", "6", "--no-animation", "--out", str(demo)]) == 0
    with Store(demo / "robopt.db") as st:
        ids["demo"] = (str(demo / "robopt.db"), st.list_runs(kind="demo", limit=1)[0]["id"])
    return ids


@pytest.fixture(scope="module")
def web_store(tmp_path_factory):
    from fastapi.testclient import TestClient
    from robopt.web import create_app
    db = tmp_path_factory.mktemp("web") / "store.db"
    ids = {}
    with TestClient(create_app(db), raise_server_exceptions=False) as client:
        ex = client.get("/api/examples").json()
        for label, spec in WEB_RUNS.items():
            body = {"kind": spec["kind"], "params": spec["params"]}
            if spec["kind"] == "pickplace":
                body.update(design=ex["designs"]["pickplace-arm"], scenario=ex["scenarios"]["pickplace"])
            else:
                body.update(design=ex["designs"]["thesis-1984"], path=ex["paths"]["ellipse"])
            r = client.post("/api/jobs", json=body)
            assert r.status_code == 202, r.text
            jid, t0 = r.json()["id"], time.time()
            while True:
                j = client.get(f"/api/jobs/{jid}").json()
                if j["status"] not in ("queued", "running"):
                    break
                assert time.time() - t0 < 120, f"{label} still running"
                time.sleep(0.05)
            assert j["status"] == "done", (label, j.get("error"))
            ids[label] = (str(db), j["run_id"])
    return ids


def _read_csv(path: Path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def _check_export(rec: dict, out: Path, files: list[str]):
    """The exported tables are the stored record's data, column by column."""
    names = {Path(f).name for f in files}
    assert "run.json" in names
    again = json.loads((out / "run.json").read_text())
    assert again["id"] == rec["id"] and again["kind"] == rec["kind"]
    res = rec["result"]
    if isinstance(res.get("t"), list) and len(res["t"]) >= 2 and "theta_deg" in res:
        assert "series.csv" in names
        head, rows = _read_csv(out / "series.csv")
        assert len(rows) == len(res["t"])
        t = np.array([float(r[head.index("t")]) for r in rows])
        np.testing.assert_array_equal(t, np.asarray(res["t"], dtype=float))
        if "torque" in res:
            T = np.asarray(res["torque"], dtype=float).reshape(len(res["t"]), -1)
            for j, name in enumerate(["T12", "T23", "T34"][:T.shape[1]]):
                col = np.array([float(r[head.index(name)]) for r in rows])
                np.testing.assert_array_equal(col, T[:, j])
        th = np.asarray(res["theta_deg"], dtype=float).reshape(len(res["t"]), -1)
        col = np.array([float(r[head.index("theta2_deg")]) for r in rows])  # OUTPUT.csv's names
        np.testing.assert_array_equal(col, th[:, 0])
    sizing = res.get("sizing")
    if isinstance(sizing, dict) and isinstance(sizing.get("peak_torque"), list):
        head, rows = _read_csv(out / "sizing.csv")
        assert [r[0] for r in rows] == ["T12", "T23", "T34"]
        np.testing.assert_array_equal([float(r[head.index("peak_torque")]) for r in rows],
                                      sizing["peak_torque"])
    syn = res.get("synthesis") if isinstance(res.get("synthesis"), dict) else res
    if "desired" in syn and "generated" in syn:
        head, rows = _read_csv(out / "synthesis.csv")
        assert len(rows) == min(len(syn["desired"]), len(syn["generated"]))
        assert float(rows[-1][head.index("XPU")]) == syn["desired"][len(rows) - 1][0]


def _report_and_export(capsys, tmp_path, db, rid):
    out = tmp_path / "report"
    assert main(["report", str(rid), "--store", db, "--out", str(out), "--no-animation", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    html = Path(info["html"]).read_text(encoding="utf-8")
    exp = tmp_path / "export"
    assert main(["runs", "export", str(rid), "--store", db, "--out", str(exp), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    with Store(db) as st:
        rec = st.get_run(rid)
    _check_export(rec, exp, files)
    # the report folder holds the same data files as the export
    assert {Path(f).name for f in files} <= {p.name for p in out.iterdir()}
    assert f"Run {rid}: {rec['kind']}" in html
    return rec, html


@pytest.mark.parametrize("label", list(CLI_RUNS) + ["study", "demo"])
def test_report_and_export_of_every_cli_kind(cli_store, label, tmp_path, capsys):
    db, rid = cli_store[label]
    rec, html = _report_and_export(capsys, tmp_path, db, rid)
    assert rec["kind"] == KIND_OF.get(label, label)
    assert rec["cpu"] and sum(rec["cpu"].values()) > 0          # CPU time of every kind
    if rec["kind"] in ("analysis", "plan", "playback"):
        assert 'id="fig-torques"' in html and "T12" in html     # motors named T12...
    if rec["kind"] in ("plan", "maxspeed"):
        assert 'id="sizing"' in html and "peak |T| (lb*ft)" in html
    if rec["kind"] == "pickplace":
        assert "throughput (products/s)" in html and "cycle_time_mean (s)" in html
    if rec["kind"] == "playback":
        # the figure plots the stored path error of each controller, line by line
        from robopt.report import parts_of
        from robopt.report.figures import figures
        fig = {n: f for n, _, f in figures(parts_of(rec))}["playback_errors"]
        lines = {ln.get_label(): ln.get_ydata() for ln in fig.axes[0].get_lines()}
        assert set(lines) == {"open", "computed"} and 'id="fig-playback_errors"' in html
        for k, y in lines.items():
            np.testing.assert_array_equal(y, rec["result"]["path_error"][k])
        assert "path error (ft)" == fig.axes[0].get_ylabel()
    if rec["kind"] in ("synthesis", "demo"):
        assert "structural error (ft²)" in html
    if rec["kind"] == "study":
        head, rows = _read_csv(tmp_path / "export" / "table.csv")
        assert len(rows) == len(rec["result"]["table"]) == rec["summary"]["evaluated"]


@pytest.mark.parametrize("label", list(WEB_RUNS))
def test_report_and_export_of_every_web_kind(web_store, label, tmp_path, capsys):
    db, rid = web_store[label]
    rec, html = _report_and_export(capsys, tmp_path, db, rid)
    # the web names its synthesis runs as the CLI does ("synthesis"; "synthesize" before)
    assert rec["label"] == "web" and rec["kind"] in (WEB_RUNS[label]["kind"], "synthesis")
    if rec["kind"] in ("plan", "maxspeed"):
        assert (tmp_path / "export" / "series.csv").exists() and 'id="sizing"' in html
    if rec["kind"] == "pickplace":
        head, rows = _read_csv(tmp_path / "export" / "catches.csv")
        assert len(rows) == rec["result"]["summary"]["caught"]


def test_runs_list_shows_cpu_for_every_kind(cli_store, capsys):
    db = cli_store["simulate"][0]
    assert main(["runs", "list", "--store", db, "--limit", "50"]) == 0
    out = capsys.readouterr().out.splitlines()
    head, lines = out[0], out[1:]
    assert len(lines) == len(CLI_RUNS) + 1          # and the study
    end = head.index("CPU s") + len("CPU s")
    for line in lines:
        assert float(line[end - 9:end]) >= 0, line                # a number, never "-"
        # (the thesis simulation itself takes ~0.4 ms: 0.000 s is a real reading)
    assert main(["runs", "list", "--store", db, "--json"]) == 0
    runs = json.loads(capsys.readouterr().out)["runs"]
    by_kind = {r["kind"]: r["cpu"] for r in runs}
    # plan and maxspeed (no phases of their own): the command's CPU time
    assert set(by_kind["plan"]) == {"command"} and set(by_kind["maxspeed"]) == {"command"}
    assert set(by_kind["playback"]) == {"plan", "playback"}
