"""The exact fine-grid check of V*: the verified peak torque ratio of a held angle.

:func:`exact_check` evaluates max_i,s |τ_i(s)|/Tmax_i on a fine grid through the
exact kernel and polishes each near-binding peak in continuous s (Brent), so
the printed V* = 1/sqrt(z) holds between samples too.  :func:`unloaded_arm` is
the arm without gravity and loads (T = V² τ holds only for it).

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from ..dynamics import inverse_dynamics
from ..errors import InfeasibleError
from .held import held_angle_ik


def unloaded_arm(arm):
    return arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0)


def exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb, check_samples):
    """max_i,s |τ_i|/Tmax_i on a fine grid, near-binding peaks polished in continuous s.

    Returns (zmax, (s, motor), θ, θ', θ'', τ) on the grid; raises InfeasibleError
    if the motion leaves the arm's reach between samples.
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

    def r_at(x, j):
        one = held_angle_ik(arm, table, ha, held_idx, pair, e, np.array([x]))
        return abs(inverse_dynamics(free_arm, *one[:3])[0, j]) / tb[j]

    h = s[1] - s[0]
    for j in range(arm.n):
        col = r[:, j]
        cand = np.flatnonzero((col >= 0.98 * zmax) & (col >= np.r_[-1, col[:-1]])
                              & (col >= np.r_[col[1:], -1]))
        cand = cand[np.argsort(-col[cand])][:200]  # the highest first (flat optima)
        for k in cand:
            # the torque need not be unimodal between grid points (the path table's
            # and the spline's pieces): sample the cell densely, then Brent there
            lo, hi = max(s[k] - h, 0.0), min(s[k] + h, S)
            xs = np.linspace(lo, hi, 41)
            one = held_angle_ik(arm, table, ha, held_idx, pair, e, xs)
            rs = np.abs(inverse_dynamics(free_arm, *one[:3])[:, j]) / tb[j]
            i = int(np.argmax(rs))
            if rs[i] > zmax:
                zmax, where = float(rs[i]), (float(xs[i]), j)
            d = xs[1] - xs[0]
            res = minimize_scalar(lambda x: -r_at(x, j), method="bounded",
                                  bounds=(max(xs[i] - d, lo), min(xs[i] + d, hi)),
                                  options={"xatol": 1e-12 * S})
            if -res.fun > zmax:
                zmax, where = float(-res.fun), (float(res.x), j)
    return zmax, where, th, d1, d2, tau
