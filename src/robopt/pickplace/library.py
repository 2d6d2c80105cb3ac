"""A precomputed library of minimum-time moves for the station, used in real time.

The station's moves start and end at a few kinds of state: the intercept runs
from home (at rest) or from the end of the release dwell to a grasp on belt 1
(the tip on the item at y, moving with belt 1 at speed v, link 0 held); the
carry runs from the end of a grasp (y, v) to the start of the release dwell.
The library holds the minimum-time move (:mod:`.optimal`, bang-bang, verified)
of each family on a grid of pick points y along the work area × belt speeds v,
solved by continuation along y (each point warm-started from its neighbour, so
a family stays in one configuration class and can be interpolated).  Families
are built in parallel on worker processes and cached on disk (``.npz``) under a
key hashing the arm, the torque bounds, the payload, the end states and the grid.

At run time a move for (y, v) is the bilinear blend of the four neighbouring
library moves in normalised time x = t/T (each a piecewise-quadratic θ(x) on
the same nodes, so the blend is one too), plus a cubic Hermite correction that
puts the exact end states (position and velocity) on it, with a duration
``T >= `` the blended minimum time.  It is **verified** before it is committed:
motor torques by :func:`robopt.dynamics.inverse_dynamics` on the fine grid (16
points per interval, both sides of each node) within :data:`~.moves.LIMIT` of
the bounds; otherwise the duration is stretched a little and checked again,
and the caller falls back to the septic move.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import arm_from_dict, arm_to_dict
from .moves import LIMIT, JointState

#: Pick points along the work area and belt-speed fractions of V1 (default grid).
Y_POINTS = 9
SPEED_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
INTERVALS = 40
PER_INTERVAL = 16
#: Largest node-angle difference (rad) between the corner moves of a cell that are blended.
BLEND_TOL = 0.35
#: Duration stretches tried when a blended move fails its check.
STRETCHES = (1.0, 1.01, 1.03, 1.06, 1.1, 1.15, 1.25)


@dataclass(frozen=True, eq=False)
class Shape:
    """θ(x) on x in [0, 1], N uniform intervals: node values P (N+1, n), slopes D1
    (N+1, n) = dθ/dx and per-interval curvatures D2 (N, n) = d²θ/dx²."""

    P: np.ndarray
    D1: np.ndarray
    D2: np.ndarray

    @classmethod
    def of(cls, mv) -> "Shape":
        T = mv.T
        return cls(mv.theta.copy(), mv.omega * T, mv.u * T * T)

    def blend(self, other: "Shape", lam: float) -> "Shape":
        return Shape((1 - lam) * self.P + lam * other.P, (1 - lam) * self.D1 + lam * other.D1,
                     (1 - lam) * self.D2 + lam * other.D2)


@dataclass(frozen=True, eq=False)
class ShapedMove:
    """A move of duration ``T`` from ``start`` to ``end`` (JointStates): a library shape
    plus the cubic correction to the exact end positions and velocities.
    Same interface as :class:`.moves.Move`: ``T``, ``start``, ``end``, ``sample``, ``grid``."""

    start: JointState
    end: JointState
    T: float
    shape: Shape

    def _corr(self):
        s, e, T = self.start, self.end, self.T
        return (s.q - self.shape.P[0], s.v * T - self.shape.D1[0],
                e.q - self.shape.P[-1], e.v * T - self.shape.D1[-1])

    def sample_x(self, x):
        """θ, θ', θ'', θ''' in x (each (M, n)) at normalised times x (M,)."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        N = self.shape.D2.shape[0]
        k = np.minimum((x * N).astype(int), N - 1)
        return self._at(k, x)

    def _at(self, k, x, basis=None):
        N = self.shape.D2.shape[0]
        tau = (x - k / N)[:, None]
        sh = self.shape
        q = sh.P[k] + sh.D1[k] * tau + 0.5 * sh.D2[k] * tau ** 2
        d1 = sh.D1[k] + sh.D2[k] * tau
        d2 = sh.D2[k]
        C = np.stack(self._corr())                      # (4, n)
        H, H1, H2 = basis if basis is not None else _hermite(x)
        q = q + H @ C
        d1 = d1 + H1 @ C
        d2 = d2 + H2 @ C
        d3 = np.broadcast_to(np.array([12.0, 6.0, -12.0, 6.0]) @ C, q.shape)
        return q, d1, d2, d3

    def sample(self, t):
        """q, q̇, q̈, q⃛ at times t in [0, T]: four (M, n) arrays."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q, d1, d2, d3 = self.sample_x(t / self.T)
        T = self.T
        return q, d1 / T, d2 / T ** 2, d3 / T ** 3

    def grid(self, samples: int = 513):
        t = np.linspace(0.0, self.T, samples)
        return (t, *self.sample(t))

    def fine(self, per_interval: int = PER_INTERVAL):
        """(t, q, q̇, q̈) with every interval sampled from its own polynomial, both ends."""
        N = self.shape.D2.shape[0]
        k, xs, basis = _fine_grid(N, per_interval)
        q, d1, d2, _ = self._at(k, xs, basis)
        T = self.T
        return xs * T, q, d1 / T, d2 / T ** 2


def _hermite(x):
    X = np.asarray(x, dtype=float)[:, None]
    H = np.hstack([2 * X ** 3 - 3 * X ** 2 + 1, X ** 3 - 2 * X ** 2 + X, -2 * X ** 3 + 3 * X ** 2,
                   X ** 3 - X ** 2])
    H1 = np.hstack([6 * X ** 2 - 6 * X, 3 * X ** 2 - 4 * X + 1, -6 * X ** 2 + 6 * X,
                    3 * X ** 2 - 2 * X])
    H2 = np.hstack([12 * X - 6, 6 * X - 4, -12 * X + 6, 6 * X - 2])
    return H, H1, H2


_GRIDS: dict = {}


def _fine_grid(N, per_interval):
    key = (N, per_interval)
    if key not in _GRIDS:
        x = np.linspace(0.0, 1.0, per_interval)
        k = np.repeat(np.arange(N), per_interval)
        xs = (k + np.tile(x, N)) / N
        _GRIDS[key] = (k, xs, _hermite(xs))
    return _GRIDS[key]


def move_ratio(model, mv: ShapedMove) -> float:
    """Fine-grid peak of |T_i| / bound_i (inverse dynamics) of a shaped move."""
    from ..dynamics import inverse_dynamics
    _, q, w, a = mv.fine()
    return float(np.max(np.abs(inverse_dynamics(model.arm, q, w, a)) / model.torque_max))


# --------------------------------------------------------------------------
# Building (worker processes) and the disk cache
# --------------------------------------------------------------------------

def _chain(job):
    """Worker: minimum-time moves along one family, by continuation over its ends."""
    from .optimal import End, min_time
    arm = arm_from_dict(job["arm"])
    bounds = np.asarray(job["bounds"])
    out_T, out_P, out_D1, out_D2 = [], [], [], []
    prev = None
    for (q0, w0, q1, w1) in job["ends"]:
        s, e = End.joint(np.array(q0), np.array(w0)), End.joint(np.array(q1), np.array(w1))
        mv = None
        for guess in ((prev, None) if prev is not None else (None,)):
            try:
                mv = min_time(arm, s, e, bounds, intervals=job["intervals"], guess=guess)
                break
            except Exception:  # noqa: BLE001 - a hole in the library, filled by the fallback
                mv = None
        if mv is None:
            out_T.append(math.nan)
            n = arm.n
            N = job["intervals"]
            out_P.append(np.full((N + 1, n), np.nan))
            out_D1.append(np.full((N + 1, n), np.nan))
            out_D2.append(np.full((N, n), np.nan))
            continue
        prev = mv
        sh = Shape.of(mv)
        out_T.append(mv.T)
        out_P.append(sh.P)
        out_D1.append(sh.D1)
        out_D2.append(sh.D2)
    return np.array(out_T), np.array(out_P), np.array(out_D1), np.array(out_D2)


class Family:
    """Minimum-time moves on the grid ys × vs: T (nv, ny) and the shapes."""

    def __init__(self, ys, vs, T, P, D1, D2):
        self.ys, self.vs = np.asarray(ys), np.asarray(vs)
        self.T, self.P, self.D1, self.D2 = T, P, D1, D2

    def locate(self, y, v):
        """(i, j, ly, lv) of the cell holding (y, v), or None outside the grid / on a hole."""
        ys, vs = self.ys, self.vs
        if not (ys[0] - 1e-12 <= y <= ys[-1] + 1e-12 and vs[0] - 1e-12 <= v <= vs[-1] + 1e-12):
            return None
        j = int(min(max(np.searchsorted(ys, y) - 1, 0), ys.size - 2))
        i = int(min(max(np.searchsorted(vs, v) - 1, 0), vs.size - 2)) if vs.size > 1 else 0
        ly = (y - ys[j]) / (ys[j + 1] - ys[j])
        lv = (v - vs[i]) / (vs[i + 1] - vs[i]) if vs.size > 1 else 0.0
        cell = self.T[i:i + 2, j:j + 2]
        if not np.all(np.isfinite(cell)):
            return None
        return i, j, min(max(ly, 0.0), 1.0), min(max(lv, 0.0), 1.0)

    def time(self, y, v) -> float:
        loc = self.locate(y, v)
        if loc is None:
            return math.nan
        i, j, ly, lv = loc
        c = self.T[i:i + 2, j:j + 2]
        i1 = min(i + 1, c.shape[0] - 1 + i)
        return float((1 - lv) * ((1 - ly) * c[0, 0] + ly * c[0, 1])
                     + lv * ((1 - ly) * c[-1, 0] + ly * c[-1, 1])) if i1 >= i else math.nan

    def shape(self, y, v) -> Shape | None:
        """The blended shape at (y, v); where the cell's corner moves are of different
        configuration classes (node angles more than :data:`BLEND_TOL` apart) the nearest
        corner's shape alone (the end correction takes up the difference)."""
        loc = self.locate(y, v)
        if loc is None:
            return None
        i, j, ly, lv = loc
        i2 = min(i + 1, self.vs.size - 1)
        w = [((i, j), (1 - lv) * (1 - ly)), ((i, j + 1), (1 - lv) * ly),
             ((i2, j), lv * (1 - ly)), ((i2, j + 1), lv * ly)]
        used = [(a, c) for a, c in w if c > 0]
        ref = self.P[used[0][0]]
        if any(np.max(np.abs(self.P[a] - ref)) > BLEND_TOL for a, _ in used[1:]):
            a = max(w, key=lambda e: e[1])[0]
            return Shape(self.P[a], self.D1[a], self.D2[a])
        P = sum(c * self.P[a] for a, c in w)
        D1 = sum(c * self.D1[a] for a, c in w)
        D2 = sum(c * self.D2[a] for a, c in w)
        return Shape(P, D1, D2)


def cache_key(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=float).encode()).hexdigest()[:20]


def build_family(name, arm, bounds, ends_of, ys, vs, *, intervals=INTERVALS, workers=2,
                 cache_dir=None) -> Family:
    """The family ``name``: for each v in vs a continuation chain over ys; ``ends_of(y, v)``
    gives (q0, w0, q1, w1).  Cached in ``cache_dir`` (None: no cache) under a key hashing
    everything that determines it."""
    ends = [[tuple(np.asarray(a, dtype=float).tolist() for a in ends_of(y, v)) for y in ys]
            for v in vs]
    key = cache_key({"name": name, "arm": arm_to_dict(arm), "bounds": list(map(float, bounds)),
                 "ends": ends, "ys": list(map(float, ys)), "vs": list(map(float, vs)),
                 "intervals": intervals, "version": 1})
    path = Path(cache_dir) / f"moves-{name}-{key}.npz" if cache_dir else None
    if path is not None and path.is_file():
        d = np.load(path)
        return Family(d["ys"], d["vs"], d["T"], d["P"], d["D1"], d["D2"])
    jobs = [{"arm": arm_to_dict(arm), "bounds": list(map(float, bounds)), "ends": row,
             "intervals": intervals} for row in ends]
    if workers and workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            res = list(ex.map(_chain, jobs))
    else:
        res = [_chain(j) for j in jobs]
    T = np.array([r[0] for r in res])
    P, D1, D2 = (np.array([r[k] for r in res]) for k in (1, 2, 3))
    fam = Family(ys, vs, T, P, D1, D2)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, ys=np.asarray(ys), vs=np.asarray(vs), T=T, P=P, D1=D1, D2=D2)
        os.replace(tmp, path)
    return fam


def shaped(model, fam: Family, start: JointState, end: JointState, y, v, T_min=None):
    """The verified blended move for (y, v) of duration >= the library's time (or
    ``T_min`` if larger), or None when the cell is empty or no stretch verifies."""
    sh = fam.shape(y, v)
    if sh is None:
        return None
    T0 = fam.time(y, v)
    if T_min is not None:
        T0 = max(T0, T_min)
    for k in STRETCHES:
        mv = ShapedMove(start, end, T0 * k, sh)
        if move_ratio(model, mv) <= LIMIT:
            return mv
    return None


__all__ = ["Shape", "ShapedMove", "Family", "build_family", "shaped", "move_ratio", "cache_key",
           "Y_POINTS", "SPEED_FRACTIONS"]
