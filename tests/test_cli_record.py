"""Computing commands record their runs in the project store with --store."""

import json

from robopt.cli import main

from reference import EXAMPLES, X_THESIS

D = str(EXAMPLES / "thesis-1984.toml")


def test_runs_recorded_and_listed(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("ROBOPT_STORE", raising=False)
    db = str(tmp_path / "p.db")
    X = ",".join(map(str, X_THESIS))
    assert main(["simulate", D, "--fourier", X, "--t-end", "0.2", "--samples", "5", "--store", db, "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)  # stdout stays one JSON object
    assert main(["maxspeed", D, "--path", str(EXAMPLES / "paths" / "ellipse.toml"), "--torque-max", "20",
                 "--store", db, "--json"]) == 0
    ms = json.loads(capsys.readouterr().out)
    assert main(["runs", "list", "--store", db, "--json"]) == 0
    runs = json.loads(capsys.readouterr().out)
    runs = runs["runs"] if isinstance(runs, dict) else runs
    assert [r["kind"] for r in runs] == ["maxspeed", "analysis"] and all(r["status"] == "done" for r in runs)
    assert main(["runs", "show", str(runs[0]["id"]), "--store", db, "--json", "--result"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["result"]["v_max"] == ms["v_max"]
    # without --store (and no $ROBOPT_STORE) nothing is written
    assert main(["simulate", D, "--fourier", X, "--t-end", "0.2", "--samples", "5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["t"] == sim["t"]
    assert not (tmp_path / "robopt.db").exists()
