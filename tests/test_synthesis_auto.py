"""Synthesis that finishes the user's path (issue #12): automatic model order,
starts that need no insight, advice on failure, the JSON record.

Every converged result is checked by an independent re-simulation: the returned
model is integrated with robopt.simulate on a fine time grid, the generated
path's length is measured by chords (relative to the web for web paths), the
points where it reaches k S / m are interpolated, and the structural error is
recomputed against equal-arc points of the path computed here — none of the
synthesis's own event location or sampling is reused.
"""

import json

import numpy as np
import pytest

from robopt.cli import main
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Line, load_path
from robopt.synthesis import synthesize, thesis_guess

from reference import EXAMPLES
from suites.synthesis_paths import FAST, SUITE, resimulated_error

ACCEPT = 1e-3  # ft^2, issue #12's acceptance: structural error <= 1e-3 ft^2
BY_NAME = {name: (path, v) for name, path, v in SUITE}


def check_converged(r, path, segments=20):
    assert r.converged, r.message
    e, g = resimulated_error(r, path, segments)
    # chord length and linear interpolation on 40001 samples: errors ~1e-7 ft per
    # point, so the recomputed error agrees with the reported one to ~1e-6 ft^2
    assert e <= ACCEPT
    assert e == pytest.approx(r.structural_error, rel=0.05, abs=2e-6)
    np.testing.assert_allclose(g, r.generated, atol=5e-4)


def test_suite_has_the_varied_paths_the_issue_names():
    names = " ".join(BY_NAME)
    for word in ("upright", "rotated", "clockwise", "circle", "line", "arc", "rounded rectangle",
                 "S-curve", "figure eight", "zig-zag", "web"):
        assert word in names
    assert len(SUITE) >= 12 and set(FAST) <= set(BY_NAME)
    # every path lies in the fig. 19 arm's reach (3.503 ft from J1)
    for name, path, v in SUITE:
        pts = ArcLengthTable(path).equal_arc(200)[0]
        assert np.hypot(*pts.T).max() < 3.503, name


@pytest.mark.parametrize("name", FAST)
def test_default_synthesis_converges_on_varied_paths(name):
    path, v = BY_NAME[name]
    r = synthesize(thesis_arm().with_(web_speed=v), path)
    check_converged(r, path)
    assert r.terms == r.terms_tried[-1]["K"] or any(t["K"] == r.terms for t in r.terms_tried)
    assert all({"K", "error", "seconds"} <= set(t) for t in r.terms_tried)


def test_automatic_order_rises_where_one_term_cannot_follow():
    # The figure eight: one term per motor cannot trace it (the issue: rms 0.09
    # ft); the automatic order rises, warm-started, and finishes it.
    path, _ = BY_NAME["figure eight"]
    one = synthesize(thesis_arm(), path, terms=1)
    assert not one.converged and one.structural_error > 0.05
    assert [t["K"] for t in one.terms_tried] == [1] and one.terms == 1
    assert "K=1" in one.message and "try:" in one.message
    r = synthesize(thesis_arm(), path)
    check_converged(r, path)
    assert r.terms >= 2 and r.terms_tried[0]["K"] == 1
    assert r.terms_tried[0]["error"] > 0.05  # K = 1 was tried first and missed
    assert r.x.size == 3 * (1 + 3 * r.terms)
    # the warm start from the order below was among the starts tried
    assert any("best + a term" in s["guess"] for s in r.starts)


def test_thesis_guess_keeps_one_term_and_its_result():
    # The thesis ellipse from the thesis guess: K = 1 meets the target, nothing more is tried.
    r = synthesize(thesis_arm(), load_path(EXAMPLES / "paths" / "ellipse.toml"), guess=thesis_guess(3))
    assert r.terms == 1 and [t["K"] for t in r.terms_tried] == [1]
    assert len(r.starts) == 1 and r.starts[0]["guess"] == "user"
    assert r.structural_error <= 0.000771  # thesis table 5


def test_to_dict_is_the_json_record_and_result_dict_uses_it():
    from robopt.cli.synthesize import result_dict
    path = Line((3.0, -0.5), (1.6, 1.2))
    r = synthesize(thesis_arm(), path, segments=10)
    d = r.to_dict(path="line")
    old_keys = {"x", "structural_error", "initial_error", "position_rms", "desired", "generated",
                "times", "speeds", "seconds", "converged", "message", "nfev", "segments", "terms",
                "path", "torque_names", "start_ik", "theta0_deg", "starts", "violations",
                "reached", "units"}
    assert old_keys <= set(d) and {"terms_tried", "advice"} <= set(d)
    assert d["segments"] == 10 and d["terms"] == r.terms and d["torque_names"] == ["T12", "T23", "T34"]
    assert d["terms_tried"][0]["K"] == 1 and d["terms_tried"][0]["error"] == pytest.approx(r.structural_error)
    assert result_dict(r, thesis_arm(), "line", 10, None).keys() == d.keys()
    # without a path name the key is left for the caller (the web app's record) to fill
    assert "path" not in r.to_dict() and d["path"] == "line"


def test_progress_and_events_name_the_order_and_the_start():
    labels, events = [], []
    path, _ = BY_NAME["figure eight"]
    synthesize(thesis_arm(), path, max_terms=2, starts=2, auto=False,
               progress=lambda i, e, t, label="": labels.append(label), events=events.append)
    assert labels and all(lab.startswith("K=") for lab in labels)
    kinds = [e["event"] for e in events]
    assert kinds[0] == "start" and "done" in kinds and "order" in kinds
    orders = [e for e in events if e["event"] == "order"]
    assert [e["K"] for e in orders][:2] == [1, 2]
    done = [e for e in events if e["event"] == "done"]
    assert all(e["error"] <= e["initial_error"] * (1 + 1e-9) for e in done)


def test_failure_when_the_budget_ends_below_the_top_order():
    # the budget ends after K = 1 (no new order after 0.01 s): the advice says the budget
    # stopped below the highest order instead of asking for more terms than were allowed
    path, _ = BY_NAME["figure eight"]
    r = synthesize(thesis_arm(), path, max_terms=6, starts=1, auto=False, time_limit=0.01)
    assert not r.converged and max(t["K"] for t in r.terms_tried) < 6
    assert any("the time budget ended at K = " in a and "before K = 6" in a for a in r.advice)
    assert not any("more Fourier terms" in a for a in r.advice)


def test_failure_says_what_was_tried_and_what_to_try():
    # One term, no automatic starts, one start: the figure eight is missed, and the
    # message lists the error per K and concrete options.
    path, _ = BY_NAME["figure eight"]
    r = synthesize(thesis_arm(), path, max_terms=1, starts=1, auto=False)
    assert not r.converged
    assert "K=1:" in r.message and f"tried {len(r.starts)} starts (the thesis pattern" in r.message
    assert "--segments 40" in r.message and "--max-terms" in r.message
    assert r.advice and all(isinstance(a, str) for a in r.advice)


def test_failure_quotes_the_exact_planners_top_speed():
    # Torque bounds of 0.02 lb*ft and 0.5 s allowed: the exact planner's V* (closed
    # form, T = V^2 tau(s)) gives a lap far longer than 0.5 s, and the advice says so.
    from robopt.planning import max_speed
    path = Line((3.0, -0.5), (1.6, 1.2))
    tm = [0.02, 0.02, 0.02]
    r = synthesize(thesis_arm(), path, segments=10, torque_max=tm, t_max=0.5, max_terms=1,
                   starts=1, auto=False)
    assert not r.converged
    v = max_speed(r.arm, path, torque_max=np.array(tm)).v_max
    assert path.length / v > 0.5
    assert f"V* = {v:.4g} ft/s" in r.message and "--t-max" in r.message


def test_cli_default_auto_order_json_and_progress_lines(tmp_path, capsys):
    # the suite's clockwise circle from the top: one term misses (F 3.5e-4 > the
    # order's target), the automatic order finishes it with more
    f = tmp_path / "circle.toml"
    f.write_text('type = "circle"\ncenter = [2.5, -0.6]\nradius = 0.35\nstart_deg = 90.0\n'
                 'sweep_deg = -360.0\n')
    design = str(EXAMPLES / "thesis-1984.toml")
    rc = main(["synthesize", design, "--path", str(f), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["converged"]
    tried = data["terms_tried"]
    assert tried[0]["K"] == 1 and data["terms"] in [t["K"] for t in tried]
    # the order rose only past orders that missed the target (whether one term reaches it
    # on this circle depends on the starts; the figure eight above always needs more)
    assert all(not t["converged"] for t in tried if t["K"] < data["terms"])
    assert data["structural_error"] <= ACCEPT
    assert all({"K", "error", "seconds"} <= set(t) for t in data["terms_tried"])
    f = tmp_path / "eight.toml"
    f.write_text('type = "expression"\nx = "2.3 + 0.6*sin(u)"\ny = "0.3*sin(2*u)"\n'
                 'u_range = [0.0, 6.283185307179586]\n')
    # fixed K: one order, exit 1 with the advice on stderr-free stdout text
    rc = main(["synthesize", design, "--path", str(f), "--terms", "1", "--starts", "1", "--no-auto"])
    out, err = capsys.readouterr()
    assert rc == 1 and "K=1" in out and "try:" in out
    assert "K=1 start 1" in err  # plain progress lines when stderr is not a terminal
    rc = main(["synthesize", design, "--path", str(f), "--terms", "1", "--starts", "1", "--no-auto",
               "--quiet"])
    assert rc == 1 and capsys.readouterr().err == ""


@pytest.mark.parametrize("argv, field", [
    (["--max-terms", "0"], "max_terms"), (["--t-max", "-1"], "t_max"),
    (["--time-limit", "0"], "time_limit"), (["--terms", "11"], "terms"),
])
def test_cli_bad_new_options_exit_2(argv, field, capsys):
    rc = main(["synthesize", str(EXAMPLES / "thesis-1984.toml"), "--path",
               str(EXAMPLES / "paths" / "line.toml")] + argv)
    err = capsys.readouterr().err
    assert rc == 2 and field in err and "Traceback" not in err


def test_guess_of_a_higher_order_starts_there():
    # A 21-value guess is K = 2 (3 motors x 7): the automatic order starts at K = 2.
    path = Line((3.0, -0.5), (1.6, 1.2))
    g = np.concatenate([np.r_[thesis_guess(1)[:4], 0.01, 30.0, 0.01] for _ in range(3)])
    r = synthesize(thesis_arm(), path, segments=10, guess=g)
    assert r.terms_tried[0]["K"] == 2 and r.starts[0]["guess"] == "user"
    from robopt.errors import InputError
    with pytest.raises(InputError, match="guess"):
        synthesize(thesis_arm(), path, segments=10, guess=np.ones(13))


def test_warm_start_keeps_the_old_terms_and_adds_a_small_one():
    from robopt.synthesis_starts import extend_design, residual_frequency
    x = np.arange(1.0, 13.0)  # n = 3, K = 1: (a0, a, b, c) per motor
    y = extend_design(x, 3, 1, [5.0, 6.0, 7.0], amplitude=0.01).reshape(3, 7)
    np.testing.assert_array_equal(y[:, :4], x.reshape(3, 4))
    np.testing.assert_array_equal(y[:, 5], [5.0, 6.0, 7.0])
    # epsilon = 1 % of the motor's largest amplitude |a| or |c|
    np.testing.assert_allclose(y[:, 4], 0.01 * np.array([4.0, 8.0, 12.0]))
    # the residual's frequency: a sampled sinusoid at 9 rad/s (on the grid) is found exactly
    t = np.linspace(0.0, 2 * np.pi / 3, 21)  # span 2.09 s: the grid holds 0.5..6 x 3 rad/s
    grid = np.linspace(0.5, 6.0, 45) * 3.0
    k = int(np.argmin(np.abs(grid - 9.0)))
    R = np.column_stack([0.3 * np.cos(grid[k] * t + 0.4), 0.1 * np.sin(grid[k] * t)])
    assert residual_frequency(t, R) == pytest.approx(grid[k], rel=1e-12)


def test_failure_on_a_path_that_wiggles_between_its_points_says_so():
    # 300 points of an S (x = 2 + 0.5 s, y = 0.3 sin 2 pi s) digitised with 3 mm / 6 mm of
    # noise: the spline through them wiggles, 2.2 times the S's length, and no smooth motion
    # meets the points the structural error takes at equal lengths along it. The advice
    # comes first and names both lengths: the path's, and that of a smooth curve through
    # its 21 desired points, within 2 % of the clean S's (quadrature: the noise moves the
    # 21 points by ~6 mm each); a smooth path that is missed gets no such advice
    import re

    from scipy.integrate import quad

    from robopt.paths import SplinePath
    rng = np.random.default_rng(17)
    s = np.linspace(0.0, 1.0, 300)
    pts = np.column_stack([2.0 + 0.5 * s + 0.003 * rng.standard_normal(300),
                           0.3 * np.sin(2 * np.pi * s) + 0.006 * rng.standard_normal(300)])
    path = SplinePath(pts)
    clean = quad(lambda t: np.hypot(0.5, 0.6 * np.pi * np.cos(2 * np.pi * t)), 0.0, 1.0)[0]
    r = synthesize(thesis_arm(), path, max_terms=1, starts=1, auto=False)
    assert not r.converged
    tip = r.advice[0]
    m = re.match(r"the path is ([\d.]+) times as long as a smooth curve through its 21 desired "
                 r"points \(([\d.]+) against ([\d.]+) ft\): it wiggles between them", tip)
    assert m, tip
    total, smooth = float(m.group(2)), float(m.group(3))
    assert total == pytest.approx(ArcLengthTable(path).total, rel=1e-3)  # 4 digits printed
    assert smooth == pytest.approx(clean, rel=0.02)
    assert total / smooth > 2.0 and "smoothing" in tip
    figure_eight, _ = BY_NAME["figure eight"]
    r = synthesize(thesis_arm(), figure_eight, max_terms=1, starts=1, auto=False)
    assert not r.converged and not any("wiggles" in a for a in r.advice)


def test_the_order_stops_rising_once_the_bar_is_met_and_two_orders_gain_little():
    # stalled(history, converged, bar): the best F after each order of pass 1; it stops when
    # the best meets the bar and is more than (1 - STALL_GAIN) of what it was two orders ago
    from robopt.synthesis import STALL_GAIN, stalled
    bar = 1e-3
    settled = [3.5e-4, 3.1e-4, 3.1e-4, 3.1e-4]  # the web circle's: 11 % over K = 1..3, then none
    assert not stalled(settled[:2], True, bar) and not stalled(settled[:3], True, bar)
    assert stalled(settled, True, bar)
    assert not stalled([3.5e-4, 3.1e-4, 3.5e-4 * (1 - STALL_GAIN) * 0.999], True, bar)  # gained 10 %
    assert stalled([3.5e-4, 3.1e-4, 3.5e-4 * (1 - STALL_GAIN) * 1.001], True, bar)
    assert not stalled([2e-3, 2e-3, 2e-3], True, bar)  # above the bar: the search goes on
    assert not stalled(settled, False, bar)  # a best that did not converge


def test_the_best_start_above_the_target_is_restarted_while_it_gains():
    # one term cannot trace the figure eight: every order's best start stops above the
    # target, and is restarted from where it stopped (RESTARTS at most, each after one that
    # gained RESTART_GAIN or more); the result is the best start of all
    from robopt.synthesis import RESTART_GAIN, RESTARTS
    path, _ = BY_NAME["figure eight"]
    r = synthesize(thesis_arm(), path, terms=1, auto=False, starts=2)
    labels = [s["guess"] for s in r.starts]
    first = labels.index("the best so far, restarted")
    n = 1
    while first + n < len(labels) and labels[first + n] == "the best so far, restarted":
        n += 1
    assert first == 2 and 1 <= n <= RESTARTS  # after the two starts: the thesis pattern and x2
    assert "the best so far, restarted" not in labels[first + n:]  # (then the continuation)
    chain = [min(s["error"] for s in r.starts[:first])] + [s["error"] for s in r.starts[first:first + n]]
    for before, after in zip(chain[:-2], chain[1:-1]):  # every restart but the last gained
        assert after <= (1 - RESTART_GAIN) * before
    again = r.starts[first:first + n]
    assert n == RESTARTS or chain[-1] > (1 - RESTART_GAIN) * min(chain[:-1]) or again[-1]["cut_short"]
    assert not any(s["cut_short"] for s in again[:-1])  # ... and the last did not, or was cut short
    on_20 = [s["error"] for s in r.starts if s["segments"] == 20]
    assert r.structural_error == pytest.approx(min(on_20), rel=1e-12)


def test_a_36_gon_converges_by_default():
    # session 8: a 36-sided polygon (no corner: 10 deg per vertex) met the bar at K = 2 in
    # one run and not in the next (F 0.40): its K = 2 start stopped by ftol at F 1.22 or
    # at 3e-6 from the same start point, the trajectory turning on an ulp (MINPACK's sums
    # depend on memory alignment). The restart of the best start takes it on (1.22 -> 1.16
    # -> 2.8e-6); the default synthesis meets the bar, by the re-simulation
    from robopt.paths import Polyline
    a = np.linspace(0.0, 2 * np.pi, 37)[:-1]
    path = Polyline(np.column_stack((2.2 + 0.3 * np.cos(a), 0.3 + 0.3 * np.sin(a))), closed=True)
    r = synthesize(thesis_arm(), path)
    check_converged(r, path)
