"""robopt runs list|show|compare|export and robopt report: JSON outputs, exit codes."""

import json
from pathlib import Path

import pytest

import robopt.cli as cli
from robopt.cli import main
from robopt.store import Store

@pytest.fixture(autouse=True)
def commands(monkeypatch):
    # until runs/report are registered in robopt.cli.COMMANDS
    names = list(cli.COMMANDS)
    for n in ("runs", "report"):
        if n not in names:
            names.append(n)
    monkeypatch.setattr(cli, "COMMANDS", names)


@pytest.fixture
def db(tmp_path):
    path = tmp_path / "p.db"
    with Store(path) as s:
        d1 = s.save_design("thesis", {"units": "ft-slug-s", "mass": 1.0})
        d2 = s.save_design("thesis", {"units": "ft-slug-s", "mass": 2.0})
        a = s.start_run("analysis", d1, params={"samples": 5})
        s.finish_run(a, {"t": [0.0, 1.0], "theta_deg": [[0.0], [1.0]], "torque": [[1.0], [2.0]],
                         "torque_names": ["T12"]}, {"analysis": 0.5}, {"peak": 2.0})
        b = s.start_run("synthesis", d2, params={"samples": 5})
        s.finish_run(b, {"desired": [[0, 0], [1, 1]], "generated": [[0, 0], [1, 1.2]],
                         "times": [0, 1]}, {"synthesis": 1.5, "analysis": 0.1}, {"peak": 3.0})
        f = s.start_run("synthesis", d2)
        s.fail_run(f, "did not converge")
    return path, (a, b, f)


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_list_json_and_filters(db, capsys):
    path, (a, b, f) = db
    assert main(["runs", "list", "--store", str(path), "--json"]) == 0
    out = _json(capsys)
    assert [r["id"] for r in out["runs"]] == [f, b, a] and out["store"] == str(path)
    assert out["runs"][1]["cpu"] == {"synthesis": 1.5, "analysis": 0.1}
    assert out["runs"][0]["status"] == "failed" and out["runs"][0]["message"] == "did not converge"
    assert main(["runs", "--store", str(path), "list", "--kind", "synthesis", "--status", "done", "--json"]) == 0
    assert [r["id"] for r in _json(capsys)["runs"]] == [b]
    assert main(["runs", "list", "--store", str(path)]) == 0
    text = capsys.readouterr().out
    assert "thesis v2" in text and "failed" in text and "1.600" in text


def test_store_from_environment(db, capsys, monkeypatch):
    path, _ = db
    monkeypatch.setenv("ROBOPT_STORE", str(path))
    assert main(["runs", "list", "--json", "--limit", "1"]) == 0
    assert len(_json(capsys)["runs"]) == 1


def test_show_json_with_and_without_result(db, capsys):
    path, (a, b, f) = db
    assert main(["runs", "show", str(a), "--store", str(path), "--json"]) == 0
    rec = _json(capsys)
    assert rec["id"] == a and rec["design"] == {"name": "thesis", "version": 1} and "result" not in rec
    assert main(["runs", "show", str(a), "--store", str(path), "--json", "--result"]) == 0
    assert _json(capsys)["result"]["torque"] == [[1.0], [2.0]]
    assert main(["runs", "show", str(b), "--store", str(path)]) == 0
    text = capsys.readouterr().out
    assert ("CPU seconds:\n    synthesis (s)                    1.5\n    analysis (s)                     0.1\n"
            "    total (s)                        1.6\n") in text


def test_compare_json(db, capsys):
    path, (a, b, f) = db
    assert main(["runs", "compare", str(a), str(b), "--store", str(path), "--json"]) == 0
    c = _json(capsys)
    assert c["runs"] == [a, b]
    assert c["fields"]["design.mass"] == [1.0, 2.0] and "design.mass" in c["differ"]
    assert c["fields"]["cpu.synthesis"] == [None, 1.5]
    assert "params.samples" not in c["differ"]
    assert main(["runs", "compare", str(a), str(b), "--store", str(path)]) == 0
    assert "design.mass" in capsys.readouterr().out


def test_export_json(db, capsys, tmp_path):
    path, (a, b, f) = db
    out = tmp_path / "ex"
    assert main(["runs", "export", str(b), "--out", str(out), "--store", str(path), "--json"]) == 0
    files = _json(capsys)["files"]
    assert sorted(Path(x).name for x in files) == ["run.json", "synthesis.csv"]
    assert json.loads((out / "run.json").read_text())["result"]["times"] == [0, 1]


def test_bad_input_exits_2_without_traceback(db, capsys, tmp_path):
    path, _ = db
    assert main(["runs", "show", "999", "--store", str(path)]) == 2
    err = capsys.readouterr().err
    assert "no such run" in err and "Traceback" not in err
    assert main(["runs", "show", "abc", "--store", str(path)]) == 2
    assert main(["runs", "compare", "1", "--store", str(path)]) == 2
    assert main(["runs", "list", "--store", str(tmp_path / "missing.db")]) == 2
    assert "no such store file" in capsys.readouterr().err
    bad = tmp_path / "bad.db"
    bad.write_text("not a database" * 200)
    assert main(["runs", "list", "--store", str(bad)]) == 2
    assert main(["report", "999", "--store", str(path)]) == 2
    assert main(["report", str(tmp_path / "nope.json")]) == 2
    assert not (tmp_path / "missing.db").exists()


def test_report_json_png_and_html(db, capsys, tmp_path):
    path, (a, b, f) = db
    out = tmp_path / "rep"
    assert main(["report", str(b), "--store", str(path), "--out", str(out), "--json"]) == 0
    info = _json(capsys)
    assert info["html"] == str(out / "report.html") and Path(info["html"]).exists()
    assert "data:image/png;base64," in Path(info["html"]).read_text()
    assert main(["report", str(a), "--store", str(path), "--out", str(tmp_path / "png"),
                 "--format", "svg", "--json"]) == 0
    assert [Path(x).name for x in _json(capsys)["files"]] == ["torques.svg", "angles.svg"]
    src = tmp_path / "OUTPUT.json"
    src.write_text(json.dumps({"desired": [[0, 0], [1, 1]], "generated": [[0, 0], [1, 1]], "times": [0, 1]}))
    assert main(["report", str(src), "--out", str(tmp_path / "f"), "--no-animation"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "f" / "report.html")


def test_help_has_example(capsys):
    for cmd in ("runs", "report"):
        with pytest.raises(SystemExit) as exc:
            main([cmd, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert "example:" in out and f"robopt {cmd} " in out


def test_synthesis_not_converged_is_not_done(tmp_path, capsys):
    # A desired speed of 60 ft/s weighted 100x: the best design misses the points by far
    # more than the tolerance (synthesis.synthesize), so the command exits 1 — and the
    # store says so, distinct from done.
    from reference import EXAMPLES
    db = str(tmp_path / "s.db")
    code = main(["synthesize", str(EXAMPLES / "thesis-1984.toml"), "--path", str(EXAMPLES / "paths" / "ellipse.toml"),
                 "--segments", "6", "--starts", "0", "--no-auto", "--speed", "60", "--speed-weight", "100",
                 "--store", db, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 1 and data["converged"] is False
    assert main(["runs", "list", "--store", db]) == 0
    line = capsys.readouterr().out.splitlines()[1]
    assert " synthesis " in line and " not converged " in line and " done " not in line
    assert main(["runs", "list", "--store", db, "--status", "not converged", "--json"]) == 0
    assert [r["status"] for r in json.loads(capsys.readouterr().out)["runs"]] == ["not converged"]
    assert main(["runs", "list", "--store", db, "--status", "done", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["runs"] == []
    assert main(["report", "1", "--store", db, "--out", str(tmp_path / "r"), "--no-animation"]) == 0
    assert "status not converged" in (tmp_path / "r" / "report.html").read_text()
