"""The launch: on the moving web, from rest, bring the tool to rest on the fabric
first (issue #12).

An arm at rest under a fabric moving at V starts, relative to the fabric, at
the speed V against the web's motion.  When the path's first direction is off
that, no smooth torque model avoids a hook: the tool runs backwards while the
motors turn it round, and every later point lags by the hook's length, since
the structural error samples the generated path by its length (measured: a
4-tooth zig-zag at 1 ft/s whose first side runs 162 deg off it, F 0.20 ft^2 at
best with one model, 0.34 in strokes).  The strokes (``robopt.synthesis_strokes``)
each begin at rest on the fabric, the first one too after a launch: on the
moving web from rest they always begin with one.

The launch is a short first piece of the motion: constant motor torques for
``tau`` seconds that take the arm from rest to the joint rates at which the
tool moves with the fabric (relative speed zero: J(θ) ω = (0, V), without
self-motion: the least-norm rates, the state every stroke ends in).  Relative to the fabric the tool then has moved back by
about V tau / 2, the hook's depth, which ``tau`` = 2 depth / V keeps to a small
share of a segment; with torque bounds tau grows until the torques are inside
them.  The rest of the path is synthesised in strokes from the launch's end state
(:func:`robopt.synthesis_strokes.synthesize_strokes`), and the whole —
launch, then the rest — is one :class:`robopt.torque.PiecewiseFourierTorque`,
re-simulated from rest on the user's points.

Units: the design's (ft, s, lb·ft in the thesis); angles absolute, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .dynamics import inverse_dynamics
from .errors import RobotError
from .kinematics import end_effector, jacobian
from .simulate import simulate
from .torque import FourierTorque

#: the hook's depth relative to the fabric, V tau / 2, at most this share of the user's
#: segment length (measured on the 4-tooth web zig-zag at 1 ft/s: 0.05 F 3.5e-4 ft^2, 0.1
#: 1.7e-3, 0.2 5.8e-3; docs/decisions.md) ...
LAUNCH_DEPTH = 0.05
#: ... and at most so deep that the lag it leaves on the points before the first corner
#: costs this share of the structural error aimed at (launch_depth)
LAUNCH_SHARE = 0.25
#: the launch's torques stay this share inside the motors' bounds
LAUNCH_MARGIN = 0.02
#: the rates at the launch's end are met to this (relative, of the rates' size)
LAUNCH_TOL = 1e-6


@dataclass(frozen=True)
class Launch:
    """A launch (module docstring): ``tau`` s of the constant ``torque`` (n,), from
    rest in the arm's initial configuration; ``arm`` the design in the state it
    ends in (angles and rates); ``length`` the path length it draws relative to the
    fabric; ``point`` where it leaves the tool relative to the fabric at t = tau."""

    tau: float
    torque: np.ndarray
    arm: object
    length: float
    point: np.ndarray

    def model(self) -> FourierTorque:
        """The launch as a one-term Fourier model with no amplitude: T(t) = a0."""
        return constant_torque(self.torque)


def constant_torque(T) -> FourierTorque:
    """Constant motor torques ``T`` (n,) as a K = 1 Fourier model: a0 = T, a = c = 0, b = 1."""
    T = np.asarray(T, dtype=float)
    x = np.column_stack([T, np.zeros_like(T), np.ones_like(T), np.zeros_like(T)])
    return FourierTorque(tuple(x.ravel()), T.size)


def _end(arm, T, tau):
    """(θ, ω, path length relative to the fabric) at ``tau`` under constant torques ``T``."""
    sim = simulate(arm, constant_torque(T), at=[tau], rtol=1e-10, atol=1e-12)
    return sim.theta[-1], sim.omega[-1], float(sim.path_length[-1])


def fabric_rates(arm, theta):
    """The joint rates (n,) (absolute, rad/s) at which the tool moves with the fabric,
    (0, V), without self-motion (least-norm: the state every stroke ends in,
    ``robopt.synthesis.SynthesisProblem.self_motion_speed``)."""
    J = jacobian(arm, np.asarray(theta, dtype=float))[0]
    return np.linalg.pinv(J) @ np.array([0.0, arm.web_speed])


def _solve(arm, tau):
    """Constant torques that reach the fabric's rates at ``tau``, or None."""
    th0 = np.asarray(arm.theta0, dtype=float)
    w0 = fabric_rates(arm, th0)
    T0 = inverse_dynamics(arm, th0, np.zeros(arm.n), w0 / tau)[0]
    scale = max(float(np.abs(T0).max()), 1e-12)

    def res(z):
        th, om, _ = _end(arm, z * scale, tau)
        return (om - fabric_rates(arm, th)) / max(np.abs(w0).max(), 1e-12)
    try:
        sol = least_squares(res, T0 / scale, method="lm", xtol=1e-12, ftol=1e-12, max_nfev=50)
    except (RobotError, ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(sol.x)) or np.abs(sol.fun).max() > LAUNCH_TOL:
        return None
    return sol.x * scale


def launch_depth(segment: float, corners, order_tol: float) -> float:
    """The launch's hook depth d (length units) on a path of user segments ``segment``
    long with its first corner at ``corners[0]`` (arc length; none: the whole path) and
    the structural error aimed at ``order_tol`` (length²).  The launch leaves the tool
    d behind the start having drawn d, a lag of 2 d that, sampled by path length, stays
    on the points up to the first corner, where cutting it recovers the lag: n (2 d)²
    for n points there.  d keeps that within ``LAUNCH_SHARE`` of ``order_tol``, and at
    most ``LAUNCH_DEPTH`` segments (measured: on the 4-tooth web zig-zag F settled at
    4.1e-4 ft² with d = 0.05 segments, n = 2.5: the lag's 4.0e-4)."""
    first = float(corners[0]) if len(corners) else float("inf")
    n = min(first, 1e6 * segment) / segment + 1.0
    return float(min(LAUNCH_DEPTH * segment, 0.5 * np.sqrt(LAUNCH_SHARE * order_tol / n)))


def launch_motion(arm, depth: float, torque_max=None, theta_min=None, theta_max=None) -> Launch | None:
    """The launch of ``arm`` (at rest, on the path's start) under its fabric, with a
    hook ``depth`` deep (length units), inside the torque and angle bounds if given;
    None if none is found (a singular start, angles out of bounds)."""
    V = abs(arm.web_speed)
    if V == 0 or depth <= 0 or np.any(np.asarray(arm.omega0) != 0):
        return None
    tau = 2.0 * depth / V
    T = None
    for _ in range(4):
        T = _solve(arm, tau)
        if T is None:
            return None
        if torque_max is None:
            break
        over = float(np.max(np.abs(T) / ((1.0 - LAUNCH_MARGIN) * np.asarray(torque_max, dtype=float))))
        if over <= 1.0:
            break
        tau *= over * 1.05  # at rest the torques go as 1 / tau
    else:
        return None
    th, om, length = _end(arm, T, tau)
    if theta_min is not None and np.any(th < theta_min) or theta_max is not None and np.any(th > theta_max):
        return None
    point = end_effector(arm, th)[0] - np.array([0.0, arm.web_speed * tau])
    end_arm = arm.with_(theta0=tuple(float(v) for v in th), omega0=tuple(float(v) for v in om))
    return Launch(tau=float(tau), torque=np.asarray(T, dtype=float), arm=end_arm, length=length,
                  point=point)


def rest_of_path(path, table, launched: Launch):
    """The path after the launch's length, on the clock that starts at the launch's end
    (on the fabric: moved by the distance it travelled, V tau), as a
    :class:`robopt.paths.PathPiece`; the launch leaves the tool off its start, which
    the strokes' starts allow for (``robopt.synthesis_strokes``)."""
    from .paths import PathPiece
    u = float(table.u_of_s(np.array([launched.length]))[0])
    return PathPiece(path, u, 1.0, offset=(0.0, launched.arm.web_speed * launched.tau))


def launch_result(setup, launched: Launch, sub, t_max: float):
    """The whole motion — the launch, then ``sub`` (the rest's synthesis result in
    strokes, :func:`robopt.synthesis_strokes.synthesize_strokes`) — as one
    :class:`robopt.synthesis.SynthesisResult` on the user's points of ``setup``,
    re-simulated from rest (:func:`robopt.synthesis_strokes.piecewise_result`); ``pieces``
    the launch and the rest's models, ``strokes`` a record for each."""
    from .synthesis_strokes import piecewise_result
    from .torque import PiecewiseFourierTorque
    after = PiecewiseFourierTorque.from_dict(sub.pieces, setup.arm.n)
    records = [dict(rec, stroke=rec["stroke"] + 1, s_start=rec["s_start"] + launched.length,
                    s_end=rec["s_end"] + launched.length) for rec in sub.strokes]
    start = setup.kw["desired"][0]
    records.insert(0, {"stroke": 0, "launch": True, "s_start": 0.0, "s_end": launched.length,
                       "terms": 1, "error": float(np.sum((launched.point - start) ** 2)),
                       "end_speed": 0.0, "duration": launched.tau, "seconds": 0.0, "starts": 0,
                       "violations": {}})
    model = PiecewiseFourierTorque((launched.model(),) + after.pieces, (launched.tau,) + after.durations)
    pieces = model.to_dict()
    pieces[0]["launch"] = True
    return piecewise_result(setup, model, t_max, sub.violations, ok=sub.reached,
                            seconds=float(sub.seconds), nfev=int(sub.nfev),
                            initial_error=float(sub.initial_error), starts=list(sub.starts),
                            terms=int(sub.terms), pieces=pieces, strokes=records)
