"""Integration of the arm's motion under a torque model (thesis §6.1–6.2).

``simulate`` integrates from the arm's initial state with an error-controlled
8th-order Runge–Kutta method (DOP853, compiled; see ``_dop853``) and samples
the motion at requested times.  ``simulate_to_lengths`` samples it instead
where the end effector's path length (relative to the web) reaches given
values — the generated-curve half of the thesis's structural error (SPEC §3
steps iv–vii).  Units are the design's; angles absolute, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _dop853 as _d
from .dynamics import forward_dynamics
from .errors import ConvergenceError, InputError
from .model import Arm
from .torque import FourierTorque, PiecewiseFourierTorque, TabulatedTorque

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
MAX_STEPS = 200_000
MAX_SAMPLES = 1_000_000

_STATUS_TEXT = {
    _d.STATUS_MAX_STEPS: "integration did not finish within {max_steps} steps (the step budget, "
                         "max_steps; docs/limits.md)",
    _d.STATUS_STEP_SMALL: "the step size fell below round-off (the motion is singular or stiff)",
    _d.STATUS_NONFINITE: "the state became non-finite",
    _d.STATUS_SHORT: "the motion ended before the requested path length",
}


@dataclass(frozen=True)
class Simulation:
    """Sampled motion: t (N,), theta/omega/alpha (N, n), torque (N, n) as the
    motors apply it, path_length (N,) of the end effector relative to the web."""

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    torque: np.ndarray
    path_length: np.ndarray
    nfev: int
    nsteps: int


def torque_arrays(model, n: int):
    """(kind, P, brk) for the compiled right-hand side."""
    if isinstance(model, FourierTorque):
        if model.n_motors != n:
            raise InputError("fourier", model.n_motors, f"model must have {n} motors, one per link")
        return 0, np.asarray(model.x, dtype=float).reshape(n, -1), np.zeros(2)
    if isinstance(model, TabulatedTorque):
        if model.n_motors != n:
            raise InputError("torque", model.n_motors, f"table must have {n} columns, one per motor")
        t, v = model._t, model._v
        if model.kind == "cubic":
            c = model._spline.c  # (4, m-1, n)
        else:
            c = np.zeros((4, t.size - 1, n))
            c[2] = np.diff(v, axis=0) / np.diff(t)[:, None]
            c[3] = v[:-1]
        return 1, np.ascontiguousarray(c.reshape(-1, n)), np.ascontiguousarray(t)
    raise InputError("torque model", type(model).__name__,
                     "must be a FourierTorque or TabulatedTorque (a PiecewiseFourierTorque is "
                     "integrated piece by piece)")


def integrator_params(arm: Arm) -> np.ndarray:
    """The arm as the compiled integrator reads it: web speed, gravity, load, mass
    coefficients, lengths and first moments, one flat float array."""
    return np.concatenate([[arm.web_speed, *arm.gravity, *arm.load_force, arm.load_torque],
                           arm.mass_coeffs.ravel(), arm.lengths, arm.first_moments])



def _check_tol(rtol, atol):
    if not (np.isfinite(rtol) and 1e-14 <= rtol <= 1e-2):
        raise InputError("rtol", rtol, "must be in [1e-14, 1e-2]")
    if not (np.isfinite(atol) and 0 < atol <= 1e-2):
        raise InputError("atol", atol, "must be in (0, 1e-2]")


def _run(arm, model, t_end, targets, mode, rtol, atol, max_steps):
    _check_tol(rtol, atol)
    y0 = np.concatenate([arm.theta0, arm.omega0, [0.0]]).astype(float)
    if isinstance(model, PiecewiseFourierTorque):
        return _run_pieces(arm, model, y0, float(t_end), np.asarray(targets, dtype=float), mode,
                           float(rtol), float(atol), int(max_steps))
    kind, P, brk = torque_arrays(model, arm.n)
    return _d.integrate(y0, float(t_end), np.ascontiguousarray(targets, dtype=float), mode,
                        float(rtol), float(atol), int(max_steps), integrator_params(arm), kind, P, brk,
                        _d.A, _d.B, _d.C, _d.E3, _d.E5, _d.D)


def _run_pieces(arm, model, y0, t_end, targets, mode, rtol, atol, max_steps):
    """The kernel's contract for a :class:`PiecewiseFourierTorque`: each piece
    integrated on its own clock from the state the piece before ended in (the
    path length carried on), its samples shifted to the global time."""
    prm = integrator_params(arm)
    dim = y0.size
    out_t = np.full(targets.size, np.nan)
    out_y = np.full((targets.size, dim), np.nan)
    y, nfev, nsteps, status, t_reached = y0, 0, 0, _d.STATUS_OK, 0.0
    starts = model.starts
    for j, piece in enumerate(model.pieces):
        t0 = starts[j]
        last = j == len(model.pieces) - 1
        if t0 >= t_end:
            break
        span = (t_end if last else min(t_end, t0 + model.durations[j])) - t0
        P = np.asarray(piece.x, dtype=float).reshape(arm.n, -1)

        def go(tg, md, y=y, span=span, P=P):
            return _d.integrate_fourier(y, span, np.ascontiguousarray(tg, dtype=float), md, rtol,
                                        atol, max_steps, prm, P)
        todo = np.flatnonzero(np.isnan(out_t))
        if mode == 0:
            mine = todo[targets[todo] - t0 <= span] if not last else todo
            local = np.append(np.maximum(targets[mine] - t0, 0.0), span)
            t_at, Y, status, nf, ns, _ = go(local, 0)
            out_t[mine], out_y[mine] = t_at[:-1] + t0, Y[:-1]
            y_end = Y[-1]
        else:
            t_at, Y, status, nf, ns, tr = go(targets[todo], 1)
            hit = np.isfinite(t_at)
            out_t[todo[hit]], out_y[todo[hit]] = t_at[hit] + t0, Y[hit]
            t_reached = t0 + tr
            if hit.all() or last:
                nfev, nsteps = nfev + nf, nsteps + ns
                break
            # the piece ended before the lengths left: its end state, by time
            _, Ye, status, nf2, ns2, _ = go(np.array([span]), 0)
            nf, ns, y_end = nf + nf2, ns + ns2, Ye[-1]
        nfev, nsteps = nfev + nf, nsteps + ns
        if status != _d.STATUS_OK or not np.all(np.isfinite(y_end)):
            status = status if status != _d.STATUS_OK else _d.STATUS_NONFINITE
            break
        y, t_reached = y_end, t0 + span
    return out_t, out_y, status, nfev, nsteps, t_reached


def _finish(arm, model, t, Y, nfev, nsteps) -> Simulation:
    n = arm.n
    theta, omega = Y[:, :n], Y[:, n:2 * n]
    torque = model(t)
    alpha = forward_dynamics(arm, theta, omega, torque)
    return Simulation(t=t, theta=theta, omega=omega, alpha=alpha, torque=torque,
                      path_length=Y[:, 2 * n], nfev=int(nfev), nsteps=int(nsteps))


def sample_times(t_end: float | None = None, at=None, samples: int = 201) -> np.ndarray:
    """The output times: ``at`` if given (sorted, ≥ 0), else ``samples`` points on [0, t_end]."""
    if at is not None:
        t = np.asarray(at, dtype=float).ravel()
        if t.size == 0 or t.size > MAX_SAMPLES or not np.all(np.isfinite(t)) or np.any(t < 0):
            raise InputError("at", at, f"must be 1 to {MAX_SAMPLES} finite times >= 0")
        if np.any(np.diff(t) < 0):
            raise InputError("at", at, "times must be in increasing order")
        if t[-1] <= 0:
            raise InputError("at", at, "needs a time > 0 (the last time ends the integration)")
        return t
    if t_end is None or not np.isfinite(t_end) or t_end <= 0:
        raise InputError("t_end", t_end, "must be a finite time > 0")
    if not 2 <= samples <= MAX_SAMPLES:
        raise InputError("samples", samples, f"must be in [2, {MAX_SAMPLES}]")
    return np.linspace(0.0, float(t_end), int(samples))


def simulate(arm: Arm, model, t_end: float | None = None, at=None, samples: int = 201,
             rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
             max_steps: int = MAX_STEPS) -> Simulation:
    """Integrate the motion from the arm's initial state under ``model``.

    Samples at ``at`` (times, s) if given, else at ``samples`` equally spaced
    times on [0, t_end].  ``rtol``/``atol`` are the integrator's relative and
    absolute error tolerances (per step, on angles in rad, speeds in rad/s).
    Raises ConvergenceError if the integration fails.
    """
    t = sample_times(t_end, at, samples)
    t_at, Y, status, nfev, nsteps, _ = _run(arm, model, t[-1], t, 0, rtol, atol, max_steps)
    if status != _d.STATUS_OK:
        raise ConvergenceError(f"simulation failed before t = {t[-1]:g} s: "
                               + _STATUS_TEXT[status].format(max_steps=int(max_steps)))
    return _finish(arm, model, t_at, Y, nfev, nsteps)


def simulate_to_lengths(arm: Arm, model, lengths, t_max: float, rtol: float = 1e-8,
                        atol: float = 1e-10, max_steps: int = MAX_STEPS):
    """Sample the motion where the end effector's path length (relative to the
    web) reaches each of ``lengths`` (increasing).  Returns (Simulation, ok):
    ``ok`` is False if the motion did not cover the last length by ``t_max``
    (the unreached samples are then absent)."""
    s = np.asarray(lengths, dtype=float)
    t_at, Y, status, nfev, nsteps, _ = _run(arm, model, t_max, s, 1, rtol, atol, max_steps)
    good = np.isfinite(t_at)
    sim = _finish(arm, model, t_at[good], Y[good], nfev, nsteps)
    return sim, status == _d.STATUS_OK
