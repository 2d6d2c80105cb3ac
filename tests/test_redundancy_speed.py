"""Optimised redundancy made faster (issue #16 item 7) without a worse V*.

* ``method="free"`` solves, for each number of turns and branch of the solved
  pair, only the coefficient start with the lowest peak ratio before solving
  (``defaults.FREE_STARTS``); the V* it returns on paths and arms other than the
  thesis's must not fall below the all-starts V* of the code before the change
  (commit 1cd1168, every start solved; figures below, printed to 16 digits by
  ``optimise_redundancy(...).v_max``), within 1e-6 relative (the final spline
  polish stops at IPOPT's tolerance).
* the fine check's peak polish (``check.exact_check``) is batched through the
  kernel (golden section); it must reach every peak an independent per-peak
  Brent search (scipy ``minimize_scalar``) reaches.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from robopt.dynamics import inverse_dynamics
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Circle, Ellipse
from robopt.planning import path_table
from robopt.redundancy import optimise_redundancy
from robopt.redundancy.check import exact_check, unloaded_arm
from robopt.redundancy.held import HeldAngle, fit_held_angle, held_angle_ik

ARM = thesis_arm()

#: V* (ft/s, |T| <= 20 lb*ft) of every start solved, commit 1cd1168 (bench/bench_freetime.py
#: --suite runs these and more).
SUITE = [("ellipse small", Ellipse((2.3, 0.4), (0.6, 0.45)), 5.015508176035189),
         ("circle off-centre", Circle((2.2, -0.5), 0.5), 5.126045079395497)]


@pytest.mark.parametrize("name,path,before", SUITE, ids=[c[0] for c in SUITE])
def test_fewer_starts_no_worse(name, path, before):
    r = optimise_redundancy(ARM, path, 20.0, method="free", compare=False)
    assert r.v_max >= before * (1 - 1e-6), name
    # the figure is the verified one: the exact torques on a finer grid stay in bound
    s = np.linspace(0.0, r.s[-1], 20001)
    th, d1, d2 = r.ik_at(s)
    T = r.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    assert np.max(np.abs(T)) / 20.0 <= 1 + 1e-6
    ee = np.stack([np.cos(th) @ ARM.lengths, np.sin(th) @ ARM.lengths], axis=1)
    assert np.abs(ee - ArcLengthTable(path).point_at_s(s)).max() < 1e-9
    # unsolved starts are listed, with why
    assert any(g["status"].startswith("not solved") for g in r.guesses)


def test_batched_peak_polish_finds_the_brent_peaks():
    # a spline held angle with ripples: many near-binding peaks.  The batched golden
    # section must reach every peak a per-peak Brent search reaches (1e-10) and not
    # report more than the torque there.
    table = path_table(Ellipse((2.65, 0.0), (0.85, 0.7)))
    S = table.total
    free = unloaded_arm(ARM)
    sg = np.linspace(0.0, S, 400, endpoint=False)
    d = table.point_at_s(sg) - 0.95 * table.point_at_s(sg).mean(axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0])) + 0.05 * np.sin(7 * 2 * np.pi * sg / S)
    ha = HeldAngle(fit_held_angle(ang, sg, 60, S, True, 1.0, "spline")[None, :], np.ones(1), S,
                   True, "spline")
    tb = np.full(3, 20.0)
    z, where, *_ = exact_check(ARM, free, table, ha, [2], (0, 1), 1, tb, 2001)
    s = np.linspace(0.0, S, 2001)
    th, d1, d2, _ = held_angle_ik(ARM, table, ha, [2], (0, 1), 1, s)
    r = np.abs(inverse_dynamics(free, th, d1, d2)) / tb
    assert z >= r.max()

    def ratio(x, j):
        one = held_angle_ik(ARM, table, ha, [2], (0, 1), 1, np.array([x]))
        return abs(inverse_dynamics(free, *one[:3])[0, j]) / tb[j]

    h = s[1] - s[0]
    best, peaks = r.max(), 0
    for j in range(3):
        col = r[:, j]
        ks = np.flatnonzero((col >= 0.98 * r.max()) & (col >= np.r_[-1, col[:-1]])
                            & (col >= np.r_[col[1:], -1]))
        peaks += ks.size
        for k in ks:
            res = minimize_scalar(lambda x: -ratio(x, j), method="bounded",
                                  bounds=(max(s[k] - h, 0), min(s[k] + h, S)),
                                  options={"xatol": 1e-12 * S})
            best = max(best, -res.fun)
    assert peaks >= 3  # the case does exercise several peaks
    assert z >= best * (1 - 1e-10)
    assert abs(ratio(where[0], where[1]) - z) <= 1e-12 * z  # the reported place is the peak
