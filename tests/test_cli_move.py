"""``robopt move`` and robopt.pickplace.optimal: minimum-time moves, checked independently.

Every check recomputes from the returned motion: torques by
robopt.dynamics.inverse_dynamics from θ, ω, α, tip positions by
robopt.kinematics.end_effector, θ against the integral of ω.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import robopt.cli as cli
from robopt.dynamics import inverse_dynamics
from robopt.kinematics import end_effector
from robopt.model import Arm, Link, load_arm
from robopt.pickplace.optimal import End, check_move, min_time, point_move, resimulate

ROOT = Path(__file__).resolve().parents[1]
FIG19 = str(ROOT / "examples" / "thesis-1984.toml")


@pytest.fixture(autouse=True)
def register(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["move"])


def run(capsys, *argv):
    code = cli.main(["move", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _independent(o, arm):
    th = np.radians(np.array(o["theta_deg"]))
    om, al = np.array(o["omega"]), np.array(o["alpha"])
    t = np.array(o["t"])
    tq = inverse_dynamics(arm, th, om, al)
    # the motion is consistent: θ is the integral of ω, ω of α (trapezoid, fine grid)
    dth = np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t)[:, None], axis=0)
    assert np.max(np.abs(th[1:] - th[0] - dth)) < 1e-3
    return t, th, om, tq


def test_acceptance_fig19_out_and_back(capsys):
    """Issue #13 acceptance: (2, -0.5) -> (2, 0.5) and back, fig. 19 arm, |T| <= 20 lb*ft.

    Reference: the issue's independent CasADi solution, 0.1945 s one way (0.389 s out and
    back); out and back must be <= 0.40 s, torques <= 1.005 x bound, the tip at both points.
    """
    code, out, err = run(capsys, FIG19, "--from", "2,-0.5", "--to", "2,0.5", "--torque-max",
                         "20", "--return", "--samples", "2001", "--json")
    assert code == 0, err
    o = json.loads(out)
    arm = load_arm(FIG19)
    t, th, om, tq = _independent(o, arm)
    assert o["duration"] <= 0.40
    # not faster than the independent optimum (0.1945 s printed to 4 digits) by more than 1 %
    assert 0.99 * 0.1945 <= o["one_way"] <= 0.40 / 2
    assert t[-1] == pytest.approx(o["duration"], rel=1e-12)
    assert np.max(np.abs(tq)) <= 1.005 * 20.0
    ee = end_effector(arm, th)
    assert np.allclose(ee[0], [2.0, -0.5], atol=1e-6)
    assert np.allclose(ee[1000], [2.0, 0.5], atol=1e-6)   # t = T/2 on the 2001-point grid
    assert np.allclose(ee[-1], [2.0, -0.5], atol=1e-6)
    assert np.allclose(om[[0, 1000, -1]], 0.0, atol=1e-6)  # at rest at both points
    # open-loop re-simulation with the returned torques stays on the plan
    assert o["resim_error"] < 1e-3 and o["resim_tip_error"] < 1e-3
    assert set(o) >= {"duration", "t", "theta_deg", "omega", "alpha", "torque", "ee", "resim_error"}
    assert np.allclose(np.array(o["torque"]), tq, atol=1e-9)
    assert np.allclose(np.array(o["ee"]), ee, atol=1e-12)


def test_unreachable_point_exit_2(capsys):
    code, out, err = run(capsys, FIG19, "--from", "-5,-0.5", "--to", "2,0.5", "--torque-max", "20")
    assert code == 2
    assert "--from" in err and "out of reach" in err and "Traceback" not in err
    assert err.count("\n") == 1
    code, out, err = run(capsys, FIG19, "--from", "2,0", "--to", "2,0.5", "--torque-max", "20",
                         "--jerk-max", "-3")
    assert code == 2 and "--jerk-max" in err


def test_single_link_bang_bang_closed_form():
    """One link, rest to rest through Δθ under |T| <= Tm: T = 2 sqrt(Δθ J / Tm),
    J = I + m cg² (bang-bang, switch at half time — a node for an even interval count)."""
    lk = Link(length=1.0, mass=0.4, inertia=0.05, cg=0.5)
    arm = Arm(links=(lk,))
    J = 0.05 + 0.4 * 0.25
    for dth, tm in ((1.0, 2.0), (2.5, 0.7)):
        mv = min_time(arm, End.joint([0.0]), End.joint([dth]), [tm], intervals=40)
        assert mv.T == pytest.approx(2 * math.sqrt(dth * J / tm), rel=2e-4)


def test_jerk_limit_and_smooth_cost_time():
    """A torque-rate bound costs time against bang-bang; the bound holds on the fine grid."""
    arm = load_arm(FIG19)
    kw = dict(max_starts=3)
    bang = point_move(arm, (2.2, -0.3), (2.2, 0.3), 20.0, **kw)
    smooth = point_move(arm, (2.2, -0.3), (2.2, 0.3), 20.0, order=3, **kw)
    jm = 1500.0
    jerk = point_move(arm, (2.2, -0.3), (2.2, 0.3), 20.0, jerk_max=jm, **kw)
    assert bang.T <= smooth.T * (1 + 1e-3)
    assert smooth.T < jerk.T
    t, th, om, al = jerk.fine(64)
    tq = inverse_dynamics(arm, th, om, al)
    # torque rate inside each interval (the fine grid repeats each node time)
    keep = np.diff(t) > 0
    rate = np.abs(np.diff(tq, axis=0))[keep] / np.diff(t)[keep][:, None]
    assert np.max(rate) <= 1.01 * jm
    # the torque is continuous (order 3): no jump at the repeated node times
    assert np.max(np.abs(np.diff(tq, axis=0))[~keep]) < 1e-6
    assert np.max(np.abs(tq)) <= 1.005 * 20.0
    dth, dtip, _ = resimulate(arm, jerk)
    assert dtip < 1e-3


def test_joint_and_speed_limits_respected():
    """A two-link arm with a joint limit and a speed limit: both hold on a fine grid."""
    links = (Link(length=1.0, mass=0.3, inertia=0.03, cg=0.5, theta_min_deg=-30.0,
                  theta_max_deg=100.0),
             Link(length=0.8, mass=0.2, inertia=0.02, cg=0.4, speed_max=12.0))
    arm = Arm(links=links)
    b = point_move(arm, (1.2, -0.6), (0.3, 1.2), [5.0, 3.0], max_starts=4)
    t, th, om, al = b.fine(64)
    assert np.all(np.degrees(th[:, 0]) >= -30.0 - 1e-6)
    assert np.all(np.degrees(th[:, 0]) <= 100.0 + 1e-6)
    assert np.max(np.abs(om[:, 1] - om[:, 0])) <= 12.0 * (1 + 1e-6)
    ee = end_effector(arm, th)
    assert np.allclose(ee[0], [1.2, -0.6], atol=1e-6) and np.allclose(ee[-1], [0.3, 1.2], atol=1e-6)
    assert check_move(arm, b, [5.0, 3.0])[0] <= 1.0


def test_boundary_velocities_grasp_and_release():
    """Tip velocities at both ends (grasp on a belt, release onto a conveyor) are met."""
    arm = load_arm(str(ROOT / "examples" / "pickplace-arm.toml"))
    s = End.point((2.5, -0.2), v=(0.0, 1.0))
    e = End.point((1.9, 1.7), v=(-1.5, 0.0))
    mv = min_time(arm, s, e, 20.0, max_starts=4)
    t, th, om, al = mv.fine()
    L = arm.lengths
    for idx, v in ((0, (0.0, 1.0)), (-1, (-1.5, 0.0))):
        vt = np.array([-(L * np.sin(th[idx])) @ om[idx], (L * np.cos(th[idx])) @ om[idx]])
        assert np.allclose(vt, v, atol=1e-6)
    assert np.max(np.abs(inverse_dynamics(arm, th, om, al))) <= 1.005 * 20.0
