"""Resolved exact-motion starts of the synthesis (issue #12, synth12c): corners of
the path found from its breakpoints, timings that rest at each corner or follow
the path's own parameter, held angles moved away from singular poses from the
arm's own initial configuration; the failures they fix (the square wave with
four right angles, the phased 1:3 Lissajous), and the third held-out suite.

Oracles: closed forms (a polyline's turn angles, the cycloidal law's rests, a
circle's constant rate), forward kinematics and finite differences of the
returned angles (independent of the closed-form rates), and every converged
synthesis re-simulated independently (tests/suites/synthesis_paths.resimulated_error).
"""

import numpy as np
import pytest

from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Circle, Polyline, SplinePath
from robopt.synthesis import start_on_path, synthesize
from robopt.synthesis_starts import (fit_error, natural_timing, path_corners, resolved_motions,
                                     resolved_rates, stop_timing)

from suites.synthesis_heldout import HELD_OUT
from suites.synthesis_heldout2 import FAST_HELD_OUT2, HELD_OUT2
from suites.synthesis_paths import default_synthesis_accepted

BY_NAME = {name: (path, arm) for name, path, arm in HELD_OUT + HELD_OUT2}
SQUARE = Polyline([(1.8, -0.4), (1.8, 0.0), (2.2, 0.0), (2.2, -0.4), (2.6, -0.4), (2.6, 0.0)])


def test_corners_are_the_breakpoints_where_the_tangent_turns():
    # the square wave turns 90 deg at s = 0.4, 0.8, 1.2, 1.6 ft (sides of 0.4 ft)
    np.testing.assert_allclose(path_corners(ArcLengthTable(SQUARE)), [0.4, 0.8, 1.2, 1.6], atol=1e-9)
    # a polyline with a 10 deg bend has no corner at the 20 deg threshold, one at 5 deg
    a = np.radians(10.0)
    bent = Polyline([(2.0, 0.0), (2.5, 0.0), (2.5 + 0.5 * np.cos(a), 0.5 * np.sin(a))])
    assert path_corners(ArcLengthTable(bent)).size == 0
    np.testing.assert_allclose(path_corners(ArcLengthTable(bent), min_turn_deg=5.0), [0.5], atol=1e-9)
    # smooth curves: none (a circle; a closed spline's knots are C2)
    assert path_corners(ArcLengthTable(Circle(center=(2.0, 0.0), radius=0.4))).size == 0
    spline = SplinePath([(2.0, 0.0), (2.4, 0.3), (2.2, 0.6), (1.8, 0.3)], closed=True)
    assert path_corners(ArcLengthTable(spline)).size == 0


def test_stop_timing_rests_at_each_corner():
    corners = np.array([0.4, 1.3])
    t, s, sd, sdd = stop_timing(2.0, corners, lap=3.0, samples=301)
    assert t[0] == 0.0 and t[-1] == pytest.approx(3.0)
    assert s[0] == 0.0 and s[-1] == pytest.approx(2.0)
    assert np.all(np.diff(s) >= -1e-12)
    # pieces 0.4, 0.9, 0.7 ft, times proportional to sqrt(length) (equal peak accelerations)
    L = np.array([0.4, 0.9, 0.7])
    T = 3.0 * np.sqrt(L) / np.sqrt(L).sum()
    for c, tc in zip(corners, np.cumsum(T)[:-1]):
        k = int(np.argmin(np.abs(t - tc)))
        assert t[k] == pytest.approx(tc, abs=1e-12)
        assert s[k] == pytest.approx(c, abs=1e-12) and abs(sd[k]) < 1e-12 and abs(sdd[k]) < 1e-9
    # the cycloid's peak speed 2 L / T on each piece, its acceleration integrates to the speed
    assert sd.max() == pytest.approx((2 * L / T).max(), rel=1e-3)
    i = slice(0, 100)
    np.testing.assert_allclose(np.gradient(sd[i], t[i])[5:-5], sdd[i][5:-5], rtol=2e-3, atol=1e-3)


def test_natural_timing_follows_the_parameter_after_a_ramp_from_rest():
    circle = Circle(center=(2.0, 0.0), radius=0.5)
    table = ArcLengthTable(circle)
    lap = 2.0
    t, s, sd, sdd = natural_timing(circle, table, lap, ramp_fraction=0.25, samples=401)
    assert sd[0] == 0.0 and s[0] == 0.0 and s[-1] == pytest.approx(table.total, rel=1e-9)
    # after the ramp (0.5 s) the parameter runs at the constant rate 1 / (lap - ramp / 2):
    # on a circle that is a constant speed 2 pi r / 1.75 s and no path acceleration
    after = t > 0.5 + 1e-9
    np.testing.assert_allclose(sd[after], 2 * np.pi * 0.5 / 1.75, rtol=1e-9)
    np.testing.assert_allclose(sdd[after], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.gradient(s, t)[1:-1], sd[1:-1], rtol=1e-3, atol=1e-3)


def test_resolved_rates_start_at_the_arms_configuration_and_stay_on_the_path():
    table = ArcLengthTable(SQUARE)
    arm, _ = start_on_path(thesis_arm(), table.equal_arc(20)[0][0])
    s = np.linspace(0.0, table.total, 2001)
    h_end = arm.theta0[2] + np.radians(40.0)
    th, d1, d2, worst = resolved_rates(arm, table, s, (2,), [h_end], blend=0.3)
    np.testing.assert_allclose(th[0], arm.theta0, atol=1e-12)  # the motion starts where the arm is
    np.testing.assert_allclose(end_effector(arm, th), table.point_at_s(s), atol=1e-10)
    assert np.all(th[s >= 0.3 * table.total, 2] == pytest.approx(h_end))  # held after the blend
    assert worst > 0.05
    # the closed-form rates against finite differences of the angles, away from the corners
    fd = np.gradient(th, s, axis=0)
    away = np.all(np.abs(s[:, None] - np.array([0.4, 0.8, 1.2, 1.6])) > 0.01, axis=1)
    away[[0, -1]] = False
    np.testing.assert_allclose(fd[away], d1[away], rtol=1e-3, atol=1e-3)


def test_resolved_motions_are_exact_starts_ranked_and_fitted():
    table = ArcLengthTable(SQUARE)
    arm, _ = start_on_path(thesis_arm(), table.equal_arc(20)[0][0])
    motions = resolved_motions(arm, SQUARE, table, kind="stops")
    assert motions and all("rests at 4 corner(s)" in label for label, _, _ in motions)
    # the natural timing is left out on a path with corners (the tool must stop there)
    assert resolved_motions(arm, SQUARE, table, kind="natural") == []
    for label, t, T in motions:
        assert np.abs(T).max() == pytest.approx(20.0, rel=1e-6)  # the lap puts the peak at 20 lb ft
        e = [fit_error(t, T, k) for k in (1, 2, 3)]
        assert 0 < e[2] <= e[1] <= e[0] < 1.0  # more terms carry more of the torque


@pytest.mark.parametrize("name", ["square-wave polyline", "lissajous 1:3 phased"])
def test_the_two_held_out_failures_converge_by_default(name):
    # issue #12 acceptance on the two paths the last session left at F = 0.033 and
    # 0.51 ft^2: exit 0 and the independently re-simulated error <= 1e-3 ft^2
    path, arm = BY_NAME[name]
    r, e, g = default_synthesis_accepted(arm, path)
    assert e == pytest.approx(r.structural_error, rel=0.05, abs=2e-6)


@pytest.mark.parametrize("name", FAST_HELD_OUT2)
def test_default_synthesis_converges_on_the_third_held_out_suite(name):
    path, arm = BY_NAME[name]
    r, e, g = default_synthesis_accepted(arm, path)
    np.testing.assert_allclose(g, r.generated, atol=5e-4)


def test_resolved_motion_on_the_web_rests_on_the_fabric_at_corners():
    # drawn on a web moving at 0.5 ft/s along +y: the tool's absolute position is
    # p(s(t)) + (0, 0.5 t), and at each corner its velocity is the fabric's (0, 0.5)
    # — checked by forward kinematics and finite differences of the solved angles
    # (the inverse dynamics' inputs), independent of the closed-form rates
    from robopt.dynamics import inverse_dynamics
    from robopt.kinematics import jacobian
    from robopt.synthesis_starts import resolved_torques
    zig = Polyline([(2.9, -0.8), (2.5, -0.5), (2.8, -0.2)], frame="web")
    table = ArcLengthTable(zig)
    arm, _ = start_on_path(thesis_arm().with_(web_speed=0.5), table.equal_arc(20)[0][0])
    corners = path_corners(table)
    assert corners.size == 1
    t, T, worst = resolved_torques(arm, zig, table, corners, 1.2, (2,), [arm.theta0[2]], "stops",
                                   samples=801, web_speed=0.5)
    assert worst > 0.05 and T.shape == (t.size, 3) and np.all(np.isfinite(T))
    _, s, sd, _ = stop_timing(table.total, corners, 1.2, 801)
    # the same motion's angles, re-solved by the torque-free route: integrate nothing,
    # compare positions; the torques at rest on the fabric at t = 0 are finite and small
    from robopt.ik import held_pair_ik
    q = table.point_at_s(s) + np.outer(t, (0.0, 0.5))
    th = held_pair_ik(arm, q, [2], np.full((t.size, 1), arm.theta0[2]), elbow=1).theta
    if np.abs(th[0] - arm.theta0).max() > 1e-6:
        th = held_pair_ik(arm, q, [2], np.full((t.size, 1), arm.theta0[2]), elbow=-1).theta
    np.testing.assert_allclose(end_effector(arm, th), q, atol=1e-10)
    om = np.gradient(th, t, axis=0)
    v = np.einsum("kij,kj->ki", jacobian(arm, th), om)
    k = int(np.argmin(np.abs(s - corners[0])))
    assert abs(sd[k]) < 1e-9
    np.testing.assert_allclose(v[k], (0.0, 0.5), atol=5e-3)
    # the exact torques are those of the finite-difference motion (to the differencing error)
    al = np.gradient(om, t, axis=0)
    Tfd = inverse_dynamics(arm, th, om, al)
    inner = slice(5, -5)
    assert np.abs(Tfd[inner] - T[inner]).max() <= 0.02 * np.abs(T).max()


def test_failure_on_a_path_with_corners_says_the_tool_must_rest_there():
    # one term, no automatic starts, one start, 1 s: the square wave is not finished,
    # and the advice names its 4 corners against the 1 term tried (path_corners above)
    r = synthesize(thesis_arm(), SQUARE, max_terms=1, auto=False, starts=1, time_limit=1.0)
    assert not r.converged
    assert r.advice[0].startswith("the path has 4 corners where the tool must come to rest")
    assert "the path has 4 corners" in r.message and "--max-terms 10" in r.message


def test_a_paths_bearing_sweep_from_the_base():
    # closed forms: a circle about the base sweeps the whole turn; a circle of radius r
    # whose centre is d from the base, r < d, sweeps 2 asin(r / d) (to the 401-sample grid:
    # the extreme bearings fall between samples, within (2 pi / 400)^2 d / (8 r) rad)
    from robopt.synthesis_starts import bearing_sweep
    assert bearing_sweep(ArcLengthTable(Circle(center=(0.0, 0.0), radius=2.0))) == pytest.approx(360.0)
    d, r = np.hypot(2.0, 1.0), 0.5
    assert bearing_sweep(ArcLengthTable(Circle(center=(2.0, 1.0), radius=r))) == pytest.approx(
        np.degrees(2 * np.arcsin(r / d)), abs=np.degrees((2 * np.pi / 400) ** 2 * d / (8 * r)))


def test_round_the_base_the_held_link_turns_with_the_bearing():
    # a circle about the base: with the tool's angle held relative to the bearing (follow)
    # the whole arm turns rigidly, so the relative angles keep their initial values (closed
    # form) while the first link turns once round; the rates against finite differences
    circle = Circle(center=(0.0, 0.0), radius=2.0)
    table = ArcLengthTable(circle)
    arm, _ = start_on_path(thesis_arm(), table.equal_arc(20)[0][0])
    s = np.linspace(0.0, table.total, 2001)
    th, d1, d2, worst = resolved_rates(arm, table, s, (2,), [arm.theta0[2]], follow=True)
    np.testing.assert_allclose(end_effector(arm, th), table.point_at_s(s), atol=1e-10)
    rel = np.diff(th, axis=1)
    np.testing.assert_allclose(rel, np.broadcast_to(rel[0], rel.shape), atol=1e-9)
    assert th[-1, 0] - th[0, 0] == pytest.approx(2 * np.pi, abs=1e-9)
    np.testing.assert_allclose(d1, 1.0 / 2.0, atol=1e-9)  # dθ/ds = 1 / radius for every link
    np.testing.assert_allclose(d2, 0.0, atol=1e-9)
    assert worst > 0.05  # clear of singular poses (resolved_motions' min_sin)
    # the held angle absolute (follow=False) cannot go round: the pair leaves its reach
    assert resolved_rates(arm, table, s, (2,), [arm.theta0[2]])[3] == 0.0


def test_a_circle_round_the_base_converges_by_default():
    # session 8: with held absolute angles only, the best start was 10.5 ft^2 and the
    # default synthesis exited 1 at K = 5 (F 0.121 ft^2); the motion turning with the
    # bearing is a single rest-to-rest turn, which K = 1 follows (by the re-simulation)
    path = Circle(center=(0.0, 0.0), radius=2.0)
    r, e, g = default_synthesis_accepted(thesis_arm(), path)
    assert "turning with the bearing" in r.starts[0]["guess"]
    # the points' agreement bound of suites.synthesis_paths.assert_resimulation_agrees
    np.testing.assert_allclose(g, r.generated, atol=5e-4)
