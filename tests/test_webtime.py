"""Time-optimal motion on the moving web, redundancy held (robopt.webtime).

Oracles: at v0 = 0 the collocation is the discretised problem TOPP-RA solves
(robopt.timeopt.time_optimal, same grid and interpolation scheme), so the laps
agree to the solver tolerance; on the moving web the returned motion is checked
independently — ω against finite differences of θ, torques recomputed from a
finite-difference α, the tip relative to the web on the drawn curve, the bound
on the fine grid.
"""

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InfeasibleError, InputError
from robopt.kinematics import end_effector, jacobian
from robopt.model import thesis_arm
from robopt.paths import Ellipse, Line
from robopt.timeopt import time_optimal
from robopt.webtime import web_time_optimal

GRID = 81


@pytest.fixture(scope="module")
def arm():
    return thesis_arm()


def _ellipse(frame):
    # the thesis ellipse's axes, centred at (2.5, 0) so the fabric can carry it (issue #11)
    return Ellipse((2.5, 0.0), (0.85, 0.7), frame=frame)


def test_at_rest_reproduces_topp(arm):
    """v0 = 0, end at rest: the same discretised problem as TOPP-RA (IPOPT tol 1e-9)."""
    path = _ellipse("web")
    # one solve each (no bound tightening after the fine check, whose tolerances differ)
    ref = time_optimal(arm, path, torque_max=20, grid=201, web_speed=0.0, max_solves=1)
    r = web_time_optimal(arm, path, torque_max=20, grid=201, web_speed=0.0, end="web",
                         max_solves=1)
    assert r.lap_time == pytest.approx(ref.lap_time, rel=1e-6)


@pytest.fixture(scope="module")
def moving(arm):
    return web_time_optimal(arm, _ellipse("web"), torque_max=20, grid=GRID, web_speed=0.3,
                            end="web", check=8)


def test_motion_consistent(arm, moving):
    m = moving.motion
    t, th, om, al = m["t"], m["theta"], m["omega"], m["alpha"]
    # ω, α the derivatives of θ: on each fine step inside a collocation interval (s̈
    # constant there, the motion smooth) the cubic Hermite rule
    # Δθ = Δt (ω0 + ω1) / 2 + Δt² (α0 − α1) / 12 holds to O(Δt⁵).
    dt = np.diff(t)[:, None]
    lhs = np.diff(th, axis=0)
    rhs = dt * (om[:-1] + om[1:]) / 2 + dt ** 2 * (al[:-1] - al[1:]) / 12
    inside = (np.arange(1, t.size) % 8) != 0  # the step does not end on a grid point
    err = np.abs(lhs - rhs)[inside]
    assert err.max() < 1e-6 * np.abs(lhs).max()
    # and the trapezoid rule for ω from α on the same steps (O(Δt³); the first and last
    # collocation intervals, where ṡ → 0 makes the time steps long, left out)
    inside &= (np.arange(1, t.size) > 8) & (np.arange(1, t.size) < t.size - 8)
    err_w = np.abs(np.diff(om, axis=0) - dt * (al[:-1] + al[1:]) / 2)[inside]
    assert err_w.max() < 1e-2 * np.abs(np.diff(om, axis=0)).max()
    # torques are the inverse dynamics of the returned state
    T = inverse_dynamics(arm, th, om, al)
    np.testing.assert_allclose(m["torque"], T, atol=1e-9)


def test_tip_on_moving_path(arm, moving):
    m = moving.motion
    tip = end_effector(arm, m["theta"])
    np.testing.assert_allclose(tip, m["ee"], atol=1e-9)
    rel = tip - np.stack([np.zeros_like(m["t"]), 0.3 * m["t"]], axis=1)
    # distance to the drawn ellipse (implicit form, exact): ((x−2.5)/0.85)² + (y/0.7)² = 1
    f = ((rel[:, 0] - 2.5) / 0.85) ** 2 + (rel[:, 1] / 0.7) ** 2
    assert np.abs(f - 1.0).max() < 1e-9
    # the fabric really moved: the tip ends 0.3 ft/s × lap above where it started
    assert tip[-1, 1] - tip[0, 1] == pytest.approx(0.3 * moving.lap_time, rel=1e-9)


def test_bounds_hold_and_peak_reported(moving):
    peak = np.abs(moving.motion["torque"]).max(axis=0)
    assert peak.max() <= 20 * 1.005
    np.testing.assert_allclose(moving.torque_peak, peak)
    assert moving.peak_ratio == pytest.approx(peak.max() / 20, rel=1e-12) or \
        moving.peak_ratio >= peak.max() / 20
    # time optimal: some motor is at its bound (within the grid's 0.5 %)
    assert peak.max() >= 20 * 0.99


def test_start_at_rest_relative_to_web(arm, moving):
    m = moving.motion
    assert m["sd"][0] == 0.0
    assert m["sd"][-1] == pytest.approx(0.0, abs=1e-6)     # end = web
    # the tip moves with the fabric at the start: absolute velocity (0, v0)
    v_tip = jacobian(arm, m["theta"][:1])[0] @ m["omega"][0]
    np.testing.assert_allclose(v_tip, [0.0, 0.3], atol=1e-9)
    assert m["omega"][0, 2] == 0.0                          # the held tool does not turn


def test_free_end_is_faster(arm, moving):
    free = web_time_optimal(arm, _ellipse("web"), torque_max=20, grid=GRID, web_speed=0.3,
                            end="free")
    assert free.lap_time < moving.lap_time
    assert np.abs(free.motion["torque"]).max() <= 20 * 1.005


def test_rest_start_refused_with_reason(arm):
    with pytest.raises(InfeasibleError, match="against the web"):
        web_time_optimal(arm, _ellipse("web"), torque_max=20, grid=GRID, web_speed=0.3,
                         start="rest")


def test_rest_start_on_a_seam_against_the_web(arm):
    """A seam running along −y can be met from rest: ṡ(0) = v0, the tip still."""
    seam = Line((2.4, 0.3), (2.4, -0.3), frame="web")
    r = web_time_optimal(arm, seam, torque_max=20, grid=41, web_speed=0.3, start="rest",
                         end="web")
    m = r.motion
    assert m["sd"][0] == pytest.approx(0.3)
    np.testing.assert_allclose(m["omega"][0], 0.0, atol=1e-9)


def test_out_of_reach_named(arm):
    far = Ellipse((3.3, 0.0), (0.3, 0.3), frame="web")
    with pytest.raises(InfeasibleError, match="out of reach"):
        web_time_optimal(arm, far, torque_max=20, grid=GRID, web_speed=2.0)


@pytest.mark.parametrize("kw, field", [({"start": "moving"}, "start"), ({"end": "x"}, "end"),
                                       ({"grid": 2}, "grid"), ({"torque_max": [1, 2]}, "torque_max"),
                                       ({"web_speed": float("nan")}, "web_speed"),
                                       ({"method": "newton"}, "method")])
def test_bad_arguments(arm, kw, field):
    with pytest.raises(InputError, match=field):
        web_time_optimal(arm, _ellipse("web"), **{"torque_max": 20, **kw})


@pytest.mark.parametrize("end", ["web", "free"])
def test_sequential_is_the_collocation_optimum(arm, end):
    """The fast fixed-point profile and the (s, t) NLP optimum agree (IPOPT tol 1e-9)."""
    kw = dict(torque_max=20, grid=GRID, web_speed=0.3, end=end)
    seq = web_time_optimal(arm, _ellipse("web"), method="sequential", **kw)
    nlp = web_time_optimal(arm, _ellipse("web"), method="collocation", **kw)
    assert seq.lap_time == pytest.approx(nlp.lap_time, rel=1e-6)
