"""A FOURTH set of desired paths for the synthesis (issue #12, synth12c): a probe
written after the third suite (tests/suites/synthesis_heldout2.py) had been run
and recorded, to look for weaknesses of the mechanisms on kinds of paths and
arms none of the three suites has (many corners, corners on the web, two laps,
a four-link arm, torque bounds of the design).  Unlike the held-out suites it
may be used for development; the third suite stays the guard.

Paths in ft, arms in ft-slug-s; ``PROBE`` lists (name, path, arm).
"""

from __future__ import annotations

import numpy as np

from robopt.model import Arm, Link, thesis_arm
from robopt.paths import Ellipse, ExpressionPath, Line, Polyline, SplinePath

from .synthesis_heldout2 import star_points


def four_link_arm() -> Arm:
    """A four-link arm (0.9, 0.8, 0.6, 0.4 ft; reach 2.7 ft), light links."""
    spec = ((0.9, 0.25, 0.05, 0.45), (0.8, 0.2, 0.04, 0.4), (0.6, 0.12, 0.02, 0.3),
            (0.4, 0.08, 0.01, 0.2))
    return Arm(links=tuple(Link(length=L, mass=m, inertia=i, cg=c) for L, m, i, c in spec),
               units="ft-slug-s", name="four links")


def bounded_fig19(tmax=(60.0, 30.0, 10.0)) -> Arm:
    """The fig. 19 arm with |torque| bounds per motor (lb ft) in the design."""
    base = thesis_arm()
    links = tuple(Link(length=lk.length, mass=lk.mass, inertia=lk.inertia, cg=lk.cg, torque_max=t)
                  for lk, t in zip(base.links, tmax))
    return base.with_(links=links, name="fig. 19 with torque bounds")


def _probe():
    fig19 = thesis_arm()
    tau = 2 * np.pi
    hexagon = [(2.2 + 0.45 * np.cos(a), 0.1 + 0.45 * np.sin(a)) for a in np.radians(np.arange(0, 360, 60))]
    return [
        ("regular hexagon", Polyline(hexagon, closed=True), fig19),
        ("square on the web 0.5 ft/s", Polyline([(2.2, -0.9), (2.7, -0.9), (2.7, -0.4), (2.2, -0.4)],
                                                closed=True, frame="web"), fig19.with_(web_speed=0.5)),
        ("lissajous 2:3", ExpressionPath("2.2 + 0.4*sin(2*u)", "0.1 + 0.4*sin(3*u)", u_range=(0.0, tau)),
         fig19),
        ("sine wave across", ExpressionPath("1.7 + 1.0*u", "0.2*sin(3*pi*u)", u_range=(0.0, 1.0)), fig19),
        ("circle twice round", ExpressionPath("2.3 + 0.3*cos(u)", "0.3*sin(u)", u_range=(0.0, 2 * tau)),
         fig19),
        ("archimedean spiral two turns", ExpressionPath("2.2 + 0.08*u*cos(u)", "0.08*u*sin(u)",
                                                        u_range=(0.5, 2 * tau)), fig19),
        ("thin ellipse rotated 70 deg", Ellipse(center=(2.0, 0.3), axes=(0.6, 0.15), rotation_deg=70.0),
         fig19),
        ("long line across the reach", Line((3.3, -0.6), (0.9, 1.6)), fig19),
        ("tight S spline", SplinePath([(2.0, -0.6), (2.6, -0.4), (2.0, -0.1), (2.6, 0.2), (2.0, 0.4)]),
         fig19),
        ("star {7/3}", Polyline(star_points((2.3, 0.0), 0.35, points=7, step=3), closed=True), fig19),
        ("four-link arm: ellipse", Ellipse(center=(1.8, 0.4), axes=(0.4, 0.25), rotation_deg=15.0),
         four_link_arm()),
        ("four-link arm: triangle", Polyline([(1.5, -0.3), (2.1, -0.2), (1.8, 0.4)], closed=True),
         four_link_arm()),
        ("torque bounds: ellipse", Ellipse(center=(2.3, 0.2), axes=(0.4, 0.3)), bounded_fig19()),
    ]


PROBE = _probe()
