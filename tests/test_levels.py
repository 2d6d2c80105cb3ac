"""The thesis's five levels of difficulty (§8.3), each a case for the exact planner.

1 absolute curve (web at rest), arbitrary speed; 2 curve relative to a fast web,
arbitrary speed; 3 absolute curve at constant speed; 4 relative curve at constant
high speed; 5 level 4 under tight industrial constraints (joint ranges, torque and
speed bounds, workspace).  Fig. 19 arm; closed forms as oracles.
"""

import numpy as np
import pytest

from robopt.errors import InfeasibleError
from robopt.kinematics import end_effector, jacobian
from robopt.model import Link, thesis_arm
from robopt.paths import Circle, Line
from robopt.planning import max_speed, path_torques, timed_motion
from robopt.timeopt import ramped_motion

CIRCLE = dict(center=(2.6, 0.2), radius=0.4)
WEB_CIRCLE = dict(center=(2.2, -0.5), radius=0.3)  # on a web at 1 ft/s: feasible for ~0.6–2.07 ft/s


def _ee_velocity(arm, m):
    return np.einsum("nij,nj->ni", jacobian(arm, m.theta), m.omega)


def test_level1_absolute_curve_arbitrary_speed():
    # A ramped (non-constant) speed law from rest to rest: the end effector is on the
    # circle at every sample (closed form |p - c| = r) and starts and ends at rest.
    arm, path = thesis_arm(), Circle(**CIRCLE)
    m = ramped_motion(arm, path, 2.0, ramp=0.5, samples=401)
    p = end_effector(arm, m.theta)
    np.testing.assert_allclose(np.hypot(*(p - CIRCLE["center"]).T), CIRCLE["radius"], atol=1e-12)
    v = _ee_velocity(arm, m)
    assert np.hypot(*v[0]) < 1e-12 and np.hypot(*v[-1]) < 1e-12
    assert np.ptp(np.hypot(*v.T)) > 1.0  # not a constant speed


def test_level2_relative_curve_on_a_fast_web_arbitrary_speed():
    # Drawn on fabric moving at v0 = 1 ft/s along +y: relative to the web the point is on
    # the circle; absolutely it is not.
    c, r = WEB_CIRCLE["center"], WEB_CIRCLE["radius"]
    arm, path = thesis_arm().with_(web_speed=1.0), Circle(**WEB_CIRCLE, frame="web")
    m = ramped_motion(arm, path, 1.5, ramp=0.2, samples=401)
    p = end_effector(arm, m.theta)
    rel = p - np.outer(m.t, [0.0, 1.0])
    np.testing.assert_allclose(np.hypot(*(rel - c).T), r, atol=1e-12)
    assert np.abs(np.hypot(*(p - c).T) - r).max() > 0.1


def test_level3_absolute_curve_at_constant_speed():
    arm, path = thesis_arm(), Circle(**CIRCLE)
    m = timed_motion(arm, path, 4.0, samples=401)
    np.testing.assert_allclose(np.hypot(*_ee_velocity(arm, m).T), 4.0, rtol=1e-12)


def test_level4_relative_curve_at_the_highest_constant_speed():
    # On a web moving at 1 ft/s the closed form does not apply: V* by bisection; at V*
    # the speed relative to the web is V* and the torques meet the bound.
    arm, path = thesis_arm().with_(web_speed=1.0), Circle(**WEB_CIRCLE, frame="web")
    r = max_speed(arm, path, torque_max=20.0, samples=401)
    assert r.method == "bisection"
    v = _ee_velocity(arm, r.motion) - np.array([0.0, 1.0])
    np.testing.assert_allclose(np.hypot(*v.T), r.v_max, rtol=1e-10)
    # r.motion is the verified one (4x finer than the bisection's grid): the bound holds
    # there within the verification tolerance (0.5 %, issue #10), and it is the figure
    # reported; the bisection's own grid meets it to its tolerance.
    peak = np.abs(path_torques(arm, r.motion)).max() / 20.0
    assert 1 - 1e-6 < peak <= 1 + 0.005
    assert peak == pytest.approx(r.peak_ratio, rel=1e-12)
    on_grid = timed_motion(arm, path, r.v_max, samples=401, elbow=r.motion.ik.elbow)
    assert np.abs(path_torques(arm, on_grid)).max() / 20.0 <= 1 + 1e-9


def test_level5_tight_industrial_constraints():
    arm = thesis_arm().with_(web_speed=1.0)
    path = Circle(**WEB_CIRCLE, frame="web")
    base = max_speed(arm, path, torque_max=20.0, samples=401)
    # a joint speed limit below what V* needed binds instead of the torque
    links = list(arm.links)
    need = np.abs(np.diff(base.motion.omega, axis=1, prepend=0.0)).max(axis=0)
    links[1] = Link(**{**links[1].__dict__, "speed_max": 0.8 * float(need[1])})
    tight = arm.with_(links=tuple(links))
    r = max_speed(tight, path, torque_max=20.0, samples=401)
    assert r.v_max < base.v_max and r.limit_kind == "speed" and r.limiting_motor == 1
    # a joint range the motion would leave is refused, naming the link and the place
    lk = links[0]
    ranged = tight.with_(links=(Link(**{**lk.__dict__, "theta_min_deg": -5.0, "theta_max_deg": 5.0}),
                                *links[1:]))
    with pytest.raises(InfeasibleError, match="link 1 leaves its angle range"):
        max_speed(ranged, path, torque_max=20.0, samples=401)
    # and the workspace: a curve beyond the reach is refused, naming the point
    with pytest.raises(InfeasibleError, match="unreachable"):
        max_speed(tight, Line((3.0, 0.0), (4.0, 0.0), frame="web"), torque_max=20.0, samples=101)
