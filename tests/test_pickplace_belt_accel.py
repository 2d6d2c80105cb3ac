"""Belt 1 speed changes at a bounded acceleration (issue #13, deliver 4)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import robopt.cli as cli
from robopt.pickplace.scenario import load_scenario
from robopt.pickplace.station import RampBelt, Station

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "examples" / "pickplace.toml")


def test_ramp_belt_closed_form():
    """From 1.0 to 0.5 ft/s at 2 ft/s² from t = 1 s: the ramp lasts 0.25 s and covers
    (1.0 + 0.5) / 2 × 0.25 ft (trapezoid); then 0.5 ft/s."""
    b = RampBelt(1.0, 2.0)
    b.set(1.0, 0.5)
    assert b.settled(1.0) == pytest.approx(1.25)
    assert b.S(1.25) == pytest.approx(1.0 + 0.1875)
    assert b.S(2.0) == pytest.approx(1.1875 + 0.5 * 0.75)
    assert b.V(1.125) == pytest.approx(0.75)
    # the constant-speed motion used for planning coincides with the belt after the ramp
    assert b.planning_S(1.0) + 0.5 * (3.0 - 1.0) == pytest.approx(b.S(3.0))
    for S in (0.3, 1.05, 1.2, 2.0):
        assert b.S(b.t_of(S)) == pytest.approx(S, abs=1e-12)
    # slowed below 1.0 ft/s from t = 1 on: 1.5 s of the first 2.5 s
    assert b.slow_time(1.0, 2.5) == pytest.approx(1.5)
    # a change during a ramp starts a new ramp from the current speed
    b.set(1.1, 1.0)
    assert b.V(1.1) == pytest.approx(0.8)
    assert b.settled(1.1) == pytest.approx(1.2)
    # speed never exceeds the acceleration limit: finite differences of S
    t = np.linspace(0.0, 3.0, 3001)
    V = np.array([b.V(x) for x in t])
    assert np.max(np.abs(np.diff(V)) / np.diff(t)) <= 2.0 + 1e-9


def test_station_with_belt_acceleration_grasps_at_constant_speed(tmp_path):
    sc = load_scenario(SCENARIO).with_(belt_acceleration=1.0, speed=1.5, rate=3.0)
    st = Station(sc)
    res = st.run(300, 2, 0.2)
    belt = res.belt
    assert isinstance(belt, RampBelt)
    assert any(a != 0 for *_, a in belt.pieces)  # the belt did ramp
    S_all, _ = st.stream(300, 2, 0.2)
    d = sc.belt.direction
    for c in res.catches:
        # constant belt speed over the whole grasp dwell, equal to the planned one
        for x in np.linspace(c.t_grasp, c.t_grasp + sc.grasp_dwell, 5):
            assert belt.V(x) == pytest.approx(c.speed, abs=1e-9)
        # the gripper meets the item where it really is on the ramped belt
        y_item = sc.detect_y + d * (belt.S(c.t_grasp) - S_all[c.index])
        assert c.grasp_y == pytest.approx(y_item, abs=1e-9)


def test_cli_belt_accel(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["pickplace"])
    code = cli.main(["pickplace", SCENARIO, "--belt-accel", "0.5", "--products", "200",
                     "--search-products", "0", "--json"])
    o = json.loads(capsys.readouterr().out)
    assert o["belt_acceleration"] == 0.5 and o["caught"] + o["missed"] == o["rejects"]
    code = cli.main(["pickplace", SCENARIO, "--belt-accel", "0"])
    assert code == 2 and "--belt-accel" in capsys.readouterr().err


def test_septic_moves_respect_motor_speed_limits():
    """With a speed_max on every motor the committed septic moves stay within it (checked
    independently on a fine grid); moves that would break it are missed with the reason."""
    from robopt.model import Link
    sc0 = load_scenario(SCENARIO)
    free = Station(sc0).run(150, 1, 0.2)
    peak = 0.0
    for c in free.catches:
        for mv in (c.intercept, c.carry):
            _, q, w, *_ = mv.grid(1025)
            peak = max(peak, float(np.max(np.abs(np.diff(np.hstack([np.zeros((w.shape[0], 1)), w]), axis=1)))))
    st0 = Station(sc0)
    dwell = max(float(np.max(np.abs(np.diff(np.concatenate([[0.0], x.v]))))) for x in
                (st0.release_start, st0.release_end))
    _, _, w_ret, *_ = st0.ret.grid(2049)
    ret = float(np.max(np.abs(np.diff(np.hstack([np.zeros((w_ret.shape[0], 1)), w_ret]), axis=1))))
    # binding for some intercepts and carries of the free station, not for the return home
    cap = max(0.7 * peak, 1.05 * dwell, 1.01 * ret)
    assert cap < peak
    links = tuple(Link(**{**lk.__dict__, "speed_max": cap}) for lk in sc0.arm.links)
    sc = sc0.with_(arm=sc0.arm.with_(links=links))
    res = Station(sc).run(150, 1, 0.2)
    assert res.caught + res.missed == res.rejects
    for c in res.catches:
        for mv in (c.intercept, c.carry):
            _, q, w, *_ = mv.grid(2049)
            rel = np.diff(np.hstack([np.zeros((w.shape[0], 1)), w]), axis=1)
            assert np.max(np.abs(rel)) <= cap * (1 + 1e-6)
    assert res.missed > free.missed
    assert any("speed_max" in r for r in res.missed_reasons)
