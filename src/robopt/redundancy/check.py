"""The exact fine-grid check of V*: the verified peak torque ratio of a held angle.

:func:`exact_check` evaluates max_i,s |τ_i(s)|/Tmax_i on a fine grid through the
exact kernel and polishes each near-binding peak in continuous s (golden section,
all peaks batched through the kernel), so
the printed V* = 1/sqrt(z) holds between samples too.  :func:`unloaded_arm` is
the arm without gravity and loads (T = V² τ holds only for it).

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics import inverse_dynamics
from ..errors import InfeasibleError
from .held import held_angle_ik


def unloaded_arm(arm):
    return arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0)


def exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb, check_samples):
    """max_i,s |τ_i|/Tmax_i on a fine grid, near-binding peaks polished in continuous s.

    Every local maximum within 2 % of the grid's peak (the highest 200 per motor)
    has its two neighbouring intervals sampled on 41 points, then a golden-section
    search (to 1e-12 × the path length) about the best of them; all candidates go
    through the kernel together, one batched call per step.  The torque need not
    be unimodal between grid points (the path table's and the spline's pieces),
    hence the dense cell sampling first.  Returns (zmax, (s, motor), θ, θ', θ'', τ)
    on the grid; raises InfeasibleError if the motion leaves the arm's reach
    between samples.
    """
    S = table.total
    s = np.linspace(0.0, S, int(check_samples))
    th, d1, d2, reach = held_angle_ik(arm, table, ha, held_idx, pair, e, s)
    if np.any(reach < 0):
        raise InfeasibleError("the optimised redundancy leaves the arm's reach between samples; "
                              "increase samples")
    tau = inverse_dynamics(free_arm, th, d1, d2)
    r = np.abs(tau) / tb
    zmax = float(r.max())
    k0, j0 = np.unravel_index(int(np.argmax(r)), r.shape)
    where = (float(s[k0]), int(j0))
    ks, js = [], []
    for j in range(arm.n):
        col = r[:, j]
        cand = np.flatnonzero((col >= 0.98 * zmax) & (col >= np.r_[-1, col[:-1]])
                              & (col >= np.r_[col[1:], -1]))
        cand = cand[np.argsort(-col[cand])][:200]  # the highest first (flat optima)
        ks.append(cand)
        js.append(np.full(cand.size, j))
    ks, js = np.concatenate(ks), np.concatenate(js)
    if ks.size == 0:
        return zmax, where, th, d1, d2, tau
    tbj = np.asarray(tb, dtype=float)[js]

    def ratios(x):  # (C, P) arc lengths -> |τ_j|/Tmax_j of each candidate's motor
        one = held_angle_ik(arm, table, ha, held_idx, pair, e, x.ravel())
        t = inverse_dynamics(free_arm, *one[:3]).reshape(x.shape + (arm.n,))
        return np.abs(np.take_along_axis(t, js[:, None, None], axis=2)[..., 0]) / tbj[:, None]

    def take(x, v):
        nonlocal zmax, where
        i = np.unravel_index(int(np.argmax(v)), v.shape)
        if v[i] > zmax:
            zmax, where = float(v[i]), (float(x[i]), int(js[i[0]]))

    h = s[1] - s[0]
    lo, hi = np.maximum(s[ks] - h, 0.0), np.minimum(s[ks] + h, S)
    xs = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 41)[None, :]
    rs = ratios(xs)
    take(xs, rs)
    i = np.argmax(rs, axis=1)
    rows = np.arange(ks.size)
    d = (hi - lo) / 40
    a = np.maximum(xs[rows, i] - d, lo)
    b = np.minimum(xs[rows, i] + d, hi)
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, dd = b - g * (b - a), a + g * (b - a)
    fc, fd = ratios(np.stack([c, dd], axis=1)).T
    take(np.stack([c, dd], 1), np.stack([fc, fd], 1))
    tol = 1e-12 * S
    while np.max(b - a) > tol:
        left = fc >= fd  # the maximum lies in [a, dd]
        b = np.where(left, dd, b)
        a = np.where(left, a, c)
        new = np.where(left, b - g * (b - a), a + g * (b - a))
        fn = ratios(new[:, None])[:, 0]
        take(new[:, None], fn[:, None])
        c, dd, fc, fd = (np.where(left, new, dd), np.where(left, c, new),
                         np.where(left, fn, fd), np.where(left, fc, fn))
    return zmax, where, th, d1, d2, tau
