"""Analytic curves: line, circular and elliptical arcs, expression curves.

All are :class:`~robopt.paths.base.Path` objects with ``u`` in [0, 1] and
analytic derivatives.  Angles are given in degrees (``*_deg``) and held in
radians.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ellipeinc

from robopt.errors import InputError

from ._checks import as_bool, as_float, as_vector
from .base import Path
from .expression import compile_expression

#: Relative distance within which a curve's end counts as its start.
CLOSURE_TOLERANCE = 1e-9


class Line(Path):
    """The straight segment ``p(u) = start + u (end - start)``.

    Parameters
    ----------
    start, end : (float, float)
        End points, length units; they must differ.
    """

    kind = "line"

    def __init__(self, start, end, **common):
        super().__init__(**common)
        p0 = np.array(as_vector(start, "start"))
        p1 = np.array(as_vector(end, "end"))
        if np.array_equal(p0, p1):
            raise InputError("end", list(end), "a point different from 'start'")
        self._set("_p0", p0)
        self._set("_p1", p1)

    @property
    def closed(self):
        return False

    @property
    def length(self):
        """The exact length, length units."""
        return float(np.hypot(*(self._p1 - self._p0)))

    def _point(self, u):
        return self._p0 + u[:, None] * (self._p1 - self._p0)

    def _derivative(self, u, order):
        if order == 2:
            return np.zeros((u.size, 2))
        return np.broadcast_to(self._p1 - self._p0, (u.size, 2)).copy()

    def reversed(self):
        """The same segment traced from ``end`` to ``start``."""
        return Line(self._p1, self._p0, frame=self.frame, name=self.name)

    def _fields(self):
        return {"start": self._p0.tolist(), "end": self._p1.tolist()}


class EllipticalArc(Path):
    """An arc of the ellipse ``center + R(rot) (a cos phi, b sin phi)``.

    ``phi`` is the ellipse's parametric (eccentric) angle, not the polar angle
    of the point: ``phi = start + u * sweep``.

    Parameters
    ----------
    center : (float, float)
        Length units.
    axes : (float, float)
        Semi-axes ``a`` (along x before rotation) and ``b`` (along y), > 0.
    start_deg : float
        Parametric angle at ``u = 0``, degrees.
    sweep_deg : float
        Parametric angle swept, degrees, ``0 < |sweep_deg| <= 360``; positive
        is counter-clockwise.  ``|sweep_deg| == 360`` makes a closed curve.
    rotation_deg : float
        Rotation of the axes from +x, degrees, counter-clockwise.
    """

    kind = "elliptical_arc"

    def __init__(self, center, axes, start_deg, sweep_deg, rotation_deg=0.0, **common):
        super().__init__(**common)
        self._set("center", as_vector(center, "center"))
        self._set("axes", as_vector(axes, "axes", positive=True))
        self._set("start_deg", as_float(start_deg, "start_deg"))
        sweep = as_float(sweep_deg, "sweep_deg", nonzero=True)
        if abs(sweep) > 360.0:
            raise InputError("sweep_deg", sweep_deg, "a non-zero angle with |sweep_deg| <= 360")
        self._set("sweep_deg", sweep)
        self._set("rotation_deg", as_float(rotation_deg, "rotation_deg"))
        c, s = math.cos(math.radians(self.rotation_deg)), math.sin(math.radians(self.rotation_deg))
        # rows of the (2, 2) map from (cos phi, sin phi) to the point offset
        self._set("_m", np.array([[c, -s], [s, c]]) @ np.diag(self.axes))

    @property
    def closed(self):
        return abs(self.sweep_deg) == 360.0

    def _phi(self, u):
        return math.radians(self.start_deg) + u * math.radians(self.sweep_deg)

    def _point(self, u):
        if self.closed:  # make p(1) == p(0) exactly
            u = np.where(u == 1.0, 0.0, u)
        phi = self._phi(u)
        return np.asarray(self.center) + np.column_stack((np.cos(phi), np.sin(phi))) @ self._m.T

    def _derivative(self, u, order):
        phi = self._phi(u)
        w = math.radians(self.sweep_deg)
        if order == 1:
            basis = np.column_stack((-np.sin(phi), np.cos(phi))) * w
        else:
            basis = np.column_stack((-np.cos(phi), -np.sin(phi))) * w**2
        return basis @ self._m.T

    @property
    def length(self):
        """The exact length, length units (incomplete elliptic integral of the 2nd kind).

        With ``a >= b`` and ``m = 1 - b^2/a^2``, the speed ``|dp/dphi|`` is
        ``a sqrt(1 - m sin^2(phi - pi/2))``, so the length is
        ``a |E(phi1 - pi/2 | m) - E(phi0 - pi/2 | m)|``; for ``b > a`` swap the
        roles (``b sqrt(1 - m' sin^2 phi)``, ``m' = 1 - a^2/b^2``).
        """
        a, b = self.axes
        phi0 = math.radians(self.start_deg)
        phi1 = phi0 + math.radians(self.sweep_deg)
        if a >= b:
            m, big, shift = 1.0 - (b / a) ** 2, a, math.pi / 2
        else:
            m, big, shift = 1.0 - (a / b) ** 2, b, 0.0
        return big * abs(float(ellipeinc(phi1 - shift, m) - ellipeinc(phi0 - shift, m)))

    def reversed(self):
        """The same arc traced the other way (end to start)."""
        return EllipticalArc(self.center, self.axes, self.start_deg + self.sweep_deg, -self.sweep_deg,
                             self.rotation_deg, frame=self.frame, name=self.name)

    def _fields(self):
        d = {
            "center": list(self.center),
            "axes": list(self.axes),
            "start_deg": self.start_deg,
            "sweep_deg": self.sweep_deg,
        }
        if self.rotation_deg != 0.0:
            d["rotation_deg"] = self.rotation_deg
        return d


class Ellipse(EllipticalArc):
    """An :class:`EllipticalArc` whose sweep defaults to one full turn."""

    kind = "ellipse"

    def __init__(self, center, axes, start_deg=0.0, sweep_deg=360.0, rotation_deg=0.0, **common):
        super().__init__(center, axes, start_deg, sweep_deg, rotation_deg, **common)


class Arc(EllipticalArc):
    """A circular arc: an :class:`EllipticalArc` with equal axes.

    Parameters
    ----------
    center : (float, float)
        Length units.
    radius : float
        > 0, length units.
    start_deg, sweep_deg : float
        Polar angle at ``u = 0`` and angle swept, degrees (see
        :class:`EllipticalArc`); a half circle has ``sweep_deg = 180``.
    """

    kind = "arc"

    def __init__(self, center, radius, start_deg, sweep_deg, **common):
        r = as_float(radius, "radius", positive=True)
        super().__init__(center, (r, r), start_deg, sweep_deg, **common)

    @property
    def radius(self):
        """The radius, length units."""
        return self.axes[0]

    @property
    def length(self):
        """The exact length ``r |sweep|``, length units."""
        return self.radius * math.radians(abs(self.sweep_deg))

    def reversed(self):
        """The same arc traced the other way (end to start)."""
        return Arc(self.center, self.radius, self.start_deg + self.sweep_deg, -self.sweep_deg,
                   frame=self.frame, name=self.name)

    def _fields(self):
        d = super()._fields()
        del d["axes"]
        return {"center": d.pop("center"), "radius": self.radius, **d}


class Circle(Arc):
    """An :class:`Arc` whose sweep defaults to one full turn."""

    kind = "circle"

    def __init__(self, center, radius, start_deg=0.0, sweep_deg=360.0, **common):
        super().__init__(center, radius, start_deg, sweep_deg, **common)


class ExpressionPath(Path):
    """The curve ``(x(t), y(t))`` for ``t`` from ``u_range[0]`` to ``u_range[1]``.

    The user's variable is written ``u`` in the expressions and runs over
    ``u_range``; it is mapped linearly onto the path parameter in [0, 1].
    Derivatives are exact (forward-mode automatic differentiation through the
    expression, see :mod:`robopt.paths.expression`).

    Parameters
    ----------
    x, y : str
        Expressions in ``u`` (length units), checked by
        :func:`~robopt.paths.expression.compile_expression`.
    u_range : (float, float)
        The range of ``u``; the two ends must differ.
    closed : bool or None
        ``None`` detects closure (end within ``1e-9`` times the curve's extent
        of the start); ``True`` requires it.
    check_samples : int
        Values and derivatives must be finite at this many equal steps.
    """

    kind = "expression"

    def __init__(self, x, y, u_range=(0.0, 1.0), closed=None, *, check_samples=1001, **common):
        super().__init__(**common)
        u0, u1 = as_vector(u_range, "u_range")
        if u0 == u1:
            raise InputError("u_range", list(u_range), "two different numbers [u0, u1]")
        self._set("u_range", (u0, u1))
        for field, text in (("x", x), ("y", y)):
            self._set("_" + field, compile_expression(text, field=field, check_range=(u0, u1),
                                                      check_samples=check_samples))
        self._check_derivatives(check_samples)
        self._set("_closed", self._closure(closed, check_samples))

    def _jet(self, u, order):
        t = self.u_range[0] + (self.u_range[1] - self.u_range[0]) * u
        return self._x.jet(t, order), self._y.jet(t, order)

    def _check_derivatives(self, samples):
        u = np.linspace(0.0, 1.0, int(samples))
        for order in (1, 2):
            d = self._derivative(u, order)
            bad = ~np.all(np.isfinite(d), axis=1)
            if np.any(bad):
                at = self.u_range[0] + (self.u_range[1] - self.u_range[0]) * u[np.argmax(bad)]
                field = "x" if not np.isfinite(d[np.argmax(bad), 0]) else "y"
                raise InputError(
                    field, getattr(self, "_" + field).text,
                    f"a curve with finite derivatives (derivative {order} is not finite at u={at:g}); "
                    "reparameterise or change u_range")

    def _closure(self, closed, samples):
        pts = self._point(np.linspace(0.0, 1.0, int(samples)))
        extent = float(np.max(np.ptp(pts, axis=0)))
        meets = np.hypot(*(pts[-1] - pts[0])) <= CLOSURE_TOLERANCE * max(extent, 1e-300)
        if closed is None:
            return bool(meets)
        if as_bool(closed, "closed") and not meets:
            raise InputError("closed", True, f"the curve to end where it starts ({pts[0]} vs {pts[-1]})")
        return bool(closed)

    @property
    def closed(self):
        return self._closed

    @property
    def x(self):
        """The x expression text."""
        return self._x.text

    @property
    def y(self):
        """The y expression text."""
        return self._y.text

    def _point(self, u):
        (x,), (y,) = self._jet(u, 0)
        return np.column_stack((x, y))

    def _derivative(self, u, order):
        jx, jy = self._jet(u, order)
        scale = (self.u_range[1] - self.u_range[0]) ** order
        return np.column_stack((jx[order], jy[order])) * scale

    def _fields(self):
        return {"x": self.x, "y": self.y, "u_range": list(self.u_range)}
