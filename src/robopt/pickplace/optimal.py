"""Minimum-time point-to-point moves under the torque bounds, all joints free (issue #13).

Multiple shooting on the arm's kinematic chain, solved by CasADi/IPOPT.  The
motion is piecewise polynomial and integrated exactly between the N nodes:

* ``order=2`` (bang-bang, the default): states θ, ω (absolute, rad, rad/s),
  control α constant on each interval — θ is piecewise quadratic, the torque
  may jump at a node;
* ``order=3`` (smooth): states θ, ω, α, control the jerk, constant on each
  interval — α is continuous, so the torque is too, and a torque-rate limit
  ``jerk_max`` (lb·ft/s per motor, ``dT_i/dt``) can be imposed.

Motor torques come from the planning module's symbolic inverse dynamics
(:func:`robopt.optimal.casadi_torques`, the shared layer; gravity in the
plane is added here the way :func:`robopt.dynamics.inverse_dynamics` does).
They are bounded at both ends of every interval; joint limits
(``theta_min_deg``/``theta_max_deg``) at the nodes and the relative joint speed
limits (``speed_max``) too.  Motors with a ``speed_max`` follow the linear
torque–speed curve ``|T_i| <= T_max,i (1 − |ω_i − ω_{i−1}| / speed_max,i)``
when ``torque_speed="linear"``.

Every returned move is **verified** independently of the solver: the exact
piecewise-polynomial motion is sampled on a fine grid (``FINE_PER_INTERVAL``
points per interval, both sides of every node), torques by
:func:`robopt.dynamics.inverse_dynamics`; a rest-to-rest move on an arm without
gravity is then time-scaled exactly (θ(t/k) has torques /k²) so that the fine
peak is ``LIMIT`` of the bound; other moves are re-solved with tighter bounds
until the fine check holds.  Joint limits and speeds are checked on the same
grid.

Multi-start: the start configurations come from the closed-form IK
(:func:`robopt.ik.analytic_fixed_last`, ``analytic_two_link``) over the
configuration classes — elbow branch at each end, tool (last-link) angle on a
grid (unless given), and the winding of each link between the ends — and the
best verified move is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InfeasibleError, InputError
from ..model import Arm
from ..optimal import casadi_torques, ipopt_solver
from .moves import LIMIT

#: Shooting intervals of a move.
INTERVALS = 60
#: Fine-check samples per interval (both ends included, each side of a node).
FINE_PER_INTERVAL = 16
#: Tool angles (deg) tried as start classes when the tool angle is free.
TOOL_GRID_DEG = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
#: Joint-limit excess (rad) accepted on the fine grid (the solver's bound tolerance).
LIMIT_TOL = 1e-6
#: Starts tried by default (a seeded sample of the configuration classes).
MAX_STARTS = 24


@dataclass(frozen=True)
class End:
    """One end of a move: a joint state (``q``, ``w``) or a tip point ``p`` with
    tip velocity ``v`` (configuration free; ``tool`` fixes the last link's angle, rad)."""

    q: np.ndarray | None = None
    w: np.ndarray | None = None
    p: np.ndarray | None = None
    v: np.ndarray | None = None
    tool: float | None = None

    @classmethod
    def joint(cls, q, w=None) -> "End":
        q = np.asarray(q, dtype=float)
        return cls(q=q, w=np.zeros_like(q) if w is None else np.asarray(w, dtype=float))

    @classmethod
    def point(cls, p, v=(0.0, 0.0), tool: float | None = None) -> "End":
        return cls(p=np.asarray(p, dtype=float), v=np.asarray(v, dtype=float), tool=tool)

    @property
    def is_joint(self) -> bool:
        return self.q is not None

    @property
    def at_rest(self) -> bool:
        return not np.any(self.w if self.is_joint else self.v)


@dataclass(frozen=True, eq=False, kw_only=True)
class OptimalMove:
    """A verified minimum-time move: nodes ``t`` (N+1,), node states, interval controls.

    ``order`` 2: ``u`` are the accelerations per interval (N, n); 3: the jerks
    (``alpha`` then holds the node accelerations).  ``ratio`` is the verified
    fine-grid peak of |T_i| / bound_i.
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    u: np.ndarray
    order: int
    ratio: float
    start_class: str = ""
    starts: int = 0
    converged: int = 0
    durations: list = field(default_factory=list)

    @property
    def T(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def lap_time(self) -> float:
        """The move's duration, s (the planners' common name)."""
        return self.T

    @property
    def peak_ratio(self) -> float:
        """Verified max |T_i| / bound_i on the fine grid (the planners' common meaning)."""
        return self.ratio

    def sample(self, times):
        """θ, ω, α (each (M, n)) of the exact motion at ``times`` (clipped to [0, T])."""
        tt = np.clip(np.asarray(times, dtype=float), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.t.size - 2)
        return self._eval(k, tt - self.t[k])

    def _eval(self, k, tau):
        tau = tau[:, None]
        th, om = self.theta[k], self.omega[k]
        if self.order == 2:
            a = self.u[k]
            return th + om * tau + 0.5 * a * tau ** 2, om + a * tau, a + 0 * tau
        a0, j = self.alpha[k], self.u[k]
        return (th + om * tau + 0.5 * a0 * tau ** 2 + j * tau ** 3 / 6,
                om + a0 * tau + 0.5 * j * tau ** 2, a0 + j * tau)

    def fine(self, per_interval: int = FINE_PER_INTERVAL):
        """Fine grid: (t, θ, ω, α) with each interval sampled from its own polynomial
        (both ends, so a torque jump at a node is seen from both sides)."""
        N = self.t.size - 1
        x = np.linspace(0.0, 1.0, per_interval)
        h = np.diff(self.t)
        k = np.repeat(np.arange(N), per_interval)
        tau = np.tile(x, N) * h[k]
        th, om, al = self._eval(k, tau)
        return self.t[k] + tau, th, om, al

    def reversed(self) -> "OptimalMove":
        """The same path backwards in time (θ(T − t)); a rest-to-rest move's torques are
        unchanged without gravity (ω² and α are even under time reversal)."""
        T = self.T
        t = T - self.t[::-1]
        th, om = self.theta[::-1], -self.omega[::-1]
        u = self.u[::-1] if self.order == 2 else -self.u[::-1]
        return replace(self, t=t, theta=th, omega=om, alpha=self.alpha[::-1], u=u)

    def then(self, other: "OptimalMove") -> "OptimalMove":
        """This move followed by ``other`` (same order; the states must match at the join)."""
        if other.order != self.order:
            raise ValueError("moves of different order")
        t = np.concatenate([self.t, self.t[-1] + other.t[1:] - other.t[0]])
        return replace(self, t=t, theta=np.concatenate([self.theta, other.theta[1:]]),
                       omega=np.concatenate([self.omega, other.omega[1:]]),
                       alpha=np.concatenate([self.alpha, other.alpha[1:]]),
                       u=np.concatenate([self.u, other.u]), ratio=max(self.ratio, other.ratio))

    def scaled(self, k: float) -> "OptimalMove":
        """Time-scaled by k > 1 (θ(t/k)): ω/k, α/k², jerk/k³; torques /k² without gravity."""
        return replace(self, t=self.t * k, omega=self.omega / k, alpha=self.alpha / k ** 2,
                       u=self.u / k ** self.order, ratio=self.ratio / k ** 2)


# --------------------------------------------------------------------------
# Symbolic model (CasADi) and the cached solvers
# --------------------------------------------------------------------------

def _shared_torques():
    """The shared symbolic inverse dynamics (:func:`robopt.optimal.casadi_torques`)."""
    return casadi_torques


def sym_torques(arm: Arm, th, om, al):
    """Motor torques T12, T23, ... as CasADi expressions (gravity in the plane included)."""
    import casadi as ca
    T = _shared_torques()(arm, th, om, al)
    gx, gy = arm.gravity
    if gx or gy:
        fm = arm.first_moments
        Q = [fm[i] * (-gx * ca.sin(th[i]) + gy * ca.cos(th[i])) for i in range(arm.n)]
        acc = 0
        for i in range(arm.n - 1, -1, -1):
            acc = acc + Q[i]
            T[i] = T[i] - acc
    return T


def _fk(L, th):
    import casadi as ca
    x = sum(L[i] * ca.cos(th[i]) for i in range(len(L)))
    y = sum(L[i] * ca.sin(th[i]) for i in range(len(L)))
    return x, y


def _tipvel(L, th, om):
    import casadi as ca
    vx = sum(-L[i] * ca.sin(th[i]) * om[i] for i in range(len(L)))
    vy = sum(L[i] * ca.cos(th[i]) * om[i] for i in range(len(L)))
    return vx, vy


_SOLVERS: dict = {}


def _key_arm(arm: Arm):
    return (arm.mass_coeffs.tobytes(), arm.lengths.tobytes(), tuple(arm.gravity),
            tuple((lk.theta_min_deg, lk.theta_max_deg, lk.speed_max) for lk in arm.links))


class _Problem:
    """One compiled NLP: decision vector z = [T, X (N+1, ns), U (N, n)], parameters
    par = [bounds (n), margin, start (q, w, p, v, tool), end (same), jerk_max (n)]."""

    def __init__(self, arm: Arm, N: int, order: int, start_kind, end_kind, jerk: bool,
                 torque_speed: str):
        import casadi as ca
        n = arm.n
        L = arm.lengths
        self.n, self.N, self.order = n, N, order
        ns = order * n
        self.ns = ns
        nz = 1 + (N + 1) * ns + N * n
        z = ca.SX.sym("z", nz)
        npar = n + 1 + 2 * (3 * n + 5) + n
        par = ca.SX.sym("par", npar)
        Tm, margin = par[:n], par[n]
        off = n + 1

        def side(o):
            q = par[o:o + n]
            w = par[o + n:o + 2 * n]
            a = par[o + 2 * n:o + 3 * n]
            p = par[o + 3 * n:o + 3 * n + 2]
            v = par[o + 3 * n + 2:o + 3 * n + 4]
            tool = par[o + 3 * n + 4]
            return q, w, a, p, v, tool
        S0 = side(off)
        S1 = side(off + 3 * n + 5)
        jm = par[off + 2 * (3 * n + 5):]
        T = z[0]
        X = ca.reshape(z[1:1 + (N + 1) * ns], ns, N + 1)
        U = ca.reshape(z[1 + (N + 1) * ns:], n, N)
        h = T / N
        g, lbg, ubg = [], [], []

        def eq(e):
            g.append(e)
            lbg.extend([0.0] * e.shape[0])
            ubg.extend([0.0] * e.shape[0])

        def le(e):  # e <= 0
            g.append(e)
            lbg.extend([-ca.inf] * e.shape[0])
            ubg.extend([0.0] * e.shape[0])

        th_s = ca.SX.sym("th", n)
        om_s = ca.SX.sym("om", n)
        al_s = ca.SX.sym("al", n)
        Ts = ca.vertcat(*sym_torques(arm, [th_s[i] for i in range(n)], [om_s[i] for i in range(n)],
                                     [al_s[i] for i in range(n)]))
        tau_f = ca.Function("tau", [th_s, om_s, al_s], [Ts])
        if jerk:
            jr_s = ca.SX.sym("j", n)
            dT = ca.jtimes(Ts, ca.vertcat(th_s, om_s, al_s), ca.vertcat(om_s, al_s, jr_s))
            dT_f = ca.Function("dT", [th_s, om_s, al_s, jr_s], [dT])
        # speed limits and the torque-speed curve
        smax = [lk.speed_max for lk in arm.links]
        for k in range(N):
            xk, xk1, uk = X[:, k], X[:, k + 1], U[:, k]
            th, om = xk[:n], xk[n:2 * n]
            if order == 2:
                eq(xk1[:n] - (th + om * h + 0.5 * uk * h ** 2))
                eq(xk1[n:] - (om + uk * h))
                ends = [(th, om, uk), (xk1[:n], xk1[n:], uk)]
            else:
                al = xk[2 * n:]
                eq(xk1[:n] - (th + om * h + 0.5 * al * h ** 2 + uk * h ** 3 / 6))
                eq(xk1[n:2 * n] - (om + al * h + 0.5 * uk * h ** 2))
                eq(xk1[2 * n:] - (al + uk * h))
                ends = [(th, om, al), (xk1[:n], xk1[n:2 * n], xk1[2 * n:])]
            for (a, b, c) in ends:
                tq = tau_f(a, b, c)
                cap = Tm * margin
                if torque_speed == "linear":
                    rel = ca.vertcat(b[0], *[b[i] - b[i - 1] for i in range(1, n)])
                    cap = ca.vertcat(*[cap[i] * (1 - ca.fabs(rel[i]) / smax[i])
                                       if smax[i] else cap[i] for i in range(n)])
                le(tq - cap)
                le(-tq - cap)
                if jerk:
                    d = dT_f(a, b, c, uk)
                    le(d - jm)
                    le(-d - jm)
        # bounds on z
        lbz = [-np.inf] * nz
        ubz = [np.inf] * nz
        lbz[0], ubz[0] = 1e-3, 60.0
        for k in range(N + 1):
            for i, lk in enumerate(arm.links):
                idx = 1 + k * ns + i
                if lk.theta_min_deg is not None:
                    lbz[idx] = math.radians(lk.theta_min_deg)
                if lk.theta_max_deg is not None:
                    ubz[idx] = math.radians(lk.theta_max_deg)
            for i in range(n):
                if smax[i]:
                    o = X[n + i, k] - (X[n + i - 1, k] if i else 0)
                    le(ca.fabs(o) - smax[i] * margin)
        # boundary conditions
        for (col, kind, (q, w, a, p, v, tool)) in ((0, start_kind, S0), (N, end_kind, S1)):
            th, om = X[:n, col], X[n:2 * n, col]
            if kind == "joint":
                eq(th - q)
                eq(om - w)
            else:
                x, y = _fk(L, th)
                eq(ca.vertcat(x - p[0], y - p[1]))
                if kind.endswith(":rest"):
                    eq(om)
                else:
                    vx, vy = _tipvel(L, th, om)
                    eq(ca.vertcat(vx - v[0], vy - v[1]))
                if kind.startswith("point+tool"):
                    eq(ca.vertcat(th[n - 1] - tool))
            if order == 3:
                eq(X[2 * n:, col] - a)
        obj = T
        nlp = {"x": z, "p": par, "f": obj, "g": ca.vertcat(*g)}
        # the shared IPOPT options (robopt.optimal: quiet, the wall-time budget)
        self.solver = ipopt_solver("move", nlp, preset="nodes", max_iter=600, tol=1e-9,
                                   acceptable_tol=1e-7)
        self.lbg, self.ubg = lbg, ubg
        self.lbz, self.ubz = lbz, ubz
        self.tau = tau_f

    def solve(self, par, z0):
        r = self.solver(x0=z0, p=par, lbx=self.lbz, ubx=self.ubz, lbg=self.lbg, ubg=self.ubg)
        ok = self.solver.stats()["success"]
        return ok, np.asarray(r["x"]).ravel()


def _problem(arm, N, order, sk, ek, jerk, torque_speed) -> _Problem:
    key = (_key_arm(arm), N, order, sk, ek, jerk, torque_speed)
    pb = _SOLVERS.get(key)
    if pb is None:
        pb = _SOLVERS[key] = _Problem(arm, N, order, sk, ek, jerk, torque_speed)
    return pb


# --------------------------------------------------------------------------
# Starts over the configuration classes
# --------------------------------------------------------------------------

def configurations(arm: Arm, p, tool: float | None = None):
    """[(label, θ (n,))]: closed-form IK configurations of the tip at ``p``.

    Two links: both elbows.  Three or more: the last n − 2 links at the tool
    angle (given, or each of :data:`TOOL_GRID_DEG`), both elbows of the first two.
    """
    from ..ik import UnreachableError, analytic_fixed_last, analytic_two_link
    out = []
    if arm.n == 2:
        for e in (1, -1):
            try:
                out.append((f"elbow {e:+d}", analytic_two_link(*arm.lengths, p, e)[0]))
            except UnreachableError:
                pass
        return out
    tools = [tool] if tool is not None else [math.radians(a) for a in TOOL_GRID_DEG]
    for phi in tools:
        for e in (1, -1):
            try:
                q = analytic_fixed_last(arm, p, phi, e)[0]
            except UnreachableError:
                continue
            out.append((f"elbow {e:+d} tool {math.degrees(phi):.0f} deg", q))
    return out


def _within_limits(arm: Arm, q) -> bool:
    for lk, v in zip(arm.links, q):
        if lk.theta_min_deg is not None and v < math.radians(lk.theta_min_deg):
            return False
        if lk.theta_max_deg is not None and v > math.radians(lk.theta_max_deg):
            return False
    return True


def _into_limits(arm: Arm, q):
    """q with each angle shifted by whole turns into its joint limits where that is possible."""
    q = np.array(q, dtype=float)
    for i, lk in enumerate(arm.links):
        lo = -math.inf if lk.theta_min_deg is None else math.radians(lk.theta_min_deg)
        hi = math.inf if lk.theta_max_deg is None else math.radians(lk.theta_max_deg)
        if math.isfinite(lo) and q[i] < lo:
            q[i] += 2 * math.pi * math.ceil((lo - q[i]) / (2 * math.pi))
        elif math.isfinite(hi) and q[i] > hi:
            q[i] -= 2 * math.pi * math.ceil((q[i] - hi) / (2 * math.pi))
    return q


def _unwrap_to(q_end, q_start, winding):
    """q_end shifted by multiples of 2π per link: nearest to q_start, then + winding·2π."""
    d = np.round((q_end - q_start) / (2 * np.pi))
    return q_end - 2 * np.pi * d + 2 * np.pi * np.asarray(winding)


def reachable(arm: Arm, p, what: str) -> None:
    """InputError naming ``what`` if the tip cannot reach ``p`` (annulus of the links)."""
    L = arm.lengths
    r = float(np.hypot(*p))
    r_max = float(L.sum())
    r_min = max(0.0, float(2 * L.max() - L.sum()))
    if not r_min - 1e-12 <= r <= r_max + 1e-12:
        raise InputError(what, [float(v) for v in p],
                         f"is out of reach: the tip reaches {r_min:g} to {r_max:g} from the base",
                         "move")


# --------------------------------------------------------------------------
# Minimum-time move
# --------------------------------------------------------------------------

def _par(n, Tm, margin, s: End, e: End, order, jerk_max):
    def side(x: End):
        q = x.q if x.is_joint else np.zeros(n)
        w = x.w if x.is_joint else np.zeros(n)
        p = x.p if x.p is not None else np.zeros(2)
        v = x.v if x.v is not None else np.zeros(2)
        return [*q, *w, *np.zeros(n), *p, *v, x.tool if x.tool is not None else 0.0]
    jm = np.zeros(n) if jerk_max is None else np.asarray(jerk_max, dtype=float)
    return [*Tm, margin, *side(s), *side(e), *jm]


def _guess(arm, q0, w0, q1, w1, T, N, order):
    """Straight joint-space blend from q0 to q1 (cubic Hermite with the end speeds)."""
    x = np.linspace(0.0, 1.0, N + 1)[:, None]
    h00, h10, h01, h11 = 2 * x ** 3 - 3 * x ** 2 + 1, x ** 3 - 2 * x ** 2 + x, \
        -2 * x ** 3 + 3 * x ** 2, x ** 3 - x ** 2
    th = h00 * q0 + h10 * T * w0 + h01 * q1 + h11 * T * w1
    d1 = ((6 * x ** 2 - 6 * x) * q0 + (3 * x ** 2 - 4 * x + 1) * T * w0
          + (-6 * x ** 2 + 6 * x) * q1 + (3 * x ** 2 - 2 * x) * T * w1) / T
    d2 = ((12 * x - 6) * q0 + (6 * x - 4) * T * w0 + (-12 * x + 6) * q1
          + (6 * x - 2) * T * w1) / T ** 2
    X = np.hstack([th, d1] + ([d2] if order == 3 else []))
    if order == 2:
        U = 0.5 * (d2[:-1] + d2[1:])
    else:
        U = np.diff(d2, axis=0) / (T / N)
    return np.concatenate([[T], X.ravel(), U.ravel()])


def _unpack(z, n, N, order):
    ns = order * n
    T = z[0]
    X = z[1:1 + (N + 1) * ns].reshape(N + 1, ns)
    U = z[1 + (N + 1) * ns:].reshape(N, n)
    t = np.linspace(0.0, T, N + 1)
    al = X[:, 2 * n:] if order == 3 else np.vstack([U, U[-1:]])
    return OptimalMove(t=t, theta=X[:, :n].copy(), omega=X[:, n:2 * n].copy(), alpha=al.copy(),
                       u=U.copy(), order=order, ratio=math.nan)


def check_move(arm: Arm, mv: OptimalMove, torque_max, jerk_max=None, torque_speed="none"):
    """Independent fine check: (peak |T|/bound (incl. the torque–speed curve), worst joint-limit
    excess rad, worst speed ratio, peak |dT/dt|/jerk bound or 0)."""
    from ..dynamics import inverse_dynamics
    t, th, om, al = mv.fine()
    tq = inverse_dynamics(arm, th, om, al)
    cap = np.broadcast_to(np.asarray(torque_max, dtype=float), tq.shape).copy()
    rel = np.diff(np.hstack([np.zeros((om.shape[0], 1)), om]), axis=1)
    smax = np.array([lk.speed_max or np.inf for lk in arm.links])
    if torque_speed == "linear":
        cap = cap * np.clip(1 - np.abs(rel) / smax, 1e-12, None)
    ratio = float(np.max(np.abs(tq) / cap))
    lim = 0.0
    for i, lk in enumerate(arm.links):
        if lk.theta_min_deg is not None:
            lim = max(lim, float(np.max(math.radians(lk.theta_min_deg) - th[:, i])))
        if lk.theta_max_deg is not None:
            lim = max(lim, float(np.max(th[:, i] - math.radians(lk.theta_max_deg))))
    speed = float(np.max(np.abs(rel) / smax)) if np.isfinite(smax).any() else 0.0
    jr = 0.0
    if jerk_max is not None:
        # torque rate by differences inside each interval (the torque is continuous for order 3)
        P = FINE_PER_INTERVAL
        tq3 = tq.reshape(-1, P, arm.n)
        t3 = t.reshape(-1, P)
        d = np.diff(tq3, axis=1) / np.diff(t3, axis=1)[..., None]
        jr = float(np.max(np.abs(d) / np.asarray(jerk_max, dtype=float)))
    return ratio, lim, speed, jr


def min_time(arm: Arm, start: End, end: End, torque_max, *, order: int | None = None,
             jerk_max=None, intervals: int = INTERVALS, torque_speed: str = "none",
             starts=None, max_starts: int = MAX_STARTS,
             guess: OptimalMove | None = None) -> OptimalMove:
    """The minimum-time move from ``start`` to ``end`` under |T_i| <= torque_max_i.

    ``jerk_max`` (per motor, torque units per s) bounds dT_i/dt (implies ``order=3``);
    ``order=3`` without it is the smooth (continuous-torque) variant.  ``starts``:
    [(label, q0, q1)] to try instead of the configuration classes.  Returns the best
    verified move; raises InfeasibleError when no start gives a verified move.
    """
    n = arm.n
    Tm = np.broadcast_to(np.asarray(torque_max, dtype=float), (n,)).copy()
    if jerk_max is not None:
        jerk_max = np.broadcast_to(np.asarray(jerk_max, dtype=float), (n,)).copy()
        order = 3
    order = order or 2
    sk, ek = _kind(start), _kind(end)
    pb = _problem(arm, intervals, order, sk, ek, jerk_max is not None, torque_speed)
    if guess is not None:
        starts = [("warm start", guess.theta[0], guess.theta[-1])]
    elif starts is None:
        starts = start_classes(arm, start, end, max_starts)
    rest = start.at_rest and end.at_rest and not any(arm.gravity)
    best, durations, conv = None, [], 0
    for label, q0, q1 in starts:
        w0 = start.w if start.is_joint else _joint_speed(arm, q0, start.v)
        w1 = end.w if end.is_joint else _joint_speed(arm, q1, end.v)
        T0 = _estimate(arm, q0, q1, Tm)
        margin = 1.0
        if guess is not None and guess.t.size == intervals + 1 and guess.order == order:
            X = np.hstack([guess.theta, guess.omega] + ([guess.alpha] if order == 3 else []))
            z0 = np.concatenate([[guess.T], X.ravel(), guess.u.ravel()])
        else:
            z0 = _guess(arm, q0, w0, q1, w1, T0, intervals, order)
        mv = None
        for _ in range(4):
            ok, z = pb.solve(_par(n, Tm, margin, start, end, order, jerk_max), z0)
            if not ok:
                break
            cand = _unpack(z, n, intervals, order)
            r, lim, spd, jr = check_move(arm, cand, Tm, jerk_max, torque_speed)
            worst = max(r, spd, jr)
            if rest and lim <= LIMIT_TOL and worst > LIMIT:
                cand = cand.scaled(math.sqrt(worst / LIMIT) * (1 + 1e-12))
                r, lim, spd, jr = check_move(arm, cand, Tm, jerk_max, torque_speed)
                worst = max(r, spd, jr)
            if worst <= LIMIT and lim <= LIMIT_TOL:
                mv = replace(cand, order=order, ratio=r, start_class=label)
                break
            margin *= LIMIT / worst * 0.999
            z0 = z
        if mv is None:
            durations.append(None)
            continue
        conv += 1
        durations.append(mv.T)
        if best is None or mv.T < best.T:
            best = mv
    if best is None:
        raise InfeasibleError(f"move: none of {len(starts)} starts gave a move within the "
                              f"torque bounds (IPOPT did not converge or the fine check failed)")
    return replace(best, starts=len(starts), converged=conv, durations=durations)


def _kind(x: End) -> str:
    if x.is_joint:
        return "joint"
    k = "point+tool" if x.tool is not None else "point"
    return k + (":rest" if x.at_rest else "")


def _joint_speed(arm: Arm, q, v):
    """Least-norm joint speeds giving tip velocity v at q."""
    L = arm.lengths
    J = np.vstack([-L * np.sin(q), L * np.cos(q)])
    return np.linalg.pinv(J) @ np.asarray(v, dtype=float)


def _estimate(arm: Arm, q0, q1, Tm) -> float:
    """Rough duration: bang-bang on the largest inertia-weighted joint distance."""
    d = np.abs(np.asarray(q1) - np.asarray(q0))
    inertia = np.diag(arm.mass_coeffs)
    s = 2 * np.sqrt(np.maximum(d, 1e-3) * inertia * arm.n / np.min(Tm))
    return float(max(0.05, np.max(s)))


def start_classes(arm: Arm, start: End, end: End, max_starts: int = MAX_STARTS, seed: int = 0):
    """[(label, q0, q1)]: starts over the configuration classes of both ends.

    Every pair of an IK configuration at the start and one at the end (elbow branch,
    tool angle), each with the last link's winding between the ends −1, 0 or +1 turn
    (from the nearest turn); the pairs are shuffled with a fixed seed and the first
    ``max_starts`` kept (on the fig. 19 arm about one pair in five reaches the best
    move, so 24 miss it with probability below 1 %).
    """
    c0 = [("given", start.q)] if start.is_joint else configurations(arm, start.p, start.tool)
    c1 = [("given", end.q)] if end.is_joint else configurations(arm, end.p, end.tool)
    c0 = [(lab, _into_limits(arm, q)) for lab, q in c0 if _within_limits(arm, _into_limits(arm, q))]
    c1 = [(lab, _into_limits(arm, q)) for lab, q in c1 if _within_limits(arm, _into_limits(arm, q))]
    for c, x, name in ((c0, start, "from"), (c1, end, "to")):
        if not c:
            raise InputError(name, [float(v) for v in x.p], "is out of reach with the tool angle "
                             f"{math.degrees(x.tool or 0.0):g} deg", "move")
    winds = (0,) if end.is_joint or start.is_joint else (0, -1, 1)
    out = []
    for l0, q0 in c0:
        for l1, q1 in c1:
            for wnd in winds:
                w = np.zeros(arm.n)
                w[-1] = wnd
                qe = q1 if end.is_joint else _unwrap_to(q1, q0, w)
                if not (_within_limits(arm, q0) and _within_limits(arm, qe)):
                    continue
                out.append((f"{l0} -> {l1}, tool winding {wnd:+d}", q0, qe))
    if not out:
        raise InfeasibleError("move: no configurations of the ends within the joint limits")
    if len(out) > max_starts:
        first = out[0]
        rng = np.random.default_rng(seed)
        out = [out[i] for i in rng.permutation(len(out))[:max_starts]]
        if first not in out:  # the plain class (same branch, nearest turn) always tried
            out[-1] = first
    return out


# --------------------------------------------------------------------------
# Open-loop re-simulation
# --------------------------------------------------------------------------

def resimulate(arm: Arm, mv: OptimalMove, samples_per_interval: int = 8):
    """Open-loop re-simulation with the move's torques (a linear torque table that
    follows the jumps at the nodes within 1e-9 of an interval).

    Returns (max |θ_sim − θ_plan| rad, max tip deviation in length units, Simulation).
    """
    from ..dynamics import inverse_dynamics
    from ..kinematics import end_effector
    from ..simulate import simulate
    from ..torque import TabulatedTorque
    N = mv.t.size - 1
    h = np.diff(mv.t)
    x = np.linspace(0.0, 1.0, samples_per_interval)
    x[0], x[-1] = 1e-9, 1 - 1e-9
    k = np.repeat(np.arange(N), samples_per_interval)
    tau = np.tile(x, N) * h[k]
    th, om, al = mv._eval(k, tau)
    tt = mv.t[k] + tau
    tq = inverse_dynamics(arm, th, om, al)
    # the table starts at 0 and ends at T
    tt = np.concatenate([[mv.t[0]], tt, [mv.t[-1]]])
    tq = np.vstack([tq[:1], tq, tq[-1:]])
    keep = np.concatenate([[True], np.diff(tt) > 0])
    model = TabulatedTorque(tuple(tt[keep]), tuple(map(tuple, tq[keep])), kind="linear")
    a0 = arm.with_(theta0=tuple(mv.theta[0]), omega0=tuple(mv.omega[0]))
    tf, thf, _, _ = mv.fine(4)
    tf, idx = np.unique(tf, return_index=True)
    sim = simulate(a0, model, at=tf - mv.t[0], rtol=1e-10, atol=1e-12)
    dth = float(np.max(np.abs(sim.theta - thf[idx])))
    dtip = float(np.max(np.linalg.norm(end_effector(arm, sim.theta) - end_effector(arm, thf[idx]),
                                       axis=1)))
    return dth, dtip, sim


def as_order3(mv: OptimalMove) -> OptimalMove:
    """A bang-bang move as an order-3 guess: node accelerations averaged, jerks differenced."""
    if mv.order == 3:
        return mv
    u = mv.u
    al = np.vstack([u[:1], 0.5 * (u[1:] + u[:-1]), u[-1:]])
    al[0] = 0.0
    al[-1] = 0.0
    h = np.diff(mv.t)[:, None]
    return replace(mv, alpha=al, u=np.diff(al, axis=0) / h, order=3)


def point_move(arm: Arm, p0, p1, torque_max, *, tool: float | None = None, back: bool = False,
               jerk_max=None, order: int | None = None, intervals: int = INTERVALS,
               torque_speed: str = "none", max_starts: int = MAX_STARTS) -> OptimalMove:
    """Rest-to-rest minimum-time move between tip points (configurations free unless
    ``tool`` fixes the last link's angle at both ends); ``back``: out and back."""
    reachable(arm, p0, "from")
    reachable(arm, p1, "to")
    s = End.point(p0, tool=tool)
    e = End.point(p1, tool=tool)
    mv = min_time(arm, s, e, torque_max, intervals=intervals, torque_speed=torque_speed,
                  max_starts=max_starts)
    if jerk_max is not None or order == 3:
        # the smooth variants start from the bang-bang optimum (IPOPT finds poor local
        # optima of the order-3 problem from the straight-line starts)
        bang = mv
        warm = as_order3(bang)
        try:
            mv = min_time(arm, s, e, torque_max, jerk_max=jerk_max, order=3, intervals=intervals,
                          torque_speed=torque_speed, guess=warm)
        except InfeasibleError:
            mv = min_time(arm, s, e, torque_max, jerk_max=jerk_max, order=3,
                          intervals=intervals, torque_speed=torque_speed, max_starts=max_starts)
        mv = replace(mv, order=3, start_class=bang.start_class + " (smoothed)",
                     starts=bang.starts, converged=bang.converged, durations=bang.durations)
    if back:
        if any(arm.gravity):
            ret = min_time(arm, End.joint(mv.theta[-1]), End.joint(mv.theta[0]), torque_max,
                           jerk_max=jerk_max, order=mv.order, intervals=intervals,
                           torque_speed=torque_speed)
        else:
            ret = mv.reversed()
        return mv.then(ret)
    return mv


@dataclass(frozen=True, eq=False, kw_only=True)
class MoveResult:
    """A verified point-to-point move with its independent checks (what ``robopt move`` reports).

    Units: the arm's (``arm.unit_names``); angles absolute, radians inside, degrees in the
    ``_deg`` keys of :meth:`to_dict`.  ``peak_ratio`` is max |T_i|/bound_i on the fine grid
    (torque-speed curve included), ``resim_error`` the open-loop re-simulation's max angle
    deviation (rad) and ``resim_tip_error`` its tip deviation (length unit).
    """

    arm: Arm
    move: OptimalMove
    p_from: np.ndarray
    p_to: np.ndarray
    back: bool
    torque_max: np.ndarray
    jerk_max: np.ndarray | None
    policy: str
    peak_ratio: float
    joint_limit_excess: float
    speed_ratio: float
    torque_rate_ratio: float
    resim_error: float
    resim_tip_error: float
    seconds: float

    converged = True  # a MoveResult exists only for a verified move (else InfeasibleError)
    message = "verified"

    @property
    def lap_time(self) -> float:
        """Duration of the whole move (out and back with ``back``), s."""
        return self.move.T

    @property
    def one_way(self) -> float:
        return self.move.T / 2 if self.back else self.move.T

    @property
    def starts(self) -> int:
        return self.move.starts

    def motion(self, samples: int = 401) -> dict:
        """The exact motion on ``samples`` equally spaced times: t (s), theta (rad, absolute),
        omega (rad/s), alpha (rad/s²), torque (inverse dynamics, torque unit), ee (tip)."""
        from ..dynamics import inverse_dynamics
        from ..kinematics import end_effector
        t = np.linspace(0.0, self.move.T, samples)
        th, om, al = self.move.sample(t)
        return {"t": t, "theta": th, "omega": om, "alpha": al,
                "torque": inverse_dynamics(self.arm, th, om, al), "ee": end_effector(self.arm, th)}

    def to_dict(self, samples: int = 401) -> dict:
        """The JSON record of ``robopt move --json`` (docs/pickplace.md)."""
        m = self.motion(samples)
        u = self.arm.unit_names
        n = self.arm.n
        motors = [f"T{i + 1}{i + 2}" for i in range(n)]
        mv = self.move
        end = mv.theta[-1] if not self.back else mv.sample([self.one_way])[0][0]
        return {
            "from": self.p_from.tolist(), "to": self.p_to.tolist(),
            "return": bool(self.back), "duration": mv.T, "one_way": self.one_way,
            "lap_time": mv.T, "torque_max": self.torque_max.tolist(),
            "jerk_max": None if self.jerk_max is None else self.jerk_max.tolist(),
            "policy": self.policy, "peak_ratio": self.peak_ratio,
            "peak_torque": dict(zip(motors, np.max(np.abs(m["torque"]), axis=0).tolist())),
            "joint_limit_excess": self.joint_limit_excess, "speed_ratio": self.speed_ratio,
            "torque_rate_ratio": self.torque_rate_ratio,
            "resim_error": self.resim_error, "resim_tip_error": self.resim_tip_error,
            "start_class": mv.start_class, "starts": mv.starts, "starts_converged": mv.converged,
            "converged": True, "message": self.message,
            "theta_start_deg": np.degrees(mv.theta[0]).tolist(),
            "theta_end_deg": np.degrees(end).tolist(),
            "t": m["t"].tolist(), "theta_deg": np.degrees(m["theta"]).tolist(),
            "omega": m["omega"].tolist(), "alpha": m["alpha"].tolist(),
            "torque": m["torque"].tolist(), "ee": m["ee"].tolist(),
            "motors": motors, "wall_time": self.seconds, "seconds": self.seconds,
            "units": {"duration": "s", "t": "s", "theta_deg": "deg (absolute)", "omega": "rad/s",
                      "alpha": "rad/s^2", "torque": u["torque"], "ee": u["length"],
                      "resim_error": "rad (max over links and time)",
                      "resim_tip_error": u["length"], "jerk_max": u["torque"] + "/s"},
        }


def solve_move(arm: Arm, p0, p1, torque_max, *, tool: float | None = None, back: bool = False,
               jerk_max=None, smooth: bool = False, intervals: int = INTERVALS,
               torque_speed: str = "none", max_starts: int = MAX_STARTS) -> MoveResult:
    """:func:`point_move`, then its independent fine check and open-loop re-simulation:
    the verified :class:`MoveResult` (raises InfeasibleError when no start is verified)."""
    import time
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    tm = np.broadcast_to(np.asarray(torque_max, dtype=float), (arm.n,)).copy()
    jm = None if jerk_max is None else np.broadcast_to(
        np.asarray(jerk_max, dtype=float), (arm.n,)).copy()
    t0 = time.perf_counter()
    mv = point_move(arm, p0, p1, tm, tool=tool, back=back, jerk_max=jm,
                    order=3 if smooth else None, intervals=intervals,
                    torque_speed=torque_speed, max_starts=max_starts)
    seconds = time.perf_counter() - t0
    ratio, lim, spd, jr = check_move(arm, mv, tm, jm, torque_speed)
    dth, dtip, _ = resimulate(arm, mv)
    policy = "jerk-limited" if jm is not None else ("smooth" if smooth else "bang-bang")
    return MoveResult(arm=arm, move=mv, p_from=p0, p_to=p1, back=bool(back), torque_max=tm,
                      jerk_max=jm, policy=policy, peak_ratio=ratio, joint_limit_excess=lim,
                      speed_ratio=spd, torque_rate_ratio=jr, resim_error=dth,
                      resim_tip_error=dtip, seconds=seconds)


__all__ = ["End", "OptimalMove", "MoveResult", "solve_move", "min_time", "point_move", "check_move", "resimulate",
           "configurations", "start_classes", "sym_torques", "reachable", "INTERVALS"]
