"""Station simulation invariants (robopt.pickplace.station) and the scenario loader."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.pickplace.moves import FINE, LIMIT, ee_velocity, tracking_states
from robopt.pickplace.scenario import load_scenario, scenario_from_dict
from robopt.pickplace.station import Station, max_sustained_reject_rate

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "pickplace.toml"


@pytest.fixture(scope="module")
def sc():
    return load_scenario(SCENARIO)


@pytest.fixture(scope="module")
def station(sc):
    return Station(sc)


@pytest.fixture(scope="module")
def busy_run(station):
    # many rejects: the belt policy has to slow belt 1
    return station.run(150, 7, 0.35, "slow")


def bin_scenario():
    data = tomllib.loads(SCENARIO.read_text())
    del data["conveyor2"]
    data["bin"] = {"position": [1.9, 1.7]}
    return scenario_from_dict(data, "bin.toml", base=SCENARIO.parent)


def test_every_reject_caught_or_missed_once(station):
    for policy in ("slow", "none"):
        r = station.run(150, 7, 0.35, policy)
        caught = [c.index for c in r.catches]
        missed = [k for k, _ in r.missed_list]
        assert len(set(caught)) == len(caught) and not set(caught) & set(missed)
        assert r.caught + r.missed == r.rejects
        assert sum(r.missed_reasons.values()) == r.missed
        assert sorted(caught + missed) == sorted(np.flatnonzero(station.stream(150, 7, 0.35)[1]))
    assert station.run(150, 7, 0.35, "none").missed > 0


def test_slow_policy_catches_all_and_costs_throughput(busy_run):
    r = busy_run
    assert r.missed == 0 and r.rejects > 30
    assert r.belt_slowdown_time > 0 and 0 < r.throughput_loss < 1
    assert 0 < r.utilisation <= 1


def test_belt_speed_never_negative(busy_run, sc):
    speeds = [v for _, _, v in busy_run.belt.segments]
    assert min(speeds) >= 0 and max(speeds) <= sc.speed
    times = [t for t, _, _ in busy_run.belt.segments]
    assert times == sorted(times)


def _check_catch(c, sc, station):
    bl = sc.belt
    # velocity matching at the grasp (item) and at the release (conveyor 2 or bin)
    mv = c.intercept
    np.testing.assert_allclose(ee_velocity(sc.arm, mv.end.q, mv.end.v), bl.velocity(c.speed),
                               atol=1e-9)
    cm = c.carry
    np.testing.assert_allclose(ee_velocity(sc.arm, cm.end.q, cm.end.v), sc.place_velocity,
                               atol=1e-9)
    np.testing.assert_allclose(ee_velocity(sc.arm, cm.start.q, cm.start.v), bl.velocity(c.speed),
                               atol=1e-9)
    # the end effector is on the item at the grasp
    p = sc.arm.lengths @ np.stack([np.cos(mv.end.q), np.sin(mv.end.q)], axis=1)
    np.testing.assert_allclose(p, bl.point(c.grasp_y), atol=1e-9)
    # torque bounds on the fine grid (moves: empty / loaded model) and over the grasp dwell
    for model, m in ((station.empty, mv), (station.loaded, cm)):
        assert model.ratio(m.start, m.end, m.T, 8 * (FINE - 1) + 1) <= 1.0
    ts = np.linspace(0, sc.grasp_dwell, 101)
    pts = bl.point(c.grasp_y) + ts[:, None] * bl.velocity(c.speed)
    q, w, a, j = tracking_states(station.loaded.arm, pts, bl.velocity(c.speed), c.held, sc.elbow)
    from robopt.dynamics import inverse_dynamics
    T = inverse_dynamics(station.loaded.arm, q, w, a)
    assert np.max(np.abs(T) / sc.torque_max) <= 1
    # no jerk jump at the joins: move ends equal the dwell's state to third order
    for st_move, (qq, ww, aa, jj) in ((mv.end, (q[0], w[0], a[0], j[0])),
                                      (cm.start, (q[-1], w[-1], a[-1], j[-1]))):
        np.testing.assert_allclose(st_move.q, qq, atol=1e-9)
        np.testing.assert_allclose(st_move.v, ww, atol=1e-9)
        np.testing.assert_allclose(st_move.a, aa, atol=1e-8)
        np.testing.assert_allclose(st_move.j, jj, atol=1e-7)
    _, _, _, _, jerk = mv.grid(3)
    np.testing.assert_allclose(jerk[-1], j[0], atol=1e-7)


def test_planned_moves_respect_bounds_and_match(busy_run, sc, station):
    assert busy_run.catches
    for c in busy_run.catches[:25]:
        _check_catch(c, sc, station)
    assert max(station.empty.ratio(c.intercept.start, c.intercept.end, c.intercept.T, FINE)
               for c in busy_run.catches) == pytest.approx(LIMIT, abs=1e-9)


def test_bin_release_at_rest():
    sc = bin_scenario()
    st = Station(sc)
    r = st.run(60, 2, 0.3)
    assert r.caught + r.missed == r.rejects and r.caught > 0
    for c in r.catches[:5]:
        assert c.carry.end.at_rest
        _check_catch(c, sc, st)


def test_deterministic_for_a_seed(station):
    a = station.run(120, 11, 0.2).summary()
    b = station.run(120, 11, 0.2).summary()
    for k in ("plan_time_mean", "plan_time_max", "plan_time_median"):  # wall clock
        a.pop(k), b.pop(k)
    assert a == b
    c = station.run(120, 12, 0.2).summary()
    assert c["rejects"] != a["rejects"] or c["cycle_time_mean"] != a["cycle_time_mean"]


def test_max_sustained_reject_rate(sc, station):
    s = max_sustained_reject_rate(sc, 80, seed=1, steps=5, station=station)
    assert 0 <= s["probability"] < 1
    assert station.run(80, 1, s["probability"], "none", keep=False).missed == 0
    assert s["rate"] == pytest.approx(s["probability"] * sc.rate)


@pytest.mark.parametrize("section,key,value,allowed", [
    ("belt", "speed", -1.0, "> 0"),
    ("belt", "policy", "fast", "slow"),
    ("stream", "jitter", 2.0, "<= 0.99"),
    ("conveyor2", "position", [9.0, 9.0], "reachable"),
    ("arm", "torque_max", [1.0, 2.0], "3 numbers"),
])
def test_bad_scenario_fields(section, key, value, allowed):
    data = tomllib.loads(SCENARIO.read_text())
    data[section][key] = value
    with pytest.raises(InputError) as e:
        scenario_from_dict(data, "s.toml", base=SCENARIO.parent)
    assert e.value.field.startswith(f"{section}.{key}") and allowed in e.value.allowed
    assert e.value.source == "s.toml"
