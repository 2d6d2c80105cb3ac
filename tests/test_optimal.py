"""The shared optimal-control layer (robopt.optimal).

References: robopt.dynamics.inverse_dynamics (an independent NumPy
implementation of the same Lagrangian, tested against the thesis in
test_dynamics.py) for the symbolic torques; the paths' own NumPy point() for
the symbolic paths.  Tolerances are rounding (double precision, ~1e-12
relative).
"""

import math

import casadi as ca
import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InputError
from robopt.optimal import (ACCEPTED, SolverCache, StartRecord, accepted, arm_key,
                            casadi_torques, external_torques, ipopt_options, ipopt_solver,
                            motor_torques, multistart, path_key, solve_status, symbolic_path)
from robopt.paths import Arc, Circle, Ellipse, EllipticalArc, Line, Polyline

from conftest import random_arm


def _eval(arm, fun, th, om, al):
    n = arm.n
    t, w, a = (ca.SX.sym(k, n) for k in "twa")
    T = fun(arm, [t[i] for i in range(n)], [w[i] for i in range(n)], [a[i] for i in range(n)])
    f = ca.Function("f", [t, w, a], [ca.vertcat(*T)])
    return np.array([np.asarray(f(th[k], om[k], al[k])).ravel() for k in range(th.shape[0])])


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_casadi_torques_match_inverse_dynamics_on_random_arms(rng, n):
    for _ in range(3):
        arm = random_arm(rng, n)
        th, om, al = (rng.uniform(-3, 3, (7, n)) for _ in range(3))
        ref = inverse_dynamics(arm, th, om, al)
        got = _eval(arm, casadi_torques, th, om, al)
        assert np.allclose(got, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())


@pytest.mark.parametrize("n", [3, 4])
def test_motor_torques_include_gravity_and_load(rng, n):
    arm = random_arm(rng, n, gravity=True, load=True)
    th, om, al = (rng.uniform(-3, 3, (6, n)) for _ in range(3))
    ref = inverse_dynamics(arm, th, om, al)
    got = _eval(arm, motor_torques, th, om, al)
    assert np.allclose(got, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
    # the inertial part alone differs from the full torques by the external part
    free = _eval(arm, casadi_torques, th, om, al)
    assert np.abs(free - ref).max() > 1e-3
    assert external_torques(random_arm(rng, n), [ca.SX.sym("x")] * n) is None


def test_redundancy_reexports_casadi_torques():
    from robopt import redundancy
    assert redundancy.casadi_torques is casadi_torques


@pytest.mark.parametrize("path", [
    Line((0.5, -1.0), (2.0, 0.3)),
    Ellipse((2.0, 0.0), (0.85, 0.7)),
    EllipticalArc((1.5, 0.2), (0.6, 0.3), 30.0, -200.0, rotation_deg=35.0),
    Arc((1.0, 1.0), 0.4, 90.0, 120.0),
    Circle((2.0, 0.5), 0.3),
])
def test_symbolic_path_is_the_numeric_path(path):
    f, kind = symbolic_path(path)
    assert kind == "analytic"
    u = ca.SX.sym("u")
    F = ca.Function("p", [u], list(f(u)))
    us = np.linspace(0, 1, 37)
    got = np.array([[float(v) for v in F(x)] for x in us])
    assert np.allclose(got, path.point(us), atol=1e-13)


def test_symbolic_path_falls_back_to_a_bspline_fit():
    pl = Polyline([(0, 0), (1, 0.5), (2, 0), (2.5, 1.0)])
    f, kind = symbolic_path(pl)
    assert kind == "bspline fit"
    us = np.linspace(0, 1, 11)
    got = np.array([[float(v) for v in f(x)] for x in us])
    # a cubic B-spline through 1001 samples of a polyline: exact at the samples,
    # within (segment curvature 0) rounding at these sample-aligned u
    assert np.allclose(got, pl.point(us), atol=1e-9)
    with pytest.raises(InputError):
        symbolic_path(42)


def test_ipopt_options_and_statuses_in_one_place():
    o = ipopt_options(max_iter=7)
    assert o["max_iter"] == 7 and o["print_level"] == 0
    assert "max_iter" not in ipopt_options()
    assert accepted("Solve_Succeeded") and accepted("Solved_To_Acceptable_Level")
    assert not accepted("Infeasible_Problem_Detected")
    assert set(ACCEPTED) == {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
    # a tiny NLP with a closed-form optimum: min (x − 2)² + (y + 1)² s.t. x + y = 3
    x = ca.SX.sym("x", 2)
    S = ipopt_solver("t", {"x": x, "f": (x[0] - 2) ** 2 + (x[1] + 1) ** 2, "g": x[0] + x[1]})
    r = S(x0=[0, 0], lbg=3, ubg=3)
    st, it = solve_status(S)
    assert accepted(st) and it >= 0
    assert np.allclose(np.asarray(r["x"]).ravel(), [3.0, 0.0], atol=1e-8)


def test_multistart_keeps_the_best_converged_start():
    def solve(label, start):
        if start is None:
            from robopt.errors import InfeasibleError
            raise InfeasibleError("no guess")
        obj, ok = start
        return StartRecord(label=label, status="Solve_Succeeded" if ok else "Max_Iter",
                           converged=ok, objective=obj, values={"lap_time": obj}), obj
    best, payload, recs = multistart([("a", (3.0, True)), ("b", (1.0, False)),
                                      ("c", None), ("d", (2.0, True))], solve)
    assert best.label == "d" and payload == 2.0
    assert [r.label for r in recs] == ["a", "b", "c", "d"]
    assert recs[2].status.startswith("rejected: no guess") and not recs[2].converged
    d = recs[2].to_dict()
    assert d["objective"] is None and d["label"] == "c"
    assert recs[0].to_dict()["lap_time"] == 3.0
    assert multistart([("b", (1.0, False))], solve)[0] is None
    with pytest.raises(TypeError):
        StartRecord("x", "y")  # keyword-only


def test_solver_cache_keys_on_what_defines_the_solver(rng):
    c = SolverCache(maxsize=2)
    calls = []

    def build(v):
        return lambda: calls.append(v) or v
    arm = random_arm(rng, 3)
    k1 = (arm_key(arm), path_key(Ellipse((2, 0), (0.85, 0.7))), 100)
    assert c.get(k1, build(1)) [0] == 1 and calls == [1]
    v, secs = c.get(k1, build(9))
    assert v == 1 and secs == 0.0 and calls == [1]
    # same arm and path written again: same key; a different node count or path: not
    k1b = (arm_key(arm.with_(name="other")), path_key(Ellipse((2, 0), (0.85, 0.7))), 100)
    assert k1b == k1
    assert (arm_key(arm), path_key(Ellipse((2, 0), (0.85, 0.71))), 100) != k1
    c.get(("b",), build(2))
    c.get(("c",), build(3))
    assert len(c) == 2 and k1 not in c  # least recently used dropped
