"""The mapped epigraph (issue #16 item 7): same constraints, derivatives and checks.

The per-sample kernel mapped over the samples (robopt.redundancy.mapped) must give
the constraint values and Jacobians of the whole-graph SX transcription
(transcriptions.casadi_ratios) to rounding, its hand-assembled exact Hessian
Σ_k A_kᵀ W_k A_k must equal CasADi's own Hessian of the same Lagrangian, and the
batched golden-section peak polish of check.exact_check must find the peaks an
independent per-peak Brent search (scipy minimize_scalar) finds.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from robopt.dynamics import inverse_dynamics
from robopt.model import thesis_arm
from robopt.paths import Circle, Ellipse
from robopt.planning import path_table
from robopt.redundancy.check import exact_check, unloaded_arm
from robopt.redundancy.held import HeldAngle, fit_held_angle, held_angle_ik
from robopt.redundancy.mapped import mapped_epigraph_solver, mapped_ratios
from robopt.redundancy.transcriptions import casadi_ratios

ca = pytest.importorskip("casadi")

ARM = thesis_arm()
TB = np.array([20.0, 15.0, 10.0])


def _setup(path, B, kind, periodic, K=60):
    table = path_table(path)
    S = table.total
    sk = np.linspace(0.0, S, K, endpoint=not periodic)
    pk, p1k, p2k = table.frame_at_s(sk)
    # a crank start: the tool from 0.95 x the centroid to p(s)
    sg = np.linspace(0.0, S, 201, endpoint=not periodic)
    d = table.point_at_s(sg) - 0.95 * table.point_at_s(sg).mean(axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    turns = float(np.round((ang[-1] - ang[0]) / (2 * np.pi))) if periodic else 0.0
    C = fit_held_angle(ang, sg, B, S, periodic, turns, kind)
    return table, S, sk, pk, p1k, p2k, C, np.r_[turns, 1.0]


CASES = [("fourier", Ellipse((2.65, 0.0), (0.85, 0.7)), 13, True),
         ("spline", Circle((2.2, -0.5), 0.5), 24, True),
         ("ospline", Ellipse((2.3, 0.4), (0.6, 0.45)), 20, False)]


@pytest.mark.parametrize("kind,path,B,periodic", CASES, ids=[c[0] for c in CASES])
def test_mapped_values_and_jacobians_match_the_sx_graph(kind, path, B, periodic):
    table, S, sk, pk, p1k, p2k, C, par = _setup(path, B, kind, periodic)
    x, p, tau, reach = casadi_ratios(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, TB, kind)
    xm, pm, taum, reachm = mapped_ratios(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, TB,
                                         kind)
    f = ca.Function("f", [x, p], [tau, reach, ca.jacobian(tau, x)])
    tm, rm = ca.vec(taum.T), reachm.T
    g = ca.Function("g", [xm, pm], [tm, rm, ca.jacobian(tm, xm)])
    a, b = ([np.array(v.full()) for v in F(C, par)] for F in (f, g))
    assert np.all(np.isfinite(a[0]))
    for u, v in zip(a, b):  # rounding of the same operations: 1e-12 of the largest entry
        assert np.max(np.abs(u - v)) <= 1e-12 * max(1.0, np.max(np.abs(u)))


@pytest.mark.parametrize("kind,path,B,periodic", CASES, ids=[c[0] for c in CASES])
def test_hand_assembled_hessian_is_casadis(kind, path, B, periodic):
    table, S, sk, pk, p1k, p2k, C, par = _setup(path, B, kind, periodic)
    own, _ = mapped_epigraph_solver(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, TB, 10,
                                    kind=kind, hessian="exact")
    # CasADi's automatic Hessian of the same NLP (the symbolic SX graph)
    x, p, tau, reach = casadi_ratios(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, TB, kind)
    z = ca.SX.sym("z")
    lam = ca.SX.sym("lam", 2 * tau.numel() + reach.numel())
    gvec = ca.vertcat(z - tau, z + tau, reach)
    H = ca.Function("H", [x, z, p, lam], [ca.hessian(z + ca.dot(lam, gvec), ca.vertcat(x, z))[0]])
    rng = np.random.default_rng(7)
    lg = rng.uniform(0.0, 1.0, lam.numel())
    ref = np.array(H(C, 0.1, par, lg).full())
    got = np.array(own.get_function("nlp_hess_l")(np.r_[C, 0.1], par, 1.0, lg).full())
    assert np.allclose(np.triu(ref), got, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))
    assert np.max(np.abs(ref)) > 0


def test_batched_peak_polish_finds_the_brent_peaks():
    # a spline held angle with many near-binding peaks: the batched golden section
    # must reach every peak an independent per-peak Brent search reaches (1e-10).
    table = path_table(Ellipse((2.65, 0.0), (0.85, 0.7)))
    S = table.total
    free = unloaded_arm(ARM)
    sg = np.linspace(0.0, S, 400, endpoint=False)
    d = table.point_at_s(sg) - 0.95 * table.point_at_s(sg).mean(axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    ang = ang + 0.05 * np.sin(7 * 2 * np.pi * sg / S)  # ripples: many local peaks
    ha = HeldAngle(fit_held_angle(ang, sg, 60, S, True, 1.0, "spline")[None, :], np.ones(1), S,
                   True, "spline")
    tb = np.full(3, 20.0)
    z, where, *_ = exact_check(ARM, free, table, ha, [2], (0, 1), 1, tb, 2001)
    s = np.linspace(0.0, S, 2001)
    th, d1, d2, _ = held_angle_ik(ARM, table, ha, [2], (0, 1), 1, s)
    r = np.abs(inverse_dynamics(free, th, d1, d2)) / tb
    assert z >= r.max()  # never below the grid

    def ratio(x, j):
        one = held_angle_ik(ARM, table, ha, [2], (0, 1), 1, np.array([x]))
        return abs(inverse_dynamics(free, *one[:3])[0, j]) / tb[j]

    h = s[1] - s[0]
    best = r.max()
    for j in range(3):
        col = r[:, j]
        ks = np.flatnonzero((col >= 0.98 * r.max()) & (col >= np.r_[-1, col[:-1]])
                            & (col >= np.r_[col[1:], -1]))
        for k in ks:
            res = minimize_scalar(lambda x: -ratio(x, j), method="bounded",
                                  bounds=(max(s[k] - h, 0), min(s[k] + h, S)),
                                  options={"xatol": 1e-12 * S})
            best = max(best, -res.fun)
    assert z >= best * (1 - 1e-10)
    assert z <= best * (1 + 1e-6)  # and not above the true peak (no spurious value)
    assert abs(ratio(where[0], where[1]) - z) <= 1e-12 * z
