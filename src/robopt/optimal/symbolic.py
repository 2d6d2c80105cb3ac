"""The arm's inverse dynamics as CasADi expressions (SX or MX, scalars or columns).

Absolute link angles θ (rad), rates ω (rad/s) and accelerations α (rad/s²),
each a list of n CasADi expressions of the same shape; torques in the design's
unit (lb·ft for the thesis), motor order T12, T23, ... (T_i,i+1), as
:func:`robopt.dynamics.inverse_dynamics` returns them.
"""

from __future__ import annotations


def casadi_torques(arm, th, om, al):
    """Inertial motor torques T (list of n CasADi expressions), no gravity and no load.

    Q_i = Σ_j c_ij (cos(θ_i − θ_j) α_j + sin(θ_i − θ_j) ω_j²), T_i = Σ_{k≥i} Q_k
    — the closed form of :func:`robopt.dynamics.inverse_dynamics` for the arm
    without gravity and loads (``c_ij`` = ``arm.mass_coeffs``).
    """
    import casadi as ca
    n = arm.n
    C = arm.mass_coeffs
    Q = []
    for i in range(n):
        q = C[i, i] * al[i]
        for j in range(n):
            if j != i:
                d = th[i] - th[j]
                q = q + C[i, j] * (ca.cos(d) * al[j] + ca.sin(d) * om[j] ** 2)
        Q.append(q)
    return _suffix_sums(Q)


def external_torques(arm, th):
    """Gravity and end-effector load in motor form (list of n expressions), or None.

    T_ext_i = Σ_{k≥i} q_k with q_k = m_k (−g_x sin θ_k + g_y cos θ_k) (first
    moment m_k = ``arm.first_moments[k]``) − L_k (−F_x sin θ_k + F_y cos θ_k),
    and the load torque on the last link; the motor torques are
    ``casadi_torques − external_torques``.  None for an arm without gravity and
    loads.
    """
    import casadi as ca
    gx, gy = arm.gravity
    fx, fy = arm.load_force
    if not (gx or gy or fx or fy or arm.load_torque):
        return None
    n = arm.n
    q = []
    for i in range(n):
        c, s = ca.cos(th[i]), ca.sin(th[i])
        qi = arm.first_moments[i] * (-gx * s + gy * c) - arm.lengths[i] * (-fx * s + fy * c)
        if i == n - 1 and arm.load_torque:
            qi = qi - arm.load_torque
        q.append(qi)
    return _suffix_sums(q)


def motor_torques(arm, th, om, al):
    """Full motor torques (inertial, gravity and loads), list of n expressions."""
    T = casadi_torques(arm, th, om, al)
    ext = external_torques(arm, th)
    return T if ext is None else [T[i] - ext[i] for i in range(arm.n)]


def _suffix_sums(q):
    n = len(q)
    out, acc = [None] * n, 0
    for i in range(n - 1, -1, -1):
        acc = acc + q[i]
        out[i] = acc
    return out


__all__ = ["casadi_torques", "external_torques", "motor_torques"]
