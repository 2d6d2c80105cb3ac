"""The fast optimised redundancy (issue #16 item 7, red16).

* the mapped per-sample epigraph (:mod:`robopt.redundancy.mapped`) is the same function
  as the whole-graph SX one (:func:`robopt.redundancy.transcriptions.casadi_ratios`, an
  independent spelling of the same closed-form IK and dynamics): values and Jacobians
  agree to rounding (1e-9 relative) on random coefficients, every basis; the scaled
  form is the unscaled one divided by the scale;
* a polish may only improve the verified V*: the V* returned is the best of the
  exactly checked candidates listed in ``guesses`` (the node stages' figures are on
  finite differences and are not candidates), and every figure holds on a finer grid;
* the fast path's fallback (the whole-graph polish from the fit to the nodes) runs when
  the fast result stays more than ``NODE_GAP`` below the nodes' V*.
"""

import math

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Circle, Ellipse
from robopt.planning import path_table
from robopt.redundancy import optimise_redundancy
from robopt.redundancy import optimise as opt_module
from robopt.redundancy.held import fit_held_angle
from robopt.redundancy.mapped import mapped_epigraph_solver
from robopt.redundancy.transcriptions import casadi_ratios, ratio_function

ARM = thesis_arm()
CIRCLE = Circle((2.4, 0.3), 0.2)


@pytest.mark.parametrize("kind,periodic,B", [("fourier", True, 9), ("spline", True, 24),
                                             ("ospline", False, 20)])
def test_mapped_equals_whole_graph(kind, periodic, B):
    import casadi as ca
    table = path_table(Ellipse((2.65, 0.0), (0.85, 0.7)))
    S = table.total
    K = 3 * B
    sk = np.arange(K) * (S / K) if periodic else np.linspace(0.0, S, K)
    pk, p1k, p2k = table.frame_at_s(sk)
    tb = np.array([20.0, 15.0, 10.0])
    f, j = ratio_function(ARM, None, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, tb, kind)
    x, par, tau, reach = casadi_ratios(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, tb,
                                       kind)
    g = ca.Function("sx", [x, par], [tau, reach, ca.jacobian(tau, x)])
    # held angles in reach: the crank (tool from 0.95 x the centre to p(s)) plus noise
    sg = np.linspace(0.0, S, 400, endpoint=not periodic)
    d = table.point_at_s(sg) - 0.95 * table.point_at_s(sg).mean(axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    turns = 1.0 if periodic else 0.0
    c0 = fit_held_angle(ang, sg, B, S, periodic, turns, kind)
    rng = np.random.default_rng(3)
    for _ in range(3):
        c = c0 + rng.normal(0.0, 0.02, B)
        p = np.array([turns, rng.choice([-1.0, 1.0])])
        t1, r1, J1, _ = (np.asarray(v) for v in j(c, p))
        t2, r2, J2 = (np.asarray(v) for v in g(c, p))
        scale = np.abs(t2).max()
        assert np.allclose(t1, t2, rtol=0, atol=1e-9 * scale)
        assert np.allclose(r1, r2, rtol=0, atol=1e-12)
        assert np.allclose(J1, J2, rtol=0, atol=1e-9 * np.abs(J2).max())
        assert np.allclose(np.asarray(f(c, p)[0]), t2, rtol=0, atol=1e-9 * scale)
    # the scaled epigraph: constraints z - tau/c at (x, z) equal (z c - tau)/c unscaled
    solver_s, _ = mapped_epigraph_solver(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, tb,
                                         5, kind=kind, scaled=True)
    solver_u, _ = mapped_epigraph_solver(ARM, [2], (0, 1), B, periodic, S, sk, pk, p1k, p2k, tb,
                                         5, kind=kind)
    gs = solver_s.get_function("nlp_g")
    gu = solver_u.get_function("nlp_g")
    c = c0 + rng.normal(0.0, 0.02, B)
    p = np.array([turns, 1.0])
    cs = 0.37
    a = np.asarray(gs(np.r_[c, 1.2], np.r_[p, cs])).ravel()
    b = np.asarray(gu(np.r_[c, 1.2 * cs], p)).ravel()
    n = 2 * ARM.n * K
    assert np.allclose(a[:n] * cs, b[:n], rtol=0, atol=1e-12)
    assert np.allclose(a[n:], b[n:], rtol=0, atol=1e-12)  # reach rows are not scaled


def _verified_best(res):
    """The highest V* among the candidates that were checked exactly (``exact``: the
    coefficient solution's check and the polishes; every record says which it is)."""
    assert all(isinstance(g["exact"], bool) for g in res.guesses)
    vs = [g["v_max"] for g in res.guesses if g["exact"]]
    assert any(g["label"].endswith("exact check") for g in res.guesses if g["exact"])
    return max(vs)


def _recheck(res, path, samples=20001):
    s = np.linspace(0.0, res.s[-1], samples)
    th, d1, d2 = res.ik_at(s)
    T = res.v_max ** 2 * inverse_dynamics(ARM, th, d1, d2)
    ee = np.stack([np.cos(th) @ ARM.lengths, np.sin(th) @ ARM.lengths], axis=1)
    assert np.abs(ee - ArcLengthTable(path).point_at_s(s)).max() < 1e-9
    return float(np.max(np.abs(T)) / 20.0)


def test_periodic_returns_the_best_verified_candidate():
    res = optimise_redundancy(ARM, CIRCLE, 20.0, method="free", nodes=60, knots=40,
                              compare=False, offsets=(0.0,), parks=(0.95,))
    assert res.v_max == pytest.approx(_verified_best(res), rel=1e-12)
    assert _recheck(res, CIRCLE) <= 1 + 1e-6
    # the message names the checked candidate that was returned, not a sample figure
    named = res.message.split("best start, checked exactly: ")[1]
    assert [g["v_max"] for g in res.guesses if g["label"] == named] == [res.v_max]
    polish = [g for g in res.guesses if g["label"].startswith("spline held angle")]
    assert polish and "from the coefficient solution" in polish[0]["label"]


def test_fallback_polish_runs_when_the_fast_one_falls_short(monkeypatch):
    # make the fast polish return its start unchanged: the V* then stays at the
    # coefficient stage's, below the nodes' (NODE_GAP set to 0 here: on this small case the
    # coefficient stage is within the default 1 %), so the whole-graph polish from the
    # nodes must follow
    real = opt_module.spline_polish
    calls = []

    def fake(arm, table, C, turns, *a, build="sx", **k):
        calls.append(build)
        if build == "mapped":
            return C, "Maximum_Iterations_Exceeded"
        return real(arm, table, C, turns, *a, build=build, **k)

    monkeypatch.setattr(opt_module, "spline_polish", fake)
    monkeypatch.setattr(opt_module, "NODE_GAP", 0.0)
    res = optimise_redundancy(ARM, CIRCLE, 20.0, method="free", nodes=60, knots=40,
                              compare=False, offsets=(0.0,), parks=(0.95,))
    assert calls == ["mapped", "sx"]
    labels = [g["label"] for g in res.guesses]
    assert any("from the all-angle nodes" in x for x in labels)
    assert res.v_max == pytest.approx(_verified_best(res), rel=1e-12)
    assert _recheck(res, CIRCLE) <= 1 + 1e-6
    assert res.free_v_max is not None and math.isfinite(res.free_v_max)
