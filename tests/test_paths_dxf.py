"""DXF drawings (built with ezdxf in tmp_path) to the exact CompositePath.

References: DXF bulge = tan(included angle / 4) (AutoCAD DXF reference,
LWPOLYLINE group 42); $INSUNITS codes 1 = inch, 2 = foot, 4 = mm, 6 = m;
the rounded rectangle's closed forms; the same shape drawn in SVG.
"""

import math

import ezdxf
import numpy as np
import pytest

from robopt.errors import InputError
from robopt.paths import Arc, ArcLengthTable, CompositePath, EllipticalArc, Line, load_path, path_from_dxf

from reference import EXAMPLES

TAN_22_5 = math.tan(math.radians(22.5))  # bulge of a quarter circle


def rr_entities(msp, layer="0", shuffled=True):
    """The example's rounded rectangle (centre (2.5, 0), 1.0 x 1.2, r 0.15) as LINE/ARC/LWPOLYLINE,
    in a scrambled drawing order and with some entities drawn backwards."""
    a = {"layer": layer}
    ents = [
        lambda: msp.add_line((3.0, 0.0), (3.0, 0.45), dxfattribs=a),
        lambda: msp.add_arc((2.85, 0.45), 0.15, 0, 90, dxfattribs=a),
        lambda: msp.add_line((2.15, 0.6), (2.85, 0.6), dxfattribs=a),             # backwards
        lambda: msp.add_arc((2.15, 0.45), 0.15, 90, 180, dxfattribs=a),
        lambda: msp.add_lwpolyline([(2.0, 0.45, 0), (2.0, -0.45, TAN_22_5), (2.15, -0.6, 0),
                                    (2.85, -0.6, TAN_22_5), (3.0, -0.45, 0)], format="xyb", dxfattribs=a),
        lambda: msp.add_line((3.0, 0.0), (3.0, -0.45), dxfattribs=a),            # backwards
    ]
    order = [0, 3, 1, 5, 2, 4] if shuffled else range(len(ents))
    for k in order:
        ents[k]()


def write(tmp_path, build, name="drawing.dxf", insunits=2):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = insunits
    build(doc.modelspace())
    doc.saveas(tmp_path / name)
    return tmp_path / name


def curvature(path, u):
    d1, d2 = path.derivative(u, 1), path.derivative(u, 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3


def test_rounded_rectangle_chained_by_connectivity(tmp_path):
    f = write(tmp_path, rr_entities)
    path = path_from_dxf(f)
    assert isinstance(path, CompositePath) and path.closed
    assert [type(s) for s in path.segments] == [Line, Arc, Line, Arc, Line, Arc, Line, Arc, Line]
    exact = 2 * (1.0 + 1.2) - 8 * 0.15 + 2 * math.pi * 0.15
    assert path.total == pytest.approx(exact, rel=1e-14)
    assert ArcLengthTable(path).total == pytest.approx(exact, rel=1e-13)
    k = curvature(path, np.linspace(0, 1, 20001))
    assert set(np.round(np.unique(np.round(k, 9)), 6)) == {0.0, round(1 / 0.15, 6)}
    assert path.breakpoints.size == 8
    # starts as the first entity in drawing order is drawn, (3, 0) upwards: counter-clockwise
    np.testing.assert_allclose(path.start, [3.0, 0.0])
    assert path.derivative([0.0])[0, 1] > 0


def test_svg_and_dxf_of_the_same_shape_agree(tmp_path):
    dxf = path_from_dxf(write(tmp_path, rr_entities))
    svg = load_path(EXAMPLES / "paths" / "rounded-rectangle.toml")
    assert svg.breakpoints == pytest.approx(dxf.breakpoints, abs=1e-14)
    u = np.linspace(0, 1, 5001)
    np.testing.assert_allclose(dxf.point(u), svg.point(u), atol=1e-13)
    np.testing.assert_allclose(dxf.derivative(u, 1), svg.derivative(u, 1), rtol=1e-12, atol=1e-11)
    np.testing.assert_allclose(dxf.derivative(u, 2), svg.derivative(u, 2), rtol=1e-11, atol=1e-9)


def test_path_file_with_layer_scale_offset_reverse_and_frame(tmp_path):
    def build(msp):
        msp.add_line((0, 0), (10, 10), dxfattribs={"layer": "other"})
        rr_entities(msp, layer="seam")
    write(tmp_path, build)
    (tmp_path / "seam.toml").write_text(
        'type = "dxf"\nfile = "drawing.dxf"\nlayer = "seam"\nscale = 2.0\noffset = [1.0, -1.0]\n'
        'reverse = true\nframe = "web"\nname = "cad seam"\n')
    path = load_path(tmp_path / "seam.toml")
    assert (path.frame, path.name, path.closed) == ("web", "cad seam", True)
    base = path_from_dxf(tmp_path / "drawing.dxf", layer="seam")
    u = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(path.point(u), 2.0 * base.point(1 - u) + [1.0, -1.0], atol=1e-12)
    assert path.total == pytest.approx(2 * base.total, rel=1e-14)
    # and it round-trips through a path file of its own (type = "composite")
    from robopt.paths import dumps_path, path_from_dict
    import tomllib
    again = path_from_dict(tomllib.loads(dumps_path(path)))
    np.testing.assert_array_equal(again.point(u), path.point(u))
    assert again.frame == "web"


@pytest.mark.parametrize("insunits, units, factor", [
    (1, "ft", 1 / 12),       # inches -> ft
    (4, "ft", 1 / 304.8),    # mm -> ft
    (6, "ft", 1 / 0.3048),   # m -> ft
    (4, "m", 1e-3),          # mm -> m
    (0, "ft", 1.0),          # unitless: drawing units are path units
])
def test_units_from_insunits(tmp_path, insunits, units, factor):
    f = write(tmp_path, lambda msp: msp.add_line((0, 0), (12, 0)), insunits=insunits)
    # ezdxf's unit table holds 10 significant digits (e.g. 3.280839895 ft per m): rel 1e-9
    assert path_from_dxf(f, units=units).total == pytest.approx(12 * factor, rel=1e-9)
    assert path_from_dxf(f, units=units, scale=0.5).total == pytest.approx(6.0, rel=1e-15)  # scale wins


def test_bulge_sign_and_closed_lwpolyline(tmp_path):
    # a closed LWPOLYLINE: two half circles (bulge 1 = 180°) make a circle of radius 1 about (1, 0)
    f = write(tmp_path, lambda msp: msp.add_lwpolyline([(0, 0, 1.0), (2, 0, 1.0)], format="xyb", close=True))
    path = path_from_dxf(f)
    assert path.closed and path.total == pytest.approx(2 * math.pi, rel=1e-14)
    # positive bulge: counter-clockwise, from (0, 0) down through (1, -1)
    np.testing.assert_allclose(path.point([0.25]), [[1.0, -1.0]], atol=1e-14)
    np.testing.assert_allclose(curvature(path, np.linspace(0, 1, 9)), 1.0, rtol=1e-12)
    g = write(tmp_path, lambda msp: msp.add_lwpolyline([(0, 0, -TAN_22_5), (1, 1, 0)], format="xyb"), "cw.dxf")
    cw = path_from_dxf(g)  # negative bulge: a clockwise quarter circle about (1, 0)
    np.testing.assert_allclose(cw.segments[0].center, [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(curvature(cw, np.linspace(0, 1, 5)), -1.0, rtol=1e-12)


def test_circle_ellipse_polyline_and_mirrored_arc(tmp_path):
    circ = path_from_dxf(write(tmp_path, lambda msp: msp.add_circle((2.5, 0), 0.5), "c.dxf"))
    assert circ.closed and circ.total == pytest.approx(math.pi, rel=1e-15)
    ell = path_from_dxf(write(tmp_path, lambda msp: msp.add_ellipse((2.5, 0), (0.0, 0.8), 0.5), "e.dxf"))
    (seg,) = ell.segments
    assert isinstance(seg, EllipticalArc) and seg.axes == pytest.approx((0.8, 0.4))
    assert seg.rotation_deg == pytest.approx(90.0) and ell.closed
    poly = path_from_dxf(write(tmp_path, lambda msp: msp.add_polyline2d(
        [(0, 0), (1, 0), (1, 1)], dxfattribs={}), "p.dxf"))
    assert poly.total == pytest.approx(2.0, rel=1e-15) and poly.breakpoints.size == 1
    # an ARC with extrusion (0, 0, -1) is mirrored (x -> -x): centre (-1, 0), from (-2, 0) clockwise
    mir = path_from_dxf(write(tmp_path, lambda msp: msp.add_arc(
        (1, 0), 1, 0, 90, dxfattribs={"extrusion": (0, 0, -1)}), "m.dxf"))
    np.testing.assert_allclose(mir.start, [-2.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(mir.end, [-1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(curvature(mir, np.linspace(0, 1, 5)), -1.0, rtol=1e-12)


def test_chain_grows_both_ways_in_the_first_entitys_direction(tmp_path):
    def build(msp):
        msp.add_line((1, 0), (0, 0))   # first in drawing order, drawn towards the free end
        msp.add_line((1, 0), (1, 1))
    path = path_from_dxf(write(tmp_path, build))
    np.testing.assert_allclose([path.start, path.end], [[1, 1], [0, 0]])


def test_many_entities_in_random_order(tmp_path):
    # 2000 pieces of a zig-zag, shuffled and half of them drawn backwards
    n = 2000
    pts = np.column_stack((np.arange(n + 1) * 0.01, 0.01 * (np.arange(n + 1) % 2)))
    rng = np.random.default_rng(3)

    def build(msp):
        for k in rng.permutation(n):
            a, b = (pts[k], pts[k + 1]) if k % 2 else (pts[k + 1], pts[k])
            msp.add_line(tuple(a), tuple(b))
    path = path_from_dxf(write(tmp_path, build, insunits=0))
    assert len(path.segments) == n and path.total == pytest.approx(n * 0.01 * math.sqrt(2), rel=1e-12)
    assert {tuple(path.start), tuple(path.end)} == {tuple(pts[0]), tuple(pts[-1])}


def test_gaps_name_the_entities(tmp_path):
    def build(msp):
        msp.add_line((0, 0), (1, 0))
        msp.add_line((1, 0), (1, 1))
        msp.add_line((1.01, 1), (2, 1))
    with pytest.raises(InputError, match=r"LINE #\w+.*nearest gap 0.01") as info:
        path_from_dxf(write(tmp_path, build))
    assert info.value.field == "entity"
    # within an explicit tolerance the gap is joined
    path = path_from_dxf(tmp_path / "drawing.dxf", tolerance=0.02)
    assert len(path.segments) == 3


@pytest.mark.parametrize("build, needle", [
    (lambda msp: msp.add_rational_spline([(0, 0), (1, 1), (2, 0)], [1.0, 0.5, 1.0], degree=2),
     "non-rational SPLINE"),
    (lambda msp: msp.add_open_spline([(k, k % 2) for k in range(7)], degree=5), "degree 1, 2 or 3"),
    (lambda msp: msp.add_open_spline([(0, 0, 0), (1, 1, 0.5), (2, 0, 0), (3, 1, 0)]), "2-D SPLINE"),
    (lambda msp: msp.add_blockref("NOPE", (0, 0)), "INSERT"),
    (lambda msp: (msp.add_circle((0, 0), 1), msp.add_line((1, 0), (2, 0))), "only entity"),
    (lambda msp: msp.add_text("seam"), "at least one of"),
    (lambda msp: msp.add_line((0, 0), (0, 0)), "positive length"),
])
def test_refusals(tmp_path, build, needle):
    with pytest.raises(InputError, match=needle) as info:
        path_from_dxf(write(tmp_path, build))
    assert info.value.source == str(tmp_path / "drawing.dxf")


def test_bad_files_and_options(tmp_path):
    junk = tmp_path / "junk.dxf"
    junk.write_bytes(b"\x00\x01 not a drawing")
    with pytest.raises(InputError, match="valid DXF"):
        path_from_dxf(junk)
    with pytest.raises(InputError, match="readable"):
        path_from_dxf(tmp_path / "missing.dxf")
    f = write(tmp_path, lambda msp: msp.add_line((0, 0), (1, 0)))
    with pytest.raises(InputError, match="on layer 'nope'"):
        path_from_dxf(f, layer="nope")
    for kw, field in [({"units": "furlong"}, "units"), ({"scale": -1.0}, "scale"),
                      ({"reverse": "yes"}, "reverse"), ({"tolerance": 0.0}, "tolerance")]:
        with pytest.raises(InputError) as info:
            path_from_dxf(f, **kw)
        assert info.value.field == field
    (tmp_path / "p.toml").write_text('type = "dxf"\nfile = "drawing.dxf"\nsamples = 10\n')
    with pytest.raises(InputError, match="known field") as info:
        load_path(tmp_path / "p.toml")
    assert info.value.field == "samples"


def test_non_finite_and_huge_coordinates_name_the_entity(tmp_path):
    f = write(tmp_path, lambda msp: msp.add_line((0, 0), (float("nan"), 1)), "nan.dxf")
    with pytest.raises(InputError, match=r"LINE #\w+.*finite") as info:
        path_from_dxf(f)
    assert info.value.field == "entity"
    g = write(tmp_path, lambda msp: (msp.add_line((-1e308, 0), (1e308, 0))), "huge.dxf")
    with pytest.raises(InputError, match="finite"):
        path_from_dxf(g)


from hypothesis import given, settings, strategies as st  # noqa: E402

_piece = st.one_of(
    st.tuples(st.just("line"), st.floats(0.05, 1.0)),
    st.tuples(st.just("arc"), st.floats(0.05, 0.8), st.floats(-300, 300).filter(lambda t: abs(t) > 5)),
)


@settings(max_examples=25, deadline=None)
@given(pieces=st.lists(_piece, min_size=2, max_size=7), heading=st.floats(0, 360),
       seed=st.integers(0, 2**31 - 1), polyline=st.booleans())
def test_random_seams_survive_shuffling_and_reversal(tmp_path_factory, pieces, heading, seed, polyline):
    """A tangent-continuous turtle seam of lines and arcs, drawn as shuffled LINE/ARC entities drawn
    in random directions (or as one LWPOLYLINE with bulges), chains back into the same path."""
    pos, h = np.array([2.5, 0.0]), math.radians(heading)
    segs, verts = [], []
    for p in pieces:
        if p[0] == "line":
            new = pos + p[1] * np.array([math.cos(h), math.sin(h)])
            segs.append(Line(pos, new))
            verts.append((*pos, 0.0))
        else:
            r, turn = p[1], math.radians(p[2])
            side = 1.0 if turn > 0 else -1.0
            centre = pos + side * r * np.array([-math.sin(h), math.cos(h)])
            start = math.degrees(math.atan2(*(pos - centre)[::-1]))
            arc = Arc(centre, r, start, math.degrees(turn))
            segs.append(arc)
            verts.append((*pos, math.tan(turn / 4)))
            new, h = arc.end, h + turn
        pos = new
    verts.append((*pos, 0.0))
    turtle = CompositePath(segs)
    rng = np.random.default_rng(seed)

    def build(msp):
        if polyline:
            msp.add_lwpolyline(verts, format="xyb")
            return
        for k in rng.permutation(len(segs)):
            seg = segs[k].reversed() if rng.random() < 0.5 else segs[k]
            if isinstance(seg, Line):
                msp.add_line(tuple(seg.start), tuple(seg.end))
            else:  # DXF arcs run counter-clockwise from start to end angle
                a0, a1 = seg.start_deg, seg.start_deg + seg.sweep_deg
                msp.add_arc(tuple(seg.center), seg.radius, min(a0, a1), max(a0, a1))
    path = path_from_dxf(write(tmp_path_factory.mktemp("dxf"), build, insunits=0))
    assert path.total == pytest.approx(turtle.total, rel=1e-9)
    u = np.linspace(0, 1, 401)
    forward = np.abs(path.point(u) - turtle.point(u)).max()
    backward = np.abs(path.point(u) - turtle.point(1 - u)).max()
    assert min(forward, backward) < 1e-8
    assert len(path.breakpoints) == len(segs) - 1


def _spans(tool):
    """ezdxf's own evaluation of a SPLINE, span by span: (knot interval, points at 9 tau)."""
    t = np.unique(np.asarray(tool.knots())[tool.degree: len(tool.control_points) + 1])
    tau = np.linspace(0.0, 1.0, 9)
    return [np.array([tuple(tool.point(a + x * (b - a)))[:2] for x in tau]) for a, b in zip(t[:-1], t[1:])]


def test_a_spline_by_fit_points_becomes_its_exact_bezier_spans(tmp_path):
    # a cubic SPLINE through 5 fit points (ezdxf computes the control points): one cubic
    # Bezier per knot span, equal to the B-spline (ezdxf's evaluation) at every span's
    # parameter to rounding, the spans joined end to end, through the fit points
    fit = [(2.0, 0.0), (2.2, 0.3), (2.5, 0.1), (2.7, 0.4), (3.0, 0.2)]
    tool = {}
    path = path_from_dxf(write(tmp_path, lambda msp: tool.setdefault("e", msp.add_spline(fit))))
    ref = _spans(tool["e"].construction_tool())
    assert len(path.segments) == len(ref) == 4 and all(s.kind == "bezier" for s in path.segments)
    tau = np.linspace(0.0, 1.0, 9)
    for seg, pts in zip(path.segments, ref):
        np.testing.assert_allclose(seg.point(tau), pts, atol=1e-12)
    np.testing.assert_allclose([s.start for s in path.segments] + [path.end], fit, atol=1e-12)
    assert not path.closed


def test_an_unclamped_closed_spline_and_a_degree_one_spline(tmp_path):
    # a periodic (unclamped, uniform knots) cubic whose first 3 control points repeat at the
    # end: a closed, smooth loop of 4 spans; degree 1: the control polygon's lines
    from robopt.paths.dxf import spline_segments
    cp = [(2.0, 0.0), (2.3, 0.3), (2.6, 0.0), (2.3, -0.3)]
    def build(msp):
        e = msp.add_spline()
        e.dxf.degree = 3
        e.control_points = cp + cp[:3]
        e.knots = list(range(11))
        e.closed = True
    path = path_from_dxf(write(tmp_path, build))
    assert path.closed and len(path.segments) == 4
    doc = ezdxf.readfile(tmp_path / "drawing.dxf")
    for seg, pts in zip(path.segments, _spans(doc.modelspace()[0].construction_tool())):
        np.testing.assert_allclose(seg.point(np.linspace(0.0, 1.0, 9)), pts, atol=1e-12)
    table = ArcLengthTable(path)
    assert np.all(np.isfinite(table.curvature_at_s(np.linspace(0.0, table.total, 101))))
    lines = spline_segments(1, np.array(cp), [0, 0, 1, 2, 3, 3])
    assert [s.kind for s in lines] == ["line"] * 3
    np.testing.assert_allclose([s.start for s in lines] + [lines[-1].end], cp, atol=1e-15)


def test_a_spline_seam_joined_to_lines_is_synthesised(tmp_path):
    # a seam as a CAD program exports it: LINE, SPLINE, LINE chained end to end (ft); the
    # default synthesis on it meets issue #12's bar by the independent re-simulation
    from robopt.model import thesis_arm
    from suites.synthesis_paths import default_synthesis_accepted
    def build(msp):
        msp.add_line((1.8, -0.4), (2.0, -0.4))
        msp.add_spline([(2.0, -0.4), (2.3, -0.2), (2.2, 0.1), (2.5, 0.3)])
        msp.add_line((2.5, 0.3), (2.7, 0.3))
    path = path_from_dxf(write(tmp_path, build))
    assert [s.kind for s in path.segments][:1] + [s.kind for s in path.segments][-1:] == ["line", "line"]
    default_synthesis_accepted(thesis_arm(), path)
