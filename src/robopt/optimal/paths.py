"""The path's symbolic form p(u) for CasADi, one public hook dispatching on the path type.

``symbolic_path(path)`` returns ``(f, kind)``: ``f(u)`` maps a CasADi
expression u in [0, 1] to ``(x(u), y(u))`` (length unit) and ``kind`` says how
exact it is (``"analytic"`` or ``"bspline fit"``).  Lines and elliptical arcs
(with circles, arcs and ellipses) are analytic, built from their public fields;
any other path is a cubic B-spline through :data:`SPLINE_SAMPLES` points.  A new
path type (e.g. an exact line-and-arc composite) adds its own form with
``@symbolic_path.register(ThatType)``.
"""

from __future__ import annotations

import math
from functools import singledispatch

import numpy as np

from ..paths import EllipticalArc, Line, Path

#: Samples of the B-spline fit of a path without an analytic form.
SPLINE_SAMPLES = 1001


@singledispatch
def symbolic_path(path):
    """(f, kind) for any :class:`~robopt.paths.Path`: a B-spline fit of its points."""
    if not isinstance(path, Path):
        from ..errors import InputError
        raise InputError("path", type(path).__name__, "must be a robopt.paths Path", "optimal")
    import casadi as ca
    ug = np.linspace(0.0, 1.0, SPLINE_SAMPLES)
    pts = path.point(ug)
    fx = ca.interpolant("px", "bspline", [ug], pts[:, 0])
    fy = ca.interpolant("py", "bspline", [ug], pts[:, 1])

    def f(u):
        return fx(u), fy(u)
    return f, "bspline fit"


@symbolic_path.register
def _(path: EllipticalArc):
    import casadi as ca
    c = np.asarray(path.center, dtype=float)
    ax = np.asarray(path.axes, dtype=float)
    rot = math.radians(path.rotation_deg)
    M = np.array([[math.cos(rot), -math.sin(rot)], [math.sin(rot), math.cos(rot)]]) @ np.diag(ax)
    a0, sw = math.radians(path.start_deg), math.radians(path.sweep_deg)

    def f(u):
        ph = a0 + sw * u
        cp, sp = ca.cos(ph), ca.sin(ph)
        return c[0] + M[0, 0] * cp + M[0, 1] * sp, c[1] + M[1, 0] * cp + M[1, 1] * sp
    return f, "analytic"


@symbolic_path.register
def _(path: Line):
    p0, p1 = np.asarray(path.start, dtype=float), np.asarray(path.end, dtype=float)

    def f(u):
        return p0[0] + (p1[0] - p0[0]) * u, p0[1] + (p1[1] - p0[1]) * u
    return f, "analytic"


__all__ = ["symbolic_path", "SPLINE_SAMPLES"]
