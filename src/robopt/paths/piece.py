"""One stretch of a path between two parameter values (:class:`PathPiece`).

The synthesis's strokes (``robopt.synthesis_strokes``) solve each stretch
between two corners of the user's path as a path of its own; this is that
stretch, re-parametrised linearly to ``v`` in [0, 1] and moved by ``offset``:
``q(v) = p(u0 + v (u1 - u0)) + offset`` (a stroke drawn on the fabric, begun at
time t, is the piece moved by the distance the fabric travelled by then).  Lengths in the parent's units, the parent's
frame (absolute or on the web).
"""

from __future__ import annotations

import numpy as np

from robopt.errors import InputError

from .base import Path


class PathPiece(Path):
    """The part of ``parent`` with parameter ``u`` in [u0, u1] (0 <= u0 < u1 <= 1),
    translated by ``offset`` (length units)."""

    kind = "piece"

    def __init__(self, parent: Path, u0: float, u1: float, offset=(0.0, 0.0), **common):
        common.setdefault("frame", parent.frame)
        super().__init__(**common)
        u0, u1 = float(u0), float(u1)
        if not (np.isfinite(u0) and np.isfinite(u1) and 0.0 <= u0 < u1 <= 1.0):
            raise InputError("piece", [u0, u1], "parameters 0 <= u0 < u1 <= 1")
        self._set("_parent", parent)
        self._set("_u0", u0)
        self._set("_u1", u1)
        off = np.asarray(offset, dtype=float)
        if off.shape != (2,) or not np.all(np.isfinite(off)):
            raise InputError("offset", offset, "two finite lengths (x, y)")
        self._set("_offset", off)
        b = np.asarray(parent.breakpoints, dtype=float)
        self._set("_inner_breaks", np.sort(b[(b > u0) & (b < u1)]))

    @property
    def closed(self):
        return False

    @property
    def breakpoints(self):
        return (self._inner_breaks - self._u0) / (self._u1 - self._u0)

    def _u(self, v):
        u = np.clip(self._u0 + v * (self._u1 - self._u0), 0.0, 1.0)
        # the piece's breakpoints land exactly on the parent's: (b - u0) / (u1 - u0) mapped
        # back may miss b by an ulp, and one-sided derivatives just past a join are the next
        # segment's on both sides (measured: a web keyhole's corner 0.1 ft along it, lost
        # after the launch moved the piece's start by 0.0025 ft)
        b = self._inner_breaks
        if b.size:
            k = np.clip(np.searchsorted(b, u), 1, b.size) - 1
            for kk in (k, np.minimum(k + 1, b.size - 1)):
                u = np.where(np.abs(u - b[kk]) <= 8 * np.finfo(float).eps, b[kk], u)
        return u

    def _point(self, v):
        return self._parent._point(self._u(v)) + self._offset

    def _derivative(self, v, order):
        return self._parent._derivative(self._u(v), order) * (self._u1 - self._u0) ** order

    def _derivative_left(self, v, order):
        return self._parent._derivative_left(self._u(v), order) * (self._u1 - self._u0) ** order

    def _fields(self):
        return {"parent": self._parent.to_dict(), "u0": self._u0, "u1": self._u1,
                "offset": self._offset.tolist()}
