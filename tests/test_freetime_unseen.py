"""Free-redundancy minimum time on the moving web, on paths and an arm the planner was not
tuned on (issue #11 item 6): a rounded rectangle (lines and quarter circles, a composite
without an analytic CasADi form: B-spline fit) with the fig. 19 arm, and an open S-curve
(two half circles) with another arm, both on a web at 1 ft/s, 41 nodes, start at rest on
the fabric, end free.

Every check is independent of the planner's own figures: the tip relative to the web on a
dense sampling of the exact path, the start state from the Jacobian, torques recomputed by
inverse dynamics on the returned motion at 32 points per interval, ω against differences of
θ, and the lap against an upper bound from another planner: a tool-held motion
(robopt.webtime, its own collocation and fine re-check) is feasible for the free problem, so
the free lap cannot be longer (up to the 41-node grid's discretisation, allowed 1 %).
"""

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.freetime import between_motion, min_time_free
from robopt.kinematics import end_effector, jacobian
from robopt.model import Arm, Link, thesis_arm
from robopt.paths import Arc, CompositePath, Line
from robopt.webtime import web_time_optimal

V0 = 1.0
TMAX = 20.0


def rounded_rectangle(cx, cy, a, b, r):
    """Half sides a, b, corner radius r, counter-clockwise from the middle of the right side."""
    return CompositePath([
        Line((cx + a, cy), (cx + a, cy + b - r)), Arc((cx + a - r, cy + b - r), r, 0, 90),
        Line((cx + a - r, cy + b), (cx - a + r, cy + b)), Arc((cx - a + r, cy + b - r), r, 90, 90),
        Line((cx - a, cy + b - r), (cx - a, cy - b + r)), Arc((cx - a + r, cy - b + r), r, 180, 90),
        Line((cx - a + r, cy - b), (cx + a - r, cy - b)), Arc((cx + a - r, cy - b + r), r, 270, 90),
        Line((cx + a, cy - b + r), (cx + a, cy))], frame="web")


def s_curve():
    return CompositePath([Arc((2.2, 0.3), 0.3, -90, 180), Arc((2.2, 0.9), 0.3, 270, -180)],
                         frame="web")


def other_arm():
    """Equal first links, a short heavy-ish tool: not the thesis's proportions."""
    links = tuple(Link(length=L, mass=m, inertia=i, cg=c) for L, m, i, c in
                  zip((1.3, 1.3, 0.6), (0.3, 0.4, 0.15), (0.12, 0.15, 0.04), (0.7, 0.7, 0.35)))
    return Arm(links=links, units="ft-slug-s", name="other arm")


CASES = {"rounded rectangle, fig. 19 arm": (thesis_arm, lambda: rounded_rectangle(2.4, 0.0, 0.5, 0.35, 0.15), -1),
         "S-curve, other arm": (other_arm, s_curve, 1)}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    make_arm, make_path, elbow = CASES[request.param]
    arm, path = make_arm(), make_path()
    r = min_time_free(arm, path, TMAX, nodes=41, end="free", web_speed=V0, resim_refine=8)
    return arm, path, elbow, r


def _dense_distance(path, pts, m=20001):
    """Distance to the polyline through m points of the exact path (its chords stray from
    the curve by at most κ Δ² / 8: < 3e-8 ft here)."""
    a = path.point(np.linspace(0.0, 1.0, m))
    d = np.diff(a, axis=0)
    out = []
    for p in pts:
        w = np.clip(np.sum((p - a[:-1]) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
        out.append(np.min(np.hypot(*(a[:-1] + w[:, None] * d - p).T)))
    return np.array(out)


def test_converged_and_on_the_moving_path(case):
    arm, path, _, r = case
    assert r.converged and r.web_speed == V0 and r.start == "web"
    rel = end_effector(arm, r.theta) - np.stack([np.zeros_like(r.t), V0 * r.t], axis=1)
    # at the nodes on the path (the planner follows a B-spline fit of 1,001 samples: ~1e-6 ft)
    assert _dense_distance(path, rel).max() < 1e-5
    np.testing.assert_allclose(r.ee_rel, rel, atol=1e-12)


def test_starts_at_rest_on_the_fabric(case):
    arm, _, _, r = case
    np.testing.assert_allclose(jacobian(arm, r.theta[:1])[0] @ r.omega[0], [0.0, V0], atol=1e-8)
    assert abs(r.omega[0, -1]) < 1e-9 and r.U[0] == pytest.approx(0.0, abs=1e-12)


def test_motion_consistent_and_within_the_bounds(case):
    arm, _, _, r = case
    m = r.motion
    np.testing.assert_allclose(m["torque"], inverse_dynamics(arm, m["theta"], m["omega"],
                                                             m["alpha"]), atol=1e-9)
    X = np.concatenate([r.theta, r.omega * r.lap_time, r.alpha * r.lap_time ** 2,
                        r.u[:, None], r.U[:, None], r.Au[:, None]], axis=1)
    t, th, om, al = between_motion(X, r.lap_time, arm.n, 32)
    assert np.abs(inverse_dynamics(arm, th, om, al)).max() <= TMAX * 1.005
    # ω the derivative of θ: trapezoidal integration of ω reproduces θ to O(Δt³ jerk)
    theta_int = th[0] + np.concatenate([[np.zeros(arm.n)], np.cumsum(
        (om[1:] + om[:-1]) / 2 * np.diff(t)[:, None], axis=0)])
    assert np.abs(theta_int - th).max() < 1e-4


def test_resimulation_follows_the_returned_motion(case):
    """Open loop on its own torques (8 per interval) the arm stays as close to the path as the
    returned motion does between the nodes (that motion's own distance, 41 nodes)."""
    _, _, _, r = case
    assert np.isfinite(r.resim_error_max)
    assert r.resim_error_max <= 1.2 * r.path_error_between + 1e-6


def test_no_slower_than_the_tool_held_optimum(case):
    arm, path, elbow, r = case
    held = web_time_optimal(arm, path, torque_max=TMAX, web_speed=V0, start="web", end="free",
                            elbow=elbow)
    assert held.converged
    assert r.lap_time <= held.lap_time * 1.01
