"""Motor torque models: the thesis's Fourier form and tabulated histories.

A model is called as ``model(t)`` with t of shape (N,) and returns (N, n)
motor torques (T12, T23, ... as the motors apply them; lb·ft or N·m).

Fourier layout (thesis §3.2, SPEC §3): per motor ``a0`` then ``(a_k, b_k, c_k)``
for each of K terms, motors in order from the base::

    T_i(t) = a0 + Σ_k [a_k cos(b_k t) + c_k sin(b_k t)]

so a motor has 1 + 3K numbers and the whole vector n (1 + 3K); for n = 3 and
K = 1 this is the thesis's X1..X12.  The frequencies b_k (rad/s) are free
design variables, not harmonics of one base frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import InputError


def fourier_size(n_motors: int, terms: int) -> int:
    """Number of design variables of an n-motor, K-term Fourier model."""
    return n_motors * (1 + 3 * terms)


def fourier_terms(n_motors: int, size: int, source: str = "--fourier") -> int:
    """K such that size == n (1 + 3K); InputError otherwise."""
    per = size / n_motors if n_motors else 0
    if size % n_motors or (per - 1) % 3 or per < 1:
        allowed = ", ".join(str(fourier_size(n_motors, k)) for k in range(0, 4))
        raise InputError("fourier", f"{size} values",
                         f"needs n(1 + 3K) values for n = {n_motors} motors "
                         f"(K terms each): {allowed}, ...", source)
    return int((per - 1) // 3)


@dataclass(frozen=True)
class FourierTorque:
    """Fourier torque model; ``x`` is the flat design vector (layout above)."""

    x: tuple[float, ...]
    n_motors: int

    def __post_init__(self):
        x = tuple(float(v) for v in self.x)
        if not all(np.isfinite(x)):
            raise InputError("fourier", self.x, "values must be finite")
        object.__setattr__(self, "x", x)
        fourier_terms(self.n_motors, len(x))

    @property
    def terms(self) -> int:
        return fourier_terms(self.n_motors, len(self.x))

    def coefficients(self):
        """(a0 (n,), a (n, K), b (n, K), c (n, K))."""
        K = self.terms
        X = np.asarray(self.x).reshape(self.n_motors, 1 + 3 * K)
        abc = X[:, 1:].reshape(self.n_motors, K, 3)
        return X[:, 0], abc[..., 0], abc[..., 1], abc[..., 2]

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        a0, a, b, c = self.coefficients()
        ph = t[:, None, None] * b[None]
        return a0[None] + (a[None] * np.cos(ph) + c[None] * np.sin(ph)).sum(axis=2)

    def derivative(self, t) -> np.ndarray:
        """(N, n) dT/dt."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        _, a, b, c = self.coefficients()
        ph = t[:, None, None] * b[None]
        return (b[None] * (-a[None] * np.sin(ph) + c[None] * np.cos(ph))).sum(axis=2)


@dataclass(frozen=True)
class TabulatedTorque:
    """Torque histories given at times; interpolated ``linear`` or ``cubic``.

    Outside [t0, tN] the end values are held (a motor does not extrapolate).
    """

    times: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    kind: str = "cubic"

    def __post_init__(self):
        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise InputError("torque.times", self.times, "needs at least 2 times")
        if v.ndim != 2 or v.shape[0] != t.size:
            raise InputError("torque.values", v.shape, f"must be ({t.size}, n_motors)")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise InputError("torque", "non-finite", "times and values must be finite")
        if np.any(np.diff(t) <= 0):
            raise InputError("torque.times", self.times, "must be strictly increasing")
        if self.kind not in ("linear", "cubic"):
            raise InputError("torque.kind", self.kind, "must be 'linear' or 'cubic'")
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_v", v)
        if self.kind == "cubic":
            object.__setattr__(self, "_spline", CubicSpline(t, v, axis=0, bc_type="natural"))

    @property
    def n_motors(self) -> int:
        return self._v.shape[1]

    def __call__(self, t) -> np.ndarray:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self._t[0], self._t[-1])
        if self.kind == "cubic":
            return self._spline(t)
        return np.stack([np.interp(t, self._t, self._v[:, j]) for j in range(self.n_motors)], axis=1)


@dataclass(frozen=True)
class PiecewiseFourierTorque:
    """A Fourier model per stroke (``robopt.synthesis_strokes``): piece j acts for
    ``durations[j]`` s, from t_j = durations[0] + ... + durations[j-1], with its
    own clock t - t_j (each piece is a :class:`FourierTorque` of its own order);
    the last piece's model continues after its duration.  Torques may jump
    between pieces (the arm rests, or nearly, at the joins)."""

    pieces: tuple[FourierTorque, ...]
    durations: tuple[float, ...]

    def __post_init__(self):
        pieces = tuple(self.pieces)
        d = tuple(float(v) for v in self.durations)
        if not pieces or not all(isinstance(p, FourierTorque) for p in pieces):
            raise InputError("pieces", len(pieces), "needs at least one Fourier model")
        if len(d) != len(pieces) or not all(np.isfinite(v) and v > 0 for v in d):
            raise InputError("durations", list(d), f"needs {len(pieces)} finite durations > 0, one per piece")
        if len({p.n_motors for p in pieces}) != 1:
            raise InputError("pieces", [p.n_motors for p in pieces], "every piece needs the same motors")
        object.__setattr__(self, "pieces", pieces)
        object.__setattr__(self, "durations", d)

    @property
    def n_motors(self) -> int:
        return self.pieces[0].n_motors

    @property
    def starts(self) -> np.ndarray:
        """(P,) t_j, when each piece begins (s)."""
        return np.concatenate([[0.0], np.cumsum(self.durations[:-1])])

    def piece_of(self, t) -> np.ndarray:
        """Index of the piece acting at each time (a join belongs to the piece it starts)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.pieces) - 1)

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        j = self.piece_of(t)
        out = np.empty((t.size, self.n_motors))
        t0 = self.starts
        for k in np.unique(j):
            sel = j == k
            out[sel] = self.pieces[k](t[sel] - t0[k])
        return out

    def to_dict(self) -> list[dict]:
        """The ``pieces`` of a synthesis record: {"t_start", "duration", "terms", "x"} each."""
        return [{"t_start": float(t0), "duration": d, "terms": p.terms, "x": list(p.x)}
                for t0, d, p in zip(self.starts, self.durations, self.pieces)]

    @classmethod
    def from_dict(cls, pieces, n_motors: int, source=None) -> "PiecewiseFourierTorque":
        """Rebuild from a synthesis record's ``pieces``."""
        if not isinstance(pieces, (list, tuple)) or not pieces:
            raise InputError("pieces", pieces, "a non-empty list of {duration, x}", source)
        try:
            return cls(tuple(FourierTorque(tuple(p["x"]), n_motors) for p in pieces),
                       tuple(float(p["duration"]) for p in pieces))
        except (KeyError, TypeError, ValueError):
            raise InputError("pieces", "malformed", "each piece needs 'duration' (s) and 'x'", source) from None


def model_from_record(record: dict, n_motors: int, source=None):
    """The torque model of a synthesis record (``SynthesisResult.to_dict``, ``robopt
    synthesize --json``): its strokes' :class:`PiecewiseFourierTorque` when it has
    ``pieces``, else the :class:`FourierTorque` of its ``x``."""
    if record.get("pieces"):
        return PiecewiseFourierTorque.from_dict(record["pieces"], n_motors, source=source)
    if record.get("x") is None:
        raise InputError("synthesis", "no model", "a synthesis record with 'x' or 'pieces'", source)
    try:
        return FourierTorque(tuple(float(v) for v in record["x"]), n_motors)
    except (TypeError, ValueError):
        raise InputError("x", "malformed", "a list of numbers, n (1 + 3K) of them", source) from None
