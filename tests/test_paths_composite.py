"""CompositePath: exact piecewise paths checked against closed forms.

Reference values: curvature 1/r of a circle and 0 of a line; perimeter of a
rounded rectangle 2(w + h) - 8r + 2 pi r; the parabola y = x^2 on [0, 1]
(a quadratic Bézier) has length (2 sqrt 5 + asinh 2) / 4; an ellipse's
curvature at the ends of its axes is a/b^2 and b/a^2.  Derivatives are
checked against central differences whose error bound is stated.
"""

import math
import tomllib

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.paths import (Arc, ArcLengthTable, Bezier, Circle, CompositePath, EllipticalArc, Line,
                          dumps_path, load_path, path_from_dict, save_path)


def rounded_rectangle(center=(2.5, 0.0), w=1.0, h=1.2, r=0.15, start_mid=True):
    """Counter-clockwise rounded rectangle; starts mid right side if ``start_mid``."""
    cx, cy = center
    a, b = w / 2, h / 2
    segs = [
        Line((cx + a, cy), (cx + a, cy + b - r)),
        Arc((cx + a - r, cy + b - r), r, 0, 90),
        Line((cx + a - r, cy + b), (cx - a + r, cy + b)),
        Arc((cx - a + r, cy + b - r), r, 90, 90),
        Line((cx - a, cy + b - r), (cx - a, cy - b + r)),
        Arc((cx - a + r, cy - b + r), r, 180, 90),
        Line((cx - a + r, cy - b), (cx + a - r, cy - b)),
        Arc((cx + a - r, cy - b + r), r, 270, 90),
        Line((cx + a, cy - b + r), (cx + a, cy)),
    ]
    if not start_mid:
        segs = [Line((cx + a, cy - b + r), (cx + a, cy + b - r))] + segs[1:-1]
    return CompositePath(segs)


def curvature(path, u, side="right"):
    d1, d2 = path.derivative(u, 1, side=side), path.derivative(u, 2, side=side)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3


def test_rounded_rectangle_curvature_is_exact_and_jumps_at_the_eight_joins():
    r = 0.15
    path = rounded_rectangle(r=r)
    assert path.closed
    joins = path.breakpoints
    assert joins.shape == (8,)
    # inside each segment: 1/r on the arcs, 0 on the lines, to rounding
    for k, seg in enumerate(path.segments):
        u = np.linspace(path.joins[k], path.joins[k + 1], 101)[1:-1]
        expect = 1 / r if isinstance(seg, Arc) else 0.0
        np.testing.assert_allclose(curvature(path, u), expect, rtol=1e-12, atol=1e-12)
    # at every join the two one-sided curvatures are those of the two segments
    left, right = curvature(path, joins, "left"), curvature(path, joins, "right")
    arc_side = np.array([isinstance(path.segments[k], Arc) for k in range(9)])
    np.testing.assert_allclose(left, np.where(arc_side[:-1], 1 / r, 0.0), atol=1e-12)
    np.testing.assert_allclose(right, np.where(arc_side[1:], 1 / r, 0.0), atol=1e-12)
    assert np.all(np.abs(left - right) == pytest.approx(1 / r, rel=1e-12))
    # tangents are continuous there (a smooth seam), p is continuous
    np.testing.assert_allclose(path.derivative(joins, 1, side="left"), path.derivative(joins, 1), atol=1e-12)
    np.testing.assert_allclose(path.point(joins - 1e-13), path.point(joins), atol=1e-11)


def test_rounded_rectangle_length_and_equal_speed_parameter():
    w, h, r = 1.0, 1.2, 0.15
    exact = 2 * (w + h) - 8 * r + 2 * math.pi * r
    path = rounded_rectangle(w=w, h=h, r=r)
    assert path.total == pytest.approx(exact, rel=1e-15)
    assert ArcLengthTable(path).total == pytest.approx(exact, rel=1e-13)
    # lines and circular arcs only: |dp/du| is the total length everywhere
    u = np.linspace(0, 1, 2001)
    np.testing.assert_allclose(np.hypot(*path.derivative(u, 1).T), exact, rtol=1e-12)
    np.testing.assert_allclose(path.point([1.0]), path.point([0.0]), atol=0)


def test_start_at_a_corner_reports_the_interior_joins_only():
    path = rounded_rectangle(start_mid=False)
    assert len(path.segments) == 8 and path.closed
    assert path.breakpoints.shape == (7,)  # the eighth join is u = 0 = 1


def test_table_maps_the_joins_to_their_exact_parameters():
    path = rounded_rectangle()
    table = ArcLengthTable(path)
    np.testing.assert_allclose(table.breakpoints_s, path.joins[1:-1] * path.total, rtol=1e-13)
    np.testing.assert_array_equal(table.u_of_s(table.breakpoints_s), path.breakpoints)
    k_left = table.curvature_at_s(table.breakpoints_s, side="left")
    k_right = table.curvature_at_s(table.breakpoints_s)
    assert set(np.round(np.abs(k_left - k_right), 9)) == {round(1 / 0.15, 9)}


def test_elliptical_arc_length_closed_form_against_quadrature():
    # EllipticalArc.length (incomplete elliptic integral) vs Gauss-Legendre (ArcLengthTable)
    for axes, start, sweep, rot in [((2.0, 1.0), 10.0, 250.0, 30.0), ((0.5, 1.5), -40.0, -300.0, 0.0),
                                    ((1.0, 1.0), 0.0, 90.0, 0.0), ((3.0, 0.2), 170.0, 360.0, 80.0)]:
        arc = EllipticalArc((0.3, -0.2), axes, start, sweep, rot)
        assert arc.length == pytest.approx(ArcLengthTable(arc, samples=4001).total, rel=1e-12)
    assert EllipticalArc((0, 0), (1, 1), 0, 90).length == pytest.approx(math.pi / 2, rel=1e-15)


def test_parabola_bezier_length_closed_form():
    # y = x^2, x in [0, 1] as a quadratic Bézier: control points (0,0), (1/2, 0), (1, 1)
    para = Bezier([[0, 0], [0.5, 0], [1, 1]])
    exact = (2 * math.sqrt(5) + math.asinh(2)) / 4
    comp = CompositePath([para, Line((1, 1), (0, 1))])
    assert comp.lengths[0] == pytest.approx(exact, rel=1e-13)
    assert ArcLengthTable(comp).total == pytest.approx(exact + 1, rel=1e-13)
    u = np.linspace(0, 1, 11)
    x = para.point(u)[:, 0]
    np.testing.assert_allclose(para.point(u)[:, 1], x**2, atol=1e-15)
    # curvature of y = x^2: 2 / (1 + 4 x^2)^1.5
    np.testing.assert_allclose(curvature(para, u), 2 / (1 + 4 * x**2) ** 1.5, rtol=1e-12)


def test_bezier_derivatives_match_the_power_form():
    rng = np.random.default_rng(7)
    for n in (3, 4):
        ctrl = rng.normal(size=(n, 2))
        bez = Bezier(ctrl)
        k = n - 1
        # power-basis coefficients from the Bernstein form
        t = np.polynomial.Polynomial([0, 1])
        poly = [sum(math.comb(k, j) * (1 - t) ** (k - j) * t**j * ctrl[j, c] for j in range(n)) for c in (0, 1)]
        u = np.linspace(0, 1, 17)
        for order in (0, 1, 2):
            want = np.column_stack([(p.deriv(order) if order else p)(u) for p in poly])
            got = bez.point(u) if order == 0 else bez.derivative(u, order)
            np.testing.assert_allclose(got, want, atol=1e-12)


def mixed_path():
    """Line, elliptical arc (rotated), cubic and quadratic Béziers, circular arc: tangent-continuous or not."""
    e = EllipticalArc((1.0, 0.5), (0.8, 0.4), -90.0, 120.0, 20.0)
    p0 = e.start
    segs = [Line(p0 + np.array([-1.0, -0.3]), p0), e]
    q = e.end
    c = Bezier([q, q + [0.2, 0.5], q + [0.9, 0.6], q + [1.2, 0.1]])
    segs.append(c)
    r = c.end
    b = Bezier([r, r + [0.3, -0.4], r + [0.1, -0.9]])
    segs.append(b)
    s = b.end
    segs.append(Arc(s + np.array([-0.5, 0.0]), 0.5, 0.0, -135.0))
    return CompositePath(segs)


def test_derivatives_against_central_differences():
    path = mixed_path()
    h = 1e-5
    # sample inside segments, at least 10 h from any join: the O(h^2) truncation error of the
    # central difference is below h^2 max|p'''| / 6 (first) and h^2 max|p''''| / 12 (second)
    u = np.linspace(0.002, 0.998, 400)
    u = u[np.min(np.abs(u[:, None] - path.joins[None, :]), axis=1) > 20 * h]
    d1 = (path.point(u + h) - path.point(u - h)) / (2 * h)
    h2 = 10 * h  # second difference: rounding error ~ eps |p| / h2^2 ~ 1e-8
    d2 = (path.point(u + h2) - 2 * path.point(u) + path.point(u - h2)) / h2**2
    scale1 = np.abs(path.derivative(u, 1)).max()
    scale2 = np.abs(path.derivative(u, 2)).max()
    np.testing.assert_allclose(path.derivative(u, 1), d1, atol=1e-7 * scale1)
    np.testing.assert_allclose(path.derivative(u, 2), d2, atol=1e-6 * scale2)


def test_ellipse_vertex_curvature_inside_a_composite():
    a, b = 0.9, 0.3
    e = EllipticalArc((0, 0), (a, b), 0.0, 180.0)
    path = CompositePath([Line((a, -1.0), (a, 0.0)), e, Line((-a, 0.0), (-a, -1.0))])
    u_major = path.joins[1] + 1e-15  # start of the arc: end of the major axis
    u_minor = 0.5 * (path.joins[1] + path.joins[2])  # parametric angle 90°: end of the minor axis
    assert curvature(path, np.array([u_major]))[0] == pytest.approx(a / b**2, rel=1e-9)
    assert curvature(path, np.array([u_minor]))[0] == pytest.approx(b / a**2, rel=1e-12)


@pytest.mark.parametrize("make", [rounded_rectangle, mixed_path])
def test_round_trip_through_a_path_file(make, tmp_path):
    path = make()
    save_path(path, tmp_path / "p.toml")
    back = load_path(tmp_path / "p.toml")
    assert isinstance(back, CompositePath)
    assert back.to_dict() == path.to_dict()
    u = np.linspace(0, 1, 1001)
    np.testing.assert_array_equal(back.point(u), path.point(u))
    np.testing.assert_array_equal(back.derivative(u, 2), path.derivative(u, 2))
    np.testing.assert_array_equal(back.breakpoints, path.breakpoints)
    assert back.closed == path.closed
    # frame and name are kept
    web = CompositePath(path.segments, frame="web", name="seam")
    again = path_from_dict(tomllib.loads(dumps_path(web)))
    assert (again.frame, again.name) == ("web", "seam")


def test_reversed_traces_the_same_points_backwards():
    path = mixed_path()
    back = path.reversed()
    u = np.linspace(0, 1, 501)
    np.testing.assert_allclose(back.point(1 - u), path.point(u), atol=1e-12)
    np.testing.assert_allclose(back.derivative(1 - u, 1), -path.derivative(u, 1), atol=1e-9)
    np.testing.assert_allclose(back.breakpoints, 1 - path.breakpoints[::-1], atol=1e-15)


def test_a_single_circle_segment_is_closed():
    path = CompositePath([Circle((2.5, 0.0), 0.5)])
    assert path.closed and path.breakpoints.size == 0
    np.testing.assert_allclose(curvature(path, np.linspace(0, 1, 9)), 2.0, rtol=1e-12)


@pytest.mark.parametrize("segments, field, needle", [
    ([Line((0, 0), (1, 0)), Line((1, 0.1), (2, 0))], "segments[1]", "gap"),
    ([], "segments", "1 to"),
    ("line", "segments", "a list"),
    ([Line((0, 0), (1, 0)), "arc"], "segments[1]", "Line, Arc"),
])
def test_bad_segments(segments, field, needle):
    with pytest.raises(InputError, match=needle) as info:
        CompositePath(segments)
    assert info.value.field == field


def test_closed_must_be_true_to_the_geometry():
    segs = [Line((0, 0), (1, 0)), Line((1, 0), (1, 1))]
    with pytest.raises(InputError, match="ends where it starts"):
        CompositePath(segs, closed=True)
    square = segs + [Line((1, 1), (0, 1)), Line((0, 1), (0, 0))]
    assert CompositePath(square).closed and not CompositePath(square, closed=False).closed


def test_bezier_with_a_control_point_on_its_end_is_accepted_a_point_refused():
    # a retracted handle (P1 = P0) used to be refused; now the curve is accepted and its
    # tangent at the start is the limit towards P2 (dp/du = 6 t (P2 - P0) + O(t^2))
    b = Bezier([[0, 0], [0, 0], [1, 1], [2, 0]])
    np.testing.assert_allclose(ArcLengthTable(b).tangent_at_s([0.0]), [[2 ** -0.5, 2 ** -0.5]], atol=1e-15)
    with pytest.raises(InputError, match="not all the same point .this Bézier has zero length"):
        Bezier([[1, 2], [1, 2], [1, 2], [1, 2]])
    with pytest.raises(InputError, match="3 .quadratic. or 4"):
        Bezier([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]])


@pytest.mark.parametrize("text, field", [
    ('type = "composite"\nsegments = []\n', "segments"),
    ('type = "composite"\nsegments = [{ type = "spline", points = [[0, 0], [1, 1]] }]\n', "segments[0].type"),
    ('type = "composite"\nsegments = [{ type = "line", start = [0, 0] }]\n', "segments[0].end"),
    ('type = "composite"\nsegments = [{ type = "line", start = [0, 0], end = [1, 0], frame = "web" }]\n',
     "segments[0].frame"),
    ('type = "composite"\nsegments = [{ type = "arc", center = [0, 0], radius = -1, start_deg = 0, '
     'sweep_deg = 90 }]\n', "segments[0].radius"),
    ('type = "composite"\nsegments = [1]\n', "segments[0]"),
])
def test_bad_composite_files_name_the_field(text, field, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(InputError) as info:
        load_path(f)
    assert info.value.field == field and info.value.source == str(f)


def test_composite_evaluation_is_each_segments_own():
    path = mixed_path()
    quad = Bezier([[0, 0], [1, 2], [2, 0]])
    path = CompositePath(list(path.segments) + [Line(path.end, [0, 0]), quad])
    t = np.linspace(0, 1, 33)
    for k, seg in enumerate(path.segments):
        w = path.joins[k + 1] - path.joins[k]
        u = path.joins[k] + t * w
        # points: the right-hand segment at a join is the next one, equal to this one's end to 1e-14
        np.testing.assert_allclose(path.point(u), seg.point(t), atol=1e-14)
        inside = slice(1, None) if k else slice(None)  # the left limit at u = 0 is the first segment
        for order in (1, 2):
            np.testing.assert_allclose((path.derivative(u, order, side="left") * w**order)[inside],
                                       seg.derivative(t, order)[inside], rtol=1e-13, atol=1e-12)
