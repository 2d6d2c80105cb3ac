"""Optimised redundancy at constant speed (issue: exact path generation, part 1).

Reference (issue; fig. 19 arm, thesis ellipse, |T| <= 20 lb*ft): 11.9 ft/s with
the last link allowed one full turn, 4.2 ft/s without, against 1.7996 ft/s for
the fixed orientation.  The tests run a reduced set of starts and harmonics to
stay fast; the figures at the default settings are in docs/benchmarks.md.
"""

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InputError
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Ellipse, Line, SplinePath
from robopt.redundancy import optimise_redundancy

ARM = thesis_arm()
ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))
FIXED = 1.7996  # planning.max_speed, fixed orientation (test_planning)


def _recheck(res, samples=20001):
    """max |T|/Tmax at V* on a grid finer than the result's, from the exact torques."""
    s = np.linspace(0.0, res.s[-1], samples)
    th, d1, d2 = res.ik_at(s)
    T = res.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    # the path is still traced: the end effector is on the ellipse
    ee = np.stack([np.cos(th) @ ARM.lengths, np.sin(th) @ ARM.lengths], axis=1)
    table = ArcLengthTable(ELLIPSE)
    assert np.abs(ee - table.point_at_s(s)).max() < 1e-9
    return float(np.max(np.abs(T) / 20.0))


@pytest.fixture(scope="module")
def turn():
    return optimise_redundancy(ARM, ELLIPSE, 20.0, full_turn=True, terms=6, elbow=1,
                               offsets=(0.0,), parks=(0.95,), compare=False, method="free",
                               knots=160)


@pytest.fixture(scope="module")
def no_turn():
    return optimise_redundancy(ARM, ELLIPSE, 20.0, full_turn=False, terms=6, elbow=1,
                               offsets=(0.0,), compare=False, method="free", knots=160)


def test_full_turn_beats_fixed_orientation(turn):
    # Issue figure 11.9 ft/s (6.6x fixed).  method="free" (IPOPT stage at 6 harmonics,
    # one start, then all angles free on 200 nodes: 11.1305; spline held angle on
    # 160 knots, exact re-check): 11.12.  Every start of the all-angle transcription
    # (32 crank starts, either branch, branch switch allowed) ends at 11.135, so the
    # issue's 11.9 is not reachable in this model (docs/decisions.md).
    assert turn.v_max >= 11.1
    assert turn.free_v_max >= 11.13
    assert turn.v_max <= turn.free_v_max * (1 + 1e-3)
    assert abs(turn.turns[0]) == 1
    assert _recheck(turn) <= 1 + 1e-6
    assert turn.peak_ratio <= 1 + 1e-9


def test_no_full_turn(no_turn):
    # Issue figure 4.2 ft/s.  Reached (method="free"): 4.11 exact, 4.133 on the
    # all-angle nodes; the Fourier stage alone (8 harmonics) gives 3.97.
    assert no_turn.v_max >= 4.1
    assert no_turn.turns[0] == 0
    h = no_turn.held_angle(np.array([0.0, no_turn.s[-1]]))[0][:, 0]
    assert abs(h[1] - h[0]) < 1e-9  # returns to its start: no turn
    assert _recheck(no_turn) <= 1 + 1e-6


def test_peak_torque_form(turn):
    # T = V^2 tau: at half V* the peak ratio is a quarter
    assert turn.peak_ratio_at(turn.v_max / 2, samples=2001) == pytest.approx(0.25, rel=1e-3)


def test_bad_arguments():
    with pytest.raises(InputError):
        optimise_redundancy(ARM, ELLIPSE, 20.0, redundancy="middle")
    with pytest.raises(InputError):
        optimise_redundancy(ARM, ELLIPSE, -1.0)
    with pytest.raises(InputError):
        optimise_redundancy(ARM, ELLIPSE, 20.0, terms=-2)


def test_open_path():
    res = optimise_redundancy(ARM, Line((3.0, 0.5), (1.5, 0.2)), 20.0, terms=3, elbow=1,
                              offsets=(0.0,), compare=True)
    assert res.v_max >= res.fixed_v_max * (1 - 1e-6)


def test_free_method_needs_a_closed_path():
    with pytest.raises(InputError):
        optimise_redundancy(ARM, Line((3.0, 0.5), (1.5, 0.2)), 20.0, method="free")
    with pytest.raises(InputError):
        optimise_redundancy(ARM, ELLIPSE, 20.0, method="free", knots=2)


# ---- lap="open": one open lap, end poses and rates free (the figures) ----------

@pytest.fixture(scope="module")
def open_turn():
    return optimise_redundancy(ARM, ELLIPSE, 20.0, full_turn=True, compare=False, lap="open",
                               check_samples=4001)


@pytest.fixture(scope="module")
def open_no_turn():
    return optimise_redundancy(ARM, ELLIPSE, 20.0, full_turn=False, compare=False, lap="open",
                               check_samples=4001)


def test_open_lap_full_turn(open_turn):
    # Issue figure "about 11.9 ft/s" (1 % for "about"): nodes 11.887, exact spline 11.82.
    assert open_turn.lap == "open"
    assert open_turn.v_max >= 11.9 * 0.99
    assert open_turn.free_v_max >= 11.88
    assert abs(open_turn.turns[0]) == 1
    assert _recheck(open_turn) <= 1 + 1e-6


def test_open_lap_no_turn(open_no_turn):
    # Issue figure "about 4.2 ft/s": nodes 4.171, exact spline 4.16.
    assert open_no_turn.lap == "open"
    assert open_no_turn.v_max >= 4.2 * 0.99
    assert open_no_turn.turns[0] == 0
    assert _recheck(open_no_turn) <= 1 + 1e-6


def test_open_lap_never_below_the_periodic_optimum():
    # The ellipse moved 0.05 ft toward the base: the nodes' tool angle rides the reach, its
    # spline fit leaves the reach (before: ConvergenceError "no open-lap spline held angle
    # stayed in the arm's reach"). A periodic lap is an open lap too, so the open lap's V*
    # is at least the periodic coefficient optimum's (same full_turn), both verified.
    moved = Ellipse(center=(2.6, 0.0), axes=(0.85, 0.7))
    got = optimise_redundancy(ARM, moved, 20.0, full_turn=False, compare=False, lap="open",
                              check_samples=4001)
    per = optimise_redundancy(ARM, moved, 20.0, full_turn=False, compare=False, method="ipopt",
                              check_samples=4001)
    assert got.lap == "open" and got.turns[0] == 0
    assert got.v_max >= per.v_max * (1 - 1e-3)  # the fit of a smooth optimum: 4e-4 measured
    s = np.linspace(0.0, got.s[-1], 20001)
    th, d1, d2 = got.ik_at(s)
    ee = np.stack([np.cos(th) @ ARM.lengths, np.sin(th) @ ARM.lengths], axis=1)
    assert np.abs(ee - ArcLengthTable(moved).point_at_s(s)).max() < 1e-9
    T = got.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    assert float(np.max(np.abs(T) / 20.0)) <= 1 + 1e-6


def test_open_lap_allowing_the_turn_is_never_slower():
    # Allowing a full turn only enlarges the feasible set, so its V* is at least the no-turn
    # one. On this closed spline the crank start's nodes end on a 2-turn lap at 0.09 ft/s
    # (before: 3.92 ft/s returned with the turn allowed, 4.89 without).
    pebble = SplinePath([(2.0, -0.3), (2.6, -0.4), (2.8, 0.1), (2.4, 0.5), (1.9, 0.3)],
                        closed=True)
    turn = optimise_redundancy(ARM, pebble, 20.0, full_turn=True, compare=False, lap="open",
                               check_samples=4001)
    none = optimise_redundancy(ARM, pebble, 20.0, full_turn=False, compare=False, lap="open",
                               check_samples=4001)
    assert turn.full_turn and not none.full_turn
    assert turn.v_max >= none.v_max * (1 - 1e-9)
    s = np.linspace(0.0, turn.s[-1], 20001)
    th, d1, d2 = turn.ik_at(s)
    T = turn.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    assert float(np.max(np.abs(T) / 20.0)) <= 1 + 1e-6


def test_periodic_is_the_default(turn):
    assert turn.lap == "periodic"


def test_bad_lap():
    with pytest.raises(InputError):
        optimise_redundancy(ARM, ELLIPSE, 20.0, lap="closed")
    with pytest.raises(InputError):
        optimise_redundancy(ARM, Line((3.0, 0.5), (1.5, 0.2)), 20.0, lap="open")


def test_result_vocabulary(turn):
    # motion and to_dict: the verified motion at V*, peak_ratio = max|T|/Tmax of it
    m = turn.motion
    assert np.allclose(m.omega, turn.v_max * turn.dtheta)
    assert np.allclose(m.t[-1], turn.lap_time)
    d = turn.to_dict()
    assert d["peak_ratio"] == pytest.approx(
        float(np.max(np.abs(turn.torque) / turn.torque_max)), rel=1e-12)
    assert d["starts"] == len(turn.guesses) and d["v_max"] == turn.v_max
    assert d["converged"] is True and "best start" in d["message"]


#: every public name ``robopt.redundancy`` exported as a single module (before the split
#: into a package, issue #16 item 6): freetime, cli/maxspeed, study, pickplace import them.
FORMER_NAMES = [
    'Arm', 'CHECK_SAMPLES', 'ConvergenceError', 'DEFAULT_SAMPLES', 'DEFAULT_TERMS',
    'FREE_NODES', 'HESSIAN', 'HeldAngle', 'InfeasibleError', 'InputError', 'KNOTS', 'MIN_SIN',
    'OFFSETS', 'OPEN_CRANK', 'OPEN_PARK', 'OPEN_SPLINE', 'PARKS', 'RedundancyResult',
    'accepted', 'annotations', 'casadi_torques', 'dataclass', 'field', 'fit_held_angle',
    'held_angle_ik', 'held_pair_ik', 'inverse_dynamics', 'ipopt_solver', 'math', 'max_speed',
    'minimize_scalar', 'motor_names', 'np', 'optimise_redundancy', 'path_frames', 'path_table',
    'time', 'torque_bounds']


def test_package_keeps_every_former_name():
    import robopt.redundancy as r
    from robopt.redundancy import defaults, held, optimise, result
    assert [n for n in FORMER_NAMES if not hasattr(r, n)] == []
    # the package's names are the owning modules' objects, not copies
    assert r.optimise_redundancy is optimise.optimise_redundancy
    assert r.RedundancyResult is result.RedundancyResult
    assert r.HeldAngle is held.HeldAngle and r.held_angle_ik is held.held_angle_ik
    assert r.CHECK_SAMPLES == defaults.CHECK_SAMPLES == 8001


def test_modules_state_their_concern_units_and_angles():
    import importlib
    for name in ("bases", "held", "transcriptions", "check", "result", "optimise", "defaults"):
        doc = importlib.import_module(f"robopt.redundancy.{name}").__doc__ or ""
        assert len(doc.splitlines()[0]) > 20, name  # a one-line concern
        assert "radian" in doc and "absolute" in doc.lower(), name


def test_result_is_built_by_keyword_only(turn):
    import dataclasses

    from robopt.redundancy import RedundancyResult
    kw = {f.name: getattr(turn, f.name) for f in dataclasses.fields(turn)}
    again = RedundancyResult(**kw)
    assert again.to_dict() == turn.to_dict()
    assert np.allclose(again.torque_at([0.3, 1.7]), turn.torque_at([0.3, 1.7]), rtol=0, atol=0)
    with pytest.raises(TypeError):
        RedundancyResult(*kw.values())
