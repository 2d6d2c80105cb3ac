"""A suite of desired paths with MANY corners for the synthesis (issue #12,
corners12): stars, regular polygons, a zig-zag, a cross outline, a square wave
and paths drawn in an SVG editor that mix arcs, Béziers and lines with several
sharp joins; sizes and places varied across the workspace of the thesis's fig. 19
arm (links 1.5, 1.17, 0.833 ft, reach 3.503 ft from J1), some clockwise.

``CORNERS`` lists (name, path, arm), paths in ft; ``FAST_CORNERS`` names the
subset run in the test suite (tests/test_synthesis_corners.py);
``bench/bench_synthesis_suite.py --corners`` runs them all through the CLI.
"""

from __future__ import annotations

import numpy as np

from robopt.model import thesis_arm
from robopt.paths import Polyline, path_from_svg

from .synthesis_heldout2 import star_points


def concave_star(center, outer, inner, points=5, start_deg=90.0):
    """The 2 ``points`` vertices of a concave star (outer and inner radius, ft) in
    drawing order, anticlockwise from ``start_deg``."""
    cx, cy = center
    out = []
    for k in range(2 * points):
        r = outer if k % 2 == 0 else inner
        a = np.radians(start_deg) + k * np.pi / points
        out.append((cx + r * np.cos(a), cy + r * np.sin(a)))
    return out


def regular_polygon(center, radius, sides, start_deg=0.0, clockwise=False):
    """Vertices of a regular polygon (ft) in drawing order."""
    cx, cy = center
    step = -2 * np.pi / sides if clockwise else 2 * np.pi / sides
    a = np.radians(start_deg) + step * np.arange(sides)
    return [(cx + radius * np.cos(v), cy + radius * np.sin(v)) for v in a]


def zig_zag(start, teeth, pitch, height):
    """An open zig-zag of ``teeth`` teeth (ft): 2 teeth + 1 vertices, up and down."""
    x0, y0 = start
    return [(x0 + k * pitch / 2, y0 + (height if k % 2 else 0.0)) for k in range(2 * teeth + 1)]


def cross_outline(center, half_length, half_width, rotation_deg=0.0):
    """The 12 corners of a plus-sign outline (ft), anticlockwise."""
    L, w = half_length, half_width
    quarter = [(L, -w), (L, w), (w, w), (w, L)]
    pts = []
    for k in range(4):
        c, s = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
        pts += [(c * x - s * y, s * x + c * y) for x, y in quarter[:3]]
    a = np.radians(rotation_deg)
    cx, cy = center
    return [(cx + np.cos(a) * x - np.sin(a) * y, cy + np.sin(a) * x + np.cos(a) * y) for x, y in pts]


def square_wave(start, periods, pitch, height):
    """An open square wave (ft): ``periods`` periods, up first."""
    x, y = start
    pts = [(x, y)]
    for _ in range(periods):
        pts += [(x, y + height), (x + pitch / 2, y + height), (x + pitch / 2, y), (x + pitch, y)]
        x += pitch
    return pts


#: a D-shaped slot drawn in an SVG editor (user units, y down): lines, a half
#: circle and a quadratic Bézier, six sharp joins, closed
SVG_SLOT = "M 0 0 L 60 0 A 20 20 0 0 1 60 40 L 45 40 L 45 55 L 15 55 L 15 40 Q 5 40 0 20 Z"
#: an open bracket: lines and two quarter arcs, corners between them
SVG_BRACKET = "M 0 0 L 40 0 A 20 20 0 0 1 60 20 L 60 60 L 90 60 L 90 90 L 60 90 A 30 30 0 0 0 30 120 L 0 120"
#: a keyhole (clockwise on screen): a circle's arc, straight sides, a flat bottom
SVG_KEYHOLE = "M 40 0 A 25 25 0 1 0 60 40 L 75 100 L 25 100 L 40 40 Z"


def _suite():
    fig19 = thesis_arm()
    star10 = [(2.3 + (0.45 if k % 2 == 0 else 0.2) * np.cos(k * np.pi / 5 + np.pi / 2),
               0.1 + (0.45 if k % 2 == 0 else 0.2) * np.sin(k * np.pi / 5 + np.pi / 2)) for k in range(10)]
    return [
        ("10-vertex concave star", Polyline(star10, closed=True), fig19),
        ("star polygon {7/3} clockwise",
         Polyline(star_points((1.9, 0.7), 0.4, points=7, step=3)[::-1], closed=True), fig19),
        ("star polygon {5/2} small", Polyline(star_points((2.8, -0.6), 0.25, points=5, step=2,
                                                          start_deg=-90.0), closed=True), fig19),
        ("octagon", Polyline(regular_polygon((2.0, -0.6), 0.4, 8, start_deg=22.5), closed=True), fig19),
        ("dodecagon clockwise", Polyline(regular_polygon((2.4, 0.5), 0.5, 12, clockwise=True),
                                         closed=True), fig19),
        ("zig-zag 10 teeth (open)", Polyline(zig_zag((1.5, -0.9), 10, 0.14, 0.25)), fig19),
        ("cross outline (12 corners)", Polyline(cross_outline((2.2, 0.1), 0.45, 0.15, 20.0), closed=True),
         fig19),
        ("square wave 3 periods", Polyline(square_wave((1.6, 0.9), 3, 0.35, 0.3)), fig19),
        ("concave star 6 points clockwise", Polyline(concave_star((1.6, -0.2), 0.35, 0.18, 6)[::-1],
                                                      closed=True), fig19),
        ("SVG slot (lines, arc, Bezier)", path_from_svg(SVG_SLOT, scale=0.012, offset=(1.8, -0.2)), fig19),
        ("SVG bracket (open, arcs and lines)", path_from_svg(SVG_BRACKET, scale=0.008, offset=(2.0, 0.5)),
         fig19),
        ("SVG keyhole", path_from_svg(SVG_KEYHOLE, scale=0.008, offset=(2.3, 0.4)), fig19),
    ]


CORNERS = _suite()
FAST_CORNERS = ("10-vertex concave star", "SVG bracket (open, arcs and lines)")
