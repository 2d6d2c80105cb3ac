"""Synthesis in strokes between a path's corners (issue #12, robopt.synthesis_strokes):
the piecewise Fourier model and its integration, the path's pieces, and the default
synthesis of the corners suite's 10-tooth zig-zag (20 strokes), which no single
Fourier model up to K = 10 follows (best F 0.34 ft^2 before the strokes).

The zig-zag's result is checked by the independent re-simulation of
tests/suites/synthesis_paths.resimulated_error (robopt.simulate on 40001 equal time
steps, chord lengths, linear interpolation), against issue #12's bar 1e-3 ft^2.
"""

import json

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.kinematics import end_effector, jacobian
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, ExpressionPath, PathPiece, Polyline
from robopt.simulate import simulate, simulate_to_lengths
from robopt.synthesis import synthesize, thesis_guess
from robopt.synthesis_starts import path_corners
from robopt.synthesis_strokes import stroke_knots
from robopt.torque import FourierTorque, PiecewiseFourierTorque

from suites.synthesis_corners import CORNERS
from suites.synthesis_paths import ACCEPT, assert_resimulation_agrees, resimulated_error

ZIGZAG = next((path, arm) for name, path, arm in CORNERS if name.startswith("zig-zag 10 teeth"))


def _shifted(x, n, t1):
    """The Fourier model x seen from time t1 on (closed form: a cos b(t + t1) + c sin b(t + t1)
    = (a cos bt1 + c sin bt1) cos bt + (c cos bt1 - a sin bt1) sin bt)."""
    P = np.asarray(x, dtype=float).reshape(n, -1).copy()
    for k in range((P.shape[1] - 1) // 3):
        a, b, c = P[:, 1 + 3 * k].copy(), P[:, 2 + 3 * k], P[:, 3 + 3 * k].copy()
        P[:, 1 + 3 * k] = a * np.cos(b * t1) + c * np.sin(b * t1)
        P[:, 3 + 3 * k] = c * np.cos(b * t1) - a * np.sin(b * t1)
    return FourierTorque(tuple(P.ravel()), n)


def test_a_model_cut_into_pieces_moves_the_arm_as_the_whole():
    # one K = 2 model, cut at 0.3 s and 0.55 s into three pieces on their own clocks:
    # the same torques (trigonometric identity), so the same motion to the integrator's
    # tolerance, sampled by time and by path length
    arm = thesis_arm()
    x = 0.5 * thesis_guess(3, 2)
    whole = FourierTorque(tuple(x), 3)
    cut = PiecewiseFourierTorque((whole, _shifted(x, 3, 0.3), _shifted(x, 3, 0.55)), (0.3, 0.25, 1.0))
    assert np.allclose(cut.starts, [0.0, 0.3, 0.55])
    t = np.linspace(0.0, 1.2, 61)
    assert np.allclose(cut(t), whole(t), atol=1e-12)
    a, b = simulate(arm, whole, at=t), simulate(arm, cut, at=t)
    assert np.abs(a.theta - b.theta).max() < 1e-8 and np.abs(a.path_length - b.path_length).max() < 1e-8
    lengths = np.linspace(0.0, 0.9 * a.path_length[-1], 11)
    sa, oka = simulate_to_lengths(arm, whole, lengths, 2.0, rtol=1e-11, atol=1e-13)
    sb, okb = simulate_to_lengths(arm, cut, lengths, 2.0, rtol=1e-11, atol=1e-13)
    assert oka and okb and np.abs(sa.t - sb.t).max() < 1e-9


def test_piecewise_model_round_trip_and_bad_input():
    m = FourierTorque(tuple(thesis_guess(3, 1)), 3)
    pw = PiecewiseFourierTorque((m, m), (0.2, 0.4))
    again = PiecewiseFourierTorque.from_dict(pw.to_dict(), 3)
    assert again == pw and [p["terms"] for p in pw.to_dict()] == [1, 1]
    with pytest.raises(InputError, match="durations"):
        PiecewiseFourierTorque((m, m), (0.2, -1.0))
    with pytest.raises(InputError, match="duration"):
        PiecewiseFourierTorque.from_dict([{"x": list(m.x)}], 3)
    with pytest.raises(InputError, match="pieces"):
        PiecewiseFourierTorque.from_dict([], 3)


def test_path_pieces_between_corners_add_up_to_the_path():
    # a polyline's strokes are its sides: lengths exact (closed form), points the parent's
    pts = [(2.0, 0.0), (2.4, 0.3), (2.4, -0.2), (1.9, -0.4)]
    path = Polyline(pts)
    table = ArcLengthTable(path)
    knots = stroke_knots(table.total, path_corners(table))
    sides = np.hypot(*np.diff(np.array(pts), axis=0).T)
    assert np.allclose(np.diff(knots), sides, atol=1e-9)
    u = table.u_of_s(knots)
    for j in range(3):
        piece = PathPiece(path, u[j], u[j + 1], offset=(0.0, 0.25))
        assert np.isclose(ArcLengthTable(piece).total, sides[j], atol=1e-9)
        assert np.allclose(piece.start, np.add(pts[j], (0.0, 0.25)), atol=1e-9)
        assert np.allclose(piece.end, np.add(pts[j + 1], (0.0, 0.25)), atol=1e-9)
    with pytest.raises(InputError, match="piece"):
        PathPiece(path, 0.5, 0.5)


def test_a_piece_keeps_every_corner_of_its_parent_wherever_it_begins(tmp_path):
    # the rest of a web keyhole after a launch (robopt.synthesis_launch.rest_of_path) lost
    # its first corner for 158 of 2001 launch lengths: the piece's breakpoint mapped back
    # to the parent missed the join by an ulp, where both one-sided tangents are the next
    # segment's. The keyhole as a drawing in mm (LINE, LINE, ARC, LINE; 0.1 ft bottom side,
    # 0.35 ft slot sides, r 0.15 ft, slot half-width 0.05 ft): its 3 interior corners at
    # 0.1, 0.45 and 0.45 + r (2 pi - 2 asin(w / r)) ft (closed form), moved by an offset as
    # the web keyhole was, on a piece of it from every start s0 in [0.001, 0.009] ft
    import ezdxf
    from robopt.paths import path_from_dict
    ft = 304.8
    cx, cy, r, w, h = 2.6 * ft, -0.8 * ft, 0.15 * ft, 0.05 * ft, 0.35 * ft  # mm
    a = np.degrees(np.arcsin(w / r))
    yc = r * np.cos(np.radians(a))
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_line((cx + w, cy - yc - h), (cx - w, cy - yc - h))
    msp.add_arc((cx, cy), r, -90 + a, 270 - a)
    msp.add_line((cx - w, cy - yc - h), (cx - w, cy - yc))
    msp.add_line((cx + w, cy - yc), (cx + w, cy - yc - h))
    doc.saveas(tmp_path / "keyhole.dxf")
    path = path_from_dict({"type": "dxf", "file": "keyhole.dxf", "offset": [-0.4, 0.8]},
                          base_dir=str(tmp_path))
    table = ArcLengthTable(path)
    want = np.array([0.1, 0.45, 0.45 + 0.15 * (2 * np.pi - 2 * np.radians(a))])
    assert np.allclose(path_corners(table), want, atol=1e-9)
    lost = []
    for s0 in np.linspace(0.001, 0.009, 201):  # (without the fix: 16 of these 201 lost one)
        u0 = float(table.u_of_s(np.array([s0]))[0])
        corners = path_corners(ArcLengthTable(PathPiece(path, u0, 1.0, offset=(0.0, 0.005))))
        if corners.shape != want.shape or not np.allclose(corners, want - s0, atol=1e-9):
            lost.append(s0)
    assert not lost, f"{len(lost)} pieces lost a corner, the first from s0 = {lost[0]}"


@pytest.fixture(scope="module")
def zigzag():
    path, arm = ZIGZAG
    return path, synthesize(arm, path)


def test_the_zig_zag_is_synthesised_in_strokes_and_meets_the_bar(zigzag):
    path, r = zigzag
    assert r.converged and r.pieces and r.x is None
    assert len(r.pieces) == path_corners(ArcLengthTable(path)).size + 1 == 20
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)
    assert any(t["phase"].startswith("strokes") for t in r.terms_tried)
    # the last point is reached as the last stroke ends: the path length there, re-simulated
    # to 1e-11, is the path's within 1e-4 ft (1.4 % of the bar's rms point error, sqrt(1e-3 /
    # 21) = 0.007 ft; measured 1e-6). In time only to 0.05 s: the tool creeps in to the end
    # (0.01-0.02 ft/s), so the 1e-8 re-simulation's ~1e-5 ft in path length moves the
    # reported instant by a few ms
    last = r.pieces[-1]
    end = simulate(r.arm, r.torque_model(), at=[last["t_start"] + last["duration"]], rtol=1e-11, atol=1e-13)
    assert abs(end.path_length[-1] - ArcLengthTable(path).total) <= 1e-4
    assert r.times[-1] == pytest.approx(last["t_start"] + last["duration"], abs=0.05)


def test_the_strokes_arrive_at_the_corners_nearly_at_rest(zigzag):
    # the end-speed residual: at each join the re-simulated speed is a small fraction of
    # the stroke's mean speed (length / duration), and the strokes are continuous (one
    # motion: the joins' states come from the integration itself)
    path, r = zigzag
    model = r.torque_model()
    joins = np.array([p["t_start"] + p["duration"] for p in r.pieces])
    sim = simulate(r.arm, model, at=joins, rtol=1e-11, atol=1e-13)
    v = np.einsum("kij,kj->ki", jacobian(r.arm, sim.theta), sim.omega)
    speed = np.hypot(*v.T)
    mean = np.array([(s["s_end"] - s["s_start"]) / p["duration"] for s, p in zip(r.strokes, r.pieces)])
    assert np.all(speed <= 0.2 * mean), (speed / mean).max()
    # ... and the links are nearly still too: the self-motion (joint rates that leave the
    # tool still: the Jacobian's null space, times the mean link length 1.17 ft) is a
    # small fraction of the mean speed as well
    own = np.array([np.linalg.norm(w - np.linalg.pinv(J) @ (J @ w)) * r.arm.lengths.mean()
                    for J, w in zip(jacobian(r.arm, sim.theta), sim.omega)])
    assert np.all(own <= 0.2 * mean), (own / mean).max()
    # the joins lie on the corners: within 0.02 ft, 3 x the bar's rms point error
    # (sqrt(1e-3 / 21) = 0.007 ft)
    table = ArcLengthTable(path)
    corners = path.point(table.u_of_s(np.array([s["s_end"] for s in r.strokes])))
    assert np.abs(end_effector(r.arm, sim.theta) - corners).max() < 0.02


def test_the_json_record_of_a_model_in_strokes(zigzag):
    path, r = zigzag
    d = json.loads(json.dumps(r.to_dict(), default=lambda o: o.tolist()))
    assert d["model"] == "strokes" and d["x"] is None and len(d["pieces"]) == 20
    assert [p["terms"] for p in d["pieces"]] == [s["terms"] for s in d["strokes"]]
    rebuilt = PiecewiseFourierTorque.from_dict(d["pieces"], 3)
    assert rebuilt == r.torque_model()
    one = synthesize(thesis_arm(), Polyline([(2.0, 0.0), (2.3, 0.3)]))
    assert one.to_dict()["model"] == "fourier" and "pieces" not in one.to_dict()


def test_cli_prints_each_stroke_and_no_strokes_gives_one_model(zigzag, tmp_path, capsys, monkeypatch):
    import tomli_w

    import robopt.cli.synthesize as cli_syn
    from robopt.cli import main
    from robopt.model import arm_to_dict
    from robopt.paths import dumps_path
    path, r = zigzag
    design, pfile = tmp_path / "d.toml", tmp_path / "p.toml"
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm())))
    pfile.write_text(dumps_path(path))
    seen = {}

    def fake(arm, p, **kw):
        seen.update(kw)
        return r
    monkeypatch.setattr(cli_syn, "synthesize", fake)
    assert main(["synthesize", str(design), "--path", str(pfile), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "in 20 strokes" in out and out.count(" stroke ") >= 20 and seen["strokes"] is True
    main(["synthesize", str(design), "--path", str(pfile), "--quiet", "--no-strokes"])
    capsys.readouterr()
    assert seen["strokes"] is False


def test_report_of_a_model_in_strokes_animates_and_lists_the_strokes(zigzag, tmp_path):
    # the report re-simulates the pieces for the animation (no analysis series in the
    # record) and lists each stroke's model; the animation's arm ends where the
    # synthesis's last generated point is
    from PIL import Image

    from robopt.model import arm_to_dict
    from robopt.report import build_report
    from robopt.report.animation import motion_of
    from robopt.report.content import parts_of
    path, r = zigzag
    syn = json.loads(json.dumps(r.to_dict(), default=lambda o: o.tolist()))
    rec = {"id": 7, "kind": "synthesis", "status": "done", "result": syn,
           "design": {"name": "arm", "version": 1, "data": arm_to_dict(thesis_arm())},
           "cpu": {"synthesis": 1.0}, "summary": {}, "params": {"segments": 20}}
    text = build_report(rec, tmp_path, frames=6).read_text()
    assert "in 20 strokes between the path's corners" in text
    assert Image.open(tmp_path / "animation.gif").n_frames == 6
    arm, ft, fth, pen = motion_of(parts_of(rec), frames=6)
    assert np.abs(pen[-1, 1:] - r.generated[-1]).max() < 1e-3


def test_strokes_on_a_two_link_arm_start_from_its_exact_motions():
    # two links, a 5-tooth zig-zag: the strokes' exact-motion starts (the pair in closed
    # form) begin where the arm is, the stroke moved by the stroke before's end error;
    # before that fix only the first stroke had them and the run failed (F 0.032 ft^2)
    from robopt.model import Arm, Link

    from suites.synthesis_corners import zig_zag
    arm = Arm(links=(Link(length=1.5, mass=0.5, inertia=0.1, cg=0.75),
                     Link(length=1.2, mass=0.3, inertia=0.05, cg=0.6)), units="ft-slug-s")
    path = Polyline(zig_zag((1.4, -0.5), 5, 0.14, 0.25))
    r = synthesize(arm, path)
    assert r.converged and len(r.pieces) == 10
    assert all(p["x"] and len(p["x"]) == 2 * (1 + 3 * p["terms"]) for p in r.pieces)
    assert sum("closed form" in s["guess"] for s in r.starts if s.get("stroke", 0) > 0) >= 5
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)


#: a zig-zag on a fabric at 1 ft/s whose first side runs against the fabric
ZIGZAG_WEB = Polyline([[1.9 + 0.1 * k, (0.15 if k % 2 else -0.15)] for k in range(9)], frame="web")
ZIGZAG_WEB_ARM = thesis_arm().with_(web_speed=1.0)


def test_on_the_web_from_rest_the_advice_names_the_hook_and_the_rates_that_remove_it():
    # a zig-zag on a fabric at 1 ft/s whose first stroke runs against the fabric: from rest
    # the tool starts at 1 ft/s relative to the fabric, along (0, -1), while the first side
    # runs along (0.1, 0.3): arccos(-0.3 / sqrt(0.1)) = 161.6 deg, printed "162"; the advice
    # gives the initial joint rates that make the tool move with the fabric: J(θ0) ω = (0, V)
    # (a failure that does not depend on the machine's speed: one model of one term for
    # the zig-zag's 7 corners, no strokes; session 12: with strokes the default search now
    # finishes it within a 1 s budget)
    import re
    r = synthesize(ZIGZAG_WEB_ARM, ZIGZAG_WEB, time_limit=1.0, strokes=False, max_terms=1)
    assert not r.converged
    tip = next(t for t in r.advice if t.startswith("the arm starts at rest while the fabric moves"))
    assert "162 deg off the path's first direction" in tip
    theta = np.radians([float(v) for v in re.search(r"theta_deg = ([-\d., e]+), omega", tip).group(1).split(",")])
    omega = np.array([float(v) for v in re.search(r"omega = ([-\d., e]+) rad/s", tip).group(1).split(",")])
    assert np.allclose(theta, r.arm.theta0, atol=1e-3)
    v = jacobian(ZIGZAG_WEB_ARM, theta)[0] @ omega
    assert np.allclose(v, [0.0, 1.0], atol=2e-3)  # the printed 4 digits


def test_when_the_strokes_after_the_launch_run_out_the_advice_says_at_which(monkeypatch):
    # the strokes after the web's launch end without a motion for the whole rest (their
    # budget spent at the third of the rest's 8 strokes: stubbed, so that it does not depend
    # on the machine's speed): the run is not converged and the advice says where it ended
    import robopt.synthesis_strokes as SS
    calls = []

    def ran_out(setup, corners, **kw):
        calls.append(corners.size)
        return None, [{}, {}]
    monkeypatch.setattr(SS, "synthesize_strokes", ran_out)
    r = synthesize(ZIGZAG_WEB_ARM, ZIGZAG_WEB, time_limit=1.0, max_terms=1)
    assert calls and not r.converged
    assert any(f"in strokes after a launch the budget (1 s) ended at stroke 3 of {calls[0] + 1}" in t
               for t in r.advice)


def test_strokes_only_on_the_web_each_stroke_drawn_where_the_fabric_has_carried_it():
    # a zig-zag on a fabric at 0.5 ft/s, strokes straight away (strokes="only"): stroke j
    # begins at t_j, when the fabric has moved 0.5 t_j ft; the independent re-simulation
    # measures the points relative to the web from the global time and agrees
    path = Polyline([[2.25 + (0.06 if k % 2 else -0.06), 0.6 - 0.15 * k] for k in range(9)], frame="web")
    arm = thesis_arm().with_(web_speed=0.5)
    r = synthesize(arm, path, strokes="only")
    # from rest on the moving web the strokes follow a launch (test_synthesis_launch.py)
    assert r.converged and len(r.pieces) == 9 and r.pieces[0]["launch"]
    assert r.terms_tried[-1]["phase"] == "launch + strokes (9)"
    assert not any(t["phase"] in ("starts", "warm", "all starts") for t in r.terms_tried)  # no single model
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)
    assert r.pieces[-1]["t_start"] > 1.0  # the fabric moved > 0.5 ft meanwhile: the offset matters


def test_strokes_only_needs_corners_and_the_automatic_search(tmp_path, capsys):
    import tomli_w

    from robopt.cli import main
    from robopt.model import arm_to_dict
    from robopt.paths import Circle, dumps_path
    with pytest.raises(InputError, match="corners to split at"):  # a circle: no corner, no bend
        synthesize(thesis_arm(), Circle(center=(2.2, 0.4), radius=0.45), strokes="only")
    with pytest.raises(InputError, match="automatic order"):
        synthesize(thesis_arm(), ZIGZAG[0], strokes="only", terms=2)
    with pytest.raises(InputError, match="'only'"):
        synthesize(thesis_arm(), ZIGZAG[0], strokes="yes")
    design, pfile = tmp_path / "d.toml", tmp_path / "p.toml"
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm())))
    pfile.write_text(dumps_path(ZIGZAG[0]))
    with pytest.raises(SystemExit) as ex:  # argparse's refusal: one line, exit 2
        main(["synthesize", str(design), "--path", str(pfile), "--strokes-only", "--no-strokes"])
    assert ex.value.code == 2 and "not allowed with" in capsys.readouterr().err


def test_a_stroke_that_meets_its_share_of_the_bar_tries_no_higher_order():
    # session 11: a stroke aims at its share of the search's own target (order_tol, here
    # 16 (1e-3 S / 20)^2 x 21 = 3.0e-7 ft^2 with accept 1e-3) and, before, climbed to K = 2
    # and 3 for it (measured on this L: the second stroke at K = 2; a 5-point star's last
    # stroke spent 15 s on K = 2 and 3 that no start reached, its whole path already at
    # F 1.0e-4); once its best meets its share of the bar (1e-3 ft^2, and the rms tolerance:
    # synthesize's stroke_bar) it ends at that order: every start here is K = 1
    path = Polyline([(2.0, -0.3), (2.3, -0.3), (2.3, 0.0)])
    r = synthesize(thesis_arm(), path, strokes="only", accept=1e-3)
    order_tol = 16 * (1e-3 * ArcLengthTable(path).total / 20) ** 2 * 21
    assert r.converged and len(r.pieces) == 2
    assert order_tol < r.structural_error <= ACCEPT  # (the aim not met: the rule ended it)
    assert {s["terms"] for s in r.starts} == {1}
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)


def test_strokes_under_torque_bounds_keep_every_stroke_within_them():
    # |T| <= 12 lb ft on every motor, a 4-tooth zig-zag in strokes: each stroke's constrained
    # phase keeps its model inside the bound; checked here on the piecewise model itself on
    # a 20001-point grid (the model is exactly what the motors would play)
    from suites.synthesis_corners import zig_zag
    path = Polyline(zig_zag((1.5, -0.9), 4, 0.14, 0.25))
    r = synthesize(thesis_arm(), path, torque_max=[12.0] * 3, strokes="only")
    assert r.converged and len(r.pieces) == 8 and r.violations.get("torque", 1.0) == 0.0
    t = np.linspace(0.0, r.times[-1], 20001)
    assert np.abs(r.torque_model()(t)).max() <= 12.0
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT


def test_cli_simulate_plays_a_synthesis_record_in_strokes(zigzag, tmp_path, capsys):
    # robopt simulate --synthesis RESULT.json: the record's pieces from its initial angles;
    # sampled at the record's times, the end effector is on the record's generated points
    # (two integrations of the same model at 1e-8 and 1e-10 tolerances)
    import tomli_w

    from robopt.cli import main
    from robopt.model import arm_to_dict
    path, r = zigzag
    design, rec = tmp_path / "d.toml", tmp_path / "r.json"
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm())))
    rec.write_text(json.dumps(r.to_dict(), default=lambda o: o.tolist()))
    times = ",".join(repr(float(t)) for t in r.times)
    assert main(["simulate", str(design), "--synthesis", str(rec), "--at", times, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["torque_model"]["type"] == "strokes" and len(out["torque_model"]["pieces"]) == 20
    assert np.abs(np.array(out["ee"]) - r.generated).max() < 1e-6
    rec.write_text(json.dumps({"x": None, "times": [0, 1]}))
    assert main(["simulate", str(design), "--synthesis", str(rec)]) == 2
    assert "'x' or 'pieces'" in capsys.readouterr().err


FINE_WAVE = ExpressionPath("1.8 + 0.8*u", "0.03*sin(16*3.141592653589793*u)")


def test_a_waves_bends_are_its_crests():
    # y = 0.03 sin(16 pi u), x = 1.8 + 0.8 u: the curvature's maxima are the 16 crests, at
    # x = 1.8 + 0.8 (2k + 1) / 32 where |y| = 0.03 (closed form); between two the tangent
    # turns 2 atan(0.03 * 16 pi / 0.8) = 124 deg >= BEND_TURN_DEG, but only 62 deg from the
    # start to the first: the bends are crests 2-16 (to the 4001-sample grid, 3.2e-4 ft).
    # A circle's constant curvature has no bend
    from robopt.paths import Circle
    from robopt.synthesis_starts import path_bends
    table = ArcLengthTable(FINE_WAVE)
    p = table.point_at_s(path_bends(table))
    assert p.shape == (15, 2)
    assert np.allclose(p[:, 0], 1.8 + 0.8 * (2 * np.arange(1, 16) + 1) / 32, atol=3.2e-4)
    assert np.allclose(np.abs(p[:, 1]), 0.03, atol=1e-5)
    assert path_bends(ArcLengthTable(Circle((2.2, 0.0), 0.3))).size == 0


def test_a_wave_of_equally_tight_crests_and_troughs_bends_at_its_maxima():
    # a pie-crust edge: a closed spline through 60 points of r = 0.22 (1 + 0.08 sin 10u), six
    # per wave — its |curvature| 21-31 /ft nearly all along (median 21, so no maximum is
    # 2 x the median), 5.4 turns at its median curvature (>= WAVY_TURNS = 3): its bends are
    # the maxima above the median at least BEND_TURN_DEG of turning apart, so it is solved
    # in strokes like a wave (session 12: one model K = 6 missed the bar, F 1.2e-3 in 24 s)
    from robopt.paths import Circle, SplinePath
    from robopt.synthesis_starts import BEND_TURN_DEG, path_bends
    u = 2 * np.pi * np.arange(60) / 60
    r = 0.22 * (1 + 0.08 * np.sin(10 * u))
    table = ArcLengthTable(SplinePath(np.column_stack([2.7 + r * np.cos(u), 0.9 + r * np.sin(u)]),
                                      closed=True))
    s = np.linspace(0.0, table.total, 4001)
    k = np.abs(table.curvature_at_s(s))
    assert k.max() < 2 * np.median(k) and np.median(k) * table.total > 3 * 2 * np.pi  # the premise
    bends = path_bends(table)
    # the turning between bends (and from the start) at least BEND_TURN_DEG; some 1680 deg
    # in all, so at most 16 bends, and at least 8 (a strokes' path: BENDS_MIN)
    turn = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    at = np.interp(bends, s, turn)
    assert 8 <= bends.size <= 16
    assert np.all(np.diff(np.concatenate([[0.0], at])) >= np.radians(BEND_TURN_DEG) - 1e-9)
    assert np.all(np.interp(bends, s, k) >= np.median(k))
    # a circle (constant curvature, one turn) and an ellipse keep theirs: none, and one — the
    # far end of its major axis (the near one is its start, with no turning before it)
    assert path_bends(ArcLengthTable(Circle((2.2, 0.0), 0.3))).size == 0
    from robopt.paths import Ellipse
    assert path_bends(ArcLengthTable(Ellipse((2.2, 0.0), (0.4, 0.15)))).size == 1


def test_local_maxima_are_scipy_find_peaks_with_a_height():
    # robopt.synthesis_starts.local_maxima stands in for scipy.signal.find_peaks(x,
    # height=h)[0] (its import cost 0.5 s a run): the same indices, on random samples rounded
    # to a few values so that plateaus (their middle, rounded down), plateaus at the ends and
    # equal neighbours occur, and on the edge cases
    from scipy.signal import find_peaks
    from robopt.synthesis_starts import local_maxima
    rng = np.random.default_rng(12)
    for n in (1, 2, 3, 4, 7, 50, 400):
        for _ in range(40):
            x = np.round(rng.random(n) * 4) / 4
            for h in (-1.0, 0.5, 0.75, 1.0):
                assert np.array_equal(local_maxima(x, h), find_peaks(x, height=h)[0]), (x, h)
    assert local_maxima(np.array([0.0, 1.0, 1.0, 1.0, 1.0, 0.0]), 0.0).tolist() == [2]
    assert local_maxima(np.array([0.0, 1.0, 1.0]), 0.0).size == 0  # (a plateau at the end)


def test_a_fine_wave_is_synthesised_in_strokes_resting_at_its_crests():
    # 8 periods over 0.8 ft, 2.5 user points a period: one model up to K = 6 missed the bar
    # (F 0.011 ft^2, exit 1; with 40 or 64 segments too); in strokes resting at its 15 bends
    # it meets it, by the independent re-simulation. (With 4 x the default search: by
    # default its 16 strokes take 10-12 s of CPU of their 12 on a machine 1.4-1.8 x slower
    # than the first, and ran out in 1 run of 3; with 2 x they missed in 1 run of 2)
    from robopt.synthesis_starts import path_bends
    r = synthesize(thesis_arm(), FINE_WAVE, time_limit=40.0)
    table = ArcLengthTable(FINE_WAVE)
    assert r.converged and len(r.pieces) == path_bends(table).size + 1 == 16
    assert np.allclose([s["s_end"] for s in r.strokes[:-1]], path_bends(table), atol=1e-9)
    e, g = resimulated_error(r, FINE_WAVE, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)


def test_strokes_that_meet_the_bar_past_the_deadline_end_the_search(monkeypatch):
    # the fine wave's strokes meet the bar (1e-3 ft^2) but, with accept 1e-3, not the search's
    # own target (16 (1e-3 S / 20)^2 x 21 = 5.4e-7 ft^2): before, the climb went on with a
    # warm start of the single model after them, whatever the time (its first start always
    # runs). The budget clock is moved past every deadline as soon as the strokes end: the
    # search ends with them
    from robopt import synthesis as S
    real, after = S.budget_clock, []
    monkeypatch.setattr(S, "budget_clock", lambda: real() + (1e6 if after else 0.0))

    def events(e):
        if e.get("event") == "order" and str(e.get("phase", "")).startswith("strokes"):
            after.append(e["error"])
    r = synthesize(thesis_arm(), FINE_WAVE, time_limit=20.0, accept=1e-3, events=events)
    assert after and r.converged and r.structural_error <= ACCEPT
    assert 16 * (1e-3 * ArcLengthTable(FINE_WAVE).total / 20) ** 2 * 21 < r.structural_error
    assert r.terms_tried[-1]["phase"].startswith("strokes")


def rounded_triangle_dxf(tmp_path):
    """A rounded triangle as a drafter draws it: one closed LWPOLYLINE in cm (INSUNITS 5),
    circumradius 12 cm, its three corners rounded by 120 deg arcs of 2.5 cm (0.082 ft,
    less than a segment, 0.128 ft) as bulges tan(120 deg / 4), at (2.0, 0.8) ft."""
    import ezdxf
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 5
    pts, b = [], np.tan(np.radians(120.0) / 4)
    for k in range(3):
        a = np.pi / 2 + k * 2 * np.pi / 3
        c = 12.0 * np.array([np.cos(a), np.sin(a)])
        p1 = c + 2.5 * np.array([np.cos(a - np.pi / 3), np.sin(a - np.pi / 3)])
        p2 = c + 2.5 * np.array([np.cos(a + np.pi / 3), np.sin(a + np.pi / 3)])
        pts += [(*p1, 0.0, 0.0, b), (*p2, 0.0, 0.0, 0.0)]
    doc.modelspace().add_lwpolyline(pts, format="xyseb", close=True)
    doc.saveas(tmp_path / "tri.dxf")
    from robopt.paths import path_from_dict
    return path_from_dict(dict(type="dxf", file="tri.dxf", offset=[2.0, 0.8]), base_dir=str(tmp_path))


def test_a_smooth_path_with_few_tight_bends_falls_back_to_strokes_at_them(tmp_path):
    # session 8: no corner (the arcs are tangent to the sides), 3 bends (the arcs); one
    # model stuck at F 0.038 ft^2 over K = 2..4, exit 1. Once an order gains less than
    # STALL_GAIN above the bar, strokes resting at the bends meet it (re-simulated)
    from robopt.synthesis import stuck
    from robopt.synthesis_starts import path_bends
    path = rounded_triangle_dxf(tmp_path)
    table = ArcLengthTable(path)
    assert path_corners(table).size == 0 and path_bends(table).size == 3
    r = synthesize(thesis_arm(), path)
    assert r.converged and r.terms_tried[-1]["phase"] == "strokes (4)"
    assert stuck(list(np.minimum.accumulate([t["error"] for t in r.terms_tried[:-1]])), ACCEPT)
    assert np.allclose([s["s_end"] for s in r.strokes[:-1]], path_bends(table), atol=1e-9)
    e, g = resimulated_error(r, path, 20)
    assert e <= ACCEPT
    assert_resimulation_agrees(r, e, g)


def test_without_strokes_a_stuck_climb_goes_on(monkeypatch):
    # session 9: a pocket 0.7 x 0.55 ft with 0.12 ft rounds (a smooth path with 3 bends):
    # one model at F 0.0206, 0.0195 ft^2 for K = 1, 2 — stuck (STALL_GAIN) above the bar.
    # The stuck rule stops the climb only where strokes at the bends wait; with
    # --no-strokes it stopped at K = 2 after 4 s (exit 1, budget unspent), where K = 4
    # meets the bar
    from robopt.paths import path_from_dict
    from robopt.synthesis_starts import path_bends
    cx, cy, X, Y, r = 1.9, 1.1, 0.35, 0.275, 0.12
    line = lambda a, b: dict(type="line", start=list(a), end=list(b))
    arc = lambda c, st: dict(type="arc", center=list(c), radius=r, start_deg=st, sweep_deg=90.0)
    path = path_from_dict(dict(type="composite", closed=True, segments=[
        line((cx + X, cy), (cx + X, cy + Y - r)), arc((cx + X - r, cy + Y - r), 0.0),
        line((cx + X - r, cy + Y), (cx - X + r, cy + Y)), arc((cx - X + r, cy + Y - r), 90.0),
        line((cx - X, cy + Y - r), (cx - X, cy - Y + r)), arc((cx - X + r, cy - Y + r), 180.0),
        line((cx - X + r, cy - Y), (cx + X - r, cy - Y)), arc((cx + X - r, cy - Y + r), 270.0),
        line((cx + X, cy - Y + r), (cx + X, cy))]))
    table = ArcLengthTable(path)
    assert path_corners(table).size == 0 and 1 <= path_bends(table).size < 8
    # session 10: on a machine 1.4 x slower its K = 2 reached 0.10 (not stuck), so the climb
    # is made stuck from K = 2 on whatever the orders reach (the rule, not the search's luck)
    import robopt.synthesis as synthesis
    monkeypatch.setattr(synthesis, "stuck", lambda history, bar: len(history) >= 2 and history[-1] > bar)
    # (by default that runs the strokes at once: the rounded triangle's test above); with
    # --no-strokes nothing waits: the climb goes on to K = 3
    r = synthesize(thesis_arm(), path, strokes=False, max_terms=3)
    assert r.terms_tried[1]["error"] > ACCEPT  # K = 2 misses (0.0195-0.10 ft^2 measured)
    assert [t["K"] for t in r.terms_tried[:3]] == [1, 2, 3]
    assert not any("strokes" in str(t["phase"]) for t in r.terms_tried)


def test_the_climb_is_stuck_once_an_order_gains_little_above_the_bar():
    from robopt.synthesis import STALL_GAIN, stuck
    bar = 1e-3
    assert not stuck([0.66], bar) and not stuck([0.66, 0.039], bar)  # one order; a big gain
    assert stuck([0.66, 0.039, 0.039 * (1 - STALL_GAIN) * 1.001], bar)
    assert not stuck([0.66, 0.039, 0.039 * (1 - STALL_GAIN) * 0.999], bar)  # gained 10 %
    assert stuck([3.3, 3.2], bar) and not stuck([3e-4, 3e-4], bar)  # above the bar / met (stalled's business)
