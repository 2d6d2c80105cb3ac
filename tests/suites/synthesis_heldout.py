"""A SECOND, held-out suite of desired paths for the synthesis (issue #12).

Written before any tuning of the synthesis on it (the first suite,
tests/suites/synthesis_paths.py, is the one the mechanisms were developed on):
the synthesis's starts and budgets must not be adjusted to these paths one by
one — a failure here is fixed in the mechanism, and the path stays as written.

Paths in ft, arms in ft-slug-s.  ``HELD_OUT`` lists (name, path, arm): the arm
carries the web speed (ft/s along +y) for paths drawn on the moving fabric
(frame = "web").  Most paths use the thesis's fig. 19 arm (links 1.5, 1.17,
0.833 ft, reach 3.503 ft); two use other arms (``scaled_arm``, ``long_forearm_arm``).
``FAST_HELD_OUT`` names the representative subset run in the test suite;
``bench/bench_synthesis_suite.py --held-out`` runs them all.
"""

from __future__ import annotations

from pathlib import Path as _P

import numpy as np

from robopt.model import Arm, Link, thesis_arm
from robopt.paths import Circle, Ellipse, ExpressionPath, Polyline, SplinePath, load_path, path_from_svg

EXAMPLES = _P(__file__).resolve().parents[2] / "examples" / "paths"


def scaled_arm(factor: float = 0.8) -> Arm:
    """The fig. 19 arm with every length (link, cg) scaled by ``factor``, masses
    kept, inertias scaled by factor² (reach 3.503 x factor ft)."""
    base = thesis_arm()
    links = tuple(Link(length=lk.length * factor, mass=lk.mass, inertia=lk.inertia * factor ** 2,
                       cg=lk.cg * factor) for lk in base.links)
    return Arm(links=links, units="ft-slug-s", name=f"fig. 19 scaled x{factor:g}")


def long_forearm_arm() -> Arm:
    """Another three-link arm: a short upper arm, a long forearm, a short tool
    (1.0, 1.5, 0.5 ft; reach 3.0 ft), heavier in the middle."""
    spec = ((1.0, 0.3, 0.05, 0.5), (1.5, 0.6, 0.2, 0.7), (0.5, 0.15, 0.02, 0.3))
    links = tuple(Link(length=L, mass=m, inertia=i, cg=c) for L, m, i, c in spec)
    return Arm(links=links, units="ft-slug-s", name="long forearm")


#: an S-shaped wave drawn in an SVG editor: two cubic Béziers (user units, y down)
SVG_WAVE = "M 0 0 C 30 -45 70 -45 100 0 S 170 45 200 0"


def _suite():
    fig19 = thesis_arm()
    tau = 2 * np.pi
    return [
        ("lissajous 1:2 upright", ExpressionPath("2.3 + 0.35*sin(2*u)", "0.1 + 0.55*sin(u)",
                                                 u_range=(0.0, tau)), fig19),
        ("lissajous 1:3", ExpressionPath("2.3 + 0.5*cos(u)", "0.3*sin(3*u)", u_range=(0.0, tau)), fig19),
        ("lissajous 1:3 phased", ExpressionPath("2.2 + 0.45*sin(u)", "0.2 + 0.35*sin(3*u + 0.5)",
                                                u_range=(0.0, tau)), fig19),
        ("limacon with inner loop", ExpressionPath("2.1 + (0.2 + 0.3*cos(u))*cos(u)",
                                                   "0.1 + (0.2 + 0.3*cos(u))*sin(u)",
                                                   u_range=(0.0, tau)), fig19),
        ("limacon dimpled clockwise", ExpressionPath("2.3 + (0.4 + 0.25*cos(u))*cos(u)",
                                                     "-0.2 - (0.4 + 0.25*cos(u))*sin(u)",
                                                     u_range=(0.0, tau)), fig19),
        ("spiral arc outward", ExpressionPath("2.2 + (0.15 + 0.08*u)*cos(u)", "(0.15 + 0.08*u)*sin(u)",
                                              u_range=(0.0, 2.5 * np.pi)), fig19),
        ("spiral arc inward clockwise", ExpressionPath("2.0 + (0.7 - 0.1*u)*cos(u)",
                                                       "0.3 - (0.7 - 0.1*u)*sin(u)",
                                                       u_range=(0.0, 1.5 * np.pi)), fig19),
        ("triangle (closed polyline)", Polyline([(2.0, -0.5), (3.0, -0.3), (2.4, 0.6)], closed=True), fig19),
        ("square-wave polyline", Polyline([(1.8, -0.4), (1.8, 0.0), (2.2, 0.0), (2.2, -0.4),
                                           (2.6, -0.4), (2.6, 0.0)]), fig19),
        ("S-spline sideways", SplinePath([(1.6, -0.3), (2.0, 0.2), (2.4, -0.1), (2.8, -0.5), (3.1, 0.0)]),
         fig19),
        ("SVG wave (Beziers)", path_from_svg(SVG_WAVE, scale=0.005, offset=(1.9, -0.2)), fig19),
        ("DXF rounded rectangle", load_path(EXAMPLES / "rounded-rectangle-dxf.toml"), fig19),
        ("small ellipse", Ellipse(center=(2.0, 0.5), axes=(0.12, 0.07), rotation_deg=20.0), fig19),
        ("large ellipse near the reach", Ellipse(center=(2.2, 0.0), axes=(1.15, 0.75)), fig19),
        ("large ellipse clockwise", Ellipse(center=(1.9, 0.6), axes=(1.0, 0.6), rotation_deg=-25.0,
                                            sweep_deg=-360.0), fig19),
        ("circle on the web 1 ft/s", Circle(center=(2.3, -0.6), radius=0.4, frame="web"),
         fig19.with_(web_speed=1.0)),
        ("zig-zag on the web 0.5 ft/s", Polyline([(2.9, -0.8), (2.5, -0.5), (2.8, -0.2), (2.4, 0.1)],
                                                 frame="web"), fig19.with_(web_speed=0.5)),
        ("rounded rectangle (SVG) on the web 0.5 ft/s", load_path(EXAMPLES / "rounded-rectangle-web.toml"),
         fig19.with_(web_speed=0.5)),
        ("scaled arm x0.8: ellipse", Ellipse(center=(1.7, 0.3), axes=(0.5, 0.3), rotation_deg=60.0),
         scaled_arm(0.8)),
        ("long-forearm arm: lissajous 1:2", ExpressionPath("1.9 + 0.4*sin(u)", "0.3*sin(2*u)",
                                                            u_range=(0.0, tau)), long_forearm_arm()),
    ]


HELD_OUT = _suite()
FAST_HELD_OUT = ("lissajous 1:3", "triangle (closed polyline)",
                 "SVG wave (Beziers)", "circle on the web 1 ft/s", "scaled arm x0.8: ellipse")
