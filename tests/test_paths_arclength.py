"""Arc length, its inverse and derivatives along arc length, against closed forms
and an independent quadrature (scipy.integrate.quad)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import ellipe

from robopt.errors import InputError
from robopt.paths import (
    Arc, ArcLengthTable, Circle, Ellipse, EllipticalArc, ExpressionPath, Line, Polyline,
    SplinePath, resample_equal_arc,
)

THESIS_ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))  # thesis tables 4-5


def quad_arc(path, u0, u1):
    """Independent arc length by adaptive quadrature of |dp/du|."""
    speed = lambda u: float(np.hypot(*path.derivative(np.array([u]))[0]))
    value, _ = quad(speed, u0, u1, epsabs=1e-14, epsrel=1e-13, limit=200)
    return value


def ellipse_perimeter(a, b):
    """Closed form 4 a E(m), m = 1 - (b/a)^2 (a >= b), scipy's E(m) convention."""
    a, b = max(a, b), min(a, b)
    return 4.0 * a * ellipe(1.0 - (b / a) ** 2)


def test_thesis_ellipse_equal_segments():
    # Thesis §4.2.1: 20 equal arc-length segments of the table 4-5 ellipse.
    points, u = resample_equal_arc(THESIS_ELLIPSE, 20)
    arcs = np.array([quad_arc(THESIS_ELLIPSE, u[i], u[i + 1]) for i in range(20)])
    assert np.ptp(arcs) / arcs.mean() < 1e-9
    np.testing.assert_allclose(points[0], (3.5, 0.0), atol=1e-15)
    np.testing.assert_array_equal(points[-1], points[0])  # closed: last equals first


def test_ellipse_length_closed_form():
    table = ArcLengthTable(THESIS_ELLIPSE)
    assert table.total == pytest.approx(ellipse_perimeter(0.85, 0.7), rel=1e-13)


def test_spline_inverse_alone_is_already_accurate():
    # Without the Newton polish the O(h^4) spline inverse (SPEC §3 step ii)
    # still meets the 1e-9 requirement with 2001 samples.
    table = ArcLengthTable(THESIS_ELLIPSE, refine=False)
    _, u, _ = table.equal_arc(20)
    arcs = np.array([quad_arc(THESIS_ELLIPSE, u[i], u[i + 1]) for i in range(20)])
    assert np.ptp(arcs) / arcs.mean() < 1e-9


@pytest.mark.parametrize("radius, sweep", [(0.9, 180.0), (1.0, 360.0), (2.5, -45.0), (0.1, 1.0)])
def test_arc_length_closed_form(radius, sweep):
    arc = Arc((2.6, 0.0), radius, 30.0, sweep)
    assert ArcLengthTable(arc).total == pytest.approx(radius * math.radians(abs(sweep)), rel=1e-14)
    assert arc.length == pytest.approx(radius * math.radians(abs(sweep)), rel=1e-15)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.05, 5.0), b=st.floats(0.05, 5.0), start=st.floats(-360, 360))
def test_full_ellipse_length_property(a, b, start):
    table = ArcLengthTable(Ellipse((0.3, -1.0), (a, b), start_deg=start))
    assert table.total == pytest.approx(ellipse_perimeter(a, b), rel=1e-11)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.05, 5.0), b=st.floats(0.05, 5.0), sweep=st.floats(5.0, 360.0),
       m=st.integers(1, 40))
def test_equal_arc_property(a, b, sweep, m):
    path = EllipticalArc((0.0, 0.0), (a, b), 10.0, sweep)
    table = ArcLengthTable(path)
    _, u, s = table.equal_arc(m)
    np.testing.assert_allclose(table.s_of_u(u), s, rtol=0, atol=1e-12 * table.total)
    assert np.all(np.diff(u) > 0) and u[0] == 0.0 and u[-1] == 1.0


PATHS = {
    "ellipse": THESIS_ELLIPSE,
    "elliptical_arc": EllipticalArc((1.0, 0.0), (2.5, 1.0), 0.0, 90.0),
    "rotated": EllipticalArc((1.0, 2.0), (2.0, 0.5), 20.0, -200.0, rotation_deg=35.0),
    "expression": ExpressionPath("u + 0.3*sin(3*u)", "u**2 - exp(-u)", (0.0, 2.0)),
    "spline": SplinePath([[0, 0], [1, 0.5], [2, 0.2], [3, 1.0], [3.5, 2.0]]),
    "closed_spline": SplinePath([[0, 0], [1, 0], [1.2, 1], [0, 1.3]], closed=True),
}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_tangent_unit_and_second_derivative(name):
    table = ArcLengthTable(PATHS[name])
    s = np.linspace(0.02, 0.98, 25) * table.total
    t = table.tangent_at_s(s)
    np.testing.assert_allclose(np.hypot(*t.T), 1.0, atol=1e-14)
    # central differences of p(s) with step h: truncation error h^2 |p'''| / 6
    # (|p'''| ~ curvature^2 <= 64 for the rotated ellipse) plus rounding
    # eps |p| / h: below 1e-7 for the first, 1e-5 relative for the second.
    h = 2e-5 * table.total
    p_plus, p0, p_minus = (table.point_at_s(s + d) for d in (h, 0.0, -h))
    np.testing.assert_allclose(t, (p_plus - p_minus) / (2 * h), atol=1e-7)
    second = table.second_at_s(s)
    np.testing.assert_allclose(second, (p_plus - 2 * p0 + p_minus) / h**2, atol=1e-5 * (1 + np.abs(second).max()))
    np.testing.assert_allclose(np.sum(second * t, axis=1), 0.0, atol=1e-12)  # normal to the tangent


def test_circle_curvature():
    table = ArcLengthTable(Circle((0.0, 0.0), 2.0))
    s = np.linspace(0, table.total, 7)
    np.testing.assert_allclose(table.curvature_at_s(s), 0.5, rtol=1e-13)
    np.testing.assert_allclose(np.hypot(*table.second_at_s(s).T), 0.5, rtol=1e-13)
    cw = ArcLengthTable(Arc((0.0, 0.0), 2.0, 0.0, -90.0))
    np.testing.assert_allclose(cw.curvature_at_s(s[:2]), -0.5, rtol=1e-13)


def test_point_at_s_on_a_line():
    table = ArcLengthTable(Line((3.5, 0.0), (1.5, 0.0)))
    np.testing.assert_allclose(table.point_at_s([0.0, 0.5, 2.0]), [[3.5, 0], [3.0, 0], [1.5, 0]], atol=1e-14)
    np.testing.assert_allclose(table.tangent_at_s([1.0]), [[-1.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(table.second_at_s([1.0]), [[0.0, 0.0]], atol=1e-15)


def test_polyline_length_and_corners():
    square = Polyline([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True)
    table = ArcLengthTable(square, samples=7)  # vertices are added to the grid
    assert table.total == pytest.approx(4.0, rel=1e-15)
    points, _ = resample_equal_arc(square, 4)
    np.testing.assert_allclose(points, [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], atol=1e-14)


def test_s_out_of_range_refused():
    table = ArcLengthTable(THESIS_ELLIPSE)
    with pytest.raises(InputError, match="'s'"):
        table.u_of_s([table.total * 1.01])
    table.u_of_s([table.total * (1 + 1e-12)])  # rounding slack is clipped


def test_isolated_stationary_point_accepted_a_pause_refused():
    # x = u^3 has dp/du = 0 at u = 0, an isolated stationary point: accepted (it used to be
    # refused); the curve is the segment [-1, 1] of the x axis, length 2 (closed form)
    table = ArcLengthTable(ExpressionPath("u**3", "0", (-1.0, 1.0)))
    assert table.total == pytest.approx(2.0, rel=1e-14)
    np.testing.assert_array_equal(table.stationary_u, [0.5])
    # x = max(u, 0.5) does not move for u < 0.5: stationary over an interval, refused
    with pytest.raises(InputError, match="vanishes over a whole interval, path parameter u from 0 to 0.5"):
        ArcLengthTable(ExpressionPath("max(u, 0.5)", "0", (0.0, 1.0)))


def test_non_finite_derivative_refused():
    with pytest.raises(InputError, match="derivative"):
        ExpressionPath("sqrt(u)", "u", (0.0, 1.0))


def test_samples_checked():
    with pytest.raises(InputError, match="samples"):
        ArcLengthTable(THESIS_ELLIPSE, samples=2)
    with pytest.raises(InputError, match="segments"):
        resample_equal_arc(THESIS_ELLIPSE, 0)


def test_zero_length_refused():
    with pytest.raises(InputError, match="positive finite length"):
        ArcLengthTable(ExpressionPath("1.0", "2.0"))


def test_non_finite_points_of_a_custom_path_refused():
    class Broken(Line):
        def _point(self, u):
            p = super()._point(u)
            p[u > 0.5] = np.nan
            return p

    with pytest.raises(InputError, match="finite points"):
        ArcLengthTable(Broken((0, 0), (1, 0)))
