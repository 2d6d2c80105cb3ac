"""Every reported figure is the verified one (issue #10, deliverable 1 and acceptance).

Cases: a rounded-rectangle seam — straight sides joined by quarter circles
(r = 0.15 ft, curvature jumps 0 → 6.67 1/ft at the 8 joins) — both as an exact
test composite (tests/linearc.py) and as SVG path data through the CLI; the
fig. 19 arm (examples/thesis-1984.toml), |T| ≤ 20 lb·ft, tool held at 0°.

References (independent of the solvers' grids):
* a dense re-evaluation of the motion at the reported V* on 200,001 points plus
  both sides of every join (robopt.planning.timed_motion, exact IK and inverse
  dynamics) — the bound must hold within the 0.5 % tolerance of the issue;
* for the time-optimal profile, the exact torques T = a s̈ + b ṡ² + c on 40,001
  points evaluated from the returned profile (TimeOptimal.at_s), both sides of
  every grid point.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import robopt.cli as cli
import robopt.planning as pl
from robopt.errors import InfeasibleError
from robopt.model import load_arm
from robopt.paths import ArcLengthTable, Ellipse, load_path
from robopt.planning import check_grid, max_speed, path_breaks, path_torques, timed_motion
from robopt.timeopt import path_coefficients, time_optimal

from linearc import RoundedRect

ROOT = Path(__file__).resolve().parents[1]
DESIGN = str(ROOT / "examples" / "thesis-1984.toml")
SEAM_D = ("M 1.75 -0.6 L 2.35 -0.6 A 0.15 0.15 0 0 1 2.5 -0.45 L 2.5 0.05 "
          "A 0.15 0.15 0 0 1 2.35 0.2 L 1.75 0.2 A 0.15 0.15 0 0 1 1.6 0.05 "
          "L 1.6 -0.45 A 0.15 0.15 0 0 1 1.75 -0.6 Z")
TOL = 0.005  # issue #10: a verified figure exceeds its bound by at most 0.5 %


def _seam(frame="absolute"):
    return RoundedRect((2.05, -0.2), 0.9, 0.8, 0.15, frame=frame)


@pytest.fixture
def web_arm():
    return load_arm(DESIGN).with_(web_speed=0.5)


@pytest.fixture
def files(tmp_path):
    design = tmp_path / "web05.toml"
    design.write_text(Path(DESIGN).read_text().replace("speed = 0.0", "speed = 0.5"))
    out = {"design": str(design)}
    for frame in ("web", "absolute"):
        p = tmp_path / f"seam-{frame}.toml"
        p.write_text(f'type = "svg"\nname = "seam"\nframe = "{frame}"\nd = "{SEAM_D}"\n')
        out[frame] = str(p)
    return out


def _dense_ratio(arm, table, V, elbow, tb=20.0, M=200_001):
    m = timed_motion(arm, table, V, s=check_grid(table, M), elbow=elbow)
    return float((np.abs(path_torques(arm, m)) / tb).max())


def test_check_grid_holds_both_sides_of_every_join():
    t = ArcLengthTable(_seam())
    bs = path_breaks(t)
    assert bs.size == 7  # the 8th join is the start/end: s = 0 (line) and s = S (arc)
    g = check_grid(t, 101)
    d = pl.BREAK_SIDE * t.total
    for b in bs:
        assert np.any(np.isclose(g, b - d, rtol=0, atol=1e-15))
        assert np.any(np.isclose(g, b + d, rtol=0, atol=1e-15))
    # the two sides of a line-arc join see different curvature (0 and 1/r)
    k = t.curvature_at_s(np.r_[bs[0] - d, bs[0] + d])
    assert abs(k[0]) < 1e-6 and k[1] == pytest.approx(1 / 0.15, rel=1e-6)
    assert np.all(np.diff(g) > 0) and g[0] == 0 and g[-1] == t.total


@pytest.mark.parametrize("samples", [11, 1001])
def test_maxspeed_on_the_moving_web_is_verified(web_arm, samples):
    t = ArcLengthTable(_seam("web"))
    r = max_speed(web_arm, t, torque_max=20.0, samples=samples)
    assert r.method == "bisection" and r.converged
    assert r.peak_ratio <= 1 + TOL
    # independently, on a far denser grid the bound holds at the reported V*
    assert _dense_ratio(web_arm, t, r.v_max, r.motion.ik.elbow, M=50_001) <= 1 + TOL
    # and V* is not needlessly low: 0.5 % faster breaks it
    assert _dense_ratio(web_arm, t, r.v_max * 1.005, r.motion.ik.elbow, M=20_001) > 1.0
    # the printed figures are the verified motion's
    T = path_torques(web_arm, r.motion)
    assert np.array_equal(np.abs(T).max(axis=0), r.peak_torque)
    assert r.sizing["peak_torque"] == r.peak_torque.tolist()
    assert r.peak_ratio == pytest.approx(np.abs(T).max() / 20.0, rel=1e-14)
    assert r.motion.s.size == r.check_samples >= 4001


def test_maxspeed_refines_when_the_solver_grid_misses_a_peak():
    # a small ellipse on a web at 0.3 ft/s with only 5 samples: the bisection's grid
    # misses the peak; the fine check catches it, the speed is solved again there
    arm = load_arm(DESIGN).with_(web_speed=0.3)
    path = Ellipse((2.3, 0.0), (0.5, 0.4), frame="web")
    r = max_speed(arm, path, torque_max=20.0, samples=5)
    assert r.refinements >= 1 and r.peak_ratio <= 1 + TOL
    t = ArcLengthTable(path)
    assert _dense_ratio(arm, t, r.v_max, r.motion.ik.elbow, M=40_001) <= 1 + TOL
    r2 = max_speed(arm, path, torque_max=20.0, samples=2001)
    assert r.v_max == pytest.approx(r2.v_max, rel=TOL)
    assert "refinement" in r.message


def test_maxspeed_not_verified_raises(monkeypatch):
    arm = load_arm(DESIGN).with_(web_speed=0.3)
    path = Ellipse((2.3, 0.0), (0.5, 0.4), frame="web")
    monkeypatch.setattr(pl, "MIN_CHECK_SAMPLES", 17)
    monkeypatch.setattr(pl, "MAX_CHECK_SAMPLES", 17)
    with pytest.raises(InfeasibleError, match="not verified"):
        max_speed(arm, path, torque_max=20.0, samples=3)


def test_time_optimal_on_a_line_and_arc_path_converges_and_is_verified():
    arm = load_arm(DESIGN)
    t = ArcLengthTable(_seam())
    laps = {}
    for g in (1000, 4000):
        r = time_optimal(arm, t, torque_max=20.0, grid=g)
        assert r.converged and r.peak_ratio <= 1 + TOL
        laps[g] = r.lap_time
        # the sizing peak is the fine check's peak; both sides of every grid point
        assert r.sizing["peak_torque"] == pytest.approx(r.peak_torque.tolist(), rel=1e-12)
        assert np.max(r.peak_torque / 20.0) == pytest.approx(r.peak_ratio, rel=1e-12)
        # the joins are grid points (a switch of the profile may sit there)
        for b in path_breaks(t):
            assert np.min(np.abs(r.s - b)) <= pl.BREAK_SIDE * t.total * 1.01
    assert abs(laps[1000] - laps[4000]) <= TOL * laps[4000]
    # independent dense check of the last profile: exact torques from (ṡ², s̈) at s
    sd = np.linspace(0, t.total, 40_001)
    co = path_coefficients(arm, t, sd, elbow=r.motion.ik.elbow)
    x, u, _ = r.at_s(sd)
    assert np.abs(co.torque(u, x)).max() / 20.0 <= 1 + TOL
    # at the grid points themselves both intervals' s̈ apply
    cg = path_coefficients(arm, t, r.s, elbow=r.motion.ik.elbow)
    for uu in (np.r_[r.u, r.u[-1]], np.r_[r.u[0], r.u]):
        assert np.abs(cg.torque(uu, r.x)).max() / 20.0 <= 1 + TOL


def test_time_optimal_reports_a_failed_check():
    arm = load_arm(DESIGN)
    r = time_optimal(arm, ArcLengthTable(_seam()), torque_max=20.0, grid=60, max_solves=1,
                     tol=1e-9)
    assert not r.converged and "NOT within" in r.message
    assert r.peak_ratio == pytest.approx(1 + r.overshoot)


# ---- real CLI runs -----------------------------------------------------------------

@pytest.fixture
def run(monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["maxspeed", "plan"])

    def go(*argv):
        code = cli.main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err
    return go


def test_cli_maxspeed_on_an_svg_seam_on_the_moving_web(run, files):
    code, out, err = run("maxspeed", files["design"], "--path", files["web"],
                         "--torque-max", "20,20,20", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["frame"] == "web" and d["web_speed"] == 0.5
    assert d["peak_ratio"] <= 1 + TOL and d["converged"] is True
    assert d["sizing"]["peak_torque"] == d["peak_torque"]
    assert max(p / 20.0 for p in d["peak_torque"]) == pytest.approx(d["peak_ratio"], rel=1e-12)
    # independent dense check at the printed V*
    arm = load_arm(files["design"])
    t = ArcLengthTable(load_path(files["web"]))
    assert _dense_ratio(arm, t, d["v_max"], d["elbow"], M=100_001) <= 1 + TOL
    # the text report prints the same verified figures
    code, out, err = run("maxspeed", files["design"], "--path", files["web"],
                         "--torque-max", "20,20,20")
    assert code == 0, err
    assert f"V*        = {d['v_max']:.6g} ft/s (verified)" in out
    row = next(line for line in out.splitlines() if line.strip().startswith("T12"))
    assert float(row.split()[2]) == pytest.approx(d["peak_torque"][0], abs=5e-3)
    assert "max |T|/Tmax" in out


def test_cli_plan_time_optimal_on_an_svg_seam(run, files):
    laps = {}
    for g in ("1000", "4000"):
        code, out, err = run("plan", DESIGN, "--path", files["absolute"], "--time-optimal",
                             "--torque-max", "20,20,20", "--samples", g, "--json")
        assert code == 0, err
        d = json.loads(out)
        laps[g] = d["lap_time"]
        assert d["converged"] is True and d["peak_ratio"] <= 1 + TOL
        assert d["sizing"]["peak_torque"] == pytest.approx(d["peak_torque"], rel=1e-12)
        assert max(p / 20.0 for p in d["peak_torque"]) == pytest.approx(d["peak_ratio"],
                                                                        rel=1e-12)
        assert 0 < d["bounds_scale"] <= 1
    assert abs(laps["1000"] - laps["4000"]) <= TOL * laps["4000"]
