"""Optimised redundancy at constant speed on the moving web.

A seam drawn on fabric moving at v0 along +y, traced at constant speed V
*relative to the fabric* (ṡ = V, s the arc length on the fabric), puts the tip
at ``q(s) = p(s) + (0, c s)`` in the robot's frame with ``c = v0 / V``.  For a
fixed V that is a fixed curve in the robot's frame, still traversed with ṡ = V,
so (no gravity or loads, as everywhere in :mod:`robopt.redundancy`) the motor
torques are exactly ``T(s) = V² τ(s)`` with τ the inverse dynamics of θ(s),
θ'(s), θ''(s) along q — but q depends on V.  The top speed is the largest V
with ``V ≤ g(V)``, g(V) the optimised V* along ``q`` for ``c = v0/V``:

1. fixed-point iteration ``V ← g(V)`` from the web-at-rest V*, each step the
   full :func:`~robopt.redundancy.optimise_redundancy` on the sheared curve,
   warm-started from the previous step's held angle (it converges fast: g
   varies with V only through the shear c);
2. the last held angle kept fixed, the exact V at which the verified peak
   ratio ``V² max|τ|/Tmax`` on the curve of *that* V equals 1 (Brent on the
   exact fine check of :func:`~robopt.redundancy.check.exact_check`), so the
   returned motion is the one checked: its tip is on the moving seam at every
   instant and its torques are within the bounds on the fine grid;
3. the speed window: with that held angle, the slowest speed that still passes
   the same check (the fabric carries the seam out of reach or into a
   singular pose at low speed).  It is the window *of that tool-angle
   schedule*: another schedule may reach lower speeds (said in the limits).

Units: design units (ft or m, s; torques lb·ft or N·m); V and v0 in length/s;
s is the arc length relative to the web; angles ABSOLUTE, radians.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from ..errors import ConvergenceError, InfeasibleError, InputError
from ..paths import ArcLengthTable
from ..planning import path_table
from .check import exact_check, unloaded_arm

#: relative change of V between fixed-point steps that ends the iteration
FIXED_POINT_TOL = 1e-4
#: at most this many re-optimisations on the sheared curve
MAX_STEPS = 6
#: the window's low end is searched down to V* / this
WINDOW_SPAN = 50.0


class ShearedTable(ArcLengthTable):
    """The web seam as the robot's frame sees it at constant speed V relative to the web:
    ``q(s) = p(s) + (0, c s)``, ``c = v0 / V`` (q' = p' + (0, c), q'' = p'').

    ``s`` stays the arc length *on the fabric* (``total`` is the seam's length); the curve
    is not closed in the robot's frame even when the seam is.  Only what the redundancy
    solvers use is provided: ``total``, ``path``, ``point_at_s``, ``frame_at_s``.
    """

    def __init__(self, base: ArcLengthTable, shear: float):  # noqa: D107 - no super(): a view
        self.base = base
        self.shear = float(shear)
        self.path = base.path
        self.total = base.total

    def __getattr__(self, name):  # anything else: the seam's own table
        if name == "base":
            raise AttributeError(name)
        return getattr(self.base, name)

    def point_at_s(self, s):
        s = np.asarray(s, dtype=float)
        p = self.base.point_at_s(s).copy()
        p[:, 1] += self.shear * np.atleast_1d(s)
        return p

    def frame_at_s(self, s, *, side="right"):
        s = np.asarray(s, dtype=float)
        p, p1, p2 = self.base.frame_at_s(s, side=side)
        p, p1 = p.copy(), p1.copy()
        p[:, 1] += self.shear * np.atleast_1d(s)
        p1[:, 1] += self.shear
        return p, p1, p2

    def tangent_at_s(self, s, *, side="right"):
        return self.frame_at_s(s, side=side)[1]

    def second_at_s(self, s, *, side="right"):
        return self.frame_at_s(s, side=side)[2]


def tb_of(result):
    return np.asarray(result.torque_max, dtype=float)


def _held_guess(result):
    """The result's held angle as a start for the next step (a callable s -> (N, m))."""
    ha = result.held_angle

    def g(s):
        return ha(s)[0]
    g.turns = np.asarray(result.turns, dtype=float)
    g.label = "previous web-speed step"
    return g


def _ratio(arm, free_arm, table, result, tb, V, v0, check_samples):
    """V² · (verified max |τ|/Tmax) on the curve of speed V with ``result``'s held angle,
    and the check's output; inf when the curve leaves the reach."""
    sheared = ShearedTable(table, v0 / V)
    try:
        got = exact_check(arm, free_arm, sheared, result.held_angle, list(result.held),
                          result.pair, result.elbow, tb, check_samples)
    except InfeasibleError:
        return math.inf, None, sheared
    if not np.isfinite(got[0]):
        return math.inf, None, sheared
    return V * V * got[0], got, sheared


def optimise_redundancy_web(arm, path, torque_max=None, *, web_speed: float, optimise,
                            check_samples=None, window: bool = True):
    """Optimised redundancy on a web seam at web speed ``web_speed`` (length/s along +y).

    ``optimise(table, **kw)`` runs :func:`~robopt.redundancy.optimise_redundancy` with the
    caller's options on an arc-length table (the CLI passes its flags through it), ``kw``
    overriding them: the steps on the sheared curve start from the previous held angle only
    (``guesses``, no ``offsets``/``parks``, the same ``elbow``; all the starts again if that
    fails) and skip the fixed-hold comparison (``compare=False``).  Returns a
    :class:`~robopt.redundancy.RedundancyResult` whose motion is on the moving seam
    (``web_speed`` set, ``points`` in the robot's frame at t = s / V*), with ``window`` and
    ``window_limits`` when ``window``.
    """
    from .defaults import CHECK_SAMPLES
    t0 = time.perf_counter()
    v0 = float(web_speed)
    if not (math.isfinite(v0) and v0 >= 0):
        raise InputError("web_speed", web_speed, "must be a finite speed >= 0", "redundancy")
    table = path_table(path)
    check_samples = CHECK_SAMPLES if check_samples is None else int(check_samples)
    r = optimise(table)
    if v0 == 0.0:
        return r
    try:  # the comparison: the tool held at its initial angle, on the moving web
        from ..planning import max_speed
        fixed = float(max_speed(arm, table, torque_max=tb_of(r), redundancy=r.redundancy).v_max)
    except Exception:  # noqa: BLE001 - informative only (e.g. an empty window)
        fixed = None
    tb = np.asarray(r.torque_max, dtype=float)
    free_arm = unloaded_arm(arm)
    steps = []
    tried = list(r.guesses)
    V = r.v_max
    for _ in range(MAX_STEPS):
        sheared = ShearedTable(table, v0 / V)
        try:
            try:
                r = optimise(sheared, guesses=[_held_guess(r)], offsets=(), parks=(),
                             elbow=r.elbow, compare=False)
            except ConvergenceError:
                r = optimise(sheared, compare=False)
        except ConvergenceError as exc:
            raise InfeasibleError(f"optimised redundancy on the web at {v0:g} length/s: no "
                                  f"reachable motion at V = {V:.6g} ({exc})") from exc
        steps.append({"v_assumed": V, "v_max": r.v_max})
        tried += [{**g, "label": f"{g['label']} (web step {len(steps)})"} for g in r.guesses]
        done = abs(r.v_max - V) <= FIXED_POINT_TOL * V
        V = r.v_max
        if done:
            break
    # the exact top speed with this held angle: V² z(V) = 1 on the curve of that V
    def f(v):  # > 0: the check fails at speed v (inf: out of reach)
        return _ratio(arm, free_arm, table, r, tb, v, v0, check_samples)[0] - 1.0

    lo, hi = V * 0.98, V * 1.02
    flo, fhi = f(lo), f(hi)
    k = 0
    while not (flo <= 0 < fhi) and k < 40:
        if flo > 0:
            hi, fhi = lo, flo
            lo = lo * 0.9
            flo = f(lo)
        else:
            lo, flo = hi, fhi
            hi = hi * 1.1
            fhi = f(hi)
        k += 1
    if not (flo <= 0 < fhi):
        raise InfeasibleError(f"optimised redundancy on the web at {v0:g} length/s: no speed "
                              f"passes the exact check near V = {V:.6g}")
    if math.isfinite(fhi):
        Vs = brentq(f, lo, hi, xtol=1e-12 * V, rtol=1e-12)
    else:  # the high side leaves the reach: bisect to the feasible edge
        Vs = _edge(f, lo, hi, 60)[0]
    if f(Vs) > 0:  # Brent's root may sit a rounding above: step to the feasible side
        Vs = lo if f(lo) <= 0 and Vs - lo < 1e-9 * V else Vs * (1 - 1e-12)
    ratio, got, sheared = _ratio(arm, free_arm, table, r, tb, Vs, v0, check_samples)
    zmax, where, th, d1, d2, tau = got
    s = np.linspace(0.0, table.total, check_samples)
    T = Vs * Vs * tau
    sin_rel = np.abs(np.sin(th[:, r.pair[1]] - th[:, r.pair[0]]))
    win, limits = None, {}
    if window:
        win, limits = _window(arm, free_arm, table, r, tb, v0, Vs, check_samples, where, f)
    return replace(
        r, v_max=Vs, lap_time=table.total / Vs, s=s, points=sheared.point_at_s(s), theta=th,
        dtheta=d1, ddtheta=d2, torque=T, limiting_motor=where[1],
        limiting_name=f"T{where[1] + 1}{where[1] + 2}", limiting_s=where[0],
        limiting_point=table.point_at_s(np.array([where[0]]))[0],
        peak_torque=np.abs(T).max(axis=0), peak_ratio=float(np.max(np.abs(T) / tb)),
        min_sin=float(sin_rel.min()), fixed_v_max=fixed, web_speed=v0, window=win,
        window_limits=limits, web_steps=steps, guesses=tried,
        seconds=time.perf_counter() - t0, _table=sheared)


def _edge(f, ok, bad, steps):
    """Bisect between a speed ``ok`` that passes (f <= 0) and one ``bad`` that fails:
    (the passing end, the failing end) after ``steps`` halvings."""
    for _ in range(steps):
        m = 0.5 * (ok + bad)
        ok, bad = (m, bad) if f(m) <= 0 else (ok, m)
    return ok, bad


def _window(arm, free_arm, table, r, tb, v0, Vs, check_samples, where, f):
    """[V_lo, V*] for the held angle of ``r``: the slowest speed passing the exact check
    (``f`` as in :func:`optimise_redundancy_web`)."""
    note = ("with the optimised tool-angle schedule of V* held fixed (another schedule may "
            "allow slower speeds)")
    high = {"kind": "torque", "speed": Vs, "motor": f"T{where[1] + 1}{where[1] + 2}",
            "s": float(where[0]),
            "detail": f"torque bound of T{where[1] + 1}{where[1] + 2} at s = {where[0]:.6g}"}
    grid = Vs * np.geomspace(1.0, 1.0 / WINDOW_SPAN, 41)[1:]
    prev = Vs
    for v in grid:
        if f(v) > 0:
            b, a = _edge(f, prev, v, 50)  # b passes, a fails
            ratio, got, _ = _ratio(arm, free_arm, table, r, tb, a, v0, check_samples)
            low = {"kind": "reach" if got is None else "torque", "speed": float(b)}
            if got is None:
                low["detail"] = f"the fabric carries the seam out of the arm's reach below {b:.6g}"
            else:
                name = f"T{got[1][1] + 1}{got[1][1] + 2}"
                low.update(motor=name, s=float(got[1][0]))
                low["detail"] = (f"torque bound of {name} at s = {got[1][0]:.6g} below {b:.6g} "
                                 "(the slower the tip, the further the fabric carries the seam)")
            low["detail"] += f", {note}"
            return [float(b), float(Vs)], {"low": low, "high": high}
        prev = v
    low = {"kind": "none", "speed": float(prev),
           "detail": f"feasible down to {prev:.6g} (searched to V*/{WINDOW_SPAN:g}), {note}"}
    return [float(prev), float(Vs)], {"low": low, "high": high}


__all__ = ["ShearedTable", "optimise_redundancy_web"]
