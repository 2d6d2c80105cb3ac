"""Paths with stationary points (|dp/du| = 0 at isolated u): cusps, retracted Bézier
handles, reparameterisations.  Against closed forms (astroid 6a, cardioid 8a, Bézier
tangent limits, the curvature's |s - s_b|^-1/2 law at a retracted handle), an independent
quadrature (scipy.integrate.quad of hand-written speeds) and the inverse's round trip.

Hand expansions used below (v = u - u_b):
- astroid (2.2 + a cos^3 u, a sin^3 u), a = 0.4: at u = pi/2, p ~ (2.2 - a v^3, a - 1.5 a v^2):
  arriving upwards (0, 1), leaving downwards (0, -1); at u = pi, p' ~ (3 a v, -3 a v^2):
  arriving (-1, 0), leaving (1, 0).  Length 6 a = 2.4, a quarter 1.5 a = 0.6.
- cardioid r = a (1 - cos u), a = 0.3: length 8 a = 2.4; at u = 0, p - p0 ~ (a u^2 / 2, a u^3 / 2):
  the start's tangent (1, 0), the end's (-1, 0).
- heart (x = 2.2 + 0.48 sin^3 u, y = 0.03 (13 cos u - 5 cos 2u - 2 cos 3u - cos 4u)): at
  u = pi, x ~ 2.2 - 0.48 v^3, y ~ -0.51 + 0.465 v^2, so the bottom is a cusp (the tangent
  turns 180 deg: arriving (0, -1), leaving (0, 1)); at u = 0 (the start) y ~ 0.15 + 0.615 u^2:
  leaving (0, 1), and the end (u = 2 pi) arrives (0, -1).
- cubic Bézier with P1 = P0: p'(t) = 6 t D + 3 t^2 (F - 2 D), D = P2 - P0, F = P3 - P2, so the
  start's tangent is D / |D| and kappa = cross(D, F) / (12 |D|^3 t) + O(1), s = 3 |D| t^2 + O(t^3):
  kappa sqrt(s) -> sqrt(3) cross(D, F) / (12 |D|^(5/2)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from robopt.errors import InputError
from robopt.paths import (ArcLengthTable, Bezier, CompositePath, ExpressionPath, Line,
                          path_from_svg)
from robopt.planning import check_grid

TWO_PI = 2.0 * math.pi

ASTROID = ExpressionPath("2.2+0.4*cos(u)**3", "0.4*sin(u)**3", (0.0, TWO_PI))
CARDIOID = ExpressionPath("2.0+0.3*(1-cos(u))*cos(u)", "0.2+0.3*(1-cos(u))*sin(u)", (0.0, TWO_PI))
HEART = ExpressionPath("2.2+0.03*16*sin(u)**3",
                       "0.03*(13*cos(u)-5*cos(2*u)-2*cos(3*u)-cos(4*u))", (0.0, TWO_PI))
HANDLE = Bezier([(1.6, -0.5), (1.6, -0.5), (2.6, -0.8), (3.0, 0.4)])      # the brief's
HANDLE_END = Bezier([(1.6, -0.5), (2.0, 0.4), (3.0, 0.4), (3.0, 0.4)])     # retracted at the end
LOOP_CUSP = Bezier([(1.8, -0.2), (2.8, 0.8), (1.8, 0.8), (2.8, -0.2)])    # a cusp at t = 1/2
# the astroid started off a cusp: its cusps fall between the table's grid nodes
ASTROID_SHIFTED = ExpressionPath("2.2+0.4*cos(u)**3", "0.4*sin(u)**3", (0.1, 0.1 + TWO_PI))
# reparameterisations: stationary in u, but smooth curves (bounded curvature, no turn)
LINE_U3 = ExpressionPath("2.2+0.4*u**3", "0.1*u**3", (-1.0, 1.0))
CIRCLE_U3 = ExpressionPath("2.2+0.4*cos(pi*u**3)", "0.4*sin(pi*u**3)", (-1.0, 1.0))

ALL = [ASTROID, CARDIOID, HEART, HANDLE, HANDLE_END, LOOP_CUSP, ASTROID_SHIFTED, LINE_U3, CIRCLE_U3]


def heart_speed(u):
    """|dp/du| of the heart by hand (u in [0, 2 pi])."""
    dx = 0.48 * 3 * math.sin(u) ** 2 * math.cos(u)
    dy = 0.03 * (-13 * math.sin(u) + 10 * math.sin(2 * u) + 6 * math.sin(3 * u) + 4 * math.sin(4 * u))
    return math.hypot(dx, dy)


def test_lengths_against_closed_forms_and_an_independent_quadrature():
    assert ArcLengthTable(ASTROID).total == pytest.approx(6 * 0.4, rel=1e-14)
    assert ArcLengthTable(ASTROID_SHIFTED).total == pytest.approx(6 * 0.4, rel=1e-13)
    assert ArcLengthTable(CARDIOID).total == pytest.approx(8 * 0.3, rel=1e-14)
    heart, _ = quad(heart_speed, 0.0, TWO_PI, points=[math.pi], epsabs=0.0, epsrel=1e-13, limit=400)
    assert ArcLengthTable(HEART).total == pytest.approx(heart, rel=2e-13)
    assert ArcLengthTable(LINE_U3).total == pytest.approx(2 * math.hypot(0.4, 0.1), rel=1e-14)
    assert ArcLengthTable(CIRCLE_U3).total == pytest.approx(TWO_PI * 0.4, rel=1e-13)
    # the loop's cusp: |q'(t)| = 3 sqrt(2) |1 - 2t| ... integrated by quad on both halves
    speed = lambda t: float(np.hypot(*LOOP_CUSP.derivative(np.array([t]))[0]))  # noqa: E731
    ref = quad(speed, 0, 0.5, epsrel=1e-13)[0] + quad(speed, 0.5, 1, epsrel=1e-13)[0]
    assert ArcLengthTable(LOOP_CUSP).total == pytest.approx(ref, rel=1e-13)
    assert CompositePath([LOOP_CUSP]).total == pytest.approx(ref, rel=1e-12)


def test_stationary_points_are_found_and_located():
    t = ArcLengthTable(ASTROID)
    np.testing.assert_allclose(t.stationary_u, [0, 0.25, 0.5, 0.75, 1], atol=1e-15)
    np.testing.assert_allclose(t.stationary_s, [0, 0.6, 1.2, 1.8, 2.4], atol=1e-13)
    # interior ones are breakpoints; u_of_s maps them to their exact parameters
    np.testing.assert_allclose(t.breakpoints_s, [0.6, 1.2, 1.8], atol=1e-13)
    np.testing.assert_array_equal(t.u_of_s(t.breakpoints_s), t.stationary_u[1:-1])
    # between grid nodes: cusps at u = pi/2, pi, 3 pi/2, 2 pi, i.e. path parameter (k pi/2 - 0.1)/2 pi
    t = ArcLengthTable(ASTROID_SHIFTED)
    exact = (np.arange(1, 5) * math.pi / 2 - 0.1) / TWO_PI
    np.testing.assert_allclose(t.stationary_u, exact, atol=1e-13)
    first = 1.5 * 0.4 * (1 - math.sin(0.1) ** 2)  # the arc from u = 0.1 to the cusp at pi/2
    np.testing.assert_allclose(t.stationary_s, first + 0.6 * np.arange(4), atol=1e-12)
    t = ArcLengthTable(HEART)
    np.testing.assert_allclose(t.stationary_u, [0, 0.5, 1], atol=1e-15)
    assert t.stationary_s[1] == pytest.approx(t.total / 2, rel=1e-14)  # symmetric about x = 2.2
    t = ArcLengthTable(LOOP_CUSP)
    np.testing.assert_allclose(t.stationary_u, [0.5], atol=1e-14)
    np.testing.assert_array_equal(ArcLengthTable(HANDLE).stationary_u, [0.0])
    np.testing.assert_array_equal(ArcLengthTable(HANDLE_END).stationary_u, [1.0])
    np.testing.assert_array_equal(ArcLengthTable(LINE_U3).stationary_u, [0.5])
    # a regular path has none, and its breakpoints are only its own
    t = ArcLengthTable(Line((0, 0), (1, 0)))
    assert t.stationary_u.size == 0 and t.breakpoints_s.size == 0


@pytest.mark.parametrize("path, s_index, left, right", [
    (ASTROID, 1, (0, 1), (0, -1)),
    (ASTROID, 2, (-1, 0), (1, 0)),
    (ASTROID, 3, (0, -1), (0, 1)),
    (HEART, 1, (0, -1), (0, 1)),
    (LOOP_CUSP, 0, (0, 1), (0, -1)),
])
def test_one_sided_tangents_at_cusps(path, s_index, left, right):
    t = ArcLengthTable(path)
    sb = t.stationary_s[s_index:s_index + 1]
    np.testing.assert_allclose(t.tangent_at_s(sb, side="left"), [left], atol=1e-12)
    np.testing.assert_allclose(t.tangent_at_s(sb, side="right"), [right], atol=1e-12)
    # the limit agrees with the tangent just beside (1e-8 of the length away)
    d = 1e-8 * t.total
    near_l = t.tangent_at_s(sb - d)
    near_r = t.tangent_at_s(sb + d)
    assert np.hypot(*(near_l - left).T)[0] < 1e-3 and np.hypot(*(near_r - right).T)[0] < 1e-3


def test_tangents_at_stationary_ends_and_retracted_handles():
    t = ArcLengthTable(CARDIOID)
    np.testing.assert_allclose(t.tangent_at_s([0.0]), [[1, 0]], atol=1e-12)
    np.testing.assert_allclose(t.tangent_at_s([t.total], side="left"), [[-1, 0]], atol=1e-12)
    t = ArcLengthTable(HEART)
    np.testing.assert_allclose(t.tangent_at_s([0.0]), [[0, 1]], atol=1e-12)
    np.testing.assert_allclose(t.tangent_at_s([t.total]), [[0, -1]], atol=1e-12)
    # retracted handles: towards the next distinct control point
    d = np.array([1.0, -0.3])
    np.testing.assert_allclose(ArcLengthTable(HANDLE).tangent_at_s([0.0]), [d / np.hypot(*d)], atol=1e-15)
    t = ArcLengthTable(HANDLE_END)
    d = np.array([1.0, 0.0])  # P3 - P1 = (3.0, 0.4) - (2.0, 0.4)
    np.testing.assert_allclose(t.tangent_at_s([t.total], side="left"), [d], atol=1e-15)
    # reparameterised smooth curves: the tangent does not turn
    t = ArcLengthTable(LINE_U3)
    e = np.array([0.4, 0.1]) / math.hypot(0.4, 0.1)
    for side in ("left", "right"):
        np.testing.assert_allclose(t.tangent_at_s(t.stationary_s, side=side), [e], atol=1e-12)
    t = ArcLengthTable(CIRCLE_U3)  # at phi = 0: the point (2.6, 0), moving up
    np.testing.assert_allclose(t.point_at_s(t.stationary_s), [[2.6, 0.0]], atol=1e-15)
    # p'' vanishes here too (phi = pi u^3): the limit is read 1e-12 x length beside the point,
    # where the tangent has turned by that arc over the radius, 1e-12 * 2.5 / 0.4 = 6.3e-12
    for side in ("left", "right"):
        np.testing.assert_allclose(t.tangent_at_s(t.stationary_s, side=side), [[0, 1]], atol=1e-11)


def test_curvature_is_unbounded_at_a_retracted_handle_like_s_to_the_minus_half():
    # closed form kappa sqrt(s) -> sqrt(3) cross(D, F) / (12 |D|^(5/2)); the O(1) remainder
    # decides the digits: 0.04 % at s = 1e-7 L, 0.004 % at 1e-9 L (measured), so 1e-3
    P0, _, P2, P3 = (np.array(p) for p in HANDLE.points)
    D, F = P2 - P0, P3 - P2
    limit = math.sqrt(3) * (D[0] * F[1] - D[1] * F[0]) / (12 * np.hypot(*D) ** 2.5)
    t = ArcLengthTable(HANDLE)
    for rel in (1e-7, 1e-9):
        s = rel * t.total
        assert t.curvature_at_s([s])[0] * math.sqrt(s) == pytest.approx(limit, rel=1e-3)
    assert ArcLengthTable(HANDLE).stationary_unbounded.tolist() == [True]
    assert ArcLengthTable(ASTROID).stationary_unbounded.all()
    # reparameterisations keep their bounded curvature: 0 on the line, 1/0.4 on the circle
    t = ArcLengthTable(LINE_U3)
    assert t.stationary_unbounded.tolist() == [False]
    assert np.abs(t.curvature_at_s(np.linspace(0, t.total, 2001))).max() < 1e-9
    t = ArcLengthTable(CIRCLE_U3)
    assert t.stationary_unbounded.tolist() == [False]
    np.testing.assert_allclose(t.curvature_at_s(t.stationary_s), [2.5], rtol=1e-6)


@pytest.mark.parametrize("path", ALL, ids=lambda p: repr(p)[:40])
def test_round_trip_near_the_stationary_points(path):
    t = ArcLengthTable(path)
    for ub in t.stationary_u:
        for side in (-1.0, 1.0):
            off = np.array([1e-8, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2])
            u = ub + side * off
            keep = (u >= 0) & (u <= 1)
            u, off = u[keep], off[keep]
            if not u.size:
                continue
            s = t.s_of_u(u)
            back = t.u_of_s(s)
            # in position always (a stationary point maps a whole window of u to nearly one s:
            # within 1e-12 x length of s_b, u_of_s returns u_b exactly)
            np.testing.assert_allclose(path.point(back), path.point(u), atol=1e-13)
            np.testing.assert_allclose(t.s_of_u(back), s, atol=1e-14 * t.total)
            # in u outside that window: the error is the rounding of s over ds/du = |p'(u)|
            far = np.abs(s - t.s_of_u([ub])[0]) > 1e-11 * t.total
            bound = 64 * np.finfo(float).eps * t.total / np.hypot(*path.derivative(u[far]).T)
            assert np.all(np.abs(back[far] - u[far]) <= bound)
            assert far.sum() >= 2
    # dense in s over the whole path and around each stationary point: s(u(s)) = s,
    # u(s) non-decreasing
    around = [np.clip(sb + np.linspace(-0.02, 0.02, 2001) * t.total, 0, t.total) for sb in t.stationary_s]
    s = np.unique(np.concatenate([np.linspace(0.0, t.total, 20001)] + around))
    u = t.u_of_s(s)
    assert np.all(np.diff(u) >= 0.0)
    np.testing.assert_allclose(t.s_of_u(u), s, atol=4e-15 * t.total)
    # without Newton polishing the monotone (PCHIP) start is monotone too (to rounding:
    # s values one ulp apart) and finite
    rough = ArcLengthTable(path, refine=False).u_of_s(s)
    assert np.all(np.diff(rough) >= -1e-16) and np.all(np.isfinite(rough))


@pytest.mark.parametrize("path", ALL, ids=lambda p: repr(p)[:40])
def test_finite_frames_on_the_planners_grids(path):
    t = ArcLengthTable(path)
    sg = check_grid(t, 1000)
    sf = np.r_[(sg[:-1, None] + np.diff(sg)[:, None] * (np.arange(4) / 4)[None, :]).ravel(), sg[-1]]
    for s in (sg, sf, t.stationary_s, np.r_[0.0, t.total]):
        for side in ("left", "right"):
            p, p1, p2 = t.frame_at_s(s, side=side)
            k = t.curvature_at_s(s, side=side)
            for a in (p, p1, p2, k, t.second_at_s(s, side=side), t.tangent_at_s(s, side=side)):
                assert np.all(np.isfinite(a))
            np.testing.assert_allclose(np.hypot(*p1.T), 1.0, atol=1e-12)   # unit tangents
            # capped at a stationary point: the value 1e-9 x length beside it, |p''| = |kappa|
            np.testing.assert_allclose(np.hypot(*p2.T), np.abs(k), rtol=1e-9, atol=1e-9)


def test_svg_and_bezier_retracted_handles_are_accepted():
    # the brief's: used to be refused with "a Bézier whose control point next to its start ..."
    p = path_from_svg("M 0 0 C 0 0 50 80 100 0", scale=0.008, offset=(2.0, -0.3))
    assert [s.kind for s in p.segments] == ["bezier"]
    t = ArcLengthTable(p)
    d = np.array([0.4, -0.64])  # P2 - P0 = 0.008 (50, -80) after the y flip
    np.testing.assert_allclose(t.tangent_at_s([0.0]), [d / np.hypot(*d)], atol=1e-15)
    # S after a line reflects nothing: its first control point is the current point.  The
    # join turns from (1, 0) to the direction of the second control point, (1, 1) in SVG's
    # y-down frame: 45 deg, and it is a stationary point on its right
    p = path_from_svg("M 0 0 L 1 0 S 2 1 3 0")
    t = ArcLengthTable(p)
    np.testing.assert_allclose(t.tangent_at_s(t.breakpoints_s, side="left"), [[1, 0]], atol=1e-15)
    np.testing.assert_allclose(t.tangent_at_s(t.breakpoints_s), [[2 ** -0.5, -2 ** -0.5]], atol=1e-15)
    assert t.stationary_unbounded.tolist() == [True]
    # zero-length cubics are still drawn as nothing; a Bézier on its chord stays a line
    assert [s.kind for s in path_from_svg("M 0 0 C 0 0 0 0 0 0 L 1 0").segments] == ["line"]
    assert [s.kind for s in path_from_svg("M 0 0 C 0 0 1 0 1 0").segments] == ["line"]


def test_what_stays_refused():
    with pytest.raises(InputError, match="not all the same point"):
        Bezier([(1, 1), (1, 1), (1, 1)])
    with pytest.raises(InputError, match="positive finite length"):
        ArcLengthTable(ExpressionPath("2", "1", (0.0, 1.0)))
    # a pause in the middle: x stays 0 for u in [0, 0.5], path parameter [0.5, 0.75]
    pause = ExpressionPath("min(u, 0) + max(u - 0.5, 0)", "0", (-1.0, 1.0))
    with pytest.raises(InputError, match=r"vanishes over a whole interval, path parameter u from 0.5 to 0.75") as info:
        ArcLengthTable(pause)
    assert info.value.field == "path"
