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

import itertools
import math
import os
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, minimize

from . import _dop853 as _d
from .errors import InfeasibleError, InputError, RobotError
from .kinematics import end_effector, jacobian
from .model import Arm
from .simulate import integrator_params as _params
from .torque import fourier_size


EQ_TOL = 1e-6  # equality constraints hold to this (length units)
#: accepted integrator steps of one motion at most: a motion that needs more to cover
#: the path is not reached (measured: the suites' motions take at most ~21 000; on a
#: 19-corner zig-zag a few wild high-order designs took 100 000 steps, 1.2 s each)
MAX_STEPS = 40_000

#: CPU seconds spent by worker processes on this process's starts (``workers``)
_worker_cpu = [0.0]


#: a stroke's end residual weighs the arm's self-motion at this share of the tool's speed
#: (measured, corners suite / new web-corners suite: 1.0 median 5.4 s / 7 of 8, the web
#: letter M out of budget; 0.3 5.3 s / 8 of 8; 0.1 5.8 s, max 12.7 s; none 4.8 s, the
#: web zig-zag's strokes 1 run in 5 failing)
SELF_MOTION_SHARE = 0.3


#: CPU seconds of the reference workload (:func:`machine_factor`) on the machine the budgets
#: were tuned on (sessions 1-9, an Intel Xeon VM, no longer at hand: estimated from the AMD
#: EPYC VM of session 10, 1.11e-3 s while it ran the thesis ellipse from the thesis guess 2.9 x
#: slower per evaluation, 0.695 ms against 0.239 ms)
REFERENCE_SECONDS = 3.8e-4
#: the factor is at least 1 (a faster machine keeps the budgets' CPU seconds) and at most this
MACHINE_FACTOR_MAX = 3.0
_machine = []


def machine_factor() -> float:
    """How much slower this machine simulates than the one the budgets were tuned on: the
    least CPU time of 7 runs of a reference simulation (the thesis arm, 1 s of a one-term
    model, rtol 1e-8: ~2000 evaluations of the dynamics) over REFERENCE_SECONDS, within
    [1, MACHINE_FACTOR_MAX]; measured once per process (~10 ms).  Session 10: the same code on
    a second machine, 1.4-2.9 x slower, tried less in the same CPU seconds and missed where
    the first met the bar; the budgets now buy the same work."""
    if not _machine:
        from .model import thesis_arm
        arm = thesis_arm()
        P = np.array([[10.0, 10.0, 10.0, 5.0]] * 3)
        y0 = np.concatenate([arm.theta0, arm.omega0, [0.0]]).astype(float)
        args = (y0, 1.0, np.linspace(0.0, 1.0, 21), 0, 1e-8, 1e-10, MAX_STEPS, _params(arm), P)
        _d.integrate_fourier(*args)  # (the compiled kernel loaded)
        best = math.inf
        for _ in range(7):
            c0 = time.process_time()
            _d.integrate_fourier(*args)
            best = min(best, time.process_time() - c0)
        _machine.append(min(max(best / REFERENCE_SECONDS, 1.0), MACHINE_FACTOR_MAX))
    return _machine[0]


def budget_clock() -> float:
    """The clock of the time budgets (``time_limit``, a start's cut): this
    process's CPU time (all its threads: the Jacobian's, :func:`jacobian_map`) plus
    that of its worker processes' starts, so that what is tried depends neither on
    the load of a shared machine nor on the number of workers or threads, over
    :func:`machine_factor`, so that it does not depend on the machine's speed either
    (budget seconds are the tuning machine's); reported times (``seconds``) are wall-clock."""
    return (time.process_time() + _worker_cpu[0]) / machine_factor()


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
    #: w of a residual sqrt(w) x the speed (relative to the web) at the path's end, so that
    #: the motion arrives (nearly) at rest: a stroke ending at a corner (synthesis_strokes);
    #: not part of the structural error F the strokes report (they score a copy without it)
    end_speed_weight: float = 0.0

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
        t, Y, status, _, _, _ = _d.integrate_fourier(self._y0, self.t_max, self._targets, 1,
                                                     self.rtol, self.atol, MAX_STEPS, self._prm, P)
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
        return self.residuals_many([x])[0]

    def residuals_many(self, X) -> list:
        """:meth:`residuals` of each row of X (B, size): the simulations one by one, the
        points of all of them in one pass (a finite-difference Jacobian's columns,
        :class:`_ColumnBatch`: the per-call NumPy overhead of :meth:`points` and of the
        self-motion paid once per Jacobian; the numbers of each row are those of a batch
        of one, to the bit)."""
        X = np.asarray(X, dtype=float)
        m1 = self.segments + 1
        gens = [self.generate(x)[:2] for x in X]
        live = [k for k, (t, _) in enumerate(gens) if np.isfinite(t[0])]
        fail = np.full(2 * m1 + (m1 if self.speed is not None else 0)
                       + (2 if self.end_speed_weight > 0 else 0), 1e3)
        out = [fail.copy() for _ in gens]
        if not live:
            return out
        T = np.stack([gens[k][0] for k in live])            # (B, m1)
        Y = np.stack([gens[k][1] for k in live])            # (B, m1, 2n + 1)
        # Samples never reached (the motion is too slow or stops short) are
        # taken at the last state: F stays finite and continuous there.
        ok = np.isfinite(T)
        last = m1 - 1 - np.argmax(ok[:, ::-1], axis=1)
        rows = np.arange(len(live))
        T = np.where(ok, T, T[rows, last][:, None])
        Y = np.where(ok[:, :, None], Y, Y[rows, last][:, None, :])
        p, spd = self.points(T.reshape(-1), Y.reshape(-1, Y.shape[2]))
        p, spd = p.reshape(len(live), m1, 2), spd.reshape(len(live), m1)
        if self.end_speed_weight > 0:
            sms = self._self_motion_speeds(Y[:, -1])
        for i, k in enumerate(live):
            r = (p[i] - self.desired).ravel()
            if self.speed is not None:
                r = np.concatenate([r, math.sqrt(self.speed_weight) * (spd[i] - self.speed)])
            if self.end_speed_weight > 0:
                r = np.concatenate([r, math.sqrt(self.end_speed_weight) * np.array(
                    [spd[i, -1], SELF_MOTION_SHARE * sms[i]])])
            out[k] = r
        return out

    def _self_motion_speeds(self, ys) -> list:
        """[:meth:`self_motion_speed` of each state in ``ys`` (B, 2n + 1)], in one pass."""
        n = self.arm.n
        if n <= 2:
            return [0.0] * len(ys)
        theta, omega = ys[:, :n], ys[:, n:2 * n]
        J = jacobian(self.arm, theta)
        null = omega - (np.linalg.pinv(J) @ (J @ omega[:, :, None]))[:, :, 0]
        mean_length = self.arm.lengths.mean()
        return [float(np.sqrt(v.dot(v)) * mean_length) for v in null]

    def self_motion_speed(self, y) -> float:
        """The speed of the arm's self-motion in state ``y`` (θ, ω, ...): the part of ω
        that leaves the tool still (the Jacobian's null space) times the mean link
        length (length/s; 0 for two links).  A stroke that ends with the tool at rest
        but the links still turning hands the next one a state no start begins in
        (measured: a web zig-zag's last stroke, its starts at F 6-7 ft^2 from it)."""
        return self._self_motion_speeds(np.asarray(y, dtype=float)[None, :])[0]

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
    terms: int = 1
    terms_tried: list = field(default_factory=list)
    advice: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    #: a model in strokes (robopt.synthesis_strokes): PiecewiseFourierTorque.to_dict()
    #: ({"t_start", "duration", "terms", "x"} per stroke; ``x`` is then None) and the
    #: strokes' records; empty for one Fourier model
    pieces: list = field(default_factory=list)
    strokes: list = field(default_factory=list)

    def torque_model(self):
        """The motor torque model: a FourierTorque, or a PiecewiseFourierTorque in strokes."""
        from .torque import model_from_record
        return model_from_record({"pieces": self.pieces, "x": self.x}, self.arm.n)

    @property
    def segments(self) -> int:
        return int(self.desired.shape[0] - 1)

    def to_dict(self, path=None) -> dict:
        """The JSON record of the result (docs/synthesis.md): units from the arm;
        ``path`` the desired path's file name (or a label), recorded as given
        (the key is left out when None, for the caller to fill)."""
        from .analysis import torque_names
        arm = self.arm
        return {
            "x": self.x, "structural_error": self.structural_error, "initial_error": self.initial_error,
            "position_rms": self.position_rms,
            "desired": self.desired, "generated": self.generated, "times": self.times,
            "speeds": self.speeds,
            "seconds": self.seconds, "converged": self.converged, "message": self.message,
            "nfev": self.nfev, "segments": self.segments, "terms": self.terms,
            **({} if path is None else {"path": path}),
            "torque_names": torque_names(arm.n),
            "start_ik": self.start_ik, "theta0_deg": np.degrees(arm.theta0),
            "starts": [dict(s) for s in self.starts],
            "violations": self.violations, "reached": self.reached,
            "terms_tried": [dict(k) for k in self.terms_tried],
            "advice": list(self.advice),
            "warnings": list(self.warnings),
            "model": "strokes" if self.pieces else "fourier",
            **({"pieces": [dict(p) for p in self.pieces],
                "strokes": [{k: v for k, v in s.items() if k != "violations"} for s in self.strokes]}
               if self.pieces else {}),
            "units": {"length": arm.unit_names["length"], "torque": arm.unit_names["torque"],
                      "time": "s", "frequency": "rad/s"},
        }


def thesis_guess(n: int, terms: int = 1) -> np.ndarray:
    """The thesis's initial guess pattern: 8 × 10., 4 × 5. for n = 3, K = 1
    (amplitudes and frequencies 10, the last motor 5), generalised."""
    x = np.full((n, 1 + 3 * terms), 10.0)
    x[-1] = 5.0
    return x.ravel()


#: threads that evaluate the columns of a finite-difference Jacobian (the compiled
#: integrator releases the GIL): ``ROBOPT_THREADS`` sets it, default this many (serial, at
#: most the machine's cores); 1 inside worker processes (``workers``), whose
#: starts already share the cores.  The Jacobian is the same numbers in any case: each
#: column is its own simulation.  Not the default (measured, session 9, 2-core VM): 2 threads
#: took the rounded triangle in cm from 17.7-21.9 s to 14.2-14.9 s wall, but the corners
#: suite's 10-vertex star, whose strokes' simulations are short, from 3.3-3.5 s to
#: 4.3-4.7 s wall and 5.6-6.1 s of CPU, which the CPU-time budgets count
JACOBIAN_THREADS = 1
_thread_pool = {"pid": None, "pool": None, "threads": 1, "worker": False}


def jacobian_threads() -> int:
    """The number of threads for a Jacobian's columns in this process."""
    if _thread_pool["worker"]:
        return 1
    env = os.environ.get("ROBOPT_THREADS", "").strip()
    if not env:
        return max(1, min(JACOBIAN_THREADS, os.cpu_count() or 1))
    try:
        threads = int(env)
    except ValueError:
        threads = 0
    if not 1 <= threads <= 64:
        raise InputError("ROBOPT_THREADS", env, "a whole number of threads from 1 to 64 "
                         "(1: the Jacobian's columns one after another)", source="environment")
    return threads  # (asked for: as many, whatever the cores)


def jacobian_map():
    """A map-like callable that evaluates a Jacobian's columns in threads (SciPy's
    ``workers``), or None for serial evaluation; one pool per process (a forked
    child builds its own)."""
    threads = jacobian_threads()
    if threads <= 1:
        return None
    pid = os.getpid()
    if _thread_pool["pid"] != pid or _thread_pool["threads"] != threads:
        from concurrent.futures import ThreadPoolExecutor
        _thread_pool.update(pid=pid, threads=threads,
                            pool=ThreadPoolExecutor(max_workers=threads, thread_name_prefix="robopt-jac"))
    return _thread_pool["pool"].map


class _OutOfTime(Exception):
    """A start's time budget is spent (caught in synthesize_problem)."""


class _Reached(_OutOfTime):
    """A start's error meets STOP_SHARE of its target (caught in _least_squares: a normal
    stop, not cut short)."""


#: ftol of ``polish``: a polished start iterates on past the target (see _Tracker.stop_below)
POLISH_FTOL = 1e-8
#: a start ends at the first design whose error is this share of its target (the order
#: climb's is at most issue #12's bar, 1e-3 ft^2: measured, ending at the target itself the
#: thesis ellipse stopped at F 7.6e-4, just under it; a stroke's target is its share of the
#: whole path's error, and it ends there: synthesis_strokes.STROKE_STOP_SHARE)
STOP_SHARE = 0.25


@dataclass
class _Tracker:
    problem: SynthesisProblem
    progress: object = None
    start: float = 0.0
    nfev: int = 0
    iteration: int = 0
    best: float = math.inf
    stage: str = ""
    best_x: np.ndarray | None = None
    stop_at: float | None = None  # budget-clock time at which this start is cut short
    start_best: float = math.inf
    start_e0: float = math.inf  # the start's initial error
    hopeless_at: float | None = None  # budget-clock time of the start's progress check
    floor: float = 0.0  # the error that is good enough: progress is the share of e0 - floor gained
    #: the start ends at the first design whose error is at most this (STOP_SHARE x its
    #: target), unless polishing.  Why: Levenberg-Marquardt's walk on past the target down a
    #: flat valley is chaotic — the thesis ellipse from the thesis guess took 2178 evaluations to F 2.8e-7
    #: on one machine, 246-1422 (F 3e-5-5e-7) with the guess moved by 1e-15-1e-12 — and
    #: what it costs decided, through the CPU budgets, what was tried after it
    stop_below: float | None = None
    # the Jacobian's columns are evaluated in threads (jacobian_map): the bookkeeping
    # below is done under this lock, the simulation outside it
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def _check_time(self):
        """_OutOfTime when the start is cut short (called under the lock): its budget is
        spent, or (a hopeless trajectory) after HOPELESS_SECONDS it has not even halved its
        gap to the good error (a warm start near it is not cut for lacking room to halve
        its error)."""
        if self.stop_at is not None and self.best_x is not None:
            now = budget_clock()
            if now > self.stop_at or (
                    self.hopeless_at is not None and now > self.hopeless_at
                    and self.start_e0 > self.floor
                    and self.start_best - self.floor > HOPELESS_RATIO * (self.start_e0 - self.floor)):
                raise _OutOfTime()

    def residuals(self, x, report: str | None = None):
        """The residuals at x, counted and kept if best; with ``report`` (a label) the
        progress is reported every x.size + 1 evaluations (one Jacobian's worth)."""
        with self.lock:
            self._check_time()
            self.nfev += 1
            count = self.nfev
        r = self.problem.residuals(x)
        with self.lock:
            self._keep(x, r, count, report)
        return r

    def _keep(self, x, r, count, report):
        """The bookkeeping of the ``count``-th evaluation, r at x (under the lock): the
        best errors and design, the progress report, the stop at the target."""
        e = float(r @ r)
        if e < self.best:
            self.best = e
        if e <= self.start_best:
            self.start_best, self.best_x = e, np.array(x, dtype=float)
        if report is not None and count % (np.size(x) + 1) == 0:
            self.report(report)
        if self.stop_below is not None and e <= self.stop_below:
            raise _Reached()

    def residuals_many(self, xs, report: str | None = None):
        """:meth:`residuals` of each x in turn, the same bookkeeping in the same order, the
        residuals computed together (:meth:`SynthesisProblem.residuals_many`): the time is
        checked once before them (a Jacobian's columns are one unit of work), a stop at
        the target raised at the same column as one by one."""
        xs = [np.asarray(x, dtype=float) for x in xs]
        if not xs:
            return []
        with self.lock:
            self._check_time()
        rs = self.problem.residuals_many(xs)
        with self.lock:
            for x, r in zip(xs, rs):
                self.nfev += 1
                self._keep(x, r, self.nfev, report)
        return rs

    def report(self, label=""):
        self.iteration += 1
        if self.progress:
            text = f"{self.stage}{' ' + label if label else ''}"
            self.progress(self.iteration, self.best, time.perf_counter() - self.start, text)


class _ColumnBatch:
    """SciPy's ``workers`` map for a finite-difference Jacobian's columns: ``fun`` (SciPy's
    wrapper of :meth:`_Tracker.residuals`) is not called one column at a time; the tracker
    evaluates them together (:meth:`_Tracker.residuals_many`, bit for bit the same
    numbers; measured: a 21-column Jacobian 7.0 -> 4.0 ms, the rest the simulations)."""

    def __init__(self, tracker):
        self.tracker = tracker

    def __call__(self, fun, iterable):
        return self.tracker.residuals_many(list(iterable), "")


def _least_squares(tracker, x0, max_nfev, xtol, ftol):
    # MINPACK's Levenberg–Marquardt: on the thesis ellipse it needs ~350
    # evaluations where trust-region reflective needs ~5000 (docs/decisions.md).
    # ftol is the relative reduction of F per iteration below which it stops.
    def fun(x):
        return tracker.residuals(x, "")
    pmap = jacobian_map()
    kw = {"workers": pmap if pmap is not None else _ColumnBatch(tracker)}
    try:
        res = least_squares(fun, x0, method="lm", diff_step=1e-7, xtol=xtol, ftol=ftol,
                            gtol=1e-12, max_nfev=max_nfev, **kw)
    except _Reached:  # (the start met STOP_SHARE of its target: stopped normally)
        return tracker.best_x, float(tracker.start_best), True
    return res.x, float(2 * res.cost), res.status > 0


def _lm_start(problem, g, max_nfev, xtol, ftol, start_seconds, floor=0.0, stop_below=None):
    """One start's unconstrained phase (run in a worker process with ``workers``):
    (x, e, ok, cut_short, cpu seconds).  The same computation as in the serial
    loop; a start cut short keeps the best design it evaluated."""
    c0, w0 = time.process_time(), time.perf_counter()
    tracker = _Tracker(problem)
    # the budget clock of this (forked) process: its CPU plus the inherited offset
    tracker.stop_at = None if start_seconds is None else budget_clock() + start_seconds
    tracker.hopeless_at = None if start_seconds is None else budget_clock() + HOPELESS_SECONDS
    tracker.start_e0, tracker.floor, tracker.stop_below = problem.error(g), floor, stop_below
    try:
        x, e, ok = _least_squares(tracker, g, max_nfev, xtol, ftol)
        cut = False
    except _OutOfTime:
        x, e, ok, cut = tracker.best_x, math.nan, False, True
    return x, e, ok, cut, time.process_time() - c0, tracker.nfev, time.perf_counter() - w0


def _lm_batches(problem, guesses, pool, workers, max_nfev, xtol, ftol, start_seconds, floor=0.0,
                stop_below=None):
    """Yield (label, g, precomputed) per start: with a pool, the unconstrained
    phases of ``workers`` starts at a time run in the worker processes and
    ``precomputed`` is their (x, e, ok, cut, cpu, nfev, wall seconds); without, None."""
    it = iter(guesses)
    while True:
        batch = []
        for label, g in it:
            batch.append((label, np.asarray(g, dtype=float)))
            if pool is None or len(batch) >= workers:
                break
        if not batch:
            return
        if pool is None or any(g.size != problem.size for _, g in batch):
            for label, g in batch:
                yield label, g, None
            continue
        futures = [pool.submit(_lm_start, problem, g, max_nfev, xtol, ftol, start_seconds, floor,
                               stop_below)
                   for _, g in batch]
        results = [f.result() for f in futures]
        for (label, g), res in zip(batch, results):
            yield label, g, res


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
            r = tracker.residuals(z, "equality")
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


def _violated(problem, x) -> bool:
    """True if a torque or angle bound is violated at x (checked on the fine grid)."""
    if problem.torque_max is None and problem.theta_min is None and problem.theta_max is None:
        return False
    return any(v > 1e-9 for k, v in problem.violations(x).items() if k in ("torque", "theta_rad"))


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
                       ftol: float = 1e-2, stage: str = "", events=None,
                       deadline: float | None = None,
                       start_seconds: float | None = None,
                       cut_ok: float | None = None, pool=None, workers: int = 1,
                       target_error=None, stop_share: float = STOP_SHARE) -> SynthesisResult:
    """Minimise the structural error from each guess in turn; keep the best.

    ``guesses`` is an iterable of (label, x), consumed lazily.  Stops early once
    ``target`` (a structural error) is reached, or before a new start once
    this process's CPU time passes ``deadline``; one start is cut short after
    ``start_seconds`` (its best design kept; it counts as converged if its
    error is at most ``cut_ok``, default ``target``).  ``progress(iteration, error,
    elapsed_s, label)`` is called during each optimisation (label prefixed by
    ``stage``), ``events(dict)`` before and after each start (docs/synthesis.md).
    ``pool`` (a ``concurrent.futures`` executor of processes) with ``workers`` > 1
    runs the unconstrained phases of ``workers`` starts at a time there (no
    ``progress`` during them); the starts are then taken in order exactly as in
    the serial loop, so the result is the same (up to the CPU-time budgets).
    ``target_error(x)``: the error compared with ``target`` (default: this
    problem's; an order solved on finer segments passes the user's points' error).
    ``stop_share``: each start ends at its first design whose error (this problem's, an
    upper bound of ``target_error``) is at most this share of ``target``, unless polishing
    (``ftol`` <= POLISH_FTOL: :attr:`_Tracker.stop_below`).
    """
    t0 = time.perf_counter()
    tracker = _Tracker(problem, progress, t0, stage=stage)
    starts, best = [], None
    initial = None
    good = cut_ok if cut_ok is not None else target
    tracker.floor = good
    best_feasible, deferred = None, []

    def keep(x, e, ok):
        nonlocal best, best_feasible
        feasible = not (problem.has_constraints() and _violated(problem, x))
        if feasible and (best_feasible is None or e < best_feasible):
            best_feasible = e
        if best is None or (feasible, -e) > (best[3], -best[1]):
            best = (x, e, ok, feasible)
        return feasible

    # each start ends once its error is STOP_SHARE of the target (not when polishing:
    # _Tracker.stop_below)
    stop_below = None if target is None or ftol <= POLISH_FTOL else stop_share * target
    batches = _lm_batches(problem, guesses, pool if workers > 1 else None, workers, max_nfev, xtol,
                          ftol, start_seconds, good, stop_below)
    pending_cpu = 0.0  # CPU of worker starts taken so far from the current results
    for index, (label, g, pre) in enumerate(batches, 1):
        if pre is not None:
            # serial order: this start would begin after the ones before it
            _worker_cpu[0] += pending_cpu
            pending_cpu = pre[4]
        if best is not None and deadline is not None and budget_clock() > deadline:
            break
        g = np.asarray(g, dtype=float)
        if g.size != problem.size:
            raise InputError("guess", f"{g.size} values", f"needs {problem.size} values "
                             f"({problem.arm.n} motors x (1 + 3 x {problem.terms} terms))")
        ts = time.perf_counter()
        if events:
            events({"event": "start", "terms": problem.terms, "index": index, "label": label,
                    "stage": stage, "elapsed": ts - t0})
        tracker.stage = f"{stage}start {index} ({label})"
        e0 = problem.error(g)
        if initial is None:
            initial = e0
        tracker.start_best, tracker.best_x, tracker.start_e0 = math.inf, None, e0
        tracker.stop_at = None if start_seconds is None else budget_clock() + start_seconds
        if tracker.stop_at is not None and deadline is not None:
            # a start begun near the end of the budget is cut DEADLINE_GRACE after it
            # (the wall time of the command stays near the budget)
            now = budget_clock()
            tracker.stop_at = min(tracker.stop_at, max(deadline, now) + DEADLINE_GRACE)
        tracker.hopeless_at = None if start_seconds is None else budget_clock() + HOPELESS_SECONDS
        tracker.stop_below = stop_below
        cut = False
        try:
            if pre is None:
                x, e, ok = _least_squares(tracker, g, max_nfev, xtol, ftol)
            else:
                x, e, ok, cut, _, worker_nfev, worker_wall = pre
                ts -= worker_wall  # the start's seconds: its wall time in the worker
                tracker.nfev += worker_nfev
                if cut:
                    raise _OutOfTime()
            # the constrained phases are never cut short, nor end at the target
            tracker.stop_at = tracker.hopeless_at = tracker.stop_below = None
            if problem.has_equalities():
                x, e, ok = _augmented_lagrangian(tracker, problem, x, max_nfev, xtol, ftol, 0.5 * EQ_TOL)
            if _violated(problem, x):
                # the constrained phase (slow) only for a start that can beat the
                # best feasible design so far; the others are kept for the end
                bar = best_feasible if best_feasible is not None else good
                if bar is not None and e > bar:
                    deferred.append((e, label, x))
                else:
                    x, e, ok = _slsqp(tracker, problem, x, 200)
        except _OutOfTime:
            # the budget is spent: the best design this start evaluated (its error
            # is re-computed below); it counts as stopped normally only at the target
            x = tracker.best_x if pre is None else pre[0]
            e = problem.error(x)
            # (on finer segments: or the user's points meet the target)
            ok = bool(good is not None and e <= good or target is not None and target_error is not None
                      and target_error(x) <= target)
            cut = True
        tracker.stop_at = tracker.hopeless_at = tracker.stop_below = None
        feasible = keep(x, e, ok)
        seconds = time.perf_counter() - ts
        starts.append({"guess": label, "terms": problem.terms, "segments": problem.segments,
                       "initial_error": e0, "error": e, "seconds": seconds, "cut_short": cut,
                       "feasible": feasible, "x": x.tolist()})
        if events:
            events({"event": "done", "terms": problem.terms, "index": index, "label": label,
                    "stage": stage, "initial_error": e0, "error": e, "seconds": seconds,
                    "elapsed": time.perf_counter() - t0})
        if target is not None and best[3] and (
                best[1] if target_error is None else target_error(best[0])) <= target:
            break
    _worker_cpu[0] += pending_cpu
    if best is None:
        raise InputError("guess", "none", "at least one starting design is needed")
    if not best[3] and deferred:
        # no feasible design yet: the constrained phase from the best deferred start
        e_u, label, xu = min(deferred, key=lambda d: d[0])
        ts = time.perf_counter()
        x, e, ok = _slsqp(tracker, problem, xu, 200)
        feasible = keep(x, e, ok)
        starts.append({"guess": f"{label} (constrained phase)", "terms": problem.terms,
                       "segments": problem.segments, "initial_error": e_u, "error": e,
                       "seconds": time.perf_counter() - ts, "cut_short": False,
                       "feasible": feasible, "x": x.tolist()})
    x, e, ok, _ = best
    return regenerate(problem, x, ok, seconds=time.perf_counter() - t0, nfev=tracker.nfev,
                      initial_error=float(initial), starts=starts)


def regenerate(problem: SynthesisProblem, x, ok: bool = True, **fields) -> SynthesisResult:
    """The result of design ``x`` on ``problem``, everything re-generated from x:
    the motion, its points, times, speeds, structural error and bound violations;
    converged if the optimiser stopped normally (``ok``), the motion covers the
    path and every bound holds.  ``fields`` fill the result's other fields."""
    x = np.asarray(x, dtype=float)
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
    # the reported error is that of the reported (re-generated) points
    e = problem.error(x)
    fields.setdefault("seconds", 0.0)
    fields.setdefault("nfev", 0)
    fields.setdefault("initial_error", e)
    return SynthesisResult(x=x, structural_error=e, desired=problem.desired, generated=p,
                           times=t[ok_pts], speeds=spd, converged=converged, message=msg,
                           violations=viol, reached=bool(reached), arm=problem.arm,
                           terms=problem.terms, **fields)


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
    from .synthesis_starts import stop_timing
    t, s, sd, sdd = stop_timing(table.total, [], lap, samples)  # one piece: the cycloidal law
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


CONTINUATION_STARTS = 3  # the best starts of m segments re-solved on 2m
RANK_TERMS = 2  # the exact motions are ranked by the error of a fit of this many terms
FIRST_STARTS = 3  # automatic order, pass 1: fresh starts per order after the warm ones
ORDER_TOL_FACTOR = 16  # the order stops rising at this x the target (rms 4 x accept), <= 1e-3 ft^2
TIME_LIMIT = 10.0  # s of CPU: no new start or order after this (default); None: no limit
HOPELESS_SECONDS = 0.5  # s of CPU: a start that has not halved its error by then ...
HOPELESS_RATIO = 0.5  # ... (best <= this x its initial error) is cut short
START_SECONDS = 2.5  # s of CPU: one start is cut short after max(this, time_limit / 4)
DEADLINE_GRACE = 1.0  # s of CPU: ... and at most this long after the budget's end
MAX_TERMS = 6  # the automatic model order tries K = 1 .. MAX_TERMS
ACCEPT_FT2 = 1e-3  # ft^2: issue #12's bar; a converged result above it carries a warning
#: paths with many corners (issue #12, corners12; absolute paths with at least
#: SWEEP_CORNERS corners, synthesis_starts.path_corners): the automatic order goes up to
#: CORNER_MAX_TERMS; after pass 1's order SWEEP_AFTER the orders SWEEP_ORDERS are tried
#: from the fits of the first SWEEP_STARTS smooth stand-in motions; the default budget
#: grows by CORNER_SECONDS per corner, at most CORNER_SECONDS_MAX
SWEEP_CORNERS = 3
CORNER_MAX_TERMS = 10
SWEEP_AFTER = 3
SWEEP_ORDERS = (8, 10, 6, 9, 7)
#: on a path with SWEEP_CORNERS or more corners whose longest stroke is at most this share
#: of its length the strokes come before the sweep (short strokes, one model each, beat
#: the single model); with a longer stroke — the SVG slot's first, 56 % of the path in lines
#: and a half circle, took 6 s for 9e-4 ft^2 — the sweep comes first, the strokes after
#: the whole search
STROKES_FIRST_LONGEST = 0.35
#: ... and with STROKES_EARLY_SHARP or more corners that turn by SHARP_DEG or more, right
#: after K = STROKES_EARLY_AFTER: the tool must stop dead at each, which no model of the
#: first orders follows (the suites: no path with 6 such corners met the bar by K = 3)
STROKES_EARLY_SHARP = 6
SHARP_DEG = 60.0
STROKES_EARLY_AFTER = 2
SWEEP_STARTS = 2
#: a smooth path (no corners) with BENDS_MIN to BENDS_MAX bends (synthesis_starts.path_bends:
#: a wave's crests) is synthesised in strokes that rest at them after K = 1 (measured: a fine
#: wave, 8 periods of 0.03 ft over 0.8 ft, 15 bends: one model up to K = 6 F 0.011 ft^2, exit
#: 1, with 40 or 64 segments too; in 16 strokes F 6.5e-6 in 8.6 s; after K = 2 15 s). More
#: bends than BENDS_MAX are noise (a digitised sketch: the failure advice says it wiggles)
BENDS_MIN = 8
BENDS_MAX = 24
#: ... but only once K = 1 missed the bar by this factor or more (the fine wave at K = 1: 31 x,
#: a 5-wave seam 19 x); nearer, the strokes wait as the fallback, as with fewer bends (session
#: 8: a freehand loop digitised with 0.5 mm of noise, 9 bends, K = 1 at 1.9 x the bar: its
#: strokes ran 13 s and missed, leaving K = 2 no budget, exit 1; K = 2 meets it in 1 s)
BENDS_FAR = 5.0
CORNER_SECONDS = 0.5
CORNER_SECONDS_MAX = 4.0


def worker_pool(workers: int):
    """A process pool of ``workers`` for the starts (None for 1): forked where the
    platform has it (the children inherit the loaded, compiled integrator;
    nothing is re-imported), else spawned."""
    if workers <= 1:
        return None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_mark_worker)


def _mark_worker():
    # a worker process's Jacobians are serial: its starts already share the cores
    _thread_pool["worker"] = True


def _order_of(size: int, n: int) -> int | None:
    k, r = divmod(size // n - 1, 3) if size % n == 0 and size // n >= 4 else (None, 1)
    return k if r == 0 else None


@dataclass
class SynthesisSetup:
    """What every order's problem shares (built once per synthesize call)."""
    arm: Arm
    path: object
    table: object
    segments: int
    web: bool
    moved: bool
    kw: dict
    motions: dict = field(default_factory=dict)  # exact motions per kind, fitted per K
    #: the torque the exact motions' laps are timed for without motor bounds (the thesis
    #: guess's scale, the design's torque unit); the web's strokes raise it to keep pace
    peak: float = 20.0

    def exact_motions(self, kind, tmax):
        """The exact motions of one kind of start, computed once: "stops" / "natural"
        (:func:`robopt.synthesis_starts.resolved_motions`), "planned"
        (:func:`robopt.synthesis_starts.planned_motions`)."""
        from .synthesis_starts import planned_motions, resolved_motions, stand_in_motions
        v0 = self.arm.web_speed if self.web else 0.0
        if kind not in self.motions:
            self.motions[kind] = (planned_motions(self.arm, self.table, self.table.total, tmax,
                                                  peak=self.peak)
                                  if kind == "planned" else
                                  stand_in_motions(self.arm, self.path, self.kw["desired"], tmax,
                                                   peak=self.peak, web_speed=v0)
                                  if kind == "stand-in" else
                                  resolved_motions(self.arm, self.path, self.table, tmax, peak=self.peak,
                                                   kind=kind, web_speed=v0))
        return self.motions[kind]

    def ranked_motions(self, tmax):
        """Every exact motion of the automatic starts (:meth:`exact_motions`: rests at
        corners or rest to rest, the path's own timing, planned motions), ranked by
        their Fourier content: the relative rms error of a ``RANK_TERMS``-term fit
        of their torques, least first — the motion the torque model can follow best
        is tried first at every order (on a path with corners, the motions that
        rest there before the others; on the moving web the planned ones first, or
        with corners the two kinds alternately)."""
        from .synthesis_starts import fit_error, path_corners
        if "ranked" not in self.motions:
            corners = path_corners(self.table).size > 0
            # groups in turn, each ranked; an "interleave" group alternates its kinds
            if self.web and corners:
                # on the fabric both win somewhere (suites: the zig-zag from a planned
                # motion in 1.9 s CPU, 9.1 s resting first; the probe's square resting
                # first in 5.2 s, not in 10 s planned first): alternate them
                groups = [("interleave", ["stops", "planned", "stand-in"])]
            elif self.web:
                # measured on the suites' web paths: the planned motions (constant speed
                # relative to the fabric) finish them sooner than the resolved ones
                groups = [("rank", ["planned"]), ("rank", ["stops", "natural"])]
            elif corners:
                # the planned motions pass the corners at speed: their joint rates jump
                # there, the torque impulse is not in the samples, so their fits only
                # come after the motions that rest at the corners
                # the smooth stand-in through the points (corners cut) alternates with them:
                # on a hexagon whose corners fall between the points it starts 10x closer
                groups = [("interleave", ["stops", "stand-in"]), ("rank", ["planned"])]
            else:
                groups = [("rank", ["stops", "natural", "planned"])]
            ranked = []
            for how, kinds in groups:
                lists = []
                for kind in kinds:
                    scored = [(fit_error(t, T, RANK_TERMS), label, t, T)
                              for label, t, T in self.exact_motions(kind, tmax)]
                    lists.append(sorted(scored, key=lambda m: m[0]))
                if how == "rank":
                    merged = sorted((m for lst in lists for m in lst), key=lambda m: m[0])
                else:
                    merged = [m for tier in itertools.zip_longest(*lists) for m in tier if m is not None]
                ranked += [(label, t, T) for _, label, t, T in merged]
            self.motions["ranked"] = ranked
        return self.motions["ranked"]


def order_problem(setup: SynthesisSetup, terms: int, segments: int | None = None) -> SynthesisProblem:
    m = segments or setup.segments
    desired = setup.table.equal_arc(m)[0] if m != setup.segments else setup.kw["desired"]
    kw = {k: v for k, v in setup.kw.items() if k != "desired"}
    return SynthesisProblem(arm=setup.arm, desired=desired, length=setup.table.total, terms=terms,
                            web=setup.web, **kw)


def order_guesses(setup, terms, user, warm, auto, starts, seed, tmax, planned_only=False, skip=()):
    """The starts of one order, lazily: user's, warm starts from the order below,
    the exact motions' fits (:meth:`SynthesisSetup.ranked_motions`), today's automatic
    rest-to-rest fits, thesis pattern, random; labels in ``skip`` left out."""
    from .synthesis_starts import fitted_guesses
    seen = []
    skip = set(skip)

    def fresh(g, label=None):
        if label in skip:
            return False
        g = np.asarray(g, dtype=float)
        if any(g.shape == h.shape and np.allclose(g, h) for h in seen):
            return False
        seen.append(g)
        return True
    n = setup.arm.n
    for label, g in list(user) + list(warm):
        # by value only: a warm start rebuilt from an improved design keeps its label
        if np.asarray(g).size == fourier_size(n, terms) and fresh(g):
            yield label, g
    if auto:
        motions = [m for m in setup.ranked_motions(tmax) if m[0] not in skip]
        for label, g in fitted_guesses(motions, terms):
            if fresh(g, label):
                yield label, g
        if not setup.web and not planned_only:
            for label, g in automatic_guesses(setup.arm, setup.table, terms, tmax):
                if fresh(g, label):
                    yield label, g
    for label, g in ([] if planned_only else default_guesses(n, terms, starts, seed)):
        if fresh(g, label):
            yield label, g


def _sweep_guesses(setup, terms, tmax):
    """The corner sweep's starts at order ``terms``: the fits of the first
    ``SWEEP_STARTS`` smooth stand-in motions (:meth:`SynthesisSetup.ranked_motions`)."""
    from .synthesis_starts import STAND_IN_LABEL, fitted_guesses
    stand = [m for m in setup.ranked_motions(tmax) if m[0].startswith(STAND_IN_LABEL)]
    yield from fitted_guesses(stand[:SWEEP_STARTS], terms)


def _solve_order(setup, terms, guesses, *, target, progress, events, ftol, cont, deadline,
                 start_seconds=None, cut_ok=None, pool=None, workers=1):
    """One model order: the starts in turn, then (if still above target) the
    continuation — the same starts on 2m segments, their best as a start on m."""
    stage = f"K={terms} "
    user_m = setup.segments
    m = solve_segments(setup.arm.n, terms, user_m, setup.kw["speed"] is not None)
    problem = order_problem(setup, terms, m)
    par = dict(pool=pool, workers=workers)
    if m != user_m:
        # the order is solved on m = j N segments (the user's N points among them),
        # so that its design variables are well determined; the tolerance of a cut start
        # scales with the points, the target is met on the user's points themselves
        # (a subset: their error is at most the m points')
        stage = f"K={terms} {m} segments "
        scale = (m + 1) / (user_m + 1)
        cut_ok = None if cut_ok is None else cut_ok * scale
        par["target_error"] = order_problem(setup, terms).error
    result = synthesize_problem(problem, guesses, progress=progress, target=target, ftol=ftol,
                                stage=stage, events=events, deadline=deadline,
                                start_seconds=start_seconds, cut_ok=cut_ok, **par)
    result = _restarted(problem, result, target=target, deadline=deadline, progress=progress,
                       ftol=ftol, stage=stage, events=events, start_seconds=start_seconds,
                       cut_ok=cut_ok, target_error=par.get("target_error"))
    if (result.structural_error > target and m < 40 and cont
            and (deadline is None or budget_clock() < deadline)):
        top = sorted(result.starts, key=lambda d: d["error"])[:CONTINUATION_STARTS]
        seeds = [(f"{d['guess']} (its {m}-segment optimum)", np.array(d["x"])) for d in top]
        finer = synthesize_problem(order_problem(setup, terms, 2 * m), seeds, progress=progress,
                                   ftol=ftol, stage=f"{stage}{2 * m} segments ", events=events,
                                   deadline=deadline, start_seconds=start_seconds, cut_ok=cut_ok,
                                   **par)
        again = synthesize_problem(problem, [(f"from {2 * m} segments", finer.x)],
                                   progress=progress, ftol=ftol, stage=stage, events=events,
                                   start_seconds=start_seconds, cut_ok=cut_ok)
        result = _merged(result, again, finer)
    if m != user_m:
        # reported on the user's N segments, re-generated from the design
        ok = result.message != "the optimiser stopped before convergence"
        result = regenerate(order_problem(setup, terms), result.x, ok, seconds=result.seconds,
                            nfev=result.nfev, initial_error=result.initial_error, starts=result.starts)
    return result


def _restarted(problem, result, *, target, deadline, target_error=None, **kw):
    """``result`` (a solve of ``problem``) if it meets ``target`` (on ``target_error``,
    default the problem's error), else its best design restarted from where it stopped
    (a fresh trust region), up to RESTARTS times while a restart gains RESTART_GAIN and
    was not cut short; ``kw``: :func:`synthesize_problem`'s other keywords."""
    met = target_error or problem.error
    for _ in range(RESTARTS if not problem.has_constraints() else 0):
        if (result.x is None or met(result.x) <= target
                or (deadline is not None and budget_clock() > deadline)):
            break
        again = synthesize_problem(problem, [("the best so far, restarted", result.x)], target=target,
                                   deadline=deadline, target_error=target_error, **kw)
        gain = 1.0 - again.structural_error / result.structural_error if result.structural_error > 0 else 0.0
        result = _merged(result, again)
        if gain < RESTART_GAIN or again.starts[-1]["cut_short"]:
            break  # (a restart cut short was crawling: the next would crawl on)
    return result


def _merged(result, again, *between):
    """The better of an order's ``result`` and a further solve ``again`` of the same
    problem (``between``: solves of other problems in the middle, e.g. on finer segments),
    carrying all their starts, seconds and evaluations; ``again`` is the one updated."""
    again.starts = result.starts + [d for r in between for d in r.starts] + again.starts
    again.initial_error = result.initial_error
    again.seconds += result.seconds + sum(r.seconds for r in between)
    again.nfev += result.nfev + sum(r.nfev for r in between)
    if again.structural_error < result.structural_error:
        return again
    result.starts, result.seconds, result.nfev = again.starts, again.seconds, again.nfev
    return result


#: an order's best start that stopped above the target is restarted from where it stopped
#: (Levenberg-Marquardt's trust region afresh), up to RESTARTS times while each restart
#: lowers its error by RESTART_GAIN or more and was not cut short (measured, session 8: the 36-gon's K = 2 start
#: stopped by ftol at F 1.22 or at 3e-6 from one start point, the trajectory turning on an
#: ulp — MINPACK's sums depend on the arrays' memory alignment; restarted, 1.22 -> 1.16 ->
#: 2.8e-6)
RESTARTS = 3
RESTART_GAIN = 0.01


#: an order is solved on enough segments that its residuals number at least
#: this many times its design variables (a multiple of the user's segments)
FINE_RATIO = 1.2


def solve_segments(n: int, terms: int, segments: int, speed: bool = False) -> int:
    """The segments an order of ``terms`` Fourier terms is solved on: the user's
    N, or the least multiple j N whose residuals (2 or 3 per point) number at
    least ``FINE_RATIO`` x the n (1 + 3 K) design variables (at most 500)."""
    per = 3 if speed else 2
    need = FINE_RATIO * fourier_size(n, terms)
    j = 1
    while per * (j * segments + 1) < need and j * segments < 500:
        j += 1
    return min(j * segments, 500) if j > 1 else segments


#: amplitudes of the warm start's new term, relative to the motor's largest one,
#: tried in turn until the structural error is at most WARM_GROWTH x the design's own
WARM_AMPLITUDES = (0.02, 2e-3, 2e-4)
WARM_GROWTH = 2.0


def warm_starts(setup, best: SynthesisResult):
    """Starts of order K + 1 from the best design of order K (synthesis_starts):
    the new term as large as it can be without more than doubling the error
    (the motion can be very sensitive to a new frequency)."""
    from .synthesis_starts import extend_design, residual_frequency
    n, K = setup.arm.n, best.terms
    problem = order_problem(setup, K + 1, solve_segments(n, K + 1, setup.segments,
                                                    setup.kw["speed"] is not None))
    base = problem.error(extend_design(best.x, n, K, 1.0, amplitude=0.0))

    def sized(b):
        for amp in WARM_AMPLITUDES:
            x = extend_design(best.x, n, K, b, amplitude=amp)
            if problem.error(x) <= WARM_GROWTH * base:
                break
        return x
    out = []
    m1 = best.generated.shape[0]
    if m1 >= 4 and best.times.size >= 4:
        R = best.desired[:m1] - best.generated
        b = residual_frequency(best.times[:m1], R)
        out.append((f"K={K} best + a term at the residual's frequency {b:.3g} rad/s", sized(b)))
    P = np.asarray(best.x).reshape(n, 1 + 3 * K)
    harmonic = 2.0 * np.abs(P[:, 2])
    out.append((f"K={K} best + a term at twice each motor's first frequency", sized(harmonic)))
    return out


def synthesize(arm: Arm, path, *, segments: int = 20, terms: int | None = None, guess=None,
               speed: float | None = None, speed_weight: float = 1.0, starts: int = 3,
               seed: int = 0, torque_max=None, use_angle_bounds: bool = True,
               accept: float = 0.01, progress=None, t_max: float | None = None,
               rtol: float = 1e-8, polish: bool = False, tolerance: float = 0.1,
               auto: bool = True, end_point: bool = False, max_terms: int | None = None,
               events=None, time_limit: float | str | None = "auto", workers: int = 1,
               strokes: bool = True, _continue: bool = True) -> SynthesisResult:
    """Synthesise Fourier torque models that make the end effector trace ``path``.

    Parameters
    ----------
    arm : the design; the motion starts at rest in its initial configuration,
        moved onto the path's start by inverse kinematics if needed (reported
        in ``result.start_ik``).
    path : a :class:`robopt.paths.Path`; traced on the moving web if
        ``path.frame == "web"``.
    segments : m equal-arc-length segments.
    terms : K Fourier terms per motor, fixed; ``None`` (default): the model
        order is automatic — K = 1, 2, ... ``max_terms`` until the structural
        error reaches the target (``accept``), each order warm-started from the
        best design of the order below (``result.terms_tried``).
    guess : a design vector to start from (tried first; with automatic order at
        the order its size gives); then, with ``auto``, the fits of exact motions
        along the path, ranked by their Fourier content (:meth:`SynthesisSetup.ranked_motions`:
        :func:`robopt.synthesis_starts.resolved_motions`, resting at corners or on
        the path's own timing, and :func:`robopt.synthesis_starts.planned_motions`), the automatic
        rest-to-rest starts (:func:`automatic_guesses`), the thesis's pattern and
        seeded multi-starts (``starts``, ``seed``).
    speed, speed_weight : a constant desired speed SPD (length/s) and the
        weight of its term in F.
    torque_max : (n,) |T| bounds per motor (default: the design's, if every
        motor has one); ``use_angle_bounds``: respect the links' angle bounds.
    accept : the target: with a fixed order, stop trying further starts once the
        rms point error is below ``accept`` × the segment length; with the automatic
        order the search stops (starts and orders) at ``ORDER_TOL_FACTOR`` (16) × that
        structural error — an rms of 4 × ``accept`` × the segment length — or at
        1e-3 ft² (9.3e-5 m²), whichever is smaller.
    end_point : an optional equality constraint — the generated path ends
        exactly (to ``EQ_TOL``) at the desired end point.
    polish : keep iterating to a tight tolerance (slower, smaller error).
    tolerance : the result counts as converged only if the rms distance of the
        generated from the desired points is at most ``tolerance`` × the
        segment length (the thesis's own ellipse: 0.025; its line: 0.07).
    t_max : the longest motion considered, s (default 20).
    progress : ``progress(iteration, error, elapsed_s, label)`` during the
        optimisation; the label names the order and the start ("K=2 start 3 (...)").
    events : ``events(dict)`` before ("event": "start") and after ("done") each
        start, and after each order ("order"); keys in docs/synthesis.md.
    time_limit : no new start or order is begun after this many seconds
        ("auto": ``TIME_LIMIT``, 4 x that with torque or angle bounds, whose
        constrained phase is slower; ``None``: no limit), and one start's
        unconstrained phase is cut short
        after max(``START_SECONDS``, time_limit / 4) s (its best design kept).
    strokes : on a path with corners, with the automatic order and starts and no
        desired speed, when one model misses the bar (F <= 1e-3 ft^2, converged) — on
        a path with ``SWEEP_CORNERS`` or more corners and no stroke longer than
        ``STROKES_FIRST_LONGEST`` of it as soon as ``SWEEP_AFTER`` terms have missed it
        (``STROKES_EARLY_AFTER`` with ``STROKES_EARLY_SHARP`` corners of ``SHARP_DEG``
        or more), before the sweep of high orders, on the moving web with the arm at rest
        after K = 1 (the strokes then begin with a launch: :mod:`robopt.synthesis_launch`;
        a smooth path there, with nothing to split at, the launch and the rest as one
        stroke after the whole search), else after the whole search — synthesise the path
        in strokes between its corners, one Fourier model each
        (:mod:`robopt.synthesis_strokes`; the result's ``pieces``, ``x`` None), kept if it
        beats the single model; a smooth path with ``BENDS_MIN`` to ``BENDS_MAX`` bends
        (:func:`robopt.synthesis_starts.path_bends`) in strokes between them, after K = 1.  ``False``: one
        model only; ``"only"``: straight to the strokes, without the single model first
        (which is then the fallback only if a stroke finds no motion in the budget).
        Also: an absolute smooth path with 1 to ``BENDS_MIN`` - 1 bends (or
        8-24 bends whose K = 1 missed the bar by less than ``BENDS_FAR`` times) in strokes
        between its bends as the fallback — after the whole search, or once the climb is
        :func:`stuck` — and a smooth web path's rest after its launch in strokes between its
        1-24 bends.
    workers : run the starts' unconstrained phases on this many worker
        processes, ``workers`` starts at a time (``concurrent.futures``, forked
        where the platform allows, so nothing is re-imported or re-compiled);
        the starts are taken in the serial order, so the result is the serial
        one for the same seed (up to the CPU-time budgets, which count the
        workers' CPU).  Default 1: no worker processes.
    """
    from .paths import ArcLengthTable
    t_start = time.perf_counter()
    if not isinstance(segments, (int, np.integer)) or not 2 <= segments <= 500:
        raise InputError("segments", segments, "must be an integer in [2, 500]")
    if terms is not None and (not isinstance(terms, (int, np.integer)) or not 1 <= terms <= 10):
        raise InputError("terms", terms, "must be an integer in [1, 10] (or None: automatic)")
    if max_terms is not None and (not isinstance(max_terms, (int, np.integer)) or not 1 <= max_terms <= 10):
        raise InputError("max_terms", max_terms, "must be an integer in [1, 10] (omitted: 6, or 10 on a path "
                         "with many corners)")
    if speed is not None and not (np.isfinite(speed) and speed > 0):
        raise InputError("speed", speed, "must be a finite speed > 0")
    if not (np.isfinite(speed_weight) and speed_weight >= 0):
        raise InputError("speed_weight", speed_weight, "must be a finite number >= 0")
    if not isinstance(starts, (int, np.integer)) or starts < 0:
        raise InputError("starts", starts, "must be an integer >= 0")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    if t_max is not None and not (np.isfinite(t_max) and 0 < t_max <= 1e4):
        raise InputError("t_max", t_max, "must be a time in (0, 10000] s")
    if isinstance(time_limit, str) and time_limit != "auto" or not isinstance(
            time_limit, (str, type(None))) and not (np.isfinite(time_limit) and time_limit > 0):
        raise InputError("time_limit", time_limit, "must be a finite number of seconds > 0")
    if not isinstance(workers, (int, np.integer)) or not 1 <= workers <= 64:
        raise InputError("workers", workers, "must be an integer in [1, 64]")
    if torque_max is not None:
        tq = np.asarray(torque_max, dtype=float)
        if tq.shape != (arm.n,) or not np.all(np.isfinite(tq)) or np.any(tq <= 0):
            raise InputError("torque_max", torque_max, f"needs {arm.n} finite bounds > 0, one per motor")
    user = []
    if guess is not None:
        g = np.asarray(guess, dtype=float).ravel()
        k = _order_of(g.size, arm.n)
        want = terms if terms is not None else k
        if want is None or g.size != fourier_size(arm.n, want):
            sizes = (f"{fourier_size(arm.n, terms)}" if terms is not None else
                     " or ".join(str(fourier_size(arm.n, j)) for j in range(1, 4)) + ", ...")
            raise InputError("guess", f"{g.size} values",
                             f"needs {sizes} values ({arm.n} motors x (1 + 3 x K terms))")
        user = [("user", g)]
    table = ArcLengthTable(path)
    web = getattr(path, "frame", "absolute") == "web"
    from .synthesis_starts import path_bends, path_corners
    corner_s = path_corners(table)
    corners = corner_s.size
    # a smooth path with BENDS_MIN to BENDS_MAX bends (a fine wave's crests): in strokes that
    # rest at them after K = 1; splits: where the strokes rest
    bend_s = path_bends(table) if not corners else np.empty(0)
    bendy = bool(BENDS_MIN <= bend_s.size <= BENDS_MAX)
    # ... and off the web one with fewer bends (a rounded polygon whose rounds are tighter
    # than a segment): in strokes that rest at them only when one model misses, after the
    # whole search or as soon as its climb is stuck above the bar (stuck)
    few_bends = bool(not web and 1 <= bend_s.size < BENDS_MIN)
    splits = corner_s if corners else bend_s if bendy or few_bends else np.empty(0)
    # the path in strokes between its corners when one model misses (auto order and starts,
    # no desired speed: the strokes rest at the corners)
    if strokes not in (True, False, "only"):
        raise InputError("strokes", strokes, "True, False or 'only'")
    only = strokes == "only"
    # on the moving web from rest the strokes begin with a launch that brings the tool to
    # rest on the fabric, as every later stroke begins (robopt.synthesis_launch; measured:
    # the 0.8 ft/s pentagon, whose first side is 36 deg off the tool's start, F 1.7e-3 in
    # strokes from rest, 2.2e-5 after a launch)
    launch = web_hook_angle(arm, table, web) is not None
    # ... and a smooth path there (nothing to split at) that one model misses after the whole
    # search: the launch, then the rest as one stroke from rest on the fabric (measured on a
    # 1 ft/s web S-curve Bezier whose first direction is 72 deg off the tool's start: one
    # model up to K = 4 F 0.012 ft^2, exit 1; launched, F 1.5e-5 at K = 2 in 14 s. After K = 1
    # it took 4.5 s, but cost 3-6 s on web paths whose single model meets the bar at K = 2-3
    # (a 1.2 ft/s Lissajous 3:2, 4.1 s -> 10.6 s); after K = 3 it took 12.4 s, and took from
    # the single model the budget its K = 4-5 needed on a web S spline and a web rounded
    # rectangle (F 7e-7 and 1.1e-4 -> 1.2e-3 and 0.039); docs/decisions.md)
    smooth_web = bool(launch and not splits.size)
    # ... its rest then in strokes resting at its bends, if it has 1 to BENDS_MAX (session 8: a
    # 0.7 ft Lissajous 1:2 on the web at 0.53 ft/s, 3 bends, 156 deg off at its start: one
    # model F 0.39 at K = 5, the launch and one stroke 0.0071, exit 1; in strokes at its bends
    # after the launch 1.5e-4 in 14 s)
    web_bends = bend_s if smooth_web and bend_s.size <= BENDS_MAX else np.empty(0)
    if only and not splits.size and not smooth_web:
        raise InputError("strokes", "only", "needs a path with corners to split at, a smooth "
                         f"one with 1-{BENDS_MAX} bends ({BENDS_MIN}-{BENDS_MAX} on the moving web), "
                         "or a smooth path on the moving web from rest (the launch, then strokes at its bends); "
                         "this one is none of these")
    if only and (terms is not None or not auto or speed is not None):
        raise InputError("strokes", "only", "works with the automatic order and starts and no desired speed "
                         "(not with --terms, --no-auto or --speed)")
    strokes = bool(strokes and (splits.size or smooth_web) and terms is None and auto and speed is None)
    short_strokes = bool(corners >= SWEEP_CORNERS and np.diff(np.concatenate(
        [[0.0], corner_s, [table.total]])).max() <= STROKES_FIRST_LONGEST * table.total)
    strokes_after = (STROKES_EARLY_AFTER if short_strokes and path_corners(table, SHARP_DEG).size
                     >= STROKES_EARLY_SHARP else 1 if bendy else SWEEP_AFTER)
    # on the moving web from rest, a path with any corner: the strokes (after a launch) as soon
    # as K = 1 has missed the bar (measured on a new web-corners suite of 8: 8 of 8, wall
    # median 5.7 s, max 13 s, against 12.2 s and 17.7 s with them after K = 3 or after the
    # whole search; the single model's K = 2, 3 took 9 s on a {5/2} star its strokes finish in 1.2 s)
    early_web = bool(launch and splits.size)
    if early_web:
        strokes_after = 1
    # many corners (an absolute path): more orders, a longer budget and the sweep of
    # high orders from the smooth stand-in (docs/synthesis.md, "Paths with many corners")
    many = not web and corners >= SWEEP_CORNERS
    if max_terms is None:
        max_terms = CORNER_MAX_TERMS if many else MAX_TERMS
    orders = [terms] if terms is not None else list(range(1, max_terms + 1))
    if terms is None and user:
        orders = [k for k in orders if k >= _order_of(user[0][1].size, arm.n)] or [_order_of(user[0][1].size, arm.n)]
    residuals = 2 * (segments + 1) + (segments + 1 if speed is not None else 0)
    if residuals < fourier_size(arm.n, orders[0]):
        raise InputError("segments", segments,
                         f"too few for {fourier_size(arm.n, orders[0])} design variables "
                         f"({arm.n} motors, {orders[0]} term(s)): {segments + 1} points give only "
                         f"{residuals} residuals; use at least "
                         f"{int(np.ceil(fourier_size(arm.n, orders[0]) / 2)) - 1} segments")
    desired, _, _ = table.equal_arc(segments)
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
    setup = SynthesisSetup(arm, path, table, segments, web, moved,
                   dict(desired=desired, speed=speed, speed_weight=speed_weight, t_max=t_max,
                        rtol=rtol, atol=rtol * 1e-2, torque_max=tmax, theta_min=lo, theta_max=hi,
                        end_point=end_point))
    target = (accept * table.total / segments) ** 2 * (segments + 1)
    limit = tolerance * table.total / segments
    bounded = tmax is not None or lo is not None or end_point
    auto_limit = TIME_LIMIT * (4 if bounded else 1)
    if many:
        auto_limit += min(CORNER_SECONDS * corners, CORNER_SECONDS_MAX)
    # the user's own --time-limit scales the strokes' budget (run_strokes)
    limit_scale = 1.0
    if time_limit == "auto":
        time_limit = auto_limit
    elif time_limit is not None:
        limit_scale = time_limit / auto_limit
    deadline = None if time_limit is None else budget_clock() + time_limit
    # once a result meets the bar (1e-3 ft^2), the rest of the search (a lower error, down to
    # the search's own target order_tol) ends at time_limit seconds of this machine's CPU,
    # not the tuning machine's: the machine factor buys a slow machine the time to reach the
    # bar, not to polish past it (session 11, factor ~2.7: a web pennant met the bar at
    # 10.9 s and searched on to 23.6 s, a zig-zag with rounded tips 7.4 -> 18.9 s)
    polish_deadline = None if time_limit is None else budget_clock() + time_limit / machine_factor()
    start_seconds = None if time_limit is None else max(START_SECONDS, time_limit / 4)
    ftol = POLISH_FTOL if polish else 1e-2
    tried, all_starts, nfev = [], [], 0
    state = {"best": None}

    def run(K, guesses, cont, phase, stop_at=None):
        tk = time.perf_counter()
        r = _solve_order(setup, K, guesses, target=stop_at or target, progress=progress, events=events,
                         ftol=ftol, cont=cont, deadline=deadline, start_seconds=start_seconds,
                         cut_ok=order_tol, pool=pool, workers=workers)
        return account(r, K, phase, tk)

    def account(r, K, phase, tk):
        # one order's (or the strokes') result: checked on the user's points, counted,
        # recorded in terms_tried, kept if it beats the best so far
        nonlocal nfev, deadline
        _finish(r, desired, limit, tolerance)
        nfev += r.nfev
        all_starts.extend(r.starts)
        tried.append({"K": int(K), "phase": phase, "error": float(r.structural_error),
                      "position_rms": float(r.position_rms), "converged": bool(r.converged),
                      "starts": len(r.starts), "seconds": time.perf_counter() - tk})
        if events:
            events({"event": "order", **tried[-1], "elapsed": time.perf_counter() - t_start})
        best = state["best"]
        if best is None or (r.converged, -r.structural_error) > (best.converged, -best.structural_error):
            state["best"] = r
            if deadline is not None and meets_bar():
                deadline = min(deadline, polish_deadline)
        return r

    def done(r):
        return r is not None and r.converged and r.structural_error <= order_tol

    def late():
        return deadline is not None and budget_clock() > deadline

    def meets_bar():
        b = state["best"]
        return b is not None and b.converged and b.structural_error <= bar

    def want_strokes():
        # the strokes when the single model misses the bar itself (1e-3 ft^2), not only the
        # search's own stricter target: a web triangle at K = 4, F 4e-4, spent 4 s more in
        # strokes that did not beat it
        return strokes and not stroked and not meets_bar()

    stroked = False

    def run_launch(budget):
        # on the moving web from rest: the launch, then the rest of the path in strokes from
        # the state it ends in (robopt.synthesis_launch), with the strokes' budget; False if
        # there is no launch (the strokes then start from rest)
        from .synthesis_launch import launch_depth, launch_motion, launch_result, rest_of_path
        from .synthesis_strokes import synthesize_strokes
        tk = time.perf_counter()
        launched = launch_motion(arm, launch_depth(table.total / segments, splits, order_tol), tmax, lo, hi)
        if launched is None:
            return False
        rest = rest_of_path(path, table, launched)
        rtable = ArcLengthTable(rest)
        rsetup = SynthesisSetup(launched.arm, rest, rtable, segments, web, False,
                                dict(setup.kw, desired=rtable.equal_arc(segments)[0],
                                     t_max=max(t_max - launched.tau, 1e-3)))
        # the rest's corners, or its share of the bends (a smooth web path's: web_bends)
        at = splits if splits.size else web_bends
        rcorners = path_corners(rtable) if corners else at[at > launched.length] - launched.length
        rs, recs = synthesize_strokes(rsetup, rcorners, order_tol=order_tol,
                                      deadline=budget_clock() + budget, progress=progress,
                                      events=events, tmax=tmax, ftol=ftol, seed=seed, carry=bendy,
                                      bar=stroke_bar)
        if rs is None:
            state["strokes"] = (f"; in strokes after a launch the budget ({budget:g} s) ended at "
                                f"stroke {len(recs) + 1} of {rcorners.size + 1}")
            return True
        r = launch_result(setup, launched, rs, t_max)
        account(r, r.terms, f"launch + strokes ({len(r.pieces)})", tk)
        return True

    def run_strokes():
        # the path in strokes between its corners, one model each, with a budget of its
        # own (robopt.synthesis_strokes); kept if it beats the single model
        nonlocal stroked
        from .synthesis_strokes import STROKE_SECONDS_MAX, stroke_budget, synthesize_strokes
        stroked = True
        tk = time.perf_counter()
        if only:
            # the budget the single model would have had (the default's: 10 s and 0.5 s per
            # corner, at most 14 s)
            budget = time_limit if time_limit is not None else STROKE_SECONDS_MAX
        else:
            # the strokes' own; with torque or angle bounds each stroke has its constrained
            # phase: twice it (measured: the zig-zag at |T| <= 20 lb ft in strokes, 14.9 s)
            # (a smooth web path's strokes after its launch rest at its bends, web_bends:
            # session 10, counted as none a 4-period web wave's 8 had 6 s and ran out)
            budget = stroke_budget(max(splits.size, web_bends.size), web) * (2 if bounded else 1)
            if bendy:
                # a wave's strokes: most take 0.1-0.4 s from the stroke before's model, a
                # few 2.5 s (the cap); in 7.5 s a 5-wave seam's ran out at the 6th of 10
                budget = max(budget, STROKE_SECONDS_MAX * (2 if bounded else 1))
            # a --time-limit of the user's scales it (a longer search lets the strokes finish;
            # session 10: at the default the budget ended at the 10th of a 6-tooth gear's 12
            # strokes and at the 12th of a fine wave's 16 on a machine 1.4 x slower than before)
            # (a shorter one caps it, as before)
            if limit_scale > 1:
                budget *= limit_scale
            elif time_limit is not None:
                budget = min(budget, time_limit)
        if (launch and run_launch(budget)) or smooth_web:
            return  # (a smooth path without its launch: one stroke from rest is the single model)
        rs, recs = synthesize_strokes(setup, splits, order_tol=order_tol, deadline=budget_clock() + budget,
                                      progress=progress, events=events, tmax=tmax, ftol=ftol, seed=seed,
                                      carry=bendy, bar=stroke_bar)
        count = splits.size + 1
        if rs is None:
            where = "corners" if corners else "bends"
            state["strokes"] = (f"; in strokes between the {where} the budget ({budget:g} s) ended "
                                f"at stroke {len(recs) + 1} of {count}")
            return
        account(rs, rs.terms, f"strokes ({count})", tk)

    # order_tol: the structural error at which the search stops (starts and orders): rms
    # within 4 x accept of a segment (ORDER_TOL_FACTOR = 16 on the squares), at most
    # 1e-3 ft^2 (the acceptance of issue #12)
    ft = 0.3048 if arm.unit_names["length"] == "m" else 1.0
    order_tol = min(ORDER_TOL_FACTOR * target, ACCEPT_FT2 * ft * ft)
    bar = ACCEPT_FT2 * ft * ft
    # what a converged result must also meet: the rms point error within the tolerance
    # (limit); the strokes take no higher order once theirs meet their share of both
    stroke_bar = min(bar, limit ** 2 * (segments + 1))
    pool = worker_pool(workers)
    try:
        if only:
            run_strokes()  # strokes only: the single model is the fallback if they find no motion
        if only and state["best"] is not None:
            pass
        elif len(orders) == 1:
            run(orders[0], order_guesses(setup, orders[0], user, [], auto, starts, seed, tmax), _continue, "fixed")
        else:
            # pass 1, breadth first: at each order the warm starts (the order
            # below's best design + a new small term) and the first FIRST_STARTS
            # fresh starts (the exact motions' fits at this order first)
            by_k, tried_at = {}, {}

            def keep(K, r):
                tried_at.setdefault(K, set()).update(d["guess"] for d in r.starts)
                if K not in by_k or r.structural_error < by_k[K].structural_error:
                    by_k[K] = r
            swept = not (many and auto and terms is None)
            history = []  # the best F after each order of pass 1

            settled = False  # the strokes at bends, run once the climb was stuck, met the bar

            def climb_over():
                # stalled at the bar, or the strokes at bends run once it was stuck met it
                return stalled(history, state["best"].converged, bar) or settled
            for K in orders:
                if late() and state["best"] is not None:  # (strokes only that found nothing:
                    break  # the first order still runs, however late)
                # (a path with 8-24 bends only if K = 1 missed the bar by BENDS_FAR or more: a
                # near miss is noise, which the next order follows better than the strokes)
                far = bool(history) and history[-1] > BENDS_FAR * bar
                if K > strokes_after and (short_strokes or early_web or (bendy and far)) and want_strokes():
                    # many corners, missed up to SWEEP_AFTER terms: the strokes before the
                    # sweep of high orders (measured: the 10-tooth zig-zag in 8.6 s at
                    # F 9e-5, where no single model up to K = 10 came below 0.3 ft^2)
                    run_strokes()
                    # (past the deadline with the bar met: no order after them; session 12,
                    # the gear's strokes met it at 21 s and a K = 2 warm start took 0.7 s more)
                    if done(state["best"]) or (late() and meets_bar()):
                        break
                if not swept and K > SWEEP_AFTER:
                    # many corners: the high orders straight from the smooth stand-in's fits
                    # (measured: the 10-vertex star at K = 8 in 1.2 s from the first one,
                    # where the orders' climb needs 36 s)
                    swept = True
                    for Ks in [k for k in SWEEP_ORDERS if orders[0] <= k <= orders[-1]]:
                        if late():
                            break
                        guesses = list(_sweep_guesses(setup, Ks, tmax))
                        if not guesses:  # no stand-in motion (a two-link arm, an unreachable spline)
                            break
                        r = run(Ks, guesses, False, "corner sweep", order_tol)
                        keep(Ks, r)
                        if done(r):
                            break
                    if done(state["best"]):
                        break
                warm = warm_starts(setup, by_k[K - 1]) if K - 1 in by_k else []
                first = itertools.islice(order_guesses(setup, K, user if K == orders[0] else [], [], auto,
                                                  starts, seed, tmax, skip=tried_at.get(K, ())),
                                         FIRST_STARTS)
                r = run(K, itertools.chain(warm, first), False, "warm" if warm else "starts", order_tol)
                keep(K, r)
                if done(r):
                    break
                history.append(state["best"].structural_error)
                if (few_bends or bendy or web_bends.size) and want_strokes() and stuck(history, bar):
                    # stuck above the bar where strokes at bends wait: the strokes now, and
                    # if they miss the bar too the climb goes on with the budget left (not
                    # with --no-strokes, nor once they have run; session 9: a 0.7 x 0.55 ft pocket
                    # with 0.12 ft rounds stopped at K = 2 after 4 s with --no-strokes, exit
                    # 1, its budget unspent, where K = 4 meets the bar; by default its
                    # strokes missed it in 1 run of 3, F 1.9e-3, and nothing followed)
                    run_strokes()
                    settled = meets_bar()
                    if settled:
                        break
                    continue
                if climb_over():
                    break
            # pass 2: every other start and the continuation in segments at each
            # order, warm-started from pass 1
            if not done(state["best"]) and not climb_over():
                for K in orders:
                    if late():
                        break
                    warm = warm_starts(setup, by_k[K - 1]) if K - 1 in by_k else []
                    prev = [(f"K={K} pass 1 best", by_k[K].x)] if K in by_k else []
                    guesses = order_guesses(setup, K, user + prev, warm, auto, starts, seed, tmax,
                                       skip=tried_at.get(K, ()))
                    r = run(K, guesses, True, "all starts", order_tol)
                    keep(K, r)
                    if done(r):
                        break
        if want_strokes() and not done(state["best"]):
            run_strokes()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    result = state["best"]
    result.start_ik = moved
    result.terms_tried = tried
    result.starts = all_starts
    result.nfev = nfev
    result.seconds = time.perf_counter() - t_start
    if not result.converged:
        result.advice = advice(setup, result, tried, target, max(orders), time_limit,
                               strokes_note=state.get("strokes"))
        result.message = failure_message(result, tried, result.advice)
    elif result.structural_error > ACCEPT_FT2 * ft * ft:
        # inside the tool's tolerance (rms <= tolerance x the segment) but above the bar
        # the automatic order aims at: said, not hidden (exit status unchanged)
        unit = arm.unit_names["length"]
        top_k = max((t["K"] for t in tried), default=10)
        result.warnings.append(
            f"the structural error F = {result.structural_error:.4g} {unit}^2 is above "
            f"{bar:.3g} {unit}^2, the error the automatic search aims at, though the rms point "
            f"error {result.position_rms:.3g} {unit} is within the tolerance {limit:.3g} {unit} "
            f"({tolerance:g} x the segment length)"
            + (f"; a longer search may lower it (--time-limit {2 * time_limit:g}"
               + (f" --max-terms {min(10, top_k + 2)}" if top_k < 10 else "") + ")"
               if time_limit else ""))
        result.message = f"converged; warning: {result.warnings[0]}"
    return result


def _finish(result, desired, limit, tolerance):
    m1 = result.generated.shape[0]
    result.position_rms = float(np.sqrt(((result.generated - desired[:m1]) ** 2).sum(axis=1).mean()))
    misses = (f"the generated path misses the desired points by {result.position_rms:.4g} rms "
              f"(tolerance {limit:.4g} = {tolerance:g} x the segment length)")
    if result.converged and (m1 < desired.shape[0] or result.position_rms > limit):
        result.converged = False
        result.message = misses
    elif (not result.converged and m1 == desired.shape[0] and result.position_rms > limit
          and result.message == "the optimiser stopped before convergence"):
        # (a start cut short by the budget: say by how much it misses, too)
        result.message = f"{misses}; the optimiser stopped before convergence"


# --------------------------------------------------------------------------
# Advice on failure
# --------------------------------------------------------------------------

def advice(setup: SynthesisSetup, result: SynthesisResult, tried, target, top: int | None = None,
           limit: float | None = None, strokes_note: str | None = None) -> list[str]:
    """What to try when the synthesis did not converge (plain sentences); ``top``: the
    highest order the search was allowed (a budget that ended below it says so); ``limit``:
    the time budget used, s (a longer one is suggested: 60 s, or twice this if longer);
    ``strokes_note``: how the strokes ended when they gave no result."""
    arm, kw = setup.arm, setup.kw
    unit = arm.unit_names["length"]
    out = []
    longer = max(60, int(np.ceil(2 * limit))) if limit else 60  # s, the suggested budget
    vstar = None
    if kw["torque_max"] is not None:
        from .planning import max_speed
        try:
            ms = max_speed(arm, setup.path, torque_max=kw["torque_max"])
            vstar = ms
        except (RobotError, ValueError) as exc:
            out.append(f"the exact planner cannot follow this path with the arm ({exc}); "
                       f"the path may be unreachable in a smooth motion")
    if vstar is not None:
        lap = setup.table.total / vstar.v_max
        if kw["speed"] is not None and kw["speed"] > vstar.v_max:
            out.append(f"the arm cannot follow the path at {kw['speed']:.4g} {unit}/s with these torques: "
                       f"the exact planner's top constant speed is V* = {vstar.v_max:.4g} {unit}/s "
                       f"({vstar.limiting_name} binds); ask a lower --speed")
        if lap > kw["t_max"]:
            out.append(f"even at the exact planner's top speed V* = {vstar.v_max:.4g} {unit}/s the path "
                       f"takes {lap:.4g} s, longer than the time allowed ({kw['t_max']:g} s): "
                       f"allow a longer time (--t-max)")
        elif result.times.size and result.times[-1] < lap:
            out.append(f"the best motion is faster than the exact planner's top constant speed "
                       f"V* = {vstar.v_max:.4g} {unit}/s allows ({vstar.limiting_name} binds): the torque "
                       f"bounds are tight for this path")
    if not result.reached:
        out.append(f"the motion did not cover the path within {kw['t_max']:g} s: allow a longer time "
                   f"(--t-max)")
    if kw["speed"] is not None and kw["speed_weight"] > 0:
        out.append(f"lower the speed weight (--speed-weight {kw['speed_weight'] / 10:g}): the speed term "
                   f"competes with the points")
    K = max(t["K"] for t in tried) if tried else result.terms
    if setup.segments < 80 and not (top is not None and K < top):
        # (not when the budget ended first: more segments make each solve slower)
        out.append(f"more segments (--segments {2 * setup.segments}) constrain the motion more")
    from .synthesis_starts import path_corners
    corners = path_corners(setup.table).size
    # (on the moving web from rest the strokes follow a launch: "launch + strokes (n)")
    strokes = [t for t in tried if "strokes" in str(t["phase"])]
    if corners >= K:
        # each corner is a rest of the tool: the torques of a motion that stops there
        # carry about one cycle per corner, more than K free frequencies per motor follow
        more = (f"allow more terms and time (--max-terms 10 --time-limit {longer})"
                if K < 10 else f"allow more time (--time-limit {longer})")
        split = (f"; in strokes between the corners (one model each"
                 + (", after a launch" if any(str(t["phase"]).startswith("launch") for t in strokes) else "")
                 + f") the best was F = {min(t['error'] for t in strokes):.3g} {unit}^2" if strokes else
                 strokes_note if strokes_note else
                 ", or let it be synthesised in strokes between its corners (the default; not with "
                 "--terms, --no-auto, --speed or --no-strokes)")
        out.insert(0, f"the path has {corners} corner{'s' if corners != 1 else ''} where the tool "
                      f"must come to rest (or turn sharply), as many as or more than the {K} "
                      f"Fourier term{'s' if K != 1 else ''} per motor tried: {more}{split}")
    elif strokes_note:
        # a smooth path's strokes at its bends that ran out (a --time-limit above the
        # default's scales their budget; with --strokes-only they have the whole of it)
        out.insert(0, f"{strokes_note.lstrip('; ')}: a longer search gives them more "
                      f"(--time-limit {longer}; with --strokes-only all of it)")
    hook = _web_start_advice(setup)
    if hook:
        out.insert(0, hook)
    wiggle = _wiggle_advice(setup)
    if wiggle:
        out.insert(0, wiggle)
    if top is not None and K < top:
        # the budget ended before the highest order allowed was tried
        out.append(f"a longer search (--time-limit {longer}): the time budget ended at K = {K}, "
                   f"before K = {top}")
    elif K < 10:
        # orders whose design variables outnumber the residuals of N points are
        # solved on a multiple of N segments (solve_segments): K is not capped by N
        out.append(f"more Fourier terms (--max-terms {min(10, K + 2)})")
    out.append(f"more random starts (--starts {min(100, max(6, 2 * len(result.starts)))}) or a longer "
               f"search (--time-limit)")
    return out


#: the orders stop rising once the best result meets the bar (converged, F <= ACCEPT_FT2) and
#: the last two orders of pass 1 lowered it by less than this share (:func:`stalled`)
STALL_GAIN = 0.1


def stalled(history, converged: bool, bar: float) -> bool:
    """Whether the automatic order's climb has stalled: ``history`` the best structural
    error after each order of pass 1 (length units squared), ``converged`` whether that best
    converged; True once it meets ``bar`` and the last two orders lowered it by less than
    ``STALL_GAIN`` (measured, session 7: web paths whose F settles between the search's own
    target and the bar — a 1 ft/s web circle at 3.1e-4 over K = 2..6, a 0.6 ft/s web arc
    wave at 3.7e-4, a 0.5 ft/s web zig-zag at 5.4e-4 — ran on to the time limit, 11.6-12.4 s,
    for the same F: 7.1, 6.5 and 8.1 s with it; the repo's dev, held-out, third and corners
    suites gave the same F on every path)."""
    return bool(converged and len(history) >= 3 and history[-1] <= bar
                and history[-1] > (1.0 - STALL_GAIN) * history[-3])


def stuck(history, bar: float) -> bool:
    """Whether the automatic order's climb is stuck above the bar: ``history`` the best
    structural error after each order of pass 1; True once the last order lowered it by
    less than ``STALL_GAIN`` and it is still above ``bar`` (used where strokes wait as the
    fallback: a smooth path's bends; measured, session 8: a rounded triangle in cm, corner
    radius 0.082 ft, 3 bends: K = 2, 3, 4 at F 0.039, 0.038, 0.038 ft^2, exit 1 after
    11.6 s; in 4 strokes resting at its bends F 2.1e-4 in 5.9 s. Waiting for a third order
    instead, a Lissajous 3:4 stuck at K = 1, 2 (F 3.3, 3.2) climbed to K = 5 first: 15.5 s
    against 6.4 s. The price: the held-out DXF rounded rectangle, stuck at K = 1, 2 at 2.7,
    takes 11 s in strokes for F 2.8e-4 where K = 3 gives 1.7e-5 in 8.8 s; both meet the bar)."""
    return bool(len(history) >= 2 and history[-1] > bar
                and history[-1] > (1.0 - STALL_GAIN) * history[-2])


#: the failure advice says the path wiggles between its desired points when it is this many
#: times as long as a smooth curve through them (:func:`_wiggle_advice`)
WIGGLE_RATIO = 1.2


def _wiggle_advice(setup: SynthesisSetup) -> str | None:
    """A path much longer than a smooth curve through its desired points (the cubic spline
    through them; :data:`WIGGLE_RATIO`) wiggles between them: noise in drawn or digitised
    points.  The structural error takes its points at equal lengths along the generated
    path, so a smooth motion through the desired points still misses them (measured: 300
    points of an S with 2-6 mm of noise, 2.2 times the S's length: the spline through its
    21 desired points, sampled by its own length, misses them by F 0.026 ft^2).  Says so,
    with how to smooth the points."""
    from .paths import ArcLengthTable, SplinePath
    desired = setup.kw["desired"]
    try:
        smooth = ArcLengthTable(SplinePath(desired)).total
    except (RobotError, ValueError):
        return None
    total = setup.table.total
    if not (smooth > 0 and total > WIGGLE_RATIO * smooth):
        return None
    unit = setup.arm.unit_names["length"]
    return (f"the path is {total / smooth:.3g} times as long as a smooth curve through its "
            f"{desired.shape[0]} desired points ({total:.4g} against {smooth:.4g} {unit}): it "
            f"wiggles between them (noise in drawn or digitised points?), and the structural "
            f"error, which takes its points at equal lengths along the generated path, cannot "
            f"be met by a smooth motion through them; smooth the points (a spline path's or a "
            f"point file's `smoothing`: about 2 K sigma^2 for K points with noise sigma, "
            f"docs/paths.md) or draw the path with fewer, cleaner points")


#: degrees: on the moving web, from rest, the failure advice names the hook when the path's
#: first direction is more than this off the tool's start relative to the fabric
HOOK_DEG = 45.0


def web_hook_angle(arm: Arm, table, web: bool) -> float | None:
    """On the moving web with the arm at rest (``arm.omega0`` zero), the angle in degrees
    between the tool's start relative to the fabric (the web's speed, against it: −y for
    a web moving in +y) and the path's first direction (at a stationary start, a cusp, the
    tangent's one-sided limit: measured, a web astroid starting at a cusp had no launch and
    its first stroke's hook cost F 8.5e-4, with it 3.5e-5); None off the web, with the web
    at rest, the arm already moving, or a path without a first direction."""
    if not web or arm.web_speed == 0 or np.any(np.asarray(arm.omega0) != 0):
        return None
    # the unit tangent at the start: at a stationary start (a cusp, a retracted Bezier
    # handle: dp/du = 0) its one-sided limit (ArcLengthTable)
    d = table.frame_at_s(np.zeros(1))[1][0]
    rel = np.array([0.0, -np.sign(arm.web_speed)])
    if not np.all(np.isfinite(d)) or np.hypot(*d) == 0:
        return None
    return float(np.degrees(np.arccos(np.clip(d @ rel / np.hypot(*d), -1.0, 1.0))))


def _web_start_advice(setup: SynthesisSetup) -> str | None:
    """On the moving web, from rest: relative to the fabric the tool starts at the web's
    speed, against it; when that is well off the path's first direction (more than
    ``HOOK_DEG``) the hook it makes before following the path shifts every later point.
    Says so, with the initial joint rates that give the tool the fabric's velocity instead
    (least-norm, absolute rad/s) and the start angles they go with."""
    arm = setup.arm
    angle = web_hook_angle(arm, setup.table, setup.web)
    if angle is None or angle <= HOOK_DEG:
        return None
    from .synthesis_launch import fabric_rates
    w = fabric_rates(arm, arm.theta0)
    unit = arm.unit_names["length"]
    return (f"the arm starts at rest while the fabric moves at {arm.web_speed:g} {unit}/s: relative to "
            f"the fabric the tool starts at that speed, {angle:.0f} deg off the path's first direction, "
            f"and the hook it makes before following the path shifts the later points; start the arm "
            f"moving with the fabric (design [initial] theta_deg = "
            + ", ".join(f"{v:.4g}" for v in np.degrees(arm.theta0)) + ", omega = "
            + ", ".join(f"{v:.4g}" for v in w) + " rad/s) or begin the path where it runs with the fabric")


_KINDS = (("user", "your guess"), ("resolved", "exact motions resting at corners or on the path's own timing"),
          ("planned", "planned motions"),
          ("auto: rest-to-rest", "rest-to-rest fits"), ("best + a term", "warm starts from K-1"),
          ("thesis", "the thesis pattern"), ("random", "random"), ("segment", "continuation in segments"))


#: how the advice's sentences begin when the exact planner shows the path cannot be
#: followed with these torques (a requested speed above V*, or a lap at V* longer
#: than the time allowed)
CANNOT_FOLLOW = ("the arm cannot follow the path", "even at the exact planner's top speed")


def failure_message(result, tried, tips) -> str:
    """The one-line reason, what was tried, the best error per K and what to try."""
    best = {}
    for t in tried:
        best[t["K"]] = min(best.get(t["K"], math.inf), t["error"])
    per_k = ", ".join(f"K={k}: {e:.3g}" for k, e in sorted(best.items()))
    n = len(result.starts)
    kinds = [name for key, name in _KINDS if any(key in s["guess"] for s in result.starts)]
    # the exact planner's evidence that the torques cannot follow the path leads
    cannot = [t for t in tips if t.startswith(CANNOT_FOLLOW)]
    lead = (cannot[0].split(":")[0] + " (exact planner's V*, see below); ") if cannot else ""
    return (f"{lead}{result.message}; tried {n} starts ({', '.join(kinds)}) at K = "
            f"{', '.join(str(k) for k in sorted(best))}; best structural error per K: {per_k}; "
            f"try: " + "; ".join(tips))
