"""Exact path planning: inverse kinematics along a path, timing, torques, top speed.

The modern replacement of the thesis's torque-model synthesis (SPEC §3, last
paragraph): the desired path ``p(s)`` is inverted kinematically sample by
sample, timed at constant speed, and the motor torques follow from inverse
dynamics.  With no gravity, no web motion and no load the torques scale
exactly as V², so the fastest admissible speed is a closed form.

Conventions
-----------
* Angles are **absolute** (each link's angle from +x), rad; relative joint
  angles are ``φ_i = θ_i − θ_{i−1}`` (``φ_0 = θ_0``), as the motors see them.
* Lengths, speeds and torques are in the design file's units (``Arm.units``):
  ft, ft/s, lb·ft for the thesis.  Nothing is converted.
* ``s`` is arc length along the desired path (length unit); primes are
  derivatives with respect to ``s``, dots with respect to time.
* The arm is redundant (n links, 2 task coordinates): n − 2 absolute angles
  are held constant and the remaining pair is solved in closed form.
  ``redundancy="first"`` holds links 0..n−3 (default: their initial angles
  ``arm.theta0``), ``redundancy="tool"`` holds links 2..n−1 (the tool
  orientation; default: their initial angles).
* Timing law: ``s(t) = V t`` relative to the web.  If the path's frame is
  ``"web"`` the absolute target is ``p(s) + (0, v0 t)`` with
  ``v0 = arm.web_speed`` (along +y), so the absolute velocity is
  ``V p'(s) + (0, v0)`` and the acceleration ``V² p''(s)``.

Public API
----------
:func:`path_ik`, :class:`PathIK`, :func:`timed_motion`, :class:`Motion`,
:func:`path_torques`, :func:`max_speed`, :class:`MaxSpeed`,
:func:`closed_form_applies`, :func:`actuator_sizing`, :class:`Motor`,
:func:`check_motors`, :func:`motor_names`, :class:`SingularPathError`.

Errors: an unreachable sample raises :class:`~robopt.errors.InfeasibleError`
naming s and the point; an interior singular sample (|sin φ_pair| <
``singular_sin``) raises :class:`SingularPathError` (an InfeasibleError).
Singular *end* samples are allowed; their rates use the pseudo-inverse
(least-squares) solution, an approximation at that one sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .dynamics import inverse_dynamics, newton_euler
from .errors import InfeasibleError, InputError
from .ik import pair_angles, pair_rates
from .model import Arm, motor_names  # noqa: F401 - motor_names: public here too
from .paths import ArcLengthTable, Path

#: |sin(relative angle of the solved pair)| below this is a singularity.
SINGULAR_SIN = 1e-3
#: Default number of samples along the path.
DEFAULT_SAMPLES = 1001
#: Relative tolerance of the bisection on V.
BISECT_RTOL = 1e-10

REDUNDANCY = ("first", "tool")


class SingularPathError(InfeasibleError):
    """The path drives the solved two-link pair through a stretched/folded pose."""


class UnreachablePathError(InfeasibleError):
    """A path sample lies out of the solved pair's reach for the held angles.  The advice
    (:func:`hold_advice`: a held angle that works) is appended when the message is first
    read, not when the error is raised: search loops raise and discard many of these."""

    def __init__(self, message, arm=None, points=None, redundancy="tool"):
        super().__init__(message)
        self._advice_of = (arm, points, redundancy)
        self._text = None

    def __str__(self):
        if self._text is None:
            arm, points, red = self._advice_of
            self._text = self.args[0] + (hold_advice(arm, points, red) if arm is not None else "")
        return self._text

    def __reduce__(self):  # pickled (worker processes) with its full message
        return (InfeasibleError, (str(self),))


def _fmt(x) -> str:
    return f"{float(x):.6g}"


def path_table(path, samples=2001) -> ArcLengthTable:
    """The path's arc-length table (an :class:`ArcLengthTable` is returned as is)."""
    if isinstance(path, ArcLengthTable):
        return path
    if isinstance(path, Path):
        return ArcLengthTable(path, samples=samples)
    raise InputError("path", type(path).__name__, "must be a robopt.paths Path or ArcLengthTable",
                     "planning")


def _samples(samples) -> int:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not (
            2 <= samples <= 1_000_000):
        raise InputError("samples", samples, "must be an integer from 2 to 1000000", "planning")
    return int(samples)


def _free_pair(n: int, redundancy: str) -> tuple[int, int]:
    if redundancy not in REDUNDANCY:
        raise InputError("redundancy", redundancy, "must be 'first' or 'tool'", "planning")
    return (n - 2, n - 1) if redundancy == "first" else (0, 1)


def _held(arm: Arm, redundancy: str, hold) -> np.ndarray:
    """(n − 2,) held absolute angles, rad."""
    n = arm.n
    idx = list(range(n - 2)) if redundancy == "first" else list(range(2, n))
    if hold is None:
        return np.asarray(arm.theta0, dtype=float)[idx]
    h = np.atleast_1d(np.asarray(hold, dtype=float))
    if h.size == 1:
        h = np.full(n - 2, float(h[0]))
    if h.shape != (n - 2,) or not np.all(np.isfinite(h)):
        raise InputError("hold", hold, f"must be one or {n - 2} finite angles (rad)", "planning")
    return h


@dataclass(frozen=True, eq=False)
class PathIK:
    """Inverse kinematics along sampled points.

    Attributes
    ----------
    s : (N,) arc length of each sample, length unit.
    points : (N, 2) end-effector targets (absolute frame), length unit.
    theta : (N, n) absolute angles, rad, continuous (unwrapped) along the path.
    dtheta, ddtheta : (N, n) dθ/ds (rad/length) and d²θ/ds² (rad/length²) for
        :func:`path_ik`; for :func:`timed_motion` these are ω and α instead.
    free : (2,) indices of the solved links; the others are held.
    elbow : +1 or −1, the branch used (sign of sin of the pair's relative angle).
    redundancy : "first" or "tool".
    hold : (n − 2,) held absolute angles, rad.
    min_sin : smallest |sin(relative angle of the pair)| along the samples.
    """

    s: np.ndarray
    points: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    free: tuple[int, int]
    elbow: int
    redundancy: str
    hold: np.ndarray
    min_sin: float


def hold_advice(arm, points, redundancy) -> str:
    """"; holding ... keeps the whole path in reach (...)" — the constant held angle
    (:func:`robopt.holds.constant_hold`, this resolution first, then the other) that
    reaches every point of ``points``, or a pointer to the varying ones; "" for n ≠ 3."""
    from .holds import constant_hold
    if arm.n != 3:
        return ""
    names = {"tool": "the tool (link 3)", "first": "link 1"}
    for red in (redundancy, "first" if redundancy == "tool" else "tool"):
        h = constant_hold(arm, points, red)
        if h is not None:
            deg = int(round(math.degrees(h))) % 360
            deg = deg - 360 if deg > 180 else deg
            flag = "" if red == "tool" else " --redundancy first"
            return (f"; holding {names[red]} at {deg} deg keeps the whole path in reach "
                    f"(hold = {math.radians(deg):.6g} rad; CLI:{flag} --hold-deg {deg})")
    return ("; no constant held angle reaches the whole path: let it vary along the path "
            "(robopt maxspeed --redundancy optimal, robopt plan --min-time-free)")


def solve_path_points(arm, points, s, redundancy, hold, elbow, singular_sin):
    """Closed-form IK (the kernel :func:`robopt.ik.pair_angles`) at each point of a path.

    points (N, 2) absolute targets at arc lengths s (N,); ``redundancy``, ``hold``,
    ``elbow``, ``singular_sin`` as :func:`path_ik`.  Checks reach, angle ranges and
    interior singularities (InfeasibleError / SingularPathError naming s and the
    point).  Returns ``(theta (N, n), elbow, min_sin, (a, b) solved pair, held (n − 2,))``.
    """
    n = arm.n
    if n < 3:
        raise InputError("arm", n, "needs at least 3 links for a held-angle resolution", "planning")
    a, b = _free_pair(n, redundancy)
    held = _held(arm, redundancy, hold)
    held_index = [i for i in range(n) if i not in (a, b)]
    L = arm.lengths
    theta0 = np.asarray(arm.theta0, dtype=float)
    if elbow is None:
        best = None
        for e in (1, -1):
            th, reach = pair_angles(arm, points[:1], held_index, held, pair=(a, b), elbow=e)
            if reach[0] < -1e-9:
                break
            d = np.abs(np.angle(np.exp(1j * (th[0] - theta0)))).sum()
            if best is None or d < best[0] - 1e-12:
                best = (d, e)
        elbow = 1 if best is None else best[1]
    if elbow not in (1, -1):
        raise InputError("elbow", elbow, "must be +1 or -1", "planning")
    # the kernel unwraps the pair's columns; the held ones are constant
    theta, reach = pair_angles(arm, points, held_index, held, pair=(a, b), elbow=elbow)
    # Reachability, sample by sample, so the message names the first bad one (a margin
    # 1 − cos² of the pair's angle above 1e-9 everywhere puts every point strictly inside)
    if not (reach.size and float(reach.min()) > 1e-9):
        if redundancy == "first":
            centre = (L[:-2] @ np.stack([np.cos(held), np.sin(held)], axis=1))[None, :]
            lo, hi = abs(L[-2] - L[-1]), L[-2] + L[-1]
            d = np.hypot(*(points - centre).T)
        else:
            off = L[2:] @ np.stack([np.cos(held), np.sin(held)], axis=1)
            lo, hi = abs(L[0] - L[1]), L[0] + L[1]
            d = np.hypot(*(points - off).T)
        tol = 1e-12 * hi
        bad = (d > hi + tol) | (d < lo - tol)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise UnreachablePathError(
                f"path unreachable at s = {_fmt(s[k])} (sample {k} of {len(s)}), point "
                f"({_fmt(points[k, 0])}, {_fmt(points[k, 1])}): the solved links "
                f"{a + 1} and {b + 1} ({redundancy} held) reach distances {_fmt(lo)} to "
                f"{_fmt(hi)} but it lies {_fmt(d[k])} away", arm, points, redundancy)
    # Start on the branch of 2π nearest the initial configuration.
    theta = theta - 2 * np.pi * np.round((theta[0] - theta0) / (2 * np.pi))[None, :]
    _check_angle_bounds(arm, theta, points, s)
    sin_rel = np.abs(np.sin(theta[:, b] - theta[:, a]))
    interior = sin_rel[1:-1] if len(sin_rel) > 2 else sin_rel[:0]
    if interior.size and np.min(interior) < singular_sin:
        k = 1 + int(np.argmin(interior))
        raise SingularPathError(
            f"path crosses a singularity at s = {_fmt(s[k])} (sample {k}), point "
            f"({_fmt(points[k, 0])}, {_fmt(points[k, 1])}): links {a + 1} and {b + 1} are "
            f"{'stretched' if np.cos(theta[k, b] - theta[k, a]) > 0 else 'folded'} "
            f"(|sin| = {sin_rel[k]:.3g} < {singular_sin:g}); hold another angle or change "
            f"the redundancy")
    return theta, elbow, float(np.min(sin_rel)), (a, b), held


def _check_angle_bounds(arm, theta, points, s):
    """InfeasibleError at the first sample where a link leaves its absolute angle range
    (``theta_min_deg``/``theta_max_deg``; angles compared modulo a turn)."""
    for i, lk in enumerate(arm.links):
        lo, hi = lk.theta_min_deg, lk.theta_max_deg
        if lo is None and hi is None:
            continue
        lo_r = math.radians(lo) if lo is not None else math.radians(hi) - 2 * np.pi
        hi_r = math.radians(hi) if hi is not None else lo_r + 2 * np.pi
        wrapped = lo_r + np.mod(theta[:, i] - lo_r, 2 * np.pi)
        bad = wrapped > hi_r + 1e-12
        if np.any(bad):
            k = int(np.argmax(bad))
            raise InfeasibleError(
                f"link {i + 1} leaves its angle range at s = {_fmt(s[k])} (sample {k}), point "
                f"({_fmt(points[k, 0])}, {_fmt(points[k, 1])}): theta = "
                f"{_fmt(math.degrees(theta[k, i]))} deg, allowed [{lo}, {hi}] deg (absolute)")


def path_rates(arm, theta, free, vel, acc):
    """First and second rates (N, n) of the solved pair ``free`` (held angles: zero).

    ``J_free x' = vel`` and ``J_free x'' = acc − J̇(x') x'`` by the kernel
    :func:`robopt.ik.pair_rates` (least squares at singular samples, allowed
    only at the path's ends).  theta (N, n); vel, acc (N, 2).
    """
    return pair_rates(arm, theta, free, (vel, acc))


def path_ik(arm: Arm, path, *, samples=DEFAULT_SAMPLES, s=None, redundancy="tool", hold=None,
            elbow=None, singular_sin=SINGULAR_SIN) -> PathIK:
    """Inverse kinematics along a path with exact arc-length derivatives.

    Parameters
    ----------
    arm : Arm with n >= 3 links.
    path : robopt.paths Path or ArcLengthTable (points in the arm's frame; the
        web offset is *not* applied here — see :func:`timed_motion`).
    samples : number N of equally spaced arc lengths on [0, total] (ignored if
        ``s`` is given).
    s : optional (N,) arc lengths, length unit.
    redundancy : "tool" (hold links 2..n−1) or "first" (hold links 0..n−3).
    hold : held absolute angle(s), rad (one or n − 2 values); default the
        arm's initial angles of those links.
    elbow : +1 / −1, branch of the solved pair (see robopt.ik); default the
        branch nearest ``arm.theta0`` at the start point (+1 on a tie).
    singular_sin : interior samples with |sin(φ_pair)| below this raise.

    Returns
    -------
    PathIK with ``dtheta`` = θ'(s) from ``J_free θ'_free = p'(s)`` and
    ``ddtheta`` = θ''(s) from ``J θ'' = p''(s) − J̇(θ') θ'``.

    Raises
    ------
    InfeasibleError : a sample out of reach (names s and the point).
    SingularPathError : an interior sample at a singular pose.
    """
    table = path_table(path)
    s = (np.linspace(0.0, table.total, _samples(samples)) if s is None
         else np.atleast_1d(np.asarray(s, dtype=float)))
    pts, p1, p2 = path_frames(table, s)
    theta, elbow, min_sin, free, held = solve_path_points(arm, pts, s, redundancy, hold, elbow,
                                                      singular_sin)
    d1, d2 = path_rates(arm, theta, free, p1, p2)
    return PathIK(s, pts, theta, d1, d2, free, elbow, redundancy, held, min_sin)


@dataclass(frozen=True, eq=False)
class Motion:
    """The arm's motion along the timed path, N samples.

    Attributes
    ----------
    t : (N,) time, s.     s : (N,) arc length along the path (relative to the web).
    speed : V, length/s (relative to the web).   web_speed : v0 used (0 if absolute frame).
    points : (N, 2) absolute end-effector targets.
    theta, omega, alpha : (N, n) absolute angles (rad), rad/s, rad/s².
    ik : the :class:`PathIK` of the absolute points (its rates are ω and α).
    """

    t: np.ndarray
    s: np.ndarray
    speed: float
    web_speed: float
    points: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    ik: PathIK

    @property
    def joint_speed(self) -> np.ndarray:
        """(N, n) relative joint speeds φ̇_i = ω_i − ω_{i−1}, rad/s."""
        return np.diff(self.omega, axis=1, prepend=0.0)


def web_speed_of(arm, table, web_speed):
    """v0 (length/s along +y) that moves the path: 0 unless its frame is "web"."""
    if table.path.frame != "web":
        return 0.0
    return float(arm.web_speed if web_speed is None else web_speed)


def timed_motion(arm: Arm, path, speed: float, *, samples=DEFAULT_SAMPLES, s=None,
                 redundancy="tool", hold=None, elbow=None, web_speed=None,
                 singular_sin=SINGULAR_SIN) -> Motion:
    """θ, ω, α at N samples for the path traced at constant speed V.

    Parameters
    ----------
    speed : V > 0, length/s, along the path relative to the web.
    web_speed : override of ``arm.web_speed`` (only used if ``path.frame == "web"``).
    Others : as :func:`path_ik`.

    Returns
    -------
    Motion.  ``t = s / V``; absolute target ``p(s) + (0, v0 t)``; ω solves
    ``J_free ω = V p'(s) + (0, v0)`` and α solves ``J α = V² p''(s) − J̇(ω) ω``.
    """
    V = float(speed)
    if not (math.isfinite(V) and V > 0):
        raise InputError("speed", speed, "must be a finite number > 0", "planning")
    table = path_table(path)
    s = (np.linspace(0.0, table.total, _samples(samples)) if s is None
         else np.atleast_1d(np.asarray(s, dtype=float)))
    v0 = web_speed_of(arm, table, web_speed)
    t = s / V
    pts, p1, p2 = path_frames(table, s)
    pts = pts + np.stack([np.zeros_like(t), v0 * t], axis=1)
    theta, elbow, min_sin, free, held = solve_path_points(arm, pts, s, redundancy, hold, elbow,
                                                      singular_sin)
    vel = V * p1 + np.array([0.0, v0])
    acc = V * V * p2
    omega, alpha = path_rates(arm, theta, free, vel, acc)
    ik = PathIK(s, pts, theta, omega, alpha, free, elbow, redundancy, held, min_sin)
    return Motion(t, s, V, v0, pts, theta, omega, alpha, ik)


def path_torques(arm: Arm, motion: Motion, *, pins=False):
    """(N, n) motor torques along ``motion`` (inverse dynamics, exact).

    With ``pins=True`` returns ``(torque, NewtonEuler)`` — the pin forces
    ``.pin_force`` (N, n, 2) at the joints (force of body i−1 on link i).
    """
    T = inverse_dynamics(arm, motion.theta, motion.omega, motion.alpha)
    if pins:
        return T, newton_euler(arm, motion.theta, motion.omega, motion.alpha)
    return T


# --------------------------------------------------------------------------
# Top speed
# --------------------------------------------------------------------------

#: A verified figure may exceed its bound by this fraction (issue #10: 0.5 %).
VERIFY_TOL = 0.005
#: Fine check: points per solver-grid interval.
CHECK_FACTOR = 4
#: Fewest points of the fine check (a 4x finer grid of a very coarse solve proves nothing).
MIN_CHECK_SAMPLES = 4001
#: Largest fine-check grid the refinement goes to.
MAX_CHECK_SAMPLES = 256_001
#: Half-width (fraction of the path length) of the two samples taken either side of
#: each breakpoint, so a quantity that jumps there is seen on both sides.
BREAK_SIDE = 1e-9
#: An equal step of :func:`check_grid` this close (relative) to a breakpoint's point is dropped.
GRID_DUPLICATE = 1e-12


#: Path frames (p, p', p'') on the planners' grids, per arc-length table: a grid is a
#: function of (table, samples), so repeated questions on one path reuse it.
_FRAMES: "weakref.WeakKeyDictionary" = None


def path_frames(table, s):
    """``table.frame_at_s(s)`` (p, p', p'', each (N, 2)), remembered per table for the
    last few grids (the arrays are returned read-only)."""
    global _FRAMES
    import weakref
    if _FRAMES is None:
        _FRAMES = weakref.WeakKeyDictionary()
    s = np.asarray(s, dtype=float)
    key = (s.size, float(s[0]) if s.size else 0.0, float(s[-1]) if s.size else 0.0,
           hash(s.tobytes()))
    try:
        per = _FRAMES.setdefault(table, {})
    except TypeError:  # not weak-referenceable: no cache
        return table.frame_at_s(s)
    hit = per.get(key)
    if hit is not None and np.array_equal(hit[0], s):
        return hit[1]
    out = tuple(np.asarray(a) for a in table.frame_at_s(s))
    for a in out:
        a.flags.writeable = False
    if len(per) >= 8:
        per.pop(next(iter(per)))
    per[key] = (s.copy(), out)
    return out


def path_breaks(table) -> np.ndarray:
    """(B,) arc lengths of the path's interior breakpoints (``Path.breakpoints``),
    where p is not analytic (joins of lines and arcs, spline knots), and of its interior
    stationary points (|dp/du| = 0: cusps, retracted Bézier handles): the table's
    ``breakpoints_s``."""
    bs = getattr(table, "breakpoints_s", None)
    if bs is not None:
        return np.asarray(bs, dtype=float)
    bp = np.asarray(getattr(table.path, "breakpoints", np.empty(0)), dtype=float)
    bp = bp[(bp > 0.0) & (bp < 1.0)]
    return np.asarray(table.s_of_u(bp), dtype=float) if bp.size else np.empty(0)


def path_stops(table) -> np.ndarray:
    """(K,) arc lengths of the interior stationary points where the path's curvature grows
    without bound (a cusp, a retracted Bézier handle: like |s - s_b|^-1/2): at any speed
    ṡ > 0 the tool's acceleration ṡ² p''(s) would be unbounded, so a motion must be at
    rest there, as at a corner, even where the tangent does not turn."""
    ss = np.asarray(getattr(table, "stationary_s", np.empty(0)), dtype=float)
    if not ss.size:
        return ss
    flags = np.asarray(table.stationary_unbounded, dtype=bool)
    return ss[flags & (ss > 0.0) & (ss < table.total)]


#: An interior breakpoint where the path's unit tangent turns by more than this (rad) is a
#: corner (a kink): there the tool's velocity changes direction in no time unless it is at
#: rest, which takes an unbounded torque.
KINK_TOL = 1e-4


def tangent_kinks(table, tol: float = KINK_TOL):
    """The path's corners: ``(s, angle)``, the arc lengths (length unit) of the interior
    breakpoints where the unit tangent turns by more than ``tol`` and the turn there
    (rad, in (tol, π]), and of the stationary points of :func:`path_stops` (unbounded
    curvature: the tool must stop there too), whatever their turn (a retracted handle: 0);
    empty arrays on a smooth (G1) path.  A cusp turns π."""
    bs = path_breaks(table)
    if not bs.size:
        return bs, bs
    t_in = table.frame_at_s(bs, side="left")[1]
    t_out = table.frame_at_s(bs, side="right")[1]
    # normalised here: a view of the table (redundancy.web's sheared one) may not give unit
    # tangents
    t_in = t_in / np.hypot(*t_in.T)[:, None]
    t_out = t_out / np.hypot(*t_out.T)[:, None]
    ang = np.arccos(np.clip(np.sum(t_in * t_out, axis=1), -1.0, 1.0))
    keep = (ang > tol) | np.isin(bs, path_stops(table))
    return bs[keep], ang[keep]


CONSTANT_SPEED_AT_CORNERS = (
    "at a constant speed the tool's velocity would change direction in no time there, which "
    "takes an unbounded torque (V* = 0). Round the corners (fillets, or a spline through the "
    "points), or plan a motion that stops at them: robopt plan --time-optimal")


UNBOUNDED_CURVATURE = (
    "at a constant speed V the tool's acceleration V² κ would be unbounded there, which "
    "takes an unbounded torque (V* = 0). Move the Bézier handle off its end point, or plan "
    "a motion that stops there: robopt plan --time-optimal")


def refuse_kinks(table, what: str, why: str = CONSTANT_SPEED_AT_CORNERS, ends: bool = True) -> None:
    """InfeasibleError if the path has corners (:func:`tangent_kinks`): ``what`` cannot be
    done, ``why`` (default: a motion at a constant speed > 0 cannot pass one — the velocity's
    direction would jump, an unbounded torque); with ``ends``, also if it starts or ends at
    a stationary point of unbounded curvature (a motion that passes its ends at speed; not
    one that rests there)."""
    ks, ang = tangent_kinks(table)
    if ks.size:
        p = table.point_at_s(ks[:1])[0]
        how = f"where the tangent turns {math.degrees(ang[0]):.4g} deg"
        if np.isin(ks[0], path_stops(table)):
            how += (", a stationary point (dp/du = 0: a cusp or a retracted Bézier handle) "
                    "where the curvature grows without bound")
            if why == CONSTANT_SPEED_AT_CORNERS and ang[0] <= KINK_TOL:
                why = UNBOUNDED_CURVATURE
        raise InfeasibleError(
            f"{what}: the path has {ks.size} corner{'s' if ks.size != 1 else ''} (the first at "
            f"s = {ks[0]:.6g}, point ({p[0]:.6g}, {p[1]:.6g}), {how}): {why}")
    # a stationary point of unbounded curvature at an end (or at a closed path's seam): a
    # motion passing it at a constant speed > 0 needs an unbounded acceleration there too
    ss = np.asarray(getattr(table, "stationary_s", np.empty(0)), dtype=float)
    if ends and ss.size:
        at = np.asarray(table.stationary_unbounded, dtype=bool) & (
            (ss <= 0.0) | (ss >= table.total))
        if np.any(at):
            s0 = float(ss[at][0])
            p = table.point_at_s(np.array([s0]))[0]
            raise InfeasibleError(
                f"{what}: the path {'starts' if s0 <= 0.0 else 'ends'} at a stationary point "
                f"(s = {s0:.6g}, point ({p[0]:.6g}, {p[1]:.6g}); dp/du = 0: a cusp or a "
                f"retracted Bézier handle) where the curvature grows without bound: "
                f"{UNBOUNDED_CURVATURE}")


def check_grid(table, samples: int) -> np.ndarray:
    """``samples`` equal arc-length steps on [0, length], plus both sides of every
    breakpoint (s_b ∓ :data:`BREAK_SIDE` × length, and s_b itself); sorted, unique."""
    S = table.total
    s = np.linspace(0.0, S, int(samples))
    bs = path_breaks(table)
    if bs.size:
        d = BREAK_SIDE * S
        extra = np.unique(np.clip(np.concatenate([bs - d, bs, bs + d]), 0.0, S))
        # an equal step that equals one of them but for rounding gives way to it (a grid
        # interval of 1e-16 next to a stop would hold the profile at rest: "stops inside")
        j = np.clip(np.searchsorted(extra, s), 1, max(extra.size - 1, 1))
        gap = np.abs(s - extra[j - 1])
        if extra.size > 1:
            gap = np.minimum(gap, np.abs(extra[j] - s))
        dup = (gap <= GRID_DUPLICATE * S) & (gap > 0.0) & (s > 0.0) & (s < S)
        s = np.union1d(s[~dup], extra)
    return s


@dataclass(frozen=True, eq=False, kw_only=True)
class MaxSpeed:
    """The fastest constant path speed the motors allow — every figure from the
    motion verified on the fine grid.

    Attributes
    ----------
    v_max : V*, length/s (relative to the web).
    limiting_motor : index of the binding motor (0-based; name ``T12`` ...).
    limiting_name : "T12", "T23", ...
    limit_kind : "torque" or "speed" (the joint speed bound ``Link.speed_max``).
    limiting_s : arc length where the bound binds, length unit.
    limiting_point : (2,) path point p(s) there (in the path's frame).
    method : "closed form" (T = V² τ(s)) or "bisection".
    torque_max : (n,) |T| bounds used.   speed_max : (n,) joint speed bounds (inf if none).
    peak_torque : (n,) max |T_i| at V* on the fine (verified) grid, torque unit.
    peak_ratio : max over motors and the fine grid of |T_i| / Tmax_i (and joint
        speed ratios) at V*; ≤ 1 + :data:`VERIFY_TOL` (``overshoot`` is the old name).
    lap_time : path length / V*, s.
    samples : N, the solver grid.   check_samples : points of the fine check.
    refinements : how often the grid was refined (×4) because the fine check
        exceeded a bound by more than :data:`VERIFY_TOL`.
    path_length : length of the path.
    motion : :class:`Motion` at V* on the fine grid (the verified motion).
    torque : (M, n) motor torques there.   sizing : :func:`actuator_sizing` of it.
    converged : True (a MaxSpeed is only returned verified).   message : how.
    seconds : wall time, s.   starts : 1 (no multi-start).
    window : (V_lo, V_hi) the feasible constant speeds found by the bisection (a
        moving web: too slow and the fabric carries the path out of reach), length/s;
        None for the closed form (feasible from 0 to V*).
    window_limits : {"low": ..., "high": ...} what closes each end of the window
        ("kind" reach/torque/speed, "motor", "s", "detail"); None where open.
    """

    v_max: float
    limiting_motor: int
    limiting_name: str
    limit_kind: str
    limiting_s: float
    limiting_point: np.ndarray
    method: str
    torque_max: np.ndarray
    speed_max: np.ndarray
    peak_torque: np.ndarray
    peak_ratio: float
    lap_time: float
    samples: int
    path_length: float
    motion: Motion = field(repr=False)
    torque: np.ndarray = field(repr=False)
    check_samples: int = 0
    refinements: int = 0
    sizing: dict = field(default_factory=dict, repr=False)
    converged: bool = True
    message: str = ""
    seconds: float = 0.0
    starts: int = 1
    window: tuple | None = None
    window_limits: dict = field(default_factory=dict, repr=False)

    @property
    def overshoot(self) -> float:
        """Old name of :attr:`peak_ratio` (max |T|/Tmax on the fine check)."""
        return self.peak_ratio

    def to_dict(self) -> dict:
        """The JSON record (``maxspeed --json`` keys; units those of the design)."""
        return {
            "v_max": self.v_max,
            "limiting_motor": {"name": self.limiting_name, "index": self.limiting_motor,
                               "kind": self.limit_kind},
            "lap_time": self.lap_time, "path_length": self.path_length,
            "peak_torque": np.asarray(self.peak_torque).tolist(),
            "torque_max": np.asarray(self.torque_max).tolist(),
            "speed_max": [float(v) if math.isfinite(v) else None for v in self.speed_max],
            "limiting_s": self.limiting_s,
            "limiting_point": np.asarray(self.limiting_point).tolist(),
            "method": self.method, "peak_ratio": self.peak_ratio,
            "overshoot_4x": self.peak_ratio, "samples": self.samples,
            "check_samples": self.check_samples, "refinements": self.refinements,
            "web_speed": self.motion.web_speed, "converged": self.converged,
            "message": self.message, "seconds": self.seconds, "sizing": self.sizing,
            "window": None if self.window is None else [float(v) for v in self.window],
            "window_limits": self.window_limits,
        }


def torque_bounds(arm, torque_max):
    """(Tmax (n,), ω_max (n,)): torque bounds (one value or n; default the links'
    ``torque_max``) and joint speed bounds (inf where a link has none).  InputError
    names ``torque_max`` if a bound is missing, not finite or not > 0."""
    n = arm.n
    if torque_max is None:
        tb = arm.torque_bounds()
        if tb is None:
            raise InputError("torque_max", None, "must be given (the design does not bound every "
                             "motor's torque)", "planning")
    else:
        tb = np.atleast_1d(np.asarray(torque_max, dtype=float))
        if tb.size == 1:
            tb = np.full(n, float(tb[0]))
    if tb.shape != (n,) or not np.all(np.isfinite(tb)) or not np.all(tb > 0):
        raise InputError("torque_max", torque_max, f"must be {n} finite numbers > 0", "planning")
    wb = np.array([np.inf if lk.speed_max is None else lk.speed_max for lk in arm.links])
    return tb, wb


def closed_form_applies(arm: Arm, path, web_speed=None) -> bool:
    """True when T = V² τ(s) exactly: no gravity, no load, no web motion."""
    table = path_table(path)
    return (not any(arm.gravity) and not any(arm.load_force) and not arm.load_torque
            and web_speed_of(arm, table, web_speed) == 0.0)


def _ratios(arm, motion, tb, wb):
    """(N, n) torque ratios |T|/Tmax and (N, n) joint-speed ratios |φ̇|/ω_max."""
    T = path_torques(arm, motion)
    return T, np.abs(T) / tb, np.abs(motion.joint_speed) / wb


def max_speed(arm: Arm, path, *, torque_max=None, samples=DEFAULT_SAMPLES, redundancy="tool",
              hold=None, elbow=None, web_speed=None, method="auto",
              singular_sin=SINGULAR_SIN, rtol=BISECT_RTOL, check=True) -> MaxSpeed:
    """Top constant speed V* along the path under motor torque and joint speed bounds.

    Parameters
    ----------
    torque_max : (n,) or scalar |T| bounds per motor, torque unit; default each
        link's ``torque_max`` (InputError if any is missing).
    method : "auto" (closed form when it applies, else bisection), "closed",
        or "bisect".
    rtol : relative width at which the bisection stops.
    check : verify on the fine grid (:data:`CHECK_FACTOR` × finer, at least
        :data:`MIN_CHECK_SAMPLES` points, plus both sides of every breakpoint) and refine until max |T|/Tmax ≤ 1 + :data:`VERIFY_TOL`
        (``peak_ratio``; NaN if not checked).
    Others : as :func:`timed_motion`.

    Returns
    -------
    MaxSpeed.

    Notes
    -----
    Closed form (no gravity, no web motion, no load): ω = V θ'(s), α = V² θ''(s)
    and T(s) = V² τ(s) with τ = inverse_dynamics(θ, θ', θ''), so
    V* = min(min_{i,s} sqrt(Tmax_i / |τ_i(s)|), min_{i,s} ω_max_i / |φ'_i(s)|).
    Otherwise V* is found by bisection on the feasibility of
    max(|T_i|/Tmax_i, |φ̇_i|/ω_max_i) <= 1 over the samples, bracketed by
    halving/doubling from the closed-form estimate of the same path; the
    feasible set is assumed to be an interval [0, V*] above the smallest
    feasible speed found (an unreachable or singular timed path counts as
    infeasible).  Both grids hold the path's breakpoints and both sides of each
    (:func:`check_grid`).  Either way the result is verified on a grid 4× finer:
    if a bound is exceeded there by more than :data:`VERIFY_TOL` the speed is
    solved again on that grid (closed form: scaled by 1/sqrt(ratio), exact there)
    and verified on one 4× finer still, up to :data:`MAX_CHECK_SAMPLES` points;
    every returned figure (peaks, sizing, limiting motor) is from the verified
    motion.

    Raises
    ------
    InfeasibleError : no speed is feasible (e.g. gravity alone exceeds a
        bound), the path is unreachable/singular, or V* could not be verified.
    """
    import time
    t_start = time.perf_counter()
    table = path_table(path)
    N = _samples(samples)
    tb, wb = torque_bounds(arm, torque_max)
    if method not in ("auto", "closed", "bisect"):
        raise InputError("method", method, "must be 'auto', 'closed' or 'bisect'", "planning")
    closed = closed_form_applies(arm, table, web_speed)
    if method == "closed" and not closed:
        raise InputError("method", method, "the closed form needs no gravity, no load and no "
                         "web motion", "planning")
    kw = dict(redundancy=redundancy, hold=hold, elbow=elbow, web_speed=web_speed,
              singular_sin=singular_sin)
    refuse_kinks(table, "no constant top speed V*")
    grid = check_grid(table, N)
    ik = path_ik(arm, table, s=grid, redundancy=redundancy, hold=hold, elbow=elbow,
                 singular_sin=singular_sin)
    kw["elbow"] = ik.elbow
    unloaded = not (any(arm.gravity) or any(arm.load_force) or arm.load_torque)
    free_arm = arm if unloaded else arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0),
                                              load_torque=0.0)
    cols = _bound_columns(arm, free_arm, ik, tb, wb)
    vt, vw = cols[:, :arm.n], cols[:, arm.n:]
    v_est = float(min(vt.min(), vw.min()))
    if not math.isfinite(v_est) or v_est <= 0:
        raise InfeasibleError("the path asks no torque and no joint speed: V* is unbounded")
    bind = None
    if closed and method != "bisect":
        V, bind = _refine_closed(arm, free_arm, table, ik, vt, vw, tb, wb)
        how = "closed form"
        window, limits = None, {}
    else:
        v_lo, V, limits = speed_window(arm, table, grid, tb, wb, kw, v_est, rtol)
        window, how = (v_lo, V), "bisection"
    # the fine check: every figure comes from the motion verified on it
    M = max(CHECK_FACTOR * (N - 1) + 1, MIN_CHECK_SAMPLES)
    refinements = 0
    while True:
        fine_s = check_grid(table, M)
        if how == "closed form":  # ω = V θ'(s), α = V² θ''(s) on the fine grid
            fik = path_ik(arm, table, s=fine_s, redundancy=redundancy, hold=hold,
                          elbow=ik.elbow, singular_sin=0.0)
            motion = Motion(fik.s / V, fik.s, V, 0.0, fik.points, fik.theta, V * fik.dtheta,
                            V * V * fik.ddtheta, fik)
        else:
            motion = timed_motion(arm, table, V, s=fine_s, **kw)
        T, rt, rw = _ratios(arm, motion, tb, wb)
        ratio = float(max(rt.max(), rw.max()))
        if not check or ratio <= 1.0 + VERIFY_TOL:
            break
        if M >= MAX_CHECK_SAMPLES:
            raise InfeasibleError(
                f"V* = {V:.6g} {arm.unit_names['speed']} not verified: on {fine_s.size} "
                f"points max |T|/Tmax = {ratio:.6g} exceeds 1 + {VERIFY_TOL:g} after "
                f"{refinements} refinement(s) of the grid; the torque peaks are narrower "
                "than the grid resolves (a kink in the path?)")
        # the solver grid missed a peak: solve again on the fine grid, check on a finer one
        refinements += 1
        if how == "closed form":  # T = V² τ(s): exact on the fine grid at V / sqrt(ratio)
            V = V / math.sqrt(ratio)
        else:
            v_lo, V, limits = speed_window(arm, table, fine_s, tb, wb, kw, V / math.sqrt(ratio),
                                           rtol)
            window = (v_lo, V)
        M = CHECK_FACTOR * (M - 1) + 1
    allr = np.concatenate([rt, rw], axis=1)
    k, j = np.unravel_index(int(np.argmax(allr)), allr.shape)
    s_bind = float(motion.s[k])
    if bind is not None and refinements == 0:
        s_bind, j = bind
    kind = "torque" if j < arm.n else "speed"
    j = int(j % arm.n)
    msg = (f"{how}; verified on {motion.s.size} points (max |T|/Tmax = {ratio:.6f})"
           + (f" after {refinements} grid refinement(s)" if refinements else "")
           if check else f"{how}; not re-checked")
    return MaxSpeed(
        v_max=V, limiting_motor=j, limiting_name=motor_names(arm.n)[j], limit_kind=kind,
        limiting_s=s_bind, limiting_point=table.point_at_s(np.array([s_bind]))[0], method=how,
        torque_max=tb, speed_max=wb, peak_torque=np.abs(T).max(axis=0),
        peak_ratio=ratio if check else math.nan, lap_time=table.total / V, samples=N,
        path_length=table.total, motion=motion, torque=T, check_samples=int(motion.s.size),
        refinements=refinements, sizing=actuator_sizing(arm, motion, T), converged=True,
        message=msg, seconds=time.perf_counter() - t_start,
        window=None if window is None else (float(window[0]), float(V)), window_limits=limits)


def _bound_columns(arm, free_arm, ik, tb, wb):
    """(N, 2n) speed bounds: sqrt(Tmax_i / |τ_i(s)|) for the torques, then
    ω_max_i / |φ'_i(s)| for the joint speeds (inf where nothing binds)."""
    tau = inverse_dynamics(free_arm, ik.theta, ik.dtheta, ik.ddtheta)
    dphi = np.abs(np.diff(ik.dtheta, axis=1, prepend=0.0))
    with np.errstate(divide="ignore"):
        return np.concatenate([np.sqrt(tb / np.abs(tau)), wb / dphi], axis=1)


def _refine_closed(arm, free_arm, table, ik, vt, vw, tb, wb, levels=2, points=17):
    """Closed-form V*, with each near-binding sample's peak polished in continuous s.

    Between samples |τ_i(s)| (or |φ'_i(s)|) may peak higher than at any
    sample.  Every local minimum of the sampled bound within 2 % of the best
    is re-sampled on ``points`` sub-samples of its two neighbouring intervals,
    then ``levels − 1`` times more around the best sub-sample, all candidates
    in one batched inverse kinematics per level, and finished with a parabola
    through the best three: V* is that of the continuous path to ~1e-9
    relative, not just of the samples.  Returns ``(V*, (s, column))``,
    column j < n a torque bound, n + j a speed bound.
    """
    s = ik.s
    N = s.size
    bound = np.concatenate([vt, vw], axis=1)  # (N, 2n) speed bound at each sample
    best = float(bound.min())
    k0, c0 = np.unravel_index(int(np.argmin(bound)), bound.shape)
    result, where = best, (float(s[k0]), int(c0))
    cands = []
    for col in range(bound.shape[1]):
        b = bound[:, col]
        if not np.isfinite(b).any():
            continue
        ks = np.flatnonzero((b <= best * 1.02) & (b <= np.r_[np.inf, b[:-1]])
                            & (b <= np.r_[b[1:], np.inf]))
        cands += [(int(k), col) for k in ks[:50]]
    if not cands:
        return result, where
    lo = np.array([s[max(k - 1, 0)] for k, _ in cands])
    hi = np.array([s[min(k + 1, N - 1)] for k, _ in cands])
    cols = np.array([c for _, c in cands])
    rows = np.arange(len(cands))
    for level in range(levels):
        grid = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, points)[None, :]
        sub = path_ik(arm, table, s=grid.ravel(), redundancy=ik.redundancy, hold=ik.hold,
                      elbow=ik.elbow, singular_sin=0.0)
        allv = _bound_columns(arm, free_arm, sub, tb, wb)
        v = allv[np.arange(grid.size), np.repeat(cols, points)].reshape(len(cands), points)
        kb = np.argmin(v, axis=1)
        step = (hi - lo) / (points - 1)
        if level < levels - 1:
            centre = grid[rows, kb]
            lo, hi = np.maximum(centre - step, lo), np.minimum(centre + step, hi)
            continue
        for r in rows:
            k = int(kb[r])
            x, y = grid[r, k], v[r, k]
            if 0 < k < points - 1 and np.all(np.isfinite(v[r, k - 1:k + 2])):
                y0, y1, y2 = v[r, k - 1], v[r, k], v[r, k + 1]
                den = y0 - 2 * y1 + y2
                if den > 0:
                    d = 0.5 * (y0 - y2) / den
                    x = x + d * step[r]
                    y = y1 - 0.25 * (y0 - y2) * d
            if y < result:
                result, where = float(y), (float(x), int(cols[r]))
    return result, where


def _probe(arm, table, grid, tb, wb, kw, V):
    """(feasible, limit) at constant speed V; limit None or {"kind", "detail", ...}:
    "reach" (the timed path — moving with the web — leaves the arm's reach or is
    singular), "torque" or "speed" (the motor and place that exceed its bound)."""
    try:
        m = timed_motion(arm, table, V, s=grid, **kw)
    except InfeasibleError as exc:
        return False, {"kind": "reach", "speed": float(V), "detail": str(exc)}
    _, rt, rw = _ratios(arm, m, tb, wb)
    allr = np.concatenate([rt, rw], axis=1)
    r = float(allr.max())
    if r <= 1.0:
        return True, None
    k, j = np.unravel_index(int(np.argmax(allr)), allr.shape)
    kind = "torque" if j < arm.n else "speed"
    name = motor_names(arm.n)[int(j % arm.n)]
    return False, {"kind": kind, "motor": name, "speed": float(V), "s": float(m.s[k]),
                   "ratio": r, "detail": f"{kind} bound of {name} exceeded at s = "
                                         f"{_fmt(m.s[k])} (|{'T' if kind == 'torque' else 'φ̇'}|"
                                         f"/max = {r:.5f})"}


def _feasible(arm, table, grid, tb, wb, kw, V) -> bool:
    return _probe(arm, table, grid, tb, wb, kw, V)[0]


class EmptyWindowError(InfeasibleError):
    """No constant speed is feasible; ``limits`` gives the reason at each end."""

    def __init__(self, message, limits):
        super().__init__(message)
        self.limits = limits


#: Constant speeds scanned for the feasible window: from ``WINDOW_TOP`` × the
#: closed-form estimate down by ``WINDOW_STEP`` per probe over ``WINDOW_DECADES``.
WINDOW_TOP, WINDOW_STEP, WINDOW_DECADES = 4.0, 2 ** 0.25, 5


def speed_window(arm, table, grid, tb, wb, kw, v_est, rtol):
    """The feasible constant speeds [V_lo, V_hi] and what closes each end.

    On a moving web the feasible speeds form a window: too slow and the fabric
    carries the path out of reach, too fast and a torque bound is exceeded.  The
    speeds from WINDOW_TOP·v_est down over WINDOW_DECADES decades are probed
    (ratio WINDOW_STEP), the fastest feasible run kept and both its ends bisected
    to ``rtol``.  Returns ``(V_lo, V_hi, limits)`` with ``limits = {"low": ...,
    "high": ...}`` (see :func:`_probe`; "low" None when feasible down to the scan's
    end).  Raises :class:`EmptyWindowError` naming the limit at each end of the scan
    when no probed speed is feasible.
    """
    top = WINDOW_TOP * v_est
    count = int(math.ceil(WINDOW_DECADES * math.log(10) / math.log(WINDOW_STEP))) + 1
    speeds = top / WINDOW_STEP ** np.arange(count)
    probes = [_probe(arm, table, grid, tb, wb, kw, V) for V in speeds]
    ok = [p[0] for p in probes]
    if not any(ok):
        # between the slowest speed failing by a bound and the fastest failing by reach a
        # narrow window may hide: probe that gap finely before calling the window empty
        kinds = [p[1]["kind"] for p in probes]
        gap = [k for k in range(count - 1) if kinds[k] != "reach" and kinds[k + 1] == "reach"]
        if gap:
            k = gap[-1]
            fine = np.geomspace(speeds[k], speeds[k + 1], 66)[1:-1]
            more = [_probe(arm, table, grid, tb, wb, kw, V) for V in fine]
            speeds = np.concatenate([speeds[:k + 1], fine, speeds[k + 1:]])
            probes = probes[:k + 1] + more + probes[k + 1:]
            ok = [p[0] for p in probes]
            count = speeds.size
    if not any(ok):
        # the informative limits: the fastest speed that fails by reach (slower is worse:
        # the fabric moves further during the lap) and the slowest that fails by a bound
        reach = [p[1] for p in probes if p[1]["kind"] == "reach"]
        bound = [p[1] for p in probes if p[1]["kind"] != "reach"]
        unit = arm.unit_names["speed"]
        span = f"from {_fmt(speeds[-1])} to {_fmt(speeds[0])} {unit}"
        if reach and bound:
            lo_lim, hi_lim = reach[0], bound[-1]
            why = (f"at V = {_fmt(lo_lim['speed'])} {unit} and slower {lo_lim['detail']}; at "
                   f"V = {_fmt(hi_lim['speed'])} {unit} and faster {hi_lim['detail']}")
        elif reach:
            lo_lim = hi_lim = reach[0]
            why = (f"the path leaves the arm's reach at every speed (at {_fmt(lo_lim['speed'])} "
                   f"{unit}: {lo_lim['detail']})")
        else:
            lo_lim = hi_lim = bound[-1]
            why = (f"a bound is exceeded at every speed (at {_fmt(lo_lim['speed'])} {unit}: "
                   f"{lo_lim['detail']}): gravity, the load or the web motion alone?")
        raise EmptyWindowError(f"no constant speed is feasible {span}: {why}",
                               {"low": lo_lim, "high": hi_lim})
    i = ok.index(True)  # the fastest feasible probe
    if i == 0:
        hi = top * 2
        for _ in range(60):
            feas, lim = _probe(arm, table, grid, tb, wb, kw, hi)
            if not feas:
                break
            hi *= 2
        else:
            raise InfeasibleError("no torque bound is reached at any speed: V* is unbounded")
        v_hi = _bisect_edge(arm, table, grid, tb, wb, kw, hi / 2, hi, rtol)
    else:
        v_hi = _bisect_edge(arm, table, grid, tb, wb, kw, speeds[i], speeds[i - 1], rtol)
    hi_lim = _probe(arm, table, grid, tb, wb, kw, v_hi * (1 + 4 * rtol))[1] \
        or (probes[i - 1][1] if i > 0 else None)
    j = i
    while j + 1 < count and ok[j + 1]:
        j += 1
    if j + 1 >= count:
        return float(speeds[-1]), v_hi, {"low": None, "high": hi_lim}
    v_lo = _bisect_edge(arm, table, grid, tb, wb, kw, speeds[j], speeds[j + 1], rtol)
    lo_lim = _probe(arm, table, grid, tb, wb, kw, v_lo * (1 - 4 * rtol))[1] or probes[j + 1][1]
    return v_lo, v_hi, {"low": lo_lim, "high": hi_lim}


def _bisect_edge(arm, table, grid, tb, wb, kw, good, bad, rtol) -> float:
    """The feasible end of [good, bad] (either order) to relative width rtol."""
    while abs(bad - good) > rtol * max(good, bad):
        mid = 0.5 * (good + bad)
        if _feasible(arm, table, grid, tb, wb, kw, mid):
            good = mid
        else:
            bad = mid
    return float(good)


def _bisect(arm, table, grid, tb, wb, kw, v_est, rtol) -> float:
    """V* = the top of the feasible window (see :func:`speed_window`)."""
    return speed_window(arm, table, grid, tb, wb, kw, v_est, rtol)[1]


# --------------------------------------------------------------------------
# Actuator sizing
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Motor:
    """A candidate motor (one per joint), in the design's units.

    Parameters
    ----------
    peak_torque : largest |T| it can give (stall), torque unit.
    continuous_torque : largest RMS torque it can sustain, torque unit.
    no_load_speed : relative joint speed at zero torque, rad/s (at the joint,
        after any gearing).  The torque-speed line is
        |T| <= peak_torque (1 − |ω| / no_load_speed).
    """

    peak_torque: float
    continuous_torque: float
    no_load_speed: float

    def __post_init__(self):
        for k in ("peak_torque", "continuous_torque", "no_load_speed"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise InputError(k, v, "must be a finite number > 0", "Motor")


def _rms(t, y):
    """RMS over time by the trapezoid rule; t (N,), y (N, n)."""
    if t.size < 2 or t[-1] == t[0]:
        return np.sqrt(np.mean(y ** 2, axis=0))
    return np.sqrt(np.trapezoid(y ** 2, t, axis=0) / (t[-1] - t[0]))


def actuator_sizing(arm: Arm, motion: Motion, torque=None) -> dict:
    """Per-motor requirements along a timed motion.

    Parameters
    ----------
    motion : :class:`Motion` (e.g. ``max_speed(...).motion``).
    torque : (N, n) motor torques; default :func:`path_torques`.

    Returns
    -------
    dict with lists of n values (motor order T12, T23, ...): ``motor``
    (names), ``peak_torque`` (max |T|), ``rms_torque`` (over time),
    ``peak_speed`` (max |relative joint speed|, rad/s), ``peak_power``
    (max |T × relative joint speed|, power unit), plus ``units``.
    """
    T = path_torques(arm, motion) if torque is None else np.asarray(torque, dtype=float)
    w = motion.joint_speed
    u = arm.unit_names
    return {
        "motor": motor_names(arm.n),
        "peak_torque": np.abs(T).max(axis=0).tolist(),
        "rms_torque": _rms(motion.t, T).tolist(),
        "peak_speed": np.abs(w).max(axis=0).tolist(),
        "peak_power": np.abs(T * w).max(axis=0).tolist(),
        "units": {"torque": u["torque"], "speed": "rad/s", "power": u["power"]},
    }


def check_motors(arm: Arm, motion: Motion, motors, torque=None) -> list[dict]:
    """Check each joint's motor against the motion.

    Parameters
    ----------
    motors : one :class:`Motor` for every joint, or a sequence of n.

    Returns
    -------
    list of n dicts: ``motor`` (name), ``ok`` (bool), ``failed`` (list of the
    limits that fail: "peak torque", "continuous torque", "torque-speed"),
    and the margins ``peak_ratio`` = max|T| / peak_torque, ``rms_ratio`` =
    RMS / continuous_torque, ``curve_ratio`` = max over samples of
    |T| / (peak_torque (1 − |ω|/no_load_speed)) (inf beyond the no-load speed).
    """
    if isinstance(motors, Motor):
        motors = [motors] * arm.n
    motors = list(motors)
    if len(motors) != arm.n or not all(isinstance(m, Motor) for m in motors):
        raise InputError("motors", motors, f"must be one Motor or {arm.n} Motors", "planning")
    T = path_torques(arm, motion) if torque is None else np.asarray(torque, dtype=float)
    w = np.abs(motion.joint_speed)
    rms = _rms(motion.t, T)
    out = []
    for i, (name, m) in enumerate(zip(motor_names(arm.n), motors)):
        peak = float(np.abs(T[:, i]).max())
        avail = m.peak_torque * (1.0 - w[:, i] / m.no_load_speed)
        with np.errstate(divide="ignore", invalid="ignore"):
            curve = np.where(avail > 0, np.abs(T[:, i]) / np.where(avail > 0, avail, 1.0), np.inf)
        rec = {"motor": name, "peak_ratio": peak / m.peak_torque,
               "rms_ratio": float(rms[i]) / m.continuous_torque,
               "curve_ratio": float(curve.max())}
        failed = [k for k, r in (("peak torque", rec["peak_ratio"]),
                                 ("continuous torque", rec["rms_ratio"]),
                                 ("torque-speed", rec["curve_ratio"])) if r > 1.0]
        rec.update(ok=not failed, failed=failed)
        out.append(rec)
    return out


__all__ = [
    "SINGULAR_SIN", "DEFAULT_SAMPLES", "REDUNDANCY", "SingularPathError", "motor_names",
    "PathIK", "path_ik", "Motion", "timed_motion", "path_torques", "MaxSpeed",
    "closed_form_applies", "max_speed", "path_table", "path_breaks", "path_stops", "check_grid",
    "path_frames",
    "VERIFY_TOL", "torque_bounds",
    "web_speed_of", "solve_path_points", "path_rates", "Motor", "actuator_sizing", "check_motors",
]
