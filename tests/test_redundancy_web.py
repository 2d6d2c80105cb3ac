"""Optimised redundancy on the moving web (issue #11 item 4, robopt.redundancy.web).

Independent checks of the returned motion, not of the optimiser: the tip is on the
moving seam (forward kinematics against p(s) + (0, v0 s / V*)), the torques are the
inverse dynamics of the timed state (ω = dθ/dt by finite differences, α likewise) and
within the bound on the grid with one binding (V* is the top speed of that motion),
and the window's low end is where the same exact check starts to fail.
"""

from __future__ import annotations

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Circle
from robopt.redundancy import optimise_redundancy
from robopt.redundancy.check import exact_check, unloaded_arm
from robopt.redundancy.web import ShearedTable, optimise_redundancy_web

V0 = 0.5  # ft/s along +y
TMAX = 20.0  # lb*ft
# a small, cheap problem: what is checked is the web mechanism, not the optimiser's reach
FAST = dict(terms=1, samples=48, check_samples=801, offsets=(0.0,), parks=(0.95,), elbow=1,
            method="ipopt", maxiter=80)


@pytest.fixture(scope="module")
def case():
    arm = thesis_arm().with_(web_speed=V0)
    seam = Circle((2.3, 0.0), 0.3, frame="web")
    table = ArcLengthTable(seam)

    def optimise(tb, **kw):
        return optimise_redundancy(arm, tb, TMAX, **{**FAST, **kw})
    r = optimise_redundancy_web(arm, table, TMAX, web_speed=V0, optimise=optimise,
                                check_samples=801)
    return arm, table, optimise, r


def test_tip_on_the_moving_seam(case):
    arm, table, _, r = case
    t = r.s / r.v_max
    want = table.point_at_s(r.s) + np.outer(V0 * t, [0.0, 1.0])
    assert np.max(np.abs(end_effector(arm, r.theta) - want)) < 1e-9  # the closed-form IK
    assert r.web_speed == V0 and r.motion.web_speed == V0
    assert np.allclose(r.motion.points, want, atol=1e-12)


def test_torques_are_the_inverse_dynamics_of_the_timed_state(case):
    arm, _, _, r = case
    m = r.motion
    # ω and α by central differences of θ(t) on the returned grid (O(h²): h = S/800)
    h = m.t[1] - m.t[0]
    om = (m.theta[2:] - m.theta[:-2]) / (2 * h)
    al = (m.theta[2:] - 2 * m.theta[1:-1] + m.theta[:-2]) / h ** 2
    assert np.max(np.abs(om - m.omega[1:-1])) < 1e-3 * np.max(np.abs(m.omega))
    assert np.max(np.abs(al - m.alpha[1:-1])) < 1e-2 * np.max(np.abs(m.alpha))
    T = inverse_dynamics(unloaded_arm(arm), m.theta, m.omega, m.alpha)
    assert np.allclose(T, r.torque, rtol=0, atol=1e-9 * TMAX)
    ratio = np.max(np.abs(T)) / TMAX
    assert ratio <= 1 + 1e-9
    assert ratio > 0.995  # binding: V* is the top speed of this motion (grid vs polished peak)


def test_fixed_point_differs_from_the_web_at_rest(case):
    arm, table, optimise, r = case
    rest = optimise(table)  # the seam as if the web stood still
    assert r.web_steps and abs(r.web_steps[-1]["v_max"] - r.web_steps[-1]["v_assumed"]) \
        <= 1e-4 * r.v_max
    # the moving web changes the curve the arm must follow, so the answer moves too
    assert abs(r.v_max - rest.v_max) > 1e-3 * rest.v_max


def test_window_low_end_is_where_the_check_fails(case):
    arm, table, _, r = case
    lo, hi = r.window
    assert 0 < lo < hi == r.v_max
    free = unloaded_arm(arm)

    def ratio(v):
        try:
            z = exact_check(arm, free, ShearedTable(table, V0 / v), r.held_angle, list(r.held),
                            r.pair, r.elbow, r.torque_max, 801)[0]
        except Exception:  # noqa: BLE001 - out of reach counts as failing
            return np.inf
        return v * v * z
    assert ratio(lo * 1.001) <= 1 + 1e-9
    assert ratio(0.5 * (lo + hi)) <= 1 + 1e-9
    if r.window_limits["low"]["kind"] != "none":
        assert ratio(lo * 0.999) > 1
    assert r.window_limits["high"]["kind"] == "torque"


def test_web_at_rest_is_the_plain_optimisation():
    arm = thesis_arm()
    table = ArcLengthTable(Circle((2.3, 0.0), 0.3, frame="web"))

    def optimise(tb, **kw):
        return optimise_redundancy(arm, tb, TMAX, **{**FAST, **kw})
    a = optimise_redundancy_web(arm, table, TMAX, web_speed=0.0, optimise=optimise)
    b = optimise(table)
    assert a.v_max == pytest.approx(b.v_max, rel=1e-12)
