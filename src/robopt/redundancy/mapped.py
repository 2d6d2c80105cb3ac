"""The epigraph problem built sample by sample: one small CasADi function, mapped.

:func:`casadi_ratios` (in :mod:`robopt.redundancy.transcriptions`) spells the
whole constraint vector out as one SX graph; its exact Hessian then takes
seconds to build and milliseconds to evaluate.  The same constraints factor as
a linear map and a per-sample kernel: the held angles and their s-rates at
sample k are rows of the basis matrices times the coefficients, and
τ_i(s_k)/Tmax_i and the reach margin depend only on those 3(n − 2) numbers and
the path's frame p, p', p'' at s_k.  :func:`sample_ratio_function` is that
kernel (an SX function of ~10 inputs, the same closed-form IK and dynamics);
:func:`mapped_epigraph_solver` maps it over the K samples in an MX graph, so
CasADi differentiates the kernel once (first and second order) instead of K
times.  Same problem, same constraint values to rounding.

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside.
"""

from __future__ import annotations

import numpy as np

from ..optimal import casadi_torques, ipopt_options
from .bases import basis
from .defaults import HESSIAN


def sample_ratio_function(arm, held_idx, pair, tb):
    """SX Function (u (3m,), frame (6,), elbow) -> (τ/Tmax (n,), reach (1,)) at one sample.

    u = (h_j, h'_j, h''_j for each held link j), frame = (p, p', p'') of the path.
    """
    import casadi as ca
    n, m = arm.n, len(held_idx)
    L = arm.lengths
    u = ca.SX.sym("u", 3 * m)
    fr = ca.SX.sym("frame", 6)
    e = ca.SX.sym("elbow")
    th, d1, d2 = [None] * n, [None] * n, [None] * n
    for j, i in enumerate(held_idx):
        th[i], d1[i], d2[i] = u[j], u[m + j], u[2 * m + j]
    a, b = pair
    qx, qy = fr[0], fr[1]
    for i in held_idx:
        qx = qx - L[i] * ca.cos(th[i])
        qy = qy - L[i] * ca.sin(th[i])
    La, Lb = L[a], L[b]
    cphi = (qx ** 2 + qy ** 2 - La ** 2 - Lb ** 2) / (2 * La * Lb)
    reach = 1 - cphi ** 2
    phi = e * ca.acos(cphi)
    th[a] = ca.atan2(qy, qx) - ca.atan2(Lb * ca.sin(phi), La + Lb * ca.cos(phi))
    th[b] = th[a] + phi
    cs = {i: (ca.cos(th[i]), ca.sin(th[i])) for i in range(n)}
    Jx = {i: -L[i] * cs[i][1] for i in range(n)}
    Jy = {i: L[i] * cs[i][0] for i in range(n)}
    det = Jx[a] * Jy[b] - Jx[b] * Jy[a]

    def solve(rx, ry):
        return (rx * Jy[b] - ry * Jx[b]) / det, (Jx[a] * ry - Jy[a] * rx) / det

    rx, ry = fr[2], fr[3]
    for i in held_idx:
        rx, ry = rx - Jx[i] * d1[i], ry - Jy[i] * d1[i]
    d1[a], d1[b] = solve(rx, ry)
    rx, ry = fr[4], fr[5]
    for i in held_idx:
        rx, ry = rx - Jx[i] * d2[i], ry - Jy[i] * d2[i]
    for i in range(n):
        rx = rx + L[i] * cs[i][0] * d1[i] ** 2
        ry = ry + L[i] * cs[i][1] * d1[i] ** 2
    d2[a], d2[b] = solve(rx, ry)
    T = casadi_torques(arm, th, d1, d2)
    tau = ca.vertcat(*[T[i] / tb[i] for i in range(n)])
    return ca.Function("ratio_sample", [u, fr, e], [tau, reach])


def _inputs(held_idx, B, periodic, S, sk, pk, p1k, p2k, kind, scaled=False):
    """MX x, par and the kernel inputs U (3m, K) = A x + c, frames (6, K); the basis rows
    A_r (K, m B) of U's rows r (h_j, h'_j, h''_j, j = 0..m−1).  par = (turns (m,), elbow)
    and, if ``scaled``, the scale of the ratios last."""
    import casadi as ca
    from scipy.sparse import csc_matrix, hstack
    m, K = len(held_idx), sk.size
    x = ca.MX.sym("x", m * B)
    par = ca.MX.sym("par", m + 2 if scaled else m + 1)
    bs = basis(sk, B, S, periodic, kind)
    B0, B1, B2 = (ca.DM(csc_matrix(b)) for b in bs)
    C = ca.reshape(x, B, m)  # column j: the coefficients of held link j
    w = 2 * np.pi / S
    turns = par[:m].T  # (1, m)
    h = ca.mtimes(B0, C) + ca.mtimes(ca.DM(sk * w), turns)
    h1 = ca.mtimes(B1, C) + ca.repmat(w * turns, K, 1)
    h2 = ca.mtimes(B2, C)
    U = ca.horzcat(h, h1, h2).T  # (3m, K)
    frames = ca.DM(np.c_[pk, p1k, p2k].T)  # (6, K)
    zero = csc_matrix((K, B))
    rows = [ca.DM(hstack([csc_matrix(b) if jj == j else zero for jj in range(m)]).tocsc())
            for b in bs for j in range(m)]
    return x, par, U, frames, rows


def mapped_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb, kind="fourier"):
    """MX (x, par) -> (τ/Tmax (n, K), reach (1, K)) through the mapped kernel."""
    import casadi as ca
    K = sk.size
    x, par, U, frames, _ = _inputs(held_idx, B, periodic, S, sk, pk, p1k, p2k, kind)
    F = sample_ratio_function(arm, held_idx, pair, tb).map(K)
    tau, reach = F(U, frames, ca.repmat(par[len(held_idx)], 1, K))
    return x, par, tau, reach


def _hessian_function(arm, held_idx, pair, tb, x, par, U, frames, rows, ng):
    """The exact Hessian of the epigraph's Lagrangian, Σ_k A_kᵀ W_k A_k: W_k the
    kernel's (3m, 3m) Hessian of (λ₂ − λ₁)·τ + λ₃ reach at sample k, A_k its basis
    rows (the constraints are linear in z and the closing rows)."""
    import casadi as ca
    n, m = arm.n, len(held_idx)
    K = frames.shape[1]
    F = sample_ratio_function(arm, held_idx, pair, tb)
    u, fr, e = (ca.SX.sym(nm, F.size1_in(i)) for i, nm in enumerate(("u", "fr", "e")))
    mu, nu = ca.SX.sym("mu", n), ca.SX.sym("nu")
    tau, reach = F(u, fr, e)
    Hk = ca.Function("ratio_sample_hess", [u, fr, e, mu, nu],
                     [ca.hessian(ca.dot(mu, tau) + nu * reach, u)[0]])
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    nt = n * K
    lm = ca.reshape(lam_g[nt:2 * nt] - lam_g[:nt], K, n).T  # (n, K)
    if par.numel() == m + 2:  # scaled ratios τ / (Tmax · scale)
        lm = lm / par[m + 1]
    W = Hk.map(K)(U, frames, ca.repmat(par[m], 1, K), lm, lam_g[2 * nt:2 * nt + K].T)
    q = 3 * m
    H = 0
    for r1 in range(q):
        for r2 in range(r1, q):
            wv = W[r1, r2::q].T  # (K, 1)
            term = ca.mtimes([rows[r1].T, ca.diag(wv), rows[r2]])
            H = H + (term if r1 == r2 else term + term.T)
    xz = ca.MX.sym("xz", x.numel() + 1)
    nx = x.numel()
    Hf = ca.Function("h", [x, par, lam_g], [H])
    Hx = Hf(xz[:nx], par, lam_g)
    Hfull = ca.blockcat([[Hx, ca.MX(nx, 1)], [ca.MX(1, nx), ca.MX(1, 1)]])
    return ca.Function("nlp_hess_l", [xz, par, lam_f, lam_g], [ca.triu(Hfull)],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])


def mapped_epigraph_solver(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb, maxiter,
                           close_rows=None, kind="fourier", hessian=None, options=None,
                           scaled=False):
    """IPOPT: min z s.t. z − τ ≥ 0, z + τ ≥ 0, reach ≥ min_sin² (bounds given at call),
    the constraints in the order of :func:`robopt.redundancy.transcriptions.epigraph_solver`
    (τ motor-major, then reach, then the closing rows).  ``scaled``: the parameter
    vector ends with a scale c and the ratios are τ/(Tmax c) (c = the start's peak
    ratio puts the epigraph variable near 1).  Returns (solver, number of variables)."""
    import casadi as ca
    K = sk.size
    x, par, U, frames, rows = _inputs(held_idx, B, periodic, S, sk, pk, p1k, p2k, kind, scaled)
    F = sample_ratio_function(arm, held_idx, pair, tb).map(K)
    tau, reach = F(U, frames, ca.repmat(par[len(held_idx)], 1, K))
    if scaled:
        tau = tau / par[len(held_idx) + 1]
    z = ca.MX.sym("z")
    tv = ca.vec(tau.T)  # motor-major: all K samples of motor 0, then motor 1, ...
    g = ca.vertcat(z - tv, z + tv, reach.T)
    if close_rows is not None:
        g = ca.vertcat(g, ca.mtimes(ca.DM(close_rows), x))
    nlp = {"x": ca.vertcat(x, z), "p": par, "f": z, "g": g}
    hessian = hessian or HESSIAN
    extra = {}
    if hessian == "exact":
        extra["hess_lag"] = _hessian_function(arm, held_idx, pair, tb, x, par, U, frames, rows,
                                              g.numel())
    opts = {"ipopt": ipopt_options("epigraph", **{"max_iter": int(maxiter),
                                                  "hessian_approximation": hessian,
                                                  **(options or {})}),
            "print_time": 0, "show_eval_warnings": False, **extra}
    return ca.nlpsol("redundancy_mapped", "ipopt", nlp, opts), x.numel() + 1
