"""Optimal synthesis of Fourier torque models — the thesis's method (§3.2, §4.2,
§8.2.3; SPEC §3), made fast and free of the need for 'insight'.

Design variables: the Fourier torque model (layout of :mod:`robopt.torque`).
Structural error (steps i–viii): the desired curve is divided once into m
equal-arc-length segments (``robopt.paths``); for each design the motion is
integrated from rest until the generated path length (relative to the web)
equals the desired total, and the generated curve is sampled where its path
length reaches k·S/m (exact crossings from the integrator's dense output);

    F(X) = Σ_k |P_D,k − P_G,k|² (+ w Σ_k (SPD − SPG_k)² when a speed SPD is asked)

with positions relative to the web when the path is drawn on the fabric.
Units: the design's (ft, ft/s in the thesis).

The optimiser is SciPy's ``least_squares`` (trust-region reflective) on the
residual vector; with joint-angle or torque bounds it finishes with SLSQP,
the bounds sampled along the motion as inequality constraints (see
docs/decisions.md).  Several starts — the user's, the thesis's scale, an
automatic one — are tried and the best kept.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, minimize

from . import _dop853 as _d
from .errors import InfeasibleError, InputError
from .kinematics import end_effector, jacobian
from .model import Arm
from .simulate import integrator_params as _params
from .torque import fourier_size


EQ_TOL = 1e-6  # equality constraints hold to this (length units)


@dataclass(frozen=True)
class SynthesisProblem:
    """Everything the structural error needs, computed once (steps i–iii).

    ``desired`` (m + 1, 2) equal-arc-length points; ``length`` the desired
    total S; ``web``: positions are relative to the moving fabric.
    """

    arm: Arm
    desired: np.ndarray
    length: float
    terms: int = 1
    speed: float | None = None
    speed_weight: float = 1.0
    web: bool = False
    t_max: float = 5.0
    rtol: float = 1e-8
    atol: float = 1e-10
    torque_max: np.ndarray | None = None
    theta_min: np.ndarray | None = None
    theta_max: np.ndarray | None = None
    constraint_samples: int = 201
    end_point: bool = False  # equality: the generated path ends exactly at the desired end
    margin: float = 1e-3  # constraints are imposed this fraction inside the bounds

    @property
    def segments(self) -> int:
        return self.desired.shape[0] - 1

    @property
    def size(self) -> int:
        return fourier_size(self.arm.n, self.terms)

    def __post_init__(self):
        object.__setattr__(self, "_prm", _params(self.arm))
        object.__setattr__(self, "_y0", np.concatenate([self.arm.theta0, self.arm.omega0, [0.0]]))
        object.__setattr__(self, "_targets", np.linspace(0.0, self.length, self.segments + 1))

    def generate(self, x):
        """Steps iv–vii: (times (m+1,), states (m+1, 2n+1), reached: bool)."""
        n = self.arm.n
        P = np.asarray(x, dtype=float).reshape(n, 1 + 3 * self.terms)
        t, Y, status, _, _, _ = _d.integrate(self._y0, self.t_max, self._targets, 1, self.rtol,
                                             self.atol, 100_000, self._prm, 0, P, np.zeros(2),
                                             _d.A, _d.B, _d.C, _d.E3, _d.E5, _d.D)
        return t, Y, status == _d.STATUS_OK

    def points(self, t, Y):
        """Generated positions (relative to the web if asked) and speeds."""
        n = self.arm.n
        theta, omega = Y[:, :n], Y[:, n:2 * n]
        p = end_effector(self.arm, theta)
        v = np.einsum("kij,kj->ki", jacobian(self.arm, theta), omega)
        if self.web:
            p[:, 1] -= self.arm.web_speed * t
            v[:, 1] -= self.arm.web_speed
        return p, np.hypot(v[:, 0], v[:, 1])

    def residuals(self, x) -> np.ndarray:
        """Step viii as a residual vector: F = ‖r‖² (shape 2(m+1) or 3(m+1))."""
        t, Y, _ = self.generate(x)
        ok = np.isfinite(t)
        m1 = self.segments + 1
        if not ok[0]:
            return np.full(2 * m1 + (m1 if self.speed is not None else 0), 1e3)
        last = np.flatnonzero(ok)[-1]
        # Samples never reached (the motion is too slow or stops short) are
        # taken at the last state: F stays finite and continuous there.
        t = np.where(ok, t, t[last])
        Y = np.where(ok[:, None], Y, Y[last])
        p, spd = self.points(t, Y)
        r = (p - self.desired).ravel()
        if self.speed is not None:
            r = np.concatenate([r, math.sqrt(self.speed_weight) * (spd - self.speed)])
        return r

    def error(self, x) -> float:
        r = self.residuals(x)
        return float(r @ r)

    # -- constraints --------------------------------------------------------
    def has_constraints(self) -> bool:
        return (self.torque_max is not None or self.theta_min is not None or self.theta_max is not None
                or self.has_equalities())

    def has_equalities(self) -> bool:
        return self.end_point

    def equality_values(self, x) -> np.ndarray:
        """h(X) = 0: the end-point position error (2,)."""
        t, Y, ok = self.generate(x)
        if not ok:
            last = np.flatnonzero(np.isfinite(t))
            k = last[-1] if last.size else 0
            t, Y = t[k:k + 1], Y[k:k + 1]
        p, _ = self.points(t[-1:], Y[-1:])
        return p[0] - self.desired[-1] if self.end_point else np.zeros(0)

    def constraint_values(self, x) -> np.ndarray:
        """g(X) ≥ 0 sampled along the motion 0..TF (torque and angle bounds)."""
        if self.torque_max is None and self.theta_min is None and self.theta_max is None:
            return np.ones(1)
        from .simulate import simulate
        from .torque import FourierTorque
        t, Y, _ = self.generate(x)
        tf = np.nanmax(t) if np.any(np.isfinite(t)) else self.t_max
        ts = np.linspace(0.0, max(tf, 1e-6), self.constraint_samples)
        g = []
        if self.torque_max is not None:
            T = FourierTorque(tuple(x), self.arm.n)(ts)
            g.append((self.torque_max * (1 - self.margin) - np.abs(T)).ravel())
        if self.theta_min is not None or self.theta_max is not None:
            sim = simulate(self.arm, FourierTorque(tuple(x), self.arm.n), at=ts, rtol=self.rtol,
                           atol=self.atol)
            if self.theta_min is not None:
                lo = np.where(np.isfinite(self.theta_min), sim.theta - self.theta_min, 1.0)
                g.append(lo.ravel())
            if self.theta_max is not None:
                hi = np.where(np.isfinite(self.theta_max), self.theta_max - sim.theta, 1.0)
                g.append(hi.ravel())
        return np.concatenate(g) if g else np.zeros(0)

    def violations(self, x) -> dict:
        """Largest violation of each kind of bound (0 where satisfied): ``torque``
        relative to the bound, ``theta_rad`` in radians; checked on a grid 4x
        finer than the constraints'."""
        out = {}
        if not self.has_constraints():
            return out
        if self.has_equalities():
            out["end_point"] = float(np.hypot(*self.equality_values(x)))
        if self.torque_max is None and self.theta_min is None and self.theta_max is None:
            return out
        from .torque import FourierTorque
        t, Y, _ = self.generate(x)
        tf = np.nanmax(t) if np.any(np.isfinite(t)) else self.t_max
        ts = np.linspace(0.0, max(tf, 1e-6), 4 * self.constraint_samples)
        if self.torque_max is not None:
            T = FourierTorque(tuple(x), self.arm.n)(ts)
            out["torque"] = float(max(0.0, ((np.abs(T) - self.torque_max) / self.torque_max).max()))
        if self.theta_min is not None or self.theta_max is not None:
            from .simulate import simulate
            th = simulate(self.arm, FourierTorque(tuple(x), self.arm.n), at=ts).theta
            v = 0.0
            if self.theta_min is not None:
                v = max(v, float(np.nanmax(np.where(np.isfinite(self.theta_min), self.theta_min - th, 0))))
            if self.theta_max is not None:
                v = max(v, float(np.nanmax(np.where(np.isfinite(self.theta_max), th - self.theta_max, 0))))
            out["theta_rad"] = max(0.0, v)
        return out


@dataclass
class SynthesisResult:
    """Outcome of a synthesis: the design X, the matched points and diagnostics.

    ``desired``/``generated`` (m + 1, 2), ``times`` (m + 1,) when each
    generated point is reached (s), ``speeds`` the generated speeds there.
    ``starts`` lists every start tried: {"guess", "error", "x"}.
    """

    x: np.ndarray
    structural_error: float
    desired: np.ndarray
    generated: np.ndarray
    times: np.ndarray
    speeds: np.ndarray
    converged: bool
    message: str
    seconds: float
    nfev: int
    initial_error: float
    starts: list = field(default_factory=list)
    violations: dict = field(default_factory=dict)
    reached: bool = True
    arm: Arm | None = None
    start_ik: bool = False
    position_rms: float = 0.0


def thesis_guess(n: int, terms: int = 1) -> np.ndarray:
    """The thesis's initial guess pattern: 8 × 10., 4 × 5. for n = 3, K = 1
    (amplitudes and frequencies 10, the last motor 5), generalised."""
    x = np.full((n, 1 + 3 * terms), 10.0)
    x[-1] = 5.0
    return x.ravel()


@dataclass
class _Tracker:
    problem: SynthesisProblem
    progress: object = None
    start: float = 0.0
    nfev: int = 0
    iteration: int = 0
    best: float = math.inf

    def residuals(self, x):
        self.nfev += 1
        r = self.problem.residuals(x)
        e = float(r @ r)
        if e < self.best:
            self.best = e
        return r

    def report(self, label=""):
        self.iteration += 1
        if self.progress:
            self.progress(self.iteration, self.best, time.perf_counter() - self.start, label)


def _least_squares(tracker, x0, max_nfev, xtol, ftol):
    # MINPACK's Levenberg–Marquardt: on the thesis ellipse it needs ~350
    # evaluations where trust-region reflective needs ~5000 (docs/decisions.md).
    # ftol is the relative reduction of F per iteration below which it stops.
    def fun(x):
        r = tracker.residuals(x)
        if tracker.nfev % (x.size + 1) == 0:
            tracker.report()
        return r
    res = least_squares(fun, x0, method="lm", diff_step=1e-7, xtol=xtol, ftol=ftol,
                        gtol=1e-12, max_nfev=max_nfev)
    return res.x, float(2 * res.cost), res.status > 0


def _augmented_lagrangian(tracker, problem, x0, max_nfev, xtol, ftol, tol, outer=8):
    """Equalities h(X) = 0 by an augmented Lagrangian around Levenberg–Marquardt:
    minimise ‖r‖² + ‖√ρ (h + λ/ρ)‖², then λ ← λ + ρ h, ρ ← 10 ρ while |h| shrinks
    too slowly (the thesis's BIAS was a penalty method; this one converges to
    the constraint exactly without an infinite weight)."""
    x = np.asarray(x0, dtype=float)
    h = problem.equality_values(x)
    lam = np.zeros_like(h)
    rho = 10.0
    for _ in range(outer):
        def fun(z, lam=lam, rho=rho):
            r = tracker.residuals(z)
            if tracker.nfev % (z.size + 1) == 0:
                tracker.report("equality")
            return np.concatenate([r, np.sqrt(rho) * (problem.equality_values(z) + lam / rho)])
        res = least_squares(fun, x, method="lm", diff_step=1e-7, xtol=xtol, ftol=ftol,
                            gtol=1e-12, max_nfev=max_nfev)
        x_new = res.x
        h_new = problem.equality_values(x_new)
        lam = lam + rho * h_new
        if np.abs(h_new).max() > 0.25 * np.abs(h).max():
            rho *= 10.0
        x, h = x_new, h_new
        if np.linalg.norm(h) <= tol:
            break
    # success is judged by the caller from the violations (EQ_TOL)
    return x, problem.error(x), bool(res.status > 0)


def _slsqp(tracker, problem, x0, maxiter):
    cons = [{"type": "ineq", "fun": problem.constraint_values}]
    if problem.has_equalities():
        cons.append({"type": "eq", "fun": problem.equality_values})
    res = minimize(lambda x: float(np.sum(tracker.residuals(x) ** 2)), x0, method="SLSQP",
                   constraints=cons,
                   options={"maxiter": maxiter, "ftol": 1e-12},
                   callback=lambda xk: tracker.report("constrained"))
    return res.x, problem.error(res.x), bool(res.success)


def synthesize_problem(problem: SynthesisProblem, guesses, *, progress=None, max_nfev: int = 4000,
                       target: float | None = None, xtol: float = 1e-12,
                       ftol: float = 1e-2) -> SynthesisResult:
    """Minimise the structural error from each guess in turn; keep the best.

    Stops early once ``target`` (a structural error) is reached.
    """
    t0 = time.perf_counter()
    tracker = _Tracker(problem, progress, t0)
    starts, best = [], None
    initial = None
    for label, g in guesses:
        g = np.asarray(g, dtype=float)
        if g.size != problem.size:
            raise InputError("guess", f"{g.size} values", f"needs {problem.size} values "
                             f"({problem.arm.n} motors x (1 + 3 x {problem.terms} terms))")
        e0 = problem.error(g)
        if initial is None:
            initial = e0
        x, e, ok = _least_squares(tracker, g, max_nfev, xtol, ftol)
        if problem.has_equalities():
            x, e, ok = _augmented_lagrangian(tracker, problem, x, max_nfev, xtol, ftol, 0.5 * EQ_TOL)
        bounds_hit = {k: v for k, v in problem.violations(x).items() if k in ("torque", "theta_rad")}
        if any(v > 1e-9 for v in bounds_hit.values()):
            x, e, ok = _slsqp(tracker, problem, x, 200)
        starts.append({"guess": label, "initial_error": e0, "error": e, "x": x.tolist()})
        if best is None or e < best[1]:
            best = (x, e, ok)
        if target is not None and best[1] <= target:
            break
    x, e, ok = best
    t, Y, reached = problem.generate(x)
    ok_pts = np.isfinite(t)
    p, spd = problem.points(t[ok_pts], Y[ok_pts])
    viol = problem.violations(x)
    feasible = all(v <= (EQ_TOL if k.startswith("end_") else 1e-6) for k, v in viol.items())
    converged = bool(ok and reached and feasible)
    msg = "converged" if converged else (
        "the generated path does not reach the desired length" if not reached else
        "constraint violated at the best design" if not feasible else
        "the optimiser stopped before convergence")
    return SynthesisResult(x=x, structural_error=e, desired=problem.desired, generated=p,
                           times=t[ok_pts], speeds=spd, converged=converged, message=msg,
                           seconds=time.perf_counter() - t0, nfev=tracker.nfev,
                           initial_error=float(initial), starts=starts, violations=viol,
                           reached=bool(reached), arm=problem.arm)


# --------------------------------------------------------------------------
# The whole synthesis from an arm and a path
# --------------------------------------------------------------------------

def check_workspace(arm: Arm, points: np.ndarray, where: str = "path") -> None:
    """InfeasibleError if a point lies outside the annulus the arm can reach."""
    L = arm.lengths
    r_max = L.sum()
    r_min = max(0.0, 2 * L.max() - r_max)
    r = np.hypot(points[:, 0], points[:, 1])
    bad = np.flatnonzero((r > r_max * (1 + 1e-12)) | (r < r_min * (1 - 1e-12)))
    if bad.size:
        k = int(bad[0])
        raise InfeasibleError(
            f"the {where} leaves the workspace: point {k} at ({points[k, 0]:.6g}, {points[k, 1]:.6g}) "
            f"is {r[k]:.6g} from J1, the arm reaches {r_min:.6g} to {r_max:.6g} "
            f"({arm.unit_names['length']}); workspace bound XPG^2 + YPG^2 <= (sum L)^2")


def start_on_path(arm: Arm, start, tol: float = 1e-9) -> tuple[Arm, bool]:
    """The arm at rest with its end effector on the path's start point.

    If the initial configuration does not put P at ``start`` (to ``tol`` times
    the reach), the nearest configuration that does is solved by damped least
    squares from a few nearby starts; returns (arm, moved).
    """
    from .ik import solve_ik
    p0 = end_effector(arm, np.asarray(arm.theta0))[0]
    if np.hypot(*(p0 - start)) <= tol * arm.reach:
        return arm, False
    th0 = np.asarray(arm.theta0)
    best = None
    for d in (None, 1e-3, -1e-3):
        guess = th0 if d is None else th0 + d * (-1.0) ** np.arange(arm.n)
        try:
            r = solve_ik(arm, tuple(start), guess=guess)
        except Exception:  # noqa: BLE001 - try the next start
            continue
        dist = np.abs(np.angle(np.exp(1j * (r.theta - th0)))).sum()
        if best is None or dist < best[0]:
            best = (dist, th0 + np.angle(np.exp(1j * (r.theta - th0))))
    if best is None:
        raise InfeasibleError(f"no arm configuration reaches the path's start point "
                              f"({start[0]:.6g}, {start[1]:.6g})")
    return arm.with_(theta0=tuple(float(v) for v in best[1]), omega0=(0.0,) * arm.n), True


def rest_to_rest_torques(arm: Arm, table, lap: float, redundancy: str, samples: int = 201):
    """Exact torques (t (N,), T (N, n)) that trace the path once from rest to rest
    in ``lap`` seconds with a cycloidal timing law s(t) = S (τ − sin 2πτ / 2π),
    τ = t / lap, the redundancy resolved by holding the tool's ("tool") or the
    first link's ("first") initial angle (robopt.planning.path_ik)."""
    from .dynamics import inverse_dynamics
    from .planning import path_ik
    S = table.total
    t = np.linspace(0.0, lap, samples)
    w = 2 * np.pi / lap
    s = np.clip(S * (t / lap - np.sin(w * t) / (2 * np.pi)), 0.0, S)
    sd = S / lap * (1 - np.cos(w * t))
    sdd = S / lap * w * np.sin(w * t)
    hold = arm.theta0[-1] if redundancy == "tool" else arm.theta0[0]
    ik = path_ik(arm, table, s=s, redundancy=redundancy, hold=hold)
    omega = ik.dtheta * sd[:, None]
    alpha = ik.ddtheta * sd[:, None] ** 2 + ik.dtheta * sdd[:, None]
    return t, inverse_dynamics(arm, ik.theta, omega, alpha)


def automatic_guesses(arm: Arm, table, terms: int = 1, torque_max=None, peak: float = 20.0):
    """Starting designs that need no insight: the Fourier form fitted
    (robopt.fourier_fit) to the exact torques of a rest-to-rest lap of the path.

    The lap time is chosen so the exact torques peak at the motors' bound (or at
    ``peak``, the thesis guess's scale, in the design's torque unit): without
    gravity or loads torques scale as 1/lap², so one evaluation at 1 s fixes it.
    Returns [(label, x), ...]; resolutions that cannot follow the path are skipped.
    """
    from .fourier_fit import fit_fourier
    from .errors import RobotError
    if arm.n < 3:
        return []
    out = []
    for red in ("tool", "first"):
        try:
            _, T1 = rest_to_rest_torques(arm, table, 1.0, red)
            bound = np.min(torque_max) if torque_max is not None else peak
            lap = float(np.sqrt(np.abs(T1).max() / bound))
            if not np.isfinite(lap) or lap <= 0:
                continue
            t, T = rest_to_rest_torques(arm, table, lap, red)
            out.append((f"auto: rest-to-rest lap {lap:.3g} s, {red} held", fit_fourier(t, T, terms)))
        except (RobotError, ValueError, np.linalg.LinAlgError):
            continue
    return out


def default_guesses(n: int, terms: int, starts: int, seed: int = 0):
    """The thesis's guess, its doubled variant (§8.3 reports both converge) and
    seeded random designs around them: [(label, x), ...]."""
    base = thesis_guess(n, terms)
    out = [("thesis 8x10, 4x5", base), ("thesis x2", 2 * base)]
    rng = np.random.default_rng(seed)
    k = 0
    while len(out) < starts:
        k += 1
        out.append((f"random #{k} (seed {seed})", base * rng.uniform(0.3, 2.0, base.size)))
    return out[:max(starts, 1)]


def synthesize(arm: Arm, path, *, segments: int = 20, terms: int = 1, guess=None,
               speed: float | None = None, speed_weight: float = 1.0, starts: int = 3,
               seed: int = 0, torque_max=None, use_angle_bounds: bool = True,
               accept: float = 0.01, progress=None, t_max: float | None = None,
               rtol: float = 1e-8, polish: bool = False, tolerance: float = 0.1,
               auto: bool = True, end_point: bool = False,
               _continue: bool = True) -> SynthesisResult:
    """Synthesise Fourier torque models that make the end effector trace ``path``.

    Parameters
    ----------
    arm : the design; the motion starts at rest in its initial configuration,
        moved onto the path's start by inverse kinematics if needed (reported
        in ``result.start_ik``).
    path : a :class:`robopt.paths.Path`; traced on the moving web if
        ``path.frame == "web"``.
    segments, terms : m equal-arc-length segments; K Fourier terms per motor.
    guess : a design vector to start from (tried first); then, with ``auto``,
        the automatic guesses (:func:`automatic_guesses`), the thesis's pattern
        and seeded multi-starts (``starts``, ``seed``).
    speed, speed_weight : a constant desired speed SPD (length/s) and the
        weight of its term in F.
    torque_max : (n,) |T| bounds per motor (default: the design's, if every
        motor has one); ``use_angle_bounds``: respect the links' angle bounds.
    accept : stop trying further starts once the rms point error is below
        ``accept`` × the segment length.
    end_point : an optional equality constraint — the generated path ends
        exactly (to ``EQ_TOL``) at the desired end point.
    polish : keep iterating to a tight tolerance (slower, smaller error).
    tolerance : the result counts as converged only if the rms distance of the
        generated from the desired points is at most ``tolerance`` × the
        segment length (the thesis's own ellipse: 0.025; its line: 0.07).
    """
    from .paths import ArcLengthTable
    if not isinstance(segments, (int, np.integer)) or not 2 <= segments <= 500:
        raise InputError("segments", segments, "must be an integer in [2, 500]")
    if not isinstance(terms, (int, np.integer)) or not 1 <= terms <= 10:
        raise InputError("terms", terms, "must be an integer in [1, 10]")
    if speed is not None and not (np.isfinite(speed) and speed > 0):
        raise InputError("speed", speed, "must be a finite speed > 0")
    if not (np.isfinite(speed_weight) and speed_weight >= 0):
        raise InputError("speed_weight", speed_weight, "must be a finite number >= 0")
    if not isinstance(starts, (int, np.integer)) or starts < 0:
        raise InputError("starts", starts, "must be an integer >= 0")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    if torque_max is not None:
        tq = np.asarray(torque_max, dtype=float)
        if tq.shape != (arm.n,) or not np.all(np.isfinite(tq)) or np.any(tq <= 0):
            raise InputError("torque_max", torque_max, f"needs {arm.n} finite bounds > 0, one per motor")
    residuals = 2 * (segments + 1) + (segments + 1 if speed is not None else 0)
    if residuals < fourier_size(arm.n, terms):
        raise InputError("segments", segments,
                         f"too few for {fourier_size(arm.n, terms)} design variables "
                         f"({arm.n} motors, {terms} term(s)): {segments + 1} points give only "
                         f"{residuals} residuals; use at least "
                         f"{int(np.ceil(fourier_size(arm.n, terms) / 2)) - 1} segments")
    table = ArcLengthTable(path)
    desired, _, _ = table.equal_arc(segments)
    web = getattr(path, "frame", "absolute") == "web"
    if not web or arm.web_speed == 0:
        check_workspace(arm, desired)
    arm, moved = start_on_path(arm, desired[0])
    tmax = None if torque_max is None else np.asarray(torque_max, dtype=float)
    if tmax is None and torque_max is None:
        tmax = arm.torque_bounds()
    lo = hi = None
    if use_angle_bounds:
        lo = np.array([np.radians(lk.theta_min_deg) if lk.theta_min_deg is not None else -np.inf
                       for lk in arm.links])
        hi = np.array([np.radians(lk.theta_max_deg) if lk.theta_max_deg is not None else np.inf
                       for lk in arm.links])
        if np.all(np.isinf(lo)) and np.all(np.isinf(hi)):
            lo = hi = None
    if t_max is None:
        t_max = 20.0
    problem = SynthesisProblem(arm=arm, desired=desired, length=table.total, terms=terms,
                               speed=speed, speed_weight=speed_weight, web=web, t_max=t_max,
                               rtol=rtol, atol=rtol * 1e-2, torque_max=tmax, theta_min=lo,
                               theta_max=hi, end_point=end_point)
    guesses = []
    if guess is not None:
        guesses.append(("user", np.asarray(guess, dtype=float)))
    if auto:
        guesses += automatic_guesses(arm, table, terms, tmax)
    for label, g in default_guesses(arm.n, terms, starts, seed):
        if not any(g.shape == h.shape and np.allclose(g, h) for _, h in guesses):
            guesses.append((label, g))
    target = (accept * table.total / segments) ** 2 * (segments + 1)
    result = synthesize_problem(problem, guesses, progress=progress, target=target,
                                ftol=1e-8 if polish else 1e-2)
    if result.structural_error > target and segments < 40 and _continue:
        # Continuation: a finer matching (2m segments) constrains the motion
        # more and often converges where m does not; its design is a start here.
        finer = synthesize(arm, path, segments=2 * segments, terms=terms, guess=guess,
                           speed=speed, speed_weight=speed_weight, starts=starts, seed=seed,
                           torque_max=torque_max, use_angle_bounds=use_angle_bounds,
                           accept=accept, progress=progress, t_max=t_max, rtol=rtol,
                           polish=polish, tolerance=tolerance, auto=auto, end_point=end_point,
                           _continue=False)
        again = synthesize_problem(problem, [(f"from {2 * segments} segments", finer.x)],
                                   progress=progress, ftol=1e-8 if polish else 1e-2)
        if again.structural_error < result.structural_error:
            again.starts = result.starts + again.starts
            again.initial_error = result.initial_error
            again.seconds += result.seconds + finer.seconds
            again.nfev += result.nfev + finer.nfev
            result = again
    result.start_ik = moved
    m1 = result.generated.shape[0]
    result.position_rms = float(np.sqrt(((result.generated - desired[:m1]) ** 2).sum(axis=1).mean()))
    limit = tolerance * table.total / segments
    if result.converged and (m1 < desired.shape[0] or result.position_rms > limit):
        result.converged = False
        result.message = (f"the generated path misses the desired points by {result.position_rms:.4g} rms "
                          f"(tolerance {limit:.4g} = {tolerance:g} x the segment length)")
    return result
