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


def grid_columns(t, grid):
    """(cos, sin) of every grid frequency at t, each (N, G): the new columns that
    :func:`best_frequency` tries (the same for every motor and term of one motion)."""
    tg = np.outer(t, grid)
    return np.cos(tg), np.sin(tg)


def best_frequency(t, y, b, grid, columns=None):
    """The grid frequency g minimising the linear least-squares residual with the
    frequencies b + [g]: the residual of each candidate from the normal equations
    of the QR-orthogonalised known basis plus the two new columns, all candidates
    at once (a batched 2 x 2 solve instead of one lstsq per grid point).
    ``columns``: :func:`grid_columns` of (t, grid), if already computed."""
    Q, _ = np.linalg.qr(_basis(t, b))            # orthonormal known columns (N, p)
    r = y - Q @ (Q.T @ y)                          # residual of the known model
    C0, S0 = grid_columns(t, grid) if columns is None else columns   # (N, G) new columns
    C = C0 - Q @ (Q.T @ C0)                        # projected off the known space
    S = S0 - Q @ (Q.T @ S0)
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


class _Terms:
    """cos(b_k t), sin(b_k t) of a design p, kept for the last p: the refinement asks
    for the model and then its Jacobian at the same p (the same numbers, once)."""

    def __init__(self, t, K):
        self.t, self.K, self.key, self.cs = t, K, None, None

    def __call__(self, p):
        key = p.tobytes()
        if key != self.key:
            self.key = key
            self.cs = [(np.cos(b * self.t), np.sin(b * self.t)) for b in p[2:3 * self.K + 1:3]]
        return self.cs


def _model(p, t, K, terms=None):
    cs = (terms or _Terms(t, K))(p)
    v = np.full_like(t, p[0])
    for k in range(K):
        a, c = p[1 + 3 * k], p[3 + 3 * k]
        cb, sb = cs[k]
        v = v + a * cb + c * sb
    return v


def _jacobian(p, t, K, terms=None):
    """(N, 1 + 3K) exact derivatives of :func:`_model` (the refinement's Jacobian:
    with finite differences the refinement cost ~0.3 s per motor at K >= 3)."""
    cs = (terms or _Terms(t, K))(p)
    J = np.empty((t.size, 1 + 3 * K))
    J[:, 0] = 1.0
    for k in range(K):
        a, c = p[1 + 3 * k], p[3 + 3 * k]
        cb, sb = cs[k]
        J[:, 1 + 3 * k] = cb
        J[:, 2 + 3 * k] = t * (c * cb - a * sb)
        J[:, 3 + 3 * k] = sb
    return J


#: the refinement stops after this many evaluations per coefficient (a start
#: needs a good fit, not the last digit)
REFINE_NFEV = 20


def frequency_grid(t, freq_grid=None) -> np.ndarray:
    """The frequencies (rad/s) the terms are sought on: ``freq_grid``, or 160 from
    1/16 to 10 cycles per span of t."""
    span = t[-1] - t[0]
    grid = freq_grid if freq_grid is not None else np.linspace(0.25, 40.0, 160) * (2 * np.pi / span) / 4
    return np.asarray(grid, dtype=float)


def fit_motor(t, y, terms=1, freq_grid=None, columns=None) -> np.ndarray:
    """(1 + 3K,) Fourier coefficients a0, (a_k, b_k, c_k) fitted to one torque history;
    ``columns``: :func:`grid_columns` of t and the grid, if already computed."""
    grid = frequency_grid(t, freq_grid)
    if columns is None:
        columns = grid_columns(t, grid)
    b: list[float] = []
    for _ in range(terms):
        b.append(best_frequency(t, y, b, grid, columns))
    coef, _ = _linear_fit(t, y, b)
    p0 = _pack(coef, b)
    cs = _Terms(t, terms)
    res = least_squares(lambda p: _model(p, t, terms, cs) - y, p0, jac=lambda p: _jacobian(p, t, terms, cs),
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
    columns = grid_columns(t, frequency_grid(t, freq_grid))  # (one motion: its motors share them)
    return np.concatenate([fit_motor(t, T[:, j], terms, freq_grid, columns) for j in range(T.shape[1])])
