"""RedundancyResult: the verified optimised redundancy and its records.

A frozen record (keyword arguments only) of the motion at the top constant
speed V* on the exact check grid, with ``motion``, ``to_dict()`` (the
``maxspeed --redundancy optimal --json`` keys) and exact re-evaluation at any s
or speed.  V* in length/s (ft/s or m/s), lap time in s, torques in lb·ft or N·m.
Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dynamics import inverse_dynamics
from ..model import Arm
from .check import unloaded_arm
from .defaults import CHECK_SAMPLES
from .held import HeldAngle, held_angle_ik


@dataclass(frozen=True, eq=False, kw_only=True)
class RedundancyResult:
    """The optimised redundancy along the path at its top constant speed.

    Attributes
    ----------
    v_max : V*, length/s.   lap_time : path length / V*, s.
    s : (N,) arc lengths of the check grid.   points : (N, 2) p(s).
    theta, dtheta, ddtheta : (N, n) θ (rad), θ'(s), θ''(s) on that grid.
    torque : (N, n) motor torques at V* (= V*² τ(s)).
    held : indices of the held (varying) links; ``pair`` the solved pair.
    held_angle : :class:`HeldAngle` (callable: h, h', h'' at any s).
    turns : (n − 2,) whole turns of each held angle over a closed lap (0 or ±1).
    elbow : ±1, the pair's branch.   redundancy : "tool" or "first".
    full_turn : whether a full turn was allowed.
    limiting_motor, limiting_name, limiting_s, limiting_point : where the bound binds.
    torque_max : (n,) bounds.   peak_torque : (n,) max |T_i| at V* on the grid.
    peak_ratio : max_i,s |T_i|/Tmax_i at V* (≤ 1 up to rounding).
    min_sin : smallest |sin| of the pair's relative angle (distance from a singularity).
    fixed_v_max : V* of the planning module's constant hold of the same links at
        the arm's initial angles (None if it could not be computed).
    guesses : list of dicts {label, turns, elbow, v_max, status, exact} for every start
        and stage; ``exact`` True: ``v_max`` is the exact fine-grid check's (the polishes,
        the best coefficient solution); False: on the stage's own samples or nodes (a
        transcription's figure, not verified between them).
    seconds : wall time.
    free_v_max : ``method="free"`` only: V* of the all-angle transcription on its
        nodes (finite differences; an estimate of the attainable V*, not checked).
    lap : "periodic" or "open" (one open lap: end poses and rates free).
    web_speed : v0 of a web seam (length/s along +y; 0 otherwise): then ``points`` are the
        tip's targets in the robot's frame at t = s / V* (:mod:`robopt.redundancy.web`).
    window, window_limits : on the web, the feasible constant speeds [V_lo, V*] of this
        held angle and what closes each end (None / {} otherwise).
    web_steps : on the web, the fixed-point steps [{v_assumed, v_max}].
    """

    v_max: float
    lap_time: float
    s: np.ndarray
    points: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    torque: np.ndarray
    held: tuple
    pair: tuple
    held_angle: HeldAngle
    turns: np.ndarray
    elbow: int
    redundancy: str
    full_turn: bool
    limiting_motor: int
    limiting_name: str
    limiting_s: float
    limiting_point: np.ndarray
    torque_max: np.ndarray
    peak_torque: np.ndarray
    peak_ratio: float
    min_sin: float
    fixed_v_max: float | None
    guesses: list = field(default_factory=list)
    seconds: float = 0.0
    free_v_max: float | None = None
    lap: str = "periodic"
    web_speed: float = 0.0
    window: list | None = None
    window_limits: dict = field(default_factory=dict)
    web_steps: list = field(default_factory=list)
    _arm: Arm = field(default=None, repr=False)
    _table: object = field(default=None, repr=False)

    @property
    def converged(self) -> bool:
        """True: a RedundancyResult is only returned after its exact fine-grid check."""
        return True

    @property
    def starts(self) -> int:
        """Number of starts tried (each in ``guesses``)."""
        return len(self.guesses)

    @property
    def message(self) -> str:
        checked = [g for g in self.guesses if g.get("exact")]
        best = max(checked, key=lambda g: g.get("v_max") or 0.0) if checked else {}
        return (f"V* from the exact check on {self.s.size} points; best start, checked exactly: "
                f"{best.get('label', '-')}")

    @property
    def motion(self):
        """The verified motion at V* (:class:`robopt.planning.Motion`, ω = V θ', α = V² θ'';
        ``ik`` None: the held angle varies)."""
        from ..planning import Motion
        V = self.v_max
        return Motion(self.s / V, self.s, V, self.web_speed, self.points, self.theta,
                      V * self.dtheta,
                      V * V * self.ddtheta, None)

    def to_dict(self) -> dict:
        """The figures (``maxspeed --redundancy optimal --json`` keys; design units)."""
        return {"v_max": self.v_max, "lap_time": self.lap_time,
                "limiting_motor": {"name": self.limiting_name, "index": self.limiting_motor,
                                   "kind": "torque"},
                "peak_torque": np.asarray(self.peak_torque).tolist(),
                "torque_max": np.asarray(self.torque_max).tolist(),
                "peak_ratio": self.peak_ratio, "limiting_s": self.limiting_s,
                "limiting_point": np.asarray(self.limiting_point).tolist(),
                "lap": self.lap, "turns": np.asarray(self.turns).tolist(), "elbow": self.elbow,
                "full_turn": self.full_turn, "fixed_v_max": self.fixed_v_max,
                "min_sin": self.min_sin, "free_v_max": self.free_v_max,
                "guesses": [{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                             for k, v in g.items()} for g in self.guesses],
                "converged": self.converged, "message": self.message, "starts": self.starts,
                "seconds": self.seconds, "samples": int(self.s.size),
                "web_speed": self.web_speed, "window": self.window,
                "window_limits": self.window_limits, "web_steps": self.web_steps}

    def ik_at(self, s):
        """(θ, θ', θ'') (N, n) at arc lengths ``s`` — exact, any s in [0, length]."""
        return held_angle_ik(self._arm, self._table, self.held_angle, list(self.held), self.pair,
                   self.elbow, np.atleast_1d(np.asarray(s, dtype=float)))[:3]

    def torque_at(self, s, speed=None):
        """(N, n) motor torques at arc lengths ``s`` at constant ``speed`` (default V*).

        On the web the curve in the robot's frame depends on the speed: only V* itself is
        exact there (another ``speed`` gives the torques along the curve of V*)."""
        V = self.v_max if speed is None else float(speed)
        th, d1, d2 = self.ik_at(s)
        return V * V * inverse_dynamics(unloaded_arm(self._arm), th, d1, d2)

    def peak_ratio_at(self, speed, samples=CHECK_SAMPLES):
        """max_i,s |T_i|/Tmax_i at constant ``speed`` — the peak-torque form of the problem."""
        s = np.linspace(0.0, self._table.total, int(samples))
        return float(np.max(np.abs(self.torque_at(s, speed)) / self.torque_max))
