"""Event-driven simulation of the pick & place station over a shift.

Products pass the reject detector on belt 1 at spacings ``V1 / rate · (1 +
jitter · U(−1, 1))``; each is a reject with probability p (one
``numpy.random.default_rng(seed)`` stream: spacings first, then the reject
draws, so a higher p only adds rejects).  Rejects are served first come,
first served (the most downstream first).  The arm's cycle per reject:

    intercept move (septic, from its current state; an idle arm waits at rest
    and starts just in time) → grasp dwell (velocity-matched, belt speed held)
    → carry (minimum-time move, payload on) → release dwell (at rest over the
    bin, or matched to conveyor 2's V2) → the next intercept directly if a
    reject is waiting, else the return home (minimum-time, not pre-empted).

Belt-speed policy ``"slow"`` (belt 1's speed changes only at decision
instants — when the arm starts planning an intercept and when a grasp dwell
ends — so no dwell ever sees a speed change; changes are instantaneous):

* proactive, at the end of a grasp: if the next detected reject would leave
  the work area before the arm can be back (release end + the cached travel
  time from the release state to the area's downstream end), slow the belt to
  the speed that keeps it inside, else restore V1;
* reactive, when planning: if no intercept is feasible at the current speed,
  try ``slow_levels`` (fractions of V1, highest first) and take the first
  that works; with no reject waiting, the belt returns to V1.

Policy ``"none"`` keeps V1 and reports the rejects that get away.  Missed
reasons: ``window closed`` (left the work area before the arm could reach
it), ``unreachable``, ``dwell torque`` (tracking needs more torque than the
bounds).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InfeasibleError, InputError
from ..ik import UnreachableError
from .intercept import Intercept, earliest_intercept, grasp_state
from .moves import FINE, LIMIT, ArmModel, JointState, Move, dwell_ratio, hold_toward, min_time_move, \
    tracking_state
from .scenario import Scenario


#: Move policies: septic (``smooth``), the precomputed minimum-time library
#: (``library``; ``optimal`` is the same library, the name the issue uses).
MOVES = ("smooth", "library", "optimal")


class BeltClock:
    """Belt 1's displacement S(t): piecewise-linear, speeds set at increasing times."""

    def __init__(self, speed: float):
        self.segments = [(0.0, 0.0, float(speed))]  # (t, S, V)

    @property
    def speed(self) -> float:
        return self.segments[-1][2]

    def S(self, t: float) -> float:
        for t0, s0, v in reversed(self.segments):
            if t >= t0:
                return s0 + v * (t - t0)
        return 0.0

    def t_of(self, S: float) -> float:
        """When the displacement reaches S (current speed continued; inf if stopped)."""
        t0, s0, v = self.segments[-1]
        if S <= s0:
            for (ta, sa, va) in reversed(self.segments):
                if S >= sa:
                    return ta + (S - sa) / va if va > 0 else ta
            return 0.0
        return t0 + (S - s0) / v if v > 0 else math.inf

    def set(self, t: float, speed: float) -> None:
        if speed < 0:
            raise ValueError("belt speed must be >= 0")
        t0, s0, v = self.segments[-1]
        if speed == v:
            return
        if t < t0 - 1e-12:
            raise ValueError("belt speed changes must come in time order")
        if t == t0:
            self.segments[-1] = (t0, s0, float(speed))
        else:
            self.segments.append((t, s0 + v * (t - t0), float(speed)))

    def slow_time(self, v_full: float, t_end: float) -> float:
        tot = 0.0
        segs = self.segments + [(t_end, None, None)]
        for (ta, _, v), (tb, _, _) in zip(segs[:-1], segs[1:]):
            if v < v_full * (1 - 1e-12):
                tot += max(0.0, min(tb, t_end) - ta)
        return tot

    def settled(self, t: float) -> float:
        """When the belt runs at :attr:`speed` from (instantaneous changes: ``t``)."""
        return t

    def planning_S(self, t: float) -> float:
        """Displacement at ``t`` of the constant-speed motion that coincides with the belt
        from :meth:`settled` on (instantaneous changes: S(t))."""
        return self.S(t)


class RampBelt:
    """Belt 1 with speed changes at a bounded acceleration ``accel`` (length/s²).

    Pieces (t0, S0, V0, A): S = S0 + V0 τ + A τ²/2 until the next piece; a change of speed
    is a ramp piece followed by a constant one.  The station plans with the constant-speed
    motion that coincides with the belt once the ramp is over (:meth:`planning_S`), and only
    grasps after it (:meth:`settled`), so no dwell sees a speed change.
    """

    def __init__(self, speed: float, accel: float):
        self.accel = float(accel)
        self.pieces = [(0.0, 0.0, float(speed), 0.0)]

    @property
    def speed(self) -> float:
        return self.pieces[-1][2]

    def _piece(self, t):
        for p in reversed(self.pieces):
            if t >= p[0]:
                return p
        return self.pieces[0]

    def S(self, t: float) -> float:
        t0, s0, v0, a = self._piece(t)
        tau = max(0.0, t - t0)
        return s0 + v0 * tau + 0.5 * a * tau * tau

    def V(self, t: float) -> float:
        t0, _, v0, a = self._piece(t)
        return v0 + a * max(0.0, t - t0)

    def t_of(self, S: float) -> float:
        """When the displacement first reaches S (inf if the belt stops before)."""
        for k, (t0, s0, v0, a) in enumerate(self.pieces):
            t1 = self.pieces[k + 1][0] if k + 1 < len(self.pieces) else math.inf
            s1 = self.S(t1) if math.isfinite(t1) else (math.inf if v0 > 0 else s0)
            if S <= s0:
                return t0
            if S <= s1:
                if a == 0:
                    return t0 + (S - s0) / v0
                disc = max(0.0, v0 * v0 + 2 * a * (S - s0))
                return t0 + (math.sqrt(disc) - v0) / a
        return math.inf

    def set(self, t: float, speed: float) -> None:
        if speed < 0:
            raise ValueError("belt speed must be >= 0")
        if speed == self.speed and self.settled(t) == t:
            return
        if t < self.pieces[0][0]:
            raise ValueError("belt speed changes must come in time order")
        S, V = self.S(t), self.V(t)
        self.pieces = [p for p in self.pieces if p[0] < t]
        if speed == V:
            self.pieces.append((t, S, V, 0.0))
            return
        a = self.accel if speed > V else -self.accel
        tau = abs(speed - V) / self.accel
        self.pieces.append((t, S, V, a))
        self.pieces.append((t + tau, S + V * tau + 0.5 * a * tau * tau, float(speed), 0.0))

    def settled(self, t: float) -> float:
        return max(t, self.pieces[-1][0])

    def planning_S(self, t: float) -> float:
        tr = self.settled(t)
        return self.S(tr) - self.speed * (tr - t)

    def slow_time(self, v_full: float, t_end: float) -> float:
        tot = 0.0
        for k, (t0, _, v0, a) in enumerate(self.pieces):
            t1 = min(self.pieces[k + 1][0] if k + 1 < len(self.pieces) else t_end, t_end)
            if t1 <= t0:
                continue
            lim = v_full * (1 - 1e-12)
            if a == 0:
                tot += (t1 - t0) if v0 < lim else 0.0
            else:  # V linear on the piece: the part below v_full
                tc = t0 + (lim - v0) / a
                if a > 0:
                    tot += max(0.0, min(t1, tc) - t0)
                else:
                    tot += max(0.0, t1 - max(t0, tc))
        return tot


@dataclass
class Catch:
    """One reject's cycle: the planned segments (for checking) and times."""

    index: int
    t_start: float
    t_grasp: float
    speed: float
    grasp_y: float
    held: float
    intercept: Move
    carry: Move
    t_release_end: float
    ret: Move | None = None
    cycle_time: float = 0.0


@dataclass
class StationResult:
    products: int
    rejects: int
    caught: int
    missed: int
    missed_reasons: dict
    cycle_time_mean: float
    cycle_time_max: float
    utilisation: float
    belt_slowdown_time: float
    throughput: float
    nominal_throughput: float
    throughput_loss: float
    duration: float
    plan_time_mean: float
    plan_time_max: float
    catches: list = field(default_factory=list)
    missed_list: list = field(default_factory=list)
    belt: BeltClock | None = None
    #: fraction of the run's duration in each phase (intercept, grasp, carry, release,
    #: return, idle); sums to 1
    phase_share: dict = field(default_factory=dict)
    plan_time_median: float = 0.0
    #: library moves that failed their check and fell back to the septic move
    fallbacks: int = 0
    moves: str = "smooth"

    def summary(self) -> dict:
        keys = ("products", "rejects", "caught", "missed", "missed_reasons", "cycle_time_mean",
                "cycle_time_max", "utilisation", "belt_slowdown_time", "throughput",
                "nominal_throughput", "throughput_loss", "duration", "plan_time_mean",
                "plan_time_max", "phase_share", "plan_time_median", "fallbacks", "moves")
        return {k: getattr(self, k) for k in keys}


class Station:
    """The fixed parts of a scenario, computed once: models, home, release, return."""

    def __init__(self, sc: Scenario, moves: str = "smooth", cache_dir=None, workers: int = 2,
                 y_points: int | None = None, speed_fractions=None):
        if moves not in MOVES:
            raise InputError("moves", moves, f"must be one of {', '.join(MOVES)}", "pickplace")
        self.sc = sc
        self.moves = moves
        self._has_limits = any(lk.theta_min_deg is not None or lk.theta_max_deg is not None
                               or lk.speed_max is not None for lk in sc.arm.links)
        self.fallbacks = 0
        self.empty = ArmModel.of(sc.arm, sc.torque_max)
        self.loaded = ArmModel.of(sc.arm, sc.torque_max, sc.payload)
        h = hold_toward(sc.home)
        self.home = JointState.rest(tracking_state(sc.arm, sc.home, (0, 0), h, sc.elbow).q)
        held = hold_toward(sc.place)
        self.place_held = held
        self.release_start = tracking_state(sc.arm, sc.place, sc.place_velocity, held, sc.elbow)
        end_p = sc.place + sc.place_velocity * sc.release_dwell
        self.release_end = tracking_state(sc.arm, end_p, sc.place_velocity, held, sc.elbow)
        if sc.release_dwell > 0 and dwell_ratio(self.loaded, sc.place, sc.place_velocity,
                                                sc.release_dwell, held, sc.elbow) > LIMIT:
            raise InfeasibleError("the release dwell needs more torque than the bounds")
        self.ret = min_time_move(self.empty, self.release_end, self.home)
        # cached travel estimate for the proactive policy: release end -> grasp at the
        # downstream end of the area (latest grasp start) at full speed
        y_late = sc.belt.downstream - sc.belt.direction * sc.speed * sc.grasp_dwell
        g, _ = grasp_state(self.empty, sc.belt, y_late, sc.speed, sc.elbow)
        try:
            self.t_reach = min_time_move(self.empty, self.release_end, g).T
        except InfeasibleError:
            # no septic move reaches the moving grasp state: estimate with the
            # rest-to-rest move to the same configuration (the proactive policy only)
            self.t_reach = min_time_move(self.empty, self.release_end, JointState.rest(g.q)).T
        try:
            self.ret = self.stretch_to_limits(self.empty, self.ret, "the return home")
        except InfeasibleError:
            # the septic shape cannot keep the limits: the minimum-time move does (it is
            # solved under them), verified like a library move
            self.ret = self._optimal_return()
            why = self.limit_violation(self.ret)
            if why:
                raise InfeasibleError(f"the return home breaks {why}") from None
        self.lib = None
        if moves in ("library", "optimal"):
            self._build_library(cache_dir, workers, y_points, speed_fractions)

    # ------------------------------------------------------------------
    # the move library (moves = "library" / "optimal")
    # ------------------------------------------------------------------
    def _build_library(self, cache_dir, workers, y_points, speed_fractions):
        from .library import SPEED_FRACTIONS, Y_POINTS, Shape, ShapedMove, build_family, move_ratio
        from .optimal import End, min_time
        sc = self.sc
        ny = y_points or Y_POINTS
        fr = tuple(speed_fractions or SPEED_FRACTIONS)
        ys = np.linspace(sc.belt.y_lo, sc.belt.y_hi, ny)
        vs = np.array(fr) * sc.speed

        def grasp(y, v):
            g, _ = grasp_state(self.empty, sc.belt, y, v, sc.elbow)
            return g

        def grasp_end(y, v):
            held = hold_toward(sc.belt.point(y))
            return tracking_state(sc.arm, sc.belt.point(y), sc.belt.velocity(v), held, sc.elbow)

        rs, rel = self.release_start, self.release_end
        kw = dict(workers=workers, cache_dir=cache_dir)
        self.lib = {
            "home": build_family("intercept-home", self.empty.arm, self.empty.torque_max,
                                 lambda y, v: (self.home.q, self.home.v, grasp(y, v).q, grasp(y, v).v),
                                 ys, vs, **kw),
            "release": build_family("intercept-release", self.empty.arm, self.empty.torque_max,
                                    lambda y, v: (rel.q, rel.v, grasp(y, v).q, grasp(y, v).v),
                                    ys, vs, **kw),
            "carry": build_family("carry", self.loaded.arm, self.loaded.torque_max,
                                  lambda y, v: (grasp_end(y, v).q, grasp_end(y, v).v, rs.q, rs.v),
                                  ys, vs, **kw),
        }
        # the return home: one optimal move, verified as a shaped move
        try:
            mv = min_time(self.empty.arm, End.joint(rel.q, rel.v), End.joint(self.home.q),
                          self.empty.torque_max, intervals=40)
            ret = ShapedMove(rel, self.home, mv.T, Shape.of(mv))
            if move_ratio(self.empty, ret) <= LIMIT and ret.T < self.ret.T:
                self.ret = ret
        except InfeasibleError:
            pass

    def _optimal_return(self):
        from .library import Shape, ShapedMove, move_ratio
        from .optimal import End, min_time
        rel = self.release_end
        mv = min_time(self.empty.arm, End.joint(rel.q, rel.v), End.joint(self.home.q),
                      self.empty.torque_max, intervals=40)
        ret = ShapedMove(rel, self.home, mv.T, Shape.of(mv))
        if move_ratio(self.empty, ret) > LIMIT:
            raise InfeasibleError("the return home: the minimum-time move fails its check")
        return ret

    def _library_intercept(self, state, at_home, t0, y0, speed):
        """Earliest grasp with a library move (None: fall back to the septic planner)."""
        from .library import shaped
        sc, bl = self.sc, self.sc.belt
        fam = self.lib["home" if at_home else "release"]
        t_a, t_b = bl.window(y0, t0, speed, sc.grasp_dwell)
        if not t_a <= t_b:
            return None
        y_at = lambda t: y0 + bl.direction * speed * (t - t0)  # noqa: E731
        t_g = t_a
        for _ in range(8):
            T = fam.time(y_at(t_g), speed)
            if not math.isfinite(T):
                return None
            new = max(t_a, t0 + T)
            if abs(new - t_g) <= 1e-9:
                break
            t_g = new
        for _ in range(4):
            if t_g > t_b:
                return None
            y = y_at(t_g)
            try:
                g, held = grasp_state(self.empty, bl, y, speed, sc.elbow)
            except (UnreachableError, InfeasibleError):
                return None
            T_lib = fam.time(y, speed)
            if not math.isfinite(T_lib):
                return None
            # an idle arm at rest waits and starts just in time; a moving one starts at t0
            D = T_lib if at_home else t_g - t0
            mv = shaped(self.empty, fam, state, g, y, speed, T_min=D)
            if mv is None and not at_home:
                # the window opens later than the library move needs: a septic move of
                # exactly that duration, if it verifies on the fine grid (one kernel call)
                sep = Move(state, g, D)
                if self.empty.ratio(state, g, D, FINE) <= LIMIT:
                    mv = sep
            if mv is None:
                return None
            origin = t_g - mv.T
            if origin < t0 - 1e-12:  # the verified move needs longer: a later grasp
                t_g = t0 + mv.T
                continue
            r = dwell_ratio(self.loaded, bl.point(y), bl.velocity(speed), sc.grasp_dwell, held,
                            sc.elbow)
            if r > LIMIT:
                return None
            return Intercept(True, "", max(origin, t0), t_g, mv, y, held, g, 0)
        return None

    def _carry(self, g_end, y_ge, v):
        if self.lib is not None:
            from .library import shaped
            mv = shaped(self.loaded, self.lib["carry"], g_end, self.release_start, y_ge, v)
            if mv is not None:
                return mv
            self.fallbacks += 1
        return self.stretch_to_limits(self.loaded, min_time_move(self.loaded, g_end,
                                                                 self.release_start), "the carry")

    def stretch_to_limits(self, model, mv, what):
        """The septic move lengthened (×1.03 steps, torques checked on the fine grid) until it
        keeps the design's joint and speed limits; InfeasibleError if none up to 20× does."""
        why = self.limit_violation(mv)
        T = mv.T
        while why:
            T *= 1.03
            if T > 20 * mv.T:
                raise InfeasibleError(f"{what} (septic) breaks {why} at every duration up to "
                                      f"{T:.3g} s")
            cand = Move(mv.start, mv.end, T)
            if model.ratio(mv.start, mv.end, T, FINE) <= LIMIT:
                why = self.limit_violation(cand)
                if not why:
                    return cand
        return mv

    def limit_violation(self, mv) -> str:
        """'' or which of the design's joint limits / motor speed limits the move breaks
        (checked on the fine grid; only when the design has such limits)."""
        arm = self.sc.arm
        if not self._has_limits:
            return ""
        t, q, w, *_ = mv.grid(FINE)
        for i, lk in enumerate(arm.links):
            if lk.theta_min_deg is not None and np.min(q[:, i]) < math.radians(lk.theta_min_deg) - 1e-9:
                return f"link {i + 1}'s theta_min_deg"
            if lk.theta_max_deg is not None and np.max(q[:, i]) > math.radians(lk.theta_max_deg) + 1e-9:
                return f"link {i + 1}'s theta_max_deg"
            if lk.speed_max is not None:
                rel = w[:, i] - (w[:, i - 1] if i else 0.0)
                if np.max(np.abs(rel)) > lk.speed_max * (1 + 1e-9):
                    return f"motor T{i + 1}{i + 2}'s speed_max"
        return ""

    def stream(self, products: int, seed: int, p: float):
        """Belt displacements at which products pass the detector, and the reject flags."""
        sc = self.sc
        rng = np.random.default_rng(seed)
        gaps = sc.speed / sc.rate * (1 + sc.jitter * rng.uniform(-1.0, 1.0, products))
        S = np.cumsum(gaps)
        reject = rng.random(products) < p
        return S, reject

    def _intercept(self, state, t_arm, y, speed, at_home=True) -> Intercept:
        """earliest_intercept (the library's first when it is built); a move that cannot be
        planned is an infeasible plan with its reason (never an abort of the shift)."""
        sc = self.sc
        if self.lib is not None and (state is self.home or state is self.release_end):
            plan = self._library_intercept(state, state is self.home, t_arm, y, speed)
            if plan is not None:
                return plan
            self.fallbacks += 1
        try:
            plan = earliest_intercept(self.empty, state, t_arm, sc.belt, y, speed,
                                      sc.grasp_dwell, sc.elbow, dwell_model=self.loaded)
        except (InfeasibleError, UnreachableError) as exc:
            return Intercept(False, f"intercept not planned ({exc})")
        why = self.limit_violation(plan.move) if plan.feasible else ""
        return Intercept(False, f"intercept breaks {why}") if why else plan

    @staticmethod
    def _settled(plan: Intercept, belt, t_arm) -> Intercept:
        """A grasp must start after the belt has finished changing speed."""
        if plan.feasible and plan.t_grasp < belt.settled(t_arm) - 1e-12:
            return Intercept(False, "belt still changing speed")
        return plan

    def _return_home(self, last):
        """The return move after the last catch: charged to that catch's cycle; its duration."""
        if last is not None:
            last.ret = self.ret
            last.cycle_time += self.ret.T
        return self.ret.T

    def run(self, products=None, seed=None, reject_probability=None, policy=None,
            keep=True) -> StationResult:
        sc = self.sc
        n = sc.products if products is None else int(products)
        seed = sc.seed if seed is None else int(seed)
        p = sc.reject_probability if reject_probability is None else float(reject_probability)
        policy = sc.policy if policy is None else policy
        S_all, flags = self.stream(n, seed, p)
        rej = np.flatnonzero(flags)
        belt = BeltClock(sc.speed) if sc.belt_acceleration is None else \
            RampBelt(sc.speed, sc.belt_acceleration)
        V1, d, bl = sc.speed, sc.belt.direction, sc.belt
        t_arm, state, at_home = 0.0, self.home, True
        busy = 0.0
        fallbacks0 = self.fallbacks
        phases = {"intercept": 0.0, "grasp": 0.0, "carry": 0.0, "release": 0.0, "return": 0.0}
        catches, missed, plan_times = [], [], []
        last: Catch | None = None
        i = 0
        while i < rej.size:
            k = rej[i]
            S_k = S_all[k]
            if belt.S(t_arm) < S_k:  # not yet detected: nothing waiting
                belt.set(t_arm, V1)
                if not at_home:
                    dt = self._return_home(last)
                    busy += dt
                    phases["return"] += dt
                    t_arm += dt
                    state, at_home = self.home, True
                    continue
                t_arm = max(t_arm, belt.t_of(S_k))
            y = sc.detect_y + d * (belt.planning_S(t_arm) - S_k)
            tp = time.perf_counter()
            plan = self._settled(self._intercept(state, t_arm, y, belt.speed), belt, t_arm)
            if not plan.feasible and policy == "slow":
                for lev in sc.slow_levels:
                    v = lev * V1
                    if v >= belt.speed:
                        continue
                    if isinstance(belt, RampBelt):  # the ramp to v starts now
                        trial_belt = RampBelt(belt.speed, belt.accel)
                        trial_belt.pieces = list(belt.pieces)
                        trial_belt.set(t_arm, v)
                        y_v = sc.detect_y + d * (trial_belt.planning_S(t_arm) - S_k)
                        trial = self._settled(self._intercept(state, t_arm, y_v, v),
                                              trial_belt, t_arm)
                    else:
                        trial = self._intercept(state, t_arm, y, v)
                    if trial.feasible:
                        plan = trial
                        belt.set(t_arm, v)
                        break
            plan_times.append(time.perf_counter() - tp)
            if not plan.feasible:
                missed.append((int(k), plan.reason))
                i += 1
                continue
            v = belt.speed
            t_ge = plan.t_grasp + sc.grasp_dwell
            y_ge = plan.grasp_y + d * v * sc.grasp_dwell
            try:
                g_end = tracking_state(sc.arm, bl.point(y_ge), bl.velocity(v), plan.held, sc.elbow)
                carry = self._carry(g_end, y_ge, v)
            except (InfeasibleError, UnreachableError) as exc:
                # the carry cannot be planned: the intercept is not committed, the reject
                # is missed with the reason, and the shift goes on
                missed.append((int(k), f"carry not planned ({exc})"))
                i += 1
                continue
            t_rel = t_ge + carry.T + sc.release_dwell
            c = Catch(int(k), plan.t_start, plan.t_grasp, v, plan.grasp_y, plan.held,
                      plan.move, carry, t_rel, cycle_time=t_rel - plan.t_start)
            busy += t_rel - plan.t_start
            phases["intercept"] += plan.t_grasp - plan.t_start
            phases["grasp"] += sc.grasp_dwell
            phases["carry"] += carry.T
            phases["release"] += sc.release_dwell
            if keep:
                catches.append(c)
            else:
                catches.append(c.cycle_time)
            last = c
            # belt policy at the end of the grasp
            new_v = V1
            if policy == "slow" and i + 1 < rej.size:
                S_next = S_all[rej[i + 1]]
                if belt.S(t_ge) >= S_next:  # already detected
                    y_next = sc.detect_y + d * (belt.S(t_ge) - S_next)
                    left = (bl.downstream - y_next) * d
                    need = t_rel + self.t_reach - t_ge + sc.grasp_dwell
                    if left - V1 * need < 0:
                        new_v = min(V1, max(0.0, 0.98 * left / need))
            belt.set(t_ge, new_v)
            t_arm, state, at_home = t_rel, self.release_end, False
            i += 1
        t_last_product = belt.t_of(S_all[-1]) if n else 0.0
        if belt.speed == 0 or not math.isfinite(t_last_product):
            belt.set(t_arm, V1)
            t_last_product = belt.t_of(S_all[-1])
        if not at_home:
            dt = self._return_home(last)
            busy += dt
            phases["return"] += dt
            t_arm += dt
        t_end = max(t_arm, t_last_product)
        cycles = [c.cycle_time if isinstance(c, Catch) else c for c in catches]
        if cycles and not keep:
            cycles[-1] = last.cycle_time
        reasons: dict[str, int] = {}
        for _, r in missed:
            reasons[r] = reasons.get(r, 0) + 1
        thr = n / t_last_product if t_last_product > 0 else sc.rate
        return StationResult(
            products=n, rejects=int(rej.size), caught=len(catches), missed=len(missed),
            missed_reasons=reasons,
            cycle_time_mean=float(np.mean(cycles)) if cycles else 0.0,
            cycle_time_max=float(np.max(cycles)) if cycles else 0.0,
            utilisation=busy / t_end if t_end > 0 else 0.0,
            belt_slowdown_time=belt.slow_time(V1, t_end),
            throughput=thr, nominal_throughput=sc.rate,
            throughput_loss=max(0.0, 1.0 - thr / sc.rate),
            duration=t_end,
            plan_time_mean=float(np.mean(plan_times)) if plan_times else 0.0,
            plan_time_max=float(np.max(plan_times)) if plan_times else 0.0,
            plan_time_median=float(np.median(plan_times)) if plan_times else 0.0,
            fallbacks=self.fallbacks - fallbacks0, moves=self.moves,
            catches=catches if keep else [], missed_list=missed, belt=belt,
            phase_share=_shares(phases, t_end))


def _shares(phases: dict, t_end: float) -> dict:
    if t_end <= 0:
        return {**{k: 0.0 for k in phases}, "idle": 1.0}
    out = {k: v / t_end for k, v in phases.items()}
    out["idle"] = max(0.0, 1.0 - sum(out.values()))
    return out


def simulate_station(sc: Scenario, products=None, seed=None, reject_probability=None,
                     policy=None) -> StationResult:
    """Simulate a shift (see the module docstring); deterministic for a seed."""
    return Station(sc).run(products, seed, reject_probability, policy)


def max_sustained_reject_rate(sc: Scenario, products: int = 300, seed=None, steps: int = 7,
                              station: Station | None = None) -> dict:
    """Highest reject probability (and rate, rejects/s) caught with no miss at full belt speed.

    Bisection on p in [0, 1] with policy ``"none"`` (belt 1 never slowed), the
    same seed (so rejects are nested in p), ``products`` products a run.
    """
    st = station or Station(sc)
    ok = lambda p: st.run(products, seed, p, "none", keep=False).missed == 0  # noqa: E731
    if ok(1.0):
        lo = 1.0
    else:
        lo, hi = 0.0, 1.0
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            if ok(mid):
                lo = mid
            else:
                hi = mid
    # the answer is known to the bisection's resolution only: p in [lo, lo + res)
    res = 0.0 if lo == 1.0 else 0.5 ** steps
    return {"probability": lo, "rate": lo * sc.rate, "products": int(products), "steps": steps,
            "resolution": res, "rate_resolution": res * sc.rate}


__all__ = ["BeltClock", "RampBelt", "Catch", "StationResult", "Station", "simulate_station",
           "max_sustained_reject_rate"]
