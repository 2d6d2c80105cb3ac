"""Timing laws along an exact path: smooth ramps and the time-optimal profile.

Builds on :mod:`robopt.planning` (inverse kinematics along the path with exact
arc-length derivatives θ(s), θ'(s), θ''(s)).  With a timing law ``s(t)`` the
joint motion follows by the chain rule::

    ω = θ'(s) ṡ,        α = θ''(s) ṡ² + θ'(s) s̈,

and the motor torques are affine in (s̈, ṡ²) along the path::

    T(s) = a(s) s̈ + b(s) ṡ² + c(s),
    a = ID₀(θ, 0, θ'),  b = ID₀(θ, θ', θ''),  c = ID(θ, 0, 0),

with ``ID`` :func:`robopt.dynamics.inverse_dynamics` (motor torques T12,
T23, ... as the motors apply them) and ``ID₀`` the same without gravity and
load (so ``c`` holds gravity and the load alone).

Two timing laws:

* :func:`ramped_motion` — constant speed V relative to the web with smooth
  ramps from and to rest (ṡ and s̈ continuous; cubic or quintic blend).  For a
  path in the ``"web"`` frame the absolute target is ``p(s) + (0, v0 t)``
  as in :func:`robopt.planning.timed_motion`.
* :func:`time_optimal` — the fastest rest-to-rest profile under per-motor
  torque bounds (and joint speed bounds), by reachability analysis (TOPP-RA,
  Pham & Pham 2018: robopt's compiled kernel, or the ``toppra`` package with
  its seidel LP solver) on a grid of the exact a(s), b(s), c(s), re-checked
  between grid points on a finer grid and re-solved with tightened bounds
  until the overshoot is below ``tol``.

Units are the design's (ft, ft/s, lb·ft for the thesis); angles absolute, rad;
``s`` arc length relative to the web.

Public API
----------
:func:`ramp_law`, :class:`RampLaw`, :func:`ramped_motion`,
:class:`ProfiledMotion`, :func:`path_coefficients`, :class:`PathCoefficients`,
:func:`time_optimal`, :class:`TimeOptimal`, :func:`sampled_motion`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .dynamics import inverse_dynamics
from .errors import InfeasibleError, InputError
from .model import Arm
from .planning import (DEFAULT_SAMPLES, SINGULAR_SIN, Motion, PathIK, actuator_sizing,
                       check_grid, path_ik, path_rates, path_table, refuse_kinks,
                       solve_path_points, tangent_kinks, torque_bounds, web_speed_of)

#: Default number of grid points of the time-optimal profile.
DEFAULT_GRID = 1000
#: Default re-check refinement (fine points per grid interval).
DEFAULT_CHECK = 4
#: Default allowed relative torque overshoot on the fine re-check.
DEFAULT_TOL = 0.005
#: Ramp shapes: the speed blend b(x) on x in [0, 1] with b(0) = 0, b(1) = 1.
RAMP_SHAPES = ("cubic", "quintic")


# --------------------------------------------------------------------------
# Ramped constant-speed timing law
# --------------------------------------------------------------------------

def _blend(shape, x):
    """Speed blend b, its derivative b' and its integral B (B(1) = 1/2) at x in [0, 1]."""
    if shape == "cubic":
        return 3 * x**2 - 2 * x**3, 6 * x - 6 * x**2, x**3 - 0.5 * x**4
    return (10 * x**3 - 15 * x**4 + 6 * x**5, 30 * x**2 - 60 * x**3 + 30 * x**4,
            2.5 * x**4 - 3 * x**5 + x**6)


@dataclass(frozen=True)
class RampLaw:
    """Rest → V → rest timing law s(t) along a path of length ``total``.

    Speed rises as ṡ = V b(t / t_ramp) over ``t_ramp`` (distance ``ramp`` =
    V t_ramp / 2), cruises at V, and falls symmetrically.  ``b`` is the cubic
    smoothstep 3x² − 2x³ (s̈ continuous, zero at the ends of each ramp) or the
    quintic 10x³ − 15x⁴ + 6x⁵ (s̈ and jerk continuous).  ``ramp = 0`` is the
    constant-speed law s = V t (not at rest at the ends).

    Attributes
    ----------
    total : path length.   speed : V, length/s.   ramp : ramp distance.
    shape : "cubic" or "quintic".   t_ramp : ramp duration, s.
    duration : total time, s.
    """

    total: float
    speed: float
    ramp: float
    shape: str
    t_ramp: float
    duration: float

    def __call__(self, t):
        """(s, ṡ, s̈) at times t (K,), each (K,); t clipped to [0, duration]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        V, L, tr = self.speed, self.total, self.t_ramp
        s, sd, sdd = V * t, np.full_like(t, V), np.zeros_like(t)
        if tr > 0:
            up = t < tr
            x = t[up] / tr
            b, db, B = _blend(self.shape, x)
            s[up], sd[up], sdd[up] = V * tr * B, V * b, V / tr * db
            down = t > self.duration - tr
            x = (self.duration - t[down]) / tr
            b, db, B = _blend(self.shape, x)
            s[down], sd[down], sdd[down] = L - V * tr * B, V * b, -V / tr * db
            mid = ~up & ~down
            s[mid] = self.ramp + V * (t[mid] - tr)
        return s, sd, sdd


def ramp_law(total: float, speed: float, *, ramp: float | None = None,
             ramp_time: float | None = None, shape: str = "quintic") -> RampLaw:
    """The :class:`RampLaw` for a path of length ``total``.

    Parameters
    ----------
    total : path length (> 0), length unit.
    speed : cruise speed V > 0, length/s.
    ramp : distance of each ramp (acceleration and deceleration), length unit,
        0 <= ramp <= total / 2.
    ramp_time : alternatively the duration of each ramp, s (ramp = V t / 2).
    shape : "cubic" or "quintic" speed blend.
    """
    V = float(speed)
    if not (math.isfinite(V) and V > 0):
        raise InputError("speed", speed, "must be a finite number > 0", "timeopt")
    if shape not in RAMP_SHAPES:
        raise InputError("shape", shape, "must be 'cubic' or 'quintic'", "timeopt")
    if ramp is not None and ramp_time is not None:
        raise InputError("ramp", ramp, "give ramp or ramp_time, not both", "timeopt")
    if ramp_time is not None:
        if not (math.isfinite(ramp_time) and ramp_time >= 0):
            raise InputError("ramp_time", ramp_time, "must be a finite time >= 0", "timeopt")
        d = 0.5 * V * float(ramp_time)
    else:
        d = 0.0 if ramp is None else float(ramp)
    if not (math.isfinite(d) and 0 <= d <= 0.5 * total * (1 + 1e-12)):
        raise InputError("ramp", ramp if ramp_time is None else ramp_time,
                         f"each ramp must cover 0 to half the path length ({0.5 * total:.6g})",
                         "timeopt")
    d = min(d, 0.5 * total)
    tr = 2 * d / V
    return RampLaw(float(total), V, d, shape, tr, 2 * tr + (total - 2 * d) / V)


@dataclass(frozen=True, eq=False)
class ProfiledMotion(Motion):
    """A :class:`robopt.planning.Motion` with its timing law.

    Extra attributes
    ----------------
    sdot : (N,) ṡ, length/s.   sddot : (N,) s̈, length/s².
    (``speed`` is the cruise speed V for a ramped motion, the peak ṡ for a
    time-optimal one.)
    """

    sdot: np.ndarray = field(default=None, repr=False)
    sddot: np.ndarray = field(default=None, repr=False)


def _motion_from_law(arm, table, t, s, sd, sdd, speed, *, redundancy, hold, elbow, web_speed,
                     singular_sin):
    v0 = web_speed_of(arm, table, web_speed)
    p0, p1, p2 = table.frame_at_s(s)  # (one inversion of the arc length for all three)
    pts = p0 + np.stack([np.zeros_like(t), v0 * t], axis=1)
    theta, elbow, min_sin, free, held = solve_path_points(arm, pts, s, redundancy, hold, elbow,
                                                      singular_sin)
    vel = p1 * sd[:, None] + np.array([0.0, v0])
    acc = p2 * (sd * sd)[:, None] + p1 * sdd[:, None]
    omega, alpha = path_rates(arm, theta, free, vel, acc)
    ik = PathIK(s, pts, theta, omega, alpha, free, elbow, redundancy, held, min_sin)
    return ProfiledMotion(t, s, float(speed), v0, pts, theta, omega, alpha, ik, sd, sdd)


def ramped_motion(arm: Arm, path, speed: float, *, ramp: float | None = None,
                  ramp_time: float | None = None, shape: str = "quintic",
                  samples: int = DEFAULT_SAMPLES, t=None, redundancy: str = "tool", hold=None,
                  elbow=None, web_speed=None, singular_sin: float = SINGULAR_SIN,
                  corners: str = "refuse") -> ProfiledMotion:
    """θ, ω, α along the path at constant speed V with smooth ramps from and to rest.

    Parameters
    ----------
    arm : Arm (n >= 3 links).
    path : robopt.paths Path or ArcLengthTable.
    speed : cruise speed V > 0 relative to the web, length/s.
    ramp, ramp_time, shape : see :func:`ramp_law` (default no ramp: s = V t).
    samples : N equally spaced times on [0, duration] (ignored if ``t`` given).
    t : optional (N,) times, s.
    redundancy, hold, elbow, singular_sin : as :func:`robopt.planning.path_ik`.
    web_speed : override of ``arm.web_speed`` (used only for ``"web"`` paths).
    corners : "refuse" (default): a path with corners (:func:`robopt.planning.tangent_kinks`)
        raises InfeasibleError — at a cruise speed the velocity jumps there, an unbounded
        torque the samples would not show; "ignore": the motion anyway (a start guess only,
        e.g. for the synthesis; its torques miss the corners' impulses).

    Returns
    -------
    ProfiledMotion with t (N,), s, sdot, sddot (N,), theta/omega/alpha (N, n).
    ω solves ``J_free ω = p'(s) ṡ + (0, v0)`` and α solves
    ``J α = p''(s) ṡ² + p'(s) s̈ − J̇(ω) ω`` (exact, no differencing).
    """
    table = path_table(path)
    if corners not in ("refuse", "ignore"):
        raise InputError("corners", corners, "must be 'refuse' or 'ignore'", "timeopt")
    if corners == "refuse":
        # with ramps the motion rests at the ends, where a stationary point is harmless
        refuse_kinks(table, f"no motion at a constant speed of {speed:g}",
                     ends=not (ramp or ramp_time))
    law = ramp_law(table.total, speed, ramp=ramp, ramp_time=ramp_time, shape=shape)
    if t is None:
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not (
                2 <= samples <= 1_000_000):
            raise InputError("samples", samples, "must be an integer from 2 to 1000000",
                             "timeopt")
        t = np.linspace(0.0, law.duration, int(samples))
    else:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if not np.all(np.isfinite(t)):
            raise InputError("t", "non-finite", "times must be finite", "timeopt")
    s, sd, sdd = law(t)
    return _motion_from_law(arm, table, t, s, sd, sdd, law.speed, redundancy=redundancy,
                            hold=hold, elbow=elbow, web_speed=web_speed,
                            singular_sin=singular_sin)


# --------------------------------------------------------------------------
# Path coefficients of the torque: T = a s̈ + b ṡ² + c
# --------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PathCoefficients:
    """Motor torques along the path as affine functions of (s̈, ṡ²).

    Attributes
    ----------
    s : (K,) arc length.   ik : :class:`robopt.planning.PathIK` at s.
    a, b, c : (K, n) torque unit·s²/length, torque unit·s²/length², torque unit:
        ``T = a s̈ + b ṡ² + c`` (motor torques T12, T23, ...).
    dphi : (K, n) |dφ_i/ds|, rad/length (relative joint angle rates).
    """

    s: np.ndarray
    ik: PathIK
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    dphi: np.ndarray

    def subset(self, index) -> "PathCoefficients":
        """The coefficients at ``s[index]`` (a slice or index array)."""
        ik = self.ik
        sub = PathIK(ik.s[index], ik.points[index], ik.theta[index], ik.dtheta[index],
                     ik.ddtheta[index], ik.free, ik.elbow, ik.redundancy, ik.hold, ik.min_sin)
        return PathCoefficients(self.s[index], sub, self.a[index], self.b[index],
                                self.c[index], self.dphi[index])

    def torque(self, u, x) -> np.ndarray:
        """(K, n) torques for s̈ = u (K,) and ṡ² = x (K,)."""
        return self.a * np.asarray(u)[:, None] + self.b * np.asarray(x)[:, None] + self.c


def path_coefficients(arm: Arm, path, s, *, redundancy="tool", hold=None, elbow=None,
                      singular_sin=SINGULAR_SIN) -> PathCoefficients:
    """Exact a(s), b(s), c(s) of ``T = a s̈ + b ṡ² + c`` at arc lengths s (K,).

    Valid when the joint path is a function of s alone, i.e. the path's frame
    is absolute or the web is at rest.
    """
    ik = path_ik(arm, path, s=s, redundancy=redundancy, hold=hold, elbow=elbow,
                 singular_sin=singular_sin)
    free_arm = arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0)
    z = np.zeros_like(ik.theta)
    a = inverse_dynamics(free_arm, ik.theta, z, ik.dtheta)
    b = inverse_dynamics(free_arm, ik.theta, ik.dtheta, ik.ddtheta)
    c = inverse_dynamics(arm, ik.theta, z, z)
    dphi = np.abs(np.diff(ik.dtheta, axis=1, prepend=0.0))
    return PathCoefficients(ik.s, ik, a, b, c, dphi)


# --------------------------------------------------------------------------
# Time-optimal profile
# --------------------------------------------------------------------------

def _topp_toppra(s, co, tb, xmax, scheme):
    """Rest-to-rest TOPP-RA (toppra, seidel solver) on grid s; returns x = ṡ² (K,), u (K−1,)."""
    import logging

    import toppra
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    logging.getLogger("toppra").setLevel(logging.ERROR)
    n = co.a.shape[1]
    F = np.vstack([np.eye(n), -np.eye(n)])
    g = np.concatenate([tb, tb])
    xb = None
    if np.any(np.isfinite(xmax)):
        xb = np.stack([np.zeros_like(xmax), np.where(np.isfinite(xmax), xmax, 1e30)], axis=1)

    class _Torque(LinearConstraint):
        def __init__(self):
            super().__init__()
            self.identical = True
            self.dof = n
            self.discretization_type = (DiscretizationType.Interpolation if scheme == 1
                                        else DiscretizationType.Collocation)

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if gridpoints.shape != s.shape or not np.allclose(gridpoints, s, rtol=0,
                                                                atol=1e-12 * s[-1]):
                raise RuntimeError("toppra asked for another grid")
            if self.discretization_type == DiscretizationType.Interpolation:
                a, b, c, F2, g2, _, _ = canlinear_colloc_to_interpolate(
                    co.a, co.b, co.c, F, g, None, None, s, identical=True)
                return a, b, c, F2, g2, None, xb  # (..., ubound, xbound)
            return co.a, co.b, co.c, F, g, None, xb

    # The geometric path only supplies the interval to toppra: the constraint
    # coefficients above are the exact ones of the arc-length path.
    gp = toppra.SplineInterpolator(s, co.ik.theta)
    algo = toppra.algorithm.TOPPRA([_Torque()], gp, gridpoints=s, solver_wrapper="seidel")
    sdd, sd, _ = algo.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise InfeasibleError("no rest-to-rest motion satisfies the torque bounds along the "
                              "path (TOPP-RA found an empty controllable set: e.g. gravity or "
                              "the load alone exceeds a bound)")
    x = np.maximum(np.asarray(sd, dtype=float) ** 2, 0.0)
    x[0] = x[-1] = 0.0
    # The piecewise-constant s̈ consistent with the squared speeds.
    u = np.diff(x) / (2 * np.diff(s))
    return x, u


def _stage_constraints(s, co, tb, xmax, scheme=1):
    """Stage inequalities α u + β x <= γ, each (K − 1, m), of the interpolation scheme.

    Stage j (interval [s_j, s_{j+1}]) bounds the torques at both ends with the
    interval's s̈ = u and ṡ²(s_j) = x: at s_j ``a_j u + b_j x + c_j`` and at
    s_{j+1} ``(a_{j+1} + 2Δ b_{j+1}) u + b_{j+1} x + c_{j+1}`` (ṡ² = x + 2Δu
    there), within ±Tmax; plus 0 <= x <= xmax_j (joint speed bounds).
    ``scheme = 0`` (collocation) keeps the s_j rows only.
    """
    d = np.diff(s)[:, None]
    a0, b0, c0 = co.a[:-1], co.b[:-1], co.c[:-1]
    a1 = co.a[1:] + 2 * d * co.b[1:]
    b1, c1 = co.b[1:], co.c[1:]
    xm = np.where(np.isfinite(xmax[:-1]), xmax[:-1], 1e300)[:, None]
    one, zero = np.ones((d.size, 1)), np.zeros((d.size, 1))
    if scheme == 1:
        al = np.concatenate([a0, -a0, a1, -a1, zero, zero], axis=1)
        be = np.concatenate([b0, -b0, b1, -b1, one, -one], axis=1)
        ga = np.concatenate([tb - c0, tb + c0, tb - c1, tb + c1, xm, zero], axis=1)
    else:  # collocation: the grid point's own bounds only
        al = np.concatenate([a0, -a0, zero, zero], axis=1)
        be = np.concatenate([b0, -b0, one, -one], axis=1)
        ga = np.concatenate([tb - c0, tb + c0, xm, zero], axis=1)
    return (np.ascontiguousarray(al), np.ascontiguousarray(be), np.ascontiguousarray(ga),
            np.ascontiguousarray(2 * d[:, 0]))


@njit(cache=True)
def _x_range(al, be, ga, m, lo_n, hi_n, d2, tiny):
    """Feasible x of one stage (Fourier–Motzkin elimination of u); (lo, hi), lo > hi if empty."""
    # Feasible x of {al u + be x <= ga} ∩ {lo_n <= x + d2 u <= hi_n}, by
    # Fourier–Motzkin elimination of u (every lower/upper pair of u-bounds).
    M = m + 2
    A = np.empty(M)
    B = np.empty(M)
    G = np.empty(M)
    A[:m] = al
    B[:m] = be
    G[:m] = ga
    A[m], B[m], G[m] = d2, 1.0, hi_n
    A[m + 1], B[m + 1], G[m + 1] = -d2, -1.0, -lo_n
    amax = 0.0
    for k in range(M):
        amax = max(amax, abs(A[k]))
    xlo, xhi = 0.0, 1e300
    for k in range(M):
        if abs(A[k]) <= tiny * amax:  # a bound on x alone
            if B[k] > 0:
                xhi = min(xhi, G[k] / B[k])
            elif B[k] < 0:
                xlo = max(xlo, G[k] / B[k])
            elif G[k] < 0:
                return 1.0, 0.0
    for p in range(M):
        if A[p] >= -tiny * amax:
            continue
        for q in range(M):
            if A[q] <= tiny * amax:
                continue
            e = A[q] * B[p] - A[p] * B[q]
            f = A[q] * G[p] - A[p] * G[q]
            if e > 0:
                xhi = min(xhi, f / e)
            elif e < 0:
                xlo = max(xlo, f / e)
            elif f < 0:
                return 1.0, 0.0
    return xlo, xhi

@njit(cache=True)
def _topp_kernel(al, be, ga, d2, x_end):
    """Backward controllable sets K (J+1, 2), forward greedy x (J+1,), u (J,); from rest
    to ṡ² = x_end."""
    return _topp_kernel_between(al, be, ga, d2, 0.0, x_end, x_end)


@njit(cache=True)
def _topp_kernel_between(al, be, ga, d2, x_start, x_end_lo, x_end_hi):
    """As :func:`_topp_kernel` from ṡ² = x_start to ṡ² in [x_end_lo, x_end_hi]."""
    J, m = al.shape
    K = np.empty((J + 1, 2))
    K[J, 0] = x_end_lo
    K[J, 1] = x_end_hi
    tiny = 1e-13
    for j in range(J - 1, -1, -1):
        lo, hi = _x_range(al[j], be[j], ga[j], m, K[j + 1, 0], K[j + 1, 1], d2[j], tiny)
        if hi < lo - 1e-12 * max(1.0, abs(hi)):
            K[: j + 1, 0] = np.nan
            K[: j + 1, 1] = np.nan
            return K, np.full(J + 1, np.nan), np.full(J, np.nan)
        K[j, 0] = lo
        K[j, 1] = max(hi, lo)
    x = np.empty(J + 1)
    u = np.empty(J)
    x[0] = x_start
    if x[0] < K[0, 0] - 1e-12 or x[0] > K[0, 1] + 1e-12 * max(1.0, K[0, 1]):
        return K, np.full(J + 1, np.nan), np.full(J, np.nan)
    for j in range(J):
        amax = 0.0
        for k in range(m):
            amax = max(amax, abs(al[j, k]))
        # Greedy: the largest s̈ feasible at x_j that keeps x_{j+1} controllable.
        ub = (K[j + 1, 1] - x[j]) / d2[j]
        lb = (K[j + 1, 0] - x[j]) / d2[j]
        for k in range(m):
            a = al[j, k]
            if abs(a) <= tiny * amax:
                continue
            r = (ga[j, k] - be[j, k] * x[j]) / a
            if a > 0:
                ub = min(ub, r)
            else:
                lb = max(lb, r)
        uj = max(ub, lb) if ub < lb else ub  # round-off: stay controllable
        xn = x[j] + d2[j] * uj
        xn = min(max(xn, K[j + 1, 0]), K[j + 1, 1])
        x[j + 1] = max(xn, 0.0)
        u[j] = (x[j + 1] - x[j]) / d2[j]
    return K, x, u


def _topp_numba(s, co, tb, xmax, scheme):
    """Rest-to-rest TOPP-RA (own compiled kernel); returns x = ṡ² (K,), u (K−1,)."""
    al, be, ga, d2 = _stage_constraints(s, co, tb, xmax, scheme)
    _, x, u = _topp_kernel(al, be, ga, d2, 0.0)
    if not np.all(np.isfinite(x)):
        raise InfeasibleError("no rest-to-rest motion satisfies the torque bounds along the "
                              "path (empty controllable set: e.g. gravity or the load alone "
                              "exceeds a bound)")
    x[-1] = 0.0
    return x, np.diff(x) / np.diff(s) / 2


def topp_profile(s, a, b, c, torque_max, *, speed_max_sq=None, x_start=0.0, x_end=0.0,
                 scheme=1):
    """TOPP-RA on given torque coefficients ``T = a s̈ + b ṡ² + c`` (robopt's kernel).

    Parameters
    ----------
    s : (K,) grid, increasing (arc length).   a, b, c : (K, n) coefficients at s.
    torque_max : (n,) bounds.   speed_max_sq : optional (K,) upper bound on ṡ².
    x_start : ṡ² at s[0].   x_end : ṡ² at s[-1], or None for a free end.
    scheme : 1 interpolation (bounds at both ends of each interval), 0 collocation.

    Returns
    -------
    x (K,) ṡ² and u (K − 1,) the constant s̈ of each interval; raises
    InfeasibleError when no profile satisfies the bounds.
    """
    s = np.asarray(s, dtype=float)
    co = PathCoefficients(s, None, np.asarray(a, float), np.asarray(b, float),
                          np.asarray(c, float), None)
    xmax = np.full(s.size, np.inf) if speed_max_sq is None else np.asarray(speed_max_sq, float)
    al, be, ga, d2 = _stage_constraints(s, co, np.asarray(torque_max, float), xmax, scheme)
    lo, hi = (0.0, 1e300) if x_end is None else (float(x_end), float(x_end))
    _, x, u = _topp_kernel_between(al, be, ga, d2, float(x_start), lo, hi)
    if not np.all(np.isfinite(x)):
        raise InfeasibleError("no profile satisfies the torque bounds along the path "
                              "(empty controllable set)")
    if x_end is not None:
        x[-1] = float(x_end)
    return x, np.diff(x) / np.diff(s) / 2


def interval_times(s, x) -> np.ndarray:
    """(K,) time at each grid point of a profile with ṡ² = x linear in s on each
    interval (constant s̈): Δt = 2 Δs / (ṡ_j + ṡ_{j+1})."""
    return _interval_times(np.asarray(s, float), np.asarray(x, float), None)


def _interval_times(s, x, u):
    """(K,) time at each grid point for ṡ² linear in s on each interval."""
    sd = np.sqrt(x)
    ds = np.diff(s)
    den = sd[:-1] + sd[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(den > 0, 2 * ds / den, np.inf)
    if not np.all(np.isfinite(dt)):
        raise InfeasibleError("the time-optimal profile stops inside the path (ṡ = 0 at two "
                              "neighbouring grid points)")
    return np.concatenate([[0.0], np.cumsum(dt)])


def _eval_profile(s_grid, x, u, t_grid, s):
    """ṡ², s̈, t at arc lengths s (any, sorted or not) on the piecewise profile."""
    j = np.clip(np.searchsorted(s_grid, s, side="right") - 1, 0, s_grid.size - 2)
    d = s - s_grid[j]
    uj = u[j]
    xs = np.maximum(x[j] + 2 * uj * d, 0.0)
    sd0, sd = np.sqrt(x[j]), np.sqrt(xs)
    # Constant s̈ on the interval: d = (ṡ0 + ṡ) dt / 2, exact.
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(sd0 + sd > 0, 2 * d / (sd0 + sd), 0.0)
    return xs, uj, t_grid[j] + dt


@dataclass(frozen=True, eq=False, kw_only=True)
class TimeOptimal:
    """The fastest rest-to-rest profile along a path; its figures from the fine check.

    Attributes
    ----------
    lap_time : duration, s (exact for the piecewise constant-s̈ profile).
    path_length : length unit.
    s : (K,) grid arc lengths (equal steps plus both sides of every breakpoint).
    x : (K,) ṡ² at the grid, (length/s)².
    u : (K − 1,) s̈ on each grid interval (constant there), length/s².
    t : (K,) time at the grid points, s.
    motion : :class:`ProfiledMotion` at the grid points (α uses the s̈ of the
        interval that starts there; the last point that of the last interval).
    torque : (K, n) motor torques of ``motion``.
    torque_max : (n,) bounds given.   speed_max : (n,) joint speed bounds (inf: none).
    scale : factor the bounds were tightened by in the last solve (<= 1; also
        ``bounds_scale``) so that they hold between grid points.
    overshoot : max over the fine re-check of |T_i| / Tmax_i − 1 (and joint
        speed ratios − 1) for the returned profile; <= 0 means within bounds.
    overshoot_first : the same for the first solve (untightened bounds).
    peak_ratio : max |T_i| / Tmax_i (and joint speed ratios) on the fine check
        (= 1 + overshoot; the one meaning of peak_ratio in every planner).
    peak_torque : (n,) max |T_i| on the fine check (both sides of each grid point).
    check : fine points per grid interval used by the re-check.
    solves : number of TOPP-RA solves.   method : description string.
    fine : :class:`PathCoefficients` on the fine grid; ``fine_t``,
        ``fine_torque`` (M,), (M, n) time and torque there.
    fine_motion : :class:`ProfiledMotion` on the fine grid, each interior grid
        point twice (the s̈ of the interval ending, then of the one starting there).
    fine_motion_torque : its (M', n) torques.   sizing : :func:`actuator_sizing` of it.
    converged : the fine check holds within ``tol``.   message : how, or why not.
    seconds : wall time, s.   starts : 1.
    """

    lap_time: float
    path_length: float
    s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    t: np.ndarray
    motion: ProfiledMotion = field(repr=False)
    torque: np.ndarray = field(repr=False)
    torque_max: np.ndarray
    speed_max: np.ndarray
    scale: float
    overshoot: float
    overshoot_first: float
    check: int
    solves: int
    method: str
    fine: PathCoefficients = field(repr=False)
    fine_t: np.ndarray = field(repr=False)
    fine_torque: np.ndarray = field(repr=False)
    fine_motion: ProfiledMotion = field(default=None, repr=False)
    fine_motion_torque: np.ndarray = field(default=None, repr=False)
    peak_torque: np.ndarray = None
    sizing: dict = field(default_factory=dict, repr=False)
    converged: bool = True
    message: str = ""
    seconds: float = 0.0
    starts: int = 1

    @property
    def peak_ratio(self) -> float:
        """max |T|/Tmax on the fine check (1 + overshoot)."""
        return 1.0 + self.overshoot

    @property
    def bounds_scale(self) -> float:
        """The factor the bounds were tightened by (``scale``)."""
        return self.scale

    def to_dict(self) -> dict:
        """The record's figures (``plan --time-optimal --json`` keys, design units)."""
        return {"method": self.method, "lap_time": self.lap_time,
                "path_length": self.path_length, "torque_max": np.asarray(self.torque_max).tolist(),
                "peak_torque": np.asarray(self.peak_torque).tolist(),
                "peak_ratio": self.peak_ratio, "overshoot": self.overshoot,
                "overshoot_first": self.overshoot_first, "bounds_scale": self.scale,
                "solves": self.solves, "grid_points": int(self.s.size),
                "check_points": int(self.fine.s.size), "converged": self.converged,
                "message": self.message, "seconds": self.seconds, "sizing": self.sizing}

    def at_s(self, s):
        """(ṡ², s̈, t) at arc lengths s (K,) on the profile (exact between grid points)."""
        return _eval_profile(self.s, self.x, self.u, self.t, np.asarray(s, dtype=float))

    def at_t(self, t):
        """(s, ṡ, s̈) at times t (K,), each (K,), s; t clipped to [0, lap_time].

        Exact on the piecewise constant-s̈ profile:
        ``s = s_j + ṡ_j τ + u_j τ² / 2`` with τ = t − t_j on interval j.
        """
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.lap_time)
        j = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.s.size - 2)
        tau = t - self.t[j]
        sd0, u = np.sqrt(self.x[j]), self.u[j]
        s = np.minimum(self.s[j] + sd0 * tau + 0.5 * u * tau * tau, self.s[j + 1])
        sd = np.maximum(sd0 + u * tau, 0.0)
        return s, sd, u.copy()


def sampled_motion(arm: Arm, path, result: TimeOptimal, *, samples: int = DEFAULT_SAMPLES,
                   t=None) -> ProfiledMotion:
    """The time-optimal motion sampled at equal times (or at times ``t``).

    Parameters
    ----------
    arm, path : as given to :func:`time_optimal`.
    result : its :class:`TimeOptimal`.
    samples : N equally spaced times on [0, lap_time] (ignored if ``t`` given).
    t : optional (N,) times, s.

    Returns
    -------
    ProfiledMotion (N samples) with ω = θ' ṡ and α = θ'' ṡ² + θ' s̈ from the
    exact path; at a switching instant s̈ is that of the interval that starts
    there.
    """
    table = path_table(path)
    if t is None:
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not (
                2 <= samples <= 1_000_000):
            raise InputError("samples", samples, "must be an integer from 2 to 1000000",
                             "timeopt")
        t = np.linspace(0.0, result.lap_time, int(samples))
    t = np.atleast_1d(np.asarray(t, dtype=float))
    s, sd, sdd = result.at_t(t)
    ik = result.motion.ik
    return _motion_from_law(arm, table, t, s, sd, sdd, float(sd.max()),
                            redundancy=ik.redundancy, hold=ik.hold, elbow=ik.elbow,
                            web_speed=0.0, singular_sin=0.0)


def _recheck(fine, s, x, u, tb, wb):
    """(max ratio − 1, (n,) peak |T|) on the fine grid; at the grid points both
    neighbouring intervals' s̈ apply."""
    xs, us, _ = _eval_profile(s, x, u, np.zeros_like(s), fine.s)
    T = np.abs(fine.torque(us, xs))
    k, j = _grid_sides(fine, s)
    if k.size:
        T2 = np.abs(fine.a[k] * u[j - 1][:, None] + fine.b[k] * xs[k][:, None] + fine.c[k])
        T[k] = np.maximum(T[k], T2)
    ratio = float((T / tb).max())
    if np.any(np.isfinite(wb)):
        ratio = max(ratio, float((fine.dphi * np.sqrt(xs)[:, None] / wb).max()))
    return ratio - 1.0, T.max(axis=0)


def _grid_sides(fine, s):
    """Fine indices k that are interior grid points, and their grid indices j."""
    j = np.searchsorted(s, fine.s)
    on = (j < s.size) & (np.abs(s[np.minimum(j, s.size - 1)] - fine.s) <= 1e-12 * s[-1])
    on &= (j > 0) & (j < s.size - 1)
    k = np.flatnonzero(on)
    return k, j[k]


def _fine_motion(arm, fine, s, x, u, t):
    """ProfiledMotion on the fine grid, interior grid points twice (s̈ before, after)."""
    xs, us, ft = _eval_profile(s, x, u, t, fine.s)
    k, j = _grid_sides(fine, s)
    idx = np.sort(np.concatenate([np.arange(fine.s.size), k]), kind="stable")
    uu = us[idx].copy()
    first = np.r_[True, idx[1:] != idx[:-1]]  # the first copy of a duplicated point
    dup = np.flatnonzero(~first) - 1          # positions of the first copies
    jmap = dict(zip(k.tolist(), j.tolist()))
    for p in dup:
        uu[p] = u[jmap[int(idx[p])] - 1]
    ik = fine.ik
    th, d1, d2 = ik.theta[idx], ik.dtheta[idx], ik.ddtheta[idx]
    xx = xs[idx]
    sd = np.sqrt(xx)
    omega = d1 * sd[:, None]
    alpha = d2 * xx[:, None] + d1 * uu[:, None]
    mik = PathIK(fine.s[idx], ik.points[idx], th, omega, alpha, ik.free, ik.elbow,
                 ik.redundancy, ik.hold, ik.min_sin)
    m = ProfiledMotion(ft[idx], fine.s[idx], float(sd.max()), 0.0, ik.points[idx], th, omega,
                       alpha, mik, sd, uu)
    T = fine.a[idx] * uu[:, None] + fine.b[idx] * xx[:, None] + fine.c[idx]
    return m, T


def time_optimal(arm: Arm, path, *, torque_max=None, grid: int = DEFAULT_GRID,
                 redundancy: str = "tool", hold=None, elbow=None, web_speed=None,
                 check: int = DEFAULT_CHECK, tol: float = DEFAULT_TOL, max_solves: int = 6,
                 scheme: int = 1, solver: str = "numba",
                 singular_sin: float = SINGULAR_SIN) -> TimeOptimal:
    """Time-optimal rest-to-rest timing along the path under motor torque bounds.

    Parameters
    ----------
    arm : Arm (n >= 3 links); joint speed bounds ``Link.speed_max`` (rad/s,
        relative joint speed) are imposed where given.
    path : robopt.paths Path or ArcLengthTable; frame absolute, or "web" with
        the web at rest (with the web moving, the joint path depends on the
        timing and this is no longer a path-parameterisation problem).
    torque_max : (n,) or scalar |T| bounds per motor, torque unit; default the
        links' ``torque_max``.
    grid : K grid points, equally spaced in s (>= 3).
    check : fine re-check points per grid interval (>= 4).
    tol : allowed relative overshoot of the bounds on the fine re-check; while
        it is exceeded the bounds are tightened by the measured overshoot and
        the problem is solved again (at most ``max_solves`` solves).
    scheme : 1 toppra's first-order interpolation discretisation (constraints
        at both ends of each interval), 0 collocation (grid points only).
    solver : "numba" (default) robopt's compiled TOPP-RA kernel (exact 2-variable
        stage LPs by Fourier–Motzkin elimination; ~1 ms at 1,000 points), or
        "toppra" (the toppra package, seidel solver; ~30 ms).  Same algorithm
        and discretisation; the laps agree to ~1e-8.
    redundancy, hold, elbow, singular_sin : as :func:`robopt.planning.path_ik`.

    Returns
    -------
    TimeOptimal.

    Notes
    -----
    The torques are ``T = a(s) s̈ + b(s) ṡ² + c(s)`` with exact a, b, c
    (:func:`path_coefficients`); TOPP-RA (Pham & Pham 2018, the ``toppra``
    package) computes the controllable sets backward and the greedy
    maximal-ṡ profile forward.  On each interval s̈ is constant and ṡ² linear
    in s; the fine re-check evaluates the exact a, b, c there.

    Raises
    ------
    InputError : bad argument, or a moving web.
    InfeasibleError : unreachable/singular path, or no feasible profile.
    """
    table = path_table(path)
    if web_speed_of(arm, table, web_speed) != 0.0:
        raise InputError("path.frame", "web", "time-optimal planning needs the web at rest or "
                         "an absolute-frame path (with the web moving the joint path depends "
                         "on the timing); use a ramped constant speed instead", "timeopt")
    tb, wb = torque_bounds(arm, torque_max)
    for name, v, lo in (("grid", grid, 3), ("check", check, 4), ("max_solves", max_solves, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= 1_000_000:
            raise InputError(name, v, f"must be an integer from {lo} to 1000000", "timeopt")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and 0 < tol < 1):
        raise InputError("tol", tol, "must be a number in (0, 1)", "timeopt")
    if solver not in ("numba", "toppra"):
        raise InputError("solver", solver, "must be 'numba' or 'toppra'", "timeopt")
    if scheme not in (0, 1):
        raise InputError("scheme", scheme, "must be 0 (collocation) or 1 (interpolation)",
                         "timeopt")
    import time
    t_start = time.perf_counter()
    L = table.total
    kw = dict(redundancy=redundancy, hold=hold, elbow=elbow, singular_sin=singular_sin)
    # The grid: equal steps plus both sides of every breakpoint (a curvature jump at a
    # line-arc join is a switch point); the fine grid splits each interval in ``check``.
    sg = check_grid(table, int(grid))
    sf = np.r_[(sg[:-1, None] + np.diff(sg)[:, None] * (np.arange(int(check)) / int(check))
                [None, :]).ravel(), sg[-1]]
    # One exact evaluation on the fine grid; the grid is every check-th point of it.
    fine = path_coefficients(arm, table, sf, **kw)
    co = fine.subset(slice(None, None, int(check)))
    s = co.s
    with np.errstate(divide="ignore"):
        xmax_w = (wb[None, :] / co.dphi) ** 2
    xmax = xmax_w.min(axis=1)
    # at a corner of the path (the tangent turns) the tool must be at rest: ṡ = 0 there
    kinks = tangent_kinks(table)[0]
    if kinks.size:
        xmax[np.isin(s, kinks)] = 0.0
    scale, first, solves = 1.0, None, 0
    while True:
        topp = _topp_numba if solver == "numba" else _topp_toppra
        x, u = topp(s, co, tb * scale, xmax * scale ** 2, scheme)
        solves += 1
        over, peak = _recheck(fine, s, x, u, tb, wb)
        if first is None:
            first = over
        if over <= tol or solves >= max_solves:
            break
        scale /= 1.0 + over
    t = _interval_times(s, x, u)
    uu = np.concatenate([u, u[-1:]])
    sd = np.sqrt(x)
    ik = co.ik
    omega = ik.dtheta * sd[:, None]
    alpha = ik.ddtheta * x[:, None] + ik.dtheta * uu[:, None]
    mik = PathIK(s, ik.points, ik.theta, omega, alpha, ik.free, ik.elbow, ik.redundancy,
                 ik.hold, ik.min_sin)
    motion = ProfiledMotion(t, s, float(sd.max()), 0.0, ik.points, ik.theta, omega, alpha, mik,
                            sd, uu)
    torque = co.torque(uu, x)
    xs, us, ft = _eval_profile(s, x, u, t, fine.s)
    how = "toppra, seidel" if solver == "toppra" else "robopt kernel"
    method = (f"TOPP-RA ({how}, {'interpolation' if scheme else 'collocation'}), "
              f"{grid} grid points, torque re-checked on {check}x finer grid")
    fm, fmT = _fine_motion(arm, fine, s, x, u, t)
    ok = over <= tol
    msg = (f"{solves} solve(s); fine check max |T|/Tmax = {1 + over:.6f} on {fine.s.size} "
           "points" + (f"; bounds tightened by {scale:.6g} to hold between grid points "
                      f"(the first solve exceeded them by {100 * first:.3g} %)" if scale < 1
                      else ""))
    if not ok:
        msg += f"; NOT within {100 * tol:g} % after {solves} solves (max_solves)"
    return TimeOptimal(
        lap_time=float(t[-1]), path_length=float(L), s=s, x=x, u=u, t=t, motion=motion,
        torque=torque, torque_max=tb, speed_max=wb, scale=scale, overshoot=float(over),
        overshoot_first=float(first), check=int(check), solves=solves, method=method,
        fine=fine, fine_t=ft, fine_torque=fine.torque(us, xs), fine_motion=fm,
        fine_motion_torque=fmT, peak_torque=peak, sizing=actuator_sizing(arm, fm, fmT),
        converged=bool(ok), message=msg, seconds=time.perf_counter() - t_start)


__all__ = [
    "DEFAULT_GRID", "DEFAULT_CHECK", "DEFAULT_TOL", "RAMP_SHAPES", "RampLaw", "ramp_law",
    "ProfiledMotion", "ramped_motion", "PathCoefficients", "path_coefficients",
    "TimeOptimal", "time_optimal", "sampled_motion", "topp_profile", "interval_times",
]
