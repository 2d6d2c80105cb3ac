"""Issue #10, deliver 5: a pick & place shift never aborts; real CLI runs.

At belt speeds >= 2.9 ft/s the station used to stop with `move: no duration up to
60 s meets the torque bounds` and no statistics.  Now a move that cannot be planned
is a missed reject with its reason, and the sustained reject rate is printed to the
resolution of its bisection.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import robopt.cli as cli
import robopt.pickplace.station as station_mod
from robopt.errors import InfeasibleError
from robopt.pickplace.scenario import load_scenario
from robopt.pickplace.station import Station

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "examples" / "pickplace.toml")


@pytest.fixture(autouse=True)
def register(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["pickplace"])


def run(capsys, *argv):
    code = cli.main(["pickplace", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _fast_scenario(tmp_path, speed):
    text = (ROOT / "examples" / "pickplace.toml").read_text()
    text = text.replace('design = "pickplace-arm.toml"',
                        f'design = "{(ROOT / "examples" / "pickplace-arm.toml").as_posix()}"')
    text = re.sub(r"^speed = 1\.0 ", f"speed = {speed} ", text, flags=re.M)
    p = tmp_path / "fast.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("speed", [2.9, 3.5])
def test_fast_belt_shift_gives_statistics(capsys, tmp_path, speed):
    code, out, err = run(capsys, _fast_scenario(tmp_path, speed), "--products", "120", "--json",
                         "--search-products", "40")
    assert code in (0, 1), err
    assert "Traceback" not in err
    o = json.loads(out)
    assert o["products"] == 120
    assert o["caught"] + o["missed"] == o["rejects"]
    assert sum(o["missed_reasons"].values()) == o["missed"]
    assert len(o["missed_list"]) == o["missed"] and all(m["reason"] for m in o["missed_list"])
    shares = o["phase_share"]
    assert set(shares) == {"intercept", "grasp", "carry", "release", "return", "idle"}
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-9)
    assert all(v >= 0 for v in shares.values())


def test_belt_speed_option_matches_scenario_file(capsys, tmp_path):
    """--belt-speed V gives the same shift as a scenario file with belt.speed = V and
    stream.rate scaled with it (the product spacing in ft kept)."""
    a = run(capsys, SCENARIO, "--belt-speed", "2", "--products", "80", "--json",
            "--search-products", "0")
    text = Path(_fast_scenario(tmp_path, 2.0)).read_text().replace("rate = 2.0 ", "rate = 4.0 ")
    (tmp_path / "f2.toml").write_text(text)
    b = run(capsys, str(tmp_path / "f2.toml"), "--products", "80", "--json",
            "--search-products", "0")
    oa, ob = json.loads(a[1]), json.loads(b[1])
    for k in ("rejects", "caught", "missed", "duration", "cycle_time_mean"):
        assert oa[k] == ob[k]
    code, out, err = run(capsys, SCENARIO, "--belt-speed", "-1")
    assert code == 2 and "--belt-speed" in err


def test_carry_that_cannot_be_planned_is_a_missed_reject(monkeypatch):
    """A carry move that cannot be planned: the reject is missed with the reason."""
    sc = load_scenario(SCENARIO)
    st = Station(sc)
    real = station_mod.min_time_move

    def failing(model, start, end, **kw):
        if model is st.loaded:
            raise InfeasibleError("move: no duration up to 60 s meets the torque bounds")
        return real(model, start, end, **kw)
    monkeypatch.setattr(station_mod, "min_time_move", failing)
    res = st.run(60, 1, 0.2, keep=False)
    assert res.rejects > 0 and res.caught == 0 and res.missed == res.rejects
    assert list(res.missed_reasons) == ["carry not planned (move: no duration up to 60 s meets "
                                        "the torque bounds)"]


def test_sustained_rate_printed_to_its_resolution(capsys):
    code, out, err = run(capsys, SCENARIO, "--products", "60", "--search-products", "60")
    line = next(ln for ln in out.splitlines() if ln.startswith("highest reject rate"))
    # the bisection runs 7 steps: resolution 1/128 in p, printed with 3 decimals, no more
    m = re.search(r"p = (\d\.\d+);", line)
    assert m and len(m.group(1).split(".")[1]) == 3
    assert "resolution 0.008 in p" in line
    code, out, err = run(capsys, SCENARIO, "--products", "60", "--search-products", "60", "--json")
    o = json.loads(out)
    assert o["max_sustained_reject_probability_resolution"] == 1 / 128
    assert o["max_sustained_reject_probability"] * 128 == int(o["max_sustained_reject_probability"] * 128)
