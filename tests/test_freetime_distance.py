"""freetime.distance_to_path where a seam crosses itself (a figure-eight).

Points *on* the curve are at distance 0 (closed form); near the crossing the nearest
sample can lie on the other branch, so one Newton start measured up to 1.9e-3 ft there.
A point off the curve by d along the normal of a lobe's far side is d away (the other
branch is far there).
"""

import numpy as np

from robopt.freetime import distance_to_path
from robopt.paths import ExpressionPath

EIGHT = ExpressionPath("2.4 + 0.5*cos(u)", "0.4*sin(2*u)", u_range=(0.0, 2 * np.pi))


def test_points_on_a_self_crossing_curve_are_on_it():
    u = np.linspace(0.0, 1.0, 100001)[::37]
    assert distance_to_path(EIGHT, EIGHT.point(u)).max() < 1e-12
    near = np.linspace(0.245, 0.255, 201)  # through the crossing at u = 1/4 (x = 2.4, y = 0)
    assert distance_to_path(EIGHT, EIGHT.point(near)).max() < 1e-12


def test_an_offset_point_is_its_offset_away():
    u = np.array([0.0, 0.5])  # the lobes' far ends (2.9, 0) and (1.9, 0): normal along x
    p = EIGHT.point(u) + np.array([[1e-3, 0.0], [-1e-3, 0.0]])
    assert np.allclose(distance_to_path(EIGHT, p), 1e-3, rtol=1e-9)
