"""Foundation benchmarks (issue: foundation §8).

1. Inverse dynamics for 100,000 random states of the fig. 19 arm
   (target ≤ 0.03 s); peer: the thesis's closed form (4.32–4.34) written out
   element by element in vectorised NumPy.
2. The 0.3567 s thesis simulation (published X) at rtol 1e-10 (target ≤ 10 ms);
   peer: SciPy's solve_ivp(DOP853) with a scalar-Python right-hand side.
Medians over repeats; run with `make bench` or `python bench/bench_foundation.py`.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from robopt.dynamics import inverse_dynamics
from robopt.model import thesis_arm
from robopt.simulate import simulate
from robopt.torque import FourierTorque

X = (4.15, 10.33, 16.57, 5.94, 8.08, 12.51, 17.10, 8.36, 6.68, 5.09, 3.21, 7.80)


def median_time(fn, repeats):
    fn()  # warm-up (JIT, caches)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def closed_form_peer(arm, th, om, al):
    """Thesis 4.32–4.34, explicitly, vectorised (the peer)."""
    C = arm.mass_coeffs
    a1, a2, a3, a4, a5, a6 = C[0, 0], C[0, 1], C[0, 2], C[1, 1], C[1, 2], C[2, 2]
    t2, t3, t4 = th.T
    w2, w3, w4 = om.T
    d2, d3, d4 = al.T
    c32, c42, c43 = np.cos(t3 - t2), np.cos(t4 - t2), np.cos(t4 - t3)
    s32, s42, s43 = np.sin(t3 - t2), np.sin(t4 - t2), np.sin(t4 - t3)
    q2 = a1 * d2 + a2 * c32 * d3 + a3 * c42 * d4 - a2 * s32 * w3**2 - a3 * s42 * w4**2
    q3 = a2 * c32 * d2 + a4 * d3 + a5 * c43 * d4 + a2 * s32 * w2**2 - a5 * s43 * w4**2
    q4 = a3 * c42 * d2 + a5 * c43 * d3 + a6 * d4 + a3 * s42 * w2**2 + a5 * s43 * w3**2
    return np.stack([q2 + q3 + q4, q3 + q4, q4], axis=1)


def scipy_peer(arm, rtol):
    C = arm.mass_coeffs.tolist()

    def rhs(t, y):
        t2, t3, t4, w2, w3, w4 = y
        T1 = X[0] + X[1] * math.cos(X[2] * t) + X[3] * math.sin(X[2] * t)
        T2 = X[4] + X[5] * math.cos(X[6] * t) + X[7] * math.sin(X[6] * t)
        T3 = X[8] + X[9] * math.cos(X[10] * t) + X[11] * math.sin(X[10] * t)
        c12, c13, c23 = math.cos(t2 - t3), math.cos(t2 - t4), math.cos(t3 - t4)
        s12, s13, s23 = math.sin(t2 - t3), math.sin(t2 - t4), math.sin(t3 - t4)
        a11, a22, a33 = C[0][0], C[1][1], C[2][2]
        a12, a13, a23 = C[0][1] * c12, C[0][2] * c13, C[1][2] * c23
        b1 = T1 - T2 - (C[0][1] * s12 * w3 * w3 + C[0][2] * s13 * w4 * w4)
        b2 = T2 - T3 - (-C[0][1] * s12 * w2 * w2 + C[1][2] * s23 * w4 * w4)
        b3 = T3 - (-C[0][2] * s13 * w2 * w2 - C[1][2] * s23 * w3 * w3)
        d = a11 * (a22 * a33 - a23 * a23) - a12 * (a12 * a33 - a23 * a13) + a13 * (a12 * a23 - a22 * a13)
        x1 = (b1 * (a22 * a33 - a23 * a23) - a12 * (b2 * a33 - a23 * b3) + a13 * (b2 * a23 - a22 * b3)) / d
        x2 = (a11 * (b2 * a33 - a23 * b3) - b1 * (a12 * a33 - a23 * a13) + a13 * (a12 * b3 - b2 * a13)) / d
        x3 = (a11 * (a22 * b3 - b2 * a23) - a12 * (a12 * b3 - b2 * a13) + b1 * (a12 * a23 - a22 * a13)) / d
        return [w2, w3, w4, x1, x2, x3]

    return solve_ivp(rhs, (0, 0.3567), [0.0] * 6, method="DOP853", rtol=rtol, atol=1e-12,
                     t_eval=np.linspace(0, 0.3567, 21))


def main():
    arm = thesis_arm()
    rng = np.random.default_rng(0)
    th, om, al = rng.uniform(-3, 3, (3, 100_000, 3))
    ours = inverse_dynamics(arm, th, om, al)
    assert np.allclose(ours, closed_form_peer(arm, th, om, al), rtol=1e-10, atol=1e-9)
    t_ours = median_time(lambda: inverse_dynamics(arm, th, om, al), 21)
    t_peer = median_time(lambda: closed_form_peer(arm, th, om, al), 21)
    print(f"inverse dynamics, 100k states: robopt {t_ours * 1e3:.1f} ms, "
          f"closed-form NumPy peer {t_peer * 1e3:.1f} ms, ratio {t_peer / t_ours:.2f}x (target <= 30 ms)")

    model = FourierTorque(X, 3)
    run = lambda: simulate(arm, model, t_end=0.3567, samples=21, rtol=1e-10)  # noqa: E731
    s = run()
    p = scipy_peer(arm, 1e-10)
    assert np.allclose(s.theta, p.y[:3].T, atol=1e-7)
    t_sim = median_time(run, 51)
    t_sp = median_time(lambda: scipy_peer(arm, 1e-10), 11)
    print(f"thesis simulation 0.3567 s, rtol 1e-10: robopt {t_sim * 1e3:.2f} ms "
          f"({s.nsteps} steps, {s.nfev} f-evals), SciPy DOP853 scalar-Python peer {t_sp * 1e3:.1f} ms "
          f"({p.nfev} f-evals), ratio {t_sp / t_sim:.1f}x (target <= 10 ms)")


if __name__ == "__main__":
    main()
