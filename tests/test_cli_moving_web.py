"""The CLI on the moving web (issue #11): plan --time-optimal / --min-time-free with
--start/--end, maxspeed's window — from real runs of `robopt`, checked against the
library and independently (tip relative to the web on the seam)."""

import json
import re

import numpy as np
import pytest

from robopt.cli import main
from robopt.kinematics import end_effector
from robopt.model import thesis_arm

DESIGN = "examples/thesis-1984.toml"
SEAM = """name = "seam on the web"
type = "ellipse"
center = [2.5, 0.0]
axes = [0.85, 0.7]
frame = "web"
"""


@pytest.fixture
def files(tmp_path):
    def make(web):
        text = open(DESIGN).read()
        d = tmp_path / f"arm-web-{web}.toml"
        d.write_text(re.sub(r"(?m)^speed = 0\.0", f"speed = {web}", text))
        p = tmp_path / "seam.toml"
        p.write_text(SEAM)
        return str(d), str(p)
    return make


def _json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_time_optimal_on_the_moving_web(files, capsys):
    design, path = files(0.3)
    code, d = _json(capsys, ["plan", design, "--path", path, "--time-optimal",
                             "--torque-max", "20,20,20", "--samples", "81", "--json"])
    assert code == 0
    assert d["web_speed"] == 0.3 and d["start"] == "web" and d["end"] == "web"
    t = np.array(d["t"])
    theta = np.radians(np.array(d["theta_deg"]))
    tip = end_effector(thesis_arm(), theta)
    rel = tip - np.stack([np.zeros_like(t), 0.3 * t], axis=1)
    np.testing.assert_allclose(np.array(d["ee_rel"]), rel, atol=1e-9)
    f = ((rel[:, 0] - 2.5) / 0.85) ** 2 + (rel[:, 1] / 0.7) ** 2
    assert np.abs(f - 1).max() < 1e-9
    assert d["lap_time"] == pytest.approx(t[-1])
    peak = np.abs(np.array(d["torque"])).max(axis=0)
    assert peak.max() <= 20 * 1.005
    np.testing.assert_allclose(d["sizing"]["peak_torque"], peak, rtol=1e-12)


def test_time_optimal_free_end_faster(files, capsys):
    design, path = files(0.3)
    _, web = _json(capsys, ["plan", design, "--path", path, "--time-optimal", "--torque-max",
                            "20", "--samples", "81", "--json"])
    _, free = _json(capsys, ["plan", design, "--path", path, "--time-optimal", "--torque-max",
                             "20", "--samples", "81", "--end", "free", "--json"])
    assert free["lap_time"] < web["lap_time"]


def test_rest_start_refused_with_the_reason(files, capsys):
    design, path = files(0.3)
    code = main(["plan", design, "--path", path, "--time-optimal", "--torque-max", "20",
                 "--start", "rest"])
    err = capsys.readouterr().err
    assert code == 1 and "against the web" in err and "Traceback" not in err


def test_min_time_free_on_the_moving_web(files, capsys):
    design, path = files(0.5)
    code, d = _json(capsys, ["plan", design, "--path", path, "--min-time-free",
                             "--torque-max", "20", "--samples", "61", "--json"])
    assert code == 0 and d["web_speed"] == 0.5 and d["start"] == "web"
    rel = np.array(d["ee_rel"])
    f = ((rel[:, 0] - 2.5) / 0.85) ** 2 + (rel[:, 1] / 0.7) ** 2
    assert np.abs(f - 1).max() < 1e-8
    assert np.abs(np.array(d["torque"])).max() <= 20 * 1.005


def test_maxspeed_window_json(files, capsys):
    design, path = files(0.2)
    code, d = _json(capsys, ["maxspeed", design, "--path", path, "--torque-max", "20",
                             "--json"])
    assert code == 0
    lo, hi = d["window"]
    assert lo < hi == d["v_max"]
    assert d["window_limits"]["high"]["kind"] == "torque"


def test_maxspeed_empty_window_json(files, capsys, tmp_path):
    design, _ = files(0.2)
    thesis = tmp_path / "thesis-web.toml"
    thesis.write_text(SEAM.replace("2.5, 0.0", "2.65, 0.0"))
    code, d = _json(capsys, ["maxspeed", design, "--path", str(thesis), "--torque-max", "20",
                             "--json"])
    assert code == 1
    assert d["window"] is None and d["v_max"] is None
    assert d["window_limits"]["low"]["kind"] == "reach"
    assert "e-18" not in d["message"]


@pytest.mark.parametrize("argv", [["--speed", "1", "--end", "web"],
                                  ["--time-optimal", "--end", "sideways"]])
def test_start_end_refusals(files, capsys, argv):
    design, path = files(0.3)
    try:
        code = main(["plan", design, "--path", path, "--torque-max", "20", *argv])
    except SystemExit as exc:  # argparse's refusal (one line, exit 2)
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
