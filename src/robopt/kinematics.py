"""Forward kinematics of the planar arm, vectorised over time samples.

All functions take absolute link angles ``theta`` (rad), speeds ``omega``
(rad/s) and accelerations ``alpha`` (rad/s²) of shape (N, n) — or (n,) for a
single state, which is promoted to (1, n) — and return arrays with a leading
sample axis N.  Points are (x, y) in the design's length unit; J1 is at the
origin.  Thesis eqs. 4.35–4.57 (with the typos of SPEC §2 corrected).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Arm


def as_2d(a) -> np.ndarray:
    """``a`` as a float array of shape (N, n): a single (n,) row becomes (1, n)."""
    a = np.asarray(a, dtype=float)
    return a[None, :] if a.ndim == 1 else a



def _unit(theta):
    """(N, n, 2) unit vectors (cos θ, sin θ) and their normals (−sin θ, cos θ)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c, s], axis=-1), np.stack([-s, c], axis=-1)


def _weighted(w, theta, omega, alpha):
    """Position, velocity, acceleration of points p = Σ_j w[k, j] u(θ_j).

    w : (K, n) lever arms of K points.  Returns three (N, K, 2) arrays.
    """
    u, un = _unit(theta)
    p = np.einsum("kj,njd->nkd", w, u)
    v = np.einsum("kj,njd->nkd", w, un * omega[..., None]) if omega is not None else None
    if alpha is None or omega is None:
        return p, v, None
    acc_terms = un * alpha[..., None] - u * (omega ** 2)[..., None]
    a = np.einsum("kj,njd->nkd", w, acc_terms)
    return p, v, a


def joint_levers(arm: Arm) -> np.ndarray:
    """(n + 1, n) lever arms of the joints J1..Jn and the end effector P (last row)."""
    n = arm.n
    w = np.zeros((n + 1, n))
    for k in range(1, n + 1):
        w[k, :k] = arm.lengths[:k]
    return w


def end_effector(arm: Arm, theta) -> np.ndarray:
    """(N, 2) end-effector position P = Σ L_i (cos θ_i, sin θ_i)."""
    theta = as_2d(theta)
    L = arm.lengths
    return np.stack([np.cos(theta) @ L, np.sin(theta) @ L], axis=-1)


def jacobian(arm: Arm, theta) -> np.ndarray:
    """(N, 2, n) Jacobian ∂P/∂θ of the end effector with respect to absolute angles."""
    theta = as_2d(theta)
    L = arm.lengths
    return np.stack([-np.sin(theta) * L, np.cos(theta) * L], axis=1)


def jacobian_dot(arm: Arm, theta, omega) -> np.ndarray:
    """(N, 2, n) time derivative of :func:`jacobian` along the motion."""
    theta, omega = as_2d(theta), as_2d(omega)
    L = arm.lengths
    return np.stack([-np.cos(theta) * L * omega, -np.sin(theta) * L * omega], axis=1)


@dataclass(frozen=True)
class PointMotion:
    """Motion of K points over N samples: arrays (N, K, 2) and magnitudes (N, K)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.velocity, axis=-1)

    @property
    def accel_magnitude(self) -> np.ndarray:
        return np.linalg.norm(self.acceleration, axis=-1)


@dataclass(frozen=True)
class Kinematics:
    """Kinematics of every joint, CG and the end effector over a motion.

    ``joints``: J1..Jn (K = n; J1 is the fixed base); ``cgs``: the n centres of
    gravity; ``ee``: the end effector (K = 1); ``ee_rel``: the end effector
    relative to the web (XPR = XP, YPR = YP − v0 t; the relative acceleration
    equals the absolute one).
    """

    joints: PointMotion
    cgs: PointMotion
    ee: PointMotion
    ee_rel: PointMotion


def kinematics(arm: Arm, t, theta, omega, alpha) -> Kinematics:
    """Full kinematic analysis (thesis §4.1.2) over N samples at times ``t`` (N,)."""
    theta, omega, alpha = as_2d(theta), as_2d(omega), as_2d(alpha)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    wj = joint_levers(arm)
    pj, vj, aj = _weighted(wj, theta, omega, alpha)
    pc, vc, ac = _weighted(arm.lever, theta, omega, alpha)
    joints = PointMotion(pj[:, :-1], vj[:, :-1], aj[:, :-1])
    ee = PointMotion(pj[:, -1:], vj[:, -1:], aj[:, -1:])
    web = np.zeros((t.size, 1, 2))
    web[:, 0, 1] = arm.web_speed * t
    web_v = np.zeros((1, 1, 2))
    web_v[0, 0, 1] = arm.web_speed
    ee_rel = PointMotion(ee.position - web, ee.velocity - web_v, ee.acceleration)
    return Kinematics(joints=joints, cgs=PointMotion(pc, vc, ac), ee=ee, ee_rel=ee_rel)


def cg_acceleration(arm: Arm, theta, omega, alpha) -> np.ndarray:
    """(N, n, 2) accelerations of the link CGs (used by the Newton–Euler pass)."""
    _, _, a = _weighted(arm.lever, as_2d(theta), as_2d(omega), as_2d(alpha))
    return a


def joint_positions(arm: Arm, theta) -> np.ndarray:
    """(N, n + 1, 2) positions of J1..Jn and the end effector (for drawing the arm)."""
    p, _, _ = _weighted(joint_levers(arm), as_2d(theta), None, None)
    return p


def relative_joint_angles(theta) -> np.ndarray:
    """(N, n) relative joint angles φ: φ_1 = θ_1, φ_i = θ_i − θ_{i−1}."""
    theta = as_2d(theta)
    return np.diff(theta, axis=1, prepend=0.0)


def absolute_from_relative(phi) -> np.ndarray:
    """(N, n) absolute angles from relative joint angles (inverse of the above)."""
    return np.cumsum(as_2d(phi), axis=1)
