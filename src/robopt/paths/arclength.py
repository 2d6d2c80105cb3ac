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

Stationary points (``|dp/du| = 0`` at isolated ``u``: cusps, retracted Bézier
handles, reparameterisations such as ``u**3``) are found on the grid and
located by bisection on ``dp/du . d2p/du2`` (the derivative of ``|dp/du|^2 / 2``,
which changes sign there); they become grid nodes and, inside the path,
breakpoints (:attr:`ArcLengthTable.breakpoints_s`).  There the inverse is
bracketed (safeguarded Newton inside its table interval, monotone PCHIP start),
the unit tangent is the one-sided limit (``+-d2p/du2`` normalised, or the
tangent just beside when that vanishes too) and ``p_ss`` / the curvature, often
unbounded there (like ``|s - s_b|^-1/2``), are capped at their values
:data:`STATIONARY_SIDE` x length beside the point on that side.  A path that is
stationary over a whole interval is refused.
"""

from __future__ import annotations

import copy

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import CubicSpline, PchipInterpolator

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
#: Arc length (relative to the total) beside a stationary point where its capped
#: ``p_ss`` and curvature are taken (the planners' check grids sample the same offset,
#: :data:`robopt.planning.BREAK_SIDE`).
STATIONARY_SIDE = 1e-9
#: |d2p/du2| below this fraction of the mean speed at a stationary point counts as zero
#: too (then the tangent's limit is read just beside the point).
STATIONARY_SECOND = 1e-6
#: Curvature growth test at a stationary point: |kappa| at ``GROWTH_NEAR`` x length beside it
#: above ``GROWTH_RATIO`` x its value at 100 x that distance (and above
#: ``GROWTH_FLOOR`` / length) means the curvature is unbounded there (|s - s_b|^-1/2 gives
#: a ratio of 10, a bounded curvature about 1).
GROWTH_NEAR = 1e-7
GROWTH_RATIO = 3.0
GROWTH_FLOOR = 1e-3
#: Safeguarded Newton iterations at most, in the table intervals near a stationary point.
MAX_BRACKETED = 100
#: Table intervals on each side of a stationary point where u_of_s iterates to convergence
#: (u(s) is like sqrt(s - s_b) there, so the interpolated start is poor a few intervals out).
NEAR_INTERVALS = 16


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


def _with_nodes(u, nodes):
    """The grid ``u`` with ``nodes`` (sorted, in [0, 1]) inserted exactly; grid points
    within ``_MERGE`` of a node are dropped (0 and 1 stay)."""
    if not nodes.size:
        return u
    d = np.abs(u - nodes[_nearest(nodes, u)])
    keep = (d > _MERGE) | (u == 0.0) | (u == 1.0)
    return np.union1d(u[keep], nodes)


def _nearest(sorted_values, x):
    """Index of the nearest of ``sorted_values`` (K >= 1,) to each ``x`` (N,)."""
    j = np.clip(np.searchsorted(sorted_values, x), 1, max(sorted_values.size - 1, 1))
    if sorted_values.size == 1:
        return np.zeros(x.size, dtype=int)
    left = np.abs(x - sorted_values[j - 1]) <= np.abs(sorted_values[j] - x)
    return np.where(left, j - 1, j)


class ArcLengthTable:
    """Arc length ``s(u)`` of a path and its inverse ``u(s)``.

    Parameters
    ----------
    path : Path
        Any path; its points and derivatives must be finite.  ``|dp/du|`` may
        vanish at isolated points (stationary points: cusps, retracted Bézier
        handles), not over an interval.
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
        vertices, knots), where curvature may jump, and at each interior
        stationary point; sorted.  :meth:`u_of_s` maps these to their exact
        parameters.
    stationary_u, stationary_s : ndarray, shape (K,)
        The stationary points (``|dp/du| = 0`` on at least one side), the path's
        ends included, in ``u`` and in arc length; sorted.
    stationary_unbounded : ndarray of bool, shape (K,)
        Whether the curvature grows without bound beside each (a cusp, a
        retracted handle: like ``|s - s_b|^-1/2``; not a mere reparameterisation
        such as ``u**3`` of a line).  A motion must be at rest there.

    Raises
    ------
    InputError
        Zero length, non-finite points or derivatives, or a path that is
        stationary over an interval.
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
        self.total = float(np.sum(increments))
        if not self.total > 0.0 or not np.isfinite(self.total):
            raise InputError("path", repr(path), f"a curve of positive finite length (length {self.total})")
        self._check_moving(increments)
        self._limits = None
        stat = self._find_stationary()
        if stat.size and not np.all(np.isin(stat, self.u)):
            self.u = _with_nodes(self.u, stat)
            increments = self._integrate(self.u[:-1], self.u[1:])
        self.s = np.concatenate(([0.0], np.cumsum(increments)))
        self.total = float(self.s[-1])
        self.stationary_u = stat
        # a monotone start for the inverse where du/ds is unbounded (PCHIP, on s / total so
        # that tiny lengths cannot overflow its slopes), else the cubic spline
        if stat.size:
            self._inverse_scale = 1.0 / self.total
            self._inverse = PchipInterpolator(self.s * self._inverse_scale, self.u)
        else:
            self._inverse_scale, self._inverse = None, CubicSpline(self.s, self.u)
        self._near = None
        if stat.size:  # the intervals within NEAR_INTERVALS of a stationary node
            near = np.zeros(self.u.size + 2 * NEAR_INTERVALS, dtype=int)
            j = np.flatnonzero(np.isin(self.u, stat))
            np.add.at(near, j, 1)
            np.add.at(near, j + 2 * NEAR_INTERVALS, -1)
            self._near = np.cumsum(near)[NEAR_INTERVALS:NEAR_INTERVALS + self.u.size - 1] > 0
        bu = np.asarray(path.breakpoints, dtype=float)
        bu = np.union1d(bu, stat)
        self._break_u = bu[(bu > 0.0) & (bu < 1.0)]
        self.breakpoints_s = self.s_of_u(self._break_u) if self._break_u.size else np.empty(0)
        self.stationary_s = self.s_of_u(stat) if stat.size else np.empty(0)
        self.stationary_s[stat == 0.0] = 0.0
        self.stationary_s[stat == 1.0] = self.total
        self._limits = self._stationary_limits() if stat.size else None
        self.stationary_unbounded = (self._unbounded() if stat.size else np.zeros(0, dtype=bool))

    def translated(self, path) -> "ArcLengthTable":
        """This table for ``path``, a translate of this table's path: the same derivatives
        in u (a :class:`robopt.paths.PathPiece` of the same parent and parameters with
        another offset), so the same arc lengths, stationary points and frames; a copy
        sharing them (the length is not integrated again), its points ``path``'s.
        InputError if ``path``'s derivatives at its nodes are not this one's."""
        if not isinstance(path, Path):
            raise InputError("path", type(path).__name__, "a robopt.paths Path")
        u = self.u[::max(1, self.u.size // 40)]  # (a check at some 40 of the nodes)
        for k in (1, 2):
            if not np.array_equal(path.derivative(u, k), self.path.derivative(u, k)):
                raise InputError("path", repr(path), f"a translate of {self.path!r} (the same "
                                 f"derivatives d{k}p/du{k} at the table's nodes)")
        out = copy.copy(self)
        out.path = path
        return out

    # -- construction checks --------------------------------------------------------
    def _check_finite(self):
        p = self.path.point(self.u)
        for what, arr in (("points", p), ("dp/du", self.path.derivative(self.u, 1)),
                          ("d2p/du2", self.path.derivative(self.u, 2))):
            bad = ~np.all(np.isfinite(arr), axis=1)
            if np.any(bad):
                at = float(self.u[np.argmax(bad)])
                raise InputError("path", repr(self.path), f"finite {what} (not finite at u={at:g})")

    def _check_moving(self, increments):
        """Refuse a path that does not move over a whole table interval."""
        still = increments <= STATIONARY * self.total * np.diff(self.u)
        if np.any(still):
            k = int(np.argmax(still))
            end = k
            while end + 1 < still.size and still[end + 1]:
                end += 1
            raise InputError(
                "path", repr(self.path),
                f"a curve that keeps moving: |dp/du| vanishes over a whole interval, path "
                f"parameter u from {self.u[k]:g} to {self.u[end + 1]:g} (a pause, not an "
                "isolated stationary point); remove the pause from the parameterisation")

    def _find_stationary(self):
        """The stationary points, sorted, shape (K,): grid nodes where ``|dp/du|`` (either
        side) is below ``STATIONARY`` x the mean speed, and speed minima between nodes
        (a sign change of ``g = dp/du . d2p/du2``) located by bisection on ``g``."""
        path, G, thr = self.path, self.u, STATIONARY * self.total
        d1r, d1l = path.derivative(G, 1), path.derivative(G, 1, side="left")
        vmin = np.minimum(np.hypot(*d1r.T), np.hypot(*d1l.T))
        found = [G[vmin <= thr]]
        # the path's own breakpoints too (one within _MERGE past a grid step is not a node)
        bp = np.asarray(path.breakpoints, dtype=float)
        bp = bp[(bp > 0.0) & (bp < 1.0)]
        if bp.size:
            found.append(bp[self._speed_min(bp) <= thr])
        gr = np.sum(d1r * path.derivative(G, 2), axis=1)
        gl = np.sum(d1l * path.derivative(G, 2, side="left"), axis=1)
        i = np.flatnonzero((gr[:-1] < 0.0) & (gl[1:] > 0.0))
        if i.size:
            lo, hi = G[i].copy(), G[i + 1].copy()
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                neg = np.sum(path.derivative(mid, 1) * path.derivative(mid, 2), axis=1) < 0.0
                lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
                if np.all(hi <= np.nextafter(lo, 2.0)):
                    break
            v_lo, v_hi = self._speed(lo), self._speed(hi)
            # a derivative may be NaN exactly at the cusp (sqrt(u**2)): take the finite side
            root = np.where(np.isnan(v_hi) | (v_lo <= v_hi), lo, hi)
            v = np.fmin(v_lo, v_hi)
            found.append(root[v <= thr])
        u = np.sort(np.concatenate(found))
        if not u.size:
            return u
        u[u <= _MERGE] = 0.0
        u[u >= 1.0 - _MERGE] = 1.0
        bp = np.concatenate(([0.0, 1.0], np.asarray(path.breakpoints, dtype=float)))
        # one per cluster closer than _MERGE: a breakpoint (or an end) if there is one, else
        # the slowest
        gid = np.concatenate(([0], np.cumsum(np.diff(u) > _MERGE)))
        order = np.lexsort((self._speed_min(u), ~np.isin(u, bp), gid))
        first = order[np.concatenate(([True], np.diff(gid[order]) > 0))]
        return np.unique(u[first])

    def _speed_min(self, u):
        return np.minimum(self._speed(u), np.hypot(*self.path.derivative(u, 1, side="left").T))

    def _stationary_limits(self):
        """Per side ('right', 'left'): the unit tangent's limit at each stationary point,
        and ``p_ss`` and the curvature capped at their values ``STATIONARY_SIDE`` x length
        beside it on that side; each (K, 2), (K, 2), (K,).  Vectorised over the points."""
        u, sb, L = self.stationary_u, self.stationary_s, self.total
        thr = STATIONARY * L
        out = {}
        for side, sign in (("right", 1.0), ("left", -1.0)):
            valid = (u < 1.0) if sign > 0 else (u > 0.0)
            t = np.zeros((u.size, 2))
            pss, kap = np.zeros((u.size, 2)), np.zeros(u.size)
            ub = self._beside(sb, sign, STATIONARY_SIDE, valid)
            ok = valid & np.isfinite(ub)
            if np.any(ok):
                _, pss[ok], kap[ok] = self._raw(ub[ok])
            p1 = self.path.derivative(u, 1, side=side)
            p2 = self.path.derivative(u, 2, side=side)
            n1, n2 = np.hypot(*p1.T), np.hypot(*p2.T)
            regular = n1 > thr            # a one-sided stationary point: this side is regular
            second = ~regular & (n2 > STATIONARY_SECOND * L)   # p' ~ p''(u - u_b): +-p''
            t[regular] = p1[regular] / n1[regular, None]
            t[second] = sign * p2[second] / n2[second, None]
            rest = valid & ~regular & ~second    # p'' vanishes too: the tangent just beside
            if np.any(rest):
                un = self._beside(sb, sign, 1e-12, rest)
                fine = rest & np.isfinite(un)
                if np.any(fine):
                    t[fine] = self._raw(un[fine])[0]
            out[side] = [t, pss, kap, valid]
        for a, b in (("right", "left"), ("left", "right")):  # an end has one side: copy it
            miss = ~out[a][3]
            for j in range(3):
                out[a][j][miss] = out[b][j][miss]
        return {side: tuple(v[:3]) for side, v in out.items()}

    def _beside(self, s_b, sign, rel, mask):
        """(K,) the ``u`` at ``rel`` x length beside each ``s_b`` on side ``sign`` where the
        speed is no longer negligible (the offset grows x100 until it is, up to 1e-3 x
        length); NaN where ``mask`` is False, past an end, or still stationary."""
        L, thr = self.total, STATIONARY * self.total
        out = np.full(s_b.size, np.nan)
        todo = np.flatnonzero(mask)
        while todo.size and rel <= 1e-3:
            s = s_b[todo] + sign * rel * L
            inside = (s >= 0.0) & (s <= L)
            todo, s = todo[inside], s[inside]
            u = self.u_of_s(s) if s.size else s
            moving = self._speed(u) > thr if s.size else np.zeros(0, dtype=bool)
            out[todo[moving]] = u[moving]
            todo = todo[~moving]
            rel *= 100.0
        return out

    def _unbounded(self):
        """``stationary_unbounded``: curvature growth beside each stationary point."""
        sb, L = self.stationary_s, self.total
        others = np.union1d(np.union1d(self.breakpoints_s, sb), [0.0, L])
        # distance to the nearest other breakpoint, stationary point or end
        j = np.searchsorted(others, sb)
        below = others[np.clip(j - 1, 0, others.size - 1)]
        above = others[np.clip(j + 1, 0, others.size - 1)]
        gap = np.minimum(np.where(below < sb, sb - below, L), np.where(above > sb, above - sb, L))
        far = np.minimum(100.0 * GROWTH_NEAR * L, 0.25 * gap)
        flags = np.zeros(sb.size, dtype=bool)
        for sign in (1.0, -1.0):
            near_s, far_s = sb + sign * far / 100.0, sb + sign * far
            ok = (np.minimum(near_s, far_s) >= 0.0) & (np.maximum(near_s, far_s) <= L) & (far > 0.0)
            if not np.any(ok):
                continue
            kap = np.abs(self._raw(self.u_of_s(np.concatenate([near_s[ok], far_s[ok]])))[2])
            k_near, k_far = np.split(kap, 2)
            flags[ok] |= (k_near > GROWTH_RATIO * k_far) & (k_near * L > GROWTH_FLOOR)
        return flags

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

    def _newton(self, u, s, lo, hi):
        """One safeguarded Newton step on ``s_of_u(u) = s`` inside ``[lo, hi]``: the
        bracket shrinks to the residual's sign and a step that leaves it (or divides by
        a vanishing speed) is replaced by bisection.  Returns (u, lo, hi, |residual|)."""
        r = self.s_of_u(u) - s
        hi = np.where(r > 0.0, np.minimum(hi, u), hi)
        lo = np.where(r < 0.0, np.maximum(lo, u), lo)
        with np.errstate(divide="ignore", invalid="ignore"):
            new = u - r / self._speed(u)
        ok = np.isfinite(new) & (new >= lo) & (new <= hi)
        new = np.where(ok, new, 0.5 * (lo + hi))
        new = np.where(r == 0.0, u, new)
        return new, lo, hi, np.abs(r)

    def u_of_s(self, s, *, newton_steps=2):
        """Parameter at arc length ``s``.

        Parameters
        ----------
        s : array_like, shape (N,)
            Arc lengths in [0, total], length units.
        newton_steps : int
            Newton polishing steps when ``refine`` is set (in the table intervals next
            to a stationary point, safeguarded steps continue until ``s`` is met to
            rounding).

        Returns
        -------
        ndarray, shape (N,)
            ``u`` in [0, 1], inside the table interval that holds ``s``.
        """
        s = self._as_s(s)
        if self._near is None:  # no stationary point: the spline and plain Newton steps
            u = np.clip(self._inverse(s), 0.0, 1.0)
            if self.refine:
                for _ in range(newton_steps):
                    u = np.clip(u - (self.s_of_u(u) - s) / self._speed(u), 0.0, 1.0)
        else:  # bracketed: each s inside its table interval
            i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.u.size - 2)
            lo, hi = self.u[i], self.u[i + 1]
            u = self._inverse(s * self._inverse_scale)
            u = np.clip(np.where(np.isfinite(u), u, lo), lo, hi)
            if self.refine:
                for _ in range(newton_steps):
                    u, lo, hi, _ = self._newton(u, s, lo, hi)
                sel = np.flatnonzero(self._near[i])
                if sel.size:
                    u[sel] = self._bracketed(u[sel], s[sel], lo[sel], hi[sel])
        u[s == 0.0] = 0.0
        u[s == self.total] = 1.0
        if self._break_u.size:  # at a breakpoint's arc length, its exact parameter
            k = np.clip(np.searchsorted(self.breakpoints_s, s), 0, self._break_u.size - 1)
            for kk in (k, np.maximum(k - 1, 0)):
                near = np.abs(s - self.breakpoints_s[kk]) <= BREAK_SNAP * self.total
                u[near] = self._break_u[kk[near]]
        return u

    def _bracketed(self, u, s, lo, hi):
        """Safeguarded Newton to convergence (next to a stationary point, where ``du/ds``
        is unbounded and plain Newton steps would divide by a vanishing speed)."""
        tol = 4.0 * np.finfo(float).eps * self.total
        todo = np.arange(u.size)
        for _ in range(MAX_BRACKETED):
            new, lo_t, hi_t, r = self._newton(u[todo], s[todo], lo[todo], hi[todo])
            done = (r <= tol) | (hi_t <= np.nextafter(lo_t, 2.0))
            u[todo] = np.where(r <= tol, u[todo], new)
            lo[todo], hi[todo] = lo_t, hi_t
            todo = todo[~done]
            if not todo.size:
                break
        return u

    def point_at_s(self, s):
        """``p(s)``, shape (N, 2), length units."""
        return self.path.point(self.u_of_s(s))

    def _raw(self, u, side="right"):
        """Unit tangent, ``p_ss`` and signed curvature at ``u`` from the ``u``-derivatives,
        shapes (N, 2), (N, 2), (N,); at a stationary point (speed below ``STATIONARY``)
        the one-sided limit of the tangent and the capped ``p_ss`` and curvature."""
        pu = self.path.derivative(u, 1, side=side)
        puu = self.path.derivative(u, 2, side=side)
        sigma = np.hypot(*pu.T)
        low = sigma <= STATIONARY * self.total
        sig = np.where(low, 1.0, sigma)[:, None]
        t = pu / sig
        with np.errstate(all="ignore"):
            pss = (puu - np.sum(puu * t, axis=1)[:, None] * t) / sig**2
            kap = (pu[:, 0] * puu[:, 1] - pu[:, 1] * puu[:, 0]) / sig[:, 0] ** 3
        # sigma**3 of a tiny path underflows: one power at a time there; and on a path with
        # stationary points everywhere (near one, sigma is small and the projection's
        # rounding grows like 1/sigma**2; kappa times the normal is exactly normal)
        bad = ~(np.isfinite(kap) & np.all(np.isfinite(pss), axis=1))
        if self._near is not None:
            bad[:] = True
        if np.any(bad):
            a = puu[bad] / sig[bad]
            tb = t[bad]
            kap[bad] = (tb[:, 0] * a[:, 1] - tb[:, 1] * a[:, 0]) / sig[bad, 0]
            pss[bad] = kap[bad, None] * np.column_stack((-tb[:, 1], tb[:, 0]))
        if np.any(low) and self._limits is not None:
            k = _nearest(self.stationary_u, u[low])
            lt, lq, lk = self._limits[side]
            t[low], pss[low], kap[low] = lt[k], lq[k], lk[k]
        return t, pss, kap

    def tangent_at_s(self, s, *, side="right"):
        """``dp/ds``, the unit tangent, shape (N, 2); ``side`` as in :meth:`frame_at_s`."""
        return self._raw(self.u_of_s(s), self._side(side))[0]

    def second_at_s(self, s, *, side="right"):
        """``d2p/ds2``, shape (N, 2), per length unit (normal times curvature);
        ``side`` as in :meth:`frame_at_s`."""
        return self._raw(self.u_of_s(s), self._side(side))[1]

    def frame_at_s(self, s, *, side="right"):
        """``p(s)``, ``p'(s)`` and ``p''(s)`` together, each (N, 2), with one
        inversion of the arc length (what planners need at every sample).

        At a breakpoint's arc length (:attr:`breakpoints_s`) the derivatives
        are the one-sided limits of ``side``: ``'right'`` (default, the piece
        that starts there) or ``'left'`` (the piece that ends there).  At a
        stationary point (:attr:`stationary_s`) ``p'`` is the tangent's
        one-sided limit and ``p''`` is capped: its value ``STATIONARY_SIDE`` x
        length beside the point on that side (finite; the curvature is often
        unbounded there, and the planners stop the motion at such a point)."""
        u = self.u_of_s(s)
        t, pss, _ = self._raw(u, self._side(side))
        return self.path.point(u), t, pss

    def curvature_at_s(self, s, *, side="right"):
        """Signed curvature ``x' y'' - y' x''`` (s-derivatives), shape (N,), 1/length.

        Positive where the path turns counter-clockwise; ``side`` as in
        :meth:`frame_at_s` (capped the same way at a stationary point).
        """
        return self._raw(self.u_of_s(s), self._side(side))[2]

    @staticmethod
    def _side(side):
        if side not in ("right", "left"):
            raise InputError("side", side, "'right' or 'left'")
        return side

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
