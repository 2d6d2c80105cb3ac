"""``robopt plan`` through robopt.cli.main, with the subcommand registered here.

Reference: the issue's figure — fig. 19 arm (examples/thesis-1984.toml) on the
thesis ellipse (examples/paths/ellipse.toml), tool angle held at 0°,
|T| <= 20 lb·ft: time-optimal rest-to-rest lap 1.667 s (toppra, 1,000 grid
points), torque overshoot <= 0.5 %.  Constant speed V at the design's start
follows robopt.planning.timed_motion; an unreachable path exits 1, bad input 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import robopt.cli as cli

ROOT = Path(__file__).resolve().parents[1]
DESIGN = str(ROOT / "examples" / "thesis-1984.toml")
ELLIPSE = str(ROOT / "examples" / "paths" / "ellipse.toml")


@pytest.fixture(autouse=True)
def register_plan(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["plan"])


def run(capsys, *argv):
    code = cli.main(["plan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_time_optimal_json(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max",
                         "20,20,20", "--redundancy", "tool", "--hold-deg", "0", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["lap_time"] == pytest.approx(1.667, rel=5e-3)
    assert d["overshoot"] <= 0.005 and d["within_bounds"] is True
    N = len(d["t"])
    assert N == 1000 and d["samples"] == N
    for key, shape in (("theta_deg", (N, 3)), ("omega", (N, 3)), ("alpha", (N, 3)),
                       ("torque", (N, 3)), ("ee", (N, 2)), ("pin_force", (N, 3, 2))):
        assert np.shape(d[key]) == shape, key
    assert d["t"][0] == 0 and d["t"][-1] == pytest.approx(d["lap_time"])
    assert d["omega"][0] == [0, 0, 0] and d["omega"][-1] == [0, 0, 0]
    assert d["ee"][0] == pytest.approx([3.5, 0.0], abs=1e-9)
    assert max(d["sizing"]["peak_torque"]) <= 20 * 1.005
    assert d["sizing"]["motor"] == ["T12", "T23", "T34"]
    assert "TOPP-RA" in d["method"]
    assert d["units"]["torque"] == "lb*ft" and d["units"]["angle"] == "deg"


def test_speed_with_ramps_json(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--speed", "1.5", "--ramp", "0.5",
                         "--hold-deg", "0", "--samples", "401", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert len(d["t"]) == 401
    assert d["sdot"][0] == 0 and d["sdot"][-1] == 0 and max(d["sdot"]) == pytest.approx(1.5)
    # 2 ramps of 0.5 ft at mean speed V/2, the rest at V.
    assert d["lap_time"] == pytest.approx((d["path_length"] - 1.0) / 1.5 + 2 * 2 * 0.5 / 1.5)
    assert d["overshoot"] is None and d["torque_max"] is None


def test_speed_over_bounds_exits_1(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--speed", "2.5", "--torque-max", "20",
                         "--hold-deg", "0")
    assert code == 1 and "exceeds the torque bounds" in err
    assert "lap time" in out


def test_text_summary(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                         "--hold-deg", "0", "--samples", "300")
    assert code == 0, err
    assert "lap time  = 1.6" in out and "T12" in out and "peak pin" in out


def test_min_time_free_json(capsys):
    # Issue figure: free-redundancy minimum time from rest about 0.378 s (fig. 19 arm,
    # thesis ellipse, |T| <= 20 lb*ft) with the torques bounded at the nodes.  The command
    # prints the verified figure: on a coarse 41-node grid the node-bounded motion exceeds
    # the bounds between the nodes by ~30 %, so the bounds are tightened until the whole
    # motion holds them (peak_ratio <= 1.005) and the lap is longer (measured 0.422 s).
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--min-time-free", "--torque-max", "20",
                         "--samples", "41", "--json")
    assert code == 0, err
    data = json.loads(out)
    for key in ("t", "theta_deg", "omega", "alpha", "torque", "ee", "lap_time", "sizing"):
        assert key in data
    assert data["lap_time"] > 0.378 * 0.98 and data["converged"]
    assert data["peak_ratio"] <= 1.005 and data["bounds_scale"] < 1.0
    assert max(data["peak_torque"]) <= 20.0 * (1 + 1e-6)
    assert data["path_error_max"] < 1e-6
    assert all(g["lap_time"] is None or g["lap_time"] > 0 for g in data["guesses"])


def test_band_needs_min_time_free(capsys):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                         "--band", "0.03")
    assert code == 2 and "--band" in err


def test_unreachable_exits_1(capsys, tmp_path):
    far = tmp_path / "far.toml"
    far.write_text('type = "line"\nstart = [3.0, 0.0]\nend = [4.0, 0.0]\n')
    code, out, err = run(capsys, DESIGN, "--path", str(far), "--time-optimal", "--torque-max",
                         "20", "--hold-deg", "0")
    assert code == 1 and "unreachable" in err and out == ""


def test_moving_web_time_optimal_is_planned(capsys, tmp_path):
    """Issue #11: once refused ("needs the web at rest"), now solved on the moving web."""
    design = tmp_path / "d.toml"
    design.write_text(Path(DESIGN).read_text().replace("speed = 0.0", "speed = 0.5"))
    path = tmp_path / "p.toml"
    path.write_text('type = "line"\nframe = "web"\nstart = [3.0, -0.5]\nend = [2.2, -0.5]\n')
    code, out, err = run(capsys, str(design), "--path", str(path), "--time-optimal",
                         "--torque-max", "20", "--hold-deg", "0", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["web_speed"] == 0.5 and d["end"] == "web"
    rel = np.array(d["ee_rel"])  # on the drawn line y = −0.5 relative to the web
    assert np.abs(rel[:, 1] + 0.5).max() < 1e-9
    code, out, err = run(capsys, str(design), "--path", str(path), "--speed", "1", "--ramp",
                         "0.2", "--hold-deg", "0", "--json")
    assert code == 0, err
    assert json.loads(out)["web_speed"] == 0.5


@pytest.mark.parametrize("bad, option", [
    (["--speed", "0"], "--speed"), (["--speed", "x"], "--speed"),
    (["--speed", "1", "--ramp", "-1"], "--ramp"), (["--speed", "1", "--ramp", "9"], "--ramp"),
    (["--time-optimal", "--ramp", "0.1", "--torque-max", "20"], "--ramp"),
    (["--time-optimal"], "--torque-max"), (["--time-optimal", "--torque-max", "1,2"], "--torque-max"),
    (["--time-optimal", "--torque-max", "20,-1,20"], "--torque-max"),
    (["--speed", "1", "--hold-deg", "a"], "--hold-deg"),
    (["--speed", "1", "--samples", "1"], "--samples"),
])
def test_bad_input_exits_2(capsys, bad, option):
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, *bad)
    assert code == 2 and out == "" and option in err


def test_mode_required(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["plan", DESIGN, "--path", ELLIPSE])
    assert e.value.code == 2


def test_motor_check_names_the_failing_limit(capsys):
    # Time-optimal lap at 20 lb*ft: a 25 lb*ft motor has the peak torque (ratio 20/25 = 0.8,
    # closed form) but not the RMS of 8 lb*ft; a 100/100/100 motor passes everything.
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                         "--motor", "25,8,10", "--json")
    data = json.loads(out)
    t12 = data["motor_check"][0]
    assert code == 1 and "T12" in err and "continuous torque" in t12["failed"]
    assert t12["peak_ratio"] == pytest.approx(20 / 25, rel=1e-6) and "peak torque" not in t12["failed"]
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                         "--motor", "100,100,100", "--json")
    assert code == 0 and all(m["ok"] for m in json.loads(out)["motor_check"])
    code, out, err = run(capsys, DESIGN, "--path", ELLIPSE, "--time-optimal", "--torque-max", "20",
                         "--motor", "25,8")
    assert code == 2 and "--motor" in err


@pytest.mark.parametrize("spelling, branch", [("1", 1), ("down", 1), ("-1", -1), ("up", -1)])
def test_elbow_spelt_as_ik_spells_it(capsys, spelling, branch):
    """One spelling of --elbow across ik, plan and maxspeed (issue #10): 1|-1 or down|up."""
    code, out, err = run(capsys, DESIGN, "--path", str(ROOT / "examples" / "paths" / "ellipse.toml"), "--speed",
                         "1", "--elbow", spelling, "--samples", "21", "--json")
    assert code == 0, err
    assert json.loads(out)["elbow"] == branch


def test_elbow_bad_spelling_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        run(capsys, DESIGN, "--path", str(ROOT / "examples" / "paths" / "ellipse.toml"), "--speed", "1",
            "--elbow", "sideways")
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "down, up" in err and len(err.strip().splitlines()) == 1
