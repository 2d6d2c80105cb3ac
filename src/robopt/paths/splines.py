"""Curves through a list of points: :class:`Polyline` and :class:`SplinePath`.

Both are parameterised by chord length: the ``k``-th point sits at
``u_k = (length of the polygon up to point k) / (total polygon length)``.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline, CubicSpline, splprep

from robopt.errors import InputError

from ._checks import as_bool, as_float, as_points, drop_repeats
from .base import Path


def _chord_parameter(points):
    """Chord-length parameter of (K, 2) distinct points: (K,) from 0 to 1."""
    steps = np.hypot(*np.diff(points, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(steps)))
    return s / s[-1]


def _distinct(points, closed, minimum):
    """Drop repeated points (and the closing copy of the first if closed)."""
    pts = drop_repeats(points)
    if closed and len(pts) > 1 and np.allclose(pts[0], pts[-1], rtol=0, atol=1e-12 * np.ptp(pts).max()):
        pts = pts[:-1]
    if len(pts) < minimum:
        what = "closed curve" if closed else "curve"
        raise InputError("points", points.tolist(), f"at least {minimum} distinct points for a {what}")
    return pts


def _auto_closed(points, closed):
    """``closed`` if given, else whether the first and last points coincide."""
    if closed is not None:
        return as_bool(closed, "closed")
    extent = float(np.ptp(points, axis=0).max())
    return bool(len(points) > 2 and np.hypot(*(points[-1] - points[0])) <= 1e-12 * extent)


class Polyline(Path):
    """Straight segments through ``points``, parameterised by chord length.

    The speed ``|dp/du|`` equals the total length on every segment, so ``u``
    is proportional to arc length; ``dp/du`` jumps at the vertices (the right
    segment's value is returned there, the last segment's at ``u = 1``) and
    ``d2p/du2`` is zero.

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Vertices, length units; repeats are dropped, >= 2 distinct.
    closed : bool
        Add a segment back to the first point.
    """

    kind = "polyline"

    def __init__(self, points, closed=False, **common):
        super().__init__(**common)
        closed = as_bool(closed, "closed")
        pts = _distinct(as_points(points, "points"), closed, 3 if closed else 2)
        pts.flags.writeable = False
        self._set("_closed", closed)
        self._set("points", pts)
        ring = np.vstack((pts, pts[:1])) if closed else pts
        self._set("_ring", ring)
        self._set("_knots", _chord_parameter(ring))

    @property
    def closed(self):
        return self._closed

    @property
    def breakpoints(self):
        return self._knots[1:-1].copy()

    def _segment(self, u, side="right"):
        return np.clip(np.searchsorted(self._knots, u, side=side) - 1, 0, len(self._knots) - 2)

    def _point(self, u):
        i = self._segment(u)
        k0, k1 = self._knots[i], self._knots[i + 1]
        w = ((u - k0) / (k1 - k0))[:, None]
        return (1.0 - w) * self._ring[i] + w * self._ring[i + 1]

    def _derivative(self, u, order, side="right"):
        if order == 2:
            return np.zeros((u.size, 2))
        i = self._segment(u, side)
        return (self._ring[i + 1] - self._ring[i]) / (self._knots[i + 1] - self._knots[i])[:, None]

    def _derivative_left(self, u, order):
        return self._derivative(u, order, side="left")

    def smoothed(self, smoothing=None):
        """A :class:`SplinePath` through (or, with ``smoothing``, near) the vertices."""
        return SplinePath(self.points, closed=self.closed, smoothing=smoothing,
                          frame=self.frame, name=self.name)

    def _fields(self):
        return {"points": self.points.tolist(), "closed": self.closed}


class SplinePath(Path):
    """A cubic spline through (or near) ``points``, chord-length parameterised.

    Used for imports (CSV, JSON, SVG) and sketches.  Open curves use
    not-a-knot end conditions, closed ones a periodic spline (C2 where the
    ends meet).

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Data points, length units; repeats are dropped, >= 2 distinct (>= 3
        if closed).
    closed : bool or None
        ``None``: closed if the first and last points coincide.
    smoothing : float or None
        ``None`` or 0 interpolates.  Otherwise a smoothing spline
        (:func:`scipy.interpolate.splprep`) whose sum of squared distances to
        the points is at most ``smoothing`` (length units squared).
    """

    kind = "spline"

    def __init__(self, points, closed=None, smoothing=None, **common):
        super().__init__(**common)
        pts = as_points(points, "points")
        closed = _auto_closed(pts, closed)
        pts = _distinct(pts, closed, 3 if closed else 2)
        pts.flags.writeable = False
        if smoothing is not None:
            smoothing = as_float(smoothing, "smoothing")
            if smoothing < 0.0:
                raise InputError("smoothing", smoothing, "a number >= 0 (length units squared)")
        self._set("_closed", closed)
        self._set("points", pts)
        self._set("smoothing", smoothing)
        ring = np.vstack((pts, pts[:1])) if closed else pts
        knots = _chord_parameter(ring)
        if smoothing:
            spline, breaks = _smoothing_spline(ring, knots, closed, smoothing)
        else:
            spline, breaks = _interpolating_spline(ring, knots, closed), knots
        self._set("_spline", spline)
        self._set("_breaks", breaks[(breaks > 0.0) & (breaks < 1.0)])

    @property
    def closed(self):
        return self._closed

    @property
    def breakpoints(self):
        return self._breaks.copy()

    def _point(self, u):
        return self._spline(u)

    def _derivative(self, u, order):
        return self._spline(u, order)

    def _fields(self):
        d = {"points": self.points.tolist(), "closed": self.closed}
        if self.smoothing is not None:
            d["smoothing"] = self.smoothing
        return d


def _interpolating_spline(ring, knots, closed):
    """A vector-valued cubic through ``ring`` at ``knots``; returns a PPoly."""
    if closed:
        return CubicSpline(knots, ring, bc_type="periodic")
    if len(ring) == 2:
        return CubicSpline(knots, ring, bc_type=((2, np.zeros(2)), (2, np.zeros(2))))
    return CubicSpline(knots, ring, bc_type="not-a-knot")


def _smoothing_spline(ring, knots, closed, smoothing):
    """A smoothing cubic B-spline near ``ring``; returns (BSpline, knots)."""
    k = min(3, len(ring) - 1)
    try:
        (t, c, k), _ = splprep(ring.T, u=knots, s=smoothing, k=k, per=int(closed), quiet=1)
    except (ValueError, TypeError) as exc:
        raise InputError("smoothing", smoothing, f"a smoothing factor the spline fit accepts ({exc})") from None
    spline = BSpline(t, np.column_stack(c), k, extrapolate="periodic" if closed else False)
    return spline, np.unique(t)
