"""Bases in arc length s for the held angles: Fourier, Legendre and cubic B-splines.

:func:`basis` returns the basis values and their first and second derivatives
in s, each (N, B): a Fourier series in the lap's phase φ = 2π s / S (closed,
periodic), Legendre polynomials of x = 2 s / S − 1 (open), a periodic uniform
cubic B-spline (``kind="spline"``) or a clamped cubic B-spline on uniform knots
(``kind="ospline"``).  s and the path length S are in path units (ft or m);
derivatives are per unit length and per length².  Angles that these bases
carry are absolute link angles in radians.
"""

from __future__ import annotations

import numpy as np


def spline_basis(s, M, S):
    """Periodic uniform cubic B-spline on M knots over [0, S): values, d/ds, d²/ds², (N, M)."""
    h = S / M
    u = np.mod(s, S) / h
    i = np.minimum(np.floor(u).astype(int), M - 1)
    t = u - i
    b = [(1 - t) ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6,
         (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6, t ** 3 / 6]
    b1 = [-(1 - t) ** 2 / 2, (3 * t ** 2 - 4 * t) / 2, (-3 * t ** 2 + 2 * t + 1) / 2, t ** 2 / 2]
    b2 = [1 - t, 3 * t - 2, 1 - 3 * t, t]
    N = s.size
    out = [np.zeros((N, M)) for _ in range(3)]
    rows = np.arange(N)
    for r in range(4):
        col = (i + r - 1) % M
        np.add.at(out[0], (rows, col), b[r])
        np.add.at(out[1], (rows, col), b1[r] / h)
        np.add.at(out[2], (rows, col), b2[r] / (h * h))
    return out


def open_spline_basis(s, M, S):
    """Clamped (non-periodic) cubic B-spline, M coefficients, uniform knots on [0, S]."""
    from scipy.interpolate import BSpline
    t = open_knots(M, S)
    s = np.clip(np.asarray(s, dtype=float), 0.0, S)
    out = []
    for d in range(3):
        b = BSpline.design_matrix(s, t, 3).toarray() if d == 0 else None
        if b is None:
            spl = BSpline(t, np.eye(M), 3).derivative(d)
            b = spl(s)
        out.append(b)
    return out


def open_knots(M, S):
    inner = np.linspace(0.0, S, M - 2)
    return np.r_[[0.0] * 3, inner, [S] * 3]


def basis(s, B, S, periodic, kind="fourier"):
    """Basis values and first/second s-derivatives, each (N, B)."""
    if kind == "spline":
        return spline_basis(s, B, S)
    if kind == "ospline":
        return open_spline_basis(s, B, S)
    N = s.size
    out = [np.zeros((N, B)) for _ in range(3)]
    if periodic:
        w = 2 * np.pi / S
        ph = w * s
        out[0][:, 0] = 1.0
        for j in range(1, (B - 1) // 2 + 1):
            c, sn = np.cos(j * ph), np.sin(j * ph)
            jw = j * w
            out[0][:, 2 * j - 1], out[0][:, 2 * j] = c, sn
            out[1][:, 2 * j - 1], out[1][:, 2 * j] = -jw * sn, jw * c
            out[2][:, 2 * j - 1], out[2][:, 2 * j] = -jw * jw * c, -jw * jw * sn
    else:
        from numpy.polynomial import legendre as leg
        x = 2 * s / S - 1
        for k in range(B):
            c = np.zeros(B)
            c[k] = 1.0
            out[0][:, k] = leg.legval(x, c)
            out[1][:, k] = leg.legval(x, leg.legder(c, 1)) * (2 / S)
            out[2][:, k] = leg.legval(x, leg.legder(c, 2)) * (2 / S) ** 2 if k >= 2 else 0.0
    return out
