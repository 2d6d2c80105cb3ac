"""Free-redundancy minimum-time motion along a path (CasADi + IPOPT, direct transcription).

All n joints are free; the end effector is on the path at every grid node; the
path parameter ``u(t)`` (the Path's own parameter in [0, 1], not arc length)
is a state with ``u̇ ≥ 0``; the motion goes from rest at ``u = 0`` to rest at
``u = 1``; ``|T_i| ≤ Tmax_i`` at every node; the final time is minimised.

Transcription (see docs/decisions.md, "Free-redundancy minimum time")
-------------------------------------------------------------------------
Time is normalised, τ = t / tf ∈ [0, 1], on a uniform grid of ``nodes`` points
(h = 1 / (nodes − 1)).  The decision variables at each node are θ, Ω = dθ/dτ
(= tf ω), A = d²θ/dτ² (= tf² α) and the same three for u; tf is one more.
The second derivatives A are the controls, **piecewise linear** in τ, so the
states follow exactly (θ piecewise cubic)::

    θ_{k+1} = θ_k + h Ω_k + h² (2 A_k + A_{k+1}) / 6,   Ω_{k+1} = Ω_k + h (A_k + A_{k+1}) / 2

— linear equality constraints.  Torques are *expressions* (implicit dynamics,
no mass-matrix solve): tf² T = M(θ) A + c(θ, Ω) − tf² Q_ext(θ), with
M_ij = c_ij cos(θ_i − θ_j), c_i = Σ_j c_ij sin(θ_i − θ_j) Ω_j², and the bound
is |M A + c − tf² Q_ext| ≤ tf² Tmax.  The path constraint is
p_ee(θ_k) = p(u_k), or with ``band > 0`` |p_ee(θ_k) − p(u_k)|² ≤ band².
Everything is SX (scalar expression graphs): the exact Hessian is cheap.

The path must be CasADi-expressible: Ellipse / EllipticalArc / Arc / Circle
and Line analytically; any other Path through a B-spline interpolant of p(u)
(``casadi.interpolant(..., "bspline")``, 1,001 samples).

Re-simulation: the node torques (``resim_refine`` = 1), or the exact torques of
the piecewise-cubic motion at ``resim_refine`` points per interval, become a
linear :class:`~robopt.torque.TabulatedTorque`; the arm starts at rest at the
optimal θ_0 and :func:`robopt.simulate.simulate` integrates open loop; the
reported error is the largest distance of the simulated end effector from the
path.

Public API: :func:`min_time_free`, :class:`FreeTimeResult`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ConvergenceError, InfeasibleError, InputError
from .model import Arm
from .optimal.solver import PRESETS
from .optimal import (SolverCache, StartRecord, accepted, arm_key, external_torques,
                      ipopt_solver, multistart, path_key, solve_status, symbolic_path)
from .optimal.paths import SPLINE_SAMPLES  # noqa: F401 - kept public here
from .optimal.symbolic import casadi_torques
from .paths import ArcLengthTable, Path

DEFAULT_NODES = 201
#: Grid of the multi-start phase (see ``coarse``).
COARSE_NODES = 41
#: Largest growth of the grid from the multi-start grid to the final one.
REFINE_FACTOR = 5

#: IPOPT iteration limit per start.
MAX_ITER = 400

#: IPOPT options (over the shared preset) of the solver that starts from an earlier solution
#: (the refinement of the coarse grid's best start, the re-solves with tightened bounds, the
#: web-speed continuation), whose start :func:`_slowed` makes feasible for the torque rows:
#: a fixed barrier from mu = 1e-6, starting points pushed only 1e-6 inside their bounds, and
#: MUMPS without its permuting scaling (the maximum-weight matching it computes at every
#: factorisation, most of a factorisation's time on the 201-node system).  Same tolerances.
#: On the thesis ellipse, 41 -> 201 nodes, 28 iterations at ~5 ms instead of 77 at ~10 ms.
#: The multi-start solvers keep MUMPS's default: with the other search directions some
#: starts fell into other local optima (docs/decisions.md, "Free-redundancy minimum time in
#: under a second").
WARM_OPTIONS = {"mu_strategy": "monotone", "mu_init": 1e-6, "bound_push": 1e-6,
                "bound_frac": 1e-6, "mumps_permuting_scaling": 0}

#: IPOPT options of this planner's multi-start solvers: the shared ones (exact Hessian of the
#: SX graph; the wall-time budget is read when a solver is built, robopt.optimal.solve_seconds).
IPOPT_OPTIONS = dict(PRESETS["shared"])

#: Built solvers, keyed by the arm's dynamics, the path, the node count and the band.
SOLVERS = SolverCache(maxsize=16)


@dataclass(frozen=True, eq=False, kw_only=True)
class FreeTimeResult:
    """The minimum-time motion on the solution grid (``nodes`` points), keyword-only.

    ``motion`` is the verified motion itself — the transcription's piecewise-cubic motion at
    :data:`VERIFY_POINTS` points per node interval (the nodes included), the one every
    figure (``peak_ratio``, ``path_error_between``, the peaks of ``to_dict``) is measured on:
    a dict of ``t`` (M,) s, ``s`` (M,) arc length along the path (length unit), ``u`` (M,)
    path parameter, ``theta``/``omega``/``alpha`` (M, n) absolute angles rad, rad/s, rad/s²
    (ω and α the exact derivatives of θ), ``torque`` (M, n) the inverse dynamics of that
    state (T12, T23, ...), ``ee`` (M, 2) absolute tip and ``ee_rel`` (M, 2) the tip relative
    to the web.  The attributes below (``t`` ... ``ee``) are the same motion at the nodes.

    Attributes
    ----------
    t : (N,) times, s.   u : (N,) path parameter.   lap_time : t[-1], s.
    theta, omega, alpha : (N, n) absolute angles (rad), rad/s, rad/s².
    torque : (N, n) motor torques (T12, T23, ...), torque unit.
    ee : (N, 2) end-effector positions.
    path_error_max : max distance of ``ee`` from the path at the nodes.
    path_error_between : the same for the piecewise-cubic motion between the
        nodes (:data:`VERIFY_POINTS` points per interval, the ``motion``).
    resim_error_max : max distance from the path of the open-loop re-simulation
        (NaN if ``resimulate=False``).   resim_end_error : |p_ee − p(1)| at t[-1] there.
    peak_ratio : max |T_i| / Tmax_i of the motion: at the nodes and between them
        (:data:`VERIFY_POINTS` per interval) — ≤ 1 + :data:`VERIFY_TOL` when verified.
    peak_ratio_nodes : the same at the nodes only (≤ 1 up to the solver tolerance).
    bounds_scale : factor the node bounds were tightened by so that the torques hold
        between the nodes (1: none).
    guesses : list of {label, lap_time, status, seconds, iterations} for every start.
    best_guess : label of the start that gave the result.
    seconds_build, seconds_solve : model build (0 when the solver was cached) and
        total IPOPT time over all starts.
    converged : IPOPT reported success for the kept start.   message : its status.
    band : the path tolerance used.   nodes : N.   torque_max : (n,) bounds.
    end : "rest" (the motion ends at rest), "free" (free end speed) or "web" (at rest
        relative to the fabric).   start : "rest" or "web" (see :func:`min_time_free`).
    web_speed : v0 used (0: absolute frame or web at rest).
    ee_rel : (N, 2) the tip relative to the web, (XP, YP − v0 t); the path errors
        above are measured on it.
    """

    t: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    torque: np.ndarray
    ee: np.ndarray
    lap_time: float
    path_error_max: float
    path_error_between: float
    resim_error_max: float
    resim_end_error: float
    peak_ratio: float
    guesses: list
    best_guess: str
    seconds_build: float
    seconds_solve: float
    converged: bool
    message: str
    band: float
    nodes: int
    torque_max: np.ndarray
    end: str = "rest"
    resim: object = field(default=None, repr=False)
    U: np.ndarray = field(default=None, repr=False)
    Au: np.ndarray = field(default=None, repr=False)
    start: str = "rest"
    web_speed: float = 0.0
    ee_rel: np.ndarray = field(default=None, repr=False)
    peak_ratio_nodes: float = math.nan
    bounds_scale: float = 1.0
    motion: dict = field(default=None, repr=False)

    @property
    def starts(self) -> int:
        """Number of starts tried (each in ``guesses``)."""
        return len(self.guesses)

    @property
    def seconds(self) -> float:
        """Model build plus IPOPT time, s."""
        return self.seconds_build + self.seconds_solve

    def to_dict(self) -> dict:
        """The figures (``plan --min-time-free --json`` keys; design units)."""
        return {"lap_time": self.lap_time, "peak_ratio": self.peak_ratio,
                "torque_max": np.asarray(self.torque_max).tolist(),
                "peak_torque": np.abs(self.torque).max(axis=0).tolist(),
                "path_error_max": self.path_error_max,
                "path_error_between": self.path_error_between,
                "resim_error_max": (self.resim_error_max if math.isfinite(self.resim_error_max)
                                    else None), "band": self.band, "end": self.end,
                "nodes": self.nodes, "best_guess": self.best_guess,
                "start": self.start, "web_speed": self.web_speed,
                "peak_ratio_nodes": self.peak_ratio_nodes, "bounds_scale": self.bounds_scale,
                "converged": self.converged, "message": self.message, "starts": self.starts,
                "seconds": self.seconds, "seconds_build": self.seconds_build,
                "seconds_solve": self.seconds_solve, "motion": _motion_dict(self.motion)}


def _motion_dict(m):
    """The verified motion as plain lists (``theta_deg`` in degrees, as every planner's)."""
    if m is None:
        return None
    out = {k: np.asarray(m[k]).tolist() for k in ("t", "s", "u", "omega", "alpha", "torque",
                                                   "ee", "ee_rel")}
    out["theta_deg"] = np.degrees(m["theta"]).tolist()
    return out


# --------------------------------------------------------------------------
# the path in CasADi
# --------------------------------------------------------------------------

# --------------------------------------------------------------------------
# the NLP
# --------------------------------------------------------------------------

END_ROWS = 2


def TORQUE_ROWS(N):
    """Torque-bound rows per motor: the N nodes and the N − 1 interval midpoints."""
    return 2 * N - 1


def _build(arm, path, N, banded, start="rest", end="rest", warm=False):
    """The IPOPT solver and the layout of its decision vector.

    Parameters ``par``: Tmax (n), band², v0 (the web speed along +y: the tip is on
    p(u) + (0, v0 t) at every node, t = tf τ).  ``start``/``end`` "web" add the rows
    J(θ) Ω = (0, v0 tf) (the tip moving with the fabric) at that node.

    The rows of one node and of one interval are small SX functions, mapped over the
    grid and inlined into one SX graph (fastest evaluation; docs/decisions.md).
    """
    import casadi as ca
    n = arm.n
    L = arm.lengths
    pfun, kind = symbolic_path(path)
    nv = 3 * (n + 1)  # per node: θ, Ω, A (n each) and u, U, Au
    h = 1.0 / (N - 1)
    # -- one node: the path rows and the motor torques (tf² T = M A + c − tf² T_ext)
    xk = ca.SX.sym("xk", nv)
    tfs = ca.SX.sym("tf")
    tau = ca.SX.sym("tau")
    ps = ca.SX.sym("par", n + 2)  # Tmax (n), band², v0

    def torques(th, Om, Ac):
        T = casadi_torques(arm, th, Om, Ac)
        ext = external_torques(arm, th)
        # the motor torque itself, T = (M A + c) / tf² − T_ext, bounded by ±Tmax
        return ca.vertcat(*[T[i] / tfs ** 2 - (ext[i] if ext is not None else 0)
                            for i in range(n)])

    th = [xk[i] for i in range(n)]
    ex = sum(L[i] * ca.cos(th[i]) for i in range(n))
    ey = sum(L[i] * ca.sin(th[i]) for i in range(n))
    px, py = pfun(xk[3 * n])
    py = py + ps[n + 1] * tfs * tau  # the fabric moves along +y
    prow = ((ex - px) ** 2 + (ey - py) ** 2 - ps[n]) if banded else ca.vertcat(ex - px, ey - py)
    node = ca.Function("node", [xk, tfs, tau, ps],
                       [prow, torques(th, [xk[n + i] for i in range(n)],
                                      [xk[2 * n + i] for i in range(n)])])
    # -- one interval: the exact piecewise-cubic steps and the torques at its middle (the
    # cubic's own state there, linear in the node variables): the bound between the nodes
    xl = ca.SX.sym("xl", nv)
    steps, thm, Omm, Acm = [], [], [], []
    for i in range(n + 1):
        q, dq, ddq = (i, n + i, 2 * n + i) if i < n else (3 * n, 3 * n + 1, 3 * n + 2)
        steps.append(xl[q] - xk[q] - h * xk[dq] - h * h * (2 * xk[ddq] + xl[ddq]) / 6)
        steps.append(xl[dq] - xk[dq] - h * (xk[ddq] + xl[ddq]) / 2)
        if i < n:
            thm.append(xk[q] + h * xk[dq] / 2 + h * h * (5 * xk[ddq] + xl[ddq]) / 48)
            Omm.append(xk[dq] + h * (3 * xk[ddq] + xl[ddq]) / 8)
            Acm.append((xk[ddq] + xl[ddq]) / 2)
    interval = ca.Function("interval", [xk, xl, tfs], [ca.vertcat(*steps),
                                                       torques(thm, Omm, Acm)])
    # -- the NLP
    X = ca.SX.sym("X", nv, N)
    tf = ca.SX.sym("tf")
    par = ca.SX.sym("par", n + 2)
    taus = ca.DM(np.linspace(0.0, 1.0, N)).T
    P, Tn = node.map(N)(X, ca.repmat(tf, 1, N), taus, ca.repmat(par, 1, N))
    S, Tm = interval.map(N - 1)(X[:, :-1], X[:, 1:], ca.repmat(tf, 1, N - 1))
    g, lbg, ubg = [ca.vec(S)], [np.zeros(S.numel())], [np.zeros(S.numel())]
    g.append(ca.vec(P))
    lbg.append(np.full(P.numel(), -np.inf if banded else 0.0))
    ubg.append(np.zeros(P.numel()))
    # at rest relative to the web: the tip moves with the fabric, J(θ) Ω = (0, v0 tf)
    for k, kd in ((0, start), (N - 1, end)):
        if kd == "web":
            e = ca.vertcat(sum(-L[i] * ca.sin(X[i, k]) * X[n + i, k] for i in range(n)),
                           sum(L[i] * ca.cos(X[i, k]) * X[n + i, k] for i in range(n))
                           - par[n + 1] * tf)
            g.append(e)
            lbg.append(np.zeros(2))
            ubg.append(np.zeros(2))
    if end == "free" and not banded:
        # a free end still ends on the path to second order: the tip's velocity and
        # acceleration at the last node are the (moving) path's, J Ω = p' U + (0, v0 tf) and
        # J A − Σ L_i u_i Ω_i² = p'' U² + p' Au.  Without these rows the last interval's
        # controls are free to leave the path between the last two nodes (1e-5 ft at 100
        # nodes, 100x the error anywhere else), and so does an open-loop re-simulation.
        us = ca.SX.sym("u")
        pu = ca.vertcat(*pfun(us))
        dp = ca.Function("dp", [us], [ca.jacobian(pu, us), ca.jacobian(ca.jacobian(pu, us), us)])
        k = N - 1
        p1, p2 = dp(X[3 * n, k])
        Uk, Auk = X[3 * n + 1, k], X[3 * n + 2, k]
        thk = [X[i, k] for i in range(n)]
        Omk = [X[n + i, k] for i in range(n)]
        Ak = [X[2 * n + i, k] for i in range(n)]
        vx = sum(-L[i] * ca.sin(thk[i]) * Omk[i] for i in range(n)) - p1[0] * Uk
        vy = sum(L[i] * ca.cos(thk[i]) * Omk[i] for i in range(n)) - p1[1] * Uk - par[n + 1] * tf
        ax = sum(-L[i] * (ca.sin(thk[i]) * Ak[i] + ca.cos(thk[i]) * Omk[i] ** 2)
                 for i in range(n)) - p2[0] * Uk ** 2 - p1[0] * Auk
        ay = sum(L[i] * (ca.cos(thk[i]) * Ak[i] - ca.sin(thk[i]) * Omk[i] ** 2)
                 for i in range(n)) - p2[1] * Uk ** 2 - p1[1] * Auk
        rows = ca.vertcat(vx, vy, ax, ay)[:END_ROWS]
        g.append(rows)
        lbg.append(np.zeros(rows.numel()))
        ubg.append(np.zeros(rows.numel()))
    # torque rows last, motor by motor: the N nodes then the N − 1 midpoints
    Tall = ca.horzcat(Tn, Tm).T
    g.append(ca.vec(Tall))
    lbg.append(np.full(n * TORQUE_ROWS(N), -np.inf))  # set to ±Tmax at the call
    ubg.append(np.full(n * TORQUE_ROWS(N), np.inf))
    x = ca.vertcat(ca.vec(X), tf)
    nlp = {"x": x, "p": par, "f": tf, "g": ca.vertcat(*g)}
    # the shared preset; from a warm start (a solution on a coarser grid, or the same one
    # with tightened bounds) a small fixed barrier instead of the adaptive one
    solver = ipopt_solver("freetime", nlp, max_iter=MAX_ITER, **(WARM_OPTIONS if warm else {}))
    return solver, np.concatenate(lbg), np.concatenate(ubg), nv, kind


def _solver(arm, path, N, banded, start="rest", end="rest", warm=False):
    """(built solver, build seconds): cached per arm dynamics, path, node count, band,
    boundary kinds and warm-start options (the web speed and bounds are parameters)."""
    return SOLVERS.get((arm_key(arm), path_key(path), int(N), bool(banded), start, end,
                        bool(warm)),
                       lambda: _build(arm, path, N, banded, start, end, warm))


# --------------------------------------------------------------------------
# initial guesses
# --------------------------------------------------------------------------

def _timing(N):
    """Rest-to-rest normalised timing σ(τ) = 3τ² − 2τ³ (and its derivatives)."""
    tau = np.linspace(0.0, 1.0, N)
    return 3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2, 6 - 12 * tau


def _guess_from_ik(arm, table, N, ik_fun, tmax, v0=0.0):
    """Decision vector from an IK along the path, θ(s), θ'(s), θ''(s) = ik_fun(s)
    (on a moving web the fabric's displacement is left for IPOPT to take up)."""
    S = table.total
    sig, sig1, sig2 = _timing(N)
    s, s1, s2 = S * sig, S * sig1, S * sig2
    th, d1, d2 = ik_fun(s)
    Om = d1 * s1[:, None]
    A = d2 * (s1 ** 2)[:, None] + d1 * s2[:, None]
    u = table.u_of_s(s)
    U = np.gradient(u, 1.0 / (N - 1))
    Au = np.gradient(U, 1.0 / (N - 1))
    from .dynamics import inverse_dynamics
    T1 = inverse_dynamics(arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0),
                          th, Om, A)  # torques for tf = 1
    tf = float(np.sqrt(np.max(np.abs(T1) / tmax)))
    X = np.concatenate([th, Om, A, u[:, None], U[:, None], Au[:, None]], axis=1).T
    return np.concatenate([X.ravel(order="F"), [tf]]), tf


def _default_guesses(arm, table, N, tmax):
    """[(label, builder)] — builders return (x0, tf0) or raise InfeasibleError."""
    from .planning import path_ik
    from .redundancy import HeldAngle, fit_held_angle, held_angle_ik
    out = []
    if table.path.closed and arm.n == 3:
        S = table.total
        sg = np.linspace(0.0, S, 401, endpoint=False)
        centre = table.point_at_s(sg).mean(axis=0)
        for f in (0.9, 0.95):
            d = table.point_at_s(sg) - centre * f
            ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
            k = round((ang[-1] - ang[0] + ang[1] - ang[0]) / (2 * np.pi))
            if k == 0:
                continue
            C = fit_held_angle(ang, sg, 13, S, True, k)[None]
            ha = HeldAngle(C, np.array([float(k)]), S, True)
            for e in (1, -1):
                def ik(s, ha=ha, e=e):
                    th, d1, d2, reach = held_angle_ik(arm, table, ha, [2], (0, 1), e, s)
                    if reach.min() < 0:
                        raise InfeasibleError("crank guess out of reach")
                    return th, d1, d2
                out.append((f"crank about {f:.2f} x centre, elbow {e:+d}", ik))
    for red in ("tool", "first"):
        for e in (1, -1):
            def ik(s, red=red, e=e):
                r = path_ik(arm, table, s=s, redundancy=red, elbow=e)
                return r.theta, r.dtheta, r.ddtheta
            out.append((f"{red} fixed, elbow {e:+d}", ik))
    if arm.n == 3:
        out += _reaching_guesses(arm, table)
    return out


def _reaching_guesses(arm, table, samples=201):
    """Starts for a path the design's initial held angles cannot follow (a line from near
    the base out to the reach, a circle beside the base): per resolution whose initial
    angle leaves the reach, the constant held angle that keeps the whole path in reach
    (:func:`robopt.holds.reaching_hold`); if neither resolution has one, a held angle
    varying along the path, smoothed by a clamped cubic B-spline."""
    from .holds import reaching_hold
    from .planning import path_ik
    from .redundancy import HeldAngle, fit_held_angle, held_angle_ik
    S = table.total
    sg = np.linspace(0.0, S, samples)
    pts = table.point_at_s(sg)
    theta0 = np.asarray(arm.theta0, dtype=float)
    layouts = (("tool", [2], (0, 1)), ("first", [0], (1, 2)))
    got = {red: reaching_hold(arm, pts, float(theta0[idx[0]]), red) for red, idx, _ in layouts}
    out = []
    for red, _, _ in layouts:
        if got[red] is not None and got[red][0] == "constant":
            h = got[red][1]
            for e in (1, -1):
                def ik(s, red=red, e=e, h=h):
                    r = path_ik(arm, table, s=s, redundancy=red, hold=h, elbow=e)
                    return r.theta, r.dtheta, r.ddtheta
                out.append((f"{red} held at {math.degrees(h):.0f} deg (in reach), elbow {e:+d}", ik))
    if any(g is None or g[0] == "constant" for g in got.values()):
        return out  # a constant held angle reaches the whole path
    for red, held_idx, pair in layouts:
        if got[red][0] != "varying":
            continue
        C = fit_held_angle(got[red][1], sg, 16, S, False, 0.0, "ospline")[None]
        ha = HeldAngle(C, np.zeros(1), S, False, "ospline")
        for e in (1, -1):
            def ik(s, ha=ha, e=e, held_idx=held_idx, pair=pair):
                th, d1, d2, reach = held_angle_ik(arm, table, ha, held_idx, pair, e, s)
                if reach.min() < 0:
                    raise InfeasibleError("varying held angle out of reach")
                return th, d1, d2
            out.append((f"{red} angle varying in reach, elbow {e:+d}", ik))
    return out


#: Largest web-speed step of the continuation start (length/s).
WEB_STEP = 0.5


def _web_continuation(arm, table, tb, N, band, end, start, v0):
    """A start for a moving web: the optimum with the web at rest, continued in steps of at
    most :data:`WEB_STEP` to v0 (each step warm-started from the last).  The static guesses
    leave the fabric's displacement (v0 × lap) to IPOPT; from 1 ft/s on it lands in worse
    local optima (0.357 s instead of 0.317 s at 2 ft/s on the issue's ellipse)."""
    steps = max(1, int(math.ceil(abs(v0) / WEB_STEP)))
    try:
        prev = min_time_free(arm, table, tb, nodes=N, band=band, end=end, coarse=None,
                             resimulate=False, start=start, web_speed=0.0, verify=False,
                             _coarse_stage=True)
        for k in range(1, steps):
            prev = min_time_free(arm, table, tb, nodes=N, band=band, end=end, coarse=None,
                                 resimulate=False, start=start, web_speed=v0 * k / steps,
                                 guesses=[prev], verify=False, _coarse_stage=True)
    except (ConvergenceError, InfeasibleError):
        return []
    return [(f"web speed continuation from 0 in {steps} steps ({prev.best_guess})", prev)]


# --------------------------------------------------------------------------
# distance from the path
# --------------------------------------------------------------------------

def distance_to_path(path, points, samples=1001, candidates=4):
    """(M,) distance of each point from the curve: Newton on u from each of the
    ``candidates`` nearest of ``samples`` samples, the least distance kept (one start is
    not enough where the curve crosses itself: the nearest sample may lie on the other
    branch, and Newton then finds the foot on that branch)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    ug = np.linspace(0.0, 1.0, samples)
    pg = path.point(ug)
    k = min(int(candidates), samples)
    # the nearest samples by |p − q|² − |p|² = |q|² − 2 p·q (one matrix product), in
    # blocks of points that keep the (block, samples) array in cache
    q2 = np.einsum("ij,ij->i", pg, pg)
    block = max(1, int(2 ** 18 // samples))
    idx = np.empty((pts.shape[0], k), dtype=np.intp)
    for b in range(0, pts.shape[0], block):
        d2 = q2[None, :] - 2.0 * (pts[b:b + block] @ pg.T)
        idx[b:b + block] = np.argpartition(d2, k - 1, axis=1)[:, :k]
    best = np.full(pts.shape[0], np.inf)
    for j in range(k):
        u = ug[idx[:, j]]
        for _ in range(6):
            p, p1, p2 = path.point(u), path.derivative(u, 1), path.derivative(u, 2)
            r = p - pts
            f = np.sum(r * p1, axis=1)
            fp = np.sum(p1 * p1, axis=1) + np.sum(r * p2, axis=1)
            u = u - f / np.where(np.abs(fp) > 1e-300, fp, 1.0)
            u = np.mod(u, 1.0) if path.closed else np.clip(u, 0.0, 1.0)  # a closed path wraps
        best = np.minimum(best, np.hypot(*(path.point(u) - pts).T))
    return best


# --------------------------------------------------------------------------
# the entry point
# --------------------------------------------------------------------------

def _unpack(x, N, n):
    nv = 3 * (n + 1)
    X = np.asarray(x[:-1]).reshape(N, nv)
    return X, float(x[-1])


def between_motion(X, tf, n, refine):
    """The piecewise-cubic motion at ``refine`` points per interval: t, θ, ω, α."""
    N = X.shape[0]
    h = 1.0 / (N - 1)
    th, Om, A = X[:, :n], X[:, n:2 * n], X[:, 2 * n:3 * n]
    sig = np.arange(refine) / refine
    dt = sig[None, :, None] * h  # (1, r, 1)
    jerk = (A[1:] - A[:-1])[:, None, :] / h
    T = th[:-1, None] + Om[:-1, None] * dt + A[:-1, None] * dt**2 / 2 + jerk * dt**3 / 6
    W = Om[:-1, None] + A[:-1, None] * dt + jerk * dt**2 / 2
    Al = A[:-1, None] + jerk * dt
    tau = (np.arange(N - 1)[:, None] * h + sig[None, :] * h).ravel()
    cat = lambda a, last: np.concatenate([a.reshape(-1, n), last[None]], axis=0)  # noqa: E731
    tau = np.append(tau, 1.0)
    return (tau * tf, cat(T, th[-1]), cat(W, Om[-1]) / tf, cat(Al, A[-1]) / tf**2)


#: Fine points per interval of the torque check between the nodes, the allowed overshoot
#: there (the project's 0.5 %), and the most re-solves with the bounds tightened by it.
VERIFY_POINTS, VERIFY_TOL, MAX_TIGHTEN = 16, 5e-3, 4


def between_ratio(arm, X, tf, n, tb, points=VERIFY_POINTS) -> float:
    """max |T_i| / Tmax_i over the piecewise-cubic motion between the nodes (``points`` per
    interval, the nodes included): the torques of the motion the result describes."""
    from .dynamics import inverse_dynamics
    _, th, om, al = between_motion(X, tf, n, points)
    return float(np.max(np.abs(inverse_dynamics(arm, th, om, al)) / tb))


def min_time_free(arm: Arm, path, torque_max=None, *, nodes=DEFAULT_NODES, band=0.0,
                  guesses=None, end="rest", coarse=COARSE_NODES, resimulate=True,
                  resim_refine=1, max_guesses=None, start=None,
                  web_speed=None, verify=True, _coarse_stage=False) -> FreeTimeResult:
    """Minimum-time motion along ``path`` with every joint free, from rest (to rest, or
    with ``end="free"`` to a free end speed — the issue's 0.378 s figure).

    Parameters
    ----------
    arm : Arm (n ≥ 3; gravity and end-effector loads are included; the
        web must be at rest or the path in the absolute frame).
    path : robopt.paths Path (or ArcLengthTable): Ellipse, EllipticalArc, Arc,
        Circle, Line analytically; any other Path through a B-spline fit.
    torque_max : (n,) or scalar |T| bounds; default the links' ``torque_max``.
    nodes : grid points (≥ 11).
    band : path tolerance, length unit: |p_ee − p(u)| ≤ band at the nodes
        (0: on the path exactly).
    guesses : None for the defaults (the tool-fixed and first-fixed IK of
        :func:`robopt.planning.path_ik`, both elbows, and crank-like motions
        with the last link turning once), or a list of (label, callable) with
        callable(s) -> (θ, θ', θ'') (N, n) along arc length s; each is timed
        rest to rest by s = S (3τ² − 2τ³) and scaled to the torque bounds.
        A FreeTimeResult is accepted as a warm start.
    resimulate : re-simulate the optimal torques open loop.
    resim_refine : torque-table points per grid interval for the re-simulation
        (1: the node torques; more: the exact torques of the piecewise-cubic
        motion between the nodes).
    end : "rest" (at rest in the robot's frame at the end), "free" (the joint and
        path speeds at u = 1 are not constrained) or "web" (at rest relative to the
        fabric: u̇ = 0, the tip moving with the web).
    start : "rest" (at rest in the robot's frame) or "web" (at rest relative to the
        fabric: u̇ = 0, the tip moving at (0, v0), the last link not turning);
        default "web" on a moving web, else "rest" (the same thing at v0 = 0).
        See docs/moving-web.md for what "rest" implies on a moving web.
    web_speed : v0 along +y, length/s, for a path in the "web" frame (default
        ``arm.web_speed``); the tip is on p(u) + (0, v0 t) at every node.
    coarse : when ``nodes`` exceeds it, every start is first solved on
        max(coarse, (nodes − 1) // 5 + 1) nodes and only the best is refined on
        ``nodes`` (warm start from its piecewise-cubic motion); None solves every
        start on the full grid.
    max_guesses : try at most this many starts.
    verify : check the torques of the piecewise-cubic motion between the nodes
        (:data:`VERIFY_POINTS` per interval); while they exceed a bound by more than
        :data:`VERIFY_TOL` the bounds are tightened by the overshoot and the best start is
        solved again (at most :data:`MAX_TIGHTEN` times; ``bounds_scale`` reports the
        factor) — without gravity, loads and web speed the problem is homogeneous in time
        and the tightened optimum is the motion slowed by sqrt(overshoot), exactly, so no
        solve is needed.  False bounds the node torques only (the transcription's own
        figures).

    Returns
    -------
    FreeTimeResult (the shortest converged start; all starts in ``guesses``).

    Raises
    ------
    InputError : bad arguments or an unsupported path.
    ConvergenceError : every start failed.
    """
    from .planning import torque_bounds
    if not isinstance(arm, Arm) or arm.n < 3:
        raise InputError("arm", getattr(arm, "n", arm), "must be an Arm with at least 3 links "
                         "(a redundant arm)", "freetime")
    table = path if isinstance(path, ArcLengthTable) else None
    if table is None:
        if not isinstance(path, Path):
            raise InputError("path", type(path).__name__, "must be a robopt.paths Path (Ellipse, "
                             "EllipticalArc, Arc, Circle, Line analytically; others by a "
                             "B-spline fit)", "freetime")
        table = ArcLengthTable(path)
    path = table.path
    v0 = float(arm.web_speed if web_speed is None else web_speed) if path.frame == "web" else 0.0
    if not math.isfinite(v0) or abs(v0) > 1e3:
        raise InputError("web_speed", web_speed, "must be a finite speed, |v0| <= 1000",
                         "freetime")
    if start is None:
        start = "web" if v0 else "rest"
    if start not in ("rest", "web"):
        raise InputError("start", start, "must be 'rest' or 'web'", "freetime")
    tb, _ = torque_bounds(arm, torque_max)
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or not (
            11 <= nodes <= 5000):
        raise InputError("nodes", nodes, "must be an integer from 11 to 5000", "freetime")
    if isinstance(band, bool) or not isinstance(band, (int, float)) or not (
            math.isfinite(band) and band >= 0):
        raise InputError("band", band, "must be a finite length >= 0", "freetime")
    if isinstance(resim_refine, bool) or not isinstance(resim_refine, (int, np.integer)) or not (
            1 <= resim_refine <= 100):
        raise InputError("resim_refine", resim_refine, "must be an integer from 1 to 100",
                         "freetime")
    if end not in ("rest", "free", "web"):
        raise InputError("end", end, "must be 'rest', 'free' or 'web'", "freetime")
    for name, v in (("coarse", coarse), ("max_guesses", max_guesses)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer))
                              or not 1 <= v <= 5000):
            raise InputError(name, v, "must be None or an integer from 1 to 5000", "freetime")
    if coarse is not None and coarse < 11:
        raise InputError("coarse", coarse, "must be None or at least 11 nodes", "freetime")
    N, n = int(nodes), arm.n
    if coarse is not None and N > int(coarse) and not (
            guesses and all(isinstance(g, FreeTimeResult) for g in guesses)):
        # a warm start works from a grid up to ~5x coarser (not from a converged
        # solution on a similar grid: IPOPT then stalls, docs/decisions.md)
        M = max(int(coarse), (N - 1) // REFINE_FACTOR + 1)
        pre = min_time_free(arm, table, tb, nodes=M, band=band, guesses=guesses,
                            end=end, coarse=None, resimulate=False, max_guesses=max_guesses,
                            start=start, web_speed=v0, verify=False, _coarse_stage=True)
        recs = [dict(r, label=f"{r['label']} ({M} nodes)") for r in pre.guesses]
        fine = min_time_free(arm, table, tb, nodes=N, band=band, guesses=[pre], end=end,
                             coarse=None, resimulate=resimulate, resim_refine=resim_refine,
                             start=start, web_speed=v0, verify=verify)
        recs += [dict(r, label=f"{pre.best_guess}, refined ({N} nodes)") for r in fine.guesses]
        return _replace(fine, guesses=recs, best_guess=f"{pre.best_guess}, refined",
                        seconds_build=pre.seconds_build + fine.seconds_build,
                        seconds_solve=pre.seconds_solve + fine.seconds_solve)
    warm = bool(guesses) and all(isinstance(g, FreeTimeResult) for g in guesses)
    (solver, lbg, ubg, nv, kind), t_build = _solver(arm, path, N, band > 0, start, end, warm)
    par = np.r_[tb, band * band, v0]
    lbg, ubg = lbg.copy(), ubg.copy()
    nt = TORQUE_ROWS(N)
    lbg[-n * nt:] = np.repeat(-tb, nt)
    ubg[-n * nt:] = np.repeat(tb, nt)

    starts, fallback = [], set()
    if guesses is None:
        starts = _default_guesses(arm, table, N, tb)
        fallback = {lab for lab, _ in starts if not lab.startswith("crank")}
        if v0 and coarse is None and not _coarse_stage:
            starts += _web_continuation(arm, table, tb, N, band, end, start, v0)
    else:
        for g in guesses:
            if isinstance(g, FreeTimeResult):
                starts.append(("warm start", g))
            elif isinstance(g, (tuple, list)) and len(g) == 2 and callable(g[1]):
                starts.append((str(g[0]), g[1]))
            else:
                raise InputError("guesses", g, "each must be (label, callable s -> (θ, θ', θ'')) "
                                 "or a FreeTimeResult", "freetime")
    if max_guesses is not None:
        starts = starts[:int(max_guesses)]
    if not starts:
        raise InputError("guesses", guesses, "must hold at least one start", "freetime")

    xlb, xub = _box(N, n, nv, end, start, moving=bool(v0))
    won = []  # labels of the converged starts so far (for the fallback rule)

    def solve(label, g):
        if label in fallback and any(w.startswith("crank") for w in won):
            # a crank start converged: the held-angle starts are not tried (on every case
            # measured they end 2-3x slower, docs/moving-web.md)
            return StartRecord(label=label, status="skipped: a crank start converged",
                               seconds=0.0, iterations=0, values={"lap_time": math.nan}), None
        try:
            x0 = _slowed(arm, _warm(g, N, n), N, n, tb) if isinstance(g, FreeTimeResult) \
                else _guess_from_ik(arm, table, N, g, tb, v0)[0]
        except InfeasibleError as exc:
            return StartRecord(label=label, status=f"no guess: {exc}", seconds=0.0,
                               iterations=0, values={"lap_time": math.nan}), None
        t0 = time.perf_counter()
        res = solver(x0=x0, p=par, lbx=xlb, ubx=xub, lbg=lbg, ubg=ubg)
        dt = time.perf_counter() - t0
        status, iters = solve_status(solver)
        x = np.asarray(res["x"]).ravel()
        ok = accepted(status)
        if ok:
            won.append(label)
        return StartRecord(label=label, status=status, converged=ok, objective=float(x[-1]),
                           seconds=dt, iterations=iters,
                           values={"lap_time": float(x[-1])}), (x, status)

    best_rec, payload, recs = multistart(starts, solve)
    records = [_guess_record(r) for r in recs]
    t_solve = sum(r.seconds for r in recs)
    if best_rec is None:
        raise ConvergenceError("every start failed: " + "; ".join(
            f"{r['label']}: {r['status']}" for r in records))
    best = (best_rec.label, payload[0], payload[1])
    label, x, status = best
    scale = 1.0
    # Without gravity, loads and web speed every torque row goes as 1/tf² and nothing else
    # depends on tf (the variables are in normalised time): the optimum under bounds c·Tmax
    # is the optimum under Tmax with tf / sqrt(c), so a tightening needs no new solve.
    homogeneous = not (v0 or any(arm.gravity) or any(arm.load_force) or arm.load_torque)
    if verify:  # the torques between the nodes are the motion's too: tighten until they hold
        for _ in range(MAX_TIGHTEN):
            X, tf = _unpack(x, N, n)
            ratio = between_ratio(arm, X, tf, n, tb)
            if ratio <= 1.0 + VERIFY_TOL:
                break
            scale /= ratio
            lbg[-n * nt:] = np.repeat(-tb * scale, nt)
            ubg[-n * nt:] = np.repeat(tb * scale, nt)
            if homogeneous:
                # the problem is homogeneous in time: its optimum under the bounds / ratio is
                # this one slowed by sqrt(ratio), exactly (no solve; checked again above)
                x = np.array(x, dtype=float)
                x[-1] = tf * math.sqrt(ratio)
                records.append({"label": f"{label}, bounds x{scale:.5f}",
                                "status": "time scaling (exact: no gravity, loads or web "
                                          "speed)", "lap_time": float(x[-1]), "seconds": 0.0,
                                "iterations": 0, "converged": True})
                continue
            t0 = time.perf_counter()
            # start from the same motion slowed down until its node and midpoint torques
            # meet the tightened bounds (without gravity exactly: the torques go as 1/tf²),
            # so IPOPT stays in the optimum's basin instead of wandering off from an
            # infeasible start
            xs = _slowed(arm, x, N, n, tb * scale)
            res = solver(x0=xs, p=par, lbx=xlb, ubx=xub, lbg=lbg, ubg=ubg)
            dt = time.perf_counter() - t0
            t_solve += dt
            st, iters = solve_status(solver)
            records.append({"label": f"{label}, bounds x{scale:.5f}", "status": st,
                            "lap_time": float(np.asarray(res["x"]).ravel()[-1]),
                            "seconds": dt, "iterations": iters, "converged": accepted(st)})
            if not accepted(st):
                break
            x, status = np.asarray(res["x"]).ravel(), st
    X, tf = _unpack(x, N, n)
    return _result(arm, path, X, tf, n, N, tb, band, records, label, t_build, t_solve,
                   status, resimulate, resim_refine, end, start, v0, scale, verify, table,
                   light=_coarse_stage)


def _guess_record(rec):
    """One entry of ``guesses``: {label, lap_time, status, seconds, iterations, converged}."""
    return {"label": rec.label, "lap_time": rec.values.get("lap_time", math.nan),
            "status": rec.status, "seconds": rec.seconds, "iterations": rec.iterations,
            "converged": rec.converged}


def _replace(r, **kw):
    import dataclasses
    return dataclasses.replace(r, **kw)


def _box(N, n, nv, end, start="rest", moving=False):
    lb = np.full((N, nv), -np.inf)
    ub = np.full((N, nv), np.inf)
    # at rest in the robot's frame: Ω = 0 (and U = 0 unless the web moves: then the
    # fabric slides under the still tip); at rest on the web: U = 0, the last link not
    # turning at the start (J Ω = (0, v0 tf) is a constraint row); u from 0 to 1, U >= 0
    for k, kind in ((0, start), (N - 1, end)):
        if kind == "rest":
            lb[k, n:2 * n] = ub[k, n:2 * n] = 0.0
            if not moving:
                lb[k, 3 * n + 1] = ub[k, 3 * n + 1] = 0.0
        elif kind == "web":
            lb[k, 3 * n + 1] = ub[k, 3 * n + 1] = 0.0
            if k == 0:
                lb[k, 2 * n - 1] = ub[k, 2 * n - 1] = 0.0
    lb[0, 3 * n] = ub[0, 3 * n] = 0.0
    lb[-1, 3 * n] = ub[-1, 3 * n] = 1.0
    lb[:, 3 * n] = np.maximum(lb[:, 3 * n], 0.0)
    ub[:, 3 * n] = np.minimum(ub[:, 3 * n], 1.0)
    lb[:, 3 * n + 1] = np.maximum(lb[:, 3 * n + 1], 0.0)
    return np.r_[lb.ravel(), 1e-6], np.r_[ub.ravel(), np.inf]


def _cubic(X, n, tau):
    """All node variables of the piecewise-cubic motion at normalised times ``tau``."""
    N = X.shape[0]
    h = 1.0 / (N - 1)
    k = np.clip((tau / h).astype(int), 0, N - 2)
    d = (tau - k * h)[:, None]
    out = np.empty((tau.size, X.shape[1]))
    for q, dq, ddq in ([(i, n + i, 2 * n + i) for i in range(n)]
                       + [(3 * n, 3 * n + 1, 3 * n + 2)]):
        a0, a1 = X[k, ddq][:, None], X[k + 1, ddq][:, None]
        j = (a1 - a0) / h
        out[:, q] = (X[k, q][:, None] + X[k, dq][:, None] * d + a0 * d**2 / 2
                     + j * d**3 / 6)[:, 0]
        out[:, dq] = (X[k, dq][:, None] + a0 * d + j * d**2 / 2)[:, 0]
        out[:, ddq] = (a0 + j * d)[:, 0]
    return out


def _warm(r, N, n):
    """Decision vector from an earlier result, its piecewise-cubic motion on N nodes."""
    tf = r.lap_time
    X0 = np.concatenate([r.theta, r.omega * tf, r.alpha * tf * tf, r.u[:, None],
                         r.U[:, None], r.Au[:, None]], axis=1)
    X = _cubic(X0, n, np.linspace(0.0, 1.0, N))
    return np.r_[X.ravel(), tf]


def _slowed(arm, x, N, n, bounds):
    """The decision vector ``x`` slowed down (tf × sqrt(r), r > 1) so that the torques of
    its bound rows (the nodes and the interval midpoints) meet ``bounds``; unchanged when
    they do.  Without gravity and loads the torques go as 1/tf², so the slowed motion meets
    the bounds exactly: a warm start from a coarser grid (whose torques between its nodes
    exceed the bounds by a few per cent) then starts feasible and IPOPT stays in the
    optimum's basin (on the thesis ellipse 41 -> 201 nodes, the other options as before: 61
    iterations instead of 77).  On a moving web the rows that carry the web's displacement
    (v0·tf) are then off by v0·Δtf, so the start is feasible for the torques only; the web
    laps of bench/bench_webtime.py --min-time are the same to 5 digits with it (re-measured
    2026-12-16 21:37: 0.34907, 0.34115, 0.33291, 0.31837 s)."""
    X, tf = _unpack(x, N, n)
    ratio = between_ratio(arm, X, tf, n, bounds, points=2)
    if not ratio > 1.0:
        return x
    out = np.array(x, dtype=float)
    out[-1] = tf * math.sqrt(ratio)
    return out


def _result(arm, path, X, tf, n, N, tb, band, records, label, t_build, t_solve, status,
            resimulate, refine, end, start="rest", v0=0.0, scale=1.0, verify=False, table=None,
            light=False):
    from .dynamics import inverse_dynamics
    from .kinematics import end_effector
    t = np.linspace(0.0, tf, N)
    theta = X[:, :n]
    omega = X[:, n:2 * n] / tf
    alpha = X[:, 2 * n:3 * n] / tf**2
    u = X[:, 3 * n]
    T = inverse_dynamics(arm, theta, omega, alpha)
    ee = end_effector(arm, theta)

    def rel(points, times):  # the tip relative to the web, (XP, YP − v0 t)
        return points - np.stack([np.zeros_like(times), v0 * times], axis=1)
    ee_rel = rel(ee, t)
    err = float(np.max(np.hypot(*(ee_rel - path.point(np.clip(u, 0, 1))).T)))
    tb_, thb, wb, ab = between_motion(X, tf, n, VERIFY_POINTS)
    Tb = inverse_dynamics(arm, thb, wb, ab)
    ratio_nodes = float(np.max(np.abs(T) / tb))
    ratio_fine = float(np.max(np.abs(Tb) / tb))
    ub = np.clip(_cubic(X, n, tb_ / tf)[:, 3 * n], 0.0, 1.0)
    ub[-1] = np.clip(u[-1], 0.0, 1.0)
    eeb = end_effector(arm, thb)
    motion = {"t": tb_, "s": ArcLengthTable(path).s_of_u(ub) if table is None else
              table.s_of_u(ub), "u": ub, "theta": thb, "omega": wb, "alpha": ab,
              "torque": Tb, "ee": eeb, "ee_rel": None}
    ok = accepted(status) and (not verify or ratio_fine <= 1.0 + VERIFY_TOL)
    if accepted(status) and not ok:
        status = (f"{status}, but between the nodes the torques reach {ratio_fine:.4f} x the "
                  f"bound after {MAX_TIGHTEN} tightened solves: use more nodes")
    motion["ee_rel"] = rel(eeb, tb_)
    # an internal stage (a coarse grid's start, a web-speed continuation step) only hands
    # its motion on as a warm start: its figures are never reported, so its distance from
    # the path between the nodes is not measured (NaN)
    between = math.nan if light else float(np.max(distance_to_path(path, motion["ee_rel"])))
    resim_err = resim_end = math.nan
    sim = None
    if resimulate:
        from .simulate import simulate
        from .torque import TabulatedTorque
        if refine == 1:
            tt, TT = t, T
        else:
            tt, thr, wr, ar = between_motion(X, tf, n, refine)
            TT = inverse_dynamics(arm, thr, wr, ar)
        model = TabulatedTorque(tuple(tt), tuple(map(tuple, TT)), kind="linear")
        arm0 = arm.with_(theta0=tuple(theta[0]), omega0=tuple(omega[0]))
        at = np.union1d(t, tb_)
        try:
            sim = simulate(arm0, model, at=at, rtol=1e-12, atol=1e-13)
            pe = rel(end_effector(arm, sim.theta), np.asarray(sim.t, dtype=float))
            resim_err = float(np.max(distance_to_path(path, pe)))
            resim_end = float(np.hypot(*(pe[-1] - path.point(np.ones(1))[0])))
        except ConvergenceError:
            pass
    return FreeTimeResult(
        t=t, u=u, theta=theta, omega=omega, alpha=alpha, torque=T, ee=ee, lap_time=tf,
        path_error_max=err, path_error_between=between, resim_error_max=resim_err,
        resim_end_error=resim_end, peak_ratio=max(ratio_nodes, ratio_fine), guesses=records,
        best_guess=label, seconds_build=t_build, seconds_solve=t_solve,
        converged=ok, message=status, band=float(band), nodes=N, torque_max=tb,
        end=end, resim=sim, U=X[:, 3 * n + 1], Au=X[:, 3 * n + 2], start=start,
        web_speed=v0, ee_rel=ee_rel, peak_ratio_nodes=ratio_nodes, bounds_scale=scale,
        motion=motion)


__all__ = ["min_time_free", "FreeTimeResult", "distance_to_path", "DEFAULT_NODES", "between_motion",
           "between_ratio", "VERIFY_POINTS", "VERIFY_TOL", "MAX_TIGHTEN"]
