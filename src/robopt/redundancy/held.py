"""The held angle h(s) and the exact inverse kinematics along the path given it.

:class:`HeldAngle` holds the coefficients of h(s) for the n − 2 held links on a
basis of :mod:`robopt.redundancy.bases`; :func:`fit_held_angle` fits a held-angle
history onto a basis; :func:`pair_ik` and :func:`held_angle_ik` solve the free
pair in closed form by the kernel :func:`robopt.ik.held_pair_ik`, with the exact
rates θ'(s), θ''(s).

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).  Rates are in rad/length and rad/length².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..ik import held_pair_ik
from ..planning import path_frames
from .bases import basis


@dataclass(frozen=True, eq=False)
class HeldAngle:
    """h(s) for each held link: (n − 2, B) coefficients on a basis in s.

    Closed path (``periodic``): with φ = 2π s / S,
    ``h(s) = c0 + turns·φ + Σ_j (a_j cos jφ + b_j sin jφ)``, coefficients
    ordered (c0, a_1, b_1, a_2, b_2, ...).  Open path: ``h(s) = Σ_k c_k P_k(x)``,
    Legendre polynomials of x = 2 s / S − 1.
    """

    coeffs: np.ndarray
    turns: np.ndarray
    length: float
    periodic: bool
    kind: str = "fourier"

    def __call__(self, s):
        """(h, h', h''), each (N, n − 2), rad, rad/length, rad/length²."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        B0, B1, B2 = basis(s, self.coeffs.shape[1], self.length, self.periodic, self.kind)
        h, h1, h2 = B0 @ self.coeffs.T, B1 @ self.coeffs.T, B2 @ self.coeffs.T
        w = 2 * np.pi / self.length
        h = h + np.outer(s * w, self.turns)
        h1 = h1 + w * self.turns[None, :]
        return h, h1, h2


def pair_ik(arm, held_idx, pair, elbow, h, h1, h2, p, p1, p2):
    """θ, θ', θ'' (N, n) and ``reach`` (N,) by the kernel :func:`robopt.ik.held_pair_ik`.

    Unreachable samples are clipped to the nearest stretched/folded pose;
    ``reach`` is 1 − cos² of the pair's relative angle before clipping
    (negative when out of reach).
    """
    r = held_pair_ik(arm, p, held_idx, h, pair=pair, elbow=elbow, target_rates=(p1, p2),
                     held_rates=(h1, h2))
    return r.theta, r.rates[0], r.rates[1], r.reach


def held_angle_ik(arm, table, ha, held_idx, pair, elbow, s):
    """(θ, θ', θ'', reach) at arc lengths ``s`` for the held angle ``ha`` (:class:`HeldAngle`)
    on the arc-length table ``table``: the exact kernel, any s in [0, length]."""
    h, h1, h2 = ha(s)
    p, p1, p2 = path_frames(table, s)  # one arc-length inversion for the three
    return pair_ik(arm, held_idx, pair, elbow, h, h1, h2, p, p1, p2)


def fit_held_angle(values, s, B, S, periodic, turns, kind="fourier"):
    """Least-squares coefficients (B,) of a held-angle history ``values`` (N,) at arc
    lengths ``s`` on the basis ``kind`` ("fourier", "spline", "ospline") of B terms
    over a path of length S (``turns`` whole turns removed first)."""
    B0, _, _ = basis(s, B, S, periodic, kind)
    y = values - turns * 2 * np.pi * s / S
    return np.linalg.lstsq(B0, y, rcond=None)[0]
