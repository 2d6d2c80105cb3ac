"""SVG path data: the parser on paths of known geometry (SVG 1.1, §8.3 and appendix F.6)."""

import math

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.paths import ArcLengthTable, load_path, parse_svg_path, path_from_svg, read_svg_file, svg_path_points


def ends(d):
    """End point of every segment of every subpath, SVG coordinates."""
    return np.array([seg(np.array([1.0]))[0] for _, segs, _ in parse_svg_path(d) for seg in segs])


def polygon_length(points):
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def test_square():
    pts, closed = svg_path_points("M 0 0 H 1 V 1 H 0 Z", samples=400)
    assert closed
    on_edge = np.minimum.reduce([np.abs(pts[:, 0]), np.abs(pts[:, 0] - 1), np.abs(pts[:, 1]), np.abs(pts[:, 1] - 1)])
    assert on_edge.max() == 0.0
    assert polygon_length(pts) == pytest.approx(4.0, rel=1e-15)
    square = path_from_svg("M 0 0 H 1 V 1 H 0 Z", samples=400)
    assert square.closed
    # The interpolating spline rounds each corner slightly: measured overshoot
    # 0.085 of the 0.01 sample spacing, length 4.0022.
    dense = square.sample(20001)
    off = np.minimum.reduce([np.abs(dense[:, 0]), np.abs(dense[:, 0] - 1), np.abs(dense[:, 1]), np.abs(dense[:, 1] + 1)])
    assert off.max() < 0.1 * 0.01
    assert ArcLengthTable(square).total == pytest.approx(4.0, rel=1e-3)


def test_quarter_arc_length_and_y_flip():
    pts, closed = svg_path_points("M 1 0 A 1 1 0 0 1 0 1")
    assert not closed
    np.testing.assert_allclose(np.hypot(*pts.T), 1.0, atol=1e-15)
    arc = path_from_svg("M 1 0 A 1 1 0 0 1 0 1")
    np.testing.assert_allclose(arc.start, [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(arc.end, [0.0, -1.0], atol=1e-15)  # SVG y down -> flipped
    assert ArcLengthTable(arc).total == pytest.approx(math.pi / 2, rel=1e-9)


@pytest.mark.parametrize("d, length", [
    ("M 1 0 A 1 1 0 1 1 0 -1", 1.5 * math.pi),           # large arc: three quarters
    ("M 1 0 A 1 1 0 0 0 0 -1", 0.5 * math.pi),           # small arc the other way
    ("M 0 0 A 0.1 0.1 0 0 1 2 0", math.pi),               # radii scaled up (F.6.6): half circle r = 1
    ("M 0 0 A 0 1 0 0 1 2 0", 2.0),                      # zero radius: straight line
])
def test_arc_flags_and_radii(d, length):
    assert ArcLengthTable(path_from_svg(d)).total == pytest.approx(length, rel=1e-8)


def test_rotated_elliptical_arc_stays_on_its_ellipse():
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    p1 = np.array([2 * c, 2 * s])  # centre (0,0) + R(30°) (2, 0)
    p2 = np.array([-s, c])         # centre + R(30°) (0, 1)
    pts, _ = svg_path_points("M {!r} {!r} A 2 1 30 0 1 {!r} {!r}".format(*map(float, (*p1, *p2))))
    local = pts @ np.array([[c, -s], [s, c]])  # rotate back by -30°
    np.testing.assert_allclose((local[:, 0] / 2) ** 2 + local[:, 1] ** 2, 1.0, atol=1e-12)
    np.testing.assert_allclose(pts[-1], p2, atol=1e-15)


def test_relative_commands_match_absolute():
    rel = "m 1 1 l 2 0 h 1 v 2 c 0 1 -1 1 -1 0 s -1 -1 -1 0 q 0 1 -1 1 t -1 0 a 1 1 0 0 1 -1 -1 z"
    ab = "M 1 1 L 3 1 H 4 V 3 C 4 4 3 4 3 3 S 2 2 2 3 Q 2 4 1 4 T 0 4 A 1 1 0 0 1 -1 3 Z"
    np.testing.assert_allclose(svg_path_points(rel)[0], svg_path_points(ab)[0], atol=1e-14)
    np.testing.assert_allclose(ends(ab), [[3, 1], [4, 1], [4, 3], [3, 3], [2, 3], [1, 4], [0, 4], [-1, 3], [1, 1]])


def test_bezier_midpoints():
    # B(1/2) = (p0 + 3 p1 + 3 p2 + p3) / 8 for a cubic, (p0 + 2 p1 + p2) / 4 for a quadratic
    (_, (cubic, smooth), _), = parse_svg_path("M0 0 C 0 1 1 1 1 0 S 2 -1 2 0")
    np.testing.assert_allclose(cubic(np.array([0.5])), [[0.5, 0.75]])
    # S reflects the previous second control point (1, 1) about (1, 0): (1, -1)
    np.testing.assert_allclose(smooth(np.array([0.5])), [[(1 + 3 * 1 + 3 * 2 + 2) / 8, (0 - 3 - 3 + 0) / 8]])
    (_, (quad, tee), _), = parse_svg_path("M0 0 Q 1 2 2 0 T 4 0")
    np.testing.assert_allclose(quad(np.array([0.5])), [[1.0, 1.0]])
    np.testing.assert_allclose(tee(np.array([0.5])), [[3.0, -1.0]])  # reflected control (3, -2)


def test_compact_number_syntax():
    np.testing.assert_allclose(ends("M.5.5L1e1-2"), [[10, -2]])
    np.testing.assert_allclose(ends("M0,0L1,1,2,0"), [[1, 1], [2, 0]])  # implicit repeated L
    np.testing.assert_allclose(ends("m1 1 2 2"), [[3, 3]])  # after m, pairs are relative lines
    np.testing.assert_allclose(ends("M0 0A1 1 0 012 0"), ends("M 0 0 A 1 1 0 0 1 2 0"))  # packed flags


def test_subpaths_joined_in_order():
    pts, closed = svg_path_points("M 0 0 L 1 0 M 2 0 L 3 0", samples=30)
    assert not closed
    assert pts[0, 0] == 0.0 and pts[-1, 0] == 3.0 and np.all(np.diff(pts[:, 0]) > 0)


def test_scale_and_offset():
    path = path_from_svg("M 0 0 L 100 50", scale=0.01, offset=(2.0, 1.0))
    np.testing.assert_allclose(path.start, [2.0, 1.0])
    np.testing.assert_allclose(path.end, [3.0, 0.5])


@pytest.mark.parametrize("d, message", [
    ("L 1 1", "starting with M"),
    ("M 1", "a number"),
    ("M 0 0 X 1", "path command"),
    ("M 0 0 A 1 1 0 2 0 1 1", "arc flag"),
    ("", "non-empty"),
    ("M 0 0", "at least one segment"),
    ("M 0 0 L 0 0", "positive length"),
])
def test_malformed(d, message):
    with pytest.raises(InputError, match=message) as info:
        svg_path_points(d, source="drawing.toml")
    assert info.value.field == "d" and info.value.source == "drawing.toml"


SVG = """<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="200" height="200">
  <path id="first" d="M 0 0 L 100 0"/>
  <g><path id="second" d="m 100 0 l 0 100"/></g>
</svg>
"""


def test_svg_file_and_toml(tmp_path):
    (tmp_path / "drawing.svg").write_text(SVG)
    assert read_svg_file(tmp_path / "drawing.svg") == ["M 0 0 L 100 0", "m 100 0 l 0 100"]
    assert read_svg_file(tmp_path / "drawing.svg", element_id="second") == ["m 100 0 l 0 100"]
    (tmp_path / "p.toml").write_text('type = "svg"\nfile = "drawing.svg"\nscale = 0.01\noffset = [1.5, 0.0]\n')
    path = load_path(tmp_path / "p.toml")
    np.testing.assert_allclose(path.start, [1.5, 0.0])
    np.testing.assert_allclose(path.end, [2.5, -1.0], atol=1e-15)  # the second path's first m is absolute


def test_svg_file_refusals(tmp_path):
    bomb = tmp_path / "bomb.svg"
    bomb.write_text('<!DOCTYPE svg [<!ENTITY a "aaaa">]><svg><path d="M0 0 L1 1"/></svg>')
    with pytest.raises(InputError, match="ENTITY"):
        read_svg_file(bomb)
    for bad in ("translate(5,0", "shear(2)", "scale(1 2 3)", "rotate(x)", "translate(1e999)"):
        moved = tmp_path / "moved.svg"
        moved.write_text(f'<svg><g transform="{bad}"><path d="M0 0 L1 1"/></g></svg>')
        with pytest.raises(InputError, match="transform"):
            read_svg_file(moved)
    empty = tmp_path / "empty.svg"
    empty.write_text("<svg></svg>")
    with pytest.raises(InputError, match="path"):
        read_svg_file(empty)


DRAWN = "M0 0 L1 0 A 0.5 0.3 20 0 1 1 1 Q 0.5 1.5 0 1 C -0.2 0.8 -0.2 0.2 0 0 Z"


@pytest.mark.parametrize("outer, inner", [
    ("translate(5,0)", "rotate(30 1 1) scale(2,1)"),
    ("scale(-1, 1)", "translate(-2 3)"),                 # a mirror: the arcs turn the other way
    ("skewX(20)", "rotate(-75)"),
    ("matrix(0.5 0.2 -0.3 1.4 7 -2)", "scale(3)"),
])
def test_svg_transforms_are_applied_exactly(tmp_path, outer, inner):
    # a path inside a transformed group, itself transformed: each segment of the file's
    # path is the affine image (SVG 1.1 §7.6: outer @ inner, the rightmost first) of the
    # same segment drawn untransformed, point for point at the same parameter (lines and
    # Beziers by their control points, the arc by the SVD of the map), to rounding
    from robopt.paths.svg import parse_transform
    (tmp_path / "t.svg").write_text(f'<svg xmlns="http://www.w3.org/2000/svg"><g transform="{outer}">'
                                    f'<path transform="{inner}" d="{DRAWN}"/></g></svg>')
    M = parse_transform(outer) @ parse_transform(inner)
    plain = parse_svg_path(DRAWN)
    moved = parse_svg_path(read_svg_file(tmp_path / "t.svg")[0])
    assert len(moved) == 1 and moved[0][2]  # one closed subpath
    (s0, segs0, _), (s1, segs1, _) = plain[0], moved[0]
    assert [type(a).__name__ for a in segs0] == [type(b).__name__ for b in segs1]
    u = np.linspace(0.0, 1.0, 41)
    for a, b in zip(segs0, segs1):
        image = (M[:2, :2] @ a.point(u).T).T + M[:2, 2]
        np.testing.assert_allclose(b.point(u), image, atol=1e-12 * max(1.0, np.abs(M).max()))


def test_transform_lists_compose_left_to_right():
    from robopt.paths.svg import parse_transform
    # rotate(90 1 0) = translate(1 0) rotate(90) translate(-1 0): (2, 0) -> (1, 1)
    M = parse_transform("rotate(90 1 0)")
    np.testing.assert_allclose(M @ [2.0, 0.0, 1.0], [1.0, 1.0, 1.0], atol=1e-15)
    # translate(5) scale(2): the scale first, (1, 1) -> (7, 2)
    np.testing.assert_allclose(parse_transform("translate(5) scale(2)") @ [1.0, 1.0, 1.0], [7.0, 2.0, 1.0])
    np.testing.assert_allclose(parse_transform(" translate(5),scale(2) "), parse_transform("translate(5) scale(2)"))
    np.testing.assert_allclose(parse_transform("skewY(45)") @ [1.0, 0.0, 1.0], [1.0, 1.0, 1.0])
    np.testing.assert_allclose(parse_transform(""), np.eye(3))


def test_deeply_nested_groups_keep_document_order(tmp_path):
    # 3000 nested groups, each translate(1 0): no recursion limit; the paths in document order
    deep = "".join('<g transform="translate(1 0)">' for _ in range(3000))
    (tmp_path / "deep.svg").write_text(f'<svg><path d="M 0 0 L 1 0"/>{deep}<path d="M 0 0 L 1 0"/>'
                                       + "</g>" * 3000 + '<path d="M 0 5 L 1 5"/></svg>')
    first, moved, last = read_svg_file(tmp_path / "deep.svg")
    assert first == "M 0 0 L 1 0" and last == "M 0 5 L 1 5"
    assert parse_svg_path(moved)[0][1][0].end.tolist() == [3001.0, 0.0]
