"""Bézier curves (quadratic and cubic, as in SVG's ``Q``/``T`` and ``C``/``S``).

A :class:`Bezier` of degree ``k`` with control points ``P_0 .. P_k`` is
``p(u) = sum_j C(k, j) (1 - u)^(k-j) u^j P_j``, ``u`` in [0, 1].  Its
derivatives are Bézier curves of the control-point differences
(``p' = k sum_j B_{j,k-1}(u) (P_{j+1} - P_j)``), evaluated exactly.
"""

from __future__ import annotations

import math

import numpy as np

from robopt.errors import InputError

from ._checks import as_points
from .base import Path


def _bernstein(ctrl, u):
    """``sum_j C(k, j) (1-u)^(k-j) u^j ctrl[j]`` for ``u`` (N,); returns (N, 2)."""
    k = len(ctrl) - 1
    t = u[:, None]
    out = np.zeros((u.size, 2))
    for j, p in enumerate(ctrl):
        out += math.comb(k, j) * (1.0 - t) ** (k - j) * t**j * p
    return out


class Bezier(Path):
    """A quadratic (3 control points) or cubic (4) Bézier curve.

    Parameters
    ----------
    points : array_like, shape (3, 2) or (4, 2)
        Control points ``P_0 .. P_k``, length units.  The curve runs from
        ``P_0`` to ``P_k``.  A control point may sit on its end point (a
        retracted handle, as drawing programs write): ``dp/du`` vanishes there,
        the tangent is still defined (the limit, towards the next distinct
        control point) and :class:`~robopt.paths.ArcLengthTable` treats it as a
        stationary point.  Control points that are all the same point (zero
        length) are refused.
    """

    kind = "bezier"

    def __init__(self, points, **common):
        super().__init__(**common)
        ctrl = as_points(points, "points", minimum=3)
        if len(ctrl) not in (3, 4):
            raise InputError("points", ctrl.tolist(), "3 (quadratic) or 4 (cubic) control points")
        if np.all(ctrl == ctrl[0]):
            raise InputError(
                "points", ctrl.tolist(),
                "control points that are not all the same point (this Bézier has zero length)")
        self._set("points", ctrl)
        diffs = [ctrl]
        for _ in range(2):
            c = diffs[-1]
            diffs.append((len(c) - 1) * np.diff(c, axis=0))
        self._set("_diffs", diffs)

    @property
    def degree(self):
        """2 (quadratic) or 3 (cubic)."""
        return len(self.points) - 1

    @property
    def closed(self):
        return False

    def _point(self, u):
        out = _bernstein(self.points, u)
        out[u == 0.0] = self.points[0]
        out[u == 1.0] = self.points[-1]
        return out

    def _derivative(self, u, order):
        return _bernstein(self._diffs[order], u)

    def reversed(self):
        """The same curve traced from ``P_k`` to ``P_0``."""
        return Bezier(self.points[::-1], frame=self.frame, name=self.name)

    def _fields(self):
        return {"points": self.points.tolist()}
