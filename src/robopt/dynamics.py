"""Dynamics of the n-link planar arm: mass matrix, inverse and forward dynamics,
pin forces by Newton–Euler, energy.

Conventions (SPEC §2): absolute angles θ (rad), speeds ω, accelerations α of
shape (N, n) (a single (n,) state is promoted to (1, n)).  Motor torques
``T`` (N, n) are *as the motors apply them*: T[:, i] acts between link i−1
(the ground for i = 0) and link i — the thesis's T12, T23, T34.  The
generalised forces on the absolute angles are Q_i = T_i − T_{i+1}.

Equations of motion: M(θ) α + h(θ, ω) = Q + Q_ext, with
M_ij = c_ij cos(θ_i − θ_j) and h_i = Σ_j c_ij sin(θ_i − θ_j) ω_j²
(thesis 4.32–4.34 for n = 3).  Q_ext holds gravity (the vector
``arm.gravity`` in the arm's plane) and the reaction of the end-effector load
(``arm.load_force``, ``arm.load_torque``, what the tool exerts on the work).

The vectorised forms use cos(θ_i − θ_j) = c_i c_j + s_i s_j so that every
product is a small matrix product: O(N n²) flops and 2 N n trigonometric calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import as_2d, cg_acceleration
from .model import Arm


def mass_matrix(arm: Arm, theta) -> np.ndarray:
    """(N, n, n) symmetric positive-definite mass matrix M(θ)."""
    theta = as_2d(theta)
    d = theta[:, :, None] - theta[:, None, :]
    return arm.mass_coeffs * np.cos(d)


def _mat_vec(arm: Arm, c, s, x):
    """(N, n) M(θ) x using the product form (c, s = cos θ, sin θ)."""
    C = arm.mass_coeffs
    return c * ((c * x) @ C) + s * ((s * x) @ C)


def velocity_terms(arm: Arm, theta, omega) -> np.ndarray:
    """(N, n) velocity-product terms h_i = Σ_j c_ij sin(θ_i − θ_j) ω_j²."""
    theta, omega = as_2d(theta), as_2d(omega)
    c, s = np.cos(theta), np.sin(theta)
    return _vel_terms(arm, c, s, omega)


def _vel_terms(arm, c, s, omega):
    C = arm.mass_coeffs
    w2 = omega * omega
    return s * ((c * w2) @ C) - c * ((s * w2) @ C)


def external_forces(arm: Arm, theta) -> np.ndarray:
    """(N, n) generalised forces of gravity and of the end-effector load's reaction."""
    theta = as_2d(theta)
    return _external(arm, np.cos(theta), np.sin(theta))


def _external(arm, c, s):
    gx, gy = arm.gravity
    fx, fy = arm.load_force
    q = np.zeros_like(c)
    if gx or gy:
        q += arm.first_moments * (-gx * s + gy * c)
    if fx or fy:
        q -= arm.lengths * (-fx * s + fy * c)
    if arm.load_torque:
        q[:, -1] -= arm.load_torque
    return q


def motor_from_generalised(Q) -> np.ndarray:
    """(N, n) motor torques T from generalised forces Q: T_i = Σ_{k≥i} Q_k."""
    Q = as_2d(Q)
    return np.cumsum(Q[:, ::-1], axis=1)[:, ::-1]


def generalised_from_motor(T) -> np.ndarray:
    """(N, n) generalised forces Q_i = T_i − T_{i+1} (T_{n+1} = 0) from motor torques."""
    T = as_2d(T)
    Q = T.copy()
    Q[:, :-1] -= T[:, 1:]
    return Q


def inverse_dynamics(arm: Arm, theta, omega, alpha) -> np.ndarray:
    """(N, n) motor torques (T12, T23, ...) that produce the motion (Lagrange form)."""
    theta, omega, alpha = as_2d(theta), as_2d(omega), as_2d(alpha)
    c, s = np.cos(theta), np.sin(theta)
    Q = _mat_vec(arm, c, s, alpha) + _vel_terms(arm, c, s, omega)
    if any(arm.gravity) or any(arm.load_force) or arm.load_torque:
        Q -= _external(arm, c, s)
    return motor_from_generalised(Q)


def forward_dynamics(arm: Arm, theta, omega, torque) -> np.ndarray:
    """(N, n) angular accelerations α produced by motor torques ``torque`` (N, n)."""
    theta, omega, torque = as_2d(theta), as_2d(omega), as_2d(torque)
    c, s = np.cos(theta), np.sin(theta)
    rhs = generalised_from_motor(torque) + _external(arm, c, s) - _vel_terms(arm, c, s, omega)
    M = mass_matrix(arm, theta)
    return np.linalg.solve(M, rhs[..., None])[..., 0]


@dataclass(frozen=True)
class NewtonEuler:
    """Result of the Newton–Euler pass over N samples.

    ``pin_force[:, i]`` (N, n, 2) is the force that body i−1 (the ground for
    i = 0) exerts on link i at joint J(i+1) — the thesis's F12, F23, F34;
    ``torque`` (N, n) the motor torques found on the way.
    """

    pin_force: np.ndarray
    torque: np.ndarray

    @property
    def pin_force_magnitude(self) -> np.ndarray:
        return np.linalg.norm(self.pin_force, axis=-1)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def newton_euler(arm: Arm, theta, omega, alpha) -> NewtonEuler:
    """Pin forces and motor torques by a backward Newton–Euler pass (thesis 4.58–4.69,
    derived afresh: the thesis's printed signs and indices are not reliable).

    Link i:  m_i a_ci = F_i − F_{i+1} + m_i g,
             I_i α_i  = T_i − T_{i+1} + (−r_i u_i) × F_i + ((L_i − r_i) u_i) × (−F_{i+1}),
    with F_{n} = F_L and T_{n} = T_L, the load the tool exerts on the work.
    """
    theta, omega, alpha = as_2d(theta), as_2d(omega), as_2d(alpha)
    acc = cg_acceleration(arm, theta, omega, alpha)
    u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    N, n = theta.shape
    g = np.asarray(arm.gravity, dtype=float)
    F = np.zeros((N, n, 2))
    T = np.zeros((N, n))
    f_next = np.broadcast_to(np.asarray(arm.load_force, dtype=float), (N, 2))
    t_next = np.full(N, float(arm.load_torque))
    for i in range(n - 1, -1, -1):
        f_i = arm.masses[i] * (acc[:, i] - g) + f_next
        r, L = arm.cgs[i], arm.lengths[i]
        t_i = (arm.inertias[i] * alpha[:, i] + t_next
               + r * _cross(u[:, i], f_i) + (L - r) * _cross(u[:, i], f_next))
        F[:, i], T[:, i] = f_i, t_i
        f_next, t_next = f_i, t_i
    return NewtonEuler(pin_force=F, torque=T)


def kinetic_energy(arm: Arm, theta, omega) -> np.ndarray:
    """(N,) kinetic energy ½ ωᵀ M(θ) ω."""
    theta, omega = as_2d(theta), as_2d(omega)
    c, s = np.cos(theta), np.sin(theta)
    return 0.5 * np.sum(omega * _mat_vec(arm, c, s, omega), axis=1)


def potential_energy(arm: Arm, theta) -> np.ndarray:
    """(N,) potential energy of gravity, −Σ_i m_i g·p_ci (zero for a horizontal arm)."""
    theta = as_2d(theta)
    gx, gy = arm.gravity
    return -(arm.first_moments * (gx * np.cos(theta) + gy * np.sin(theta))).sum(axis=1)


def motor_power(torque, omega) -> np.ndarray:
    """(N, n) mechanical power of each motor: T_i × relative joint speed (ω_i − ω_{i−1})."""
    omega = as_2d(omega)
    rel = np.diff(omega, axis=1, prepend=0.0)
    return as_2d(torque) * rel
