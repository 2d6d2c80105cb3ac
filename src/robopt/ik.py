"""Inverse kinematics of the planar arm: the thesis's Newton method and two modern ones.

Three solvers, one result type (:class:`IKResult`):

* :func:`newton_fixed_first` — the thesis's method 1 (§6.3, subroutine NLSYS,
  fig. 23, tables 6–7): hold the first links, solve the two position equations
  for the last two absolute angles by Newton–Raphson with a forward-difference
  Jacobian, recording table 6's iteration history.
* :func:`analytic_two_link`, :func:`analytic_fixed_first`,
  :func:`analytic_fixed_last` — closed forms, both elbow branches, vectorised
  over targets.
* :func:`solve_ik` — damped least squares (Levenberg–Marquardt) with the
  analytic Jacobian, any number of links, some angles optionally held, joint
  limits enforced by clamping.

Conventions (SPEC §2): angles are absolute (each link's from +x), radians in
the API, degrees only in names ending ``_deg``; links are 0-based from the
base; lengths are in the design's unit.  The position error is
``F = generated − desired`` (F1 in x, F2 in y), as in table 6.

Failures raise: :class:`UnreachableError` (an :class:`InfeasibleError`) when a
target lies outside the reachable annulus, :class:`IKConvergenceError` (a
:class:`ConvergenceError`, carrying the unconverged result) otherwise.  A
returned result has therefore always converged.

Elbow branches: ``elbow=+1`` puts the distal link of the solved pair at a
positive relative angle (θ_b − θ_a in [0, π]); seen from the pair's base
looking at the target, the elbow joint lies to the right (below, for a target
on +x).  Table 6's answer (θ = 0, −29.29°, 103.8°) is ``elbow=+1``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import ConvergenceError, InfeasibleError, InputError
from .kinematics import jacobian
from .model import Arm

#: Forward-difference step (rad) of NLSYS that reproduces every printed digit
#: of thesis table 6: 1e-4 of the angle unit *degree*, i.e. 1.745e-6 rad.
NLSYS_STEP = math.radians(1e-4)

#: |sin| of the angle between the two Jacobian columns below which the Newton
#: system counts as singular (the arm's two solved links are aligned).
SINGULAR_SIN = 1e-8


# --------------------------------------------------------------------------
# Result and errors
# --------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of an inverse-kinematics solve.

    Attributes
    ----------
    theta : (n,) absolute link angles, rad (the last iterate).
    iterations : tuple of (theta_deg (n,), F (2,)) pairs, iteration 0 being the
        guess; F = generated − desired end-effector position, length unit.
    converged : True if max|F| <= tol was reached.
    message : what was done and how it ended.
    method : "newton", "analytic" or "damped".
    free : indices of the solved (not held) links.
    target : (2,) desired end-effector position.
    """

    theta: np.ndarray
    iterations: tuple
    converged: bool
    message: str
    method: str
    free: tuple[int, ...]
    target: np.ndarray

    @property
    def theta_deg(self) -> np.ndarray:
        """(n,) absolute link angles, degrees."""
        return np.degrees(self.theta)

    @property
    def error(self) -> np.ndarray:
        """(2,) final F = generated − desired."""
        return self.iterations[-1][1]

    @property
    def ee(self) -> np.ndarray:
        """(2,) end-effector position reached."""
        return self.target + self.error


class UnreachableError(InfeasibleError):
    """A target outside the reachable annulus; names the point and the range.

    Attributes: ``target`` (2,), ``centre`` (2,), ``r_min``, ``r_max``.
    """

    def __init__(self, target, centre, r_min, r_max, what="the arm"):
        self.target = np.asarray(target, dtype=float)
        self.centre = np.asarray(centre, dtype=float)
        self.r_min, self.r_max = float(r_min), float(r_max)
        d = float(np.hypot(*(self.target - self.centre)))
        where = ("from the origin" if not np.any(self.centre)
                 else f"from ({_fmt(self.centre[0])}, {_fmt(self.centre[1])})")
        super().__init__(
            f"target ({_fmt(self.target[0])}, {_fmt(self.target[1])}) is unreachable: "
            f"it lies {_fmt(d)} {where}, but {what} can reach only distances "
            f"{_fmt(self.r_min)} to {_fmt(self.r_max)} {where}")


class IKConvergenceError(ConvergenceError):
    """The solver did not converge; ``result`` holds the history (converged=False)."""

    def __init__(self, message: str, result: IKResult):
        self.result = result
        super().__init__(message)


def _fmt(v: float) -> str:
    return f"{float(v):.6g}"


def _deg_list(theta_rad) -> str:
    """'(a, b, ...)' of angles in degrees, 4 significant digits."""
    return "(" + ", ".join(f"{v:.4g}" for v in np.degrees(theta_rad)) + ")"


# --------------------------------------------------------------------------
# Input helpers
# --------------------------------------------------------------------------

def _lengths(lengths_or_arm) -> np.ndarray:
    """(n,) link lengths from an Arm or a sequence of positive numbers."""
    if isinstance(lengths_or_arm, Arm):
        return lengths_or_arm.lengths.copy()
    L = np.asarray(lengths_or_arm, dtype=float)
    if L.ndim != 1 or L.size < 2 or not np.all(np.isfinite(L)) or np.any(L <= 0):
        raise InputError("lengths", lengths_or_arm,
                         "must be an Arm or at least 2 finite lengths > 0", "ik")
    return L


def _point(target) -> np.ndarray:
    """(2,) finite target."""
    p = np.asarray(target, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise InputError("target", target, "must be 2 finite numbers (x, y)", "ik")
    return p


def _points(target) -> np.ndarray:
    """(N, 2) finite targets; a single (2,) target becomes (1, 2)."""
    p = np.asarray(target, dtype=float)
    p = p[None, :] if p.ndim == 1 else p
    if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
        raise InputError("target", target,
                         "must be (x, y) or an (N, 2) array of finite numbers", "ik")
    return p


def _elbow(elbow) -> int:
    if elbow not in (1, -1):
        raise InputError("elbow", elbow, "must be +1 or -1", "ik")
    return int(elbow)


def _held(values, count: int, name: str) -> np.ndarray:
    """(count,) held angles from a scalar (broadcast) or a sequence of ``count``."""
    v = np.asarray(values, dtype=float)
    v = np.full(count, float(v)) if v.ndim == 0 else v
    if v.shape != (count,) or not np.all(np.isfinite(v)):
        raise InputError(name, values, f"must be one number or {count} finite numbers", "ik")
    return v


def reachable_annulus(lengths, fixed: Mapping[int, float]) -> tuple[np.ndarray, float, float]:
    """Annulus the end effector can reach with some absolute angles held.

    Vector addition commutes, so the free links act like one chain from the
    point ``c = Σ_fixed L_i u(θ_i)``: the reach is ``r_max = Σ_free L`` and
    ``r_min = max(0, 2 max_free L − Σ_free L)``.

    Parameters
    ----------
    lengths : (n,) link lengths.
    fixed : {link index: absolute angle (rad)} of the held links.

    Returns
    -------
    centre (2,), r_min, r_max (length unit).
    """
    L = np.asarray(lengths, dtype=float)
    centre = np.zeros(2)
    for i, th in fixed.items():
        centre += L[i] * np.array([math.cos(th), math.sin(th)])
    free = [L[i] for i in range(L.size) if i not in fixed]
    if not free:
        return centre, 0.0, 0.0
    r_max = float(sum(free))
    return centre, max(0.0, 2.0 * max(free) - r_max), r_max


def _check_reachable(points, centre, r_min, r_max, what, rel=1e-9):
    """Raise UnreachableError naming the first point outside the annulus."""
    pts = np.atleast_2d(points)
    d = np.hypot(*(pts - centre).T)
    slack = rel * max(r_max, 1.0)
    bad = np.flatnonzero((d > r_max + slack) | (d < r_min - slack))
    if bad.size:
        raise UnreachableError(pts[bad[0]], centre, r_min, r_max, what)


def _error(L, theta, target) -> np.ndarray:
    """(2,) F = generated − desired for absolute angles ``theta`` (n,)."""
    return np.array([L @ np.cos(theta), L @ np.sin(theta)]) - target


# --------------------------------------------------------------------------
# Method 1 of the thesis: Newton–Raphson with difference quotients (NLSYS)
# --------------------------------------------------------------------------

def _fd_jacobian(fun, x, f0, step) -> np.ndarray:
    """(m, k) forward-difference Jacobian: column j = (f(x + step e_j) − f0) / step."""
    J = np.empty((f0.size, x.size))
    for j in range(x.size):
        xp = x.copy()
        xp[j] += step
        J[:, j] = (fun(xp) - f0) / step
    return J


def _sin_between(J) -> float:
    """|sin| of the angle between the two columns of a (2, 2) matrix."""
    norms = np.linalg.norm(J, axis=0)
    if np.any(norms == 0):
        return 0.0
    return abs(float(np.linalg.det(J))) / float(norms[0] * norms[1])


def newton_fixed_first(lengths_or_arm, target, first_deg=0.0, guess_deg=(-10.0, 60.0),
                       tol=1e-6, max_iter=50, step=NLSYS_STEP) -> IKResult:
    """Thesis method 1 (§6.3, NLSYS): Newton–Raphson for the last two angles.

    The first n − 2 links are held at ``first_deg``; the two equations
    ``Σ L_i cos θ_i = x``, ``Σ L_i sin θ_i = y`` (6.19–6.20) are solved for the
    last two absolute angles, the Jacobian estimated by forward difference
    quotients (each angle perturbed by ``+step``) and the linear system solved
    by Gaussian elimination.  Iteration 0 is the guess, as in table 6.

    Parameters
    ----------
    lengths_or_arm : Arm, or (n,) link lengths, n >= 2.
    target : (2,) desired end-effector position (x, y), length unit.
    first_deg : held absolute angle(s) of links 0..n−3, degrees — one number
        (used for every held link) or n − 2 numbers.  Ignored for n = 2.
    guess_deg : (2,) initial absolute angles of the last two links, degrees.
    tol : stop when max|F| <= tol, length unit.
    max_iter : most Newton steps taken.
    step : difference-quotient step, rad.  The default, 1e-4° (1.745e-6 rad),
        reproduces table 6 to every printed digit.

    Returns
    -------
    IKResult with method "newton" and ``free = (n − 2, n − 1)``; ``theta`` is
    the last iterate wrapped to (−π, π], the history keeps the raw iterates.

    Raises
    ------
    UnreachableError : target outside the annulus the last two links reach
        from the held links' tip (checked before iterating).
    IKConvergenceError : singular Jacobian (the two solved links aligned, e.g.
        a stretched guess) or max_iter reached; ``.result`` has the history.
    """
    L = _lengths(lengths_or_arm)
    p = _point(target)
    n = L.size
    held = np.radians(_held(first_deg, n - 2, "first_deg"))
    if np.ndim(guess_deg) != 1:
        raise InputError("guess_deg", guess_deg, "must be 2 numbers (degrees)", "ik")
    x = np.radians(_held(guess_deg, 2, "guess_deg"))
    if not (step > 0 and math.isfinite(step)):
        raise InputError("step", step, "must be a finite number > 0 (rad)", "ik")
    fixed = {i: float(t) for i, t in enumerate(held)}
    _check_reachable(p, *reachable_annulus(L, fixed), what="the last two links")
    fun = lambda q: _error(L, np.concatenate([held, q]), p)  # noqa: E731
    return _newton_loop(fun, x, held, p, tol, max_iter, step)


def _newton_loop(fun, x, held, p, tol, max_iter, step) -> IKResult:
    """Iterate x ← x − J⁻¹ F(x) and record table 6's history."""
    n = held.size + 2
    free = (n - 2, n - 1)
    history = []

    def finish(ok, msg):
        theta = _wrap(np.concatenate([held, x]))
        return IKResult(theta, tuple(history), ok, msg, "newton", free, p.copy())

    what = (f"Newton-Raphson (forward-difference Jacobian, step {step:.4g} rad) "
            f"from guess {_deg_list(x)} deg")
    for k in range(max_iter + 1):
        f = fun(x)
        history.append((np.degrees(np.concatenate([held, x])), f))
        if np.max(np.abs(f)) <= tol:
            return finish(True, f"{what}: converged in {k} iterations, "
                                f"max|F| = {np.max(np.abs(f)):.3g}")
        if k == max_iter:
            break
        J = _fd_jacobian(fun, x, f, step)
        if _sin_between(J) < SINGULAR_SIN:
            res = finish(False, f"{what}: singular Jacobian at iteration {k} (links {free[0]} and "
                                f"{free[1]} aligned, a stretched or folded arm); try another guess")
            raise IKConvergenceError(res.message, res)
        x = x - np.linalg.solve(J, f)
    res = finish(False, f"{what}: max|F| = {np.max(np.abs(history[-1][1])):.3g} > tol = {tol:g} "
                        f"after {max_iter} iterations; try another guess")
    raise IKConvergenceError(res.message, res)


# --------------------------------------------------------------------------
# Closed forms
# --------------------------------------------------------------------------

def analytic_two_link(l1, l2, target, elbow=1) -> np.ndarray:
    """Closed-form inverse kinematics of a two-link arm based at the origin.

    Parameters
    ----------
    l1, l2 : link lengths > 0.
    target : (2,) or (N, 2) end-effector positions, length unit.
    elbow : +1 (relative angle θ2 − θ1 in [0, π]) or −1 (in [−π, 0]).

    Returns
    -------
    (N, 2) absolute angles (θ1, θ2), rad.

    Raises
    ------
    UnreachableError : a target with distance outside [|l1 − l2|, l1 + l2].
    """
    L = _lengths([l1, l2])
    pts = _points(target)
    s = _elbow(elbow)
    _check_reachable(pts, np.zeros(2), abs(L[0] - L[1]), L.sum(), "the two links")
    d2 = np.einsum("ij,ij->i", pts, pts)
    c = np.clip((d2 - L[0] ** 2 - L[1] ** 2) / (2 * L[0] * L[1]), -1.0, 1.0)
    phi = s * np.arccos(c)
    t1 = (np.arctan2(pts[:, 1], pts[:, 0])
          - np.arctan2(L[1] * np.sin(phi), L[0] + L[1] * np.cos(phi)))
    return np.stack([_wrap(t1), _wrap(t1 + phi)], axis=1)


def _wrap(a):
    """Angles wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)


def analytic_fixed_first(arm, target, first_rad=0.0, elbow=1) -> np.ndarray:
    """Closed form with the first n − 2 links held (thesis fig. 23 with θ1 held).

    The problem reduces to :func:`analytic_two_link` from the held links' tip.

    Parameters
    ----------
    arm : Arm, or (n,) link lengths, n >= 3.
    target : (2,) or (N, 2) end-effector positions.
    first_rad : held absolute angle(s) of links 0..n−3, rad (one or n − 2 values).
    elbow : +1 or −1, branch of the last two links (see module docstring).

    Returns
    -------
    (N, n) absolute angles, rad.
    """
    L = _lengths(arm)
    if L.size < 3:
        raise InputError("arm", L.size, "needs at least 3 links (use analytic_two_link)", "ik")
    held = _held(first_rad, L.size - 2, "first_rad")
    pts = _points(target)
    tip = L[:-2] @ np.stack([np.cos(held), np.sin(held)], axis=1)
    try:
        pair = analytic_two_link(L[-2], L[-1], pts - tip, elbow)
    except UnreachableError as exc:
        raise UnreachableError(exc.target + tip, tip, exc.r_min, exc.r_max,
                               "the last two links") from None
    return np.concatenate([np.broadcast_to(held, (pts.shape[0], held.size)), pair], axis=1)


def analytic_fixed_last(arm, target, last_rad=0.0, elbow=1) -> np.ndarray:
    """Closed form with the last n − 2 links held (tool orientation given).

    The held links end at the target, so the first two links must reach the
    wrist point ``target − Σ_held L_i u(θ_i)``: :func:`analytic_two_link`.

    Parameters
    ----------
    arm : Arm, or (n,) link lengths, n >= 3.
    target : (2,) or (N, 2) end-effector positions.
    last_rad : held absolute angle(s) of links 2..n−1, rad (one or n − 2 values).
    elbow : +1 or −1, branch of the first two links.

    Returns
    -------
    (N, n) absolute angles, rad.
    """
    L = _lengths(arm)
    if L.size < 3:
        raise InputError("arm", L.size, "needs at least 3 links (use analytic_two_link)", "ik")
    held = _held(last_rad, L.size - 2, "last_rad")
    pts = _points(target)
    offset = L[2:] @ np.stack([np.cos(held), np.sin(held)], axis=1)
    try:
        pair = analytic_two_link(L[0], L[1], pts - offset, elbow)
    except UnreachableError as exc:
        raise UnreachableError(exc.target + offset, offset, exc.r_min, exc.r_max,
                               "the first two links (with the last links held)") from None
    return np.concatenate([pair, np.broadcast_to(held, (pts.shape[0], held.size))], axis=1)


def analytic_result(arm, target, first_rad=0.0, elbow=1) -> IKResult:
    """:func:`analytic_fixed_first` for one target, as an :class:`IKResult`.

    A two-link arm is solved by :func:`analytic_two_link` (nothing held).  The
    history has a single row: the answer and its (round-off) error.
    """
    L = _lengths(arm)
    p = _point(target)
    if L.size == 2:
        theta = analytic_two_link(L[0], L[1], p, elbow)[0]
    else:
        theta = analytic_fixed_first(L, p, first_rad, elbow)[0]
    f = _error(L, theta, p)
    free = (L.size - 2, L.size - 1)
    msg = f"closed form, elbow {'+1' if elbow == 1 else '-1'}: max|F| = {np.max(np.abs(f)):.3g}"
    return IKResult(theta, ((np.degrees(theta), f),), True, msg, "analytic", free, p)


# --------------------------------------------------------------------------
# Damped least squares (Levenberg–Marquardt) for any number of links
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class _Limits:
    """Bounds (rad) of the absolute angles; ±inf where a link has none."""

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, arm, n: int) -> "_Limits":
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        if isinstance(arm, Arm):
            for i, lk in enumerate(arm.links):
                if lk.theta_min_deg is not None:
                    lo[i] = math.radians(lk.theta_min_deg)
                if lk.theta_max_deg is not None:
                    hi[i] = math.radians(lk.theta_max_deg)
        return cls(lo, hi)

    def project(self, theta: np.ndarray, free) -> np.ndarray:
        """Wrap the free angles to (−π, π]; shift each bounded one by 2πk nearest
        its range and clamp it there.  Held angles are left as given."""
        out = theta.copy()
        out[free] = _wrap(out[free])
        bounded = np.isfinite(self.lo) | np.isfinite(self.hi)
        for i in (i for i in free if bounded[i]):
            lo, hi = self.lo[i], self.hi[i]
            mid = (lo + hi) / 2 if np.isfinite(lo) and np.isfinite(hi) else (
                lo + np.pi if np.isfinite(lo) else hi - np.pi)
            out[i] = np.clip(out[i] - 2 * np.pi * np.round((out[i] - mid) / (2 * np.pi)), lo, hi)
        return out


def _default_guesses(arm, n: int) -> list[np.ndarray]:
    """Starts tried when no guess is given: the arm's initial state, then curled arms."""
    curl = np.arange(n) * (np.pi / 2) / max(n - 1, 1)
    starts = [curl, -curl]
    if isinstance(arm, Arm):
        starts.insert(0, np.asarray(arm.theta0, dtype=float))
    return starts


# Levenberg–Marquardt schedule: λ ×4 after a rejected step (at most 40 times per
# iteration), ÷3 after an accepted one, never below 1e-12 (Σ L)².
_LM_UP, _LM_DOWN, _LM_TRIALS, _LM_FLOOR = 4.0, 3.0, 40, 1e-12


def _dls_step(J, f, lam, max_step) -> np.ndarray:
    """Minimum-norm damped step −Jᵀ (J Jᵀ + λ I)⁻¹ F for a (2, k) Jacobian.

    The step is scaled down so that no angle moves more than ``max_step`` rad.
    """
    d = -J.T @ np.linalg.solve(J @ J.T + lam * np.eye(2), f)
    big = np.max(np.abs(d))
    return d * (max_step / big) if big > max_step else d


def _dls_run(L, arm_like, p, theta, free, limits, damping, tol, max_iter, max_step):
    """One damped least-squares run; returns (theta, history, converged, why)."""
    theta = limits.project(theta, free)
    f = _error(L, theta, p)
    history = [(np.degrees(theta), f)]
    scale = float(L.sum()) ** 2
    lam = damping * scale
    while len(history) <= max_iter:
        if np.max(np.abs(f)) <= tol:
            return theta, history, True, "converged"
        J = jacobian(arm_like, theta)[0][:, free]
        for _ in range(_LM_TRIALS):  # raise λ until the error drops
            trial = theta.copy()
            trial[free] += _dls_step(J, f, lam, max_step)
            trial = limits.project(trial, free)
            ft = _error(L, trial, p)
            if ft @ ft < f @ f:
                break
            lam *= _LM_UP
        else:
            return theta, history, False, ("stalled (no step lowers the error: "
                                           "a joint limit or a local minimum)")
        theta, f = trial, ft
        lam = max(lam / _LM_DOWN, _LM_FLOOR * scale)
        history.append((np.degrees(theta), f))
    ok = np.max(np.abs(f)) <= tol
    return theta, history, ok, "converged" if ok else f"max_iter = {max_iter} reached"


class _Lengths:
    """Minimal stand-in with ``lengths`` so kinematics.jacobian accepts raw lengths."""

    def __init__(self, L):
        self.lengths = L


def solve_ik(arm, target, guess=None, *, fixed=None, damping=1e-3, tol=1e-9,
             max_iter=200, max_step=0.5) -> IKResult:
    """Damped least squares (Levenberg–Marquardt) inverse kinematics, n links.

    Each step is ``Δθ_free = −Jᵀ (J Jᵀ + λ I)⁻¹ F`` with the analytic Jacobian
    (:func:`robopt.kinematics.jacobian`) of the free angles; λ starts at
    ``damping · (Σ L)²``, is divided by 3 after a successful step and
    multiplied by 4 until a step lowers |F|; no angle moves more than
    ``max_step`` per step, and free angles are kept in (−π, π].  Joint limits
    (``Link.theta_min_deg`` / ``theta_max_deg``, absolute angles) are enforced
    by **clamping**: after every step each bounded free angle is shifted by a
    multiple of 2π toward its range and clipped to it, so every iterate is
    feasible.  Held angles never change (nor are they checked against limits).

    Parameters
    ----------
    arm : Arm (limits used), or (n,) link lengths (no limits).
    target : (2,) desired end-effector position, length unit.
    guess : (n,) initial absolute angles, rad; held entries are overwritten by
        ``fixed``.  None tries the arm's initial state, then the arm curled
        counter-clockwise and clockwise, and returns the first that converges.
    fixed : {link index: absolute angle (rad)} of held links, or None.
    damping : initial λ relative to (Σ L)², dimensionless.
    tol : stop when max|F| <= tol, length unit.
    max_iter : most accepted steps per start.
    max_step : largest change of any angle in one step, rad.

    Returns
    -------
    IKResult with method "damped".

    Raises
    ------
    UnreachableError : target outside the annulus of the free links (limits
        are not part of this check).
    IKConvergenceError : no start converged (``.result``: the best attempt).
    """
    L = _lengths(arm)
    n = L.size
    p = _point(target)
    fixed = _fixed_map(fixed, n)
    free = tuple(i for i in range(n) if i not in fixed)
    if not free:
        raise InputError("fixed", sorted(fixed), "must leave at least one angle free", "ik")
    _check_reachable(p, *reachable_annulus(L, fixed), what="the free links")
    limits = _Limits.of(arm, n)
    starts = [np.asarray(guess, dtype=float)] if guess is not None else _default_guesses(arm, n)
    settings = (damping, tol, max_iter, max_step)
    attempts = []
    for g in starts:
        attempts.append(_dls_attempt(L, p, _guess_vector(g, n, fixed), free, limits, settings))
        if attempts[-1].converged:
            return attempts[-1]
    best = min(attempts, key=lambda r: float(np.max(np.abs(r.error))))
    msg = f"no start converged to max|F| <= {tol:g} ({len(starts)} tried); best: {best.message}"
    raise IKConvergenceError(msg, IKResult(best.theta, best.iterations, False, msg,
                                           "damped", free, p))


def _dls_attempt(L, p, start, free, limits, settings) -> IKResult:
    """One damped least-squares run from ``start`` (n,), as an IKResult."""
    damping, tol, max_iter, max_step = settings
    theta, hist, ok, why = _dls_run(L, _Lengths(L), p, start, list(free), limits,
                                    damping, tol, max_iter, max_step)
    msg = (f"damped least squares from guess {_deg_list(start)} deg: {why} after "
           f"{len(hist) - 1} iterations, max|F| = {np.max(np.abs(hist[-1][1])):.3g}")
    return IKResult(theta, tuple(hist), ok, msg, "damped", free, p)


def _fixed_map(fixed, n: int) -> dict[int, float]:
    """Validated {index: angle rad} of held links."""
    if fixed is None:
        return {}
    if not isinstance(fixed, Mapping):
        raise InputError("fixed", fixed, "must be a mapping {link index: angle in rad}", "ik")
    out = {}
    for i, th in fixed.items():
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise InputError("fixed", i, f"link indices must be integers 0..{n - 1}", "ik")
        if not math.isfinite(float(th)):
            raise InputError(f"fixed[{i}]", th, "must be a finite angle (rad)", "ik")
        out[int(i)] = float(th)
    return out


def _guess_vector(guess, n: int, fixed: Mapping[int, float]) -> np.ndarray:
    """(n,) start with the held angles written in."""
    g = np.asarray(guess, dtype=float)
    if g.shape != (n,) or not np.all(np.isfinite(g)):
        raise InputError("guess", guess, f"must be {n} finite angles (rad)", "ik")
    g = g.copy()
    for i, th in fixed.items():
        g[i] = th
    return g


# --------------------------------------------------------------------------
# The held-angle kernel: n − 2 angles given, the other two in closed form,
# with their rates up to the third derivative (jerk)
# --------------------------------------------------------------------------

#: |sin| of the pair's relative angle below which its rates are the least-squares
#: (pseudo-inverse) solution instead of the exact 2×2 solve.
RATE_SINGULAR_SIN = 1e-9


@dataclass(frozen=True, eq=False)
class PairIK:
    """The kernel's answer at N samples (absolute angles, rad; any derivative variable).

    theta : (N, n) angles; the pair's columns continuous (unwrapped) along the samples.
    rates : tuple of (N, n) arrays, the first, second, third derivatives asked for
        (as many as target rates were given): held columns as given, the pair's solved.
    reach : (N,) 1 − cos² of the pair's relative angle before clipping
        (negative where the target is out of the pair's reach; 0 stretched/folded).
    sin_pair : (N,) |sin(θ_b − θ_a)| (distance from a singular pose).
    pair : (a, b) the solved links.   held_index : the held links.   elbow : ±1.
    """

    theta: np.ndarray
    rates: tuple
    reach: np.ndarray
    sin_pair: np.ndarray
    pair: tuple
    held_index: tuple
    elbow: int


def pair_angles(lengths_or_arm, target, held_index, held, *, pair=None, elbow=1, blocks=1):
    """Closed-form angles of the solved pair with links ``held_index`` at ``held``.

    Any n − 2 links may be held (absolute angles: the tip is Σ L_i u(θ_i) whatever
    the order), the other two — ``pair`` (a, b), default the two not held in
    increasing order — reach the rest of the way; ``elbow`` +1 puts θ_b − θ_a in
    [0, π] (as :func:`analytic_two_link`).  Out-of-reach targets are clipped to the
    stretched/folded pose (``reach`` < 0 flags them).  Returns ``(theta (N, n),
    reach (N,))``, the pair's columns unwrapped along the samples — with ``blocks`` B,
    the samples are B motions of N / B samples one after another, each unwrapped on its
    own (the numbers of B calls, in one).
    """
    L = _lengths(lengths_or_arm)
    n = L.size
    pts = _points(target)
    N = pts.shape[0]
    hidx = [int(i) for i in held_index]
    a, b = _pair_of(n, hidx, pair)
    e = _elbow(elbow)
    h = np.broadcast_to(np.asarray(held, dtype=float), (N, len(hidx)))
    theta = np.zeros((N, n))
    theta[:, hidx] = h
    q = pts.copy()
    for j, i in enumerate(hidx):
        q -= L[i] * np.stack([np.cos(h[:, j]), np.sin(h[:, j])], axis=1)
    La, Lb = L[a], L[b]
    c = (np.sum(q * q, axis=1) - La * La - Lb * Lb) / (2 * La * Lb)
    reach = 1.0 - c * c
    phi = e * np.arccos(np.clip(c, -1.0, 1.0))
    theta[:, a] = np.arctan2(q[:, 1], q[:, 0]) - np.arctan2(Lb * np.sin(phi), La + Lb * np.cos(phi))
    theta[:, b] = theta[:, a] + phi
    if blocks == 1:
        theta[:, [a, b]] = np.unwrap(theta[:, [a, b]], axis=0)
    else:
        if N % blocks:
            raise InputError("blocks", blocks, f"a divisor of the {N} samples", "ik")
        theta[:, [a, b]] = np.unwrap(theta[:, [a, b]].reshape(blocks, N // blocks, 2),
                                     axis=1).reshape(N, 2)
    return theta, reach


def pair_rates(lengths_or_arm, theta, pair, target_rates, held_rates=()):
    """Rates of the solved pair along a motion, up to the third derivative.

    With u(θ) = (cos θ, sin θ), ν(θ) = (−sin θ, cos θ) and the tip p = Σ L_i u(θ_i)::

        J θ'   = p'
        J θ''  = p''  + Σ_i L_i u_i θ'_i²
        J θ''' = p''' + Σ_i L_i (3 u_i θ'_i θ''_i + ν_i θ'_i³)

    where J θ^(k) = Σ_i L_i ν_i θ_i^(k); the held links' terms move to the right.
    ``target_rates``: the tip's first, second, third derivatives, each (N, 2) —
    one to three of them; ``held_rates``: (N, n) arrays of the same orders
    (default 0; only the columns not in ``pair`` are read).  Where
    |sin(θ_b − θ_a)| < :data:`RATE_SINGULAR_SIN` the least-squares solution is
    used.  Returns a tuple of (N, n) arrays.
    """
    L = _lengths(lengths_or_arm)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    N, n = theta.shape
    a, b = (int(pair[0]), int(pair[1]))
    if not 1 <= len(target_rates) <= 3:
        raise InputError("target_rates", len(target_rates), "must hold 1 to 3 derivatives", "ik")
    held_cols = [i for i in range(n) if i not in (a, b)]
    c, s = np.cos(theta), np.sin(theta)
    Jx, Jy = -s * L, c * L
    det = Jx[:, a] * Jy[:, b] - Jx[:, b] * Jy[:, a]
    sing = np.abs(np.sin(theta[:, b] - theta[:, a])) < RATE_SINGULAR_SIN
    safe = np.where(sing, 1.0, det)
    Jpinv = None
    if np.any(sing):
        Jp = np.stack([np.stack([Jx[sing][:, a], Jx[sing][:, b]], 1),
                       np.stack([Jy[sing][:, a], Jy[sing][:, b]], 1)], 1)
        Jpinv = np.linalg.pinv(Jp, rcond=1e-9)

    def solve(rx, ry):
        xa = (rx * Jy[:, b] - ry * Jx[:, b]) / safe
        xb = (Jx[:, a] * ry - Jy[:, a] * rx) / safe
        if Jpinv is not None:
            xs = np.einsum("nij,nj->ni", Jpinv, np.stack([rx[sing], ry[sing]], 1))
            xa[sing], xb[sing] = xs[:, 0], xs[:, 1]
        return xa, xb

    out = []
    for k, pk in enumerate(target_rates):
        pk = np.broadcast_to(np.asarray(pk, dtype=float), (N, 2))
        d = np.zeros((N, n))
        if k < len(held_rates) and held_rates[k] is not None and held_cols:
            d[:, held_cols] = np.broadcast_to(np.asarray(held_rates[k], dtype=float),
                                              (N, n))[:, held_cols]
            rx = pk[:, 0] - np.sum(Jx[:, held_cols] * d[:, held_cols], axis=1)
            ry = pk[:, 1] - np.sum(Jy[:, held_cols] * d[:, held_cols], axis=1)
        else:  # held links at rest: nothing moves to the right-hand side
            rx, ry = pk[:, 0].copy(), pk[:, 1].copy()
        if k == 1:
            w = L * out[0] * out[0]
            rx, ry = rx + np.sum(c * w, axis=1), ry + np.sum(s * w, axis=1)
        if k == 2:
            w3, w1 = L * out[0] ** 3, 3 * L * out[0] * out[1]
            rx = rx + np.sum(c * w1 - s * w3, axis=1)
            ry = ry + np.sum(s * w1 + c * w3, axis=1)
        d[:, a], d[:, b] = solve(rx, ry)
        out.append(d)
    return tuple(out)


def held_pair_ik(lengths_or_arm, target, held_index, held, *, pair=None, elbow=1,
                 target_rates=(), held_rates=(), blocks=1) -> PairIK:
    """The one inverse-kinematics kernel of the planners: held angles at any link
    indices, the pair in closed form on either branch, rates up to jerk.

    Parameters
    ----------
    lengths_or_arm : Arm or (n,) link lengths.
    target : (N, 2) tip positions (length unit).
    held_index : the n − 2 held links (0-based).   held : (N, n − 2) or (n − 2,)
        their absolute angles, rad.
    pair : the solved links (default the two not held).   elbow : ±1.
    target_rates : the target's first, second, third derivatives — zero to
        three (N, 2) arrays (with respect to s, or to t: the kernel does not care).
    held_rates : the held angles' derivatives of the same orders, each (N, n − 2).
    blocks : the samples are this many motions one after another (:func:`pair_angles`).

    Returns
    -------
    :class:`PairIK`.  Nothing is raised for unreachable targets: check ``reach``.
    Pick & place's tracking (tool held) is ``held_index=(2, ..., n − 1)``.
    """
    L = _lengths(lengths_or_arm)
    hidx = tuple(int(i) for i in held_index)
    a, b = _pair_of(L.size, list(hidx), pair)
    theta, reach = pair_angles(L, target, hidx, held, pair=(a, b), elbow=elbow, blocks=blocks)
    N = theta.shape[0]
    rates = ()
    if len(target_rates):
        hr = []
        for r in held_rates:
            full = np.zeros((N, L.size))
            full[:, list(hidx)] = np.broadcast_to(np.asarray(r, dtype=float), (N, len(hidx)))
            hr.append(full)
        rates = pair_rates(L, theta, (a, b), target_rates, hr)
    return PairIK(theta, rates, reach, np.abs(np.sin(theta[:, b] - theta[:, a])), (a, b), hidx,
                  int(elbow))


def _pair_of(n, held_index, pair):
    if len(set(held_index)) != n - 2 or any(not 0 <= i < n for i in held_index):
        raise InputError("held_index", held_index, f"must be {n - 2} distinct link indices "
                         f"from 0 to {n - 1}", "ik")
    rest = [i for i in range(n) if i not in held_index]
    if pair is None:
        return rest[0], rest[1]
    if sorted(int(p) for p in pair) != rest:
        raise InputError("pair", pair, f"must be the two links not held ({rest})", "ik")
    return int(pair[0]), int(pair[1])


__all__ = [
    "IKResult", "UnreachableError", "IKConvergenceError", "NLSYS_STEP", "PairIK",
    "RATE_SINGULAR_SIN", "pair_angles", "pair_rates", "held_pair_ik",
    "newton_fixed_first", "analytic_two_link", "analytic_fixed_first",
    "analytic_fixed_last", "analytic_result", "solve_ik", "reachable_annulus",
]
