"""Playback of a planned motion on a *true* arm that differs from the model.

The thesis's robot ran open loop; a real one does not.  ``playback`` simulates
the planned torques on an arm with model error — a payload at the end effector
(a point mass, a fraction of the last link's mass), scaled link inertias,
torque noise — open loop and under feedback:

* ``"open"``: T = T_plan(t);
* ``"pd"``: feedforward plus PD on the relative joint angles,
  T = T_plan(t) + Kp (φ_d − φ) + Kd (φ̇_d − φ̇), gains from the nominal mass
  matrix's diagonal at the start, Kp = ω_n² m_ii, Kd = 2 ζ ω_n m_ii;
* ``"computed"``: computed torque on the nominal model,
  T = ID_nominal(θ, ω, α_d + Kd (ω_d − ω) + Kp (θ_d − θ)), Kp = ω_n², Kd = 2 ζ ω_n.

and reports the tracking error |P(t) − P_d(t)| and the path (contour) error,
the distance of P from the desired path, each relative to the web.  Units:
the design's; angles absolute, rad.  Noise is seeded (``numpy.random.default_rng``)
and held piecewise constant over ``noise_dt``, so a run is deterministic.

With ``torque_max`` the motors saturate: the applied torque (plan + feedback +
noise) is clipped to ±Tmax per motor T12, T23, ... and each run reports the
fraction of its samples at the limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from .dynamics import forward_dynamics, inverse_dynamics, mass_matrix
from .errors import ConvergenceError, InputError
from .kinematics import end_effector, relative_joint_angles
from .model import Arm, Link

CONTROLLERS = ("open", "pd", "computed")

#: Work budget of one playback: right-hand-side evaluations of the integrator over all
#: controllers (a default run, fig. 19 arm on the half circle at 6 ft/s, needs about 83,000).
MAX_EVALUATIONS = 500_000

#: Highest closed-loop natural frequency (rad/s).
MAX_OMEGA_N = 1e4

#: Most noise intervals (duration / noise_dt): each is one integration piece.
MAX_NOISE_INTERVALS = 20_000

#: Ranges of the model error (docs/limits.md): payload and noise as fractions, inertia factor.
MAX_PAYLOAD = 1e3
MAX_NOISE = 10.0
INERTIA_SCALE_RANGE = (1e-3, 1e3)


@dataclass(frozen=True)
class ModelError:
    """How the true arm differs from the model.

    payload : point mass at the end effector as a fraction of the last link's mass.
    inertia_scale : factor on every link's inertia about its CG.
    noise : standard deviation of additive torque noise as a fraction of each
        motor's peak planned torque.
    noise_dt : the noise is held constant over intervals of this length, s.
    """

    payload: float = 0.2
    inertia_scale: float = 0.9
    noise: float = 0.02
    noise_dt: float = 0.005
    seed: int = 0

    def __post_init__(self):
        for name, hi in (("payload", MAX_PAYLOAD), ("noise", MAX_NOISE)):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0.0 <= v <= hi):
                raise InputError(name, v, f"must be a finite number from 0 to {hi:g}")
        lo, hi = INERTIA_SCALE_RANGE
        if not (np.isfinite(self.inertia_scale) and lo <= self.inertia_scale <= hi):
            raise InputError("inertia_scale", self.inertia_scale, f"must be a finite number from {lo:g} to {hi:g}")
        if not (np.isfinite(self.noise_dt) and self.noise_dt > 0):
            raise InputError("noise_dt", self.noise_dt, "must be a finite time > 0")
        if not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InputError("seed", self.seed, "must be an integer >= 0")


def true_arm(arm: Arm, err: ModelError) -> Arm:
    """The arm with the payload lumped into its last link and the inertias scaled."""
    links = [Link(**{**lk.__dict__, "inertia": lk.inertia * err.inertia_scale}) for lk in arm.links]
    last = links[-1]
    mp = err.payload * last.mass
    if mp > 0:
        m = last.mass + mp
        cg = (last.mass * last.cg + mp * last.length) / m
        inertia = last.inertia + last.mass * (last.cg - cg) ** 2 + mp * (last.length - cg) ** 2
        links[-1] = Link(**{**last.__dict__, "mass": m, "cg": cg, "inertia": inertia})
    return arm.with_(links=tuple(links))


@dataclass(frozen=True)
class PlaybackRun:
    """One controller's playback: samples at the plan's times."""

    controller: str
    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    torque: np.ndarray
    ee: np.ndarray
    tracking_error: np.ndarray  # (N,) |P − P_d|
    path_error: np.ndarray      # (N,) distance of P from the desired path
    saturated: np.ndarray | None = None  # (N, n) motor at ±Tmax, when bounded

    def summary(self) -> dict:
        extra = {} if self.saturated is None else {
            "saturated_fraction": self.saturated.mean(axis=0).tolist()}
        return {"controller": self.controller, **extra,
                "tracking_error_max": float(self.tracking_error.max()),
                "tracking_error_rms": float(np.sqrt(np.mean(self.tracking_error ** 2))),
                "path_error_max": float(self.path_error.max()),
                "path_error_rms": float(np.sqrt(np.mean(self.path_error ** 2))),
                "peak_torque": np.abs(self.torque).max(axis=0).tolist()}


def _distance_to_polyline(points, poly):
    """(N,) distance of each point from a densely sampled polyline (M, 2)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    L2 = np.maximum((ab ** 2).sum(axis=1), 1e-300)
    out = np.empty(len(points))
    for k, p in enumerate(points):
        u = np.clip(((p - a) * ab).sum(axis=1) / L2, 0.0, 1.0)
        d = a + u[:, None] * ab - p
        out[k] = np.sqrt((d ** 2).sum(axis=1).min())
    return out


def _accel(arm: Arm, th, om, T):
    """(n,) accelerations of one state: M(θ) α = Q(T) − h (no external loads here
    beyond the arm's own, which forward_dynamics handles for the general case)."""
    if any(arm.gravity) or any(arm.load_force) or arm.load_torque:
        return forward_dynamics(arm, th, om, T)[0]
    C = arm.mass_coeffs
    d = th[:, None] - th[None, :]
    Q = T.copy()
    Q[:-1] -= T[1:]
    h = (C * np.sin(d)) @ (om * om)
    return np.linalg.solve(C * np.cos(d), Q - h)


class _Budget(Exception):
    pass


def _integrate_piecewise(rhs, t, y0, knots, rtol, atol, label, budget=None):
    """States (N, 2n) at times t, integrating piece by piece between ``knots``.

    ``budget``: a one-element list, the right-hand-side evaluations left (shared by the
    controllers); when it runs out the integration stops with a ConvergenceError."""
    edges = np.concatenate([[t[0]], knots, [t[-1]]])
    Y = np.empty((t.size, y0.size))
    y = y0
    where = [t[0]]

    def counted(tt, yy):
        if budget is not None:
            budget[0] -= 1
            if budget[0] < 0:
                raise _Budget
        where[0] = tt
        return rhs(tt, yy)

    for a, b in zip(edges[:-1], edges[1:]):
        try:
            sol = solve_ivp(counted, (a, b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        except _Budget:
            raise ConvergenceError(f"playback ({label}) stopped at t = {where[0]:.4g} s of {t[-1]:.4g} s: "
                                   "the integration budget of the playback is used up (max_evaluations; "
                                   "docs/limits.md)") from None
        if not sol.success:
            raise ConvergenceError(f"playback ({label}) failed at t = {a:.4g} s: {sol.message}")
        sel = (t >= a) & ((t < b) | (b == t[-1]))
        if sel.any():
            Y[sel] = sol.sol(t[sel]).T
        y = sol.y[:, -1]
    return Y


def playback(arm: Arm, t, theta, omega, alpha, torque, *, model_error: ModelError | None = None,
             controllers=CONTROLLERS, omega_n: float | None = None, zeta: float = 1.0,
             path_points=None, web_speed: float = 0.0, rtol: float = 1e-7,
             atol: float = 1e-9, torque_max=None,
             max_evaluations: int = MAX_EVALUATIONS) -> dict[str, PlaybackRun]:
    """Play a planned motion back on the true arm under each controller.

    Parameters
    ----------
    arm : the nominal model the plan was made with.
    t (N,), theta, omega, alpha, torque (N, n) : the plan (s, rad, rad/s,
        rad/s², motor torques as applied).
    model_error : the true arm and noise (default :class:`ModelError`()).
    omega_n, zeta : closed-loop natural frequency (rad/s; default 20 / plan
        duration, at least 20 rad/s) and damping ratio.
    path_points : (M, 2) dense points of the desired path *relative to the web*
        for the contour error (default: the plan's own end-effector points).
    web_speed : v0 along +y for the relative positions (0 for an absolute path).
    torque_max : None, or the |T| limit of each motor (n,) (or one for all): the
        applied torques saturate there.
    max_evaluations : work budget, right-hand-side evaluations over all controllers
        (:data:`MAX_EVALUATIONS`); when used up, a ConvergenceError says how far it got.
    """
    err = model_error or ModelError()
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 4 or np.any(np.diff(t) <= 0):
        raise InputError("t", t.shape, "needs at least 4 strictly increasing times")
    if not controllers:
        raise InputError("controller", controllers, f"needs at least one of {', '.join(CONTROLLERS)}")
    if omega_n is not None and not (np.isfinite(omega_n) and 0 < omega_n <= MAX_OMEGA_N):
        raise InputError("omega_n", omega_n, f"must be a frequency > 0 and <= {MAX_OMEGA_N:g} rad/s (stiffer "
                         "loops need steps shorter than any motor can follow)")
    if not (np.isfinite(zeta) and zeta > 0):
        raise InputError("zeta", zeta, "must be a finite damping ratio > 0")
    for c in controllers:
        if c not in CONTROLLERS:
            raise InputError("controller", c, f"must be one of {', '.join(CONTROLLERS)}")
    plant = true_arm(arm, err)
    n = arm.n
    tmax = None
    if torque_max is not None:
        tmax = np.broadcast_to(np.asarray(torque_max, dtype=float), (n,)).copy() \
            if np.size(torque_max) in (1, n) else None
        if tmax is None or not np.all(np.isfinite(tmax) & (tmax > 0)):
            raise InputError("torque_max", torque_max, f"needs 1 or {n} finite bounds > 0")
    # one spline through the whole plan [θ, ω, α, T]: one evaluation per call
    plan = CubicSpline(t, np.hstack([theta, omega, alpha, torque]), axis=0)
    duration = t[-1] - t[0]
    wn = omega_n if omega_n is not None else max(20.0, 20.0 / duration)
    m_diag = np.diag(mass_matrix(arm, theta[0])[0])
    rng = np.random.default_rng(err.seed)
    if duration / err.noise_dt > MAX_NOISE_INTERVALS:
        raise InputError("noise_dt", err.noise_dt, f"must be >= {duration / MAX_NOISE_INTERVALS:.3g} s: at "
                         f"most {MAX_NOISE_INTERVALS} noise intervals over the {duration:.4g} s plan")
    n_noise = int(np.ceil(duration / err.noise_dt)) + 2
    peak = np.abs(torque).max(axis=0)
    noise = rng.standard_normal((n_noise, n)) * err.noise * peak

    def noise_at(tt):
        return noise[min(int((tt - t[0]) / err.noise_dt), n_noise - 1)]

    p_des = end_effector(arm, theta) - np.outer(t, [0.0, web_speed])
    poly = p_des if path_points is None else np.asarray(path_points, dtype=float)

    def control(kind, tt, th, om):
        q = plan(tt)
        thd, omd, ald, Tp = q[:n], q[n:2 * n], q[2 * n:3 * n], q[3 * n:]
        if kind == "open":
            return Tp
        if kind == "pd":
            e = relative_joint_angles(thd)[0] - relative_joint_angles(th)[0]
            ed = relative_joint_angles(omd)[0] - relative_joint_angles(om)[0]
            return Tp + wn ** 2 * m_diag * e + 2 * zeta * wn * m_diag * ed
        a_ref = ald + 2 * zeta * wn * (omd - om) + wn ** 2 * (thd - th)
        return inverse_dynamics(arm, th, om, a_ref)[0]

    out = {}
    budget = [int(max_evaluations)]
    y0 = np.concatenate([theta[0], omega[0]])
    # the noise jumps at these instants: integrate between them (a smooth
    # right-hand side on each piece, so the step control is not fooled)
    knots = (t[0] + err.noise_dt * np.arange(1, n_noise)) if err.noise > 0 else np.zeros(0)
    knots = knots[knots < t[-1]]
    for kind in controllers:
        def rhs(tt, y, kind=kind):
            th, om = y[:n], y[n:]
            T = control(kind, tt, th, om) + noise_at(tt)
            if tmax is not None:
                T = np.clip(T, -tmax, tmax)
            return np.concatenate([om, _accel(plant, th, om, T)])
        Y = _integrate_piecewise(rhs, t, y0, knots, rtol, atol, kind, budget)
        th, om = Y[:, :n], Y[:, n:]
        applied = np.array([control(kind, tt, a, b) for tt, a, b in zip(t, th, om)])
        sat = None
        if tmax is not None:
            with_noise = applied + np.array([noise_at(tt) for tt in t])
            sat = np.abs(with_noise) >= tmax
            applied = np.clip(applied, -tmax, tmax)
        ee = end_effector(plant, th) - np.outer(t, [0.0, web_speed])
        out[kind] = PlaybackRun(kind, t, th, om, applied, ee,
                                tracking_error=np.hypot(*(ee - p_des).T),
                                path_error=_distance_to_polyline(ee, poly), saturated=sat)
    return out
