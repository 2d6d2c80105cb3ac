"""Starting designs for the synthesis that need no insight (issue #12).

* :func:`planned_guesses` — the Fourier form fitted (:mod:`robopt.fourier_fit`) to
  the exact motor torques of planned motions along the path
  (:func:`robopt.timeopt.ramped_motion` + :func:`robopt.planning.path_torques`):
  several redundancy resolutions (tool or first link held) and timings (ramps
  from and to rest over half or a quarter of the path), the cruise speed chosen
  so the exact torques peak at the motors' bound (or at the thesis guess's
  scale); the held angle is the initial one, or the nearest of a few offsets
  from it with which the planner can follow the whole path.  Paths drawn on the moving web are planned relative to the web.
* :func:`extend_design` / :func:`residual_frequency` — the warm start of order
  K + 1 from the solution of order K: the old terms kept, a new small term per
  motor whose frequency is seeded from the spectrum of the remaining point
  residuals (variable projection on a frequency grid, as in fourier_fit).

Units: the design's (ft, lb·ft, s; frequencies rad/s).
"""

from __future__ import annotations

import numpy as np

from .errors import RobotError
from .fourier_fit import fit_fourier
from .torque import fourier_size

#: timings of the planned starts: ramp distance as a fraction of the path length
RAMPS = (0.5, 0.25)
REDUNDANCIES = ("tool", "first")


#: held-angle offsets (deg) from the initial configuration's, tried in turn when
#: holding the initial angle cannot follow the whole path
HOLD_OFFSETS_DEG = (0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180)


def _planned_torques(arm, path, speed, ramp, redundancy, samples, hold):
    from .planning import path_torques
    from .timeopt import ramped_motion
    m = ramped_motion(arm, path, speed, ramp=ramp, samples=samples, redundancy=redundancy, hold=hold)
    return m.t, path_torques(arm, m)


def planned_motion_torques(arm, path, length, *, ramp_fraction=0.5, redundancy="tool",
                           bound=20.0, samples=161):
    """(t (N,), T (N, n), speed V, held angle offset deg) of a planned motion whose
    exact torques peak near ``bound`` (scalar or (n,), torque unit): two
    evaluations, the speed scaled by sqrt(bound / peak) each time (torques scale
    as V² without gravity, web or load).  The held angle is the initial
    configuration's, or the nearest of ``HOLD_OFFSETS_DEG`` away that follows the path."""
    from .errors import InfeasibleError
    bound = np.broadcast_to(np.asarray(bound, dtype=float), (arm.n,))
    ramp = ramp_fraction * length
    base = arm.theta0[-1] if redundancy == "tool" else arm.theta0[0]
    V = 2.0 * length  # a lap of about a second; faster if a slow lap leaves the workspace (web)
    found = None
    for offset in HOLD_OFFSETS_DEG:
        hold = base + np.radians(offset)
        for k in range(3):
            try:
                found = _planned_torques(arm, path, V * 3.0 ** k, ramp, redundancy, samples, hold)
                V *= 3.0 ** k
                break
            except InfeasibleError:
                continue
        if found is not None:
            break
    if found is None:
        raise ValueError("no planned motion along the path")
    t, T = found
    for _ in range(3):
        ratio = float(np.max(np.abs(T) / bound))
        if not np.isfinite(ratio) or ratio <= 0:
            raise ValueError("no torque along the planned motion")
        try:  # on the web a slower lap may leave the workspace: keep the last that did not
            t, T = _planned_torques(arm, path, V / np.sqrt(ratio), ramp, redundancy, samples, hold)
        except InfeasibleError:
            break
        V = V / np.sqrt(ratio)
    return t, T, V, offset


def planned_guesses(arm, path, length, terms=1, torque_max=None, peak=20.0,
                    ramps=RAMPS, redundancies=REDUNDANCIES):
    """Yield (label, x): Fourier fits of exact planned motions (see module doc).
    Resolutions or timings the planner cannot follow are skipped."""
    if arm.n < 3:
        return
    bound = np.asarray(torque_max, dtype=float) if torque_max is not None else peak
    for ramp in ramps:
        for red in redundancies:
            try:
                t, T, V, off = planned_motion_torques(arm, path, length, ramp_fraction=ramp,
                                                      redundancy=red, bound=bound)
                x = fit_fourier(t, T, terms)
            except (RobotError, ValueError, np.linalg.LinAlgError, FloatingPointError):
                continue
            if np.all(np.isfinite(x)):
                held = f"{red} held" + (f" {off:+d} deg" if off else "")
                yield (f"planned: {held}, ramps {ramp:g} of the path, V {V:.3g}, "
                       f"lap {t[-1]:.3g} s", x)


def residual_frequency(t, residuals, span=None, grid=None) -> float:
    """The frequency (rad/s) of the sinusoid that best fits the point residuals
    (N, 2) at times t (N,): per grid frequency the linear fit a0 + a cos bt + c sin bt
    to both coordinates; the frequency leaving the least squared residual."""
    t = np.asarray(t, dtype=float)
    R = np.asarray(residuals, dtype=float)
    span = float(span if span is not None else (t[-1] - t[0]))
    if grid is None:
        grid = np.linspace(0.5, 6.0, 45) * 2 * np.pi / max(span, 1e-9)
    best = (np.inf, grid[0])
    for b in grid:
        A = np.column_stack([np.ones_like(t), np.cos(b * t), np.sin(b * t)])
        coef, *_ = np.linalg.lstsq(A, R, rcond=None)
        e = float(((A @ coef - R) ** 2).sum())
        if e < best[0]:
            best = (e, b)
    return float(best[1])


def extend_design(x, n, terms, frequencies, amplitude=0.02) -> np.ndarray:
    """The design of order terms + 1: each motor's (a0, (a, b, c)_k) kept and a new
    term (a, b, c) = (ε, b_new, ε) appended, ε = ``amplitude`` × the motor's largest
    existing amplitude (a small but non-zero term, so its frequency has a gradient)."""
    P = np.asarray(x, dtype=float).reshape(n, 1 + 3 * terms)
    f = np.broadcast_to(np.asarray(frequencies, dtype=float), (n,))
    out = np.empty((n, 1 + 3 * (terms + 1)))
    out[:, :P.shape[1]] = P
    for i in range(n):
        amp = np.abs(P[i, 1:]).reshape(terms, 3)[:, [0, 2]].max() if terms else 1.0
        eps = amplitude * max(amp, 1e-3)
        out[i, -3:] = (eps, f[i], eps)
    assert out.size == fourier_size(n, terms + 1)
    return out.ravel()
