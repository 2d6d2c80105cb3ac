"""Synthesis of Fourier torque models: the four thesis curves, exactness, constraints."""

import json

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InfeasibleError, InputError
from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.paths import Ellipse, Line, SplinePath, load_path
from robopt.simulate import simulate
from robopt.synthesis import SynthesisProblem, synthesize, thesis_guess
from robopt.torque import FourierTorque

from reference import EXAMPLES, THESIS, X_THESIS

PATHS = EXAMPLES / "paths"


def _printed_error(curve):
    """Σ |desired − generated|² from the thesis's printed points (figs. 20–22)."""
    c = THESIS["figs20_22_paths"]["curves"][curve]
    d, g = np.array(c["desired"]), np.array(c["generated"])
    return float(((d - g) ** 2).sum())


@pytest.mark.parametrize("name, segments, bound", [
    # thesis table 5: structural error 0.000771 for the ellipse (20 segments)
    ("ellipse", 20, THESIS["thesis_ellipse"]["final_error"]),
    # figs. 20–22 (10 segments): the error of the thesis's own printed points
    ("half-circle", 10, _printed_error("fig20_half_circle")),
    ("line", 10, _printed_error("fig21_horizontal_line")),
    ("elliptical-arc", 10, _printed_error("fig22_elliptical_arc")),
])
def test_thesis_curves_from_the_thesis_guess(name, segments, bound):
    r = synthesize(thesis_arm(), load_path(PATHS / f"{name}.toml"), segments=segments,
                   guess=thesis_guess(3))
    assert r.converged
    assert r.structural_error <= bound
    # the reported error is the error of the reported points
    assert r.structural_error == pytest.approx(((r.desired - r.generated) ** 2).sum(), rel=1e-9)
    assert r.start_ik  # the fig. 19 arm at θ = 0 is at (3.503, 0), not on the path's start
    assert np.all(np.diff(r.times) > 0) and r.times[0] == 0.0


def test_a_start_ends_at_a_quarter_of_its_target_unless_polishing():
    # session 10: the start from the thesis guess ends at its first design with F at most
    # STOP_SHARE x the order's target (here the bar, 1e-3 ft^2: 16 x (0.01 x 4.88 / 20)^2 x 21
    # = 2.0e-3 is above it); --polish iterates on, to a smaller F with more evaluations
    from robopt.synthesis import ACCEPT_FT2, STOP_SHARE
    path = load_path(PATHS / "ellipse.toml")
    r = synthesize(thesis_arm(), path, guess=thesis_guess(3))
    p = synthesize(thesis_arm(), path, guess=thesis_guess(3), polish=True)
    assert r.converged and r.terms == 1 and r.structural_error <= STOP_SHARE * ACCEPT_FT2
    assert not r.starts[0]["cut_short"]
    assert p.converged and p.structural_error < 0.1 * r.structural_error and p.nfev > r.nfev


def test_printed_errors_match_the_issue():
    # The issue quotes 6.8e-4, 2.1e-3, 2.3e-3 for figs. 20–22 (2 significant digits).
    for curve, v in (("fig20_half_circle", 6.8e-4), ("fig21_horizontal_line", 2.1e-3),
                     ("fig22_elliptical_arc", 2.3e-3)):
        assert _printed_error(curve) == pytest.approx(v, rel=0.05)


def test_thesis_guess_pattern():
    assert list(thesis_guess(3)) == THESIS["thesis_ellipse"]["initial_guess"]


def test_error_is_zero_when_the_generated_path_is_the_desired_one():
    # Take the path the published X generates as the desired one: F(X) = 0.
    arm = thesis_arm()
    sim = simulate(arm, FourierTorque(X_THESIS, 3), t_end=0.3567, samples=801)
    path = SplinePath(end_effector(arm, sim.theta))
    from robopt.paths import ArcLengthTable
    table = ArcLengthTable(path)
    desired, _, _ = table.equal_arc(20)
    # the spline through 801 samples approximates the motion to ~1e-9 ft
    prob = SynthesisProblem(arm=arm, desired=desired, length=table.total, rtol=1e-11, atol=1e-13)
    assert prob.error(np.array(X_THESIS)) < 1e-12
    # and a perturbed design is measurably worse
    assert prob.error(np.array(X_THESIS) + 0.05) > 1e-6


def test_torque_bounds_are_constraints_and_violations_are_reported():
    arm = thesis_arm()
    path = load_path(PATHS / "ellipse.toml")
    free = synthesize(arm, path, segments=20, guess=thesis_guess(3))
    T_free = FourierTorque(tuple(free.x), 3)(np.linspace(0, free.times[-1], 2000))
    assert np.abs(T_free).max() > 25  # unconstrained, the motors exceed 20 lb*ft ...
    r = synthesize(arm, path, segments=20, torque_max=[20.0, 20.0, 20.0])
    assert r.converged and r.violations == {"torque": 0.0}
    T = FourierTorque(tuple(r.x), 3)(np.linspace(0, r.times[-1], 8000))
    assert np.abs(T).max() <= 20.0  # ... constrained, never, checked on a fine grid
    assert r.structural_error <= THESIS["thesis_ellipse"]["final_error"]
    # a violated bound is reported, relative to the bound: closed form, the
    # published X's T23 peaks at a0 + sqrt(a^2 + c^2) = 8.08 + 15.046 lb*ft at
    # t = atan2(8.36, 12.51) / 17.10 = 0.034 s (between table 4's rows)
    from robopt.paths import ArcLengthTable
    prob = SynthesisProblem(arm=thesis_arm(), desired=free.desired, length=ArcLengthTable(path).total,
                            torque_max=np.array([20.0, 20.0, 20.0]))
    v = prob.violations(np.array(X_THESIS))["torque"]
    # checked on a grid of 804 samples over ~0.36 s: the sampled peak can fall
    # short by R (1 - cos(b dt / 2)) = 15.05 (1 - cos(0.0038)) = 1.1e-4 lb*ft
    assert v == pytest.approx((8.08 + np.hypot(12.51, 8.36) - 20.0) / 20.0, abs=1.1e-4 / 20)


def test_unreachable_and_degenerate_paths():
    arm = thesis_arm()
    with pytest.raises(InfeasibleError, match="workspace"):
        synthesize(arm, Line((3.0, 0.0), (5.0, 0.0)), segments=10)
    with pytest.raises(InputError):
        synthesize(arm, Ellipse(center=(2.0, 0.0), axes=(0.0, 0.5)), segments=10)
    with pytest.raises(InputError, match="segments"):
        synthesize(arm, load_path(PATHS / "line.toml"), segments=1)


def test_cli_json_keys(capsys):
    rc = main(["synthesize", str(EXAMPLES / "thesis-1984.toml"), "--path", str(PATHS / "elliptical-arc.toml"),
               "--segments", "10", "--guess", ",".join(str(v) for v in thesis_guess(3)), "--json"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("x", "structural_error", "desired", "generated", "times", "seconds", "converged"):
        assert key in data
    assert np.shape(data["desired"]) == (11, 2) == np.shape(data["generated"])
    assert np.all(np.diff(data["times"]) > 0) and data["times"][0] == 0
    assert data["converged"] is True and len(data["x"]) == 12


def test_cli_bad_input(capsys, tmp_path):
    design = str(EXAMPLES / "thesis-1984.toml")
    assert main(["synthesize", design, "--path", str(PATHS / "line.toml"), "--guess", "1,2,3"]) == 2
    assert "guess" in capsys.readouterr().err
    far = tmp_path / "far.toml"
    far.write_text('type = "line"\nstart = [3.0, 0.0]\nend = [9.0, 0.0]\n')
    assert main(["synthesize", design, "--path", str(far)]) == 1
    assert "workspace" in capsys.readouterr().err


def test_path_on_the_moving_web_levels_2_and_4():
    # Level 2/4 (§8.3): the path is drawn on fabric moving at v0 along +y. Take the
    # path the published X traces *on the web* as the desired one: F(X) ≈ 0 relative
    # to the web, and the absolute path would be a different curve.
    from robopt.paths import ArcLengthTable
    arm = thesis_arm().with_(web_speed=2.0)
    sim = simulate(arm, FourierTorque(X_THESIS, 3), t_end=0.3567, samples=801)
    rel = end_effector(arm, sim.theta) - np.outer(sim.t, [0.0, 2.0])
    path = SplinePath(rel, frame="web")
    table = ArcLengthTable(path)
    desired, _, _ = table.equal_arc(20)
    prob = SynthesisProblem(arm=arm, desired=desired, length=table.total, web=True, rtol=1e-11, atol=1e-13)
    assert prob.error(np.array(X_THESIS)) < 1e-12
    absolute = SynthesisProblem(arm=arm, desired=desired, length=table.total, web=False)
    assert absolute.error(np.array(X_THESIS)) > 1e-2


def test_speed_term_pulls_the_speed_toward_spd():
    # Level 3: a constant desired speed SPD adds (SPD − SPG)² per point (SPEC §3 viii).
    arm, path = thesis_arm(), load_path(PATHS / "line.toml")
    free = synthesize(arm, path, segments=10, guess=thesis_guess(3))
    spd = 8.0
    r = synthesize(arm, path, segments=10, guess=free.x, speed=spd, speed_weight=1.0, starts=1)
    assert np.abs(r.speeds[1:-1] - spd).mean() < np.abs(free.speeds[1:-1] - spd).mean()
    # the thesis's position/speed trade-off (§8.3): the points may then be missed;
    # "converged" must say so (rms within 0.1 x the 0.2 ft segment), never hide it
    assert r.converged == (r.position_rms <= 0.1 * 2.0 / 10)
    if not r.converged:
        assert "misses" in r.message


def test_end_point_equality_constraint():
    # Optional equality: the generated path ends exactly at the desired end.
    from robopt.synthesis import EQ_TOL
    path = load_path(PATHS / "half-circle.toml")
    r = synthesize(thesis_arm(), path, segments=10, end_point=True)
    assert r.converged
    assert np.hypot(*(r.generated[-1] - path.end)) <= EQ_TOL
    assert r.violations["end_point"] <= EQ_TOL


def test_automatic_guess_needs_no_insight():
    # No guess given: the automatic starts (rest-to-rest exact torques, Fourier-fitted)
    # reach the thesis's printed-point error on figs. 20–22 by themselves.
    from robopt.paths import ArcLengthTable
    from robopt.synthesis import SynthesisProblem, automatic_guesses, synthesize_problem, start_on_path
    for name, curve in (("line", "fig21_horizontal_line"), ("elliptical-arc", "fig22_elliptical_arc")):
        path = load_path(PATHS / f"{name}.toml")
        table = ArcLengthTable(path)
        desired, _, _ = table.equal_arc(10)
        arm, _ = start_on_path(thesis_arm(), desired[0])
        guesses = automatic_guesses(arm, table)
        assert guesses and all(g.size == 12 for _, g in guesses)
        prob = SynthesisProblem(arm=arm, desired=desired, length=table.total)
        r = synthesize_problem(prob, guesses[:1])
        assert r.structural_error <= _printed_error(curve)


def test_joint_angle_bounds_are_constraints():
    # The elliptical arc's unconstrained default motion swings the last link away
    # from its start angle; a bound halfway to that swing's extreme (the other side
    # left 30 deg beyond the motion) is violated by it, and the synthesis with the
    # bound must keep the link inside, still meeting the thesis's printed error.
    from robopt.model import Link
    arm = thesis_arm()
    path = load_path(PATHS / "elliptical-arc.toml")
    free = synthesize(arm, path, segments=10)
    th_free = np.degrees(simulate(free.arm, FourierTorque(tuple(free.x), 3),
                                  at=np.linspace(0, free.times[-1], 1000)).theta[:, 2])
    start, lo, hi = np.degrees(free.arm.theta0[2]), th_free.min(), th_free.max()
    if hi - start > start - lo:
        bounds = (lo - 30.0, start + (hi - start) / 2)
    else:
        bounds = (start - (start - lo) / 2, hi + 30.0)
    assert lo < bounds[0] or hi > bounds[1]  # the unconstrained motion violates the bound
    links = list(arm.links)
    lk = links[2]
    links[2] = Link(lk.length, lk.mass, lk.inertia, lk.cg, theta_min_deg=float(bounds[0]),
                    theta_max_deg=float(bounds[1]))
    bounded = arm.with_(links=tuple(links))
    r = synthesize(bounded, path, segments=10)
    th = simulate(r.arm, FourierTorque(tuple(r.x), 3), at=np.linspace(0, r.times[-1], 1000)).theta
    assert r.converged and r.violations["theta_rad"] == 0.0
    assert bounds[0] <= np.degrees(th[:, 2].min()) and np.degrees(th[:, 2].max()) <= bounds[1]
    assert r.structural_error <= _printed_error("fig22_elliptical_arc")


def test_cli_degenerate_path_exits_2(capsys, tmp_path):
    flat = tmp_path / "flat.toml"
    flat.write_text('type = "polyline"\npoints = [[2.0, 0.0], [2.0, 0.0]]\n')
    assert main(["synthesize", str(EXAMPLES / "thesis-1984.toml"), "--path", str(flat)]) == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def test_api_rejects_bad_bounds_and_counts():
    arm, path = thesis_arm(), load_path(PATHS / "line.toml")
    for kw, field in (({"torque_max": [0.0, 20.0, 20.0]}, "torque_max"), ({"seed": -1}, "seed"),
                      ({"starts": -2}, "starts"), ({"segments": 4}, "segments"),
                      ({"speed_weight": float("nan")}, "speed_weight")):
        with pytest.raises(InputError, match=field):
            synthesize(arm, path, **({"segments": 10} | kw))


def test_the_budget_clock_runs_at_the_cpu_time_over_the_machine_factor():
    # session 10: budget seconds are the tuning machine's; a slower machine's clock runs
    # slower by the measured factor (within [1, MACHINE_FACTOR_MAX]), so its budgets buy the
    # same work
    import time
    from robopt.synthesis import MACHINE_FACTOR_MAX, budget_clock, machine_factor
    f = machine_factor()
    assert 1.0 <= f <= MACHINE_FACTOR_MAX and machine_factor() == f  # measured once
    c0, b0 = time.process_time(), budget_clock()
    while time.process_time() - c0 < 0.2:
        pass
    c1, b1 = time.process_time(), budget_clock()
    assert (b1 - b0) == pytest.approx((c1 - c0) / f, abs=1e-4)  # (the calls themselves: ~1e-5 s)


def test_past_the_bar_the_search_ends_at_the_time_limit_of_this_machine(monkeypatch):
    # session 11: the machine factor lengthens the CPU budgets of a slow machine so that it
    # reaches the bar (1e-3 ft^2); once a result meets it, the rest of the search (down to
    # its own target order_tol) ends at time_limit seconds of this machine's CPU.  With a
    # factor of 50 the 0.2 s limit would otherwise be 10 s: K = 1 of this open Lissajous
    # meets the bar above order_tol (the premise: the climb would go on to K = 2, which it
    # reaches in K's suite, F 1.1e-4) in more than 0.2 s of CPU (its exact motions alone
    # take longer on any machine), so nothing follows it
    import time
    from robopt.paths import ArcLengthTable, ExpressionPath
    import robopt.synthesis as S
    monkeypatch.setattr(S, "machine_factor", lambda: 50.0)
    path = ExpressionPath("1.6 + 0.35*sin(3*u + 0.3)", "-1.5 + 0.25*sin(2*u)", (0.0, np.pi))
    c0 = time.process_time()
    r = synthesize(thesis_arm(), path, time_limit=0.2)
    cpu = time.process_time() - c0
    table = ArcLengthTable(path)
    order_tol = min(S.ORDER_TOL_FACTOR * (0.01 * table.total / 20) ** 2 * 21, S.ACCEPT_FT2)
    assert [t["K"] for t in r.terms_tried] == [1]
    assert r.converged and order_tol < r.structural_error <= S.ACCEPT_FT2
    assert 0.2 < cpu < 10.0  # (not the 10 s of budget)
