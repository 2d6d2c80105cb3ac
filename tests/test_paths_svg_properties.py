"""Property tests of the exact SVG import on random arcs and random line-and-arc seams.

References: SVG 1.1 appendix F.6.4-F.6.6 (the arc's end points are the given
points; sweep-flag 1 turns in the positive-angle direction; large-arc-flag 1
sweeps more than 180°; too-small radii are scaled up by one common factor);
a "turtle" seam of lines and tangent arcs built independently, whose length
is the sum of l_k and r_k |theta_k| and whose curvature is 0 or +-1/r_k.
"""

import math

import numpy as np
from hypothesis import given, settings, strategies as st

from robopt.paths import Arc, ArcLengthTable, EllipticalArc, Line, parse_svg_path, path_from_svg

coord = st.floats(-50, 50, allow_nan=False)
radius = st.floats(0.05, 80, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(x1=coord, y1=coord, x2=coord, y2=coord, rx=radius, ry=radius,
       rot=st.floats(-360, 360, allow_nan=False), large=st.booleans(), sweep=st.booleans())
def test_random_arcs_meet_the_specification(x1, y1, x2, y2, rx, ry, rot, large, sweep):
    p1, p2 = np.array([x1, y1]), np.array([x2, y2])
    chord = float(np.hypot(*(p2 - p1)))
    if chord < 1e-3 or max(rx, ry) > 1e5 * chord:
        return
    d = f"M {x1!r} {y1!r} A {rx!r} {ry!r} {rot!r} {int(large)} {int(sweep)} {x2!r} {y2!r}"
    (_, (seg,), _), = parse_svg_path(d)  # SVG coordinates, no flip
    assert isinstance(seg, (Arc, EllipticalArc))
    size = max(chord, rx, ry)
    np.testing.assert_allclose(seg.start, p1, atol=1e-9 * size)
    np.testing.assert_allclose(seg.end, p2, atol=1e-9 * size)
    a, b = seg.axes
    scaled = a / rx
    assert math.isclose(b / ry, scaled, rel_tol=1e-9) and scaled >= 1 - 1e-12  # F.6.6: one factor, up
    assert (seg.sweep_deg > 0) == sweep                                         # F.6.5.6
    if scaled > 1 + 1e-9:
        assert math.isclose(abs(seg.sweep_deg), 180.0, rel_tol=1e-6)            # just fits: a half turn
    else:
        assert (abs(seg.sweep_deg) > 180.0) == large or math.isclose(abs(seg.sweep_deg), 180, rel_tol=1e-6)
    # the points lie on the ellipse of centre c, axes (a, b) rotated by rot
    c, s = math.cos(math.radians(rot)), math.sin(math.radians(rot))
    q = (seg.point(np.linspace(0, 1, 41)) - seg.center) @ np.array([[c, -s], [s, c]])
    np.testing.assert_allclose((q[:, 0] / a) ** 2 + (q[:, 1] / b) ** 2, 1.0, atol=1e-9)


def num(v):
    return repr(float(v))


piece = st.one_of(
    st.tuples(st.just("line"), st.floats(0.05, 1.0)),
    # turns near ±180°, the half circle, are left out: there the chord equals the diameter
    # and SVG's endpoint form fixes the centre only to O(sqrt(eps)) (the length to ~1e-8,
    # seen: 3.2e-9 relative for a 180° arc of r = 0.5) — a property of the format, not of
    # the importer; the 1e-9 tolerance below holds away from it
    st.tuples(st.just("arc"), st.floats(0.05, 0.8),
              st.floats(-300, 300).filter(lambda t: abs(t) > 5 and abs(abs(t) - 180) > 2)),
)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(pieces=st.lists(piece, min_size=1, max_size=8), heading=st.floats(0, 360), relative=st.booleans())
def test_random_turtle_seams_are_exact(pieces, heading, relative):
    # build the seam in the robot's frame (y up) by turtle geometry, write it as SVG (y down)
    pos, h = np.array([2.5, 0.0]), math.radians(heading)
    cmds, expect_k, length = ["M 2.5 0"], [], 0.0
    for p in pieces:
        if p[0] == "line":
            new = [float(v) for v in pos + p[1] * np.array([math.cos(h), math.sin(h)])]
            expect_k.append(0.0)
            length += p[1]
        else:
            r, turn = p[1], math.radians(p[2])
            side = 1.0 if turn > 0 else -1.0  # centre to the left for a left turn
            centre = pos + side * r * np.array([-math.sin(h), math.cos(h)])
            new = [float(v) for v in centre + (pos - centre) @ np.array([[math.cos(turn), math.sin(turn)],
                                                                             [-math.sin(turn), math.cos(turn)]])]
            h += turn
            expect_k.append(side / r)
            length += r * abs(turn)
        if p[0] == "line":
            cmds.append(f"l {num(new[0] - pos[0])} {num(pos[1] - new[1])}" if relative
                        else f"L {num(new[0])} {num(-new[1])}")
        else:
            # on screen a left turn (robot frame) is sweep-flag 0 (counter-clockwise on screen)
            flags = f"{int(abs(turn) > math.pi)} {0 if turn > 0 else 1}"
            end = f"{num(new[0] - pos[0])} {num(pos[1] - new[1])}" if relative else f"{num(new[0])} {num(-new[1])}"
            cmds.append(f"{'a' if relative else 'A'} {num(r)} {num(r)} 0 {flags} {end}")
        pos = np.array([float(new[0]), float(new[1])])
    path = path_from_svg(" ".join(cmds))
    assert len(path.segments) == len(pieces)
    assert math.isclose(path.total, length, rel_tol=1e-9)
    assert math.isclose(ArcLengthTable(path).total, length, rel_tol=1e-9)
    for k, seg in enumerate(path.segments):
        assert isinstance(seg, Line if pieces[k][0] == "line" else Arc)
        u = np.linspace(path.joins[k], path.joins[k + 1], 9)[1:-1]
        d1, d2 = path.derivative(u, 1), path.derivative(u, 2)
        kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
        np.testing.assert_allclose(kappa, expect_k[k], rtol=1e-7, atol=1e-7)
    # the seam is tangent-continuous: p' has no jump at any join (|dp/du| = L on lines and arcs)
    b = path.breakpoints
    np.testing.assert_allclose(path.derivative(b, 1, side="left"), path.derivative(b, 1), rtol=1e-6, atol=1e-6 * length)
    np.testing.assert_allclose(path.end, pos, atol=1e-9)
