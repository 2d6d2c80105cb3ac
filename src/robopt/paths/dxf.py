"""DXF drawings to an exact :class:`~robopt.paths.composite.CompositePath` (with ezdxf).

Entities used (model space, optionally one layer): ``LINE``, ``ARC``,
``CIRCLE``, ``ELLIPSE``, ``LWPOLYLINE`` (straight and bulge segments),
simple 2-D ``POLYLINE`` (no curve or spline fitting) and ``SPLINE`` (a
non-rational B-spline of degree 1-3 in the XY plane, by control points or by
fit points, clamped or not: each knot span becomes the exact line or Bézier
segment it is; see :func:`spline_segments`).  Annotation entities (text,
dimensions, points, hatches, ...) are ignored; any other entity (``INSERT``,
3-D entities, ...) is refused by name.

Chaining rule (by connectivity, starting in drawing order): the first curve
entity in the file starts the chain, and the path runs in that entity's
direction.  The chain grows forwards from its end: again and again the first
entity in drawing order (among those not yet used) with an end point within
``tolerance`` of the chain's end is appended (turned round if it was its end
that matched; its start wins if both do).  When nothing meets the end, the
chain grows backwards from the first entity's start the same way.  Entities
left over are an :class:`~robopt.errors.InputError` naming them and the
nearest gap.  A closed chain is a closed path.  A ``CIRCLE`` (or a closed
``ELLIPSE``) must be the only entity.  Where three or more entities meet, the
first in drawing order is taken and the others are left over (an error).

Units: the drawing's ``$INSUNITS`` header gives the factor to ``units``
(default ``"ft"``); an unset or unitless header means factor 1.  An explicit
``scale`` replaces that factor.  A point ``(X, Y)`` of the drawing becomes
``scale (X, Y) + offset``; DXF's y axis points up, so nothing is flipped.
"""

from __future__ import annotations

import math
import os

import numpy as np
from scipy.spatial import cKDTree

from robopt import files
from robopt.errors import InputError
from robopt.validate import MAX_MAGNITUDE, choice, number

from ._checks import MAX_FILE_BYTES, as_bool, as_float, as_str, as_vector
from .composite import MAX_SEGMENTS, CompositePath
from .bezier import Bezier
from .curves import Arc, Circle, EllipticalArc, Line

#: Entities used as path segments.
CURVE_ENTITIES = ("LINE", "ARC", "CIRCLE", "ELLIPSE", "LWPOLYLINE", "POLYLINE", "SPLINE")

#: Entities ignored (annotation and layout, no geometry of the path).
IGNORED_ENTITIES = ("TEXT", "MTEXT", "DIMENSION", "ARC_DIMENSION", "LARGE_RADIAL_DIMENSION", "POINT",
                    "HATCH", "LEADER", "MULTILEADER", "MLEADER", "ATTDEF", "VIEWPORT", "IMAGE",
                    "WIPEOUT", "TOLERANCE")

#: Values of ``units``: name -> ezdxf ``InsertUnits`` code.
UNITS = {"in": 1, "ft": 2, "mm": 4, "cm": 5, "m": 6}

#: Default join tolerance, relative to the drawing's extent.
DEFAULT_TOLERANCE = 1e-6


def read_dxf(filename):
    """Open a DXF file with ezdxf; at most :data:`MAX_FILE_BYTES` bytes."""
    import ezdxf

    name = os.fspath(filename)
    # bounded: only a regular file of at most MAX_FILE_BYTES (a device or pipe is refused)
    files.read_bytes(name, limit=MAX_FILE_BYTES, source=name)
    try:
        return ezdxf.readfile(name)
    except (OSError, ezdxf.DXFError, ValueError, UnicodeDecodeError) as exc:
        raise InputError("file", name, f"a valid DXF file ({type(exc).__name__}: {exc})", name) from None


def _label(e):
    return f"{e.dxftype()} #{e.dxf.handle}"


def _check_planar(e):
    """+Z extrusion returns 1.0, -Z (mirrored entity) -1.0; anything else is refused."""
    ex = e.dxf.get("extrusion", (0.0, 0.0, 1.0))
    if abs(ex[0]) > 1e-12 or abs(ex[1]) > 1e-12:
        raise InputError("entity", _label(e), "a 2-D entity in the drawing's XY plane (extrusion along Z)")
    return 1.0 if ex[2] > 0 else -1.0


def _num(value, field):
    """A number of the drawing: finite, |x| <= MAX_MAGNITUDE (robopt.validate, docs/limits.md)."""
    return number(float(value), field, max_abs=MAX_MAGNITUDE)


def _xy(v, mirror=1.0):
    return np.array([mirror * _num(v[0], "x"), _num(v[1], "y")])


def _bulge_segment(p0, p1, bulge):
    """A straight or circular segment from ``p0`` to ``p1`` with DXF ``bulge`` = tan(sweep / 4)."""
    if bulge == 0.0:
        return Line(p0, p1)
    sweep = 4.0 * math.atan(bulge)  # > 0: counter-clockwise
    half = np.hypot(*(p1 - p0)) / 2.0
    normal = np.array([-(p1 - p0)[1], (p1 - p0)[0]]) / (2.0 * half)  # left of the chord
    center = (p0 + p1) / 2.0 + normal * half / math.tan(sweep / 2.0)
    radius = abs(half / math.sin(sweep / 2.0))
    start = math.degrees(math.atan2(*(p0 - center)[::-1]))
    return Arc(center, radius, start, math.degrees(sweep))


def _polyline_segments(e, vertices, closed, mirror):
    """Segments of (x, y, bulge) vertices; repeated vertices are skipped."""
    pts = [(_xy(v, mirror), mirror * _num(b, "bulge")) for v, b in vertices]
    if closed and len(pts) > 1:
        pts.append((pts[0][0], 0.0))
    segs = []
    for (p0, b), (p1, _) in zip(pts[:-1], pts[1:]):
        if not np.array_equal(p0, p1):
            segs.append(_bulge_segment(p0, p1, b))
    if not segs:
        raise InputError("entity", _label(e), "a polyline of positive length")
    return segs


def spline_segments(degree, control_points, knots, weights=(), label="SPLINE"):
    """A non-rational B-spline as its exact pieces: one :class:`~robopt.paths.curves.Line`
    (degree 1) or :class:`~robopt.paths.bezier.Bezier` (degree 2, 3) per knot span of
    positive length in its domain [t_p, t_K] (p the degree, K the number of control
    points; clamped or not).  Each span's polynomial comes from
    ``scipy.interpolate.PPoly.from_spline`` (power basis about the span's start) and its
    Bézier control points from the power coefficients in the span's own parameter
    (cubic: P0 = b0, P1 = b0 + b1/3, P2 = b0 + 2 b1/3 + b2/3, P3 = b0 + b1 + b2 + b3).
    ``weights`` that are not all equal (a rational spline), another degree, or control
    points off the XY plane are an :class:`~robopt.errors.InputError` naming ``label``."""
    from scipy.interpolate import BSpline, PPoly
    p = int(degree)
    if not 1 <= p <= 3:
        raise InputError("entity", label, f"a SPLINE of degree 1, 2 or 3 (degree {p}): convert it to a "
                         "polyline or arcs")
    w = np.asarray(weights, dtype=float)
    if w.size and not np.all(w == w[0]):
        raise InputError("entity", label, "a non-rational SPLINE (all weights equal; this one's run "
                         f"{w.min():g}-{w.max():g}): convert it to a polyline or arcs")
    cp = np.asarray(control_points, dtype=float)
    t = np.asarray(knots, dtype=float)
    if cp.ndim != 2 or cp.shape[0] < p + 1 or t.shape != (cp.shape[0] + p + 1,):
        raise InputError("entity", label, f"a SPLINE with at least {p + 1} control points and "
                         f"control points + {p + 1} knots")
    if cp.shape[1] > 2 and np.any(cp[:, 2:] != 0.0):
        raise InputError("entity", label, "a 2-D SPLINE (z = 0 at every control point)")
    if not (np.all(np.isfinite(cp)) and np.all(np.isfinite(t)) and np.all(np.diff(t) >= 0.0)):
        raise InputError("entity", label, "a SPLINE with finite control points and non-decreasing knots")
    if cp.shape[0] > MAX_SEGMENTS:
        raise InputError("entity", label, f"a SPLINE of at most {MAX_SEGMENTS} control points "
                         f"(this one has {cp.shape[0]})")
    lo, hi = t[p], t[cp.shape[0]]
    if not hi > lo:
        raise InputError("entity", label, "a SPLINE whose knots span a domain of positive length")
    segs = []
    try:
        polys = [PPoly.from_spline(BSpline(t, cp[:, j], p, extrapolate=False)) for j in (0, 1)]
    except (ValueError, ZeroDivisionError, FloatingPointError) as exc:
        raise InputError("entity", label, f"a SPLINE scipy can evaluate ({exc})") from None
    x = polys[0].x
    for i in range(x.size - 1):
        a, b = x[i], x[i + 1]
        if not (b > a and a >= lo and b <= hi):
            continue
        # power coefficients in the span's parameter tau = (x - a) / h: b_j = c[p - j] h^j
        # (PPoly.from_spline of degree p has p + 1 rows, highest power first)
        bj = np.stack([P.c[::-1, i] for P in polys], axis=1) * ((b - a) ** np.arange(p + 1))[:, None]
        if p == 1:
            ctrl = np.array([bj[0], bj[0] + bj[1]])
        elif p == 2:
            ctrl = np.array([bj[0], bj[0] + bj[1] / 2, bj[0] + bj[1] + bj[2]])
        else:
            ctrl = np.array([bj[0], bj[0] + bj[1] / 3, bj[0] + 2 * bj[1] / 3 + bj[2] / 3, bj.sum(axis=0)])
        if np.all(ctrl == ctrl[0]):
            continue  # a span of zero length
        if segs:  # the spans meet exactly (the B-spline is continuous at its knots)
            ctrl[0] = segs[-1].end
        segs.append(Line(ctrl[0], ctrl[1]) if p == 1 else Bezier(ctrl))
    if not segs:
        raise InputError("entity", label, "a SPLINE of positive length")
    return segs


def _spline_entity_segments(e):
    try:
        tool = e.construction_tool()
    except Exception as exc:  # ezdxf's own refusal (no control or fit points, bad knots)
        raise InputError("entity", _label(e), f"a SPLINE ezdxf can evaluate ({exc})") from None
    return spline_segments(tool.degree, np.array([tuple(v) for v in tool.control_points]),
                           tool.knots(), tool.weights(), _label(e))


def _entity_segments(e):
    """The segments of one curve entity, in its own direction (drawing units)."""
    kind = e.dxftype()
    if kind == "SPLINE":  # world coordinates: no extrusion to mirror by
        return _spline_entity_segments(e)
    mirror = _check_planar(e) if kind != "LINE" else 1.0
    if kind == "LINE":
        p0, p1 = e.dxf.start, e.dxf.end
        if abs(p0[2]) > 0 or abs(p1[2]) > 0:
            raise InputError("entity", _label(e), "a 2-D line (z = 0 at both ends)")
        if np.array_equal(_xy(p0), _xy(p1)):
            raise InputError("entity", _label(e), "a line of positive length")
        return [Line(_xy(p0), _xy(p1))]
    if kind in ("ARC", "CIRCLE"):
        c, r = _xy(e.dxf.center, mirror), _num(e.dxf.radius, "radius")
        if not r > 0.0:
            raise InputError("entity", _label(e), f"a radius > 0 (radius {r})")
        if kind == "CIRCLE":
            return [Circle(c, r, 180.0, -360.0) if mirror < 0 else Circle(c, r)]
        a0, a1 = _num(e.dxf.start_angle, "start_angle"), _num(e.dxf.end_angle, "end_angle")
        sweep = (a1 - a0) % 360.0 or 360.0
        if mirror < 0:  # mirrored: x -> -x turns angles a -> 180 - a and the sense round
            return [Arc(c, r, 180.0 - a0, -sweep)]
        return [Arc(c, r, a0, sweep)]
    if kind == "ELLIPSE":
        c, major = _xy(e.dxf.center), _xy(e.dxf.major_axis)
        if mirror < 0:
            raise InputError("entity", _label(e), "an ellipse with extrusion +Z (mirror it in the drawing)")
        a = float(np.hypot(*major))
        b = a * _num(e.dxf.ratio, "ratio")
        t0, t1 = _num(e.dxf.start_param, "start_param"), _num(e.dxf.end_param, "end_param")
        sweep = (t1 - t0) % (2 * math.pi) or 2 * math.pi
        rot = math.degrees(math.atan2(major[1], major[0]))
        return [EllipticalArc(c, (a, b), math.degrees(t0), math.degrees(sweep), rot)]
    if kind == "LWPOLYLINE":
        verts = [((x, y), b) for x, y, b in e.get_points("xyb")]
        return _polyline_segments(e, verts, e.closed, mirror)
    # POLYLINE
    if not e.is_2d_polyline or e.dxf.flags & (2 | 4):
        raise InputError("entity", _label(e), "a simple 2-D POLYLINE (no 3-D, mesh, curve or spline fit)")
    verts = [((v.dxf.location[0], v.dxf.location[1]), v.dxf.get("bulge", 0.0)) for v in e.vertices]
    return _polyline_segments(e, verts, e.is_closed, mirror)


def _pieces(doc, layer, source):
    pieces, count = [], 0
    for e in doc.modelspace():
        kind = e.dxftype()
        if layer is not None and e.dxf.get("layer", "0") != layer:
            continue
        if kind in IGNORED_ENTITIES:
            continue
        if kind not in CURVE_ENTITIES:
            raise InputError("entity", _label(e),
                             "one of " + ", ".join(CURVE_ENTITIES) + " (explode blocks, convert 3-D "
                             "entities to polylines or arcs, or put the entity on another layer)", source)
        try:
            segs = _entity_segments(e)
        except InputError as exc:
            if exc.field == "entity":
                raise InputError(exc.field, exc.value, exc.allowed, source) from None
            raise InputError("entity", _label(e), f"{exc.field} = {exc.value!r}: {exc.allowed}", source) from None
        count += len(segs)
        if count > MAX_SEGMENTS:
            raise InputError("file", source, f"a drawing of at most {MAX_SEGMENTS} segments", source)
        pieces.append((_label(e), segs))
    if not pieces:
        where = f"on layer {layer!r}" if layer is not None else "in model space"
        raise InputError("layer" if layer is not None else "file", layer if layer is not None else source,
                         f"a drawing with at least one of {', '.join(CURVE_ENTITIES)} {where}", source)
    return pieces


def _reverse(segs):
    return [s.reversed() for s in reversed(segs)]


def chain(pieces, tolerance, *, source=None):
    """Join ``(label, segments)`` pieces end to end by the rule in the module docstring.

    The candidates near the chain's end come from a k-d tree of all entity
    end points (:class:`scipy.spatial.cKDTree`), so the chaining takes
    O(n log n) for n entities.  Returns the list of segments in tracing order.
    """
    if len(pieces) > 1:
        for label, segs in pieces:
            if any(s.closed for s in segs):
                raise InputError("entity", label, "a closed CIRCLE or ELLIPSE only as the drawing's "
                                 "only entity (or split it into arcs)", source)
    n = len(pieces)
    ends = np.array([[segs[0].start, segs[-1].end] for _, segs in pieces])  # (n, 2, 2)
    tree = cKDTree(ends.reshape(-1, 2))
    free = np.ones(n, dtype=bool)
    free[0] = False
    out, used, turned = list(pieces[0][1]), [pieces[0][0]], False
    for _ in range(2 * n):
        if not free.any():
            break
        end = out[-1].end
        near = [k for k in tree.query_ball_point(end, tolerance) if free[k // 2]]
        if not near:
            if not turned:  # grow backwards from the first entity's start
                out, used, turned = _reverse(out), used[::-1], True
                continue
            rest = np.flatnonzero(free)
            loose = ends[rest].reshape(-1, 2)
            a, b = out[0].start, end
            gap = float(min(np.hypot(*(loose - a).T).min(), np.hypot(*(loose - b).T).min()))
            names = ", ".join(pieces[k][0] for k in rest[:6]) + (" ..." if rest.size > 6 else "")
            raise InputError("entity", names,
                             f"entities joined end to end: these do not continue the chain of "
                             f"{len(used)} from ({a[0]:.9g}, {a[1]:.9g}) to ({b[0]:.9g}, {b[1]:.9g}) "
                             f"(nearest gap {gap:.3g} > tolerance {tolerance:.3g} drawing units)", source)
        # first in drawing order; its start before its end
        k = min(near, key=lambda j: (j // 2, j % 2))
        piece, at_end = k // 2, k % 2 == 1
        segs = pieces[piece][1]
        out.extend(_reverse(segs) if at_end else segs)
        used.append(pieces[piece][0])
        free[piece] = False
    return _reverse(out) if turned else out


def _transform(seg, scale, offset):
    """A segment mapped by ``scale * p + offset`` (scale > 0)."""
    if isinstance(seg, Line):
        return Line(seg.start * scale + offset, seg.end * scale + offset)
    if isinstance(seg, Bezier):
        return Bezier(seg.points * scale + offset)
    c = np.asarray(seg.center) * scale + offset
    if isinstance(seg, Arc):
        return Arc(c, seg.radius * scale, seg.start_deg, seg.sweep_deg)
    return EllipticalArc(c, tuple(np.asarray(seg.axes) * scale), seg.start_deg, seg.sweep_deg, seg.rotation_deg)


def _drawing_scale(doc, units, source):
    from ezdxf import units as ezunits

    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code == 0:
        return 1.0
    try:
        return float(ezunits.conversion_factor(code, UNITS[units]))
    except (KeyError, ValueError, TypeError):
        raise InputError("$INSUNITS", code, "a length unit ezdxf knows (or set 'scale' in the path file)",
                         source) from None


def path_from_dxf(filename, *, layer=None, scale=None, offset=(0.0, 0.0), reverse=False, units="ft",
                  tolerance=None, closed=None, **common):
    """The exact path of a DXF drawing's lines, arcs and polylines.

    Parameters
    ----------
    filename : str or os.PathLike
        A DXF file (at most 5 MB).
    layer : str or None
        Use only entities on this layer (default: all of model space).
    scale : float or None
        Path length units per drawing unit, > 0.  Default: from ``$INSUNITS``
        to ``units`` (1 if the drawing is unitless).
    offset : (float, float)
        Added after scaling, path length units.
    reverse : bool
        Trace the chained path the other way.
    units : {'ft', 'm', 'in', 'mm', 'cm'}
        The path's length unit, for the ``$INSUNITS`` conversion (ft in the
        thesis; match the design file).
    tolerance : float or None
        Largest gap joined, drawing units; default ``1e-6`` times the drawing's
        extent.
    closed : bool or None
        As for :class:`~robopt.paths.composite.CompositePath`.

    Returns
    -------
    CompositePath (or a Circle/EllipticalArc for a single full circle or ellipse)
    """
    name = os.fspath(filename)
    if layer is not None:
        layer = as_str(layer, "layer", source=name, max_len=255)
    reverse = as_bool(reverse, "reverse", source=name)
    units = choice(units, "units", UNITS, name)
    offset = np.array(as_vector(offset, "offset", source=name))
    doc = read_dxf(name)
    factor = _drawing_scale(doc, units, name) if scale is None else as_float(scale, "scale", positive=True, source=name)
    pieces = _pieces(doc, layer, name)
    with np.errstate(over="ignore", invalid="ignore"):
        pts = np.vstack([s.sample(5) for _, segs in pieces for s in segs])
        extent = float(np.max(np.ptp(pts, axis=0)))
    if not (math.isfinite(extent) and extent > 0.0):
        raise InputError("file", name, "a drawing of finite positive size", name)
    tol = DEFAULT_TOLERANCE * extent if tolerance is None else as_float(tolerance, "tolerance", positive=True, source=name)
    segs = chain(pieces, tol, source=name)
    if reverse:
        segs = _reverse(segs)
    segs = [_transform(s, factor, offset) for s in segs]
    try:
        return CompositePath(segs, closed=closed, tolerance=tol * factor, **common)
    except InputError as exc:
        raise InputError(exc.field, exc.value, exc.allowed, name) from None
