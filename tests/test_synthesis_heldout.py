"""The held-out path suite (issue #12): default synthesis on paths and arms the
synthesis was not developed on (tests/suites/synthesis_heldout.py), a
representative subset here (the whole suite: bench/bench_synthesis_suite.py
--held-out); worker processes; the exit-1 reason when the torques cannot
follow the path.

Every converged result is checked by the independent re-simulation of
tests/suites/synthesis_paths.resimulated_error (robopt.simulate on 40001 equal
time steps, chord lengths, linear interpolation; none of the synthesis's own
event location is reused).
"""

import json

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InputError
from robopt.paths import ArcLengthTable, Line
from robopt.planning import max_speed
from robopt.synthesis import solve_segments, synthesize

from reference import EXAMPLES
from suites.synthesis_heldout import FAST_HELD_OUT, HELD_OUT
from suites.synthesis_paths import assert_resimulation_agrees, default_synthesis_accepted

BY_NAME = {name: (path, arm) for name, path, arm in HELD_OUT}


def test_held_out_suite_is_varied_and_inside_each_arms_workspace():
    names = " ".join(BY_NAME)
    for word in ("lissajous 1:2", "lissajous 1:3", "limacon", "spiral", "polyline", "S-spline",
                 "SVG", "DXF", "small ellipse", "large ellipse", "clockwise", "web 0.5", "web 1",
                 "scaled arm", "long-forearm"):
        assert word in names, word
    assert len(HELD_OUT) >= 12 and set(FAST_HELD_OUT) <= set(BY_NAME)
    assert len({arm.name for _, _, arm in HELD_OUT}) >= 3
    for name, path, arm in HELD_OUT:
        pts = ArcLengthTable(path).equal_arc(200)[0]
        assert np.hypot(*pts.T).max() < arm.reach, name
        assert (path.frame == "web") == (arm.web_speed > 0), name


@pytest.mark.parametrize("name", FAST_HELD_OUT)
def test_default_synthesis_converges_on_held_out_paths(name):
    path, arm = BY_NAME[name]
    r, e, g = default_synthesis_accepted(arm, path)
    assert_resimulation_agrees(r, e, g)


def test_orders_beyond_the_points_are_solved_on_more_segments():
    # n (1 + 3K) design variables against 2 (N + 1) residuals: at N = 20 (42
    # residuals) K = 1..3 (12, 21, 30 variables; 1.2 x 30 = 36 <= 42) stay on 20
    # segments, K = 4..6 (1.2 x 39 = 46.8 > 42; 1.2 x 57 = 68.4 <= 82) on 40
    assert [solve_segments(3, k, 20) for k in range(1, 7)] == [20, 20, 20, 40, 40, 40]
    assert solve_segments(3, 4, 20, speed=True) == 20  # 63 residuals with the speed term
    assert solve_segments(3, 10, 500) == 500


def test_workers_give_the_serial_result():
    # the same starts in the same order, the unconstrained phases on two
    # worker processes: labels, initial errors identical; each start's optimum
    # the same local minimum (MINPACK's LM is deterministic up to rounding)
    path = Line((3.0, -0.5), (1.6, 1.2))
    from robopt.model import thesis_arm
    kw = dict(segments=10, terms=1, auto=False, starts=3, _continue=False)
    r1 = synthesize(thesis_arm(), path, workers=1, **kw)
    # twice: the second pool is forked when worker CPU has been counted already
    # (the budget clock's offset, inherited by the children, must not cut their starts)
    for _ in range(2):
        r2 = synthesize(thesis_arm(), path, workers=2, **kw)
    assert not any(s["cut_short"] for s in r1.starts + r2.starts)
    assert [s["guess"] for s in r1.starts] == [s["guess"] for s in r2.starts]
    assert [s["initial_error"] for s in r1.starts] == [s["initial_error"] for s in r2.starts]
    for a, b in zip(r1.starts, r2.starts):
        assert b["error"] == pytest.approx(a["error"], rel=1e-6, abs=1e-12)
    assert r2.converged == r1.converged and r2.terms == r1.terms
    assert r2.structural_error == pytest.approx(r1.structural_error, rel=1e-6, abs=1e-12)
    with pytest.raises(InputError, match="workers"):
        synthesize(thesis_arm(), path, workers=0)


def test_jacobian_threads_give_the_serial_numbers(monkeypatch):
    # each column of the finite-difference Jacobian is its own simulation: in
    # threads (the compiled integrator releases the GIL) the Jacobian is the
    # serial one bit for bit, and so is a start's whole Levenberg-Marquardt run
    from scipy.optimize._numdiff import approx_derivative
    from robopt import synthesis as S
    from robopt.model import thesis_arm
    from robopt.paths import Ellipse
    arm, path = thesis_arm(), Ellipse((2.0, 0.5), (0.4, 0.25))
    table = ArcLengthTable(path)
    prob = S.SynthesisProblem(arm=arm, desired=table.equal_arc(10)[0], length=table.total, terms=2)
    x = np.tile([8.0, 2.0, 3.0, 1.0, 0.5, 6.0, 0.2], 3)
    f0 = prob.residuals(x)
    monkeypatch.setenv("ROBOPT_THREADS", "2")
    pmap = S.jacobian_map()
    assert pmap is not None
    serial = approx_derivative(prob.residuals, x, rel_step=1e-7, f0=f0)
    assert np.array_equal(approx_derivative(prob.residuals, x, rel_step=1e-7, f0=f0, workers=pmap), serial)
    kw = dict(segments=10, terms=1, auto=False, starts=2, _continue=False)
    r2 = synthesize(arm, path, **kw)
    monkeypatch.setenv("ROBOPT_THREADS", "1")
    assert S.jacobian_map() is None
    r1 = synthesize(arm, path, **kw)
    assert [s["error"] for s in r2.starts] == [s["error"] for s in r1.starts]
    assert np.array_equal(r2.x, r1.x) and r2.structural_error == r1.structural_error
    monkeypatch.setenv("ROBOPT_THREADS", "two")
    with pytest.raises(InputError, match="ROBOPT_THREADS.*'two'.*1 to 64"):
        synthesize(arm, path, **kw)


def test_exit_1_says_the_torques_cannot_follow_the_path_with_the_planners_top_speed(tmp_path, capsys):
    # 0.05 lb*ft per motor and a constant speed of 2 ft/s asked along the line:
    # the exact planner's top constant speed V* (robopt.planning.max_speed, closed
    # form T = V^2 tau(s)) is far below, so the arm cannot follow the path at
    # that speed with these torques, and the exit-1 message says so with V*.
    design = str(EXAMPLES / "thesis-1984.toml")
    f = tmp_path / "line.toml"
    f.write_text('type = "line"\nstart = [3.0, -0.5]\nend = [1.6, 1.2]\n')
    rc = main(["synthesize", design, "--path", str(f), "--segments", "10", "--torque-max",
               "0.05,0.05,0.05", "--speed", "2", "--max-terms", "1", "--starts", "1", "--no-auto",
               "--time-limit", "2", "--json", "--quiet"])
    data = json.loads(capsys.readouterr().out)
    from robopt.model import thesis_arm
    # the planner holds the tool at the start configuration the synthesis used
    arm = thesis_arm().with_(theta0=tuple(np.radians(data["theta0_deg"])))
    v = max_speed(arm, Line((3.0, -0.5), (1.6, 1.2)), torque_max=np.full(3, 0.05)).v_max
    assert v < 2.0
    assert rc == 1 and not data["converged"]
    want = "the arm cannot follow the path at 2 ft/s with these torques"
    assert data["message"].startswith(want)  # the reason leads the one-line message
    assert f"V* = {v:.4g} ft/s" in data["message"]
    assert any(a.startswith(want) and "V*" in a for a in data["advice"])
