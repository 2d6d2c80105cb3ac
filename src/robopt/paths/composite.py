"""An exact piecewise path: :class:`CompositePath` of analytic segments.

The segments are :class:`~robopt.paths.curves.Line`,
:class:`~robopt.paths.curves.Arc` / :class:`~robopt.paths.curves.Circle`,
:class:`~robopt.paths.curves.EllipticalArc` /
:class:`~robopt.paths.curves.Ellipse` and
:class:`~robopt.paths.bezier.Bezier`, each with its own exact derivatives.

Parameterisation: segment ``i`` of length ``L_i`` occupies
``u`` in ``[U_i, U_{i+1}]`` with ``U_{i+1} - U_i = L_i / L`` (``L`` the total
length), and inside it ``t = (u - U_i) / (U_{i+1} - U_i)`` is the segment's
own parameter.  So ``p'(u) = q'(t) / w_i`` and ``p''(u) = q''(t) / w_i^2``,
exactly.  On lines and circular arcs ``|dp/du| = L`` everywhere, so ``u`` is
proportional to arc length there and ``|dp/du|`` does not jump at a join
between them; curvature is the segment's own (``1/r`` on an arc, 0 on a line)
and jumps at the join.  At a join the right-hand segment's values are
returned (the last segment's at ``u = 1``), or the left-hand one's with
``derivative(u, order, side="left")``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad

from robopt.errors import InputError

from ._checks import as_bool, as_float
from .base import Path, as_parameter
from .bezier import Bezier
from .curves import EllipticalArc, Line

#: Classes accepted as segments.
SEGMENT_TYPES = (Line, EllipticalArc, Bezier)

#: Default join tolerance, relative to the largest coordinate extent of the path.
JOIN_TOLERANCE = 1e-9

#: Most segments in one composite (building one costs about 0.3 ms).
MAX_SEGMENTS = 20_000


def segment_length(seg):
    """The length of one segment, length units.

    Lines, circular and elliptical arcs use their closed forms; Béziers are
    integrated by adaptive Gauss-Kronrod quadrature (``scipy.integrate.quad``,
    relative error below 1e-12) of ``|q'(t)|``.
    """
    if hasattr(seg, "length"):
        return float(seg.length)

    def speed(t):
        return float(np.hypot(*seg.derivative(np.array([t]), 1)[0]))
    # |q'| has a kink where q' = 0 inside (a cusp): split the integral there (q' = 0
    # needs x' = 0, the roots of a polynomial of degree <= 2)
    split = _interior_roots(np.diff(seg.points, axis=0)[:, 0]) if isinstance(seg, Bezier) else []
    value, _ = quad(speed, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200, points=split or None)
    return float(value)


def _interior_roots(coef):
    """Real roots in (0, 1) of the Bernstein polynomial with coefficients ``coef``."""
    k = len(coef) - 1
    t = np.polynomial.Polynomial([0.0, 1.0])
    poly = sum(math.comb(k, j) * (1 - t) ** (k - j) * t ** j * c for j, c in enumerate(coef))
    if np.allclose(poly.coef, 0.0):
        return []
    r = poly.roots()
    r = r.real[np.abs(r.imag) <= 1e-12]
    return sorted(float(x) for x in r if 0.0 < x < 1.0)


_LINE, _ELLIPSE, _CUBIC = 0, 1, 2


def _segment_tables(segs):
    """Per-segment coefficient arrays for vectorised evaluation.

    Lines: start and ``end - start``.  Elliptical (and circular) arcs:
    centre, the (2, 2) map ``R(rotation) diag(a, b)``, start angle and sweep
    (radians), whether the arc is a full turn.  Béziers: four cubic control
    points (a quadratic ``P0, P1, P2`` is raised exactly to degree 3:
    ``P0, (P0 + 2 P1)/3, (2 P1 + P2)/3, P2``).  The formulas are the segment
    classes' own.
    """
    n = len(segs)
    kind = np.empty(n, dtype=np.int8)
    p0, d = np.zeros((n, 2)), np.zeros((n, 2))
    center, m = np.zeros((n, 2)), np.zeros((n, 2, 2))
    phi0, sweep, full = np.zeros(n), np.zeros(n), np.zeros(n, dtype=bool)
    ctrl = np.zeros((n, 4, 2))
    for k, seg in enumerate(segs):
        if isinstance(seg, Line):
            kind[k] = _LINE
            p0[k], d[k] = seg.start, seg.end - seg.start
        elif isinstance(seg, EllipticalArc):
            kind[k] = _ELLIPSE
            rot = math.radians(seg.rotation_deg)
            c, s = math.cos(rot), math.sin(rot)
            center[k] = seg.center
            m[k] = np.array([[c, -s], [s, c]]) @ np.diag(seg.axes)
            phi0[k], sweep[k] = math.radians(seg.start_deg), math.radians(seg.sweep_deg)
            full[k] = seg.closed
        else:
            kind[k] = _CUBIC
            q = seg.points
            ctrl[k] = q if len(q) == 4 else [q[0], (q[0] + 2 * q[1]) / 3, (2 * q[1] + q[2]) / 3, q[2]]
    return {"kind": kind, "p0": p0, "d": d, "center": center, "m": m, "phi0": phi0, "sweep": sweep,
            "full": full, "ctrl": ctrl}


def _line_jet(tab, j, t, order):
    if order == 0:
        return tab["p0"][j] + t[:, None] * tab["d"][j]
    if order == 1:
        return tab["d"][j]
    return np.zeros((j.size, 2))


def _ellipse_jet(tab, j, t, order):
    if order == 0:
        t = np.where(tab["full"][j] & (t == 1.0), 0.0, t)
    w = tab["sweep"][j]
    phi = tab["phi0"][j] + t * w
    c, s = np.cos(phi), np.sin(phi)
    basis = (np.column_stack((c, s)), np.column_stack((-s, c)) * w[:, None],
             np.column_stack((-c, -s)) * (w * w)[:, None])[order]
    out = np.einsum("nij,nj->ni", tab["m"][j], basis)
    return tab["center"][j] + out if order == 0 else out


def _cubic_jet(tab, j, t, order):
    c0, c1, c2, c3 = (tab["ctrl"][j, k] for k in range(4))
    t1, s1 = t[:, None], (1.0 - t)[:, None]
    if order == 0:
        out = s1**3 * c0 + 3 * s1**2 * t1 * c1 + 3 * s1 * t1**2 * c2 + t1**3 * c3
        out[t == 0.0] = c0[t == 0.0]
        out[t == 1.0] = c3[t == 1.0]
        return out
    if order == 1:
        return 3 * (s1**2 * (c1 - c0) + 2 * s1 * t1 * (c2 - c1) + t1**2 * (c3 - c2))
    return 6 * (s1 * (c2 - 2 * c1 + c0) + t1 * (c3 - 2 * c2 + c1))


class CompositePath(Path):
    """Analytic segments joined end to end into one exact path.

    Parameters
    ----------
    segments : sequence of Line, Arc, EllipticalArc, Bezier
        In tracing order; each must start where the previous one ends
        (within ``tolerance``).  Their own ``frame`` and ``name`` are
        ignored: the composite's count.
    closed : bool or None
        ``None``: closed if the last segment ends at the first one's start
        (within ``tolerance``).  ``True`` requires that; ``False`` keeps a
        curve that ends where it starts open (no lap).
    tolerance : float or None
        Largest gap accepted at a join, length units; default ``1e-9`` times
        the largest coordinate extent.  ``p`` may jump by this much there.

    Attributes
    ----------
    segments : tuple of Path
    lengths : ndarray, shape (n,)
        Length of each segment, length units.
    total : float
        Total length, length units.
    joins : ndarray, shape (n + 1,)
        ``U_0 = 0 < U_1 < ... < U_n = 1``: where each segment starts and ends.
    """

    kind = "composite"

    def __init__(self, segments, closed=None, tolerance=None, **common):
        super().__init__(**common)
        segs = self._check_segments(segments)
        lengths = np.array([segment_length(s) for s in segs])
        for i, length in enumerate(lengths):
            if not (np.isfinite(length) and length > 0.0):
                raise InputError(f"segments[{i}]", repr(segs[i]), f"a segment of finite positive length (length {length})")
        total = float(lengths.sum())
        if not np.isfinite(total):
            raise InputError("segments", f"{len(segs)} segments", "a path of finite length")
        starts = np.array([s.start for s in segs])
        ends = np.array([s.end for s in segs])
        extent = float(np.max(np.ptp(np.vstack((starts, ends)), axis=0)))
        if tolerance is None:
            tol = JOIN_TOLERANCE * max(extent, np.finfo(float).tiny)
        else:
            tol = as_float(tolerance, "tolerance", positive=True)
        gaps = np.hypot(*(starts[1:] - ends[:-1]).T)
        if np.any(gaps > tol):
            i = int(np.argmax(gaps > tol))
            raise InputError(f"segments[{i + 1}]", starts[i + 1].tolist(),
                             f"a segment starting where segments[{i}] ends ({ends[i].tolist()}; "
                             f"gap {gaps[i]:.3g} > tolerance {tol:.3g} length units)")
        meets = bool(np.hypot(*(ends[-1] - starts[0])) <= tol)
        if closed is None:
            closed = meets
        elif as_bool(closed, "closed") and not meets:
            raise InputError("closed", True, f"a path that ends where it starts ({ends[-1].tolist()} vs "
                             f"{starts[0].tolist()})")
        joins = np.concatenate(([0.0], np.cumsum(lengths) / total))
        joins[-1] = 1.0
        for arr in (lengths, joins):
            arr.flags.writeable = False
        self._set("segments", segs)
        self._set("lengths", lengths)
        self._set("total", total)
        self._set("joins", joins)
        self._set("_widths", np.diff(joins))
        self._set("_closed", bool(closed))
        self._set("tolerance", None if tolerance is None else tol)
        self._set("_tables", _segment_tables(segs))

    @staticmethod
    def _check_segments(segments):
        if isinstance(segments, (str, bytes, dict)) or not hasattr(segments, "__len__"):
            raise InputError("segments", segments, "a list of line, arc, elliptical-arc or bezier segments")
        if not 1 <= len(segments) <= MAX_SEGMENTS:
            raise InputError("segments", f"{len(segments)} segments", f"1 to {MAX_SEGMENTS} segments")
        for i, s in enumerate(segments):
            if not isinstance(s, SEGMENT_TYPES):
                raise InputError(f"segments[{i}]", type(s).__name__,
                                 "a Line, Arc, Circle, EllipticalArc, Ellipse or Bezier")
        return tuple(segments)

    @property
    def closed(self):
        return self._closed

    @property
    def length(self):
        """The total length, length units (closed forms; quadrature for Béziers)."""
        return self.total

    @property
    def breakpoints(self):
        """The interior joins ``U_1 .. U_{n-1}``, shape (n - 1,).

        Every join is reported (``p''`` and curvature generally jump there, and
        ``p'`` too at a corner), whether or not anything jumps.
        """
        return self.joins[1:-1].copy()

    def segment_at(self, u):
        """Index of the segment holding each ``u`` (right-hand one at a join), shape (N,)."""
        return self._index(as_parameter(u))

    def _index(self, u, side="right"):
        return np.clip(np.searchsorted(self.joins, u, side=side) - 1, 0, len(self.segments) - 1)

    def _local(self, u, side="right"):
        i = self._index(u, side)
        t = np.clip((u - self.joins[i]) / self._widths[i], 0.0, 1.0)
        return i, t

    def _point(self, u):
        if self._closed:  # p(1) == p(0) exactly
            u = np.where(u == 1.0, 0.0, u)
        return self._evaluate(u, 0)

    def _derivative(self, u, order):
        return self._evaluate(u, order)

    def _derivative_left(self, u, order):
        return self._evaluate(u, order, side="left")

    def _evaluate(self, u, order, side="right"):
        """Vectorised over segments: each kind's formula applied to its own samples."""
        i, t = self._local(u, side)
        out = np.empty((u.size, 2))
        kinds = self._tables["kind"][i]
        for kind, formula in ((_LINE, _line_jet), (_ELLIPSE, _ellipse_jet), (_CUBIC, _cubic_jet)):
            sel = kinds == kind
            if np.any(sel):
                out[sel] = formula(self._tables, i[sel], t[sel], order)
        if order:
            out /= (self._widths[i] ** order)[:, None]
        return out

    def reversed(self):
        """The same path traced the other way."""
        return CompositePath([s.reversed() for s in reversed(self.segments)], closed=self._closed,
                             tolerance=self.tolerance, frame=self.frame, name=self.name)

    def _fields(self):
        d = {"segments": [s.to_dict() for s in self.segments]}
        d["closed"] = self._closed
        if self.tolerance is not None:
            d["tolerance"] = self.tolerance
        return d

    def __repr__(self):
        kinds = ", ".join(s.kind for s in self.segments[:6]) + (", ..." if len(self.segments) > 6 else "")
        return f"CompositePath({len(self.segments)} segments: {kinds}; length {self.total:.6g})"
