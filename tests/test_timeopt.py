"""robopt.timeopt: ramped constant-speed timing and the time-optimal profile.

References
----------
* The issue ("Exact path generation on the moving web at the highest speed the
  motors allow"): fig. 19 arm (robopt.model.thesis_arm()), thesis ellipse
  centre (2.65, 0), semi-axes (0.85, 0.7) (thesis tables 4-5), |T| <= 20 lb·ft
  on every motor, tool orientation held at 0°, redundancy "tool":
  time-optimal rest-to-rest lap 1.667 s (toppra, 1,000 grid points, torque
  re-checked) — match to 0.5 %, torque overshoot <= 0.5 %.  The same
  configuration's constant-speed V* = 1.7996 ft/s, lap 2.712 s
  (robopt.planning.max_speed; tests/test_planning.py): the time-optimal lap
  must be shorter.
* The issue: "a coarse discretisation overshoots the bounds by several per
  cent" — seen here with the collocation discretisation (constraints at the
  grid points only): ~4 %, removed by tightening and re-solving.
* Bang-bang structure (Bobrow, Dubowsky & Gibson 1985; Pham & Pham 2018): on
  the optimal profile some constraint is active almost everywhere.  With the
  interpolation discretisation the constraints of interval j act at both of
  its ends, so what is tested is: on each interval a motor is at its bound at
  one end, except the few intervals that hold an acceleration→deceleration
  switch (there the next interval's controllable set binds instead).
* Open-loop re-simulation (robopt.simulate, compiled DOP853) of the planned
  torques from the path's start configuration at rest.
"""

from __future__ import annotations

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InfeasibleError, InputError
from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Ellipse, Line
from robopt.planning import max_speed, path_ik, path_torques, timed_motion
from robopt.simulate import simulate
from robopt.timeopt import (path_coefficients, ramp_law, ramped_motion, sampled_motion,
                            time_optimal)
from robopt.torque import TabulatedTorque

LAP_REF = 1.667        # s, the toppra figure
LAP_CONST = 2.712      # s, constant speed V* = 1.7996 ft/s


@pytest.fixture(scope="module")
def ellipse():
    return ArcLengthTable(Ellipse(center=(2.65, 0.0), axes=(0.85, 0.7)))


@pytest.fixture(scope="module")
def topt(ellipse):
    return time_optimal(thesis_arm(), ellipse, torque_max=20.0, grid=1000, hold=0.0)


def _independent_ratio(arm, table, r, s, tmax):
    """max |T|/Tmax at arc lengths s from path_ik + inverse_dynamics directly."""
    x, u, _ = r.at_s(s)
    ik = path_ik(arm, table, s=s, redundancy="tool", hold=0.0, elbow=r.motion.ik.elbow)
    sd = np.sqrt(x)
    T = inverse_dynamics(arm, ik.theta, ik.dtheta * sd[:, None],
                         ik.ddtheta * x[:, None] + ik.dtheta * u[:, None])
    return float(np.abs(T).max() / tmax)


# ---------------------------------------------------------------- time-optimal

def test_reference_lap_and_overshoot(topt, ellipse):
    arm = thesis_arm()
    assert topt.lap_time == pytest.approx(LAP_REF, rel=5e-3)
    assert topt.lap_time < LAP_CONST
    assert topt.overshoot <= 0.005
    # Independent re-check, 10x finer than the grid and off the built-in check points.
    s = np.linspace(0.0, ellipse.total, 9991)[1:-1] + 0.3e-4
    assert _independent_ratio(arm, ellipse, topt, s, 20.0) <= 1.005
    # The bound is reached (the profile is not just feasible but tight).
    assert np.abs(topt.fine_torque).max() == pytest.approx(20.0, rel=5e-3)


def test_lap_shorter_than_constant_speed(ellipse):
    ms = max_speed(thesis_arm(), ellipse, torque_max=20.0, hold=0.0)
    assert ms.lap_time == pytest.approx(LAP_CONST, rel=1e-3)
    r = time_optimal(thesis_arm(), ellipse, torque_max=20.0, grid=200, hold=0.0)
    assert r.lap_time < 0.7 * ms.lap_time


def test_rest_to_rest(topt):
    assert topt.x[0] == 0.0 and topt.x[-1] == 0.0
    assert np.all(topt.x[1:-1] > 0)
    np.testing.assert_array_equal(topt.motion.omega[[0, -1]], 0.0)
    assert topt.t[0] == 0.0 and np.all(np.diff(topt.t) > 0)
    assert topt.t[-1] == topt.lap_time
    # u is consistent with x: x_{j+1} = x_j + 2 u_j Δs.
    np.testing.assert_allclose(np.diff(topt.x), 2 * topt.u * np.diff(topt.s), atol=1e-12)


def test_bang_bang_structure(topt):
    co = topt.fine.subset(slice(None, None, topt.check))
    a = np.abs(co.subset(slice(0, -1)).torque(topt.u, topt.x[:-1])).max(axis=1)
    b = np.abs(co.subset(slice(1, None)).torque(topt.u, topt.x[1:])).max(axis=1)
    ratio = np.maximum(a, b) / 20.0
    free = np.flatnonzero(ratio < 0.999)
    assert free.size <= 0.01 * ratio.size
    for j in free:  # each lies at an acceleration -> deceleration switch
        lo, hi = max(j - 2, 0), min(j + 3, topt.u.size)
        assert topt.u[lo:hi].max() > 0 > topt.u[lo:hi].min()


@pytest.mark.parametrize("gravity, speed_max", [((0.0, 0.0), None), ((0.0, -10.0), 4.0)])
def test_own_kernel_matches_toppra(ellipse, gravity, speed_max):
    """robopt's compiled TOPP-RA kernel against the toppra package (same algorithm and
    interpolation discretisation): same profile to round-off level."""
    arm = thesis_arm().with_(gravity=gravity)
    if speed_max is not None:
        links = list(arm.links)
        links[1] = links[1].__class__(**{**links[1].__dict__, "speed_max": speed_max})
        arm = arm.with_(links=tuple(links))
    kw = dict(torque_max=40.0, grid=600, hold=0.0)
    a = time_optimal(arm, ellipse, solver="numba", **kw)
    b = time_optimal(arm, ellipse, solver="toppra", **kw)
    assert a.lap_time == pytest.approx(b.lap_time, rel=1e-6)
    np.testing.assert_allclose(a.x, b.x, atol=1e-5 * b.x.max())
    assert "robopt kernel" in a.method and "toppra" in b.method


def test_collocation_overshoot_is_removed(ellipse):
    """Collocation overshoots by several per cent (the issue); re-solving fixes it."""
    r = time_optimal(thesis_arm(), ellipse, torque_max=20.0, grid=1000, hold=0.0, scheme=0)
    assert r.overshoot_first > 0.01
    assert r.overshoot <= 0.005 and r.solves >= 2 and r.scale < 1
    assert r.lap_time > LAP_REF  # tightened bounds: slower than the interpolation scheme


def test_joint_speed_bound(ellipse):
    arm = thesis_arm()
    links = list(arm.links)
    links[0] = links[0].__class__(**{**links[0].__dict__, "speed_max": 3.0})
    slow = arm.with_(links=tuple(links))
    r = time_optimal(slow, ellipse, torque_max=20.0, grid=400, hold=0.0)
    w = np.abs(r.motion.joint_speed[:, 0])
    assert w.max() <= 3.0 * 1.005 and w.max() == pytest.approx(3.0, rel=5e-3)
    assert r.lap_time > time_optimal(arm, ellipse, torque_max=20.0, grid=400,
                                     hold=0.0).lap_time


def test_time_optimal_resimulated(topt):
    """Open loop over the full lap: drifts ~1e-2 ft (torque jumps at switches are
    smeared over one fine step, and the open-loop error grows along the lap)."""
    arm = thesis_arm()
    model = TabulatedTorque(tuple(topt.fine_t), tuple(map(tuple, topt.fine_torque)),
                            kind="linear")
    start = arm.with_(theta0=tuple(topt.motion.theta[0]), omega0=(0.0,) * 3)
    sim = simulate(start, model, at=topt.t, rtol=1e-9)
    err = np.hypot(*(end_effector(arm, sim.theta) - topt.motion.points).T)
    assert err[:200].max() < 5e-3      # first fifth of the lap
    assert err.max() < 0.03            # whole lap (measured 0.011 ft)


def test_sampled_motion_in_time(topt, ellipse):
    arm = thesis_arm()
    s, sd, sdd = topt.at_t(topt.t)
    np.testing.assert_allclose(s, topt.s, atol=1e-12)
    np.testing.assert_allclose(sd, np.sqrt(topt.x), atol=1e-9)
    m = sampled_motion(arm, ellipse, topt, samples=3001)
    assert np.all(np.diff(m.s) >= 0) and m.s[-1] == pytest.approx(ellipse.total)
    np.testing.assert_allclose(m.omega[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.gradient(m.s, m.t), m.sdot, atol=0.02)
    assert np.abs(path_torques(arm, m)).max() <= 20.0 * 1.005
    x, _, t = topt.at_s(m.s)
    np.testing.assert_allclose(t, m.t, atol=1e-9)


# ------------------------------------------------------------------ ramps

@pytest.mark.parametrize("shape", ["cubic", "quintic"])
def test_ramp_law_continuous_rest_to_rest(shape):
    law = ramp_law(5.0, 2.0, ramp=0.8, shape=shape)
    assert law.t_ramp == pytest.approx(0.8)  # distance = V t / 2
    s, sd, sdd = law(np.array([0.0, law.duration]))
    np.testing.assert_allclose(s, [0.0, 5.0], atol=1e-14)
    np.testing.assert_allclose(sd, 0.0, atol=1e-14)
    np.testing.assert_allclose(sdd, 0.0, atol=1e-14)
    eps = 1e-9
    for tk in (law.t_ramp, law.duration - law.t_ramp):
        a, b = law(np.array([tk - eps])), law(np.array([tk + eps]))
        for qa, qb in zip(a, b):
            assert abs(qa[0] - qb[0]) < 1e-7  # s, ṡ, s̈ continuous at the joins
    s, sd, sdd = law(np.linspace(0, law.duration, 20001))
    assert sd.max() == pytest.approx(2.0) and np.all(sd >= 0)
    mid = (s > 0.8 + 1e-9) & (s < 4.2 - 1e-9)
    np.testing.assert_allclose(sd[mid], 2.0)
    t = np.linspace(0, law.duration, 20001)
    np.testing.assert_allclose(np.gradient(s, t), sd, atol=2e-6)
    np.testing.assert_allclose(np.gradient(sd, t), sdd, atol=1e-3 * np.abs(sdd).max() + 1e-6)


def test_ramp_law_bad_input():
    with pytest.raises(InputError, match="ramp"):
        ramp_law(1.0, 1.0, ramp=0.6)
    with pytest.raises(InputError, match="speed"):
        ramp_law(1.0, -1.0)
    with pytest.raises(InputError, match="shape"):
        ramp_law(1.0, 1.0, shape="linear")
    with pytest.raises(InputError, match="ramp"):
        ramp_law(1.0, 1.0, ramp=0.1, ramp_time=0.2)


def test_no_ramp_equals_timed_motion(ellipse):
    arm = thesis_arm()
    m = ramped_motion(arm, ellipse, 1.5, hold=0.0, samples=101)
    ref = timed_motion(arm, ellipse, 1.5, s=m.s, hold=0.0)
    np.testing.assert_allclose(m.theta, ref.theta, atol=1e-12)
    np.testing.assert_allclose(m.omega, ref.omega, atol=1e-10)
    np.testing.assert_allclose(m.alpha, ref.alpha, atol=1e-8)


def test_ramped_motion_chain_rule(ellipse):
    arm = thesis_arm()
    m = ramped_motion(arm, ellipse, 1.5, ramp=0.6, shape="cubic", hold=0.0, samples=20001)
    np.testing.assert_allclose(m.omega[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.gradient(m.theta, m.t, axis=0)[1:-1], m.omega[1:-1],
                               atol=2e-5)
    np.testing.assert_allclose(np.gradient(m.omega, m.t, axis=0)[1:-1], m.alpha[1:-1],
                               atol=2e-3)
    np.testing.assert_allclose(end_effector(arm, m.theta), m.points, atol=1e-12)
    assert m.sdot.max() == pytest.approx(1.5)


def test_ramped_motion_on_moving_web():
    arm = thesis_arm().with_(web_speed=0.5)
    line = ArcLengthTable(Line(start=(3.0, -0.5), end=(2.2, -0.5), frame="web"))
    m = ramped_motion(arm, line, 1.0, ramp=0.2, hold=0.0, samples=4001)
    rel = m.points - np.stack([np.zeros_like(m.t), 0.5 * m.t], axis=1)
    np.testing.assert_allclose(rel, line.point_at_s(m.s), atol=1e-12)
    v = np.gradient(end_effector(arm, m.theta), m.t, axis=0)
    np.testing.assert_allclose(v[0], [0.0, 0.5], atol=1e-3)  # at rest on the web
    assert m.web_speed == 0.5


def test_ramped_motion_resimulated(ellipse):
    """A ramped rest-to-rest lap (5.9 s) re-simulated open loop from its start at
    rest tracks the path to ~1e-7 ft with cubic torque interpolation: the torques
    are smooth (ramps continuous in s̈), so the table reproduces them closely and
    the drift stays small over this slow motion."""
    arm = thesis_arm()
    m = ramped_motion(arm, ellipse, 1.0, ramp=0.5, hold=0.0, samples=2001)
    T = path_torques(arm, m)
    model = TabulatedTorque(tuple(m.t), tuple(map(tuple, T)), kind="cubic")
    sim = simulate(arm.with_(theta0=tuple(m.theta[0])), model, at=m.t)
    err = np.hypot(*(end_effector(arm, sim.theta) - m.points).T)
    assert err.max() < 1e-5


# ------------------------------------------------------------------ refusals

def test_moving_web_refused(ellipse):
    arm = thesis_arm().with_(web_speed=0.5)
    line = ArcLengthTable(Line(start=(3.0, -0.5), end=(2.2, -0.5), frame="web"))
    with pytest.raises(InputError, match="frame"):
        time_optimal(arm, line, torque_max=20.0)


def test_unreachable_and_infeasible(ellipse):
    far = ArcLengthTable(Line(start=(3.0, 0.0), end=(4.0, 0.0)))
    with pytest.raises(InfeasibleError, match="unreachable"):
        time_optimal(thesis_arm(), far, torque_max=20.0, grid=50, hold=0.0)
    heavy = thesis_arm().with_(gravity=(0.0, -32.174))
    with pytest.raises(InfeasibleError):
        time_optimal(heavy, ellipse, torque_max=1.0, grid=50, hold=0.0)
    with pytest.raises(InputError, match="grid"):
        time_optimal(thesis_arm(), ellipse, torque_max=20.0, grid=2)
    with pytest.raises(InputError, match="torque_max"):
        time_optimal(thesis_arm(), ellipse)


def test_path_coefficients_match_inverse_dynamics(ellipse):
    arm = thesis_arm().with_(gravity=(0.0, -3.0))
    s = np.linspace(0, ellipse.total, 37)
    co = path_coefficients(arm, ellipse, s, hold=0.0)
    u, x = np.linspace(-2, 3, 37), np.linspace(0.1, 4, 37)
    ik = co.ik
    T = inverse_dynamics(arm, ik.theta, ik.dtheta * np.sqrt(x)[:, None],
                         ik.ddtheta * x[:, None] + ik.dtheta * u[:, None])
    np.testing.assert_allclose(co.torque(u, x), T, atol=1e-11)
