"""A suite of varied desired paths for the synthesis (issue #12), none of them the
thesis's four, all inside the workspace of the thesis's fig. 19 arm
(examples/thesis-1984.toml: links 1.5, 1.17, 0.833 ft, reach 3.503 ft from J1).

``SUITE`` lists (name, path, web_speed): the path in ft, ``web_speed`` in ft/s
along +y for paths drawn on the moving fabric (frame = "web"), else 0.
``FAST`` names the subset run in the test suite; bench/bench_synthesis_suite.py
runs them all.
"""

from __future__ import annotations

import numpy as np

from robopt.kinematics import end_effector
from robopt.paths import Arc, ArcLengthTable, Circle, Ellipse, ExpressionPath, Line, Polyline, SplinePath
from robopt.simulate import simulate
from robopt.torque import FourierTorque, PiecewiseFourierTorque


def rounded_rectangle(center, width, height, radius, samples_per_corner=8):
    """Points of a rounded rectangle (ft), anticlockwise from the middle of the right side."""
    cx, cy = center
    hx, hy = width / 2 - radius, height / 2 - radius
    pts = [(cx + width / 2, cy)]
    for k, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        a0 = k * np.pi / 2
        for a in np.linspace(a0, a0 + np.pi / 2, samples_per_corner):
            pts.append((cx + sx * hx + radius * np.cos(a), cy + sy * hy + radius * np.sin(a)))
    return np.array(pts)


def _suite():
    return [
        ("ellipse upright", Ellipse(center=(2.2, 0.4), axes=(0.45, 0.8)), 0.0),
        ("ellipse rotated 35 deg", Ellipse(center=(2.0, -0.5), axes=(0.7, 0.4), rotation_deg=35.0), 0.0),
        ("ellipse clockwise", Ellipse(center=(2.4, 0.3), axes=(0.6, 0.45), sweep_deg=-360.0), 0.0),
        ("circle", Circle(center=(1.8, 1.0), radius=0.5), 0.0),
        ("circle clockwise from the top", Circle(center=(2.5, -0.6), radius=0.35, start_deg=90.0,
                                                 sweep_deg=-360.0), 0.0),
        ("line diagonal", Line((3.0, -0.5), (1.6, 1.2)), 0.0),
        ("line vertical", Line((2.5, -1.0), (2.5, 1.0)), 0.0),
        ("arc about J1", Arc(center=(0.0, 0.0), radius=2.8, start_deg=-30.0, sweep_deg=70.0), 0.0),
        ("arc clockwise 200 deg", Arc(center=(2.0, 0.2), radius=0.8, start_deg=90.0, sweep_deg=-200.0), 0.0),
        ("rounded rectangle", SplinePath(rounded_rectangle((2.1, 0.2), 1.2, 0.8, 0.2), closed=True), 0.0),
        ("S-curve spline", SplinePath([(3.0, -0.8), (2.6, -0.5), (2.4, 0.0), (2.1, 0.5), (1.7, 0.8)]), 0.0),
        ("figure eight", ExpressionPath("2.3 + 0.6*sin(u)", "0.3*sin(2*u)", u_range=(0.0, 2 * np.pi)), 0.0),
        ("zig-zag polyline", Polyline([(3.0, -0.6), (2.6, -0.2), (2.9, 0.2), (2.5, 0.6), (2.8, 1.0)]), 0.0),
        ("line on the web", Line((2.8, -0.4), (1.8, 0.4), frame="web"), 1.0),
        ("ellipse on the web", Ellipse(center=(2.3, 0.0), axes=(0.5, 0.35), frame="web"), 0.5),
    ]


def resimulated_error(r, path, segments):
    """Structural error (ft^2) of a synthesis result's model from an independent
    re-simulation: robopt.simulate on 40001 equal time steps, the generated path's
    length by chords (relative to the web for web paths), the points where it
    reaches k S / m by linear interpolation, against this module's own equal-arc
    points of the path.  Returns (error, generated points (m+1, 2))."""
    arm = r.arm
    table = ArcLengthTable(path)
    desired, _, _ = table.equal_arc(segments)
    t_end = 1.05 * float(r.times[-1])
    # one Fourier model, or one per stroke (PiecewiseFourierTorque, rebuilt from r.pieces)
    model = (PiecewiseFourierTorque.from_dict(r.pieces, arm.n) if getattr(r, "pieces", None)
             else FourierTorque(tuple(r.x), arm.n))
    sim = simulate(arm, model, t_end=t_end, samples=40001,
                   rtol=1e-11, atol=1e-13)
    p = end_effector(arm, sim.theta)
    if path.frame == "web":
        p[:, 1] -= arm.web_speed * sim.t
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    targets = np.linspace(0.0, table.total, segments + 1)
    assert s[-1] >= targets[-1], "the re-simulated motion does not cover the path"
    g = np.column_stack([np.interp(targets, s, p[:, 0]), np.interp(targets, s, p[:, 1])])
    return float(((g - desired) ** 2).sum()), g


SUITE = _suite()
FAST = ("ellipse rotated 35 deg", "ellipse clockwise", "line vertical", "rounded rectangle",
        "S-curve spline", "line on the web")


#: ft^2: issue #12's acceptance of a default synthesis (exit 0 and the re-simulated error)
ACCEPT = 1e-3


def default_synthesis_accepted(arm, path, segments=20):
    """The default synthesis of ``path``, checked against issue #12's acceptance: converged,
    and the independently re-simulated error (:func:`resimulated_error`) <= ACCEPT.
    Returns (result, re-simulated error, re-simulated points)."""
    from robopt.synthesis import synthesize
    r = synthesize(arm, path, segments=segments)
    assert r.converged, r.message
    e, g = resimulated_error(r, path, segments)
    assert e <= ACCEPT
    return r, e, g


def assert_resimulation_agrees(r, e, g, segments=20):
    """The re-simulated error and points (:func:`resimulated_error`) against the result's
    own: chord length and linear interpolation on 40001 samples, ~1e-7 ft per point; the
    result reported on the user's ``segments``."""
    import pytest
    assert e == pytest.approx(r.structural_error, rel=0.05, abs=2e-6)
    np.testing.assert_allclose(g, r.generated, atol=5e-4)
    assert r.generated.shape == (segments + 1, 2) and r.segments == segments

