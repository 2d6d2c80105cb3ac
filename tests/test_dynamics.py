"""Dynamics: mass matrix, Lagrange vs Newton–Euler, inverse∘forward, hand derivations."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from robopt.dynamics import (forward_dynamics, generalised_from_motor, inverse_dynamics,
                             kinetic_energy, mass_matrix, motor_from_generalised, newton_euler,
                             velocity_terms)
from robopt.model import Arm, Link

from conftest import random_arm


@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 6), seed=st.integers(0, 2**31 - 1))
def test_mass_matrix_symmetric_positive_definite(n, seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(rng, n)
    theta = rng.uniform(-np.pi, np.pi, (5, n))
    M = mass_matrix(arm, theta)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=0, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_mass_matrix_is_inverse_dynamics_with_unit_accelerations(rng):
    # One algorithm, composed (ModernRobotics): column j of M = Q for α = e_j, ω = 0.
    arm = random_arm(rng, 4)
    theta = rng.uniform(-3, 3, 4)
    M = mass_matrix(arm, theta)[0]
    for j in range(4):
        e = np.zeros(4)
        e[j] = 1.0
        Q = generalised_from_motor(inverse_dynamics(arm, theta, np.zeros(4), e))[0]
        np.testing.assert_allclose(Q, M[:, j], rtol=1e-13, atol=1e-13)


def test_thesis_coefficients_a1_to_a6(arm):
    # SPEC §2 / thesis 4.32–4.34 for n = 3 (with the m4 L3 correction of 4.27).
    m2, m3, m4 = arm.masses
    I2, I3, I4 = arm.inertias
    r2, r3, r4 = arm.cgs
    L2, L3, L4 = arm.lengths
    a1 = I2 + m2 * r2**2 + (m3 + m4) * L2**2
    a2 = (m3 * r3 + m4 * L3) * L2
    a3 = m4 * L2 * r4
    a4 = I3 + m3 * r3**2 + m4 * L3**2
    a5 = m4 * L3 * r4
    a6 = I4 + m4 * r4**2
    expected = np.array([[a1, a2, a3], [a2, a4, a5], [a3, a5, a6]])
    np.testing.assert_allclose(arm.mass_coeffs, expected, rtol=1e-15)


def test_two_links_against_hand_derivation(rng):
    # Two links in a vertical plane (gravity −g ŷ), derived by hand from
    # T = ½ Σ (m v_c² + I ω²), V = Σ m g y_c with absolute angles:
    #   M11 = I1 + m1 r1² + m2 L1², M12 = m2 L1 r2 cos(θ1−θ2), M22 = I2 + m2 r2²,
    #   h1 = m2 L1 r2 sin(θ1−θ2) ω2², h2 = −m2 L1 r2 sin(θ1−θ2) ω1²,
    #   G1 = (m1 r1 + m2 L1) g cos θ1, G2 = m2 r2 g cos θ2,
    #   Q = M α + h + G;  motors: T1 = Q1 + Q2, T2 = Q2.
    m1, m2, I1, I2, L1, L2, r1, r2, g = 1.3, 0.7, 0.2, 0.05, 1.1, 0.9, 0.4, 0.5, 9.81
    arm = Arm(links=(Link(L1, m1, I1, r1), Link(L2, m2, I2, r2)), units="m-kg-s", gravity=(0.0, -g))
    for _ in range(10):
        (t1, t2), (w1, w2), (a1, a2) = rng.uniform(-3, 3, (3, 2))
        d = t1 - t2
        Q1 = ((I1 + m1 * r1**2 + m2 * L1**2) * a1 + m2 * L1 * r2 * np.cos(d) * a2
              + m2 * L1 * r2 * np.sin(d) * w2**2 + (m1 * r1 + m2 * L1) * g * np.cos(t1))
        Q2 = (m2 * L1 * r2 * np.cos(d) * a1 + (I2 + m2 * r2**2) * a2
              - m2 * L1 * r2 * np.sin(d) * w1**2 + m2 * r2 * g * np.cos(t2))
        T = inverse_dynamics(arm, [t1, t2], [w1, w2], [a1, a2])[0]
        np.testing.assert_allclose(T, [Q1 + Q2, Q2], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("n", [2, 3, 5])
@pytest.mark.parametrize("extras", [False, True])
def test_lagrange_equals_newton_euler(rng, n, extras):
    arm = random_arm(rng, n, gravity=extras, load=extras)
    theta, omega, alpha = rng.uniform(-3, 3, (3, 50, n))
    T_lagrange = inverse_dynamics(arm, theta, omega, alpha)
    T_ne = newton_euler(arm, theta, omega, alpha).torque
    np.testing.assert_allclose(T_ne, T_lagrange, rtol=1e-11, atol=1e-10)


def test_pin_forces_balance_linear_momentum(rng):
    # Newton for the whole arm: the ground's pin force F12 equals Σ m_i a_ci − m g_total + F_L.
    from robopt.kinematics import cg_acceleration
    arm = random_arm(rng, 3, gravity=True, load=True)
    theta, omega, alpha = rng.uniform(-3, 3, (3, 20, 3))
    F = newton_euler(arm, theta, omega, alpha).pin_force
    acc = cg_acceleration(arm, theta, omega, alpha)
    total = np.einsum("i,nid->nd", arm.masses, acc) - arm.masses.sum() * np.asarray(arm.gravity) \
        + np.asarray(arm.load_force)
    np.testing.assert_allclose(F[:, 0], total, rtol=1e-12, atol=1e-10)


def test_pin_force_static_hanging_arm():
    # Closed form: an arm at rest in gravity carries its own weight at J1.
    arm = Arm(links=(Link(1.0, 2.0, 0.1, 0.5), Link(1.0, 3.0, 0.1, 0.5)), units="m-kg-s",
              gravity=(0.0, -9.81))
    ne = newton_euler(arm, [-np.pi / 2, -np.pi / 2], [0, 0], [0, 0])
    np.testing.assert_allclose(ne.pin_force[0, 0], [0, 5 * 9.81], atol=1e-12)
    np.testing.assert_allclose(ne.pin_force[0, 1], [0, 3 * 9.81], atol=1e-12)
    np.testing.assert_allclose(ne.torque[0], [0, 0], atol=1e-12)  # hanging straight down


@pytest.mark.parametrize("n", [2, 3, 4])
def test_inverse_of_forward_dynamics_is_identity(rng, n):
    arm = random_arm(rng, n, gravity=True, load=True)
    theta, omega = rng.uniform(-3, 3, (2, 100, n))
    torque = rng.uniform(-20, 20, (100, n))
    alpha = forward_dynamics(arm, theta, omega, torque)
    np.testing.assert_allclose(inverse_dynamics(arm, theta, omega, alpha), torque, rtol=1e-10, atol=1e-9)


def test_velocity_terms_match_christoffel_form(rng):
    # h = Ṁ ω − ½ ∂(ωᵀ M ω)/∂θ, the general Lagrange form, by central differences.
    arm = random_arm(rng, 3)
    theta, omega = rng.uniform(-3, 3, (2, 3))
    eps = 1e-6
    Mdot = (mass_matrix(arm, theta + eps * omega)[0] - mass_matrix(arm, theta - eps * omega)[0]) / (2 * eps)
    grad = np.array([(kinetic_energy(arm, theta + eps * e, omega)[0]
                      - kinetic_energy(arm, theta - eps * e, omega)[0]) / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(velocity_terms(arm, theta, omega)[0], Mdot @ omega - grad, atol=1e-7)


def test_motor_and_generalised_torques_are_inverse():
    T = np.array([[3.0, -1.0, 2.0]])
    np.testing.assert_allclose(generalised_from_motor(T), [[4.0, -3.0, 2.0]])  # Q2 = T12 − T23 ...
    np.testing.assert_allclose(motor_from_generalised(generalised_from_motor(T)), T)
