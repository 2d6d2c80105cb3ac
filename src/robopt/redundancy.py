"""Optimised redundancy at constant speed: the held angle as a smooth function of s.

:mod:`robopt.planning` holds n − 2 absolute angles *constant* and solves the
remaining pair in closed form.  Here the held angles vary along the path —
``h(s)``, a short Fourier series in the lap's phase for a closed path (plus
``turns`` whole revolutions over the lap), a Legendre polynomial in s for an
open one — and are chosen to maximise the top constant speed V*.

At constant speed with no gravity, web motion or load, ω = V θ'(s) and
α = V² θ''(s), so the motor torques are exactly T(s) = V² τ(s) with
τ = inverse_dynamics(θ, θ', θ'').  V* = min_{i,s} sqrt(Tmax_i / |τ_i(s)|), and
maximising it is minimising ``z = max_{i,s} |τ_i(s)| / Tmax_i``: an epigraph
problem (minimise z subject to ±τ_i(s_k)/Tmax_i ≤ z at K samples) solved by
SLSQP over the few coefficients.  The same coefficients minimise the peak
torque ratio max_i |T_i|/Tmax_i at *any* given speed (T = V² τ), so
"minimise the peak torque at speed V" is the same problem (see
:meth:`RedundancyResult.peak_ratio_at`).  As in :func:`robopt.planning.max_speed`
the motion passes s = 0 already at speed V (not from rest).

Exact rates along the path (held angles ``h``, free pair ``a, b``)::

    J_free θ'_free  = p'(s)  − J_held h'(s)
    J_free θ''_free = p''(s) − J_held h''(s) + Σ_i L_i u(θ_i) θ'_i²

with u(θ) = (cos θ, sin θ); the pair's angles come from the two-link closed
form given the held ones.  After the optimisation V* is re-evaluated on a fine
grid (``check_samples``) and each near-binding peak is polished in continuous s
(bounded Brent search), so max |T|/Tmax ≤ 1 holds at V* between samples too.

Public API: :func:`optimise_redundancy`, :class:`RedundancyResult`,
:class:`HeldAngle`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from .dynamics import inverse_dynamics
from .errors import ConvergenceError, InfeasibleError, InputError
from .model import Arm
from .optimal import casadi_torques  # re-exported: robopt.redundancy.casadi_torques
from .ik import held_pair_ik
from .planning import max_speed, motor_names, path_frames, path_table, torque_bounds

#: Default number of Fourier harmonics (closed path) / polynomial degree (open path).
DEFAULT_TERMS = 6
#: Samples of the optimisation's epigraph constraints.
DEFAULT_SAMPLES = 241
#: Samples of the final check of V*.
CHECK_SAMPLES = 8001
#: Smallest |sin| of the solved pair's relative angle allowed during the optimisation.
MIN_SIN = 1e-3
#: IPOPT Hessian: "limited-memory" (L-BFGS) is faster here than the exact one.
HESSIAN = "limited-memory"
#: Constant starts: offsets (rad) from the arm's initial held angles.
OFFSETS = (0.0, 0.5, -0.5, 1.0, -1.0, np.pi)
#: Crank starts: park points at these fractions of the path's centroid (toward the base).
PARKS = (0.95, 0.9)
#: method="free": nodes of the all-angle transcription, knots of the spline held angle.
FREE_NODES = 200
KNOTS = 200
#: lap="open": the tool angle as a clamped cubic B-spline of (coefficients, exact
#: epigraph samples per coefficient), by full_turn.  Measured: the no-turn lap stalls
#: at (70, 16); the full turn gives 11.75 with (100, 10), 11.837 with (70, 16); a fit
#: on ~200 coefficients to the 201 nodes is ill-conditioned (it oscillates).
OPEN_SPLINE = {True: (70, 14), False: (100, 4)}
#: lap="open" starts: crank park at this fraction of the centroid; no-turn park point.
OPEN_CRANK = 0.95
OPEN_PARK = (1.5, 0.0)


@dataclass(frozen=True, eq=False)
class HeldAngle:
    """h(s) for each held link: (n − 2, B) coefficients on a basis in s.

    Closed path (``periodic``): with φ = 2π s / S,
    ``h(s) = c0 + turns·φ + Σ_j (a_j cos jφ + b_j sin jφ)``, coefficients
    ordered (c0, a_1, b_1, a_2, b_2, ...).  Open path: ``h(s) = Σ_k c_k P_k(x)``,
    Legendre polynomials of x = 2 s / S − 1.
    """

    coeffs: np.ndarray
    turns: np.ndarray
    length: float
    periodic: bool
    kind: str = "fourier"

    def __call__(self, s):
        """(h, h', h''), each (N, n − 2), rad, rad/length, rad/length²."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        B0, B1, B2 = _basis(s, self.coeffs.shape[1], self.length, self.periodic, self.kind)
        h, h1, h2 = B0 @ self.coeffs.T, B1 @ self.coeffs.T, B2 @ self.coeffs.T
        w = 2 * np.pi / self.length
        h = h + np.outer(s * w, self.turns)
        h1 = h1 + w * self.turns[None, :]
        return h, h1, h2


def _spline_basis(s, M, S):
    """Periodic uniform cubic B-spline on M knots over [0, S): values, d/ds, d²/ds², (N, M)."""
    h = S / M
    u = np.mod(s, S) / h
    i = np.minimum(np.floor(u).astype(int), M - 1)
    t = u - i
    b = [(1 - t) ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6,
         (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6, t ** 3 / 6]
    b1 = [-(1 - t) ** 2 / 2, (3 * t ** 2 - 4 * t) / 2, (-3 * t ** 2 + 2 * t + 1) / 2, t ** 2 / 2]
    b2 = [1 - t, 3 * t - 2, 1 - 3 * t, t]
    N = s.size
    out = [np.zeros((N, M)) for _ in range(3)]
    rows = np.arange(N)
    for r in range(4):
        col = (i + r - 1) % M
        np.add.at(out[0], (rows, col), b[r])
        np.add.at(out[1], (rows, col), b1[r] / h)
        np.add.at(out[2], (rows, col), b2[r] / (h * h))
    return out


def _open_spline_basis(s, M, S):
    """Clamped (non-periodic) cubic B-spline, M coefficients, uniform knots on [0, S]."""
    from scipy.interpolate import BSpline
    t = _open_knots(M, S)
    s = np.clip(np.asarray(s, dtype=float), 0.0, S)
    out = []
    for d in range(3):
        b = BSpline.design_matrix(s, t, 3).toarray() if d == 0 else None
        if b is None:
            spl = BSpline(t, np.eye(M), 3).derivative(d)
            b = spl(s)
        out.append(b)
    return out


def _open_knots(M, S):
    inner = np.linspace(0.0, S, M - 2)
    return np.r_[[0.0] * 3, inner, [S] * 3]


def _basis(s, B, S, periodic, kind="fourier"):
    """Basis values and first/second s-derivatives, each (N, B)."""
    if kind == "spline":
        return _spline_basis(s, B, S)
    if kind == "ospline":
        return _open_spline_basis(s, B, S)
    N = s.size
    out = [np.zeros((N, B)) for _ in range(3)]
    if periodic:
        w = 2 * np.pi / S
        ph = w * s
        out[0][:, 0] = 1.0
        for j in range(1, (B - 1) // 2 + 1):
            c, sn = np.cos(j * ph), np.sin(j * ph)
            jw = j * w
            out[0][:, 2 * j - 1], out[0][:, 2 * j] = c, sn
            out[1][:, 2 * j - 1], out[1][:, 2 * j] = -jw * sn, jw * c
            out[2][:, 2 * j - 1], out[2][:, 2 * j] = -jw * jw * c, -jw * jw * sn
    else:
        from numpy.polynomial import legendre as leg
        x = 2 * s / S - 1
        for k in range(B):
            c = np.zeros(B)
            c[k] = 1.0
            out[0][:, k] = leg.legval(x, c)
            out[1][:, k] = leg.legval(x, leg.legder(c, 1)) * (2 / S)
            out[2][:, k] = leg.legval(x, leg.legder(c, 2)) * (2 / S) ** 2 if k >= 2 else 0.0
    return out


def _layout(n, redundancy):
    if redundancy == "tool":
        return list(range(2, n)), (0, 1)
    if redundancy == "first":
        return list(range(n - 2)), (n - 2, n - 1)
    raise InputError("redundancy", redundancy, "must be 'tool' or 'first'", "redundancy")


def _evaluate(arm, held_idx, pair, elbow, h, h1, h2, p, p1, p2):
    """θ, θ', θ'' (N, n) and ``reach`` (N,) by the kernel :func:`robopt.ik.held_pair_ik`.

    Unreachable samples are clipped to the nearest stretched/folded pose;
    ``reach`` is 1 − cos² of the pair's relative angle before clipping
    (negative when out of reach).
    """
    r = held_pair_ik(arm, p, held_idx, h, pair=pair, elbow=elbow, target_rates=(p1, p2),
                     held_rates=(h1, h2))
    return r.theta, r.rates[0], r.rates[1], r.reach


@dataclass(frozen=True, eq=False)
class RedundancyResult:
    """The optimised redundancy along the path at its top constant speed.

    Attributes
    ----------
    v_max : V*, length/s.   lap_time : path length / V*, s.
    s : (N,) arc lengths of the check grid.   points : (N, 2) p(s).
    theta, dtheta, ddtheta : (N, n) θ (rad), θ'(s), θ''(s) on that grid.
    torque : (N, n) motor torques at V* (= V*² τ(s)).
    held : indices of the held (varying) links; ``pair`` the solved pair.
    held_angle : :class:`HeldAngle` (callable: h, h', h'' at any s).
    turns : (n − 2,) whole turns of each held angle over a closed lap (0 or ±1).
    elbow : ±1, the pair's branch.   redundancy : "tool" or "first".
    full_turn : whether a full turn was allowed.
    limiting_motor, limiting_name, limiting_s, limiting_point : where the bound binds.
    torque_max : (n,) bounds.   peak_torque : (n,) max |T_i| at V* on the grid.
    peak_ratio : max_i,s |T_i|/Tmax_i at V* (≤ 1 up to rounding).
    min_sin : smallest |sin| of the pair's relative angle (distance from a singularity).
    fixed_v_max : V* of the planning module's constant hold of the same links at
        the arm's initial angles (None if it could not be computed).
    guesses : list of dicts {label, turns, elbow, v_max, status} for every start.
    seconds : wall time.
    free_v_max : ``method="free"`` only: V* of the all-angle transcription on its
        nodes (finite differences; an estimate of the attainable V*, not checked).
    lap : "periodic" or "open" (one open lap: end poses and rates free).
    """

    v_max: float
    lap_time: float
    s: np.ndarray
    points: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    torque: np.ndarray
    held: tuple
    pair: tuple
    held_angle: HeldAngle
    turns: np.ndarray
    elbow: int
    redundancy: str
    full_turn: bool
    limiting_motor: int
    limiting_name: str
    limiting_s: float
    limiting_point: np.ndarray
    torque_max: np.ndarray
    peak_torque: np.ndarray
    peak_ratio: float
    min_sin: float
    fixed_v_max: float | None
    guesses: list = field(default_factory=list)
    seconds: float = 0.0
    free_v_max: float | None = None
    lap: str = "periodic"
    _arm: Arm = field(default=None, repr=False)
    _table: object = field(default=None, repr=False)

    def ik_at(self, s):
        """(θ, θ', θ'') (N, n) at arc lengths ``s`` — exact, any s in [0, length]."""
        return held_angle_ik(self._arm, self._table, self.held_angle, list(self.held), self.pair,
                   self.elbow, np.atleast_1d(np.asarray(s, dtype=float)))[:3]

    def torque_at(self, s, speed=None):
        """(N, n) motor torques at arc lengths ``s`` at constant ``speed`` (default V*)."""
        V = self.v_max if speed is None else float(speed)
        th, d1, d2 = self.ik_at(s)
        return V * V * inverse_dynamics(_free(self._arm), th, d1, d2)

    def peak_ratio_at(self, speed, samples=CHECK_SAMPLES):
        """max_i,s |T_i|/Tmax_i at constant ``speed`` — the peak-torque form of the problem."""
        s = np.linspace(0.0, self._table.total, int(samples))
        return float(np.max(np.abs(self.torque_at(s, speed)) / self.torque_max))


def _free(arm):
    return arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0)


def held_angle_ik(arm, table, ha, held_idx, pair, elbow, s):
    """(θ, θ', θ'', reach) at arc lengths ``s`` for the held angle ``ha`` (:class:`HeldAngle`)
    on the arc-length table ``table``: the exact kernel, any s in [0, length]."""
    h, h1, h2 = ha(s)
    p, p1, p2 = path_frames(table, s)  # one arc-length inversion for the three
    return _evaluate(arm, held_idx, pair, elbow, h, h1, h2, p, p1, p2)


def _casadi_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb, kind="fourier"):
    """SX (x, par) -> (τ/Tmax stacked (n K,), reach (K,)): the exact IK and dynamics."""
    import casadi as ca
    n, m = arm.n, len(held_idx)
    L = arm.lengths
    x = ca.SX.sym("x", m * B)
    par = ca.SX.sym("par", m + 1)
    from scipy.sparse import csc_matrix
    B0, B1, B2 = (ca.DM(csc_matrix(b)) for b in _basis(sk, B, S, periodic, kind))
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


def _ratio_function(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb):
    import casadi as ca
    x, par, tau, reach = _casadi_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb)
    f = ca.Function("ratios", [x, par], [tau, reach])
    j = ca.Function("ratios_jac", [x, par], [tau, reach, ca.jacobian(tau, x),
                                            ca.jacobian(reach, x)])
    return f, j


def _slsqp(ratio_fn, jac_fn, x0, par, msin2, maxiter, close_rows=None):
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


def _epigraph_solver(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                     maxiter, close_rows=None, kind="fourier", hessian=None):
    """IPOPT: min z s.t. z − τ ≥ 0, z + τ ≥ 0, reach ≥ min_sin² (bounds given at call)."""
    import casadi as ca
    x, par, tau, reach = _casadi_ratios(arm, held_idx, pair, B, periodic, S, sk, pk, p1k, p2k, tb,
                                        kind)
    z = ca.SX.sym("z")
    g = ca.vertcat(z - tau, z + tau, reach)
    if close_rows is not None:
        g = ca.vertcat(g, ca.mtimes(ca.DM(close_rows), x))
    nlp = {"x": ca.vertcat(x, z), "p": par, "f": z, "g": g}
    opts = {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(maxiter), "tol": 1e-9,
                      "acceptable_tol": 1e-6, "acceptable_iter": 5,
                      "hessian_approximation": hessian or HESSIAN},
            "print_time": 0, "show_eval_warnings": False}
    return ca.nlpsol("redundancy", "ipopt", nlp, opts), x.numel() + 1


def fit_held_angle(values, s, B, S, periodic, turns, kind="fourier"):
    """Least-squares coefficients (B,) of a held-angle history ``values`` (N,) at arc
    lengths ``s`` on the basis ``kind`` ("fourier", "spline", "ospline") of B terms
    over a path of length S (``turns`` whole turns removed first)."""
    B0, _, _ = _basis(s, B, S, periodic, kind)
    y = values - turns * 2 * np.pi * s / S
    return np.linalg.lstsq(B0, y, rcond=None)[0]


_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb, check_samples):
    """max_i,s |τ_i|/Tmax_i on a fine grid, near-binding peaks polished in continuous s.

    Returns (zmax, (s, motor), θ, θ', θ'', τ) on the grid; raises InfeasibleError
    if the motion leaves the arm's reach between samples.
    """
    S = table.total
    s = np.linspace(0.0, S, int(check_samples))
    th, d1, d2, reach = held_angle_ik(arm, table, ha, held_idx, pair, e, s)
    if np.any(reach < 0):
        raise InfeasibleError("the optimised redundancy leaves the arm's reach between samples; "
                              "increase samples")
    tau = inverse_dynamics(free_arm, th, d1, d2)
    r = np.abs(tau) / tb
    zmax = float(r.max())
    k0, j0 = np.unravel_index(int(np.argmax(r)), r.shape)
    where = (float(s[k0]), int(j0))

    def r_at(x, j):
        one = held_angle_ik(arm, table, ha, held_idx, pair, e, np.array([x]))
        return abs(inverse_dynamics(free_arm, *one[:3])[0, j]) / tb[j]

    h = s[1] - s[0]
    for j in range(arm.n):
        col = r[:, j]
        cand = np.flatnonzero((col >= 0.98 * zmax) & (col >= np.r_[-1, col[:-1]])
                              & (col >= np.r_[col[1:], -1]))
        cand = cand[np.argsort(-col[cand])][:200]  # the highest first (flat optima)
        for k in cand:
            # the torque need not be unimodal between grid points (the path table's
            # and the spline's pieces): sample the cell densely, then Brent there
            lo, hi = max(s[k] - h, 0.0), min(s[k] + h, S)
            xs = np.linspace(lo, hi, 41)
            one = held_angle_ik(arm, table, ha, held_idx, pair, e, xs)
            rs = np.abs(inverse_dynamics(free_arm, *one[:3])[:, j]) / tb[j]
            i = int(np.argmax(rs))
            if rs[i] > zmax:
                zmax, where = float(rs[i]), (float(xs[i]), j)
            d = xs[1] - xs[0]
            res = minimize_scalar(lambda x: -r_at(x, j), method="bounded",
                                  bounds=(max(xs[i] - d, lo), min(xs[i] + d, hi)),
                                  options={"xatol": 1e-12 * S})
            if -res.fun > zmax:
                zmax, where = float(-res.fun), (float(res.x), j)
    return zmax, where, th, d1, d2, tau


def _free_nodes(arm, table, th0, wind, pair, elbow, tb, min_sin, maxiter):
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
    opts = {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(maxiter), "tol": 1e-10,
                      "acceptable_tol": 1e-7, "mu_strategy": "adaptive"},
            "print_time": 0, "show_eval_warnings": False}
    solver = ca.nlpsol("redundancy_free", "ipopt", nlp, opts)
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


def _open_nodes(arm, table, th0, tb, maxiter):
    """Every joint angle free on N nodes s = 0..S of ONE open lap.

    No periodicity and no branch constraint: the end poses and rates are free.
    θ', θ'' by fourth-order central differences inside, one-sided fourth-order
    stencils at the first/last two nodes; the end effector on p(s_k); minimise z
    with ±τ_i(s_k)/Tmax_i ≤ z.  Returns (θ (N, n), z, IPOPT status).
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
    opts = {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(maxiter), "tol": 1e-10,
                      "acceptable_tol": 1e-7, "mu_strategy": "adaptive"},
            "print_time": 0, "show_eval_warnings": False}
    solver = ca.nlpsol("redundancy_open", "ipopt", nlp, opts)
    z0 = float(np.max(np.abs(np.asarray(ca.Function("t", [X], [tau])(th0)))))
    nt = n * N
    res = solver(x0=np.r_[th0.ravel(order="F"), z0],
                 lbg=np.zeros(2 * N + 2 * nt),
                 ubg=np.r_[np.zeros(2 * N), np.full(2 * nt, np.inf)])
    x = np.asarray(res["x"]).ravel()
    return x[:-1].reshape((N, n), order="F"), float(x[-1]), solver.stats()["return_status"]


def _open_polish(arm, table, C, held_idx, pair, e, tb, msin2, maxiter, per_knot=4):
    """The exact epigraph (IPOPT, exact Hessian) over open cubic B-spline coefficients."""
    m, M = C.shape
    S = table.total
    K = M * per_knot + 1
    sk = np.linspace(0.0, S, K)
    pk, p1k, p2k = table.frame_at_s(sk)
    solver, _ = _epigraph_solver(arm, None, held_idx, pair, M, False, S, sk, pk, p1k, p2k, tb,
                                 maxiter, kind="ospline", hessian="exact")
    nt = arm.n * K
    res = solver(x0=np.r_[C.ravel(), 1.0], p=np.r_[np.zeros(m), e],
                 lbg=np.r_[np.zeros(2 * nt), np.full(K, msin2)],
                 ubg=np.full(2 * nt + K, np.inf))
    x = np.asarray(res["x"]).ravel()
    return x[:-1].reshape(m, M), solver.stats()["return_status"]


def _spline_polish(arm, table, C, turns, held_idx, pair, e, tb, msin2, maxiter, per_knot=4):
    """The exact epigraph (IPOPT, exact Hessian) over periodic cubic B-spline coefficients."""
    m, M = C.shape
    S = table.total
    K = M * per_knot
    sk = np.arange(K) * (S / K)
    pk, p1k, p2k = table.frame_at_s(sk)
    solver, _ = _epigraph_solver(arm, None, held_idx, pair, M, True, S, sk, pk, p1k, p2k, tb,
                                 maxiter, kind="spline", hessian="exact")
    nt = arm.n * K
    res = solver(x0=np.r_[C.ravel(), 1.0], p=np.r_[turns, e],
                 lbg=np.r_[np.zeros(2 * nt), np.full(K, msin2)],
                 ubg=np.full(2 * nt + K, np.inf))
    x = np.asarray(res["x"]).ravel()
    return x[:-1].reshape(m, M), solver.stats()["return_status"]


def optimise_redundancy(arm: Arm, path, torque_max=None, *, redundancy="tool", full_turn=True,
                        terms=DEFAULT_TERMS, samples=DEFAULT_SAMPLES,
                        check_samples=CHECK_SAMPLES, elbow=None, guesses=None,
                        min_sin=MIN_SIN, maxiter=200, compare=True,
                        offsets=OFFSETS, parks=PARKS, method="ipopt",
                        periodic=None, nodes=FREE_NODES, knots=KNOTS, lap="periodic",
                        open_knots=None) -> RedundancyResult:
    """Held angles h(s) that maximise the top constant speed V* along ``path``.

    Parameters
    ----------
    arm : Arm, n ≥ 3 links; gravity, web and load are ignored (closed form
        T = V² τ(s), as :func:`robopt.planning.max_speed` with ``method="closed"``).
    path : robopt.paths Path or ArcLengthTable (absolute frame).
    torque_max : (n,) or scalar |T| bounds; default the links' ``torque_max``.
    redundancy : "tool" (links 2..n−1 vary, links 0, 1 solved) or "first"
        (links 0..n−3 vary, the last two solved).
    full_turn : closed paths only — True lets the outermost varying link (the
        tool for "tool", link 0 for "first") make one whole turn (±2π) over the
        lap; False forces every held angle back to its start (total change 0).
    terms : harmonics per held angle (closed path: 1 + 2·terms coefficients) or
        polynomial degree (open path: terms + 1 coefficients).
    samples : K, samples of the epigraph constraints during the optimisation.
    check_samples : samples of the final evaluation of V* (then polished).
    elbow : ±1 to fix the pair's branch; default both are tried.
    guesses : optional extra starts, each a callable s -> (N, n − 2) held angles
        (fitted onto the basis) with an optional ``turns`` attribute.
    min_sin : the pair's |sin(relative angle)| is kept ≥ this at the samples.
    compare : also compute the fixed-hold V* of :func:`robopt.planning.max_speed`.
    offsets : constant starts, offsets (rad) from the arm's initial held angles.
    parks : crank starts (full turn allowed): the outermost varying link points
        from ``f`` × the path's centroid to p(s), for each f.
    periodic : closed paths — True (default): the held angle is a Fourier
        series (plus the turns), so the motion repeats lap after lap with
        continuous rates; False: a Legendre polynomial of degree ``terms``
        constrained only to h(S) − h(0) = 2π·turns (one lap, rates at the ends free).
    method : "ipopt" (CasADi/IPOPT, L-BFGS Hessian; default) or "slsqp" (SciPy
        SLSQP with the exact CasADi Jacobians: faster per start but it stalls
        when a step leaves the arm's reach — measured 3.2 vs 4.0 ft/s) or "free"
        (closed periodic paths: the IPOPT stage, then (1) every joint angle free on
        ``nodes`` nodes in s — end effector on the path at each node, periodic
        fourth-order finite differences for θ', θ'', the pair kept on the best
        start's branch — warm-started from it, then (2) the held angle as a
        periodic cubic B-spline on ``knots`` knots fitted to (1) and polished by
        the exact epigraph (4 samples per knot); the better exact V* is returned).
    nodes, knots : grids of ``method="free"``.
    lap : "periodic" (default; everything above) or "open": ONE open lap of a
        closed path — every joint angle free on ``nodes`` + 1 nodes s = 0..S, no
        periodicity and no branch constraint (end poses and rates free), fourth-
        order central differences inside and one-sided fourth-order stencils at
        the first/last two nodes, the end effector on p(s_k); started from the
        crank (the tool from 0.95 × the centroid to p(s), full_turn=True) or with
        the tool's joint parked at (1.5, 0) (full_turn=False), pair on elbow +1;
        then the tool angle as a clamped (non-periodic) cubic B-spline of
        ``open_knots`` coefficients (default by full_turn, ``OPEN_SPLINE``) fitted to the nodes, the first two links by
        the closed form, polished by the exact epigraph and checked exactly.
        ``redundancy="tool"`` and n = 3 only.

    Returns
    -------
    RedundancyResult (the best start; every start is listed in ``guesses``).

    Raises
    ------
    InputError : bad arguments.   ConvergenceError : no start gives a feasible
    (reachable, non-singular) motion.
    """
    t_start = time.perf_counter()
    if not isinstance(arm, Arm) or arm.n < 3:
        raise InputError("arm", getattr(arm, "n", arm), "must be an Arm with at least 3 links",
                         "redundancy")
    table = path_table(path)
    tb, _ = torque_bounds(arm, torque_max)
    held_idx, pair = _layout(arm.n, redundancy)
    for name, v, lo in (("terms", terms, 0), ("samples", samples, 16),
                        ("check_samples", check_samples, 101), ("maxiter", maxiter, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 100_000:
            raise InputError(name, v, f"must be an integer from {lo} to 100000", "redundancy")
    if elbow not in (None, 1, -1):
        raise InputError("elbow", elbow, "must be +1, -1 or None", "redundancy")
    if not (isinstance(min_sin, (int, float)) and 0 <= min_sin < 1):
        raise InputError("min_sin", min_sin, "must be in [0, 1)", "redundancy")
    if not isinstance(full_turn, bool):
        raise InputError("full_turn", full_turn, "must be True or False", "redundancy")
    closed = bool(table.path.closed)
    if lap not in ("periodic", "open"):
        raise InputError("lap", lap, "must be 'periodic' or 'open'", "redundancy")
    if lap == "open":
        if not closed or redundancy != "tool" or arm.n != 3:
            raise InputError("lap", lap, "'open' needs a closed path, redundancy='tool' and "
                             "a 3-link arm", "redundancy")
        M, per_knot = OPEN_SPLINE[full_turn]
        M = M if open_knots is None else open_knots
        for name, v, lo in (("nodes", nodes, 40), ("open_knots", M, 8)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 5000:
                raise InputError(name, v, f"must be an integer from {lo} to 5000", "redundancy")
        return _open_lap(arm, table, tb, full_turn, int(nodes), int(M), per_knot, min_sin,
                         maxiter, check_samples, compare, t_start)
    periodic = closed if periodic is None else (bool(periodic) and closed)
    # a closed lap with a non-periodic basis: h(S) − h(0) = 2π turns, rates free
    close_rows = None
    if closed and not periodic:
        e0, e1 = (_basis(np.array([x]), terms + 1, table.total, False)[0][0]
                  for x in (0.0, table.total))
        close_rows = np.kron(np.eye(len(held_idx)), (e1 - e0)[None, :])
    S = table.total
    m = len(held_idx)
    B = 1 + 2 * terms if periodic else terms + 1
    outer = len(held_idx) - 1 if redundancy == "tool" else 0
    free_arm = _free(arm)
    sk = np.linspace(0.0, S, int(samples), endpoint=not periodic)
    pk, p1k, p2k = table.frame_at_s(sk)

    # ---- one CasADi/IPOPT epigraph problem, parameters (turns, elbow) ---------------
    if method not in ("slsqp", "ipopt", "free"):
        raise InputError("method", method, "must be 'slsqp', 'ipopt' or 'free'", "redundancy")
    if method == "free":
        if not periodic:
            raise InputError("method", method, "'free' needs a closed path (periodic)",
                             "redundancy")
        for name, v, lo in (("nodes", nodes, 40), ("knots", knots, 8)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 5000:
                raise InputError(name, v, f"must be an integer from {lo} to 5000", "redundancy")
    ratio_fn, jac_fn = _ratio_function(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk,
                                       p1k, p2k, tb)
    if method in ("ipopt", "free"):
        solver, nx = _epigraph_solver(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk,
                                      p1k, p2k, tb, maxiter, close_rows)
    nclose = 0 if close_rows is None else close_rows.shape[0]
    K = sk.size
    nt = arm.n * K

    # ---- starts -------------------------------------------------------------------
    theta0 = np.asarray(arm.theta0, dtype=float)
    starts = []  # (label, turns (m,), coeffs (m, B))
    turn_options = [0]
    if closed and full_turn:
        turn_options += [1, -1]
    centre = table.point_at_s(np.linspace(0, S, 401)).mean(axis=0)
    sg = np.linspace(0, S, 401, endpoint=not periodic)
    for k in turn_options:
        turns = np.zeros(m)
        turns[outer] = k
        if k == 0:
            for c0 in offsets:
                C = np.zeros((m, B))
                C[:, 0] = theta0[held_idx] + c0
                starts.append((f"constant {math.degrees(c0):+.0f} deg", turns, C))
            continue
        # crank: the outermost varying link points from a park point near the path's
        # centre (pulled toward the base by a few per cent) to p(s)
        for f in parks:
            park = centre * f
            d = table.point_at_s(sg) - park
            ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
            wind = (ang[-1] - ang[0] + (ang[1] - ang[0])) / (2 * np.pi)
            if round(wind) != k:
                continue
            if redundancy == "first":  # link 0 turning: crank about the base
                ang = np.unwrap(np.arctan2(table.point_at_s(sg)[:, 1], table.point_at_s(sg)[:, 0]))
            C = np.zeros((m, B))
            for j in range(m):
                C[j] = fit_held_angle(ang if j == outer else np.full_like(ang, theta0[held_idx[j]]),
                                  sg, B, S, periodic, turns[j])
            starts.append((f"crank {k:+d} turn about {f:.2f} x centre", turns, C))
    for g in guesses or ():
        vals = np.asarray(g(sg), dtype=float).reshape(sg.size, -1)
        turns = np.asarray(getattr(g, "turns", np.zeros(m)), dtype=float).reshape(m)
        C = np.stack([fit_held_angle(vals[:, j], sg, B, S, periodic, turns[j]) for j in range(m)])
        starts.append((getattr(g, "label", "user guess"), turns, C))
    elbows = (1, -1) if elbow is None else (elbow,)

    tried = []
    best = None
    msin2 = min_sin ** 2
    for label, turns, C in starts:
        for e in elbows:
            par = np.r_[turns, e]
            x0c = C.ravel()
            tau0, reach0 = (np.asarray(v).ravel() for v in ratio_fn(x0c, par))
            rec = {"label": label, "turns": int(turns[outer]), "elbow": e}
            if not np.all(np.isfinite(tau0)) or reach0.min() < 0:
                rec.update(v_max=0.0, status="start unreachable")
                tried.append(rec)
                continue
            z0 = float(np.max(np.abs(tau0)))
            if method in ("ipopt", "free"):
                res = solver(x0=np.r_[x0c, z0], p=par,
                             lbg=np.r_[np.full(2 * nt, 0.0), np.full(K, msin2),
                                       np.zeros(nclose)],
                             ubg=np.r_[np.full(2 * nt + K, np.inf), np.zeros(nclose)])
                x = np.asarray(res["x"]).ravel()
                status = solver.stats()["return_status"]
            else:
                x, status = _slsqp(ratio_fn, jac_fn, np.r_[x0c, z0], par, msin2, maxiter,
                                   close_rows)
            tau, reach = (np.asarray(v).ravel() for v in ratio_fn(x[:-1], par))
            ok = bool(np.all(np.isfinite(tau)) and reach.min() >= msin2 * 0.999)
            z = float(np.max(np.abs(tau))) if ok else math.inf
            rec.update(v_max=1 / math.sqrt(z) if ok and z > 0 else 0.0,
                       status=status if ok else "unreachable or singular")
            if ok and (best is None or z < best[0]):
                best = (z, x[:-1].reshape(m, B), turns, e)
            tried.append(rec)
    if best is None:
        raise ConvergenceError(f"no start gave a reachable, non-singular motion "
                               f"({len(tried)} tried: {[r['label'] for r in tried]})")
    _, C, turns, e = best
    ha = HeldAngle(C, turns, S, periodic)
    zmax, where, th, d1, d2, tau = _exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb,
                                                check_samples)
    s = np.linspace(0.0, S, int(check_samples))
    free_v = None
    if method == "free":
        # ---- (1) all angles free on nodes, (2) spline held angle, exact epigraph ----
        sn = np.arange(int(nodes)) * (S / int(nodes))
        thn = held_angle_ik(arm, table, ha, held_idx, pair, e, np.r_[sn, S])[0]
        wind = np.round((thn[-1] - thn[0]) / (2 * np.pi))
        Xn, zf, st = _free_nodes(arm, table, thn[:-1], wind, pair, e, tb, min_sin, maxiter * 5)
        rec = {"label": f"free angles on {int(nodes)} nodes", "turns": int(turns[outer]),
               "elbow": e, "v_max": 1 / math.sqrt(zf) if zf > 0 else 0.0, "status": st}
        tried.append(rec)
        if st in _OK and zf > 0:
            free_v = rec["v_max"]
            src = Xn[:, held_idx].T
        else:
            src = thn[:-1, held_idx].T
        M = int(knots)
        Cs = np.stack([fit_held_angle(src[j], sn, M, S, True, turns[j], "spline") for j in range(m)])
        rec = {"label": f"spline held angle, {M} knots", "turns": int(turns[outer]), "elbow": e}
        try:
            Cs, st = _spline_polish(arm, table, Cs, turns, held_idx, pair, e, tb, msin2, maxiter * 5)
            has = HeldAngle(Cs, turns, S, True, "spline")
            got = _exact_check(arm, free_arm, table, has, held_idx, pair, e, tb, check_samples)
            rec.update(v_max=1 / math.sqrt(got[0]), status=st)
            if got[0] < zmax:
                ha = has
                zmax, where, th, d1, d2, tau = got
        except (InfeasibleError, ValueError) as exc:
            rec.update(v_max=0.0, status=f"rejected: {exc}")
        tried.append(rec)
    V = 1.0 / math.sqrt(zmax)
    T = V * V * tau
    fixed = None
    if compare:
        try:
            fixed = float(max_speed(arm, table, torque_max=tb, redundancy=redundancy,
                                    method="closed", samples=1001).v_max)
        except Exception:  # noqa: BLE001 - the comparison is informative only
            fixed = None
    sin_rel = np.abs(np.sin(th[:, pair[1]] - th[:, pair[0]]))
    return RedundancyResult(
        v_max=V, lap_time=S / V, s=s, points=table.point_at_s(s), theta=th, dtheta=d1,
        ddtheta=d2, torque=T, held=tuple(held_idx), pair=pair, held_angle=ha, turns=turns,
        elbow=e, redundancy=redundancy, full_turn=full_turn, limiting_motor=where[1],
        limiting_name=motor_names(arm.n)[where[1]], limiting_s=where[0],
        limiting_point=table.point_at_s(np.array([where[0]]))[0], torque_max=tb,
        peak_torque=np.abs(T).max(axis=0), peak_ratio=float(np.max(np.abs(T) / tb)),
        min_sin=float(sin_rel.min()), fixed_v_max=fixed, guesses=tried,
        seconds=time.perf_counter() - t_start, free_v_max=free_v, _arm=arm, _table=table)


def _open_lap(arm, table, tb, full_turn, nodes, M, per_knot, min_sin, maxiter, check_samples,
              compare, t_start):
    """optimise_redundancy(lap="open"): open node transcription, then an exact spline."""
    S = table.total
    N = nodes + 1
    held_idx, pair, e = [2], (0, 1), 1
    free_arm = _free(arm)
    s = np.linspace(0.0, S, N)
    p, p1, p2 = table.frame_at_s(s)
    if full_turn:
        park = OPEN_CRANK * table.point_at_s(np.linspace(0, S, 401)).mean(axis=0)
        label = f"crank about {OPEN_CRANK:.2f} x centre"
    else:
        park = np.asarray(OPEN_PARK, dtype=float)
        label = f"tool joint parked at ({park[0]:g}, {park[1]:g})"
    d = p - park
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    z = np.zeros((N, 1))
    th0 = _evaluate(arm, held_idx, pair, e, ang[:, None], z, z, p, p1, p2)[0]
    tried = []
    Xn, zf, st = _open_nodes(arm, table, th0, tb, maxiter * 5)
    free_v = 1 / math.sqrt(zf) if st in _OK and zf > 0 else None
    src_h = Xn[:, 2] if free_v is not None else ang
    turns = np.array([float(np.round((src_h[-1] - src_h[0]) / (2 * np.pi)))])
    tried.append({"label": f"open lap, {label}, free angles on {N} nodes",
                  "turns": int(turns[0]), "elbow": e, "v_max": free_v or 0.0, "status": st})
    C = fit_held_angle(src_h, s, M, S, False, 0.0, "ospline")[None, :]
    C, st = _open_polish(arm, table, C, held_idx, pair, e, tb, min_sin ** 2, maxiter * 5,
                         per_knot)
    ha = HeldAngle(C, np.zeros(1), S, False, "ospline")
    zmax, where, th, d1, d2, tau = _exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb,
                                                check_samples)
    tried.append({"label": f"open spline tool angle, {M} coefficients", "turns": int(turns[0]),
                  "elbow": e, "v_max": 1 / math.sqrt(zmax), "status": st})
    V = 1.0 / math.sqrt(zmax)
    T = V * V * tau
    fixed = None
    if compare:
        try:
            fixed = float(max_speed(arm, table, torque_max=tb, redundancy="tool",
                                    method="closed", samples=1001).v_max)
        except Exception:  # noqa: BLE001 - the comparison is informative only
            fixed = None
    sc = np.linspace(0.0, S, int(check_samples))
    sin_rel = np.abs(np.sin(th[:, pair[1]] - th[:, pair[0]]))
    return RedundancyResult(
        v_max=V, lap_time=S / V, s=sc, points=table.point_at_s(sc), theta=th, dtheta=d1,
        ddtheta=d2, torque=T, held=tuple(held_idx), pair=pair, held_angle=ha, turns=turns,
        elbow=e, redundancy="tool", full_turn=full_turn, limiting_motor=where[1],
        limiting_name=motor_names(arm.n)[where[1]], limiting_s=where[0],
        limiting_point=table.point_at_s(np.array([where[0]]))[0], torque_max=tb,
        peak_torque=np.abs(T).max(axis=0), peak_ratio=float(np.max(np.abs(T) / tb)),
        min_sin=float(sin_rel.min()), fixed_v_max=fixed, guesses=tried,
        seconds=time.perf_counter() - t_start, free_v_max=free_v, lap="open",
        _arm=arm, _table=table)


__all__ = ["optimise_redundancy", "RedundancyResult", "HeldAngle", "DEFAULT_TERMS",
           "casadi_torques", "fit_held_angle", "held_angle_ik"]
