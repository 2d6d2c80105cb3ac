"""Compiled DOP853 integration of the arm's equations of motion (internal).

Why hand-written (docs/decisions.md): synthesis runs thousands of simulations
and SciPy's ``solve_ivp`` spends most of a 16 ms thesis simulation in
per-step Python overhead.  This is SciPy's DOP853 (Hairer's 8(5,3) pair with
the same Butcher tableau, taken from ``scipy.integrate._ivp``, the same
error norm, step-size control and 7th-order dense output) compiled with
Numba together with the right-hand side.  ``tests/test_simulate.py`` checks
it against ``solve_ivp(method="DOP853")``.

State y = (θ_0..θ_{n−1}, ω_0..ω_{n−1}, s) with s the end effector's path
length relative to the web (ṡ = |v_P − (0, v0)|), in the design's units.

``integrate`` releases the GIL (``nogil``): the columns of a finite-difference
Jacobian are integrated in threads (``robopt.synthesis.jacobian_map``).

Torque models (``kind``): 0 Fourier, ``P`` (n, 1 + 3K) rows (a0, a1, b1, c1, …);
1 piecewise polynomial (SciPy PPoly layout), ``P`` (4·(m−1), n), ``brk`` (m,),
held constant outside [brk[0], brk[-1]].
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _co

A = np.ascontiguousarray(_co.A, dtype=np.float64)
B = np.ascontiguousarray(_co.B, dtype=np.float64)
C = np.ascontiguousarray(_co.C, dtype=np.float64)
E3 = np.ascontiguousarray(_co.E3, dtype=np.float64)
E5 = np.ascontiguousarray(_co.E5, dtype=np.float64)
D = np.ascontiguousarray(_co.D, dtype=np.float64)
N_STAGES = _co.N_STAGES
N_EXT = _co.N_STAGES_EXTENDED
POWER = _co.INTERPOLATOR_POWER

STATUS_OK, STATUS_MAX_STEPS, STATUS_STEP_SMALL, STATUS_NONFINITE, STATUS_SHORT = 0, 1, 2, 3, 4


@njit(cache=True)
def _torque(kind, t, P, brk, out):
    n = out.shape[0]
    if kind == 0:
        K = (P.shape[1] - 1) // 3
        for i in range(n):
            v = P[i, 0]
            for k in range(K):
                ph = P[i, 2 + 3 * k] * t
                v += P[i, 1 + 3 * k] * np.cos(ph) + P[i, 3 + 3 * k] * np.sin(ph)
            out[i] = v
    else:
        m = brk.shape[0]
        if t <= brk[0]:
            j, x = 0, 0.0
        elif t >= brk[m - 1]:
            j, x = m - 2, brk[m - 1] - brk[m - 2]
        else:
            lo, hi = 0, m - 1
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if brk[mid] <= t:
                    lo = mid
                else:
                    hi = mid
            j, x = lo, t - brk[lo]
        nseg = m - 1
        for i in range(n):
            out[i] = ((P[j, i] * x + P[nseg + j, i]) * x + P[2 * nseg + j, i]) * x + P[3 * nseg + j, i]


@njit(cache=True)
def _rhs(t, y, prm, kind, P, brk, out, M, tq, cs, sn, q):
    """ẏ for the arm; prm = [v0, gx, gy, fx, fy, tl, C (n*n), L (n), s1 (n)]."""
    n = tq.shape[0]
    v0, gx, gy, fx, fy, tl = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5]
    oc, ol, os_ = 6, 6 + n * n, 6 + n * n + n
    _torque(kind, t, P, brk, tq)
    vx, vy = 0.0, 0.0
    for i in range(n):
        cs[i] = np.cos(y[i])
        sn[i] = np.sin(y[i])
        vx -= prm[ol + i] * y[n + i] * sn[i]
        vy += prm[ol + i] * y[n + i] * cs[i]
    for i in range(n):
        qi = tq[i] - (tq[i + 1] if i + 1 < n else 0.0)
        qi += prm[os_ + i] * (-gx * sn[i] + gy * cs[i])
        qi -= prm[ol + i] * (-fx * sn[i] + fy * cs[i])
        for j in range(n):
            cij = prm[oc + i * n + j]
            qi -= cij * (sn[i] * cs[j] - cs[i] * sn[j]) * y[n + j] * y[n + j]
            M[i, j] = cij * (cs[i] * cs[j] + sn[i] * sn[j])
        q[i] = qi
    q[n - 1] -= tl
    # Cholesky solve M a = q (M is symmetric positive definite).
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= M[j, k] * M[j, k]
        d = np.sqrt(d)
        M[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s / d
    for i in range(n):
        s = q[i]
        for k in range(i):
            s -= M[i, k] * q[k]
        q[i] = s / M[i, i]
    for i in range(n - 1, -1, -1):
        s = q[i]
        for k in range(i + 1, n):
            s -= M[k, i] * q[k]
        q[i] = s / M[i, i]
    for i in range(n):
        out[i] = y[n + i]
        out[n + i] = q[i]
    out[2 * n] = np.sqrt(vx * vx + (vy - v0) * (vy - v0))


@njit(cache=True)
def _rms(v):
    s = 0.0
    for x in v:
        s += x * x
    return np.sqrt(s / v.shape[0])


@njit(cache=True)
def _dense1(F, y_old, x, d):
    """Component d of the 7th-order dense output at x = (t − t_old) / h."""
    v = 0.0
    for i in range(POWER):
        v += F[POWER - 1 - i, d]
        if i % 2 == 0:
            v *= x
        else:
            v *= 1.0 - x
    return v + y_old[d]


@njit(cache=True)
def _dense(F, y_old, x, out):
    for d in range(out.shape[0]):
        out[d] = _dense1(F, y_old, x, d)


@njit(cache=True, nogil=True)
def integrate(y0, t_end, targets, mode, rtol, atol, max_steps, prm, kind, P, brk,
              A, B, C, E3, E5, D):
    """Integrate from t = 0 and report the state at ``targets``.

    mode 0: targets are times in [0, t_end] (increasing).
    mode 1: targets are path lengths s (increasing); integration stops at the
            last one, t_end being an upper bound on the time.
    Step budget: at most ``max_steps`` accepted steps and ``4 max_steps`` attempts
    (accepted + rejected); past it the status is STATUS_MAX_STEPS.  A non-finite
    step size or state ends with STATUS_NONFINITE.
    Returns (t_at (M,), Y (M, dim), status, nfev, nsteps, t_reached).
    """
    dim = y0.shape[0]
    n = (dim - 1) // 2
    M_t = targets.shape[0]
    out_t = np.full(M_t, np.nan)
    out_y = np.full((M_t, dim), np.nan)
    Mw = np.empty((n, n))
    tq = np.empty(n)
    cs = np.empty(n)
    sn = np.empty(n)
    qw = np.empty(n)
    K = np.empty((N_EXT, dim))
    F = np.empty((POWER, dim))
    y = y0.copy()
    f = np.empty(dim)
    ynew = np.empty(dim)
    ytmp = np.empty(dim)
    yout = np.empty(dim)
    _rhs(0.0, y, prm, kind, P, brk, f, Mw, tq, cs, sn, qw)
    nfev = 1
    t = 0.0
    k_next = 0
    # Targets at (or before) the start.
    while k_next < M_t and ((mode == 0 and targets[k_next] <= 0.0) or
                            (mode == 1 and targets[k_next] <= y[dim - 1])):
        out_t[k_next] = 0.0
        out_y[k_next] = y
        k_next += 1
    # Initial step (Hairer, as SciPy's select_initial_step, order 7).
    scale = atol + np.abs(y) * rtol
    d0 = _rms(y / scale)
    d1 = _rms(f / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for i in range(dim):
        ytmp[i] = y[i] + h0 * f[i]
    _rhs(h0, ytmp, prm, kind, P, brk, K[1], Mw, tq, cs, sn, qw)
    nfev += 1
    d2 = _rms((K[1] - f) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h_abs = min(100 * h0, h1, t_end)
    status = STATUS_OK
    nsteps = 0
    attempts = 0
    while k_next < M_t and t < t_end:
        if nsteps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        rejected = False
        while True:
            attempts += 1
            if attempts > 4 * max_steps:  # rejected steps count too: a bounded budget
                status = STATUS_MAX_STEPS
                break
            if not np.isfinite(h_abs):  # a NaN step size would never shrink below min_step
                status = STATUS_NONFINITE
                break
            if h_abs < min_step:
                status = STATUS_STEP_SMALL
                break
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            for i in range(dim):
                K[0, i] = f[i]
            for s in range(1, N_STAGES):
                for i in range(dim):
                    acc = 0.0
                    for j in range(s):
                        acc += K[j, i] * A[s, j]
                    ytmp[i] = y[i] + h * acc
                _rhs(t + C[s] * h, ytmp, prm, kind, P, brk, K[s], Mw, tq, cs, sn, qw)
            for i in range(dim):
                acc = 0.0
                for j in range(N_STAGES):
                    acc += K[j, i] * B[j]
                ynew[i] = y[i] + h * acc
            _rhs(t_new, ynew, prm, kind, P, brk, K[N_STAGES], Mw, tq, cs, sn, qw)
            nfev += N_STAGES
            e5 = 0.0
            e3 = 0.0
            finite = True
            for i in range(dim):
                sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
                a5 = 0.0
                a3 = 0.0
                for j in range(N_STAGES + 1):
                    a5 += K[j, i] * E5[j]
                    a3 += K[j, i] * E3[j]
                e5 += (a5 / sc) ** 2
                e3 += (a3 / sc) ** 2
                if not np.isfinite(ynew[i]):
                    finite = False
            if not finite:
                err = np.inf
            elif e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = h * e5 / np.sqrt((e5 + 0.01 * e3) * dim)
            if err < 1.0:
                factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            if not np.isfinite(err) and h_abs < 1e-12:
                status = STATUS_NONFINITE
                break
            h_abs *= max(0.2, 0.9 * err ** (-1.0 / 8.0)) if np.isfinite(err) else 0.2
            rejected = True
        if status != STATUS_OK:
            break
        nsteps += 1
        # Dense output for this step (needs 3 extra stages).
        have_dense = False
        need = (mode == 0 and targets[k_next] <= t_new) or \
               (mode == 1 and targets[k_next] <= ynew[dim - 1])
        if need:
            for s in range(N_STAGES + 1, N_EXT):
                for i in range(dim):
                    acc = 0.0
                    for j in range(s):
                        acc += K[j, i] * A[s, j]
                    ytmp[i] = y[i] + h * acc
                _rhs(t + C[s] * h, ytmp, prm, kind, P, brk, K[s], Mw, tq, cs, sn, qw)
            nfev += N_EXT - N_STAGES - 1
            for i in range(dim):
                dy = ynew[i] - y[i]
                F[0, i] = dy
                F[1, i] = h * K[0, i] - dy
                F[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
                for r in range(POWER - 3):
                    acc = 0.0
                    for j in range(N_EXT):
                        acc += D[r, j] * K[j, i]
                    F[3 + r, i] = h * acc
            have_dense = True
        while have_dense and k_next < M_t:
            if mode == 0:
                if targets[k_next] > t_new:
                    break
                x = (targets[k_next] - t) / h
                _dense(F, y, x, yout)
                out_t[k_next] = targets[k_next]
                out_y[k_next] = yout
            else:
                goal = targets[k_next]
                if goal > ynew[dim - 1]:
                    break
                # s is increasing: Illinois (modified regula falsi) on x in [0, 1].
                xa, xb = 0.0, 1.0
                fa, fb = y[dim - 1] - goal, ynew[dim - 1] - goal
                x = 1.0
                side = 0
                for _ in range(60):
                    if fb == fa:
                        break
                    x = (xa * fb - xb * fa) / (fb - fa)
                    fx = _dense1(F, y, x, dim - 1) - goal
                    if abs(fx) <= 1e-14 * (1.0 + abs(goal)):
                        break
                    if fx * fb > 0:
                        xb, fb = x, fx
                        if side == -1:
                            fa *= 0.5
                        side = -1
                    else:
                        xa, fa = x, fx
                        if side == 1:
                            fb *= 0.5
                        side = 1
                _dense(F, y, x, yout)
                out_t[k_next] = t + x * h
                out_y[k_next] = yout
            k_next += 1
        t = t_new
        for i in range(dim):
            y[i] = ynew[i]
            f[i] = K[N_STAGES, i]
    if status == STATUS_OK and k_next < M_t:
        status = STATUS_SHORT
    return out_t, out_y, status, nfev, nsteps, t


_NO_BREAK = np.zeros(2)


def integrate_fourier(y0, t_end, targets, mode, rtol, atol, max_steps, prm, P):
    """:func:`integrate` of a Fourier torque model P (n, 1 + 3K), this module's DOP853
    tableau (the call that synthesis and the pieces of a piecewise model share)."""
    return integrate(y0, t_end, targets, mode, rtol, atol, max_steps, prm, 0, P, _NO_BREAK,
                     A, B, C, E3, E5, D)

