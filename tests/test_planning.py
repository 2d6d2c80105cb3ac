"""robopt.planning: IK along a path, timing law, exact torques, top speed, sizing.

References
----------
* Fig. 19 arm (thesis_arm) on the thesis ellipse of tables 4-5 (centre
  (2.65, 0), semi-axes (0.85, 0.7), from (3.5, 0) CCW once round), tool
  angle held at 0°, |T| <= 20 lb·ft on every motor: V* = 1.7996 ft/s,
  limited by T12 at the start point, where the arm is nearly stretched
  (issue's reference figure).  Matched to 0.1 %.
* Closed forms: the two-link closed form (wrist = p − L3 (1, 0)), T(V) = V² τ,
  V* = sqrt(Tmax/|τ|) and finite differences of the exact derivatives.
"""

from __future__ import annotations

from pathlib import Path as FsPath

import numpy as np
import pytest

from robopt.dynamics import inverse_dynamics
from robopt.errors import InfeasibleError, InputError
from robopt.ik import analytic_two_link
from robopt.kinematics import end_effector
from robopt.model import Link, thesis_arm
from robopt.paths import ArcLengthTable, Circle, Line, load_path
from robopt import planning as pl

ROOT = FsPath(__file__).resolve().parents[1]
ELLIPSE = ROOT / "examples" / "paths" / "ellipse.toml"


@pytest.fixture(scope="module")
def ellipse():
    return ArcLengthTable(load_path(ELLIPSE))


@pytest.fixture(scope="module")
def arm19():
    return thesis_arm()


# ---------------------------------------------------------------- 1. IK along the path

def test_tool_held_matches_two_link_closed_form(arm19, ellipse):
    ik = pl.path_ik(arm19, ellipse, samples=201, redundancy="tool", hold=0.0)
    assert ik.free == (0, 1)
    assert np.all(ik.theta[:, 2] == 0.0)
    # wrist point p − L3 (1, 0), solved by the two-link closed form
    wrist = ik.points - np.array([arm19.lengths[2], 0.0])
    pair = analytic_two_link(1.5, 1.17, wrist, ik.elbow)
    d = np.angle(np.exp(1j * (ik.theta[:, :2] - pair)))
    assert np.max(np.abs(d)) < 1e-12
    assert np.max(np.abs(end_effector(arm19, ik.theta) - ik.points)) < 1e-12
    # continuity (unwrapped): no jumps bigger than the path's own variation
    assert np.max(np.abs(np.diff(ik.theta, axis=0))) < 0.2


def test_first_held_default_is_initial_angle(arm19):
    arm = arm19.with_(theta0=(0.2, 0.0, 0.0))
    circle = Circle(center=(2.4, 0.3), radius=0.3)
    ik = pl.path_ik(arm, circle, samples=101, redundancy="first")
    assert ik.free == (1, 2)
    assert np.all(ik.theta[:, 0] == 0.2)
    assert np.max(np.abs(end_effector(arm, ik.theta) - ik.points)) < 1e-12


def test_elbow_default_follows_initial_configuration(arm19, ellipse):
    up = arm19.with_(theta0=(-0.3, 0.5, 0.0))   # relative angle of the pair > 0
    down = arm19.with_(theta0=(0.3, -0.5, 0.0))
    assert pl.path_ik(up, ellipse, samples=11, hold=0.0).elbow == 1
    assert pl.path_ik(down, ellipse, samples=11, hold=0.0).elbow == -1
    assert pl.path_ik(arm19, ellipse, samples=11, hold=0.0, elbow=-1).elbow == -1


@pytest.mark.parametrize("redundancy", ["first", "tool"])
def test_exact_derivatives_against_finite_differences(arm19, redundancy):
    circle = ArcLengthTable(Circle(center=(2.4, 0.3), radius=0.3))
    s = np.linspace(0.1, 1.8, 7)
    h = 1e-4
    ik = pl.path_ik(arm19, circle, s=s, redundancy=redundancy, hold=0.1)
    ip = pl.path_ik(arm19, circle, s=s + h, redundancy=redundancy, hold=0.1)
    im = pl.path_ik(arm19, circle, s=s - h, redundancy=redundancy, hold=0.1)
    d1 = (ip.theta - im.theta) / (2 * h)
    d2 = (ip.theta - 2 * ik.theta + im.theta) / h**2
    assert np.max(np.abs(d1 - ik.dtheta)) < 1e-6
    assert np.max(np.abs(d2 - ik.ddtheta)) < 1e-4


def test_unreachable_path_names_s_and_point(arm19):
    line = Line(start=(2.0, 0.0), end=(4.0, 0.0))
    with pytest.raises(InfeasibleError, match=r"unreachable at s = .*point \("):
        pl.path_ik(arm19, line, samples=101, hold=0.0)


def test_singularity_inside_the_path_raises(arm19):
    # the wrist (p − L3 x̂) runs on a circle of radius 0.3 about (2.37, 0), which
    # touches |wrist| = L1 + L2 = 2.67 at its midpoint: stretched mid-path
    arc = Circle(center=(2.37 + 0.833, 0.0), radius=0.3, start_deg=-90, sweep_deg=180)
    with pytest.raises(pl.SingularPathError, match="singularity at s = .*stretched"):
        pl.path_ik(arm19, arc, samples=101, hold=0.0)


def test_singular_end_point_is_allowed(arm19):
    line = Line(start=(1.5 + 1.17 + 0.833, 0.0), end=(2.5, 0.5))
    ik = pl.path_ik(arm19, line, samples=51, hold=0.0)
    assert ik.min_sin < 1e-6


def test_bad_inputs(arm19, ellipse):
    with pytest.raises(InputError):
        pl.path_ik(arm19, ellipse, redundancy="middle")
    with pytest.raises(InputError):
        pl.path_ik(arm19, ellipse, hold=[0.0, 1.0])
    with pytest.raises(InputError):
        pl.timed_motion(arm19, ellipse, -1.0)


# ---------------------------------------------------------------- 2-3. timing and torques

def test_timing_law_absolute(arm19, ellipse):
    ik = pl.path_ik(arm19, ellipse, samples=51, hold=0.0)
    m = pl.timed_motion(arm19, ellipse, 1.3, samples=51, hold=0.0)
    assert np.allclose(m.t, ik.s / 1.3)
    assert np.allclose(m.omega, 1.3 * ik.dtheta, rtol=0, atol=1e-12)
    assert np.allclose(m.alpha, 1.69 * ik.ddtheta, rtol=0, atol=1e-12)


def test_v_squared_scaling(arm19, ellipse):
    """T(2V) = 4 T(V) exactly without gravity, web or load."""
    T1 = pl.path_torques(arm19, pl.timed_motion(arm19, ellipse, 0.9, samples=101, hold=0.0))
    T2 = pl.path_torques(arm19, pl.timed_motion(arm19, ellipse, 1.8, samples=101, hold=0.0))
    assert np.max(np.abs(T2 - 4 * T1)) <= 1e-12 * np.max(np.abs(T2))
    T, ne = pl.path_torques(arm19, pl.timed_motion(arm19, ellipse, 0.9, samples=101, hold=0.0),
                            pins=True)
    assert np.allclose(ne.torque, T, atol=1e-10)
    assert ne.pin_force.shape == (101, 3, 2)


def test_web_frame_timing_and_derivatives(arm19):
    """Web path: end effector at p(s) + (0, v0 t); ω, α match finite differences."""
    arm = arm19.with_(web_speed=0.4)
    path = Circle(center=(2.6, -0.3), radius=0.3, frame="web")
    tab = ArcLengthTable(path)
    V = 1.1
    m = pl.timed_motion(arm, tab, V, samples=2001, hold=0.0)
    assert m.web_speed == 0.4
    want = tab.point_at_s(m.s) + np.stack([0 * m.t, 0.4 * m.t], axis=1)
    assert np.max(np.abs(end_effector(arm, m.theta) - want)) < 1e-12
    dt = m.t[1] - m.t[0]
    w_fd = np.gradient(m.theta, dt, axis=0)
    a_fd = np.gradient(m.omega, dt, axis=0)
    assert np.max(np.abs(w_fd[2:-2] - m.omega[2:-2])) < 1e-4
    assert np.max(np.abs(a_fd[2:-2] - m.alpha[2:-2])) < 1e-3 * np.max(np.abs(m.alpha))


# ---------------------------------------------------------------- 4. top speed

def test_fig19_ellipse_top_speed(arm19, ellipse):
    """Issue reference: V* = 1.7996 ft/s, T12 binds at the start (3.5, 0)."""
    r = pl.max_speed(arm19, ellipse, torque_max=20.0, redundancy="tool", hold=0.0)
    assert r.method == "closed form"
    assert r.v_max == pytest.approx(1.7996, rel=1e-3)
    assert r.limiting_name == "T12" and r.limiting_motor == 0 and r.limit_kind == "torque"
    assert r.limiting_s < 0.01 * r.path_length
    assert np.allclose(r.limiting_point, (3.5, 0.0), atol=0.01)
    assert r.overshoot <= 1 + 1e-9
    assert r.lap_time == pytest.approx(r.path_length / r.v_max)
    assert r.peak_torque[0] == pytest.approx(20.0, rel=1e-3)
    # closed form on the samples: sqrt(Tmax / max|τ|)
    ik = pl.path_ik(arm19, ellipse, samples=1001, hold=0.0)
    tau = inverse_dynamics(arm19, ik.theta, ik.dtheta, ik.ddtheta)
    assert r.v_max <= np.sqrt(20.0 / np.abs(tau[:, 0]).max()) + 1e-12


def test_bisection_agrees_with_closed_form(arm19, ellipse):
    a = pl.max_speed(arm19, ellipse, torque_max=20.0, hold=0.0, samples=201)
    b = pl.max_speed(arm19, ellipse, torque_max=20.0, hold=0.0, samples=201, method="bisect")
    assert b.method == "bisection"
    # the closed form polishes the peak between samples, so it is at most the sampled bound
    assert a.v_max <= b.v_max * (1 + 1e-9)
    assert b.v_max == pytest.approx(a.v_max, rel=2e-3)


def test_joint_speed_bound_binds(arm19, ellipse):
    r0 = pl.max_speed(arm19, ellipse, torque_max=20.0, hold=0.0, samples=201)
    m = r0.motion
    peak = np.abs(m.joint_speed).max(axis=0)
    links = list(arm19.links)
    links[1] = Link(**{**links[1].__dict__, "speed_max": 0.5 * peak[1]})
    arm = arm19.with_(links=tuple(links))
    r = pl.max_speed(arm, ellipse, torque_max=20.0, hold=0.0, samples=201)
    assert r.limit_kind == "speed" and r.limiting_name == "T23"
    assert r.v_max == pytest.approx(0.5 * r0.v_max, rel=1e-3)
    assert np.abs(r.motion.joint_speed[:, 1]).max() <= 0.5 * peak[1] * (1 + 1e-9)


def test_web_line_bisection_equivalent_absolute_line(arm19):
    """A web-frame line along −y with the web at +v0 is, absolutely, a line traced at
    the constant speed V − v0: its torques are (V − v0)² τ_abs (closed form)."""
    v0 = 0.5
    arm = arm19.with_(web_speed=v0)
    x, y0, L = 2.8, 0.6, 1.0
    path = Line(start=(x, y0), end=(x, y0 - L), frame="web")
    r = pl.max_speed(arm, path, torque_max=(5.0, 5.0, 5.0), hold=0.0, samples=401)
    assert r.method == "bisection"
    V = r.v_max
    assert V > v0
    assert r.peak_torque.max() / 5.0 == pytest.approx(1.0, abs=1e-6)
    # the absolute path actually traced (r.torque is on the verified fine grid):
    # from (x, y0) down by L (V − v0)/V at speed V − v0
    L_abs = L * (V - v0) / V
    absline = ArcLengthTable(Line(start=(x, y0), end=(x, y0 - L_abs)))
    ik = pl.path_ik(arm19, absline, samples=r.check_samples, hold=0.0)
    tau = inverse_dynamics(arm19, ik.theta, ik.dtheta, ik.ddtheta)
    assert np.allclose(r.torque, (V - v0) ** 2 * tau, rtol=0, atol=1e-9)
    # closed-form V* of the same geometry is then consistent with the bound
    assert (V - v0) == pytest.approx(np.sqrt(5.0 / np.abs(tau).max()), rel=1e-6)


def test_gravity_uses_bisection(arm19, ellipse):
    arm = arm19.with_(gravity=(0.0, -1.0))
    r = pl.max_speed(arm, ellipse, torque_max=20.0, hold=0.0, samples=201)
    assert r.method == "bisection"
    # r.torque is the motion verified on the 4x finer grid: within 0.5 % (issue #10),
    # and the reported peak ratio is exactly its peak
    assert np.abs(r.torque).max() <= 20.0 * (1 + pl.VERIFY_TOL)
    assert r.peak_ratio == pytest.approx(np.abs(r.torque).max() / 20.0, rel=1e-14)
    with pytest.raises(InfeasibleError):
        pl.max_speed(arm19.with_(gravity=(0.0, -32.2)), ellipse, torque_max=1.0, hold=0.0,
                     samples=51)


def test_torque_max_defaults_and_errors(arm19, ellipse):
    with pytest.raises(InputError, match="torque_max"):
        pl.max_speed(arm19, ellipse, hold=0.0)
    links = tuple(Link(**{**lk.__dict__, "torque_max": 20.0}) for lk in arm19.links)
    r = pl.max_speed(arm19.with_(links=links), ellipse, hold=0.0, samples=201)
    assert r.v_max == pytest.approx(1.7996, rel=1e-3)
    with pytest.raises(InputError):
        pl.max_speed(arm19, ellipse, torque_max=(1.0, -2.0, 3.0))


# ---------------------------------------------------------------- 5. actuator sizing

def test_sizing_scales_with_speed(arm19, ellipse):
    """T ∝ V², joint speed ∝ V, power ∝ V³; RMS over a lap is ∝ V² (closed forms)."""
    m1 = pl.timed_motion(arm19, ellipse, 0.8, samples=401, hold=0.0)
    m2 = pl.timed_motion(arm19, ellipse, 1.6, samples=401, hold=0.0)
    a, b = pl.actuator_sizing(arm19, m1), pl.actuator_sizing(arm19, m2)
    assert a["motor"] == ["T12", "T23", "T34"]
    assert np.allclose(b["peak_torque"], 4 * np.array(a["peak_torque"]), rtol=1e-12)
    assert np.allclose(b["rms_torque"], 4 * np.array(a["rms_torque"]), rtol=1e-12)
    assert np.allclose(b["peak_speed"], 2 * np.array(a["peak_speed"]), rtol=1e-12)
    assert np.allclose(b["peak_power"], 8 * np.array(a["peak_power"]), rtol=1e-12)
    T = pl.path_torques(arm19, m1)
    assert a["peak_torque"] == pytest.approx(np.abs(T).max(axis=0).tolist())
    assert np.all(np.array(a["rms_torque"]) <= np.array(a["peak_torque"]))
    assert a["units"]["torque"] == "lb*ft"


def test_motor_check_names_the_failing_limit(arm19, ellipse):
    m = pl.timed_motion(arm19, ellipse, 1.0, samples=401, hold=0.0)
    s = pl.actuator_sizing(arm19, m)
    pk, rms, w = (np.array(s[k]) for k in ("peak_torque", "rms_torque", "peak_speed"))
    big = [pl.Motor(10 * pk[i], 10 * rms[i], 100 * w[i]) for i in range(3)]
    assert all(r["ok"] for r in pl.check_motors(arm19, m, big))
    small_peak = [pl.Motor(0.5 * pk[0], 10 * rms[0], 100 * w[0])] + big[1:]
    r = pl.check_motors(arm19, m, small_peak)
    assert r[0]["failed"] == ["peak torque", "torque-speed"] and r[1]["ok"]
    small_rms = [pl.Motor(10 * pk[0], 0.9 * rms[0], 100 * w[0])] + big[1:]
    assert pl.check_motors(arm19, m, small_rms)[0]["failed"] == ["continuous torque"]
    slow = [pl.Motor(1.05 * pk[0], 10 * rms[0], 1.01 * w[0])] + big[1:]
    r = pl.check_motors(arm19, m, slow)[0]
    assert r["failed"] == ["torque-speed"] and r["peak_ratio"] < 1
    with pytest.raises(InputError):
        pl.Motor(-1.0, 1.0, 1.0)
