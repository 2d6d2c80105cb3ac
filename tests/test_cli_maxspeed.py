"""``robopt maxspeed`` through robopt.cli.main, with the subcommand registered here.

Reference: the issue's figure — fig. 19 arm (examples/thesis-1984.toml) on the
thesis ellipse (examples/paths/ellipse.toml), tool angle held at 0°,
|T| <= 20 lb·ft: V* = 1.7996 ft/s, limited by T12 at the start (3.5, 0).
An unreachable path exits 1 (infeasible request), bad input exits 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import robopt.cli as cli

ROOT = Path(__file__).resolve().parents[1]
DESIGN = str(ROOT / "examples" / "thesis-1984.toml")
ELLIPSE = str(ROOT / "examples" / "paths" / "ellipse.toml")


@pytest.fixture(autouse=True)
def register_maxspeed(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["maxspeed"])


def run(capsys, *argv):
    code = cli.main(["maxspeed", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_reference_json(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--torque-max", "20,20,20",
                         "--redundancy", "tool", "--hold-deg", "0", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["v_max"] == pytest.approx(1.7996, rel=1e-3)
    assert d["limiting_motor"]["name"] == "T12" and d["limiting_motor"]["index"] == 0
    assert d["lap_time"] == pytest.approx(d["path_length"] / d["v_max"])
    assert d["path_length"] == pytest.approx(4.8809, abs=1e-3)  # ellipse perimeter
    assert d["peak_torque"][0] == pytest.approx(20.0, rel=1e-3)
    assert max(d["peak_torque"]) <= 20.0 * (1 + 1e-9)
    assert d["limiting_point"] == pytest.approx([3.5, 0.0], abs=0.01)
    assert d["limiting_s"] < 0.05
    assert d["redundancy"] == "tool" and d["hold_deg"] == [0.0]
    assert d["units"]["speed"] == "ft/s" and d["units"]["torque"] == "lb*ft"
    assert d["overshoot_4x"] <= 1 + 1e-9
    assert len(d["sizing"]["rms_torque"]) == 3


def test_text_summary(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--torque-max", "20")
    assert code == 0, err
    assert "V*        = 1.799" in out and "limited by T12" in out and "lap time" in out


def test_torque_max_from_design(capsys, tmp_path):
    text = Path(DESIGN).read_text().replace("cg = 0.86 ", "torque_max = 20.0\ncg = 0.86 ")
    text = text.replace("cg = 0.76", "torque_max = 20.0\ncg = 0.76")
    text = text.replace("cg = 0.604", "torque_max = 20.0\ncg = 0.604")
    design = tmp_path / "d.toml"
    design.write_text(text)
    code, out, err = run(capsys, str(design), "--path", ELLIPSE, "--json")
    assert code == 0, err
    assert json.loads(out)["v_max"] == pytest.approx(1.7996, rel=1e-3)


def test_missing_torque_max_exits_2(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE)
    assert code == 2 and out == "" and "--torque-max" in err


@pytest.mark.parametrize("bad", [["--torque-max", "x"], ["--torque-max", "1,2"],
                                 ["--torque-max", "20,-1,20"],
                                 ["--torque-max", "20", "--hold-deg", "a"],
                                 ["--torque-max", "20", "--samples", "1"]])
def test_bad_input_exits_2(capsys, bad):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, *bad)
    assert code == 2 and out == "" and "error" in err


def test_missing_path_file_exits_2(capsys, tmp_path):
    code, _, err = run(capsys, DESIGN, "--path", str(tmp_path / "nope.toml"), "--torque-max", "20")
    assert code == 2 and "nope.toml" in err


def test_unreachable_path_exits_1(capsys, tmp_path):
    path = tmp_path / "far.toml"
    path.write_text('type = "line"\nstart = [2.0, 0.0]\nend = [4.0, 0.0]\n')
    code, out, err = run(capsys, DESIGN, "--path", str(path), "--torque-max", "20")
    assert code == 1 and out == ""
    assert "unreachable at s = " in err and "point (" in err


def test_optimal_redundancy_from_the_cli(capsys):
    # --redundancy optimal: the tool angle varies along the lap (robopt.redundancy).
    # Issue figure: about 11.9 ft/s (6.6x the held tool's 1.7996) with a full turn;
    # this coarse run (2 harmonics) must at least beat the held tool by 3x, and the
    # bound must hold where it is re-checked (peak |T|/Tmax <= 1 to 1e-6).
    import json
    from robopt.cli import main
    assert main(["maxspeed", DESIGN, "--path", ELLIPSE, "--torque-max", "20", "--redundancy", "optimal",
                 "--terms", "2", "--optimiser", "fourier", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("v_max", "limiting_motor", "lap_time", "peak_torque"):
        assert key in data
    assert data["v_max"] > 3 * 1.7996 and data["peak_ratio"] <= 1 + 1e-6
    assert data["turns"] == [1.0]
    assert data["lap_time"] == pytest.approx(data["path_length"] / data["v_max"])


def test_optimal_redundancy_open_lap_reaches_the_issue_figure(capsys):
    # Issue figure: "about 4.2 ft/s if it may not [turn]" — reached for one open lap
    # (end pose and rates free); "about" taken as 1 %.
    import json
    from robopt.cli import main
    assert main(["maxspeed", DESIGN, "--path", ELLIPSE, "--torque-max", "20", "--redundancy", "optimal",
                 "--lap", "open", "--no-full-turn", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["lap"] == "open" and data["v_max"] >= 4.2 * 0.99 and data["peak_ratio"] <= 1 + 1e-6
