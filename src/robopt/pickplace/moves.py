"""Point-to-point joint-space moves: septic polynomials, minimum time under torque bounds.

A move carries the arm from one joint state to another in time ``T``.  Each
absolute angle follows a degree-7 (septic) polynomial in time that matches
the position, velocity, acceleration **and jerk** of both end states, so a
move joined to a grasp or release dwell (the end effector tracking a moving
item) has continuous position, velocity, acceleration and jerk at the join:
no jerk jump.  Rest ends have zero velocity, acceleration and jerk.

Torques are the motor torques T12, T23, ... of :func:`robopt.dynamics.inverse_dynamics`
(gravity in the plane included; the payload enters through :func:`with_payload`).
The *torque ratio* of a move is ``max over samples and motors of |T_i| / bound_i``;
a move is feasible when the ratio is <= 1.

* Rest-to-rest with no gravity: the torque of the time-scaled fixed shape is
  ``T(t) = T_1(t/T) / T²`` so the minimum duration is the closed form
  ``T_min = sqrt(ratio at T = 1)`` (per sample: the largest of sqrt(|T_i|/bound_i)).
  Planned moves use :data:`LIMIT` (1 − 1e-4) of each bound on the FINE grid,
  so the bound also holds between grid samples.
* Otherwise (boundary velocities): the shape depends on T; the smallest
  feasible T is bracketed by a geometric march and refined by Brent's method,
  then checked on a fine grid (:data:`FINE`) and nudged up if a bound is
  exceeded between search samples.

Redundancy (3 links, 2 task coordinates): in dwell (tracking) states the
first ``n − 2`` links are **held** (angular velocity, acceleration and jerk
zero), the last two solved in closed form; the held angle points link 0 at
the dwell's start point (``hold_toward``), like the thesis's method 1 which
holds θ2.  Between dwells all joints move.

The ratio kernel is compiled with Numba (cache on disk).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import brentq

from ..errors import InfeasibleError, InputError
from ..ik import analytic_fixed_first, held_pair_ik
from ..model import Arm, Link

#: Samples per move used while searching for a minimum time / an intercept.
SEARCH = 65
#: Samples of the final check of every committed move (bounds hold on this grid).
FINE = 513
#: Planned moves use at most this fraction of each torque bound on the FINE grid, so
#: that the peaks between grid samples (about 1e-5 relative at 513 samples) stay
#: within the bound on any finer grid.
LIMIT = 1.0 - 1e-4
#: Relative tolerance of minimum durations.
RTOL = 1e-9

# Inverse of the end-condition matrix for the coefficients d4..d7 of
# q(x) = Σ d_k x^k on x = t/T in [0, 1] (rows: value, 1st, 2nd, 3rd derivative at x = 1).
_A = np.array([[1.0, 1, 1, 1], [4, 5, 6, 7], [12, 20, 30, 42], [24, 60, 120, 210]])
_AINV = np.linalg.inv(_A)


@dataclass(frozen=True, eq=False)
class JointState:
    """Absolute angles q (rad) and their 1st–3rd time derivatives, each (n,)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    @classmethod
    def rest(cls, q) -> "JointState":
        q = np.asarray(q, dtype=float)
        z = np.zeros_like(q)
        return cls(q.copy(), z, z.copy(), z.copy())

    @property
    def at_rest(self) -> bool:
        return not (np.any(self.v) or np.any(self.a) or np.any(self.j))


def septic_coefficients(start: JointState, end: JointState, T: float) -> np.ndarray:
    """(n, 8) coefficients d_k of q(x) = Σ d_k x^k, x = t/T, matching both states."""
    d = np.empty((start.q.size, 8))
    d[:, 0] = start.q
    d[:, 1] = start.v * T
    d[:, 2] = start.a * T * T / 2
    d[:, 3] = start.j * T ** 3 / 6
    r0 = end.q - d[:, :4].sum(axis=1)
    r1 = end.v * T - (d[:, 1] + 2 * d[:, 2] + 3 * d[:, 3])
    r2 = end.a * T * T - (2 * d[:, 2] + 6 * d[:, 3])
    r3 = end.j * T ** 3 - 6 * d[:, 3]
    d[:, 4:] = np.stack([r0, r1, r2, r3], axis=1) @ _AINV.T
    return d


@dataclass(frozen=True, eq=False)
class Move:
    """A septic joint-space move from ``start`` to ``end`` in ``T`` seconds."""

    start: JointState
    end: JointState
    T: float

    @property
    def coefficients(self) -> np.ndarray:
        return septic_coefficients(self.start, self.end, self.T)

    def sample(self, t):
        """q, q̇, q̈, q⃛ at times t (N,) in [0, T]: four (N, n) arrays."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d = self.coefficients
        x = t / self.T
        k = np.arange(8)
        out = []
        for order in range(4):
            fac = np.ones(8)
            for m in range(order):
                fac = fac * np.maximum(k - m, 0)
            powk = np.maximum(k - order, 0)
            xp = x[:, None] ** powk[None, :]  # (N, 8)
            out.append((xp * fac) @ d.T / self.T ** order)
        return tuple(out)

    def grid(self, samples: int = FINE):
        """Times (samples,) and the four (samples, n) derivative arrays on a uniform grid."""
        t = np.linspace(0.0, self.T, samples)
        return (t, *self.sample(t))


@numba.njit(cache=True)
def _ratio_kernel(q0, v0, a0, j0, q1, v1, a1, j1, T, C, fm, gx, gy, inv_bound, N, ainv):
    n = q0.size
    d = np.empty((n, 8))
    for i in range(n):
        d[i, 0] = q0[i]
        d[i, 1] = v0[i] * T
        d[i, 2] = a0[i] * T * T / 2
        d[i, 3] = j0[i] * T * T * T / 6
        r0 = q1[i] - (d[i, 0] + d[i, 1] + d[i, 2] + d[i, 3])
        r1 = v1[i] * T - (d[i, 1] + 2 * d[i, 2] + 3 * d[i, 3])
        r2 = a1[i] * T * T - (2 * d[i, 2] + 6 * d[i, 3])
        r3 = j1[i] * T * T * T - 6 * d[i, 3]
        for k in range(4):
            d[i, 4 + k] = ainv[k, 0] * r0 + ainv[k, 1] * r1 + ainv[k, 2] * r2 + ainv[k, 3] * r3
    q = np.empty(n)
    w = np.empty(n)
    al = np.empty(n)
    c = np.empty(n)
    s = np.empty(n)
    Q = np.empty(n)
    worst = 0.0
    iT, iT2 = 1.0 / T, 1.0 / (T * T)
    for m in range(N):
        x = m / (N - 1)
        for i in range(n):
            # Horner for value, first and second derivative
            p, dp, ddp = d[i, 7], 0.0, 0.0
            for k in range(6, -1, -1):
                ddp = ddp * x + 2 * dp
                dp = dp * x + p
                p = p * x + d[i, k]
            q[i] = p
            w[i] = dp * iT
            al[i] = ddp * iT2
            c[i] = math.cos(p)
            s[i] = math.sin(p)
        for i in range(n):
            acc = 0.0
            for k in range(n):
                cd = c[i] * c[k] + s[i] * s[k]
                sd = s[i] * c[k] - c[i] * s[k]
                acc += C[i, k] * (cd * al[k] + sd * w[k] * w[k])
            Q[i] = acc - fm[i] * (-gx * s[i] + gy * c[i])
        tot = 0.0
        for i in range(n - 1, -1, -1):
            tot += Q[i]
            r = abs(tot) * inv_bound[i]
            if r > worst:
                worst = r
    return worst


@dataclass(frozen=True)
class ArmModel:
    """What the move kernels need: the arm (payload included) and its torque bounds."""

    arm: Arm
    torque_max: np.ndarray

    @classmethod
    def of(cls, arm: Arm, torque_max=None, payload: float = 0.0) -> "ArmModel":
        b = arm.torque_bounds() if torque_max is None else np.asarray(torque_max, dtype=float)
        if b is None:
            raise InputError("torque_max", None, "needs a bound per motor (design or argument)",
                             "pickplace")
        b = np.broadcast_to(np.asarray(b, dtype=float), (arm.n,)).copy()
        if not np.all(np.isfinite(b)) or np.any(b <= 0):
            raise InputError("torque_max", b.tolist(), "must be finite numbers > 0", "pickplace")
        return cls(with_payload(arm, payload), b)

    def __post_init__(self):
        object.__setattr__(self, "_C", np.ascontiguousarray(self.arm.mass_coeffs))
        object.__setattr__(self, "_fm", np.ascontiguousarray(self.arm.first_moments))
        object.__setattr__(self, "_ib", 1.0 / self.torque_max)

    @property
    def gravity_free(self) -> bool:
        return not any(self.arm.gravity)

    def ratio(self, start: JointState, end: JointState, T: float, samples: int = SEARCH) -> float:
        """max |T_i| / bound_i of the move over ``samples`` uniform samples."""
        gx, gy = self.arm.gravity
        return float(_ratio_kernel(start.q, start.v, start.a, start.j, end.q, end.v, end.a,
                                   end.j, float(T), self._C, self._fm, float(gx), float(gy),
                                   self._ib, int(samples), _AINV))


def with_payload(arm: Arm, mass: float) -> Arm:
    """The arm with a point mass ``mass`` at the end effector (lumped into the last link)."""
    if mass == 0:
        return arm
    if not (math.isfinite(mass) and mass > 0):
        raise InputError("payload", mass, "must be a finite mass >= 0", "pickplace")
    lk = arm.links[-1]
    m = lk.mass + mass
    cg = (lk.mass * lk.cg + mass * lk.length) / m
    inertia = lk.inertia + lk.mass * (lk.cg - cg) ** 2 + mass * (lk.length - cg) ** 2
    last = Link(**{**lk.__dict__, "mass": m, "cg": cg, "inertia": inertia})
    return arm.with_(links=arm.links[:-1] + (last,))


def move_torques(model: ArmModel | Arm, move: Move, samples: int = FINE):
    """Times (N,) and motor torques (N, n) of a move, by robopt.dynamics.inverse_dynamics."""
    from ..dynamics import inverse_dynamics
    arm = model.arm if isinstance(model, ArmModel) else model
    t, q, w, a, _ = move.grid(samples)
    return t, inverse_dynamics(arm, q, w, a)


def fine_root(h, lo: float, hi: float) -> float:
    """Smallest x in [lo, hi] with h(x) <= 0 near the sign change, h(lo) > 0 >= h(hi).

    Brent's method, then nudged up by 1e-13 relative steps until h(x) <= 0, so the
    answer is feasible and a step of 1e-9 relative below it is not (h continuous).
    """
    if h(hi) > 0:
        raise ValueError("fine_root: h(hi) > 0")
    if h(lo) <= 0:
        return lo
    x = brentq(h, lo, hi, xtol=1e-13, rtol=1e-11)
    for _ in range(10_000):
        if h(x) <= 0:
            return x
        x = x * (1 + 1e-13) + 1e-15
    return hi


def _fix_fine(model: ArmModel, start, end, T):
    """The smallest duration >= about T whose fine-grid ratio is <= 1."""
    h = lambda x: model.ratio(start, end, x, FINE) - LIMIT  # noqa: E731
    if h(T) <= 0:
        return T
    hi = T
    for _ in range(200):
        hi *= 1.001
        if h(hi) <= 0:
            return fine_root(h, T, hi)
    raise InfeasibleError("move: could not meet the torque bounds on the fine grid")


def min_time_move(model: ArmModel, start: JointState, end: JointState, *,
                  t_guess: float | None = None, t_max: float = 60.0) -> Move:
    """The shortest septic move from ``start`` to ``end`` within the torque bounds.

    Rest-to-rest without gravity: the closed form ``T = sqrt(ratio(T=1))`` on
    the fine grid (exactly touches a bound there).  Otherwise: the smallest
    feasible duration found by marching T up (×1.25) from ``t_guess`` (or
    down until infeasible) and Brent's method on ratio(T) − 1, then the
    fine-grid check.  Raises InfeasibleError when nothing up to ``t_max`` s
    is feasible (e.g. a boundary state that alone needs more torque).
    """
    if start.at_rest and end.at_rest and model.gravity_free:
        if np.allclose(start.q, end.q, rtol=0, atol=1e-15):
            return Move(start, end, 1e-9)
        T = math.sqrt(model.ratio(start, end, 1.0, FINE) / LIMIT)
        return Move(start, end, _fix_fine(model, start, end, T * (1 + 1e-12)))
    g = lambda T: model.ratio(start, end, T) - LIMIT  # noqa: E731
    T = t_guess or 0.3
    if g(T) > 0:
        lo = T
        while True:
            T *= 1.25
            if T > t_max:
                raise InfeasibleError(f"move: no duration up to {t_max:g} s meets the torque bounds")
            if g(T) <= 0:
                hi = T
                break
            lo = T
    else:
        hi = T
        while True:
            T /= 1.25
            if T < 1e-4:
                return Move(start, end, _fix_fine(model, start, end, hi))
            if g(T) > 0:
                lo = T
                break
            hi = T
    T = fine_root(g, lo, hi)
    return Move(start, end, _fix_fine(model, start, end, T))


# --------------------------------------------------------------------------
# Tracking (dwell) states: the end effector moving with an item
# --------------------------------------------------------------------------

def hold_toward(point) -> float:
    """Held absolute angle of link 0: pointing at ``point`` from the base."""
    return float(math.atan2(point[1], point[0]))


def tracking_states(arm: Arm, points, velocity, held, elbow: int = 1):
    """Joint states (q, q̇, q̈, q⃛ as (N, n) arrays) for the end effector at ``points``
    (N, 2) moving at constant ``velocity`` (2,), links 0..n−3 held at ``held`` (rad).

    Raises UnreachableError (robopt.ik) for a point out of the last two links' reach.
    """
    n = arm.n
    P = np.atleast_2d(np.asarray(points, dtype=float))
    N = P.shape[0]
    v = np.broadcast_to(np.asarray(velocity, dtype=float), (N, 2))
    zero = np.zeros((N, 2))
    # the one kernel (robopt.ik.held_pair_ik): links 0..n-3 held, the target moving at v
    # (its second and third time derivatives zero), the held angles not turning
    r = held_pair_ik(arm, P, tuple(range(n - 2)), np.full((N, n - 2), float(held)),
                     elbow=elbow, target_rates=(v, zero, zero),
                     held_rates=(np.zeros((N, n - 2)),) * 3)
    bad = np.flatnonzero(r.reach < 0)
    if bad.size:  # the closed form's own message names the point and the reach
        analytic_fixed_first(arm, P[bad[:1]], held, elbow)
        raise InfeasibleError(f"tracking: the point {P[bad[0]].tolist()} is out of the last "
                              "two links' reach")
    W, A, Jk = r.rates
    return r.theta, W, A, Jk


def tracking_state(arm: Arm, point, velocity, held, elbow: int = 1) -> JointState:
    """:func:`tracking_states` for one point (scalar fast path), as a JointState.

    ``held`` is one angle (rad) for every held link 0..n−3.
    """
    L = arm.lengths
    n = arm.n
    ch, sh = math.cos(held), math.sin(held)
    base = float(L[:-2].sum())
    px, py = float(point[0]) - base * ch, float(point[1]) - base * sh
    l1, l2 = float(L[-2]), float(L[-1])
    d2 = px * px + py * py
    c = (d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 - 1e-12 <= c <= 1.0 + 1e-12:
        from ..ik import UnreachableError
        raise UnreachableError(point, (base * ch, base * sh), abs(l1 - l2), l1 + l2,
                               "the last two links")
    phi = elbow * math.acos(min(1.0, max(-1.0, c)))
    a = math.atan2(py, px) - math.atan2(l2 * math.sin(phi), l1 + l2 * math.cos(phi))
    b = a + phi
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    # J = [l1 n(a), l2 n(b)], n = (-sin, cos); det = l1 l2 sin(b - a)
    det = l1 * l2 * (ca * sb - sa * cb)
    if det == 0:
        raise InfeasibleError("tracking state at a singular (stretched or folded) arm")

    def solve(rx, ry):
        # [[-l1 sa, -l2 sb], [l1 ca, l2 cb]] x = r
        return ((l2 * cb * rx + l2 * sb * ry) / det, (-l1 * ca * rx - l1 * sa * ry) / det)

    vx, vy = float(velocity[0]), float(velocity[1])
    wa, wb = solve(vx, vy)
    aa, ab = solve(l1 * ca * wa ** 2 + l2 * cb * wb ** 2, l1 * sa * wa ** 2 + l2 * sb * wb ** 2)
    ja, jb = solve(3 * (l1 * ca * wa * aa + l2 * cb * wb * ab) - l1 * sa * wa ** 3 - l2 * sb * wb ** 3,
                   3 * (l1 * sa * wa * aa + l2 * sb * wb * ab) + l1 * ca * wa ** 3 + l2 * cb * wb ** 3)
    q = np.full(n, held)
    q[-2], q[-1] = _wrap1(a), _wrap1(b)
    z = np.zeros(n)
    w, al, jk = z.copy(), z.copy(), z.copy()
    w[-2:], al[-2:], jk[-2:] = (wa, wb), (aa, ab), (ja, jb)
    return JointState(q, w, al, jk)


def _wrap1(x: float) -> float:
    return math.pi - (math.pi - x) % (2 * math.pi)


def ee_velocity(arm: Arm, q, w) -> np.ndarray:
    """(2,) end-effector velocity J(q) q̇."""
    L = arm.lengths
    return np.array([-(L * np.sin(q)) @ w, (L * np.cos(q)) @ w])


def dwell_ratio(model: ArmModel, start_point, velocity, duration, held, elbow=1,
                samples: int = 65) -> float:
    """Torque ratio of tracking a point moving at ``velocity`` for ``duration`` s."""
    from ..dynamics import inverse_dynamics
    ts = np.linspace(0.0, duration, samples)
    pts = np.asarray(start_point, dtype=float) + ts[:, None] * np.asarray(velocity, dtype=float)
    q, w, a, _ = tracking_states(model.arm, pts, velocity, held, elbow)
    T = inverse_dynamics(model.arm, q, w, a)
    return float(np.max(np.abs(T) / model.torque_max))


__all__ = [
    "SEARCH", "FINE", "LIMIT", "JointState", "Move", "ArmModel", "septic_coefficients", "with_payload",
    "move_torques", "min_time_move", "hold_toward", "tracking_states", "tracking_state",
    "ee_velocity", "dwell_ratio",
]
