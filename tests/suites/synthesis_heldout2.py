"""A THIRD, held-out suite of desired paths for the synthesis (issue #12, synth12c).

The generalisation guard: written and committed BEFORE any tuning of the
synthesis in the session that fixes the two held-out failures and the speed
(the tuning uses only tests/suites/synthesis_paths.py and
tests/suites/synthesis_heldout.py).  None of these paths is in either of those
suites; a failure here is fixed in the mechanism, and the path stays as written.

Paths in ft, arms in ft-slug-s.  ``HELD_OUT2`` lists (name, path, arm): the arm
carries the web speed (ft/s along +y) for paths drawn on the moving fabric
(frame = "web").  The fig. 19 arm (links 1.5, 1.17, 0.833 ft, reach 3.503 ft;
it folds to J1, so the inner reach is 0) and the fig. 19 arm scaled x1.25
(reach 4.38 ft).  ``FAST_HELD_OUT2`` names the subset run in the test suite;
``bench/bench_synthesis_suite.py --third`` runs them all.
"""

from __future__ import annotations

import numpy as np

from robopt.model import thesis_arm
from robopt.paths import Arc, Circle, Ellipse, ExpressionPath, Polyline, path_from_svg

from .synthesis_heldout import scaled_arm

#: a quadratic Bézier bump drawn in an SVG editor (user units, y down)
SVG_QUADRATIC = "M 0 0 Q 50 -90 100 0"
#: a heart (user units, y down), closed
SVG_HEART = ("M 50 30 C 50 0 0 0 0 30 C 0 60 50 80 50 100 C 50 80 100 60 100 30 "
             "C 100 0 50 0 50 30 Z")


def star_points(center, radius, points=5, step=2, start_deg=90.0):
    """Vertices of the star polygon {points/step} (ft), in drawing order."""
    cx, cy = center
    k = np.arange(points) * step % points
    a = np.radians(start_deg) + 2 * np.pi * k / points
    return [(cx + radius * np.cos(v), cy + radius * np.sin(v)) for v in a]


def _suite():
    fig19 = thesis_arm()
    big = scaled_arm(1.25)
    tau = 2 * np.pi
    return [
        # hypotrochoid R = 3, r = 1, d = 0.5, scaled 0.15 ft: three lobes, no loops
        ("hypotrochoid 3 lobes", ExpressionPath("2.2 + 0.15*(2*cos(u) + 0.5*cos(2*u))",
                                                "0.15*(2*sin(u) - 0.5*sin(2*u))",
                                                u_range=(0.0, tau)), fig19),
        # a heart drawn in an SVG editor: four cubic Beziers, two corners (top dip, bottom tip)
        ("heart (SVG Beziers, two corners)", path_from_svg(SVG_HEART, scale=0.007, offset=(1.9, -0.4)),
         fig19),
        ("star polygon {5/2}", Polyline(star_points((2.2, 0.0), 0.4), closed=True), fig19),
        ("small circle near J1", Circle(center=(0.7, 0.45), radius=0.15, start_deg=200.0), fig19),
        ("long thin ellipse", Ellipse(center=(2.1, 0.2), axes=(0.9, 0.08), rotation_deg=10.0), fig19),
        ("L-shaped polyline", Polyline([(2.7, -0.7), (2.7, 0.4), (1.9, 0.4)]), fig19),
        ("arc of 300 deg", Arc(center=(2.1, 0.1), radius=0.5, start_deg=-60.0, sweep_deg=300.0), fig19),
        ("quadratic Bezier (SVG)", path_from_svg(SVG_QUADRATIC, scale=0.01, offset=(1.8, -0.3)), fig19),
        # rose r = cos 2u for u in [-pi/4, 3pi/4]: two petals through the centre
        ("rose petal pair", ExpressionPath("2.2 + 0.5*cos(2*u)*cos(u)", "0.5*cos(2*u)*sin(u)",
                                           u_range=(-np.pi / 4, 3 * np.pi / 4)), fig19),
        ("ellipse on the web 1 ft/s", Ellipse(center=(2.4, -0.5), axes=(0.35, 0.25), rotation_deg=-30.0,
                                              frame="web"), fig19.with_(web_speed=1.0)),
        ("scaled arm x1.25: arc of 300 deg clockwise",
         Arc(center=(2.6, 0.3), radius=0.6, start_deg=120.0, sweep_deg=-300.0), big),
        ("scaled arm x1.25: tilted thin ellipse",
         Ellipse(center=(2.8, -0.4), axes=(0.7, 0.15), rotation_deg=-40.0), big),
    ]


HELD_OUT2 = _suite()
FAST_HELD_OUT2 = ("hypotrochoid 3 lobes", "L-shaped polyline", "scaled arm x1.25: tilted thin ellipse")
