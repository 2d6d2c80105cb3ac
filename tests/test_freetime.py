"""Free-redundancy minimum time (issue: exact path generation, part 2).

Reference (issue; fig. 19 arm, thesis ellipse from (3.5, 0) counter-clockwise,
|T| <= 20 lb*ft): 0.378 s from rest, re-simulated open loop within 1e-6 ft;
0.298 s with a 0.036 ft band; fixed orientation 1.667 s.  What is reached here
and why it differs is in docs/benchmarks.md; the tests use a coarse grid
(41 nodes) and the most promising start to stay fast, and check the
invariants: torque bounds on the grid, the end effector on the path at the
nodes, rest to rest, the band shortening the lap, the re-simulation measured.
"""

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import ConvergenceError, InputError
from robopt.freetime import distance_to_path, min_time_free
from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.paths import Circle, Ellipse, Line, Polyline

ARM = thesis_arm()
ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))
NODES = 41


@pytest.fixture(scope="module")
def exact():
    # "from rest": from rest to a free end speed, as the figure; the figure
    # bounds the node torques only (verify=False), the transcription's own problem
    return min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="free", max_guesses=1,
                         verify=False)


@pytest.fixture(scope="module")
def banded(exact):
    return min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="free", band=0.036,
                         guesses=[exact], verify=False)


def test_lap_time(exact):
    # Issue 0.378 s.  Reached 0.3784 s on 101 nodes (docs/benchmarks.md); on 41 nodes
    # 0.3820: the free end now meets the path's velocity at the last node (before, the last
    # interval left the path by 4e-4 ft on 41 nodes and the lap was 0.3740).  Tolerance:
    # the 1 % plus the 41-node grid's discretisation (0.3820 vs 0.3784: 1 %).
    assert exact.converged
    assert exact.lap_time <= 0.378 * 1.02
    assert exact.lap_time > 0.36  # not a broken constraint set
    assert exact.best_guess.startswith("crank")


def test_rest_to_rest_is_slower(exact):
    r = min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="rest", max_guesses=1,
                      verify=False)
    assert r.converged and r.end == "rest"
    assert np.abs(r.omega[-1]).max() == 0
    # 0.4786 s on 201 nodes (local optima: 0.515 from the free-end motion)
    assert exact.lap_time < r.lap_time < 0.5


def test_torque_bounds_on_grid(exact):
    # bounds hold at the nodes to IPOPT's constraint tolerance (1e-10 on tf² T)
    T = inverse_dynamics(ARM, exact.theta, exact.omega, exact.alpha)
    assert np.abs(T).max() <= 20.0 * (1 + 1e-8)
    assert exact.peak_ratio_nodes <= 1 + 1e-8
    assert exact.peak_ratio_nodes > 0.999  # time-optimal: some motor saturates


def test_on_path_at_nodes_rest_to_rest(exact):
    ee = end_effector(ARM, exact.theta)
    assert np.allclose(ee, exact.ee)
    assert distance_to_path(ELLIPSE, ee).max() < 1e-6
    assert exact.path_error_max < 1e-6
    assert np.abs(exact.omega[0]).max() == 0  # from rest
    assert exact.u[0] == 0 and exact.u[-1] == 1
    assert np.all(np.diff(exact.u) >= -1e-9)
    assert exact.t[-1] == pytest.approx(exact.lap_time)


def test_resimulation_measured(exact):
    # Open loop on a linear torque table of the 41 node torques: the torque
    # between nodes is not linear, and the open-loop motion drifts (the issue's
    # 1e-6 ft is not reached with node tables; see docs/benchmarks.md).
    assert np.isfinite(exact.resim_error_max)
    assert exact.resim_error_max < 0.1
    assert exact.resim.t[-1] == pytest.approx(exact.lap_time)


def test_band_is_faster(exact, banded):
    # Issue: 0.298 s with a 0.036 ft band; reached 0.2824 s on 201 nodes (41: 0.2850)
    assert banded.converged
    assert banded.lap_time < exact.lap_time
    assert banded.lap_time <= 0.298 * 1.01
    assert banded.path_error_max <= 0.036 * (1 + 1e-6)
    assert banded.guesses[0]["label"] == "warm start"


def test_resim_refined_is_closer(exact):
    r4 = min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="free", guesses=[exact],
                       resim_refine=8, verify=False)
    assert r4.resim_error_max < exact.resim_error_max
    assert r4.lap_time == pytest.approx(exact.lap_time, rel=1e-6)
    # a warm start has its own solver (robopt.freetime.WARM_OPTIONS), built once and cached
    again = min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="free", guesses=[exact],
                          resimulate=False, verify=False)
    assert again.seconds_build == 0.0 and again.lap_time == pytest.approx(r4.lap_time, rel=1e-9)


def test_other_paths():
    # a line (analytic) and a polyline (B-spline fit), tool-fixed start
    line = min_time_free(ARM, Line((3.0, 0.5), (1.8, 0.2)), 20.0, nodes=21, max_guesses=3,
                         resimulate=False)
    assert line.converged and line.path_error_max < 1e-6
    poly = min_time_free(ARM, Polyline([(3.0, 0.5), (2.4, 0.6), (1.8, 0.2)]), 20.0, nodes=21,
                         max_guesses=3, resimulate=False)
    assert poly.converged and poly.lap_time > 0


def test_bad_arguments():
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, 20.0, nodes=3)
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, 20.0, band=-1.0)
    with pytest.raises(InputError):
        min_time_free(ARM, "ellipse", 20.0)
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, [20.0, 20.0])
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, 20.0, guesses=[42])
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, 20.0, end="moving")
    with pytest.raises(InputError):
        min_time_free(ARM, ELLIPSE, 20.0, coarse=5)


def test_all_guesses_fail():
    # a circle out of reach: every IK start is infeasible
    with pytest.raises(ConvergenceError):
        min_time_free(ARM, Circle((5.0, 0.0), 0.5), 20.0, nodes=21)


def test_solver_cache_tells_paths_apart():
    # two polylines with the same repr must not share a built solver
    a = min_time_free(ARM, Polyline([(3.0, 0.5), (2.4, 0.6), (1.8, 0.2)]), 20.0, nodes=21,
                      max_guesses=3, resimulate=False)
    b = min_time_free(ARM, Polyline([(3.0, 0.5), (2.4, 0.3), (1.8, 0.2)]), 20.0, nodes=21,
                      max_guesses=3, resimulate=False)
    assert b.seconds_build > 0
    assert b.path_error_max < 1e-3 and a.path_error_max < 1e-3


def test_distance_to_path_wraps_a_closed_path():
    u = np.linspace(0.0, 1.0, 2001)
    p, d = ELLIPSE.point(u), ELLIPSE.derivative(u, 1)
    nrm = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.hypot(*d.T)[:, None]
    for off in (1e-6, -1e-3):
        assert np.abs(distance_to_path(ELLIPSE, p + off * nrm) - abs(off)).max() < 1e-12


def test_result_vocabulary(exact):
    # one vocabulary across planners: peak_ratio = max|T|/Tmax, starts, seconds, to_dict
    d = exact.to_dict()
    # peak_ratio_nodes at the nodes; peak_ratio over the motion between them too
    assert d["peak_ratio_nodes"] == pytest.approx(
        float(np.max(np.abs(exact.torque) / exact.torque_max)), rel=1e-12)
    assert d["peak_ratio"] >= d["peak_ratio_nodes"]
    assert d["peak_torque"] == pytest.approx(np.abs(exact.torque).max(axis=0).tolist())
    assert exact.starts == len(exact.guesses) >= 1 and d["starts"] == exact.starts
    assert exact.seconds == pytest.approx(exact.seconds_build + exact.seconds_solve)
    assert d["lap_time"] == exact.lap_time and d["converged"] is exact.converged


def test_verified_between_the_nodes(exact):
    """The default (verify=True): the torques of the piecewise-cubic motion between the nodes,
    recomputed here with inverse_dynamics at 16 points per interval, within 0.5 % of the bound
    (on 41 nodes the motion bounded at the nodes and interval midpoints still overshoots there by
    ~2.6 %, ~30 % with the nodes only); the lap grows accordingly and the tightening is
    reported."""
    from robopt.freetime import between_motion
    r = min_time_free(ARM, ELLIPSE, 20.0, nodes=NODES, end="free", guesses=[exact])
    assert r.converged and r.bounds_scale < 1.0
    X = np.concatenate([r.theta, r.omega * r.lap_time, r.alpha * r.lap_time ** 2,
                        r.u[:, None], r.U[:, None], r.Au[:, None]], axis=1)
    _, th, om, al = between_motion(X, r.lap_time, ARM.n, 16)
    peak = np.abs(inverse_dynamics(ARM, th, om, al)).max()
    assert peak <= 20.0 * 1.005 + 1e-9
    assert r.peak_ratio == pytest.approx(max(r.peak_ratio, peak / 20.0), abs=2e-3)
    node_only = exact.peak_ratio_nodes if np.isfinite(exact.peak_ratio_nodes) else 1.0
    assert node_only <= 1 + 1e-8 and exact.peak_ratio > 1.005  # the unverified figure overshot
    assert r.lap_time > exact.lap_time


def test_result_is_keyword_only_and_owns_its_motion(exact):
    """Issue #16 item 2: FreeTimeResult is keyword-only and frozen, with ``motion`` (t, s, θ,
    ω, α, torque) the verified motion: at the nodes the node arrays; ω and α the derivatives
    of θ (checked by central differences of the samples, error O(Δt²)); torques the inverse
    dynamics of the state; s the arc length of the tip's point on the path."""
    import dataclasses
    from robopt.freetime import FreeTimeResult, VERIFY_POINTS
    from robopt.paths import ArcLengthTable
    with pytest.raises(TypeError):
        FreeTimeResult(exact.t, exact.u)  # positional arguments refused
    with pytest.raises(dataclasses.FrozenInstanceError):
        exact.lap_time = 1.0
    m = exact.motion
    k = VERIFY_POINTS
    assert m["t"].size == (NODES - 1) * k + 1
    np.testing.assert_allclose(m["t"][::k], exact.t, atol=1e-12)
    np.testing.assert_allclose(m["theta"][::k], exact.theta, atol=1e-12)
    np.testing.assert_allclose(m["omega"][::k], exact.omega, atol=1e-9)
    # ω = dθ/dt and α = dω/dt inside each interval: for the cubic θ a central difference of
    # step Δt is θ' + Δt² jerk / 6 (the jerk constant per interval, bounded by the largest
    # α step / Δt), and for the quadratic ω it is exact
    t, th, om, al = m["t"], m["theta"], m["omega"], m["alpha"]
    j = np.array([i for i in range(1, t.size - 1) if i % k != 0])
    dt = t[1] - t[0]
    jerk = np.abs(np.diff(al, axis=0)).max() / dt
    np.testing.assert_allclose((th[j + 1] - th[j - 1]) / (2 * dt), om[j],
                               atol=1.01 * dt * dt * jerk / 6 + 1e-9)
    np.testing.assert_allclose((om[j + 1] - om[j - 1]) / (2 * dt), al[j],
                               atol=1e-6 * np.abs(al).max())
    np.testing.assert_allclose(m["torque"], inverse_dynamics(ARM, th, om, al), atol=1e-9)
    table = ArcLengthTable(ELLIPSE)
    np.testing.assert_allclose(table.point_at_s(m["s"]), ELLIPSE.point(m["u"]), atol=1e-9)
    assert distance_to_path(ELLIPSE, m["ee_rel"]).max() == pytest.approx(
        exact.path_error_between, rel=1e-6)
    assert np.all(np.diff(m["s"]) >= -1e-12)
    d = exact.to_dict()["motion"]
    np.testing.assert_allclose(np.radians(d["theta_deg"]), th, atol=1e-12)
    assert set(d) >= {"t", "s", "theta_deg", "omega", "alpha", "torque", "ee", "ee_rel"}
    assert exact.peak_ratio == pytest.approx(float(np.max(np.abs(m["torque"]) / 20.0)), abs=1e-12)
