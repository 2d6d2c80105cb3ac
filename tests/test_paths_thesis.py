"""Equal-arc-length desired points against the thesis prints (Bhatt 1984).

The thesis divides each desired curve into equal arc-length segments (§4.2.1
steps i-iii) and prints the points: table 5 (the ellipse, 20 segments, 4
decimals) and figs. 20-22 (10 segments, 6 decimals).  Our points are exact
to about 1e-14 (see test_paths_arclength.py), so any difference beyond half
a unit of the last printed digit is the thesis's own numerical error, which
the tolerances below measure and state.
"""

import numpy as np
import pytest

from reference import EXAMPLES, THESIS

from robopt.paths import load_path, resample_equal_arc

FIGS = THESIS["figs20_22_paths"]["curves"]


def test_table5_ellipse_desired_points():
    # Thesis table 5, columns XPU, YPU (desired), printed to 4 decimals.
    # Half a unit is 5e-5, but the thesis prints YPU = 0.2370 in row 1 and
    # -0.2371 in row 19 for the same |y| = 0.2370511 (exact), so its own values
    # are off by about 1e-6 there; measured max |difference| 5.11e-5.
    # Tolerance: 5e-5 + 2e-6.
    rows = np.array(THESIS["table5_structural_errors"]["rows"])
    desired = rows[:, [1, 3]]
    points, u = resample_equal_arc(load_path(EXAMPLES / "paths" / "ellipse.toml"), 20)
    assert points.shape == (21, 2) and u.shape == (21,)
    np.testing.assert_allclose(points, desired, rtol=0, atol=5.2e-5)


def test_fig20_half_circle_desired_points():
    # Thesis fig. 20, printed to 6 decimals (half a unit 5e-7).  The thesis's
    # own error reaches 2e-6 (its last point is printed (1.7, 0.000002); the
    # exact end is (1.7, 0)), measured max |difference| 2.0e-6.  Tolerance 2.5e-6.
    desired = np.array(FIGS["fig20_half_circle"]["desired"])
    points, _ = resample_equal_arc(load_path(EXAMPLES / "paths" / "half-circle.toml"), 10)
    np.testing.assert_allclose(points, desired, rtol=0, atol=2.5e-6)


def test_fig22_elliptical_arc_desired_points():
    # Thesis fig. 22, printed to 6 decimals.  The thesis's inverse
    # interpolation used 20 data pairs (§6.6) and is visibly less accurate on
    # this strongly varying speed: measured max |difference| 3.45e-5 (point 1),
    # the others below 1.1e-5.  Tolerance 4e-5.
    desired = np.array(FIGS["fig22_elliptical_arc"]["desired"])
    points, _ = resample_equal_arc(load_path(EXAMPLES / "paths" / "elliptical-arc.toml"), 10)
    np.testing.assert_allclose(points, desired, rtol=0, atol=4e-5)
    np.testing.assert_allclose(points[2:], desired[2:], rtol=0, atol=1.1e-5)


def test_fig21_line_desired_points():
    # Thesis fig. 21: the exact equal-arc points of the line (3.5,0)->(1.5,0)
    # are x = 3.5 - 0.2 k.  The thesis prints 3.304011, 3.101267, 2.899644, ...:
    # its own error is up to 4.011e-3 (point 1), decaying along the line
    # (below 3.6e-4 from point 3 on, below 2.5e-5 from point 7 on).  We check
    # against the exact values tightly and against the prints with those
    # measured bounds.
    desired = np.array(FIGS["fig21_horizontal_line"]["desired"])
    points, _ = resample_equal_arc(load_path(EXAMPLES / "paths" / "line.toml"), 10)
    exact = np.column_stack((3.5 - 0.2 * np.arange(11), np.zeros(11)))
    np.testing.assert_allclose(points, exact, rtol=0, atol=1e-12)
    err = np.abs(points - desired).max(axis=1)
    assert err[1] == pytest.approx(4.011e-3, abs=1e-6)
    assert err[3:].max() < 3.6e-4 and err[7:].max() < 2.5e-5
