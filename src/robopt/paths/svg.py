"""SVG path data (the ``d`` attribute) to an exact composite path, or to points.

:func:`path_from_svg` returns a :class:`~robopt.paths.composite.CompositePath`
of exact segments (lines, circular and elliptical arcs, quadratic and cubic
Béziers) by default, or a :class:`SplinePath` through samples on request.

Supported commands, absolute (upper case) and relative (lower case):
``M L H V C S Q T A Z``.  Arcs are converted from SVG's endpoint form to the
centre form following the SVG 1.1 specification, appendix F.6.5-F.6.6
(out-of-range radii are scaled up; a zero radius makes a straight line).

SVG's y axis points down.  :func:`path_from_svg` maps an SVG point
``(X, Y)`` to ``(scale * X + offset_x, -scale * Y + offset_y)``: y is
flipped, so a path that looks counter-clockwise on screen stays
counter-clockwise in the robot's frame.  In SVG files the ``transform``
attributes of a ``<path>`` and of the groups around it (``matrix``,
``translate``, ``scale``, ``rotate``, ``skewX``, ``skewY``; SVG 1.1 §7.6) are
applied exactly (:func:`parse_transform`): lines and Béziers by their control
points, elliptical arcs by the singular value decomposition of the map (the
image of an ellipse under an affine map is an ellipse), so the path is in the
root's user units, as a drawing program shows it.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET

import numpy as np

from robopt.errors import InputError

from ._checks import MAX_POINTS, as_float, as_vector
from .bezier import Bezier
from .composite import MAX_SEGMENTS, CompositePath, segment_length
from .curves import Arc, EllipticalArc, Line
from .pointfiles import read_text
from .splines import SplinePath

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_SEPARATORS = " \t\r\n\f,"
_COMMANDS = "MmLlHhVvCcSsQqTtAaZz"
_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


class _Scanner:
    """Reads commands, numbers and arc flags from path data."""

    def __init__(self, d, source):
        self.d, self.i, self.source = d, 0, source

    def error(self, allowed):
        shown = self.d[max(0, self.i - 10): self.i + 20]
        raise InputError("d", shown, f"{allowed} at character {self.i}", self.source)

    def skip(self):
        while self.i < len(self.d) and self.d[self.i] in _SEPARATORS:
            self.i += 1

    def at_end(self):
        self.skip()
        return self.i >= len(self.d)

    def at_number(self):
        self.skip()
        return self.i < len(self.d) and self.d[self.i] in "+-.0123456789"

    def command(self):
        self.skip()
        c = self.d[self.i]
        if c not in _COMMANDS:
            self.error("a path command (one of M L H V C S Q T A Z, or lower case)")
        self.i += 1
        return c

    def number(self):
        self.skip()
        m = _NUMBER.match(self.d, self.i)
        if not m:
            self.error("a number")
        self.i = m.end()
        value = float(m.group())
        if not math.isfinite(value):
            self.error("a finite number")
        return value

    def flag(self):
        self.skip()
        if self.i >= len(self.d) or self.d[self.i] not in "01":
            self.error("an arc flag 0 or 1")
        self.i += 1
        return float(self.d[self.i - 1])

    def arguments(self, cmd):
        if cmd.upper() == "A":
            return [self.number(), self.number(), self.number(), self.flag(), self.flag(),
                    self.number(), self.number()]
        return [self.number() for _ in range(_ARGS[cmd.upper()])]


# -- segments ------------------------------------------------------------------------------
#: Largest arc radius accepted, as a multiple of the arc's chord (a flatter arc is a line).
MAX_RADIUS_RATIO = 1e6


class _Mapper:
    """Maps SVG user coordinates to path coordinates and builds exact segments.

    A point ``(X, Y)`` becomes ``(scale X + ox, -scale Y + oy)`` when ``flip``
    (y up), else ``(scale X + ox, scale Y + oy)``; with a ``matrix`` (3, 3), the
    SVG transform ``matrix @ (X, Y, 1)`` first.
    """

    def __init__(self, scale=1.0, offset=(0.0, 0.0), flip=False, matrix=None):
        self.scale = float(scale)
        self.offset = np.asarray(offset, dtype=float)
        self.sign = -1.0 if flip else 1.0
        self.matrix = None if matrix is None or np.array_equal(matrix, np.eye(3)) else np.asarray(matrix)

    def _user(self, p):
        if self.matrix is None:
            return np.asarray(p, dtype=float)
        return self.matrix[:2, :2] @ np.asarray(p, dtype=float) + self.matrix[:2, 2]

    def point(self, p):
        p = self._user(p)
        q = np.array([p[0], self.sign * p[1]]) * self.scale + self.offset
        if not np.all(np.isfinite(q)):
            raise InputError("d", p.tolist(), "coordinates whose scaled values are finite numbers")
        return q

    def line(self, p0, p1):
        return Line(self.point(p0), self.point(p1))

    def bezier(self, ctrl):
        return Bezier([self.point(p) for p in ctrl])

    def arc(self, center, rx, ry, phi, theta1, dtheta):
        """Segment for SVG centre parameters (radians); y flip mirrors the angles."""
        if self.matrix is not None:
            center, rx, ry, phi, theta1, dtheta = _mapped_ellipse(self.matrix, center, rx, ry, phi,
                                                                  theta1, dtheta)
            if not (math.isfinite(rx) and math.isfinite(ry) and rx > 0.0 and ry > 0.0):
                raise InputError("transform", self.matrix[:2].tolist(),
                                 "a transform that keeps an arc an ellipse (not singular)")
            return _Mapper(self.scale, self.offset, self.sign < 0).arc(center, rx, ry, phi, theta1, dtheta)
        c = self.point(center)
        sg = self.sign
        start, sweep = math.degrees(sg * theta1), math.degrees(sg * dtheta)
        if rx == ry:  # a circle: the rotation only shifts the angle
            return Arc(c, rx * self.scale, math.degrees(sg * (theta1 + phi)), sweep)
        return EllipticalArc(c, (rx * self.scale, ry * self.scale), start, sweep, math.degrees(sg * phi))


def _mapped_ellipse(M, center, rx, ry, phi, theta1, dtheta):
    """The ellipse arc c + R(phi) diag(rx, ry) (cos t, sin t), t from theta1 by dtheta
    (radians), under the affine map M (3, 3), in the same centre form: the linear part
    A R(phi) diag(rx, ry) = U S V^T (SVD; the reflections of U and V^T moved into the
    parameter), so the image is c' + R(phi') diag(S) (cos t', sin t') with
    t' = +-(t - alpha)."""
    A = M[:2, :2]
    c, s = math.cos(phi), math.sin(phi)
    L = A @ np.array([[c, -s], [s, c]]) @ np.diag([rx, ry])
    U, S, Vt = np.linalg.svd(L)
    if np.linalg.det(Vt) < 0:  # make V^T a rotation, by -alpha
        U, Vt = U @ np.diag([1.0, -1.0]), np.diag([1.0, -1.0]) @ Vt
    alpha = math.atan2(Vt[0, 1], Vt[0, 0])
    sign = 1.0
    if np.linalg.det(U) < 0:  # a reflection: U = R(beta) diag(1, -1), the parameter runs backwards
        U, sign = U @ np.diag([1.0, -1.0]), -1.0
    beta = math.atan2(U[1, 0], U[0, 0])
    c2 = A @ np.asarray(center, dtype=float) + M[:2, 2]
    return c2, float(S[0]), float(S[1]), beta, sign * (theta1 - alpha), sign * dtheta


#: SVG 1.1 §7.6 transform functions and their argument counts
_TRANSFORMS = {"matrix": (6,), "translate": (1, 2), "scale": (1, 2), "rotate": (1, 3), "skewX": (1,),
               "skewY": (1,)}
_TRANSFORM_ITEM = re.compile(r"\s*,?\s*([A-Za-z]+)\s*\(([^)]*)\)\s*")


def parse_transform(text, *, source=None):
    """The 3 x 3 matrix of an SVG ``transform`` attribute (SVG 1.1 §7.6): a list of
    ``matrix(a b c d e f)``, ``translate(tx [ty])``, ``scale(sx [sy])``,
    ``rotate(deg [cx cy])``, ``skewX(deg)``, ``skewY(deg)``, composed left to right
    (the rightmost applies first).  Anything else is an InputError naming the text."""
    if not isinstance(text, str) or len(text) > 10_000:
        raise InputError("transform", str(text)[:40], "an SVG transform list (at most 10000 characters)",
                         source)
    M, at = np.eye(3), 0
    allowed = "a list of matrix(6), translate(1-2), scale(1-2), rotate(1 or 3), skewX(1), skewY(1)"
    while at < len(text) and text[at:].strip(" \t\r\n,"):
        m = _TRANSFORM_ITEM.match(text, at)
        if m is None or m.group(1) not in _TRANSFORMS:
            raise InputError("transform", text[at:at + 30], allowed, source)
        args = [float(v) for v in _NUMBER.findall(m.group(2))]
        if len(args) not in _TRANSFORMS[m.group(1)] or not all(math.isfinite(v) for v in args) \
                or _NUMBER.sub("", m.group(2)).strip(_SEPARATORS):
            raise InputError("transform", m.group(0).strip(), allowed, source)
        M = M @ _transform_matrix(m.group(1), args)
        at = m.end()
    if not np.all(np.isfinite(M)):
        raise InputError("transform", text[:40], "a transform of finite numbers", source)
    return M


def _transform_matrix(name, a):
    if name == "matrix":
        return np.array([[a[0], a[2], a[4]], [a[1], a[3], a[5]], [0.0, 0.0, 1.0]])
    if name == "translate":
        return np.array([[1.0, 0.0, a[0]], [0.0, 1.0, a[1] if len(a) > 1 else 0.0], [0.0, 0.0, 1.0]])
    if name == "scale":
        return np.diag([a[0], a[1] if len(a) > 1 else a[0], 1.0])
    if name == "rotate":
        t = math.radians(a[0])
        R = np.array([[math.cos(t), -math.sin(t), 0.0], [math.sin(t), math.cos(t), 0.0], [0.0, 0.0, 1.0]])
        if len(a) == 3:
            return _transform_matrix("translate", a[1:]) @ R @ _transform_matrix("translate", [-a[1], -a[2]])
        return R
    t = math.tan(math.radians(a[0]))
    return np.array([[1.0, t, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) if name == "skewX" else \
        np.array([[1.0, 0.0, 0.0], [t, 1.0, 0.0], [0.0, 0.0, 1.0]])


def _path_data(subpaths):
    """Path data (absolute M L Q C A Z, numbers as repr) of parsed subpaths in SVG
    coordinates; an arc of a full turn is written as two halves."""
    out = []

    def xy(p):
        return f"{float(p[0])!r} {float(p[1])!r}"
    for start, segs, closed in subpaths:
        out.append(f"M {xy(start)}")
        for seg in segs:
            if isinstance(seg, Line):
                out.append(f"L {xy(seg.end)}")
            elif isinstance(seg, Bezier):
                out.append(("Q " if len(seg.points) == 3 else "C ") + " ".join(xy(p) for p in seg.points[1:]))
            else:  # Arc, EllipticalArc (centre form, SVG coordinates)
                a, b = seg.axes
                halves = 2 if abs(seg.sweep_deg) >= 359.999 else 1
                for k in range(1, halves + 1):
                    end = seg.point(np.array([k / halves]))[0]
                    large = int(abs(seg.sweep_deg) / halves > 180.0)
                    out.append(f"A {float(a)!r} {float(b)!r} {float(seg.rotation_deg)!r} {large} "
                               f"{int(seg.sweep_deg > 0)} {xy(end)}")
        if closed:
            out.append("Z")
    return " ".join(out)


def _angle(ux, uy, vx, vy):
    return math.atan2(ux * vy - uy * vx, ux * vx + uy * vy)


def _arc(mapper, p1, p2, rx, ry, phi_deg, large, sweep):
    """SVG 1.1 F.6.5-F.6.6: endpoint to centre parameterisation.

    Returns the exact segment, a :class:`Line` for a zero radius, or None if
    the end points coincide (the arc is omitted, as the specification says).
    """
    if np.array_equal(p1, p2):
        return None
    rx, ry = abs(rx), abs(ry)
    if rx == 0.0 or ry == 0.0:
        return mapper.line(p1, p2)
    chord = float(np.hypot(*(p2 - p1)))
    if not math.isfinite(chord):
        raise InputError("d", [p1.tolist(), p2.tolist()], "arc end points whose distance is a finite number")
    if max(rx, ry) > MAX_RADIUS_RATIO * chord:
        raise InputError("d", [rx, ry], f"arc radii at most {MAX_RADIUS_RATIO:g} times the chord "
                         f"({chord:.6g}); a flatter arc is a straight line: use L")
    phi = math.radians(phi_deg)
    c, s = math.cos(phi), math.sin(phi)
    # F.6.5 in units of the chord, so that squares cannot overflow (radii <= 1e6 chords)
    dx, dy = (p1 - p2) / (2.0 * chord)
    x1, y1 = c * dx + s * dy, -s * dx + c * dy
    rx, ry = rx / chord, ry / chord
    lam = x1**2 / rx**2 + y1**2 / ry**2
    if lam > 1.0:  # F.6.6: radii too small, scale them up
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
    num = rx**2 * ry**2 - rx**2 * y1**2 - ry**2 * x1**2
    den = rx**2 * y1**2 + ry**2 * x1**2
    coef = (-1.0 if large == sweep else 1.0) * math.sqrt(max(0.0, num / den))
    cxp, cyp = coef * rx * y1 / ry, -coef * ry * x1 / rx
    center = chord * np.array([c * cxp - s * cyp, s * cxp + c * cyp]) + (p1 + p2) / 2.0
    ux, uy = (x1 - cxp) / rx, (y1 - cyp) / ry
    theta1 = _angle(1.0, 0.0, ux, uy)
    dtheta = _angle(ux, uy, (-x1 - cxp) / rx, (-y1 - cyp) / ry)
    if not sweep and dtheta > 0:
        dtheta -= 2 * math.pi
    elif sweep and dtheta < 0:
        dtheta += 2 * math.pi
    return mapper.arc(center, rx * chord, ry * chord, phi, theta1, dtheta)


def _curve(mapper, ctrl):
    """A Bézier segment; None if it has zero length, a Line if it is a straight one."""
    ctrl = [np.asarray(p, dtype=float) for p in ctrl]
    if all(np.array_equal(p, ctrl[0]) for p in ctrl):
        return None
    # a control point on its end point: a straight line when every point lies on the chord
    if np.array_equal(ctrl[0], ctrl[1]) or np.array_equal(ctrl[-1], ctrl[-2]):
        inner = [p for p in ctrl[1:-1] if not (np.array_equal(p, ctrl[0]) or np.array_equal(p, ctrl[-1]))]
        if not inner:
            return mapper.line(ctrl[0], ctrl[-1])
    return mapper.bezier(ctrl)


class _Builder:
    """Turns commands into subpaths: lists of (start point, segments, closed)."""

    def __init__(self, mapper):
        self.mapper = mapper
        self.subpaths = []
        self.cur = np.zeros(2)
        self.start = np.zeros(2)
        self.last_ctrl = None  # (command kind 'C' or 'Q', control point) for S/T
        self.segments = None
        self.dropped = 0  # zero-length segments left out

    def begin(self, p):
        self.finish()
        self.cur, self.start, self.segments = p, p, []

    def finish(self, closed=False):
        if self.segments:
            self.subpaths.append((self.mapper.point(self.start), self.segments, closed))
        self.segments = None

    def add(self, seg, end, ctrl=None):
        if self.segments is None:  # drawing after Z without M starts at the old start
            self.segments = []
        if seg is not None:
            self.segments.append(seg)
        else:
            self.dropped += 1
        self.cur, self.last_ctrl = end, ctrl

    def apply(self, cmd, args):
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is caught where points are mapped
            self._apply(cmd, args)

    def _apply(self, cmd, args):
        rel = cmd.islower()
        base = self.cur if rel else np.zeros(2)
        C = cmd.upper()
        if C == "M":
            self.begin(base + args[:2])
            self.last_ctrl = None
        elif C in "LHV":
            end = self._lhv(C, args, rel)
            self.add(self._line(self.cur, end), end)
        elif C in "CS":
            self._cubic(C, args, base)
        elif C in "QT":
            self._quad(C, args, base)
        elif C == "A":
            end = base + args[5:7]
            self.add(_arc(self.mapper, self.cur, end, *args[:5]), end)
        elif C == "Z":
            if not np.array_equal(self.cur, self.start):
                self.add(self._line(self.cur, self.start), self.start)
            start = self.start
            self.finish(closed=True)
            self.cur, self.start, self.last_ctrl = start, start, None

    def _line(self, p0, p1):
        return None if np.array_equal(p0, p1) else self.mapper.line(p0, p1)

    def _lhv(self, C, args, rel):
        if C == "L":
            return (self.cur if rel else 0.0) + np.array(args)
        x, y = self.cur
        v = args[0]
        if C == "H":
            return np.array([x + v if rel else v, y])
        return np.array([x, y + v if rel else v])

    def _reflected(self, kind):
        if self.last_ctrl is not None and self.last_ctrl[0] == kind:
            return 2.0 * self.cur - self.last_ctrl[1]
        return self.cur

    def _cubic(self, C, args, base):
        pts = [base + np.array(args[k:k + 2]) for k in range(0, len(args), 2)]
        c1 = pts.pop(0) if C == "C" else self._reflected("C")
        c2, end = pts
        self.add(_curve(self.mapper, (self.cur, c1, c2, end)), end, ("C", c2))

    def _quad(self, C, args, base):
        pts = [base + np.array(args[k:k + 2]) for k in range(0, len(args), 2)]
        c1 = pts.pop(0) if C == "Q" else self._reflected("Q")
        end = pts[0]
        self.add(_curve(self.mapper, (self.cur, c1, end)), end, ("Q", c1))


def parse_svg_path(d, *, source=None):
    """Parse path data into subpaths of exact segments.

    Parameters
    ----------
    d : str
        SVG path data, e.g. ``"M 0 0 H 1 V 1 H 0 Z"``.

    Returns
    -------
    list of (start, segments, closed)
        ``start`` is a (2,) array; each segment is a
        :class:`~robopt.paths.curves.Line`, :class:`~robopt.paths.curves.Arc`,
        :class:`~robopt.paths.curves.EllipticalArc` or
        :class:`~robopt.paths.bezier.Bezier` in SVG coordinates (y down),
        parameter ``t`` in [0, 1]; calling it, ``seg(t)`` with ``t`` of shape
        (n,), gives points (n, 2).  Zero-length segments are left out.
    """
    return _parse(d, source, _Mapper())


def _parse(d, source, mapper, limit=MAX_POINTS):
    if not isinstance(d, str):
        raise InputError("d", d, "SVG path data (a string)", source)
    sc, b = _Scanner(d, source), _Builder(mapper)
    if sc.at_end():
        raise InputError("d", d, "non-empty SVG path data", source)
    cmd = sc.command()
    if cmd not in "Mm":
        raise InputError("d", d[:20], "path data starting with M or m", source)
    count = 0
    while True:
        at = sc.i
        args = np.array(sc.arguments(cmd))
        count += 1
        if count > limit:
            raise InputError("d", f"more than {limit} commands", f"at most {limit} drawing commands", source)
        try:
            b.apply(cmd, args)
        except InputError as exc:
            raise InputError("d", f"command {count} ({cmd} {' '.join(f'{a:g}' for a in args)})",
                             f"{exc.allowed} (near character {at}); or set curve = \"spline\" to "
                             "sample the drawing", source) from None
        if sc.at_end():
            break
        if sc.at_number() and cmd not in "Zz":
            cmd = {"M": "L", "m": "l"}.get(cmd, cmd)  # implicit repeats
        else:
            cmd = sc.command()
    b.finish()
    if not b.subpaths:
        if b.dropped:
            raise InputError("d", d[:40], "path data of positive length", source)
        raise InputError("d", d[:40], "path data that draws at least one segment", source)
    return b.subpaths


def _subpaths(d, source, mapper=None, limit=MAX_POINTS):
    mapper = mapper or _Mapper()
    parts = d if isinstance(d, (list, tuple)) else [d]
    out = []
    for part in parts:  # the limit counts commands over all parts
        out += _parse(part, source, mapper, limit - sum(len(segs) for _, segs, _ in out))
    return out


def svg_path_points(d, *, samples=2000, source=None):
    """Sample path data into points (SVG coordinates, y down).

    ``d`` may be a list of path data strings (joined in order).  Each segment
    gets a share of ``samples`` intervals proportional to its length (at least
    1 for a line, 8 for a curve), at equal steps of its own parameter;
    subpaths are joined in order.

    Returns
    -------
    points : ndarray, shape (K, 2)
    closed : bool
        True if the data is one subpath closed with ``Z``.
    """
    subpaths = _subpaths(d, source)
    lengths = [[segment_length(seg) for seg in segs] for _, segs, _ in subpaths]
    total = sum(map(sum, lengths))
    if not (total > 0.0 and math.isfinite(total)):
        raise InputError("d", d[:40], "path data of positive finite length", source)
    pieces = []
    for (start, segs, _), lens in zip(subpaths, lengths):
        pieces.append(start[None, :])
        for seg, length in zip(segs, lens):
            n = max(1 if isinstance(seg, Line) else 8, math.ceil(samples * (length / total)))  # no overflow
            if sum(len(p) for p in pieces) + n > MAX_POINTS:
                raise InputError("samples", samples, f"at most {MAX_POINTS} points in all", source)
            pieces.append(seg(np.linspace(0.0, 1.0, n + 1)[1:]))
    points = np.vstack(pieces)
    return points, len(subpaths) == 1 and subpaths[0][2]


#: Values of the ``curve`` option of :func:`path_from_svg`.
CURVES = ("exact", "spline")


def composite_from_svg(d, *, scale=1.0, offset=(0.0, 0.0), closed=None, source=None, **common):
    """The exact :class:`~robopt.paths.composite.CompositePath` of SVG path data, y flipped.

    Every command becomes its own analytic segment (``M``/``L``/``H``/``V``/``Z``
    lines, ``A`` circular or elliptical arcs, ``Q``/``T``/``C``/``S`` Béziers).
    Several subpaths are joined in order by a straight line from the end of
    one to the start of the next (the pen-up move becomes part of the path).
    ``closed=None``: closed if the data is one subpath ending in ``Z``.
    """
    mapper = _Mapper(as_float(scale, "scale", positive=True), as_vector(offset, "offset"), flip=True)
    subpaths = _subpaths(d, source, mapper, limit=MAX_SEGMENTS)
    ends = np.array([p for start, segs, _ in subpaths for p in (start, segs[-1].end)])
    tol = 1e-9 * float(np.max(np.ptp(ends, axis=0)))
    segments = []
    for start, segs, _ in subpaths:
        if segments and np.hypot(*(segments[-1].end - start)) > tol:
            segments.append(Line(segments[-1].end, start))
        segments.extend(segs)
    if closed is None:
        closed = len(subpaths) == 1 and subpaths[0][2]
    try:
        return CompositePath(segments, closed=closed, **common)
    except InputError as exc:
        if exc.field in ("frame", "name"):
            raise
        raise InputError("d", exc.value, f"{exc.allowed} ({exc.field})", source) from None


def path_from_svg(d, *, scale=1.0, offset=(0.0, 0.0), samples=None, smoothing=None,
                  closed=None, source=None, curve=None, **common):
    """The path of SVG path data, y flipped: exact segments, or a spline through samples.

    Parameters
    ----------
    d : str or list of str
        SVG path data (a list: several ``<path>`` elements, joined in order).
    scale : float
        Length units per SVG user unit, > 0.
    offset : (float, float)
        Added after scaling and flipping, length units.
    curve : {'exact', 'spline'} or None
        ``'exact'``: a :class:`~robopt.paths.composite.CompositePath` (see
        :func:`composite_from_svg`).  ``'spline'``: a :class:`SplinePath`
        through ``samples`` points (see :func:`svg_path_points`), optionally
        smoothed.  ``None``: ``'spline'`` if ``samples`` or ``smoothing`` is
        given (they only mean something for it), else ``'exact'``.
    samples, smoothing, closed
        See :func:`svg_path_points` and :class:`SplinePath` (``samples``
        default 2000); ``closed=None`` takes it from a final ``Z``.
    """
    if curve is None:
        curve = "spline" if samples is not None or smoothing is not None else "exact"
    if curve not in CURVES:
        raise InputError("curve", curve, "'exact' (line, arc and Bézier segments) or 'spline'", source)
    if curve == "exact":
        for field, value in (("samples", samples), ("smoothing", smoothing)):
            if value is not None:
                raise InputError(field, value, "only with curve = 'spline' (the exact path has no samples)",
                                 source)
        return composite_from_svg(d, scale=scale, offset=offset, closed=closed, source=source, **common)
    pts, z_closed = svg_path_points(d, samples=2000 if samples is None else samples, source=source)
    mapped = np.column_stack((pts[:, 0], -pts[:, 1])) * float(scale) + np.asarray(offset, dtype=float)
    return SplinePath(mapped, closed=z_closed if closed is None else closed, smoothing=smoothing, **common)


def read_svg_file(filename, *, element_id=None):
    """The ``d`` data of the ``<path>`` elements of an SVG file, in document order.

    Returns a list of strings, one per element; pass it to :func:`path_from_svg`.

    Parameters
    ----------
    filename : str or os.PathLike
    element_id : str or None
        Take only the path with this ``id``.

    The ``transform`` attributes of each path and of the elements around it are
    applied (:func:`parse_transform`): a transformed path's data is returned
    rewritten in the root's user units (absolute commands, exact numbers).

    Raises
    ------
    InputError
        No path, an entity declaration (refused for safety), malformed XML,
        or a ``transform`` attribute that is not an SVG transform list.
    """
    name = os.fspath(filename)
    return svg_document_paths(read_text(name, source=name), element_id=element_id, source=name)


def svg_document_paths(text, *, element_id=None, source=None):
    """The ``d`` data of the ``<path>`` elements of SVG document text, transforms
    applied (see :func:`read_svg_file`, which reads a file with it)."""
    if "<!ENTITY" in text:
        raise InputError("file", source, "an SVG file without <!ENTITY declarations", source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError("file", source, f"well-formed SVG/XML ({exc})", source) from None
    found = []
    stack = [(root, np.eye(3))]  # document order, depth first (no recursion: any nesting depth)
    while stack:
        el, M = stack.pop()
        if el.get("transform") is not None:
            M = M @ parse_transform(el.get("transform"), source=source)
        if el.tag.rsplit("}", 1)[-1] == "path" and el.get("d") and \
                (element_id is None or el.get("id") == element_id):
            d = el.get("d")
            found.append(d if np.array_equal(M, np.eye(3)) else
                         _path_data(_parse(d, source, _Mapper(matrix=M), limit=MAX_SEGMENTS)))
        stack.extend((child, M) for child in reversed(list(el)))
    if not found:
        what = f"a <path> with id {element_id!r}" if element_id else "at least one <path d=...>"
        raise InputError("file", source, what, source)
    return found
