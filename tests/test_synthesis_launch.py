"""The launch on the moving web (issue #12, robopt.synthesis_launch): from rest, constant
torques for tau seconds bring the tool to rest on the fabric before the strokes.

The web zig-zag below (a fabric at 1 ft/s, the first side running 162 deg off the tool's
start relative to the fabric) was the one path of the suites the default synthesis
missed (exit 1, F 0.20 ft^2: the hook from rest shifted every later point).  Results are
checked by the independent re-simulation of tests/suites/synthesis_paths.resimulated_error
(robopt.simulate on 40001 equal time steps, chord lengths, linear interpolation) against
issue #12's bar 1e-3 ft^2.
"""

import json

import numpy as np
import pytest

from robopt.kinematics import end_effector, jacobian
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Line, Polyline
from robopt.synthesis import start_on_path, synthesize, web_hook_angle
from robopt.synthesis_launch import LAUNCH_MARGIN, launch_motion

from suites.synthesis_paths import ACCEPT, assert_resimulation_agrees, resimulated_error

WEB_ZIGZAG = Polyline([[1.9 + 0.1 * k, (0.15 if k % 2 else -0.15)] for k in range(9)], frame="web")


def _at_start(speed=1.0):
    arm, _ = start_on_path(thesis_arm().with_(web_speed=speed), np.array([1.9, -0.15]))
    return arm


@pytest.fixture(scope="module")
def launched():
    return synthesize(thesis_arm().with_(web_speed=1.0), WEB_ZIGZAG)


def test_the_hook_angle_in_closed_form():
    # the tool's start relative to a fabric moving in +y is (0, -1); the zig-zag's first
    # side runs along (0.1, 0.3): arccos(-0.3 / sqrt(0.1)) = 161.57 deg; a line along +x
    # is at 90 deg, one along -y at 0; none off the web, at web speed 0 or already moving
    arm = thesis_arm().with_(web_speed=1.0)
    assert web_hook_angle(arm, ArcLengthTable(WEB_ZIGZAG), True) == pytest.approx(
        np.degrees(np.arccos(-0.3 / np.sqrt(0.1))), abs=1e-9)
    along_x = ArcLengthTable(Line((1.8, 0.0), (2.5, 0.0), frame="web"))
    assert web_hook_angle(arm, along_x, True) == pytest.approx(90.0, abs=1e-9)
    down = ArcLengthTable(Line((2.2, 0.3), (2.2, -0.3), frame="web"))
    assert web_hook_angle(arm, down, True) == pytest.approx(0.0, abs=1e-6)
    assert web_hook_angle(arm, along_x, False) is None
    assert web_hook_angle(thesis_arm(), along_x, True) is None
    assert web_hook_angle(arm.with_(omega0=(0.1, 0.0, 0.0)), along_x, True) is None


def test_the_launch_brings_the_tool_to_rest_on_the_fabric():
    # constant torques for tau = 2 depth / V: at tau the tool moves with the fabric,
    # J(θ) ω = (0, V) (to the solver's 1e-6 of the rates), without self-motion (the
    # least-norm rates J⁺ (0, V), as every stroke ends); relative to the fabric the tool has
    # drawn about V tau / 2 (its speed falls from V to 0 about linearly; the second-order
    # terms in tau — velocity forces, the mass matrix's change — are below 1 % at tau
    # = 13 ms, measured 5e-5)
    arm = _at_start()
    depth = 0.0063
    L = launch_motion(arm, depth)
    assert L.tau == pytest.approx(2 * depth / 1.0)
    th, om = np.array(L.arm.theta0), np.array(L.arm.omega0)
    v = jacobian(arm, th)[0] @ om
    assert np.allclose(v, [0.0, 1.0], atol=1e-5)
    assert np.allclose(om, np.linalg.pinv(jacobian(arm, th)[0]) @ [0.0, 1.0], atol=1e-5 * np.abs(om).max())
    assert L.length == pytest.approx(depth, rel=0.01)
    # where the launch leaves the tool relative to the fabric: the hook's depth behind
    # the start (against the web's motion); to 2 %, twice the bound above, since the tool
    # also drifts across by the same second-order terms (measured: 6 um across, 6.2997 mm
    # behind of 6.3)
    start = end_effector(arm, np.asarray(arm.theta0))[0]
    assert np.hypot(*(L.point - start)) == pytest.approx(depth, rel=0.02)
    assert L.point[1] < start[1]


def test_the_self_motion_speed_in_closed_form():
    # SynthesisProblem.self_motion_speed: the part of ω in the Jacobian's null space times
    # the mean link length; for the thesis arm stretched along x (all θ = 0) the null space
    # of J = [[0, 0, 0], [L1, L2, L3]] is everything orthogonal to (L1, L2, L3)
    from robopt.synthesis import SynthesisProblem
    arm = thesis_arm()
    prob = SynthesisProblem(arm=arm, desired=np.zeros((3, 2)), length=1.0)
    L = arm.lengths
    null = np.cross(L, [0.0, 0.0, 1.0])  # orthogonal to L
    y = np.concatenate([np.zeros(3), null, [0.0]])
    assert prob.self_motion_speed(y) == pytest.approx(np.linalg.norm(null) * L.mean(), rel=1e-9)
    y = np.concatenate([np.zeros(3), 0.7 * L, [0.0]])  # in the row space: moves the tool only
    assert prob.self_motion_speed(y) == pytest.approx(0.0, abs=1e-12)
    from robopt.model import Arm
    two = SynthesisProblem(arm=Arm(links=arm.links[:2]), desired=np.zeros((3, 2)), length=1.0)
    assert two.self_motion_speed(np.array([0.0, 0.3, 1.0, 2.0, 0.0])) == 0.0


def test_the_launch_keeps_inside_torque_bounds_by_taking_longer():
    # |T| <= 10 lb ft: the unbounded launch of the same depth needs more (about 1 / tau at
    # rest), so tau grows until every torque is within (1 - LAUNCH_MARGIN) of the bound
    arm = _at_start()
    free = launch_motion(arm, 0.0063)
    assert np.abs(free.torque).max() > 10.0
    L = launch_motion(arm, 0.0063, torque_max=np.full(3, 10.0))
    assert np.abs(L.torque).max() <= (1 - LAUNCH_MARGIN) * 10.0 and L.tau > free.tau
    v = jacobian(arm, np.array(L.arm.theta0))[0] @ np.array(L.arm.omega0)
    assert np.allclose(v, [0.0, 1.0], atol=1e-5)
    assert launch_motion(thesis_arm(), 0.0063) is None  # no fabric moving: nothing to launch


def test_the_web_zig_zag_from_rest_meets_the_bar_after_a_launch(launched):
    r = launched
    assert r.converged and r.pieces[0].get("launch") and r.strokes[0]["launch"]
    assert len(r.pieces) == 9  # the launch and the 8 sides
    assert any(t["phase"].startswith("launch + strokes") for t in r.terms_tried)
    # the launch plays constant torques: its model has no amplitude
    x = np.asarray(r.pieces[0]["x"]).reshape(3, 4)
    assert np.all(x[:, 1] == 0.0) and np.all(x[:, 3] == 0.0)
    e, g = resimulated_error(r, WEB_ZIGZAG, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)


def test_a_smooth_web_path_one_model_misses_is_launched_then_drawn_in_one_stroke():
    # a 1 ft/s web S-curve (a cubic Bezier, no corners) whose first direction (0.6, -0.2)
    # is arccos(0.2 / sqrt(0.4)) = 71.6 deg off the tool's start relative to the fabric:
    # one model from rest missed the bar up to K = 4 (F 0.012 ft^2, exit 1, session 7's
    # private suite), and the launch, then the rest as one stroke, met it (after the whole
    # search: the same route as strokes="only", which goes there straight away; since session
    # 8 the rest in strokes resting at its bends). Since the restarts of session 8 the single
    # model meets the bar too (K = 3 in 10.6 s), by default
    from robopt.paths import Bezier
    path = Bezier([[1.8, -0.3], [2.4, -0.5], [1.8, 0.5], [2.4, 0.3]], frame="web")
    arm = thesis_arm().with_(web_speed=1.0)
    assert web_hook_angle(arm, ArcLengthTable(path), True) == pytest.approx(
        np.degrees(np.arccos(0.2 / np.sqrt(0.4))), abs=1e-6)
    from robopt.synthesis_starts import path_bends
    bends = path_bends(ArcLengthTable(path))
    assert bends.size == 1  # the S's one bend: the rest is drawn in two strokes resting there
    r = synthesize(arm, path, strokes="only")
    assert r.converged and len(r.pieces) == 3 and r.pieces[0]["launch"]
    assert [t["phase"] for t in r.terms_tried] == ["launch + strokes (3)"]  # no single model
    assert r.strokes[1]["s_end"] == pytest.approx(bends[0], abs=1e-9)
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)
    one = synthesize(arm, path)
    assert one.converged and resimulated_error(one, path, 20)[0] <= ACCEPT


def test_a_web_path_that_starts_at_a_cusp_is_launched_too():
    # an astroid x = 2.2 + 0.25 cos^3 u, y = 0.25 sin^3 u starts at its cusp (2.45, 0),
    # where dp/du = 0; its tangent's limit there is (-1, 0) (closed form: p' ~ (-0.75 u,
    # 0.75 u^2) for small u), 90 deg off the tool's start (0, -1) relative to a fabric moving
    # in +y. Its first stroke from rest hooked: F 8.5e-4 ft^2 (session 7); with the launch
    # it meets a quarter of the bar (3.5e-5 measured; 8.5e-4 without it), by the independent
    # re-simulation
    from robopt.paths import ExpressionPath
    path = ExpressionPath("2.2 + 0.25*cos(u)**3", "0.25*sin(u)**3", u_range=(0.0, 2 * np.pi),
                          frame="web")
    arm = thesis_arm().with_(web_speed=0.8)
    assert web_hook_angle(arm, ArcLengthTable(path), True) == pytest.approx(90.0, abs=1e-6)
    r = synthesize(arm, path)
    assert r.converged and r.pieces[0]["launch"]
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT / 4
    assert_resimulation_agrees(r, e, g)


def test_the_launch_in_the_json_record_and_the_cli_text(launched, tmp_path, capsys):
    import tomli_w

    from robopt.cli import main
    from robopt.model import arm_to_dict
    from robopt.paths import dumps_path
    from robopt.torque import model_from_record
    data = json.loads(json.dumps(launched.to_dict(), default=lambda o: o.tolist()))
    assert data["model"] == "strokes" and data["x"] is None and data["pieces"][0]["launch"] is True
    model = model_from_record(data, 3)
    t = np.linspace(0.0, 0.9 * data["pieces"][0]["duration"], 5)
    assert np.allclose(model(t), np.asarray(data["pieces"][0]["x"]).reshape(3, 4)[:, 0])
    design, pfile = tmp_path / "d.toml", tmp_path / "p.toml"
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm().with_(web_speed=1.0))))
    pfile.write_text(dumps_path(WEB_ZIGZAG))
    # (--time-limit 30: the strokes' budget; at the default 10 s the same command exited 1 in
    # 1 run of 4 on a machine 1.4-1.8 x slower than the first: the text is tested here)
    assert main(["synthesize", str(design), "--path", str(pfile), "--strokes-only",
                 "--time-limit", "30"]) == 0
    out = capsys.readouterr().out
    assert "after a launch that brings the tool to rest on the moving fabric" in out
    assert " launch: t = 0.0000 .. " in out and " stroke 8: t = " in out and " stroke 9:" not in out
    assert "lb*ft for" in out.split(" the launch plays ")[1].split("\n")[0] and "--torque-max" in out


def test_the_report_lists_the_launch_before_the_strokes(launched, tmp_path):
    from robopt.model import arm_to_dict
    from robopt.report import build_report
    syn = json.loads(json.dumps(launched.to_dict(), default=lambda o: o.tolist()))
    rec = {"id": 8, "kind": "synthesis", "status": "done", "result": syn,
           "design": {"name": "arm", "version": 1, "data": arm_to_dict(thesis_arm().with_(web_speed=1.0))},
           "cpu": {"synthesis": 1.0}, "summary": {}, "params": {"segments": 20}}
    text = build_report(rec, tmp_path, frames=4).read_text()
    assert "in 8 strokes between the path's corners, after a launch" in text
    assert '<td class="l">launch</td>' in text and '<td class="l">8</td>' in text


def test_the_time_each_point_of_the_fabric_leaves_the_reach_in_closed_form():
    # a point (x, y) on a fabric moving at V in +y leaves the reach R = sum of the link
    # lengths (3.503 ft) when y + V t = sqrt(R^2 - x^2): t = (sqrt(R^2 - x^2) - y) / V
    from robopt.synthesis_strokes import stroke_time_left, web_exit_times
    arm = thesis_arm().with_(web_speed=2.0)
    R = 3.503
    pts = np.array([[0.0, 0.0], [2.0, -0.5], [R + 0.1, 0.0]])
    t = web_exit_times(arm, pts)
    assert t[0] == pytest.approx(R / 2.0) and t[1] == pytest.approx((np.sqrt(R * R - 4.0) + 0.5) / 2.0)
    assert t[2] == 0.0  # outside from the start
    back = web_exit_times(arm.with_(web_speed=-1.0), pts[:2])  # moving in -y: leaves at the bottom
    assert back[1] == pytest.approx(np.sqrt(R * R - 4.0) - 0.5)
    assert np.all(np.isinf(web_exit_times(thesis_arm(), pts[:2])))
    # the pace: points at path lengths 1, 2 leaving at 3 s and 4 s, from s0 = 0 at t = 1 s:
    # min((3 - 1) / 1, (4 - 1) / 2) = 1.5 s per unit length, x 0.5 for a stroke 0.5 long
    assert stroke_time_left(np.array([0.0, 3.0, 4.0]), np.array([0.0, 1.0, 2.0]), 0.0, 1.0, 0.5) == 0.75
    assert stroke_time_left(np.array([np.inf, np.inf]), np.array([0.0, 1.0]), 0.0, 0.0, 1.0) == float("inf")


def test_the_failure_advice_counts_the_strokes_after_a_launch():
    # session 9: a web path that the launch and its strokes missed was told "let it be
    # synthesised in strokes between its corners (the default ...)" — what it had just done
    from types import SimpleNamespace
    from robopt.synthesis import SynthesisSetup, advice
    arm = thesis_arm().with_(web_speed=1.0)
    table = ArcLengthTable(WEB_ZIGZAG)
    desired = table.equal_arc(20)[0]
    arm, _ = start_on_path(arm, desired[0])
    setup = SynthesisSetup(arm, WEB_ZIGZAG, table, 20, True, True,
                           dict(desired=desired, speed=None, speed_weight=1.0, t_max=20.0, rtol=1e-8,
                                atol=1e-10, torque_max=None, theta_min=None, theta_max=None, end_point=False))
    result = SimpleNamespace(reached=True, times=np.array([0.0, 1.0]), terms=3, starts=[{}] * 5)
    tried = [{"K": 1, "phase": "starts", "error": 0.37}, {"K": 3, "phase": "launch + strokes (9)", "error": 0.0034},
             {"K": 2, "phase": "warm", "error": 0.35}]
    text = " ".join(advice(setup, result, tried, 1e-5, 6, 10.0))
    assert "in strokes between the corners (one model each, after a launch) the best was F = 0.0034 ft^2" in text
    assert "let it be synthesised in strokes" not in text
    tried[1]["phase"] = "warm"  # no strokes tried: the advice says they are the default
    assert "let it be synthesised in strokes" in " ".join(advice(setup, result, tried, 1e-5, 6, 10.0))
