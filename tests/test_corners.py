"""Paths with corners (polylines, kinked SVG/DXF joins): the tool must be at rest there.

At a corner the unit tangent p'(s) jumps, so at any path speed ṡ > 0 the tool's velocity
p'(s) ṡ would change direction in no time — an unbounded torque.  So a constant top speed
V* does not exist (maxspeed refuses, naming the corner) and the time-optimal profile stops
at every corner.  Reference for the latter: with ṡ = 0 at the corners the sides are
independent rest-to-rest problems, so the lap is the sum of the sides' time-optimal laps,
each solved on its own Line (closed form of the split; the two differ only by the grids'
discretisation: 1.9e-4 relative measured at 1,000 points, 6e-5 at 4,000).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InfeasibleError
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Circle, Line, Polyline, SplinePath, dumps_path
from robopt.planning import max_speed, tangent_kinks
from robopt.timeopt import time_optimal

PTS = [(1.9, -0.3), (2.7, -0.3), (2.7, 0.2), (1.9, 0.2)]  # ft: a 0.8 x 0.5 rectangle
SQUARE = Polyline(PTS, closed=True)


def _cli_on(tmp_path, capsys, path, command, *flags, design="examples/thesis-1984.toml"):
    """(exit status, stdout, stderr) of ``robopt COMMAND DESIGN --path P --torque-max 20
    FLAGS`` with ``path`` written to a path file."""
    f = tmp_path / "path.toml"
    f.write_text(dumps_path(path))
    rc = main([command, str(design), "--path", str(f), "--torque-max", "20", *flags])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_corners_of_a_rectangle_and_none_on_smooth_paths():
    s, ang = tangent_kinks(ArcLengthTable(SQUARE))
    assert np.allclose(s, [0.8, 1.3, 2.1], atol=1e-9)           # the side lengths, summed
    assert np.allclose(ang, math.pi / 2, atol=1e-9)              # right angles
    tri = Polyline([(2.0, -0.5), (3.0, -0.5), (2.0, 0.5)])      # an open V: one 135 deg turn
    s, ang = tangent_kinks(ArcLengthTable(tri))
    assert s.size == 1 and math.isclose(ang[0], 3 * math.pi / 4, abs_tol=1e-9)
    for smooth in (Circle((2.2, 0.0), 0.4), SplinePath(PTS, closed=True), Line((1.8, 0), (2.6, 0.4))):
        assert tangent_kinks(ArcLengthTable(smooth))[0].size == 0


def test_no_constant_top_speed_through_a_corner(tmp_path, capsys):
    with pytest.raises(InfeasibleError, match=r"3 corners \(the first at s = 0.8, point \(2.7, -0.3\)"):
        max_speed(thesis_arm(), SQUARE, torque_max=20.0)
    rc, _, err = _cli_on(tmp_path, capsys, SQUARE, "maxspeed")
    assert rc == 1
    assert "turns 90 deg" in err and "robopt plan --time-optimal" in err and "Traceback" not in err


def test_time_optimal_stops_at_every_corner(tmp_path, capsys):
    arm = thesis_arm()
    r = time_optimal(arm, SQUARE, torque_max=20.0)
    sides = sum(time_optimal(arm, Line(PTS[i], PTS[(i + 1) % 4]), torque_max=20.0).lap_time
                for i in range(4))
    assert r.lap_time == pytest.approx(sides, rel=5e-4)
    assert r.peak_ratio <= 1.0 + 1e-3                          # the fine re-check's tolerance
    rc, out, _ = _cli_on(tmp_path, capsys, SQUARE, "plan", "--time-optimal", "--json")
    assert rc == 0
    d = json.loads(out)
    s, sd = np.array(d["s"]), np.array(d["sdot"])
    for sb in (0.8, 1.3, 2.1):
        at = np.isclose(s, sb, rtol=0, atol=1e-12)
        assert at.any() and np.all(sd[at] == 0.0)                # at rest on the corner
    # the joint speeds are continuous through the corners: both sides near rest
    omega = np.array(d["omega"])
    near = np.abs(s[:, None] - np.array([0.8, 1.3, 2.1])[None, :]).min(axis=1) < 1e-6
    assert np.abs(omega[near]).max() < 1e-2


def test_optimised_redundancy_refuses_a_corner_too(tmp_path, capsys):
    # freeing the tool angle does not help: the tip's velocity itself would jump
    rc, _, err = _cli_on(tmp_path, capsys, SQUARE, "maxspeed", "--redundancy", "optimal")
    assert rc == 1
    assert "with optimised redundancy: the path has 3 corners" in err and "Traceback" not in err


def test_plan_at_a_given_speed_refuses_a_corner(tmp_path, capsys):
    rc, _, err = _cli_on(tmp_path, capsys, SQUARE, "plan", "--speed", "1")
    assert rc == 1
    assert "no motion at a constant speed of 1: the path has 3 corners" in err
    assert "Traceback" not in err


def test_moving_web_time_optimal_refuses_a_corner(tmp_path, capsys):
    # the web planner's grid would pass the corners at speed: refused, not a wrong lap
    design = tmp_path / "web.toml"
    design.write_text(open("examples/thesis-1984.toml").read().replace(
        "[web]\nspeed = 0.0", "[web]\nspeed = 0.5"))
    assert "speed = 0.5" in design.read_text()
    rc, _, err = _cli_on(tmp_path, capsys, Polyline(PTS, closed=True, frame="web"), "plan",
                         "--time-optimal", design=design)
    assert rc == 1
    assert "no time-optimal profile on the moving web: the path has 3 corners" in err
    assert "Traceback" not in err
