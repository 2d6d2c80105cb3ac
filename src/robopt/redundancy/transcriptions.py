"""CasADi transcriptions of the constant-speed peak-torque (epigraph) problem.

:func:`casadi_ratios` builds the exact symbolic τ_i(s_k)/Tmax_i and the reach
margin over the held-angle coefficients; :func:`ratio_function`,
:func:`slsqp_epigraph` and :func:`epigraph_solver` solve min z s.t.
±τ/Tmax ≤ z (SLSQP or IPOPT); :func:`free_nodes` and :func:`open_nodes` are the
all-angle node transcriptions (periodic lap / one open lap, fourth-order finite
differences in s); :func:`spline_polish` and :func:`open_polish` polish cubic
B-spline held angles on the exact epigraph.

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).  τ = inverse_dynamics(θ, θ'(s), θ''(s)) is the
torque per unit speed², so T = V² τ at constant speed V (gravity and loads ignored).
"""

from __future__ import annotations

import numpy as np

from ..optimal import casadi_torques, ipopt_solver
from .bases import basis
from .defaults import HESSIAN, POLISH_Z0
from .mapped import mapped_epigraph_solver, mapped_ratios


def casadi_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb, kind="fourier"):
    """SX (x, par) -> (τ/Tmax stacked (n K,), reach (K,)): the exact IK and dynamics."""
    import casadi as ca
    n, m = arm.n, len(held_idx)
    L = arm.lengths
    x = ca.SX.sym("x", m * B)
    par = ca.SX.sym("par", m + 1)
    from scipy.sparse import csc_matrix
    B0, B1, B2 = (ca.DM(csc_matrix(b)) for b in basis(sk, B, S, periodic, kind))
    w = 2 * np.pi / S
    th, d1, d2 = [None] * n, [None] * n, [None] * n
    for j, i in enumerate(held_idx):
        c = x[j * B:(j + 1) * B]
        th[i] = ca.mtimes(B0, c) + par[j] * w * ca.DM(sk)
        d1[i] = ca.mtimes(B1, c) + par[j] * w
        d2[i] = ca.mtimes(B2, c)
    a, b = pair
    qx, qy = ca.DM(pk[:, 0]), ca.DM(pk[:, 1])
    for i in held_idx:
        qx = qx - L[i] * ca.cos(th[i])
        qy = qy - L[i] * ca.sin(th[i])
    La, Lb = L[a], L[b]
    cphi = (qx ** 2 + qy ** 2 - La ** 2 - Lb ** 2) / (2 * La * Lb)
    reach = 1 - cphi ** 2
    phi = par[m] * ca.acos(cphi)
    th[a] = ca.atan2(qy, qx) - ca.atan2(Lb * ca.sin(phi), La + Lb * ca.cos(phi))
    th[b] = th[a] + phi
    cs = {i: (ca.cos(th[i]), ca.sin(th[i])) for i in range(n)}
    Jx = {i: -L[i] * cs[i][1] for i in range(n)}
    Jy = {i: L[i] * cs[i][0] for i in range(n)}
    det = Jx[a] * Jy[b] - Jx[b] * Jy[a]

    def solve(rx, ry):
        return (rx * Jy[b] - ry * Jx[b]) / det, (Jx[a] * ry - Jy[a] * rx) / det

    rx, ry = ca.DM(p1k[:, 0]), ca.DM(p1k[:, 1])
    for i in held_idx:
        rx, ry = rx - Jx[i] * d1[i], ry - Jy[i] * d1[i]
    d1[a], d1[b] = solve(rx, ry)
    rx, ry = ca.DM(p2k[:, 0]), ca.DM(p2k[:, 1])
    for i in held_idx:
        rx, ry = rx - Jx[i] * d2[i], ry - Jy[i] * d2[i]
    for i in range(n):
        rx = rx + L[i] * cs[i][0] * d1[i] ** 2
        ry = ry + L[i] * cs[i][1] * d1[i] ** 2
    d2[a], d2[b] = solve(rx, ry)
    T = casadi_torques(arm, th, d1, d2)
    tau = ca.vertcat(*[T[i] / tb[i] for i in range(n)])
    return x, par, tau, reach


def ratio_function(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                   kind="fourier", jacobian=True):
    """(x, par) -> (τ/Tmax (n K,), reach (K,)) and the same with their Jacobians in x,
    through the per-sample kernel mapped over the samples (:mod:`robopt.redundancy.mapped`;
    the same values as :func:`casadi_ratios`, built in milliseconds)."""
    import casadi as ca
    x, par, tau, reach = mapped_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                                       kind)
    tau, reach = ca.vec(tau.T), reach.T
    f = ca.Function("ratios", [x, par], [tau, reach])
    if not jacobian:
        return f, None
    j = ca.Function("ratios_jac", [x, par], [tau, reach, ca.jacobian(tau, x),
                                            ca.jacobian(reach, x)])
    return f, j


def slsqp_epigraph(ratio_fn, jac_fn, x0, par, msin2, maxiter, close_rows=None):
    """SciPy SLSQP on the epigraph with the exact CasADi Jacobians."""
    from scipy.optimize import minimize
    cache = {}

    def ev(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            tau, reach, jt, jr = (np.asarray(v) for v in jac_fn(x[:-1], par))
            cache[key] = tau.ravel(), reach.ravel(), jt, jr
        return cache[key]

    def g(x):
        tau, reach, _, _ = ev(x)
        return np.concatenate([x[-1] - tau, x[-1] + tau, reach - msin2])

    def dg(x):
        _, _, jt, jr = ev(x)
        one = np.ones((jt.shape[0], 1))
        return np.block([[-jt, one], [jt, one], [jr, np.zeros((jr.shape[0], 1))]])

    nz = x0.size
    cons = [{"type": "ineq", "fun": g, "jac": dg}]
    if close_rows is not None:
        D = np.c_[close_rows, np.zeros(close_rows.shape[0])]
        cons.append({"type": "eq", "fun": lambda x: D @ x, "jac": lambda x: D})
    res = minimize(lambda x: x[-1], x0, jac=lambda x: np.r_[np.zeros(nz - 1), 1.0],
                   constraints=cons, method="SLSQP",
                   options={"maxiter": int(maxiter), "ftol": 1e-12})
    return res.x, ("Solve_Succeeded" if res.success else f"SLSQP: {res.message}")


def epigraph_solver(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                     maxiter, close_rows=None, kind="fourier", hessian=None, options=None,
                     scaled=False):
    """IPOPT: min z s.t. z − τ ≥ 0, z + τ ≥ 0, reach ≥ min_sin² (bounds given at call).

    Built by :func:`robopt.redundancy.mapped.mapped_epigraph_solver` (the kernel of
    :func:`casadi_ratios` for one sample, mapped over the samples: the same
    constraints, built and differentiated in a fraction of the time); ``options``
    are extra IPOPT options; ``scaled`` adds the scale of the ratios as the last
    parameter (:func:`robopt.redundancy.mapped.mapped_epigraph_solver`)."""
    return mapped_epigraph_solver(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                                  maxiter, close_rows, kind, hessian, options, scaled)


def sx_epigraph_solver(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb, maxiter,
                       kind="fourier", hessian=None, options=None):
    """:func:`epigraph_solver` on the whole SX graph of :func:`casadi_ratios` (seconds to
    build with the exact Hessian; kept for the fallback polishes: from a rough start —
    a spline fitted to the all-angle nodes — its rounding is the one those polishes
    were tuned on, and the mapped build stalls on some, e.g. the no-turn open lap)."""
    import casadi as ca
    x, par, tau, reach = casadi_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                                       kind)
    z = ca.SX.sym("z")
    g = ca.vertcat(z - tau, z + tau, reach)
    nlp = {"x": ca.vertcat(x, z), "p": par, "f": z, "g": g}
    return ipopt_solver("redundancy", nlp, "epigraph", max_iter=int(maxiter),
                        hessian_approximation=hessian or HESSIAN, **(options or {})), x.numel() + 1


def free_nodes(arm, table, th0, wind, pair, elbow, tb, min_sin, maxiter):
    """Every joint angle free on N uniform nodes of a closed lap (periodic).

    Decision variables θ_i(s_k) (periodic part; ``wind`` (n,) whole turns added as
    a ramp) and z; θ', θ'' by periodic fourth-order central differences; the end
    effector on p(s_k) (equalities); elbow · sin(θ_b − θ_a) ≥ min_sin keeps the
    solved pair's branch; minimise z with ±τ_i(s_k)/Tmax_i ≤ z.
    Returns (θ (N, n), z, IPOPT status).
    """
    import casadi as ca
    N, n = th0.shape
    S = table.total
    L = arm.lengths
    h = S / N
    sk = np.arange(N) * h
    pk = table.point_at_s(sk)
    ramp = np.outer(2 * np.pi * sk / S, wind)  # (N, n)
    X = ca.SX.sym("x", N, n)
    z = ca.SX.sym("z")

    def sh(k):
        return X[[(i + k) % N for i in range(N)], :]

    d1 = (sh(-2) - 8 * sh(-1) + 8 * sh(1) - sh(2)) / (12 * h) + ca.DM(
        np.tile(2 * np.pi / S * wind, (N, 1)))
    d2 = (-sh(-2) + 16 * sh(-1) - 30 * X + 16 * sh(1) - sh(2)) / (12 * h * h)
    th = X + ca.DM(ramp)
    T = casadi_torques(arm, [th[:, i] for i in range(n)], [d1[:, i] for i in range(n)],
                       [d2[:, i] for i in range(n)])
    tau = ca.vertcat(*[T[i] / tb[i] for i in range(n)])
    ex = sum(L[i] * ca.cos(th[:, i]) for i in range(n)) - ca.DM(pk[:, 0])
    ey = sum(L[i] * ca.sin(th[:, i]) for i in range(n)) - ca.DM(pk[:, 1])
    a, b = pair
    br = elbow * ca.sin(th[:, b] - th[:, a])
    g = ca.vertcat(ex, ey, z - tau, z + tau, br)
    nlp = {"x": ca.vertcat(ca.vec(X), z), "f": z, "g": g}
    solver = ipopt_solver("redundancy_free", nlp, "nodes", max_iter=int(maxiter))
    x0p = th0 - ramp
    z0 = float(np.max(np.abs(np.asarray(ca.Function("t", [X], [tau])(x0p)))))
    nt = n * N
    res = solver(x0=np.r_[x0p.ravel(order="F"), z0],
                 lbg=np.r_[np.zeros(2 * N + 2 * nt), np.full(N, min_sin)],
                 ubg=np.r_[np.zeros(2 * N), np.full(2 * nt + N, np.inf)])
    x = np.asarray(res["x"]).ravel()
    Xs = x[:-1].reshape((N, n), order="F") + ramp
    return Xs, float(x[-1]), solver.stats()["return_status"]


#: lap="open": one-sided fourth-order stencils at the first/last two nodes.
_D1_END = ((-25 / 12, 4.0, -3.0, 4 / 3, -1 / 4), (-1 / 4, -5 / 6, 3 / 2, -1 / 2, 1 / 12))
_D2_END = ((15 / 4, -77 / 6, 107 / 6, -13.0, 61 / 12, -5 / 6),
           (5 / 6, -5 / 4, -1 / 3, 7 / 6, -1 / 2, 1 / 12))


def _open_stencils(N, h):
    """(N, N) sparse fourth-order d/ds, d²/ds² on N uniform nodes 0..S (no wrap)."""
    from scipy.sparse import lil_matrix
    D1, D2 = lil_matrix((N, N)), lil_matrix((N, N))
    for k in range(2, N - 2):
        for o, c in zip((-2, -1, 1, 2), (1, -8, 8, -1)):
            D1[k, k + o] = c / (12 * h)
        for o, c in zip((-2, -1, 0, 1, 2), (-1, 16, -30, 16, -1)):
            D2[k, k + o] = c / (12 * h * h)
    for r in range(2):
        for j, c in enumerate(_D1_END[r]):
            D1[r, j] = c / h
            D1[N - 1 - r, N - 1 - j] = -c / h
        for j, c in enumerate(_D2_END[r]):
            D2[r, j] = c / (h * h)
            D2[N - 1 - r, N - 1 - j] = c / (h * h)
    return D1.tocsc(), D2.tocsc()


def open_nodes(arm, table, th0, tb, maxiter, max_wall_time=None):
    """Every joint angle free on N nodes s = 0..S of ONE open lap.

    No periodicity and no branch constraint: the end poses and rates are free.
    θ', θ'' by fourth-order central differences inside, one-sided fourth-order
    stencils at the first/last two nodes; the end effector on p(s_k); minimise z
    with ±τ_i(s_k)/Tmax_i ≤ z (``max_wall_time``: IPOPT's cap, s; default the shared
    budget).  Returns (θ (N, n), z, IPOPT status).
    """
    import casadi as ca
    N, n = th0.shape
    S = table.total
    L = arm.lengths
    h = S / (N - 1)
    sk = np.linspace(0.0, S, N)
    pk = table.point_at_s(sk)
    D1, D2 = (ca.DM(d) for d in _open_stencils(N, h))
    X = ca.SX.sym("x", N, n)
    z = ca.SX.sym("z")
    d1, d2 = ca.mtimes(D1, X), ca.mtimes(D2, X)
    T = casadi_torques(arm, [X[:, i] for i in range(n)], [d1[:, i] for i in range(n)],
                       [d2[:, i] for i in range(n)])
    tau = ca.vertcat(*[T[i] / tb[i] for i in range(n)])
    ex = sum(L[i] * ca.cos(X[:, i]) for i in range(n)) - ca.DM(pk[:, 0])
    ey = sum(L[i] * ca.sin(X[:, i]) for i in range(n)) - ca.DM(pk[:, 1])
    g = ca.vertcat(ex, ey, z - tau, z + tau)
    nlp = {"x": ca.vertcat(ca.vec(X), z), "f": z, "g": g}
    extra = {} if max_wall_time is None else {"max_wall_time": float(max_wall_time)}
    solver = ipopt_solver("redundancy_open", nlp, "nodes", max_iter=int(maxiter), **extra)
    z0 = float(np.max(np.abs(np.asarray(ca.Function("t", [X], [tau])(th0)))))
    nt = n * N
    res = solver(x0=np.r_[th0.ravel(order="F"), z0],
                 lbg=np.zeros(2 * N + 2 * nt),
                 ubg=np.r_[np.zeros(2 * N), np.full(2 * nt, np.inf)])
    x = np.asarray(res["x"]).ravel()
    return x[:-1].reshape((N, n), order="F"), float(x[-1]), solver.stats()["return_status"]


def _polish(arm, table, C, turns, held_idx, pair, e, tb, msin2, maxiter, per_knot, kind,
            scaled, options, build="mapped"):
    """The exact epigraph over cubic B-spline coefficients C (m, M) on ``per_knot`` samples
    per coefficient (``kind`` "spline": periodic, "ospline": open, both ends sampled).

    ``scaled``: the ratios are divided by the start's peak ratio on these samples and the
    epigraph variable starts at :data:`POLISH_Z0` (a warm start just above the peak);
    otherwise it starts at 1 on the unscaled ratios.  ``build`` "mapped"
    (:func:`epigraph_solver`) or "sx" (:func:`sx_epigraph_solver`, unscaled).  Returns (C, IPOPT status)."""
    m, M = C.shape
    S = table.total
    periodic = kind == "spline"
    K = M * per_knot + (0 if periodic else 1)
    sk = np.arange(K) * (S / K) if periodic else np.linspace(0.0, S, K)
    pk, p1k, p2k = table.frame_at_s(sk)
    par = np.r_[turns, e]
    z0 = 1.0
    if scaled and build != "sx":
        f, _ = ratio_function(arm, None, held_idx, pair, M, periodic, S, sk, pk, p1k, p2k, tb,
                              kind, jacobian=False)
        tau0 = np.asarray(f(C.ravel(), par)[0]).ravel()
        peak = float(np.max(np.abs(tau0)))
        if np.isfinite(peak) and peak > 0:
            par, z0 = np.r_[par, peak], POLISH_Z0
        else:
            scaled = False
    else:
        scaled = False
    if build == "sx":
        solver, _ = sx_epigraph_solver(arm, held_idx, pair, M, periodic, S, sk, pk, p1k, p2k, tb,
                                       maxiter, kind=kind, hessian="exact", options=options)
    else:
        solver, _ = epigraph_solver(arm, None, held_idx, pair, M, periodic, S, sk, pk, p1k, p2k,
                                    tb, maxiter, kind=kind, hessian="exact", options=options,
                                    scaled=scaled)
    nt = arm.n * K
    res = solver(x0=np.r_[C.ravel(), z0], p=par,
                 lbg=np.r_[np.zeros(2 * nt), np.full(K, msin2)],
                 ubg=np.full(2 * nt + K, np.inf))
    x = np.asarray(res["x"]).ravel()
    return x[:-1].reshape(m, M), solver.stats()["return_status"]


def open_polish(arm, table, C, held_idx, pair, e, tb, msin2, maxiter, per_knot=4, scaled=False,
                options=None, build="sx"):
    """The exact epigraph (IPOPT, exact Hessian) over open cubic B-spline coefficients
    (see :func:`_polish` for ``scaled``, ``options`` (extra IPOPT options) and ``build``;
    the defaults are the original whole-graph polish)."""
    return _polish(arm, table, C, np.zeros(C.shape[0]), held_idx, pair, e, tb, msin2, maxiter,
                   per_knot, "ospline", scaled, options, build)


def spline_polish(arm, table, C, turns, held_idx, pair, e, tb, msin2, maxiter, per_knot=4,
                  scaled=False, options=None, build="sx"):
    """The exact epigraph (IPOPT, exact Hessian) over periodic cubic B-spline coefficients
    (see :func:`_polish` for ``scaled``, ``options`` (extra IPOPT options) and ``build``;
    the defaults are the original whole-graph polish)."""
    return _polish(arm, table, C, turns, held_idx, pair, e, tb, msin2, maxiter, per_knot,
                   "spline", scaled, options, build)
