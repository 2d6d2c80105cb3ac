"""Planning on paths with stationary points: a cusp is a corner (the tangent turns 180 deg)
and a retracted Bézier handle is a stop too (no turn, but the curvature grows like
|s - s_b|^-1/2, so any speed there needs an unbounded acceleration; tests/test_paths_stationary.py
checks that law against its closed form).  The tool rests at both: the time-optimal profile
has s-dot = 0 there and the constant-speed planners refuse them.

References: with s-dot = 0 at the stops the pieces between them are independent
rest-to-rest problems, so the lap is the sum of the pieces' laps, each solved on its own
path (as tests/test_corners.py does for polygons; the two differ only by the grids'
discretisation, 5e-4 relative allowed there too).  A reparameterised smooth curve (u**3) is
not a stop: its top speed is the plain curve's.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InfeasibleError
from robopt.model import thesis_arm
from robopt.paths import (ArcLengthTable, Bezier, Circle, ExpressionPath, Line, load_path,
                          path_from_svg)
from robopt.planning import max_speed, path_stops, tangent_kinks
from robopt.timeopt import time_optimal

DESIGN = "examples/thesis-1984.toml"
TWO_PI = 2.0 * math.pi
ASTROID = ExpressionPath("2.2+0.4*cos(u)**3", "0.4*sin(u)**3", (0.0, TWO_PI))
HEART = ExpressionPath("2.2+0.03*16*sin(u)**3",
                       "0.03*(13*cos(u)-5*cos(2*u)-2*cos(3*u)-cos(4*u))", (0.0, TWO_PI))
# a line, then a cubic whose first handle is retracted onto the join: tangent continuous
# ((1, 0) on both sides), curvature unbounded just after the join
HANDLE_D = "M 0 0 L 50 0 C 50 0 100 0 150 -40"
HANDLE = path_from_svg(HANDLE_D, scale=0.008, offset=(1.8, -0.3))
LINE_U3 = ExpressionPath("2.2+0.4*u**3", "0.1*u**3", (-1.0, 1.0))
CIRCLE_U3 = ExpressionPath("2.2+0.4*cos(pi*u**3)", "0.4*sin(pi*u**3)", (-1.0, 1.0))


def strict_json(text):
    def refuse(c):
        raise AssertionError(f"non-finite number {c} in the JSON output")
    return json.loads(text, parse_constant=refuse)


def test_cusps_and_retracted_handles_are_corners_reparameterisations_are_not():
    s, ang = tangent_kinks(ArcLengthTable(ASTROID))
    np.testing.assert_allclose(s, [0.6, 1.2, 1.8], atol=1e-12)       # 1.5 a per quarter
    np.testing.assert_allclose(ang, math.pi, atol=1e-12)
    t = ArcLengthTable(HEART)
    s, ang = tangent_kinks(t)
    np.testing.assert_allclose(s, [t.total / 2], rtol=1e-14)
    np.testing.assert_allclose(ang, math.pi, atol=1e-12)             # the bottom: a cusp
    s, ang = tangent_kinks(ArcLengthTable(HANDLE))
    np.testing.assert_allclose(s, [0.4], atol=1e-14)                 # the join, 50 x 0.008
    np.testing.assert_allclose(ang, 0.0, atol=1e-12)                 # no turn, but a stop
    np.testing.assert_allclose(path_stops(ArcLengthTable(HANDLE)), [0.4], atol=1e-14)
    # the synthesis's coarser corner threshold still sees the stop (turn 0 < 20 deg)
    assert tangent_kinks(ArcLengthTable(HANDLE), tol=math.radians(20))[0].size == 1
    for smooth in (LINE_U3, CIRCLE_U3):
        t = ArcLengthTable(smooth)
        assert t.breakpoints_s.size == 1 and tangent_kinks(t)[0].size == 0


def test_constant_speed_planners_refuse_stops_and_not_reparameterisations(tmp_path, capsys):
    arm = thesis_arm()
    with pytest.raises(InfeasibleError, match=r"3 corners \(the first at s = 0.6, point \(2.2, 0.4\), "
                       r"where the tangent turns 180 deg, a stationary point"):
        max_speed(arm, ASTROID, torque_max=20.0)
    with pytest.raises(InfeasibleError, match=r"turns 0 deg, a stationary point .* curvature grows without "
                       r"bound\): at a constant speed V the tool's acceleration V² κ would be unbounded"):
        max_speed(arm, HANDLE, torque_max=20.0)
    f = tmp_path / "handle.toml"
    f.write_text(f'type = "svg"\nd = "{HANDLE_D}"\nscale = 0.008\noffset = [1.8, -0.3]\n')
    assert main(["maxspeed", DESIGN, "--path", str(f), "--torque-max", "20"]) == 1
    err = capsys.readouterr().err
    assert "curvature grows without bound" in err and "Traceback" not in err and len(err.splitlines()) == 1
    # u**3 only slows the parameter: V* is the plain line's and circle's
    for shaped, plain in ((LINE_U3, Line((1.8, -0.1), (2.6, 0.1))),
                          (CIRCLE_U3, Circle((2.2, 0.0), 0.4, start_deg=-180.0))):
        v = max_speed(arm, shaped, torque_max=20.0).v_max
        assert v == pytest.approx(max_speed(arm, plain, torque_max=20.0).v_max, rel=1e-6)


def test_time_optimal_stops_at_the_cusps_of_an_astroid():
    arm = thesis_arm()
    r = time_optimal(arm, ASTROID, torque_max=20.0)
    assert r.converged and r.peak_ratio <= 1.0 + 1e-3
    for a in (r.x, r.u, r.t, r.torque, r.fine_torque, r.motion.omega, r.motion.alpha):
        assert np.all(np.isfinite(a))
    for sb in (0.6, 1.2, 1.8):
        at = np.isclose(r.s, sb, rtol=0, atol=1e-12)
        assert at.any() and np.all(r.x[at] == 0.0)
    # each quarter on a grid as dense as the whole path's (250 of its 1000 points): 3.1e-4
    # apart measured, 8e-5 at 4x the points, 2e-5 at 16x (the grid's error, the curvature
    # being unbounded at the ends of each quarter)
    quarters = sum(time_optimal(arm, ExpressionPath("2.2+0.4*cos(u)**3", "0.4*sin(u)**3",
                                                    (k * math.pi / 2, (k + 1) * math.pi / 2)),
                                torque_max=20.0, grid=250).lap_time for k in range(4))
    assert r.lap_time == pytest.approx(quarters, rel=5e-4)


def test_time_optimal_rests_on_a_retracted_handle():
    arm = thesis_arm()
    r = time_optimal(arm, HANDLE, torque_max=20.0)
    assert r.converged and r.peak_ratio <= 1.0 + 1e-3 and r.scale == 1.0   # no bound tightened
    for a in (r.x, r.t, r.torque, r.fine_torque, r.motion.alpha):
        assert np.all(np.isfinite(a))
    at = np.isclose(r.s, 0.4, rtol=0, atol=1e-13)
    assert at.any() and np.all(r.x[at] == 0.0)
    line, bez = HANDLE.segments
    pieces = (time_optimal(arm, Line(line.start, line.end), torque_max=20.0).lap_time
              + time_optimal(arm, Bezier(bez.points), torque_max=20.0).lap_time)
    assert r.lap_time == pytest.approx(pieces, rel=5e-4)


@pytest.mark.parametrize("d, offset", [("M 0 0 C 0 0 50 80 100 0", (2.0, -0.3)), (HANDLE_D, (1.8, -0.3))])
def test_plan_and_synthesize_an_svg_with_a_retracted_handle(tmp_path, capsys, d, offset):
    f = tmp_path / "seam.toml"
    f.write_text(f'type = "svg"\nd = "{d}"\nscale = 0.008\noffset = [{offset[0]}, {offset[1]}]\n')
    assert main(["plan", DESIGN, "--path", str(f), "--torque-max", "20", "--time-optimal", "--json"]) == 0
    out = strict_json(capsys.readouterr().out)
    s, sd = np.array(out["s"]), np.array(out["sdot"])
    assert sd[0] == 0.0 and sd[-1] == 0.0 and np.all(np.isfinite(np.array(out["omega"])))
    for sb in path_stops(ArcLengthTable(load_path(f))):
        at = np.isclose(s, sb, rtol=0, atol=1e-12)
        assert at.any() and np.all(sd[at] == 0.0)
    rc = main(["synthesize", DESIGN, "--path", str(f), "--segments", "10", "--time-limit", "2"])
    cap = capsys.readouterr()
    assert rc in (0, 1) and "Traceback" not in cap.err
    if rc == 1:
        assert cap.err.strip()


def test_cli_constant_speed_and_optimised_redundancy_refuse_a_cusp(tmp_path, capsys):
    f = tmp_path / "astroid.toml"
    f.write_text('type = "expression"\nx = "2.2+0.4*cos(u)**3"\ny = "0.4*sin(u)**3"\n'
                 'u_range = [0.0, 6.283185307179586]\n')
    for extra in (["plan", DESIGN, "--path", str(f), "--speed", "0.5"],
                  ["maxspeed", DESIGN, "--path", str(f), "--torque-max", "20", "--redundancy", "optimal"]):
        assert main(extra) == 1
        err = capsys.readouterr().err
        assert "3 corners" in err and "turns 180 deg, a stationary point" in err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_cusp_on_a_grid_step_gives_no_sliver_interval():
    # the deltoid's cusps sit at L/3 and 2L/3: equal steps 333 and 666 of 999 fall on them
    # but for rounding.  The check grid keeps the cusp's own points (s_b, s_b +- 1e-9 L) and
    # drops the step (before: a 1e-16 interval next to the stop).  The lap is the three arcs'
    # (each on a third of the grid: 8e-6 apart measured)
    from robopt.planning import BREAK_SIDE, check_grid
    x, y = "2.2+0.1*(2*cos(u)+cos(2*u))", "0.1*(2*sin(u)-sin(2*u))"
    t = ArcLengthTable(ExpressionPath(x, y, (0.0, TWO_PI)))
    assert t.total == pytest.approx(16 * 0.1, rel=1e-14)                 # 16 a
    assert np.diff(check_grid(t, 1000)).min() > 0.5 * BREAK_SIDE * t.total
    arm = thesis_arm()
    r = time_optimal(arm, t, torque_max=20.0)
    assert r.converged and np.all(r.x[np.isin(r.s, t.breakpoints_s)] == 0.0)
    arcs = sum(time_optimal(arm, ExpressionPath(x, y, (k * TWO_PI / 3, (k + 1) * TWO_PI / 3)),
                            torque_max=20.0, grid=333).lap_time for k in range(3))
    assert r.lap_time == pytest.approx(arcs, rel=1e-4)


def test_constant_speed_refuses_a_stationary_end_but_a_ramp_rests_there():
    # a retracted handle at the start: the constant-speed V* passes s = 0 at speed V, where
    # the curvature grows without bound (before: V* = 0.054 ft/s set by the curvature cap);
    # a motion with ramps from rest starts at rest there and is fine
    import warnings
    from robopt.errors import InfeasibleError
    from robopt.model import thesis_arm
    from robopt.paths import ArcLengthTable, Bezier
    from robopt.planning import max_speed
    from robopt.timeopt import ramped_motion
    table = ArcLengthTable(Bezier([[1.5, 0.0], [1.5, 0.0], [2.0, 0.5], [2.5, 0.0]]))
    with pytest.raises(InfeasibleError, match="starts at a stationary point"):
        max_speed(thesis_arm(), table, torque_max=20.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = ramped_motion(thesis_arm(), table, 1.0, ramp=0.2)
    assert np.all(np.isfinite(m.theta)) and abs(m.sdot[0]) < 1e-12
    with pytest.raises(InfeasibleError, match="starts at a stationary point"):
        ramped_motion(thesis_arm(), table, 1.0)  # no ramp: it passes s = 0 at 1 ft/s


def test_a_cusp_whose_derivative_is_nan_there_is_found():
    # sqrt(u**2)**3 = |u|**3: dp/du is NaN exactly at u = 0 in floating point (0 * inf);
    # the bisection's last step must keep the finite side (before: no stationary point,
    # V* = 0.148 ft/s through a 180 deg reversal)
    import warnings
    from robopt.errors import InfeasibleError
    from robopt.model import thesis_arm
    from robopt.paths import ArcLengthTable, ExpressionPath
    from robopt.planning import max_speed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = ArcLengthTable(ExpressionPath("2+0.3*sqrt(u**2)**3", "0.3*u**2", u_range=(-1, 1.13)))
        assert table.stationary_u.size == 1 and abs(table.stationary_u[0] - 1 / 2.13) < 1e-12
        with pytest.raises(InfeasibleError, match="turns 180 deg"):
            max_speed(thesis_arm(), table, torque_max=20.0)
