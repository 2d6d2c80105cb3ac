"""SVG path data to the exact CompositePath (issue 10, "exact piecewise paths").

References: SVG 1.1 §8.3 (path commands) and appendix F.6.5-F.6.6 (arcs);
closed forms for lengths and curvatures; the issue's measured spline figures
(curvature 7.56 against the arc's 6.67 1/ft, -0.89 on the straight sides,
three printed digits).
"""

import math

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InputError
from robopt.paths import (Arc, ArcLengthTable, Bezier, CompositePath, EllipticalArc, Line, SplinePath,
                          load_path, parse_svg_path, path_from_dict, path_from_svg)

from reference import EXAMPLES

RR = EXAMPLES / "paths" / "rounded-rectangle.toml"


def curvature(path, u):
    d1, d2 = path.derivative(u, 1), path.derivative(u, 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3


def test_issue_rounded_rectangle_is_exact_where_the_spline_rang():
    exact = load_path(RR)
    assert isinstance(exact, CompositePath) and exact.closed
    assert [s.kind for s in exact.segments] == ["line", "arc"] * 4 + ["line"]
    u = np.linspace(0, 1, 200001)
    k = curvature(exact, u)
    assert k.max() == pytest.approx(1 / 0.15, rel=1e-12) and k.min() == pytest.approx(0.0, abs=1e-12)
    assert exact.breakpoints.size == 8
    np.testing.assert_allclose(exact.start, [3.0, 0.0], atol=1e-15)
    assert exact.total == pytest.approx(2 * (1.0 + 1.2) - 8 * 0.15 + 2 * math.pi * 0.15, rel=1e-14)
    # the old import (curve = "spline", a cubic spline through 2000 samples) rings: the issue's figures
    spline = path_from_dict({"type": "svg", "file": str(EXAMPLES / "paths" / "rounded-rectangle.svg"),
                             "scale": 0.01, "offset": [0.0, 1.0], "curve": "spline"})
    assert isinstance(spline, SplinePath)
    ks = curvature(spline, u)
    assert ks.max() == pytest.approx(7.56, abs=0.005)
    assert ks.min() == pytest.approx(-0.89, abs=0.005)


def test_every_command_becomes_its_exact_segment():
    d = "M 0 0 L 1 0 H 2 V 1 C 2 2 3 2 3 1 S 4 0 4 1 Q 5 2 6 1 T 8 1 A 1 1 0 0 1 9 2 A 2 1 30 0 1 10 0 Z"
    path = path_from_svg(d)
    kinds = [type(s) for s in path.segments]
    assert kinds == [Line, Line, Line, Bezier, Bezier, Bezier, Bezier, Arc, EllipticalArc, Line]
    assert path.closed
    # y is flipped: every segment end is the SVG end point (X, -Y)
    ends = np.array([s.end for s in path.segments])
    np.testing.assert_allclose(ends, [[1, 0], [2, 0], [2, -1], [3, -1], [4, -1], [6, -1], [8, -1], [9, -2],
                                      [10, 0], [0, 0]], atol=1e-12)
    # S reflects (3, 2) about (3, 1) -> (3, 0); T reflects (5, 2) about (6, 1) -> (7, 0); then y flip
    np.testing.assert_allclose(path.segments[4].points[1], [3, 0], atol=0)
    np.testing.assert_allclose(path.segments[6].points[1], [7, 0], atol=0)


def test_relative_commands_give_the_same_composite():
    rel = "m 1 1 l 2 0 h 1 v 2 c 0 1 -1 1 -1 0 s -1 -1 -1 0 q 0 1 -1 1 t -1 0 a 1 1 0 0 1 -1 -1 z"
    ab = "M 1 1 L 3 1 H 4 V 3 C 4 4 3 4 3 3 S 2 2 2 3 Q 2 4 1 4 T 0 4 A 1 1 0 0 1 -1 3 Z"
    a, b = path_from_svg(rel), path_from_svg(ab)
    u = np.linspace(0, 1, 3001)
    np.testing.assert_allclose(a.point(u), b.point(u), atol=1e-13)
    np.testing.assert_allclose(a.derivative(u, 2), b.derivative(u, 2), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(a.breakpoints, b.breakpoints, atol=1e-15)


@pytest.mark.parametrize("d, length", [
    ("M 1 0 A 1 1 0 0 1 0 1", 0.5 * math.pi),
    ("M 1 0 A 1 1 0 1 1 0 -1", 1.5 * math.pi),           # large arc: three quarters
    ("M 1 0 A 1 1 0 0 0 0 -1", 0.5 * math.pi),           # small arc the other way
    ("M 0 0 A 0.1 0.1 0 0 1 2 0", math.pi),               # radii scaled up (F.6.6): half circle r = 1
    ("M 0 0 A 0 1 0 0 1 2 0", 2.0),                      # zero radius: straight line (F.6.2)
    ("M 0 0 A -1 -1 0 0 1 2 0", math.pi),                 # negative radii: their absolute values (F.6.6)
])
def test_arc_lengths_are_closed_forms(d, length):
    path = path_from_svg(d)
    assert path.total == pytest.approx(length, rel=1e-14)
    assert ArcLengthTable(path).total == pytest.approx(length, rel=1e-13)


def test_arc_sense_in_the_robot_frame():
    # SVG sweep-flag 1 is clockwise on screen (positive-angle in y-down coordinates); after the y flip
    # it is clockwise in the robot's frame: curvature -1/r.  Sweep-flag 0 is counter-clockwise: +1/r.
    cw = path_from_svg("M 1 0 A 2 2 0 0 1 0 1")
    ccw = path_from_svg("M 1 0 A 2 2 0 0 0 0 1")
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(curvature(cw, u), -0.5, rtol=1e-12)
    np.testing.assert_allclose(curvature(ccw, u), 0.5, rtol=1e-12)


def test_rotated_elliptical_arc_is_exact():
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    p1 = np.array([2 * c, 2 * s])  # centre (0, 0) + R(30°) (2, 0): end of the major axis
    p2 = np.array([-s, c])         # centre + R(30°) (0, 1): end of the minor axis
    d = "M {!r} {!r} A 2 1 30 0 1 {!r} {!r}".format(*map(float, (*p1, *p2)))
    path = path_from_svg(d)
    (seg,) = path.segments
    assert isinstance(seg, EllipticalArc) and seg.axes == pytest.approx((2.0, 1.0), rel=1e-14)
    pts = path.point(np.linspace(0, 1, 1001))
    # back to SVG coordinates (flip y), rotate by -30°: on x^2/4 + y^2 = 1
    svg = np.column_stack((pts[:, 0], -pts[:, 1]))
    local = svg @ np.array([[c, -s], [s, c]])
    np.testing.assert_allclose((local[:, 0] / 2) ** 2 + local[:, 1] ** 2, 1.0, atol=1e-14)
    # curvature at the end of the major axis a/b^2 = 2, of the minor axis b/a^2 = 1/4 (magnitudes)
    k = np.abs(curvature(path, np.array([0.0, 1.0])))
    np.testing.assert_allclose(k, [2.0, 0.25], rtol=1e-12)
    # the length: a quarter of the ellipse's perimeter (EllipticalArc.length vs quadrature)
    assert path.total == pytest.approx(ArcLengthTable(path).total, rel=1e-13)


def test_subpaths_are_joined_by_their_pen_up_line_and_only_a_single_z_closes():
    path = path_from_svg("M 0 0 L 1 0 M 2 0 L 3 0")
    assert [s.kind for s in path.segments] == ["line", "line", "line"]
    assert path.total == pytest.approx(3.0, rel=1e-15) and not path.closed
    two = path_from_svg("M 0 0 H 1 V 1 Z M 0 0 H -1 V -1 Z")
    assert not two.closed  # as before: closed only for one subpath ending in Z
    assert path_from_svg("M 0 0 H 1 V 1 H 0 Z").closed


def test_scale_offset_and_frame():
    path = path_from_svg("M 0 0 L 100 50 A 50 50 0 0 1 200 50", scale=0.01, offset=(2.0, 1.0), frame="web")
    np.testing.assert_allclose(path.start, [2.0, 1.0])
    np.testing.assert_allclose(path.segments[0].end, [3.0, 0.5])
    assert path.segments[1].radius == pytest.approx(0.5, rel=1e-15)
    assert path.frame == "web"


def test_degenerate_segments_follow_the_specification():
    # zero-length line, zero-length arc, all-equal Bézier: drawn as nothing, left out
    path = path_from_svg("M 0 0 L 0 0 L 1 0 A 1 1 0 0 1 1 0 C 1 0 1 0 1 0 L 1 1")
    assert [s.kind for s in path.segments] == ["line", "line"]
    # T without a preceding Q: control point = current point, the curve is the straight line (§8.3.7)
    assert [s.kind for s in path_from_svg("M 0 0 T 2 0").segments] == ["line"]
    # a cubic whose control points sit on its ends is the straight line too
    assert [s.kind for s in path_from_svg("M 0 0 C 0 0 2 0 2 0").segments] == ["line"]
    # the old sampling still drops them too
    assert [type(s) for _, segs, _ in parse_svg_path("M 0 0 L 0 0 L 1 0") for s in segs] == [Line]


@pytest.mark.parametrize("d, needle", [
    ("M 0 0 L nan 1", "a number"),
    ("M 0 0 L inf 1", "a number"),
    ("M 0 0 L 1e999 1", "finite"),
    ("M 0 0 A 1e308 1e308 0 0 1 1 0", "radii at most"),
    ("M 0 0 A 1e7 1 0 0 1 1 0", "radii at most"),
    ("M 0 0 l 1e308 0 l 1e308 0", "finite"),
    ("M 0 0 L 0 0", "positive length"),
])
def test_degenerate_input_is_a_clear_input_error(d, needle):
    with pytest.raises(InputError, match=needle) as info:
        path_from_svg(d, source="seam.toml")
    assert info.value.field == "d" and info.value.source == "seam.toml"


def test_options_of_the_two_curves():
    assert isinstance(path_from_svg("M 0 0 L 1 0 L 1 1", samples=50), SplinePath)      # old call: spline
    assert isinstance(path_from_svg("M 0 0 L 1 0 L 1 1", smoothing=0.0), SplinePath)
    assert isinstance(path_from_svg("M 0 0 L 1 0 L 1 1", curve="spline"), SplinePath)
    with pytest.raises(InputError, match="only with curve = 'spline'") as info:
        path_from_svg("M 0 0 L 1 1", curve="exact", samples=50)
    assert info.value.field == "samples"
    with pytest.raises(InputError, match="'exact'") as info:
        path_from_svg("M 0 0 L 1 1", curve="bezier")
    assert info.value.field == "curve"


def test_cli_refuses_a_degenerate_seam_in_one_line(tmp_path, capsys):
    seam = tmp_path / "seam.toml"
    seam.write_text('type = "svg"\nd = "M 300 100 A 1e308 1e308 0 0 1 300 200 Z"\nscale = 0.01\n')
    assert main(["maxspeed", str(EXAMPLES / "thesis-1984.toml"), "--path", str(seam),
                 "--torque-max", "20,20,20"]) == 2
    err = capsys.readouterr().err
    assert "radii at most" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("size", [1.0, 1e-150, 1e200])
def test_arc_centre_at_any_scale(size):
    # radius = chord: the centre is at distance sqrt(3)/2 chord from the chord's midpoint; a sixth of a turn
    path = path_from_svg(f"M 0 0 A {size!r} {size!r} 0 0 0 {size!r} 0")
    (seg,) = path.segments
    np.testing.assert_allclose(seg.center, [size / 2, size * math.sqrt(3) / 2], rtol=1e-14)
    assert seg.radius == pytest.approx(size, rel=1e-14)
    assert abs(seg.sweep_deg) == pytest.approx(60.0, rel=1e-13)


def test_the_number_of_commands_is_bounded(monkeypatch):
    import robopt.paths.svg as svg_module
    monkeypatch.setattr(svg_module, "MAX_SEGMENTS", 10)
    d = "M 0 0" + " L 1 0 L 0 0" * 6
    with pytest.raises(InputError, match="at most 10 drawing commands") as info:
        path_from_svg(d)
    assert info.value.field == "d"
    assert len(path_from_svg("M 0 0" + " L 1 0 L 0 0" * 4).segments) == 8
    assert isinstance(path_from_svg(d, curve="spline"), SplinePath)  # sampling keeps its own, larger bound
