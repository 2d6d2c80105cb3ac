"""Move library (robopt.pickplace.library), the station with library moves, and the sweep.

Library moves are checked independently: torques by robopt.dynamics.inverse_dynamics on a
fine grid of the committed motion, the end states against the tracking states the station
joins them to.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import robopt.cli as cli
from robopt.dynamics import inverse_dynamics
from robopt.pickplace.library import ShapedMove
from robopt.pickplace.optimal import End, min_time
from robopt.pickplace.scenario import load_scenario
from robopt.pickplace.station import Station

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "examples" / "pickplace.toml")
GRID = dict(y_points=4, speed_fractions=(0.0, 1.0))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("moves")


@pytest.fixture(scope="module")
def lib_station(cache):
    sc = load_scenario(SCENARIO)
    return Station(sc, "library", cache_dir=cache, workers=2, **GRID)


def _check(model, mv, start, end):
    if isinstance(mv, ShapedMove):
        t, q, w, a = mv.fine()
    else:  # septic fallback
        t, q, w, a, _ = mv.grid(1025)
    tq = inverse_dynamics(model.arm, q, w, a)
    assert np.max(np.abs(tq) / model.torque_max) <= 1.0 + 1e-6
    # independent: the motion's own ends are the states it joins
    q0, w0, _, _ = mv.sample([0.0])
    q1, w1, _, _ = mv.sample([mv.T])
    assert np.allclose(q0[0], start.q, atol=1e-9) and np.allclose(w0[0], start.v, atol=1e-9)
    assert np.allclose(q1[0], end.q, atol=1e-9) and np.allclose(w1[0], end.v, atol=1e-9)


def test_library_station_catches_with_verified_moves(lib_station):
    st = lib_station
    res = st.run(150, 1, 0.2)
    assert res.rejects > 5 and res.caught + res.missed == res.rejects
    lib_moves = 0
    for c in res.catches:
        _check(st.empty, c.intercept, c.intercept.start, c.intercept.end)
        _check(st.loaded, c.carry, c.carry.start, c.carry.end)
        lib_moves += isinstance(c.intercept, ShapedMove) + isinstance(c.carry, ShapedMove)
        assert c.t_grasp - c.t_start == pytest.approx(c.intercept.T, abs=1e-9)
    assert lib_moves > len(res.catches)  # most moves come from the library
    # the library's minimum-time moves are faster than the septic ones on the same shift
    smooth = Station(st.sc).run(150, 1, 0.2)
    assert res.cycle_time_mean < smooth.cycle_time_mean


def test_library_cached_on_disk(lib_station, cache):
    files = sorted(Path(cache).glob("moves-*.npz"))
    assert len(files) == 3  # intercept from home, from the release, carry
    again = Station(lib_station.sc, "library", cache_dir=cache, workers=1, **GRID)
    assert np.array_equal(again.lib["carry"].T, lib_station.lib["carry"].T, equal_nan=True)
    # the key hashes the bounds: another torque bound names other files
    from robopt.pickplace.library import cache_key
    assert cache_key({"bounds": [20.0]}) != cache_key({"bounds": [22.0]})


def test_library_times_near_the_optimum(lib_station):
    """Between grid points the library's interpolated time is within 10 % of a direct
    minimum-time solve for the same ends (the optimum over moves of this kind)."""
    st = lib_station
    sc = st.sc
    fam = st.lib["carry"]
    from robopt.pickplace.moves import hold_toward, tracking_state
    for y in (np.mean(fam.ys[:2]), np.mean(fam.ys[1:3])):
        v = sc.speed
        p = sc.belt.point(y)
        g = tracking_state(sc.arm, p, sc.belt.velocity(v), hold_toward(p), sc.elbow)
        direct = min_time(st.loaded.arm, End.joint(g.q, g.v), End.joint(st.release_start.q,
                                                                        st.release_start.v),
                          st.loaded.torque_max, intervals=40)
        T_lib = fam.time(y, v)
        assert direct.T * 0.97 <= T_lib <= direct.T * 1.10


def test_sweep_table_and_heatmap(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["pickplace"])
    out_csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    code = cli.main(["pickplace", SCENARIO, "--products", "60", "--sweep",
                     "belt_speed=1:3:2,reject_probability=0.1:0.3:2", "--out", str(out_csv),
                     "--heatmap", str(png), "--json"])
    o = json.loads(capsys.readouterr().out)
    assert code == 0
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 4 == len(o["rows"])
    for r, j in zip(rows, o["rows"]):
        assert float(r["missed_percent"]) == pytest.approx(100 * j["missed"] / j["rejects"])
        assert float(r["caught_per_hour"]) == pytest.approx(3600 * j["caught"] / j["duration"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from robopt.report.heatmap import sweep_grid
    vs, ps, M, C = sweep_grid(o["rows"])
    assert vs.tolist() == [1.0, 3.0] and ps.tolist() == [0.1, 0.3]
    code = cli.main(["pickplace", SCENARIO, "--sweep", "belt_speed=1:x:2"])
    err = capsys.readouterr().err
    assert code == 2 and "--sweep" in err


def test_cli_library_moves(capsys, monkeypatch, lib_station, cache):
    """A real CLI run with library moves (the cache built above is reused: same key)."""
    monkeypatch.setattr(cli, "COMMANDS", ["pickplace"])
    before = sorted(Path(cache).glob("moves-*.npz"))
    code = cli.main(["pickplace", SCENARIO, "--moves", "library", "--cache-dir", str(cache),
                     "--library-grid", "4,2", "--products", "80", "--search-products", "0",
                     "--json"])
    o = json.loads(capsys.readouterr().out)
    assert sorted(Path(cache).glob("moves-*.npz")) == before
    assert o["moves"] == "library" and o["caught"] + o["missed"] == o["rejects"]
    assert o["plan_time_median"] <= o["plan_time_max"]
    assert sum(o["phase_share"].values()) == pytest.approx(1.0)
    ref = lib_station.run(80, o["seed"], None, None, keep=False)
    assert (o["caught"], o["missed"]) == (ref.caught, ref.missed)
    assert o["cycle_time_mean"] == pytest.approx(ref.cycle_time_mean, rel=1e-12)
    code = cli.main(["pickplace", SCENARIO, "--moves", "library", "--library-grid", "1,9"])
    assert code == 2 and "--library-grid" in capsys.readouterr().err
