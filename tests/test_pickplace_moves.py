"""Point-to-point moves and interception (robopt.pickplace.moves / .intercept)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robopt.model import load_arm, thesis_arm
from robopt.pickplace.intercept import Belt, earliest_intercept, grasp_state
from robopt.pickplace.moves import (FINE, LIMIT, ArmModel, JointState, Move, ee_velocity,
                                    hold_toward, min_time_move, move_torques, tracking_state,
                                    tracking_states)

DESIGN = Path(__file__).resolve().parents[1] / "examples" / "pickplace-arm.toml"


@pytest.fixture(scope="module")
def model():
    return ArmModel.of(load_arm(DESIGN), [20.0, 20.0, 20.0])


def random_state(rng, n=3):
    return JointState(*rng.normal(size=(4, n)))


def test_septic_matches_both_states_to_jerk(rng):
    s, e = random_state(rng), random_state(rng)
    mv = Move(s, e, 0.7)
    for x, st in ((0.0, s), (0.7, e)):
        q, w, a, j = (v[0] for v in mv.sample([x]))
        np.testing.assert_allclose(q, st.q, atol=1e-12)
        np.testing.assert_allclose(w, st.v, atol=1e-11)
        np.testing.assert_allclose(a, st.a, atol=1e-10)
        np.testing.assert_allclose(j, st.j, atol=1e-9)


def test_kernel_ratio_equals_inverse_dynamics(model, rng):
    s, e = random_state(rng), random_state(rng)
    mv = Move(s, e, 0.9)
    t, T = move_torques(model, mv, 257)
    assert model.ratio(s, e, 0.9, 257) == pytest.approx(np.max(np.abs(T) / 20.0), rel=1e-12)


def test_rest_to_rest_closed_form_touches_bound(model):
    a, b = JointState.rest([0.0, -0.5, 1.8]), JointState.rest([0.6, 0.2, 2.4])
    mv = min_time_move(model, a, b)
    _, T = move_torques(model, mv, FINE)
    peak = np.max(np.abs(T) / 20.0)
    assert 1 - 1e-4 - 1e-9 <= peak <= 1 - 1e-4 + 1e-12
    # torques scale as 1/T^2: the peak at T=1 is T_min^2
    assert model.ratio(a, b, 1.0, FINE) / LIMIT == pytest.approx(mv.T ** 2, rel=1e-9)
    assert model.ratio(a, b, mv.T * (1 - 1e-6), FINE) > LIMIT


def test_min_time_with_boundary_velocities_touches_bound(model, rng):
    s, e = random_state(rng), random_state(rng)
    mv = min_time_move(model, s, e)
    t, T = move_torques(model, mv, FINE)
    assert LIMIT - 1e-9 <= np.max(np.abs(T) / 20.0) <= LIMIT + 1e-12
    assert model.ratio(s, e, mv.T * (1 - 1e-6), FINE) > LIMIT
    assert model.ratio(s, e, mv.T, 8 * (FINE - 1) + 1) <= 1.0


def test_tracking_state_velocity_and_jerk(model):
    arm = model.arm
    p, v = np.array([2.5, 0.3]), np.array([0.0, 1.2])
    held = hold_toward(p)
    st = tracking_state(arm, p, v, held)
    np.testing.assert_allclose(ee_velocity(arm, st.q, st.v), v, atol=1e-12)
    assert st.v[0] == st.a[0] == st.j[0] == 0.0
    q, w, a, j = tracking_states(arm, p, v, held)
    np.testing.assert_allclose(np.c_[q[0], w[0], a[0], j[0]], np.c_[st.q, st.v, st.a, st.j],
                               atol=1e-12)
    h = 1e-5  # jerk = d(acceleration)/dt along the tracked line
    acc = lambda dt: tracking_state(arm, p + v * dt, v, held).a  # noqa: E731
    np.testing.assert_allclose((acc(h) - acc(-h)) / (2 * h), st.j, rtol=1e-6, atol=1e-6)


def test_earliest_intercept_is_earliest(model):
    belt = Belt(2.5, 1, -0.8, 0.8)
    home, _ = grasp_state(model, belt, 0.0, 0.0, 1)
    for speed, y0 in ((1.0, -1.5), (1.0, -0.5), (2.0, -0.5)):
        r = earliest_intercept(model, home, 0.0, belt, y0, speed, 0.05)
        assert r.feasible
        mv = r.move
        assert model.ratio(mv.start, mv.end, mv.T, FINE) <= LIMIT
        # the grasp state matches the item's velocity
        np.testing.assert_allclose(ee_velocity(model.arm, mv.end.q, mv.end.v),
                                   [0.0, speed], atol=1e-9)
        dt = 1e-6
        g, _ = grasp_state(model, belt, r.grasp_y - speed * dt, speed, 1)
        assert model.ratio(mv.start, g, mv.T - dt, FINE) > LIMIT


def test_intercept_reports_window_closed(model):
    belt = Belt(2.5, 1, -0.8, 0.8)
    home, _ = grasp_state(model, belt, 0.0, 0.0, 1)
    r = earliest_intercept(model, home, 0.0, belt, 0.75, 2.0, 0.05)
    assert not r.feasible and r.reason == "window closed"


def test_thesis_arm_moves():
    m = ArmModel.of(thesis_arm(), 20.0)
    a = JointState.rest([0.0, 0.2, 0.4])
    assert min_time_move(m, a, a).T < 1e-6
