"""Interception of a reject on the moving belt 1: the earliest feasible grasp.

Belt 1 runs along ±y on the line x = ``belt.x`` (like the thesis's web); an
item's y grows as ``direction · V · t``.  The work area is ``y_lo <= y <= y_hi``.
A grasp starts at ``t_g`` and lasts ``dwell`` seconds, the end effector moving
with the item (velocity matched, first link held): the item must be inside
the work area (and within reach) from ``t_g`` to ``t_g + dwell``.

The intercept move is a septic joint-space move (:mod:`.moves`) from the
arm's state at ``t0`` to the grasp-start tracking state, of duration
``t_g − t0``.  Feasibility: the move's torque ratio <= 1 (and the dwell's).
Earliest ``t_g``: march the duration up geometrically from the window's
start, then Brent's method on the first sign change of ratio − 1.  When the
arm is at rest and the window opens later than it needs, it waits at rest and
starts just in time (the start ``t0`` is moved to ``t_a − T_min``), so an idle
arm is not charged a slow move.  "Earliest" is with respect to the march grid
(×1.15 in duration): a feasible island narrower than one step could be missed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError
from ..ik import UnreachableError
from .moves import (FINE, LIMIT, SEARCH, ArmModel, JointState, Move, dwell_ratio, fine_root,
                    hold_toward, min_time_move, tracking_state)

#: Growth of the trial duration per march step.
MARCH = 1.15
#: Shortest trial duration, s.
T_FLOOR = 0.01
#: The march starts at this fraction of the rest-to-rest minimum time (a move
#: with boundary velocities can be faster than rest-to-rest, rarely by this much).
START_FRACTION = 0.4


@dataclass(frozen=True)
class Belt:
    """Belt 1's line x = ``x``, direction +1 (+y) or −1 (−y), work area y in [y_lo, y_hi]."""

    x: float
    direction: int
    y_lo: float
    y_hi: float

    def point(self, y: float) -> np.ndarray:
        return np.array([self.x, y])

    def velocity(self, speed: float) -> np.ndarray:
        return np.array([0.0, self.direction * speed])

    @property
    def upstream(self) -> float:
        return self.y_lo if self.direction > 0 else self.y_hi

    @property
    def downstream(self) -> float:
        return self.y_hi if self.direction > 0 else self.y_lo

    def window(self, y_now: float, t_now: float, speed: float, dwell: float):
        """(t_a, t_b): grasp-start times with the item inside the area for the whole dwell."""
        inside = lambda y: self.y_lo - 1e-12 <= y <= self.y_hi + 1e-12  # noqa: E731
        if speed <= 0:
            return (t_now, math.inf) if inside(y_now) else (math.inf, -math.inf)
        ds_in = (self.upstream - y_now) * self.direction   # along-belt distance to entry
        ds_out = (self.downstream - y_now) * self.direction
        t_a = t_now + max(ds_in, 0.0) / speed
        t_b = t_now + ds_out / speed - dwell
        return t_a, t_b


@dataclass(frozen=True, eq=False)
class Intercept:
    """Outcome of :func:`earliest_intercept`.

    ``feasible``; ``reason`` (why not: "window closed", "unreachable", "dwell torque");
    ``t_start`` (the move starts; >= t0), ``t_grasp``, ``move`` (Move or None),
    ``grasp_y`` (item y at t_grasp), ``held`` (link-0 angle during the dwell),
    ``grasp`` (JointState at t_grasp), ``evaluations`` (ratio evaluations).
    """

    feasible: bool
    reason: str = ""
    t_start: float = math.nan
    t_grasp: float = math.nan
    move: Move | None = None
    grasp_y: float = math.nan
    held: float = math.nan
    grasp: JointState | None = None
    evaluations: int = 0


def grasp_state(model: ArmModel, belt: Belt, y: float, speed: float, elbow: int):
    """(JointState, held angle) of the end effector on the item at y, moving with it."""
    p = belt.point(y)
    held = hold_toward(p)
    return tracking_state(model.arm, p, belt.velocity(speed), held, elbow), held


def earliest_intercept(model: ArmModel, start: JointState, t0: float, belt: Belt, y0: float,
                       speed: float, dwell: float, elbow: int = 1,
                       t_horizon: float = 30.0, dwell_model: ArmModel | None = None) -> Intercept:
    """Earliest feasible grasp of an item at ``y0`` at time ``t0`` moving at ``speed``.

    Parameters
    ----------
    model : arm (with payload if it carries one on the way) and torque bounds.
    start : the arm's joint state at ``t0`` (the arm becomes free then).
    belt : belt-1 geometry; ``speed`` >= 0 is held constant until the grasp ends.
    dwell : grasp dwell, s (velocity-matched tracking).
    t_horizon : with the belt stopped, how long after ``t0`` to search.
    dwell_model : model used for the dwell's torques (with the payload); default ``model``.

    Returns
    -------
    Intercept; ``feasible=False`` with a reason when no grasp fits the window.
    """
    t_a, t_b = belt.window(y0, t0, speed, dwell)
    if not t_a <= t_b:
        return Intercept(False, "window closed")
    t_b = min(t_b, t0 + t_horizon)
    y_at = lambda t: y0 + belt.direction * speed * (t - t0)  # noqa: E731
    evals = 0

    def state(t):
        try:
            return grasp_state(model, belt, y_at(t), speed, elbow)
        except UnreachableError:
            return None, None

    def f(t, origin, s0, samples=SEARCH):
        nonlocal evals
        evals += 1
        g, _ = state(t)
        if g is None:
            return 1.0  # unreachable counts as infeasible
        return model.ratio(s0, g, t - origin, samples) - LIMIT

    origin, s0 = t0, start
    if start.at_rest and t_a - t0 > T_FLOOR:
        g, _ = state(t_a)
        if g is not None:
            try:
                T_need = min_time_move(model, start, g).T
                origin = max(t0, t_a - T_need)
            except InfeasibleError:
                pass
    # march the duration up from the window start (or from a fraction of the
    # rest-to-rest minimum time, a lower estimate of the travel time)
    t_first = max(t_a, origin + T_FLOOR)
    g_first, _ = state(t_first)
    if g_first is not None:
        rest = JointState.rest(s0.q)
        T_est = math.sqrt(model.ratio(rest, JointState.rest(g_first.q), 1.0, SEARCH) / LIMIT)
        t_first = max(t_first, origin + START_FRACTION * T_est)
    t_prev, t = None, t_first
    found = None
    while True:
        t = min(t, t_b)
        if t > origin and f(t, origin, s0) <= 0:
            found = t
            break
        if t >= t_b:
            break
        t_prev = t
        t = origin + (t - origin) * MARCH
    if found is None:
        any_reach = any(state(tt)[0] is not None for tt in np.linspace(t_a, t_b, 5)) \
            if math.isfinite(t_b) else True
        return Intercept(False, "window closed" if any_reach else "unreachable",
                         evaluations=evals)
    if t_prev is None and found > t_a and found > origin + T_FLOOR:
        # feasible at the first trial: walk down to the sign change
        t_prev = found
        while t_prev > max(t_a, origin + T_FLOOR):
            t_prev = max(t_a, origin + (t_prev - origin) / MARCH, origin + T_FLOOR)
            if f(t_prev, origin, s0) > 0:
                break
            found = t_prev
        else:
            t_prev = None
    if t_prev is not None and found > t_a and state(t_prev)[0] is not None:
        found = fine_root(lambda tt: f(tt, origin, s0), t_prev, found)
    # the committed move must hold on the fine grid: refine on it
    h = lambda tt: f(tt, origin, s0, FINE)  # noqa: E731
    if h(found) > 0:
        lo, hi = found, found
        for _ in range(400):
            hi = origin + (hi - origin) * 1.0002
            if hi > t_b:
                return Intercept(False, "window closed", evaluations=evals)
            if h(hi) <= 0:
                break
        else:
            return Intercept(False, "window closed", evaluations=evals)
        found = fine_root(h, lo, hi)
    g, held = state(found)
    try:
        r = dwell_ratio(dwell_model or model, belt.point(y_at(found)), belt.velocity(speed), dwell, held, elbow)
    except UnreachableError:
        return Intercept(False, "unreachable", evaluations=evals)
    if r > LIMIT:
        return Intercept(False, "dwell torque", evaluations=evals)
    return Intercept(True, "", origin, found, Move(s0, g, found - origin), y_at(found), held, g,
                     evals)


__all__ = ["Belt", "Intercept", "grasp_state", "earliest_intercept", "MARCH"]
