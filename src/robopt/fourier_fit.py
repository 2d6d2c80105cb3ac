"""Least-squares fit of the thesis's Fourier torque form to torque histories.

``fit_fourier(t, T, terms)`` returns the design vector (layout of
:mod:`robopt.torque`) that best fits sampled torques T (N, n) at times t (N,):
per motor, the frequency of each term is first found by variable projection
(for a fixed frequency the model is linear in a0, a_k, c_k; the frequency
minimising the linear least-squares residual is picked on a grid), then all
coefficients are refined together by SciPy's ``least_squares``.  Used to turn
exact torques (inverse dynamics along a timed path) into a starting design for
synthesis.  Units: those of T and t (lb·ft or N·m, s); frequencies rad/s.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .errors import InputError


def _basis(t, b):
    return np.column_stack([np.ones_like(t)] + [f(bk * t) for bk in b for f in (np.cos, np.sin)])


def _linear_fit(t, y, b):
    A = _basis(t, b)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = A @ coef - y
    return coef, float(r @ r)


def best_frequency(t, y, b, grid):
    """The grid frequency g minimising the linear least-squares residual with the
    frequencies b + [g]: the residual of each candidate from the normal equations
    of the QR-orthogonalised known basis plus the two new columns, all candidates
    at once (a batched 2 x 2 solve instead of one lstsq per grid point)."""
    Q, _ = np.linalg.qr(_basis(t, b))            # orthonormal known columns (N, p)
    r = y - Q @ (Q.T @ y)                          # residual of the known model
    C = np.cos(np.outer(t, grid))                  # (N, G) new columns
    S = np.sin(np.outer(t, grid))
    C -= Q @ (Q.T @ C)                             # projected off the known space
    S -= Q @ (Q.T @ S)
    a11, a12, a22 = (C * C).sum(0), (C * S).sum(0), (S * S).sum(0)
    b1, b2 = C.T @ r, S.T @ r
    det = a11 * a22 - a12 * a12
    scale = np.maximum(a11 * a22, 1e-300)
    good = det > 1e-12 * scale
    gain = np.where(good, (a22 * b1 * b1 - 2 * a12 * b1 * b2 + a11 * b2 * b2) / np.where(good, det, 1.0), -np.inf)
    return float(grid[int(np.argmax(gain))])


def _pack(coef, b):
    out = [coef[0]]
    for k, bk in enumerate(b):
        out += [coef[1 + 2 * k], bk, coef[2 + 2 * k]]
    return np.array(out)


def _model(p, t, K):
    v = np.full_like(t, p[0])
    for k in range(K):
        a, b, c = p[1 + 3 * k: 4 + 3 * k]
        v = v + a * np.cos(b * t) + c * np.sin(b * t)
    return v


def _jacobian(p, t, K):
    """(N, 1 + 3K) exact derivatives of :func:`_model` (the refinement's Jacobian:
    with finite differences the refinement cost ~0.3 s per motor at K >= 3)."""
    J = np.empty((t.size, 1 + 3 * K))
    J[:, 0] = 1.0
    for k in range(K):
        a, b, c = p[1 + 3 * k: 4 + 3 * k]
        cb, sb = np.cos(b * t), np.sin(b * t)
        J[:, 1 + 3 * k] = cb
        J[:, 2 + 3 * k] = t * (c * cb - a * sb)
        J[:, 3 + 3 * k] = sb
    return J


#: the refinement stops after this many evaluations per coefficient (a start
#: needs a good fit, not the last digit)
REFINE_NFEV = 20


def fit_motor(t, y, terms=1, freq_grid=None) -> np.ndarray:
    """(1 + 3K,) Fourier coefficients a0, (a_k, b_k, c_k) fitted to one torque history."""
    span = t[-1] - t[0]
    grid = freq_grid if freq_grid is not None else np.linspace(0.25, 40.0, 160) * (2 * np.pi / span) / 4
    b: list[float] = []
    for _ in range(terms):
        b.append(best_frequency(t, y, b, np.asarray(grid, dtype=float)))
    coef, _ = _linear_fit(t, y, b)
    p0 = _pack(coef, b)
    res = least_squares(lambda p: _model(p, t, terms) - y, p0, jac=lambda p: _jacobian(p, t, terms),
                        method="lm", max_nfev=REFINE_NFEV * p0.size)
    return res.x if res.cost <= 0.5 * float(((_model(p0, t, terms) - y) ** 2).sum()) else p0


def fit_fourier(t, T, terms: int = 1, freq_grid=None) -> np.ndarray:
    """Design vector n (1 + 3K) of the Fourier model fitted to torques T (N, n) at t (N,)."""
    t = np.asarray(t, dtype=float)
    T = np.asarray(T, dtype=float)
    if T.ndim != 2 or T.shape[0] != t.size or t.size < 3 * (1 + 3 * terms):
        raise InputError("torque", T.shape, f"needs (N, n) torques with N >= {3 * (1 + 3 * terms)} samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(T))):
        raise InputError("torque", "non-finite", "times and torques must be finite")
    return np.concatenate([fit_motor(t, T[:, j], terms, freq_grid) for j in range(T.shape[1])])
