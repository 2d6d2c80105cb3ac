"""Path objects: shapes, end points, analytic derivatives, validation."""

import math

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.paths import (
    Arc, Circle, Ellipse, EllipticalArc, ExpressionPath, Line, Polyline, SplinePath,
)

PATHS = [
    Line((3.5, 0.0), (1.5, 0.0)),
    Arc((2.6, 0.0), 0.9, 0.0, 180.0),
    Circle((0.0, 1.0), 2.0, sweep_deg=-360.0),
    Ellipse((2.65, 0.0), (0.85, 0.7)),
    EllipticalArc((1.0, 0.0), (2.5, 1.0), 0.0, 90.0),
    EllipticalArc((1.0, 2.0), (2.0, 0.5), 20.0, -200.0, rotation_deg=35.0),
    ExpressionPath("cos(u) + u", "sin(2*u)", (-1.0, 2.0)),
    SplinePath([[0, 0], [1, 0.5], [2, 0.2], [3, 1.0]]),
    SplinePath([[0, 0], [1, 0], [1.2, 1], [0, 1.3]], closed=True),
    SplinePath([[0, 0], [1, 0.5], [2, 0.2], [3, 1.0], [4, 0.0], [5, 0.3]], smoothing=0.01),
]
IDS = [repr(p)[:40] for p in PATHS]


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_shapes_and_ends(path):
    u = np.linspace(0, 1, 7)
    assert path.point(u).shape == (7, 2)
    assert path.derivative(u, 1).shape == (7, 2) and path.derivative(u, 2).shape == (7, 2)
    assert path.point(0.5).shape == (1, 2)
    np.testing.assert_array_equal(path.start, path.point([0.0])[0])
    np.testing.assert_array_equal(path.end, path.point([1.0])[0])
    if path.closed:
        np.testing.assert_allclose(path.end, path.start, atol=1e-12)


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_derivatives_against_central_differences(path):
    # Central differences, step h = 1e-5: truncation h^2 |p'''| / 6 and rounding
    # eps |p| / h are both below 1e-8 here; second differences below 1e-4.
    u = np.linspace(0.05, 0.95, 13)
    h = 1e-5
    plus, mid, minus = path.point(u + h), path.point(u), path.point(u - h)
    d1 = path.derivative(u, 1)
    np.testing.assert_allclose(d1, (plus - minus) / (2 * h), atol=1e-7 * (1 + np.abs(d1).max()))
    d2 = path.derivative(u, 2)
    np.testing.assert_allclose(d2, (plus - 2 * mid + minus) / h**2, atol=1e-4 * (1 + np.abs(d2).max()))


def test_thesis_curves_geometry():
    # Definitions of SPEC §6 / thesis figs. 20-22 and tables 4-5.
    np.testing.assert_allclose(Ellipse((2.65, 0), (0.85, 0.7)).point([0, 0.25, 0.5]),
                               [[3.5, 0], [2.65, 0.7], [1.8, 0]], atol=1e-15)
    half = Arc((2.6, 0), 0.9, 0, 180)
    np.testing.assert_allclose(half.point([0, 0.5, 1]), [[3.5, 0], [2.6, 0.9], [1.7, 0]], atol=1e-15)
    arc = EllipticalArc((1.0, 0), (2.5, 1.0), 0, 90)
    np.testing.assert_allclose(arc.end, [1.0, 1.0], atol=1e-15)
    assert not half.closed and Ellipse((0, 0), (1, 2)).closed


def test_direction_positive_sweep_is_counter_clockwise():
    ccw = Arc((0, 0), 1.0, 0, 90).derivative([0.0])[0]
    cw = Arc((0, 0), 1.0, 0, -90).derivative([0.0])[0]
    assert ccw[1] > 0 and cw[1] < 0


def test_immutable():
    line = Line((0, 0), (1, 0))
    with pytest.raises(AttributeError):
        line.frame = "web"
    spline = SplinePath([[0, 0], [1, 1], [2, 0]])
    with pytest.raises(ValueError):
        spline.points[0, 0] = 5.0


@pytest.mark.parametrize("make, field", [
    (lambda: Arc((0, 0), -1.0, 0, 90), "radius"),
    (lambda: Arc((0, 0), 1.0, 0, 0.0), "sweep_deg"),
    (lambda: Arc((0, 0), 1.0, 0, 400.0), "sweep_deg"),
    (lambda: Ellipse((0, 0), (1.0, 0.0)), "axes[1]"),
    (lambda: Ellipse((0, float("nan")), (1.0, 1.0)), "center[1]"),
    (lambda: Ellipse((0, 0, 0), (1.0, 1.0)), "center"),
    (lambda: Line((0, 0), (0, 0)), "end"),
    (lambda: Line((0, 0), (1, 0), frame="moving"), "frame"),
    (lambda: Line((0, "1"), (1, 0)), "start[1]"),
    (lambda: Polyline([[0, 0], [0, 0]]), "points"),
    (lambda: SplinePath([[0, 0], [1, 1]], closed=True), "points"),
    (lambda: SplinePath([[0, 0], [1, np.inf]]), "points[1][1]"),
    (lambda: SplinePath([[0, 0], [1, 1], [2, 0]], smoothing=-1.0), "smoothing"),
])
def test_constructor_errors_name_the_field(make, field):
    with pytest.raises(InputError) as info:
        make()
    assert info.value.field == field


def test_parameter_checked():
    line = Line((0, 0), (1, 0))
    with pytest.raises(InputError, match="'u'"):
        line.point([1.5])
    with pytest.raises(InputError, match="'u'"):
        line.point([np.nan])
    with pytest.raises(InputError, match="order"):
        line.derivative([0.5], order=3)
    np.testing.assert_allclose(line.point([1 + 1e-12]), [[1.0, 0.0]])  # rounding slack clipped


def test_polyline_is_chord_length_parameterised():
    poly = Polyline([[0, 0], [3, 0], [3, 1]])
    np.testing.assert_allclose(poly.point([0.75, 1.0]), [[3, 0], [3, 1]], atol=1e-15)
    np.testing.assert_allclose(np.hypot(*poly.derivative(np.linspace(0, 1, 9)).T), 4.0)
    np.testing.assert_allclose(poly.breakpoints, [0.75])
    np.testing.assert_allclose(poly.derivative([0.75]), [[0.0, 4.0]])  # right segment at a vertex
    assert isinstance(poly.smoothed(), SplinePath)


def test_spline_interpolates_and_detects_closure():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    ring = SplinePath(pts)
    assert ring.closed  # first == last
    chord = np.concatenate(([0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T)))) / 4.0
    np.testing.assert_allclose(ring.point(chord), pts, atol=1e-14)
    # periodic: C2 where the ends meet
    np.testing.assert_allclose(ring.derivative([0.0], 1), ring.derivative([1.0], 1), atol=1e-12)
    np.testing.assert_allclose(ring.derivative([0.0], 2), ring.derivative([1.0], 2), atol=1e-10)
    assert not SplinePath(pts[:-1]).closed


def test_spline_two_points_is_a_line():
    seg = SplinePath([[0, 0], [2, 1]])
    np.testing.assert_allclose(seg.point([0.5]), [[1.0, 0.5]], atol=1e-15)
    np.testing.assert_allclose(seg.derivative([0.3], 2), [[0.0, 0.0]], atol=1e-15)


def test_smoothing_spline_stays_near_noisy_points():
    rng = np.random.default_rng(7)
    t = np.linspace(0, math.pi, 200)
    clean = np.column_stack((np.cos(t), np.sin(t)))
    noisy = clean + rng.normal(scale=0.003, size=clean.shape)
    budget = 200 * 2 * 0.003**2  # expected sum of squared noise
    smooth = SplinePath(noisy, smoothing=budget)
    # the documented guarantee (FITPACK's): squared residuals at the data's
    # chord-length parameters sum to at most the smoothing factor
    chord = np.concatenate(([0], np.cumsum(np.hypot(*np.diff(noisy, axis=0).T))))
    residual = np.sum((smooth.point(chord / chord[-1]) - noisy) ** 2)
    assert residual <= budget * (1 + 1e-3)
    assert np.abs(np.hypot(*smooth.sample(500).T) - 1.0).max() < 0.01
    assert smooth.breakpoints.size < 20  # far fewer knots than the 200 points


def test_to_dict_fields():
    assert Line((0, 0), (1, 0), name="a", frame="web").to_dict() == {
        "type": "line", "start": [0.0, 0.0], "end": [1.0, 0.0], "frame": "web", "name": "a"}
    assert Arc((2.6, 0), 0.9, 0, 180).to_dict() == {
        "type": "arc", "center": [2.6, 0.0], "radius": 0.9, "start_deg": 0.0, "sweep_deg": 180.0}
