"""Time-optimal motion along a path drawn on the moving web, the redundancy held.

On a path with ``frame = "web"`` and the web moving at ``v0`` along +y, the tip's
absolute target is ``X(s, t) = p(s) + (0, v0 t)``: the joint path depends on the
timing, so the plain path-parameterisation problem (TOPP over s) does not apply.
This module solves it as a direct collocation **in (s, t)** (docs/decisions.md,
"Time-optimal motion on the moving web"):

* grid ``s_0 = 0 < s_1 < ... < s_{K-1} = L`` (equal steps in arc length);
* decision variables the path speed ``c_k = ṡ(s_k) >= 0`` and the time ``t_k``;
* on each interval s̈ is constant, ``u_k = (c_{k+1}² − c_k²) / (2 Δs_k)`` and the
  interval time is exact: ``(t_{k+1} − t_k)(c_k + c_{k+1}) = 2 Δs_k``;
* at both ends of every interval (toppra's "interpolation" scheme, the one
  :func:`robopt.timeopt.time_optimal` uses) the motor torques of the state
  ``(s, t, ṡ, s̈)`` are bounded, ``|T_i| <= Tmax_i``, where θ is the closed-form
  inverse kinematics of the held-angle resolution at ``X(s_k, t_k)``,
  ω = J⁻¹ (p' ṡ + w), α = J⁻¹ (p'' ṡ² + p' s̈ − J̇ ω) with w = (0, v0);
* minimise ``t_{K-1}`` with CasADi/IPOPT (exact Hessian).

At ``v0 = 0`` this is exactly the discretised problem TOPP-RA solves, so the laps
agree with :func:`robopt.timeopt.time_optimal` to the solver tolerance.

Start and end states (``start``, ``end``)
-----------------------------------------
* ``start="web"`` (default): at rest relative to the fabric: ṡ(0) = 0, the tip
  moves with the web at (0, v0) and the held link(s) do not turn.  The arm is
  already tracking the fabric at t = 0 (it was brought there by a previous move).
* ``start="rest"``: at rest in the robot's frame.  The tip is then still while
  the fabric slides under it at v0, so it stays on the seam only if the seam leaves
  its start point straight against the web (tangent −y) with ṡ(0) = v0;
  otherwise the fabric cannot be met on the seam (an approach move off the seam
  is needed first) and the call is refused with that reason.
* ``end="free"`` (default): any final path speed; ``"web"``: at rest relative to
  the fabric, ṡ(L) = 0; ``"rest"``: at rest in the robot's frame (tangent +y at
  the end, ṡ(L) = v0... against the web, see ``start="rest"``); ``"periodic"``:
  the final path speed equals the start's (a closed seam sewn lap after lap;
  the configuration cannot repeat, the fabric has moved).

Verification
------------
The returned motion is re-evaluated on a fine grid (``check`` points per
interval) from the exact piecewise profile — θ by numeric IK at the exact
``X(s, t(s))``, ω and α from the same relations, torques from
:func:`robopt.dynamics.inverse_dynamics` (an implementation independent of the
symbolic model) — and every reported figure comes from there.  If the fine check
exceeds a bound by more than ``tol`` the bounds are tightened by the measured
overshoot and the problem solved again (at most ``max_solves``); the scale used
is reported.

Conventions: absolute link angles (rad), s arc length (length unit of the design
file), t in s, torques T12, T23, ... in the design's torque unit.

Public API: :func:`web_time_optimal`, :class:`WebTimeOptimal`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .dynamics import inverse_dynamics
from .errors import ConvergenceError, InfeasibleError, InputError
from .ik import UnreachableError, analytic_fixed_first, analytic_fixed_last, held_pair_ik
from .model import Arm
from .optimal import SolverCache, accepted, arm_key, ipopt_solver, solve_status
from .paths import ArcLengthTable, Path
from .planning import refuse_kinks, torque_bounds
from .timeopt import interval_times, topp_profile

DEFAULT_GRID = 201
DEFAULT_CHECK = 4
DEFAULT_TOL = 5e-3
STARTS = ("web", "rest")
ENDS = ("free", "web", "rest", "periodic")
METHODS = ("sequential", "collocation")
#: IPOPT settings over the shared ones (robopt.optimal.IPOPT_OPTIONS).
IPOPT_OVERRIDES = {"tol": 1e-9, "constr_viol_tol": 1e-9, "max_iter": 500}

_SOLVERS = SolverCache()


# --------------------------------------------------------------------------
# kinematics shared by the symbolic model and the numeric check
# --------------------------------------------------------------------------

def _layout(n: int, redundancy: str):
    if redundancy not in ("tool", "first"):
        raise InputError("redundancy", redundancy, "must be 'tool' or 'first'", "webtime")
    held = list(range(2, n)) if redundancy == "tool" else list(range(n - 2))
    pair = (0, 1) if redundancy == "tool" else (n - 2, n - 1)
    return held, pair


def _pair_state(L, pair, th_a, th_b, vel, acc, ops):
    """ω and α of the solved pair from the tip velocity and acceleration.

    ``ops`` is numpy or casadi (sin, cos).  vel, acc: (vx, vy), (ax, ay).
    J = [[−La sin θa, −Lb sin θb], [La cos θa, Lb cos θb]];
    the tip acceleration at zero joint acceleration is −Σ L ω² (cos θ, sin θ).
    """
    a, b = pair
    La, Lb = L[a], L[b]
    sa, ca_, sb, cb = ops.sin(th_a), ops.cos(th_a), ops.sin(th_b), ops.cos(th_b)
    det = La * Lb * ops.sin(th_b - th_a)

    def solve(rx, ry):
        # inverse of J times (rx, ry)
        return ((Lb * cb * rx + Lb * sb * ry) / det, (-La * ca_ * rx - La * sa * ry) / det)

    wa, wb = solve(vel[0], vel[1])
    qx = -La * wa * wa * ca_ - Lb * wb * wb * cb
    qy = -La * wa * wa * sa - Lb * wb * wb * sb
    aa, ab = solve(acc[0] - qx, acc[1] - qy)
    return (wa, wb), (aa, ab)


def _wrist(L, held, hold):
    """Σ over the held links of L_i (cos θ_i, sin θ_i): subtracted from the target, it leaves
    the solved pair's own reach (angles are absolute, so the order of the links is free)."""
    off = np.zeros(2)
    for k, i in enumerate(held):
        off += L[i] * np.array([math.cos(hold[k]), math.sin(hold[k])])
    return off


# --------------------------------------------------------------------------
# the symbolic model and the NLP
# --------------------------------------------------------------------------

def _node_function(arm: Arm, redundancy: str):
    """CasADi Function (t, c, u, p(6), par) -> T (n): torques at one node.

    p = (px, py, p'x, p'y, p''x, p''y) at the node; par = (v0, elbow, wx, wy) with
    (wx, wy) the held links' offset (see :func:`_wrist`).
    """
    import casadi as ca
    from .optimal import motor_torques
    n = arm.n
    L = np.asarray(arm.lengths, dtype=float)
    held, pair = _layout(n, redundancy)
    a, b = pair
    t, c, u = ca.SX.sym("t"), ca.SX.sym("c"), ca.SX.sym("u")
    p = ca.SX.sym("p", 6)
    par = ca.SX.sym("par", 4 + len(held))
    v0, elbow, wx, wy = par[0], par[1], par[2], par[3]
    X = p[0], p[1] + v0 * t
    W = (X[0] - wx, X[1] - wy)  # what the solved pair must reach (see _wrist)
    d2 = W[0] ** 2 + W[1] ** 2
    cphi = (d2 - L[a] ** 2 - L[b] ** 2) / (2 * L[a] * L[b])
    phi = elbow * ca.acos(ca.fmin(ca.fmax(cphi, -1.0), 1.0))
    th_a = ca.atan2(W[1], W[0]) - ca.atan2(L[b] * ca.sin(phi), L[a] + L[b] * ca.cos(phi))
    th_b = th_a + phi
    vel = (p[2] * c, p[3] * c + v0)
    acc = (p[4] * c * c + p[2] * u, p[5] * c * c + p[3] * u)
    (wa, wb), (aa, ab) = _pair_state(L, pair, th_a, th_b, vel, acc, ca)
    th, om, al = [None] * n, [0] * n, [0] * n
    for k, i in enumerate(held):
        th[i] = par[4 + k]
    th[a], th[b] = th_a, th_b
    om[a], om[b], al[a], al[b] = wa, wb, aa, ab
    T = motor_torques(arm, th, om, al)
    # relative joint rates (for speed bounds): φ_i' = ω_i − ω_{i−1}
    dphi = [om[0]] + [om[i] - om[i - 1] for i in range(1, n)]
    return ca.Function("node", [t, c, u, p, par], [ca.vertcat(*T), ca.vertcat(*dphi)])


def _build(arm, redundancy, K, start, end, speed_rows):
    import casadi as ca
    n = arm.n
    node = _node_function(arm, redundancy)
    npar = 4 + (n - 2)
    c = ca.MX.sym("c", K)
    t = ca.MX.sym("t", K)
    P = ca.MX.sym("P", 6, K)          # path data per node
    ds = ca.MX.sym("ds", K - 1)        # interval lengths
    par = ca.MX.sym("par", npar)
    c0 = ca.MX.sym("c0")               # required ṡ at a fixed start / end
    u = (c[1:] ** 2 - c[:-1] ** 2) / (2 * ds)
    fmap = node.map(K - 1)
    T0, W0 = fmap(t[:-1].T, c[:-1].T, u.T, P[:, :-1], ca.repmat(par, 1, K - 1))
    T1, W1 = fmap(t[1:].T, c[1:].T, u.T, P[:, 1:], ca.repmat(par, 1, K - 1))
    g = [t[0], (t[1:] - t[:-1]) * (c[:-1] + c[1:]) - 2 * ds, ca.vec(T0), ca.vec(T1)]
    if speed_rows:
        g += [ca.vec(W0), ca.vec(W1)]
    if start in ("web", "rest"):
        g.append(c[0] - c0)
    if end == "periodic":
        g.append(c[-1] - c[0])
    elif end in ("web", "rest"):
        g.append(c[-1] - (0 if end == "web" else c0))
    nlp = {"x": ca.vertcat(c, t), "p": ca.vertcat(ca.vec(P), ds, par, c0), "f": t[-1],
           "g": ca.vertcat(*g)}
    return ipopt_solver("webtime", nlp, **IPOPT_OVERRIDES)


def _solver(arm, redundancy, K, start, end, speed_rows):
    """The built NLP for this arm, resolution, grid and boundary kinds (cached; the
    path, web speed, bounds and held angles are parameters)."""
    key = ("webtime", arm_key(arm), redundancy, K, start, end, speed_rows)
    return _SOLVERS.get(key, lambda: _build(arm, redundancy, K, start, end, speed_rows))


# --------------------------------------------------------------------------
# the numeric evaluation (verification)
# --------------------------------------------------------------------------

def _numeric_state(arm, table, redundancy, hold, elbow, v0, s, t, sd, sdd, path_data=None):
    """θ, ω, α (N, n) and absolute targets X (N, 2) at (s, t, ṡ, s̈) samples, by the
    planners' IK kernel (:func:`robopt.ik.held_pair_ik`).  ``path_data``: optional
    (p, p', p'') at s, each (N, 2), to skip their evaluation."""
    held, pair = _layout(arm.n, redundancy)
    if path_data is None:
        path_data = table.point_at_s(s), table.tangent_at_s(s), table.second_at_s(s)
    p, p1, p2 = path_data
    web = np.stack([np.zeros_like(t), np.full_like(t, v0)], axis=1)
    X = p + web * t[:, None]
    vel = p1 * sd[:, None] + web
    acc = p2 * (sd * sd)[:, None] + p1 * sdd[:, None]
    ik = held_pair_ik(arm, X, held, hold, pair=pair, elbow=elbow, target_rates=(vel, acc))
    if np.any(ik.reach < -1e-12):
        k = int(np.argmax(ik.reach < -1e-12))
        raise InfeasibleError(
            f"the fabric carries the path out of reach: at t = {t[k]:.4g} s (s = {s[k]:.4g}) the "
            f"tip would have to be at ({X[k, 0]:.4g}, {X[k, 1]:.4g}), beyond the solved links' "
            f"reach with the {redundancy} held")
    omega, alpha = ik.rates
    return ik.theta, omega, alpha, X


def _profile_at(s_grid, c, t_grid, s):
    """ṡ, s̈, t at arc lengths s on the piecewise constant-s̈ profile (exact)."""
    x = c * c
    u = np.diff(x) / (2 * np.diff(s_grid))
    j = np.clip(np.searchsorted(s_grid, s, side="right") - 1, 0, s_grid.size - 2)
    d = s - s_grid[j]
    xs = np.maximum(x[j] + 2 * u[j] * d, 0.0)
    sd = np.sqrt(xs)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(c[j] + sd > 0, 2 * d / (c[j] + sd), 0.0)
    return sd, u[j], t_grid[j] + dt, j


@dataclass(frozen=True, eq=False, kw_only=True)
class WebTimeOptimal:
    """The fastest motion along a path on the moving web, the redundancy held.

    Attributes
    ----------
    lap_time : s.   path_length : length unit.   web_speed : v0, length/s (+y).
    s, t, sd : (K,) the solver's grid: arc length, time, ṡ.
    motion : dict of the verified fine-grid series: ``t`` (M,), ``s`` (M,),
        ``sd``, ``sdd``, ``theta``/``omega``/``alpha`` (M, n) (rad, rad/s, rad/s²,
        absolute), ``torque`` (M, n) (T12, T23, ...), ``ee`` (M, 2) absolute tip,
        ``ee_rel`` (M, 2) tip relative to the web, (XP, YP − v0 t).
    torque_max : (n,) the bounds.   torque_peak : (n,) max |T| on the fine grid.
    peak_ratio : max_i max |T_i| / Tmax_i on the fine grid (<= 1 + tol when returned).
    scale : factor the bounds were tightened by in the last solve (1: none).
    start, end : boundary conditions (see the module docstring).
    hold : (n − 2,) the held absolute angles, rad.   elbow : the solved pair's branch.
    converged : IPOPT status accepted.   message : status text.
    solves : number of NLP solves.   seconds : wall time; build_seconds of the model.
    """

    lap_time: float
    path_length: float
    web_speed: float
    s: np.ndarray
    t: np.ndarray
    sd: np.ndarray
    motion: dict = field(repr=False)
    torque_max: np.ndarray
    torque_peak: np.ndarray
    peak_ratio: float
    scale: float
    start: str
    end: str
    redundancy: str
    converged: bool
    message: str
    solves: int
    seconds: float
    build_seconds: float
    method: str
    hold: np.ndarray = field(default=None, repr=False)
    elbow: int = 1

    @property
    def starts(self) -> int:
        """One start: the profile is a fixed point from the web-at-rest TOPP (no multi-start)."""
        return 1

    def to_dict(self) -> dict:
        m = self.motion
        return {
            "lap_time": self.lap_time, "path_length": self.path_length,
            "web_speed": self.web_speed, "start": self.start, "end": self.end,
            "redundancy": self.redundancy, "torque_max": self.torque_max.tolist(),
            "hold_deg": np.degrees(self.hold).tolist(), "elbow": self.elbow,
            "torque_peak": self.torque_peak.tolist(), "peak_ratio": self.peak_ratio,
            "bounds_scale": self.scale, "converged": self.converged, "message": self.message,
            "solves": self.solves, "starts": self.starts, "seconds": self.seconds,
            "method": self.method,
            "t": m["t"].tolist(), "s": m["s"].tolist(),
            "theta_deg": np.degrees(m["theta"]).tolist(), "omega": m["omega"].tolist(),
            "alpha": m["alpha"].tolist(), "torque": m["torque"].tolist(),
            "ee": m["ee"].tolist(), "ee_rel": m["ee_rel"].tolist(),
        }


def web_time_optimal(arm: Arm, path, *, torque_max=None, grid: int = DEFAULT_GRID,
                     redundancy: str = "tool", hold=None, elbow=None, web_speed=None,
                     start: str = "web", end: str = "free", check: int = DEFAULT_CHECK,
                     tol: float = DEFAULT_TOL, max_solves: int = 4,
                     method: str = "sequential") -> WebTimeOptimal:
    """Time-optimal motion along ``path`` with the tip on the moving web.

    Parameters
    ----------
    arm : Arm (n >= 3); angles absolute, rad; units of the design file.
    path : Path or ArcLengthTable, drawn on the web (its points at t = 0).
    torque_max : (n,) or scalar |T| bounds of T12, T23, ... (default the links').
    grid : K collocation points, equally spaced in arc length (>= 3, <= 5000).
    redundancy : "tool" (links 3..n held) or "first" (links 1..n−2 held).
    hold : held absolute angle(s), rad (default the design's initial angles).
    elbow : +1 / −1 branch of the solved pair (default: nearest the initial pose).
    web_speed : v0 along +y, length/s (default ``arm.web_speed``).
    start : "web" or "rest"; end : "free", "web", "rest" or "periodic".
    check : fine points per interval for the verification (>= 2).
    tol : allowed relative overshoot on the fine check (0 < tol < 0.1).
    method : "sequential" (default): TOPP-RA with the coefficients evaluated at the
        profile's own times, iterated to a fixed point (~6 iterations; fast);
        "collocation": the (s, t) collocation NLP (CasADi/IPOPT) warm-started from it.
        The two agree to the NLP tolerance on the cases tested (tests/test_webtime.py).

    Returns
    -------
    WebTimeOptimal — every figure from the fine-grid verification.

    Raises
    ------
    InputError, InfeasibleError (unreachable, no feasible motion), ConvergenceError.
    """
    t_start = time.perf_counter()
    table = path if isinstance(path, ArcLengthTable) else None
    if table is None:
        if not isinstance(path, Path):
            raise InputError("path", type(path).__name__, "a robopt.paths Path", "webtime")
        table = ArcLengthTable(path)
    n = arm.n
    if n < 3:
        raise InputError("arm", n, "needs at least 3 links for a held-angle resolution",
                         "webtime")
    for name, v, lo, hi in (("grid", grid, 3, 5000), ("check", check, 2, 1000),
                            ("max_solves", max_solves, 1, 20)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise InputError(name, v, f"must be an integer from {lo} to {hi}", "webtime")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and 0 < tol < 0.1):
        raise InputError("tol", tol, "must be a number in (0, 0.1)", "webtime")
    if method not in METHODS:
        raise InputError("method", method, f"must be one of {', '.join(METHODS)}", "webtime")
    if start not in STARTS:
        raise InputError("start", start, f"must be one of {', '.join(STARTS)}", "webtime")
    if end not in ENDS:
        raise InputError("end", end, f"must be one of {', '.join(ENDS)}", "webtime")
    v0 = float(arm.web_speed if web_speed is None else web_speed)
    if not math.isfinite(v0) or abs(v0) > 1e3:
        raise InputError("web_speed", web_speed, "a finite speed, |v0| <= 1000", "webtime")
    if getattr(table.path, "frame", "absolute") != "web":
        v0 = 0.0
    tb, wb = torque_bounds(arm, torque_max)
    refuse_kinks(table, "no time-optimal profile on the moving web", why=(
        "the tool would have to rest on the fabric at every corner, which this planner does not "
        "model yet (its grid would pass them at speed). Round the corners (fillets, or a spline "
        "through the points)"))
    held, pair = _layout(n, redundancy)
    if hold is None:
        hold = np.asarray(arm.theta0, dtype=float)[held]
    hold = np.atleast_1d(np.asarray(hold, dtype=float))
    if hold.size == 1:
        hold = np.full(n - 2, float(hold[0]))
    if hold.shape != (n - 2,) or not np.all(np.isfinite(hold)):
        raise InputError("hold", hold.tolist(), f"one or {n - 2} finite angles (rad)", "webtime")
    L = table.total
    K = int(grid)
    s = np.linspace(0.0, L, K)
    p, p1, p2 = table.point_at_s(s), table.tangent_at_s(s), table.second_at_s(s)
    c_fix = _boundary_speed(p1, v0, start, end, closed=bool(getattr(table.path, "closed", False)))
    elbow = _choose_elbow(arm, redundancy, hold, p[0], elbow)
    wx, wy = _wrist(np.asarray(arm.lengths, dtype=float), held, hold)
    par = np.concatenate([[v0, float(elbow), wx, wy], hold])
    P = np.concatenate([p, p1, p2], axis=1).T  # (6, K)
    x_end = {"free": None, "web": 0.0, "rest": c_fix ** 2, "periodic": c_fix ** 2}[end]
    ctx = dict(arm=arm, table=table, redundancy=redundancy, hold=hold, elbow=elbow, v0=v0, s=s,
               wb=wb, start=start, end=end, c_fix=c_fix, path_data=(p, p1, p2))
    t_build, solves, scale, notes = 0.0, 0, 1.0, []
    colloc = None
    if method == "sequential":
        c, t, iters = _sequential(ctx, tb, c_fix ** 2, x_end)
        solves += 1
        notes.append(f"sequential TOPP, {iters} iterations")
    else:
        colloc = _Collocation(ctx, par, P)
        c, t = colloc.first(tb)
        solves, t_build = colloc.solves, colloc.build_seconds
        notes.extend(colloc.statuses)
    while True:
        motion, ratio = _verify(arm, table, redundancy, hold, elbow, v0, s, c, t, tb, wb, check)
        if ratio <= 1.0 + tol or solves >= max_solves:
            break
        scale /= ratio
        if colloc is None:
            c, t, iters = _sequential(ctx, tb * scale, c_fix ** 2, x_end)
            notes.append(f"bounds x{scale:.4f}: {iters} iterations")
            solves += 1
        else:
            res = colloc.again(tb * scale, c * math.sqrt(1.0 / ratio), t * math.sqrt(ratio))
            solves = colloc.solves
            notes.append(colloc.statuses[-1])
            if res is None:
                break
            c, t = res
    if ratio > 1.0 + tol:
        raise ConvergenceError(
            f"the verified motion exceeds the torque bounds by {100 * (ratio - 1):.2f} % after "
            f"{solves} solves; use a finer --grid")
    peak = np.abs(motion["torque"]).max(axis=0)
    how = ("sequential TOPP-RA in (s, t) (coefficients at the profile's own times, iterated "
           "to a fixed point)" if method == "sequential" else
           "direct collocation in (s, t), CasADi/IPOPT")
    return WebTimeOptimal(
        lap_time=float(t[-1]), path_length=float(L), web_speed=v0, s=s, t=t, sd=c,
        motion=motion, torque_max=tb, torque_peak=peak, peak_ratio=float(ratio), scale=scale,
        start=start, end=end, redundancy=redundancy, converged=True, message="; ".join(notes),
        solves=solves, seconds=time.perf_counter() - t_start, build_seconds=t_build,
        method=f"{how}, {K} points, torque verified on {check}x finer grid", hold=hold,
        elbow=int(elbow))


def _coefficients(ctx, t, sd_prev):
    """T = A s̈ + B ṡ² + D ṡ + C at the grid's (s, t): exact (T is a quadratic in ṡ and
    affine in s̈ at a fixed configuration), from the inverse dynamics at four (ṡ, s̈)
    — (0, 0), (0, 1), (1, 0), (−1, 0) — in one vectorised pass; returns A, B,
    C + D ṡ_prev (the coupling frozen at the last profile) and the largest ṡ² the
    joint speed bounds allow (inf: none)."""
    arm, s = ctx["arm"], ctx["s"]
    K = s.size
    p, p1, p2 = ctx["path_data"]
    rep = lambda a: np.concatenate([a] * 4)  # noqa: E731
    sd = np.repeat([0.0, 0.0, 1.0, -1.0], K)
    sdd = np.repeat([0.0, 1.0, 0.0, 0.0], K)
    th, om, al, _ = _numeric_state(arm, ctx["table"], ctx["redundancy"], ctx["hold"],
                                   ctx["elbow"], ctx["v0"], rep(s), rep(t), sd, sdd,
                                   path_data=(rep(p), rep(p1), rep(p2)))
    T = inverse_dynamics(arm, th, om, al).reshape(4, K, -1)
    C, A = T[0], T[1] - T[0]
    B, D = (T[2] + T[3]) / 2 - C, (T[2] - T[3]) / 2
    xmax = np.full(K, np.inf)
    wb = ctx["wb"]
    if np.any(np.isfinite(wb)):
        # relative joint rates φ̇ = g1 ṡ + g0 within ±wb: ṡ <= min over joints
        om = om.reshape(4, K, -1)
        g0 = np.diff(om[0], axis=1, prepend=0.0)
        g1 = np.diff(om[2], axis=1, prepend=0.0) - g0
        with np.errstate(divide="ignore", invalid="ignore"):
            hi = np.where(g1 > 0, (wb - g0) / g1, np.where(g1 < 0, (-wb - g0) / g1, np.inf))
        hi = np.where(np.isfinite(wb)[None, :], hi, np.inf)
        xmax = np.maximum(hi.min(axis=1), 0.0) ** 2
    return A, B, C + D * sd_prev[:, None], xmax


def _sequential(ctx, tb, x_start, x_end, max_iter=60, rtol=1e-10):
    """TOPP-RA on the coefficients frozen at the last profile's times, iterated until the
    times stop changing; returns ṡ (K,), t (K,), iterations.  At the fixed point the
    constraints are the true torques of the returned motion."""
    s = ctx["s"]
    t = np.zeros(s.size)
    sd = np.zeros(s.size)
    for it in range(1, max_iter + 1):
        A, B, Ce, xmax = _coefficients(ctx, t, sd)
        x, _ = topp_profile(s, A, B, Ce, tb, speed_max_sq=xmax, x_start=x_start, x_end=x_end)
        t_new = interval_times(s, x)
        change = float(np.abs(t_new - t).max())
        t, sd = t_new, np.sqrt(np.maximum(x, 0.0))
        if change <= rtol * (1.0 + t[-1]):
            return sd, t, it
    raise ConvergenceError(
        f"the sequential web time-optimal profile did not settle in {max_iter} iterations "
        f"(last change of the times {change:.3g} s); try method='collocation'")


class _Collocation:
    """The (s, t) collocation NLP, warm-started from the sequential profile (or, failing
    that, the web-at-rest optimum)."""

    def __init__(self, ctx, par, P):
        self.ctx = ctx
        s = ctx["s"]
        self.K, self.n = s.size, ctx["arm"].n
        self.pvec = np.concatenate([P.ravel(order="F"), np.diff(s), par, [ctx["c_fix"]]])
        self.statuses, self.solves, self.build_seconds = [], 0, 0.0
        self.speed_rows = bool(np.any(np.isfinite(ctx["wb"])))
        self.solver = None

    def _run(self, stage, x0, tb):
        ctx = self.ctx
        solver, built = _solver(ctx["arm"], ctx["redundancy"], self.K, ctx["start"], stage,
                                self.speed_rows)
        self.build_seconds += built
        res, status = _solve_once(solver, x0, self.pvec, self.K, self.n, tb, ctx["wb"],
                                  ctx["start"], stage)
        self.solves += 1
        self.statuses.append(f"{stage}: {status}")
        return res, solver

    def first(self, tb):
        ctx = self.ctx
        end = ctx["end"]
        x_end = {"free": None, "web": 0.0}.get(end, ctx["c_fix"] ** 2)
        try:
            c, t, _ = _sequential(ctx, tb, ctx["c_fix"] ** 2, x_end)
        except (ConvergenceError, InfeasibleError):
            c, t = _guess(ctx["arm"], ctx["table"], ctx["s"], tb, ctx["v0"], ctx["hold"],
                          ctx["elbow"], ctx["redundancy"], ctx["c_fix"], ctx["start"])
        x0 = np.concatenate([c, t])
        plans = [("web", end), (end, None)] if end in ("free", "periodic") else [(end, None)]
        for first, then in plans:
            x = x0
            for stage in (first, then):
                if stage is None:
                    continue
                res, solver = self._run(stage, x, tb)
                if res is None:
                    x = None
                    break
                x = res
            if x is not None:
                self.solver = solver
                return self._split(x)
        if any("Infeasible" in st for st in self.statuses):
            raise InfeasibleError(
                f"no motion along the path on the web at v0 = {ctx['v0']:g} found within the "
                f"torque bounds {tb.tolist()} (start = {ctx['start']}, end = {end}; IPOPT: "
                f"{'; '.join(self.statuses)}); a slower web, a nearer seam or --min-time-free "
                f"may help")
        raise ConvergenceError(f"the web time-optimal solve did not converge "
                               f"({'; '.join(self.statuses)}); try another --grid or --elbow")

    def again(self, tb, c, t):
        res, _ = self._run(self.ctx["end"], np.concatenate([c, t]), tb)
        return None if res is None else self._split(res)

    def _split(self, x):
        K, ctx = self.K, self.ctx
        c, t = np.maximum(x[:K], 0.0), x[K:]
        # the boundary equalities hold to IPOPT's tolerance: state them exactly
        c[0] = ctx["c_fix"]
        if ctx["end"] in ("web", "rest"):
            c[-1] = 0.0 if ctx["end"] == "web" else ctx["c_fix"]
        return c, t


def _solve_once(solver, x0, pvec, K, n, tb, wb, start, end):
    """One IPOPT solve; (x, status) or (None, status) when not accepted."""
    lbg, ubg = _g_bounds(K, n, tb, wb, start, end)
    res = solver(x0=x0, p=pvec, lbx=np.zeros(2 * K), ubx=np.full(2 * K, np.inf), lbg=lbg,
                 ubg=ubg)
    status, _ = solve_status(solver)
    x = np.asarray(res["x"]).ravel()
    t = x[K:]
    if not accepted(status) or not np.all(np.isfinite(x)) or not np.all(np.diff(t) > 0):
        return None, status
    return x, status


def _boundary_speed(p1, v0, start, end, closed):
    """The fixed ṡ at a 'rest' start/end (0 for 'web'); refuses what cannot be met."""
    if end == "periodic" and not closed:
        raise InputError("end", end, "'periodic' needs a closed path", "webtime")
    need = []
    if start == "rest":
        need.append(("start", p1[0]))
    if end == "rest":
        need.append(("end", p1[-1]))
    c = 0.0
    for where, tan in need:
        if v0 == 0.0:
            continue
        # tip still in the robot frame: p'(s) ṡ = (0, −v0) with ṡ >= 0
        if abs(tan[0]) > 1e-6 or tan[1] * -np.sign(v0) < 1 - 1e-6:
            raise InfeasibleError(
                f"{where} = rest: the tip cannot be at rest in the robot's frame on the seam: the "
                f"fabric moves at {v0:g} along +y under it, so the seam would have to run "
                f"against the web at its {where} (tangent ({tan[0]:.3g}, {tan[1]:.3g}), needed "
                f"(0, {-np.sign(v0):.0f})); start/end at rest relative to the web ('web') "
                f"instead, or add an approach move")
        c = abs(v0)
    if start == "rest" and end == "rest" and v0 == 0.0:
        c = 0.0
    return c


def _choose_elbow(arm, redundancy, hold, p0, elbow):
    solve = analytic_fixed_last if redundancy == "tool" else analytic_fixed_first
    if elbow is not None:
        if elbow not in (1, -1):
            raise InputError("elbow", elbow, "must be +1 or -1", "webtime")
        return int(elbow)
    best = None
    th0 = np.asarray(arm.theta0, dtype=float)
    for e in (1, -1):
        try:
            th = solve(arm, p0, hold, e)[0]
        except UnreachableError:
            raise InfeasibleError(f"the path's start point ({p0[0]:g}, {p0[1]:g}) is out of reach "
                                  f"with the {redundancy} held") from None
        d = np.abs(np.angle(np.exp(1j * (th - th0)))).sum()
        if best is None or d < best[0] - 1e-12:
            best = (d, e)
    return best[1]


def _g_bounds(K, n, tb, wb, start, end):
    lo = [np.zeros(1), np.zeros(K - 1), np.tile(-tb, K - 1), np.tile(-tb, K - 1)]
    hi = [np.zeros(1), np.zeros(K - 1), np.tile(tb, K - 1), np.tile(tb, K - 1)]
    if np.any(np.isfinite(wb)):
        w = np.where(np.isfinite(wb), wb, 1e20)
        lo += [np.tile(-w, K - 1), np.tile(-w, K - 1)]
        hi += [np.tile(w, K - 1), np.tile(w, K - 1)]
    extra = int(start in ("web", "rest")) + int(end in ("periodic", "web", "rest"))
    lo.append(np.zeros(extra))
    hi.append(np.zeros(extra))
    return np.concatenate(lo), np.concatenate(hi)


def _guess(arm, table, s, tb, v0, hold, elbow, redundancy, c_fix, start):
    """Warm start: the time-optimal profile of the path with the web at rest.

    Raises InfeasibleError when the fabric carries that motion out of reach (a
    motion on the moving web cannot then be found from it: the message names the
    point and the time).
    """
    from .timeopt import time_optimal
    r = time_optimal(arm, table, torque_max=tb, grid=int(s.size), redundancy=redundancy,
                     hold=hold, elbow=elbow, web_speed=0.0)
    c = np.sqrt(np.maximum(r.x, 0.0))
    t = np.asarray(r.t, dtype=float)
    if start == "rest":
        c[0] = c_fix
    solve = analytic_fixed_last if redundancy == "tool" else analytic_fixed_first
    X = table.point_at_s(s) + np.stack([np.zeros_like(t), v0 * t], axis=1)
    for k in range(s.size):
        try:
            solve(arm, X[k], hold, elbow)
        except UnreachableError:
            raise InfeasibleError(
                f"the fabric carries the path out of reach: even the fastest motion with the web "
                f"at rest ({r.lap_time:.4g} s) would have to reach ({X[k, 0]:.4g}, {X[k, 1]:.4g}) at "
                f"t = {t[k]:.4g} s (s = {s[k]:.4g}); lower the web speed, move the seam or "
                f"release the held angle (--min-time-free)") from None
    return c, t


def _verify(arm, table, redundancy, hold, elbow, v0, s, c, t, tb, wb, check):
    """Fine-grid series of the piecewise profile and max |T|/Tmax (and speed ratios)."""
    K = s.size
    sf = np.linspace(0.0, s[-1], (K - 1) * check + 1)
    sd, sdd, tf, j = _profile_at(s, c, t, sf)
    theta, omega, alpha, X = _numeric_state(arm, table, redundancy, hold, elbow, v0, sf, tf,
                                            sd, sdd)
    torque = inverse_dynamics(arm, theta, omega, alpha)
    ratio = float((np.abs(torque) / tb).max())
    # at interior grid points both neighbouring intervals' s̈ apply
    on = np.arange(check, sf.size - 1, check)
    if on.size:
        k = on // check
        u_prev = np.diff(c * c)[k - 1] / (2 * np.diff(s)[k - 1])
        th2, om2, al2, _ = _numeric_state(arm, table, redundancy, hold, elbow, v0, sf[on],
                                          tf[on], sd[on], u_prev)
        T2 = inverse_dynamics(arm, th2, om2, al2)
        ratio = max(ratio, float((np.abs(T2) / tb).max()))
    if np.any(np.isfinite(wb)):
        dphi = np.abs(np.diff(omega, axis=1, prepend=0.0))
        ratio = max(ratio, float((dphi / wb).max()))
    ee_rel = X - np.stack([np.zeros_like(tf), v0 * tf], axis=1)
    motion = {"t": tf, "s": sf, "sd": sd, "sdd": sdd, "theta": theta, "omega": omega,
              "alpha": alpha, "torque": torque, "ee": X, "ee_rel": ee_rel}
    return motion, ratio


__all__ = ["web_time_optimal", "WebTimeOptimal", "STARTS", "ENDS", "DEFAULT_GRID"]
