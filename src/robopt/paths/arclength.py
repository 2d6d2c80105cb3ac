"""Arc length of a path and its inverse, after thesis §4.2.1 steps (i)-(iii).

(i)  The path is sampled at equal parameter steps (plus any breakpoints the
     path declares) and the arc length is accumulated.  Each sample interval
     is integrated by Gauss-Legendre quadrature of ``|dp/du|`` with
     ``nodes`` points (default 8), exact for polynomial integrands of degree
     ``2 nodes - 1``; for the thesis curves with the default 2001 samples the
     total length agrees with the closed forms to about 1e-15 relative.
(ii) The inverse map ``s -> u`` is a cubic spline of ``u`` against ``s``
     through the samples (:class:`scipy.interpolate.CubicSpline`); unless
     ``refine=False`` each value is then polished by Newton steps on the
     quadrature, so ``s(u(s)) = s`` to rounding, not only to the spline's
     O(h^4) interpolation error.
(iii) :func:`resample_equal_arc` takes the ``m + 1`` points of ``m`` equal
     arc-length segments.

Derivatives along arc length are derived from the ``u``-derivatives, with
``sigma = |p_u|`` and ``t = p_u / sigma``::

    p_s  = p_u / sigma
    p_ss = (p_uu - (p_uu . t) t) / sigma**2

so they are exact on the path, not differences of the spline.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import CubicSpline

from robopt.errors import InputError

from .base import Path

#: Relative distance below which grid points and breakpoints are merged.
_MERGE = 1e-9
#: Relative tolerance for ``s`` just outside [0, total] (then clipped).
S_TOLERANCE = 1e-9
#: Arc lengths this close (relative to the total) to a breakpoint's map to its exact ``u``.
BREAK_SNAP = 1e-12
#: A speed below this fraction of the mean speed counts as zero (stationary point).
STATIONARY = 1e-9


def _grid(path, samples):
    """Equal parameter steps merged with the path's breakpoints, shape (G,).

    Points closer than ``_MERGE`` to their predecessor are dropped (``1`` is
    kept), so no quadrature interval is degenerate.
    """
    u = np.union1d(np.linspace(0.0, 1.0, samples), np.asarray(path.breakpoints, dtype=float))
    u = u[(u >= 0.0) & (u <= 1.0)]
    keep = np.concatenate(([True], np.diff(u) > _MERGE))
    u = u[keep]
    u[-1] = 1.0
    return u


class ArcLengthTable:
    """Arc length ``s(u)`` of a path and its inverse ``u(s)``.

    Parameters
    ----------
    path : Path
        Any path; its points and derivatives must be finite and
        ``|dp/du| > 0`` everywhere.
    samples : int
        Equal parameter steps for step (i), >= 3 (default 2001, as in the
        thesis's "equal theta" table but denser).
    nodes : int
        Gauss-Legendre points per sample interval.
    refine : bool
        Polish ``u(s)`` with Newton steps (see the module docstring).

    Attributes
    ----------
    path : Path
    total : float
        Length of the path, length units.
    u, s : ndarray, shape (G,)
        The table: parameter values and the arc length at each.
    breakpoints_s : ndarray, shape (B,)
        Arc length at each of the path's :attr:`~Path.breakpoints` (joins,
        vertices, knots), where curvature may jump; :meth:`u_of_s` maps these
        to the breakpoints' exact parameters.

    Raises
    ------
    InputError
        Zero length, non-finite points or derivatives, or a stationary point.
    """

    def __init__(self, path, *, samples=2001, nodes=8, refine=True):
        if not isinstance(path, Path):
            raise InputError("path", type(path).__name__, "a robopt.paths Path")
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 3:
            raise InputError("samples", samples, "an integer >= 3")
        self.path, self.refine = path, bool(refine)
        self._x, self._w = leggauss(int(nodes))
        self.u = _grid(path, int(samples))
        self._check_finite()
        increments = self._integrate(self.u[:-1], self.u[1:])
        self.s = np.concatenate(([0.0], np.cumsum(increments)))
        self.total = float(self.s[-1])
        if not self.total > 0.0 or not np.isfinite(self.total):
            raise InputError("path", repr(path), f"a curve of positive finite length (length {self.total})")
        self._check_speed()
        self._inverse = CubicSpline(self.s, self.u)
        bu = np.asarray(path.breakpoints, dtype=float)
        self._break_u = bu[(bu > 0.0) & (bu < 1.0)]
        self.breakpoints_s = self.s_of_u(self._break_u) if self._break_u.size else np.empty(0)

    # -- construction checks --------------------------------------------------------
    def _check_finite(self):
        p = self.path.point(self.u)
        for what, arr in (("points", p), ("dp/du", self.path.derivative(self.u, 1)),
                          ("d2p/du2", self.path.derivative(self.u, 2))):
            bad = ~np.all(np.isfinite(arr), axis=1)
            if np.any(bad):
                at = float(self.u[np.argmax(bad)])
                raise InputError("path", repr(self.path), f"finite {what} (not finite at u={at:g})")

    def _check_speed(self):
        speed = np.hypot(*self.path.derivative(self.u, 1).T)
        low = speed <= STATIONARY * self.total
        if np.any(low):
            at = float(self.u[np.argmax(low)])
            raise InputError(
                "path", repr(self.path),
                f"a regular curve: |dp/du| vanishes at u={at:g}, where the tangent is undefined "
                "(reparameterise the curve or remove the cusp)")

    # -- quadrature -------------------------------------------------------------------
    def _speed(self, u):
        return np.hypot(*self.path.derivative(u, 1).T)

    def _integrate(self, a, b):
        """Arc length from ``a`` to ``b`` (arrays of shape (N,)), shape (N,)."""
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * self._x[None, :]
        speed = self._speed(nodes.ravel()).reshape(nodes.shape)
        return half * (speed @ self._w)

    def s_of_u(self, u):
        """Arc length from ``u = 0``, shape (N,) for ``u`` of shape (N,)."""
        u = np.clip(np.atleast_1d(np.asarray(u, dtype=float)), 0.0, 1.0)
        i = np.clip(np.searchsorted(self.u, u, side="right") - 1, 0, self.u.size - 2)
        return self.s[i] + self._integrate(self.u[i], u)

    # -- the inverse map --------------------------------------------------------------
    def _as_s(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if s.ndim != 1:
            raise InputError("s", f"array of shape {s.shape}", "a 1-D array of arc lengths")
        tol = S_TOLERANCE * self.total
        ok = (s >= -tol) & (s <= self.total + tol)
        if not np.all(ok):
            raise InputError("s", float(s[~ok][0]), f"arc lengths in [0, {self.total!r}]")
        return np.clip(s, 0.0, self.total)

    def u_of_s(self, s, *, newton_steps=2):
        """Parameter at arc length ``s``.

        Parameters
        ----------
        s : array_like, shape (N,)
            Arc lengths in [0, total], length units.
        newton_steps : int
            Newton polishing steps when ``refine`` is set.

        Returns
        -------
        ndarray, shape (N,)
            ``u`` in [0, 1].
        """
        s = self._as_s(s)
        u = np.clip(self._inverse(s), 0.0, 1.0)
        if self.refine:
            for _ in range(newton_steps):
                u = np.clip(u - (self.s_of_u(u) - s) / self._speed(u), 0.0, 1.0)
        u[s == 0.0] = 0.0
        u[s == self.total] = 1.0
        if self._break_u.size:  # at a breakpoint's arc length, its exact parameter
            k = np.clip(np.searchsorted(self.breakpoints_s, s), 0, self._break_u.size - 1)
            for kk in (k, np.maximum(k - 1, 0)):
                near = np.abs(s - self.breakpoints_s[kk]) <= BREAK_SNAP * self.total
                u[near] = self._break_u[kk[near]]
        return u

    def point_at_s(self, s):
        """``p(s)``, shape (N, 2), length units."""
        return self.path.point(self.u_of_s(s))

    def tangent_at_s(self, s, *, side="right"):
        """``dp/ds``, the unit tangent, shape (N, 2); ``side`` as in :meth:`frame_at_s`."""
        pu = self.path.derivative(self.u_of_s(s), 1, side=side)
        return pu / np.hypot(*pu.T)[:, None]

    def second_at_s(self, s, *, side="right"):
        """``d2p/ds2``, shape (N, 2), per length unit (normal times curvature);
        ``side`` as in :meth:`frame_at_s`."""
        u = self.u_of_s(s)
        pu, puu = self.path.derivative(u, 1, side=side), self.path.derivative(u, 2, side=side)
        sigma = np.hypot(*pu.T)[:, None]
        t = pu / sigma
        return (puu - np.sum(puu * t, axis=1)[:, None] * t) / sigma**2

    def frame_at_s(self, s, *, side="right"):
        """``p(s)``, ``p'(s)`` and ``p''(s)`` together, each (N, 2), with one
        inversion of the arc length (what planners need at every sample).

        At a breakpoint's arc length (:attr:`breakpoints_s`) the derivatives
        are the one-sided limits of ``side``: ``'right'`` (default, the piece
        that starts there) or ``'left'`` (the piece that ends there)."""
        u = self.u_of_s(s)
        p = self.path.point(u)
        pu, puu = self.path.derivative(u, 1, side=side), self.path.derivative(u, 2, side=side)
        sigma = np.hypot(*pu.T)[:, None]
        t = pu / sigma
        return p, t, (puu - np.sum(puu * t, axis=1)[:, None] * t) / sigma**2

    def curvature_at_s(self, s, *, side="right"):
        """Signed curvature ``x' y'' - y' x''`` (s-derivatives), shape (N,), 1/length.

        Positive where the path turns counter-clockwise; ``side`` as in
        :meth:`frame_at_s`.
        """
        u = self.u_of_s(s)
        pu, puu = self.path.derivative(u, 1, side=side), self.path.derivative(u, 2, side=side)
        return (pu[:, 0] * puu[:, 1] - pu[:, 1] * puu[:, 0]) / np.hypot(*pu.T) ** 3

    def equal_arc(self, m):
        """``m`` equal arc-length segments: (points (m+1, 2), u (m+1,), s (m+1,))."""
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
            raise InputError("segments", m, "an integer >= 1")
        s = np.linspace(0.0, self.total, int(m) + 1)
        u = self.u_of_s(s)
        return self.path.point(u), u, s


def resample_equal_arc(path, m, *, samples=2001):
    """Points dividing ``path`` into ``m`` segments of equal arc length.

    Thesis §4.2.1 steps (i)-(iii); see :class:`ArcLengthTable`.

    Parameters
    ----------
    path : Path or ArcLengthTable
        The desired curve (or its table, to reuse it).
    m : int
        Number of segments, >= 1.
    samples : int
        Equal parameter steps of the table (ignored for a table).

    Returns
    -------
    points : ndarray, shape (m + 1, 2)
        From ``p(0)`` to ``p(1)``; for a closed path the last equals the first.
    u : ndarray, shape (m + 1,)
        Their parameter values.
    """
    table = path if isinstance(path, ArcLengthTable) else ArcLengthTable(path, samples=samples)
    points, u, _ = table.equal_arc(m)
    return points, u
