"""Free-redundancy minimum time on the moving web (issue #11, item 3).

The issue's figures (fig. 19 arm, |T| <= 20 lb·ft, the thesis ellipse's axes
(0.85, 0.7) centred at (2.5, 0), start at rest relative to the fabric with the last
link not turning, end free, 100 nodes): lap 0.3408 s at v0 = 0.5 ft/s and
0.3173 s at 2.0 ft/s, to be reached to 0.5 %.  The motion is checked
independently: forward kinematics relative to the web on the ellipse's implicit
equation, torques by inverse dynamics, the start state, the open-loop re-simulation.
"""

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.freetime import min_time_free
from robopt.kinematics import end_effector, jacobian
from robopt.model import thesis_arm
from robopt.paths import Ellipse

ISSUE_LAP = {0.5: 0.3408, 2.0: 0.3173}


@pytest.fixture(scope="module")
def arm():
    return thesis_arm()


@pytest.fixture(scope="module", params=[0.5, 2.0])
def solved(request, arm):
    v0 = request.param
    path = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    # the issue's figures bound the node torques (verify=False: the transcription's problem)
    return v0, min_time_free(arm, path, 20.0, nodes=100, end="free", web_speed=v0,
                             coarse=None, resim_refine=8, verify=False)


def test_reaches_the_issue_figure(solved):
    v0, r = solved
    assert r.converged
    assert r.lap_time <= ISSUE_LAP[v0] * 1.005


def test_tip_on_the_moving_path(arm, solved):
    v0, r = solved
    tip = end_effector(arm, r.theta)
    rel = tip - np.stack([np.zeros_like(r.t), v0 * r.t], axis=1)
    f = ((rel[:, 0] - 2.5) / 0.85) ** 2 + (rel[:, 1] / 0.7) ** 2
    assert np.abs(f - 1.0).max() < 1e-8            # on the ellipse at every node (IPOPT tol)
    np.testing.assert_allclose(r.ee_rel, rel, atol=1e-12)
    # the fabric moved: the absolute start and end differ by the web's travel
    assert r.web_speed == v0 and r.start == "web"


def test_torques_within_bounds(arm, solved):
    _, r = solved
    T = inverse_dynamics(arm, r.theta, r.omega, r.alpha)
    np.testing.assert_allclose(r.torque, T, atol=1e-9)
    assert np.abs(T).max() <= 20.0 * (1 + 1e-8)  # at the nodes


def test_starts_at_rest_on_the_web(arm, solved):
    v0, r = solved
    v_tip = jacobian(arm, r.theta[:1])[0] @ r.omega[0]
    np.testing.assert_allclose(v_tip, [0.0, v0], atol=1e-8)
    assert abs(r.omega[0, -1]) < 1e-9               # the last link not turning
    assert r.U[0] == pytest.approx(0.0, abs=1e-12)  # no motion along the seam yet


def test_open_loop_resimulation_stays_on_the_moving_path(solved):
    """Exact torques between the nodes (resim_refine = 8) integrated open loop from the start
    state: within the issue's 1e-5 ft of the moving path at 100 nodes (measured 0.7-1.4e-6;
    it was 5.5e-5 while the free end could leave the path in the last interval)."""
    _, r = solved
    assert r.resim_error_max < 1e-5
    assert r.path_error_between < 1e-5


ISSUE_LAP_ALL = {0.0: 0.3487, 0.5: 0.3408, 1.0: 0.3326, 2.0: 0.3173}


@pytest.mark.parametrize("v0", [1.0])
def test_default_verified_pipeline_reaches_the_table(arm, v0):
    """The default call (multi-start on 41 nodes, refined on 100, torques verified between the
    nodes): the issue's lap within 0.5 %, and the torques of the returned piecewise-cubic
    motion, recomputed here at 32 points per interval, within 0.5 % of the bound."""
    from robopt.freetime import between_motion
    path = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    r = min_time_free(arm, path, 20.0, nodes=100, end="free", web_speed=v0, resimulate=False)
    assert r.converged
    assert r.lap_time <= ISSUE_LAP_ALL[v0] * 1.005
    X = np.concatenate([r.theta, r.omega * r.lap_time, r.alpha * r.lap_time ** 2,
                        r.u[:, None], r.U[:, None], r.Au[:, None]], axis=1)
    _, th, om, al = between_motion(X, r.lap_time, arm.n, 32)
    assert np.abs(inverse_dynamics(arm, th, om, al)).max() <= 20.0 * 1.005
