"""Kinematics: derivatives against finite differences, closed forms, the web frame."""

import numpy as np

from robopt.kinematics import (absolute_from_relative, end_effector, jacobian, jacobian_dot,
                               joint_positions, kinematics, relative_joint_angles)

from conftest import random_arm


def _motion(t):
    """A smooth test motion θ(t) with exact derivatives (3 links)."""
    w = np.array([1.3, -2.1, 3.7])
    p = np.array([0.2, 1.0, -0.5])
    A = np.array([0.8, 1.1, 0.6])
    th = A * np.sin(w * t[:, None] + p)
    om = A * w * np.cos(w * t[:, None] + p)
    al = -A * w**2 * np.sin(w * t[:, None] + p)
    return th, om, al


def test_velocity_and_acceleration_match_central_differences(arm):
    t = np.linspace(0, 2, 7)
    h = 1e-5
    k0 = kinematics(arm, t, *_motion(t))
    kp = kinematics(arm, t + h, *_motion(t + h))
    km = kinematics(arm, t - h, *_motion(t - h))
    for name in ("joints", "cgs", "ee"):
        a, p, m = getattr(k0, name), getattr(kp, name), getattr(km, name)
        # central differences are O(h²): error ≈ h² |x'''| / 6 < 1e-8 here
        np.testing.assert_allclose(a.velocity, (p.position - m.position) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(a.acceleration, (p.velocity - m.velocity) / (2 * h), atol=1e-6)


def test_jacobian_and_its_derivative_against_differences(rng):
    arm = random_arm(rng, 4)
    theta, omega = rng.uniform(-3, 3, (2, 4))
    h = 1e-6
    J = jacobian(arm, theta)[0]
    fd = np.stack([(end_effector(arm, theta + h * e) - end_effector(arm, theta - h * e))[0] / (2 * h)
                   for e in np.eye(4)], axis=1)
    np.testing.assert_allclose(J, fd, atol=1e-8)
    Jd = jacobian_dot(arm, theta, omega)[0]
    fd = (jacobian(arm, theta + h * omega) - jacobian(arm, theta - h * omega))[0] / (2 * h)
    np.testing.assert_allclose(Jd, fd, atol=1e-7)


def test_stretched_arm_reaches_sum_of_lengths(arm):
    # Closed form: θ = 0 puts P at (ΣL, 0) = (3.503, 0) ft for fig. 19's arm.
    np.testing.assert_allclose(end_effector(arm, [0, 0, 0]), [[3.503, 0.0]], atol=1e-15)
    pts = joint_positions(arm, [np.pi / 2, 0, -np.pi / 2])[0]
    np.testing.assert_allclose(pts, [[0, 0], [0, 1.5], [1.17, 1.5], [1.17, 1.5 - 0.833]], atol=1e-15)


def test_relative_to_web(arm):
    # XPR = XP, YPR = YP − v0 t; ẎPR = ẎP − v0; relative acceleration = absolute.
    web = arm.with_(web_speed=2.5)
    t = np.linspace(0, 1, 5)
    k = kinematics(web, t, *_motion(t))
    np.testing.assert_allclose(k.ee_rel.position[:, 0, 0], k.ee.position[:, 0, 0])
    np.testing.assert_allclose(k.ee_rel.position[:, 0, 1], k.ee.position[:, 0, 1] - 2.5 * t)
    np.testing.assert_allclose(k.ee_rel.velocity[:, 0, 1], k.ee.velocity[:, 0, 1] - 2.5)
    np.testing.assert_allclose(k.ee_rel.acceleration, k.ee.acceleration)


def test_ee_velocity_is_jacobian_times_omega(rng):
    arm = random_arm(rng, 3)
    theta, omega, alpha = rng.uniform(-3, 3, (3, 10, 3))
    k = kinematics(arm, np.zeros(10), theta, omega, alpha)
    np.testing.assert_allclose(k.ee.velocity[:, 0], np.einsum("nij,nj->ni", jacobian(arm, theta), omega),
                               atol=1e-12)
    acc = np.einsum("nij,nj->ni", jacobian(arm, theta), alpha) + \
        np.einsum("nij,nj->ni", jacobian_dot(arm, theta, omega), omega)
    np.testing.assert_allclose(k.ee.acceleration[:, 0], acc, atol=1e-12)


def test_relative_angles_round_trip(rng):
    th = rng.uniform(-3, 3, (4, 3))
    phi = relative_joint_angles(th)
    np.testing.assert_allclose(phi[:, 1], th[:, 1] - th[:, 0])
    np.testing.assert_allclose(absolute_from_relative(phi), th, atol=1e-14)
