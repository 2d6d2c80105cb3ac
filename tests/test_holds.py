"""Held angles that keep a path in reach (robopt.holds) and their use by the planners.

Paths the design's initial angles cannot follow: a line from 0.9 ft out to 3.1 ft (the
tool held at 0 deg puts the wrist 0.12 ft from the base, inside the pair's inner reach
|L1 - L2| = 0.33 ft), a 6 ft line passing over the base (no constant held angle of
either resolution reaches both ends).
"""

import numpy as np
import pytest

from robopt.errors import InfeasibleError
from robopt.freetime import min_time_free
from robopt.holds import constant_hold, pair_margin, varying_hold
from robopt.ik import held_pair_ik
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Line
from robopt.planning import max_speed, path_ik
from robopt.redundancy import optimise_redundancy

ARM = thesis_arm()  # fig. 19: L = 1.5, 1.17, 0.833 ft
RADIAL = Line((0.9, 0.1), (3.1, 0.1))
ACROSS = Line((-3.0, 0.5), (3.0, 0.5))


def _points(path, n=201):
    t = ArcLengthTable(path)
    return t.point_at_s(np.linspace(0.0, t.total, n))


def test_pair_margin_is_the_two_link_reach():
    # closed form: the pair reaches iff |L1 - L2| <= |p - L3 u(h)| <= L1 + L2 (tool held),
    # and sin^2 of its relative angle is the margin; checked against the IK kernel
    rng = np.random.default_rng(3)
    pts = rng.uniform(-3.4, 3.4, size=(300, 2))
    h = rng.uniform(-np.pi, np.pi, size=5)
    L = ARM.lengths
    m = pair_margin(ARM, pts, h, "tool")
    for j, hj in enumerate(h):
        d = np.hypot(*(pts - L[2] * np.array([np.cos(hj), np.sin(hj)])).T)
        inside = (d > abs(L[0] - L[1]) + 1e-9) & (d < L[0] + L[1] - 1e-9)
        assert np.array_equal(m[:, j] > 0, inside)
        r = held_pair_ik(ARM, pts[inside], [2], np.full((inside.sum(), 1), hj), pair=(0, 1), elbow=1)
        rel = r.theta[:, 1] - r.theta[:, 0]
        assert np.allclose(np.sin(rel) ** 2, m[inside, j], atol=1e-9)
    # the first link held: links 2, 3 from L1 u(h)
    mf = pair_margin(ARM, pts, h[:1], "first")[:, 0]
    d = np.hypot(*(pts - L[0] * np.array([np.cos(h[0]), np.sin(h[0])])).T)
    assert np.array_equal(mf > 0, (d > abs(L[1] - L[2])) & (d < L[1] + L[2]))


def test_constant_hold_reaches_a_radial_line():
    pts = _points(RADIAL)
    assert pair_margin(ARM, pts, [0.0], "tool").min() < 0  # the initial angle does not
    h = constant_hold(ARM, pts, "tool")
    assert h is not None
    ik = path_ik(ARM, RADIAL, samples=1001, redundancy="tool", hold=h)  # raises if not
    assert np.all(np.isfinite(ik.theta))


def test_varying_hold_over_the_base():
    pts = _points(ACROSS)
    assert constant_hold(ARM, pts, "tool") is None and constant_hold(ARM, pts, "first") is None
    for red in ("tool", "first"):
        hv = varying_hold(ARM, pts, red)
        margins = np.array([pair_margin(ARM, pts[k:k + 1], [hv[k]], red)[0, 0]
                            for k in range(len(pts))])
        assert margins.min() >= 0.05 ** 2           # min_sin = 0.05 everywhere
        assert np.abs(np.diff(hv)).max() <= 6 * 2 * np.pi / 144 + 1e-12  # max_step cells


def test_unreachable_message_names_a_hold_that_works():
    table = ArcLengthTable(RADIAL)
    with pytest.raises(InfeasibleError, match="--hold-deg") as exc:
        max_speed(ARM, table, torque_max=20.0)
    deg = float(str(exc.value).rsplit("--hold-deg", 1)[1].strip(" )"))
    r = max_speed(ARM, table, torque_max=20.0, hold=np.radians(deg))
    assert r.v_max > 0 and np.isfinite(r.v_max)
    with pytest.raises(InfeasibleError, match="let it vary"):
        max_speed(ARM, ArcLengthTable(ACROSS), torque_max=20.0)


def test_free_minimum_time_over_the_base():
    # every held-angle start of the design's initial angles is out of reach; the varying
    # one in reach starts IPOPT (before: "every start failed")
    r = min_time_free(ARM, ACROSS, 20.0)
    assert np.isfinite(r.lap_time) and r.lap_time > 0
    assert "varying in reach" in r.best_guess


def test_optimised_redundancy_over_the_base():
    r = optimise_redundancy(ARM, ACROSS, 20.0, compare=False, check_samples=4001)
    s = np.linspace(0.0, r.s[-1], 20001)
    th, d1, d2 = r.ik_at(s)
    from robopt.dynamics import inverse_dynamics
    T = r.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    assert r.v_max > 0 and float(np.max(np.abs(T) / 20.0)) <= 1 + 1e-6
    ee = np.stack([np.cos(th) @ ARM.lengths, np.sin(th) @ ARM.lengths], axis=1)
    assert np.abs(ee - ArcLengthTable(ACROSS).point_at_s(s)).max() < 1e-9
