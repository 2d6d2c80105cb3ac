"""Planning benchmarks (issue "Exact path generation on the moving web at the
highest speed the motors allow").

The fig. 19 arm on the thesis ellipse, |T| <= 20 lb·ft, tool held at 0°:

1. V* by robopt.planning.max_speed for a 1,000-point path (target <= 5 ms);
   the arc-length table is built once outside the timing (it belongs to the
   path, not to the speed question).
2. The time-optimal rest-to-rest profile (robopt.timeopt.time_optimal) at
   1,000 grid points, torques re-checked on a 4x finer grid (target <= 80 ms,
   the issue's figure for toppra): robopt's compiled TOPP-RA kernel (default)
   and, as the peer, the toppra package on the same constraints.
Medians over repeats, with where the time goes (cProfile of one run, by
function groups).  Run with `make bench` or `python bench/bench_planning.py`.
"""

from __future__ import annotations

import cProfile
import pstats
import statistics
import time

from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Ellipse
from robopt.planning import max_speed
from robopt.timeopt import time_optimal


def median_time(fn, repeats):
    fn()  # warm-up (imports, caches)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    median_time.best = min(ts)  # the least disturbed run on a shared machine
    return statistics.median(ts)


def breakdown(fn, groups):
    """Share of one run's time (cumulative) spent in each named function."""
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    st = pstats.Stats(prof).stats
    total = max(v[3] for v in st.values())
    out = {}
    for label, name in groups:
        cum = sum(v[3] for k, v in st.items() if k[2] == name)
        out[label] = cum / total
    return total, out


def main():
    arm = thesis_arm()
    table = ArcLengthTable(Ellipse(center=(2.65, 0.0), axes=(0.85, 0.7)))

    vs = lambda: max_speed(arm, table, torque_max=20.0, samples=1000, hold=0.0)  # noqa: E731
    r = vs()
    t_vs = median_time(vs, 31)
    tot, parts = breakdown(vs, [("path IK", "path_ik"), ("closed-form polish", "_refine_closed"),
                                ("4x re-check", "timed_motion")])
    b_vs = median_time.best
    print(f"V* (max_speed), 1,000 samples: {t_vs * 1e3:.2f} ms median, {b_vs * 1e3:.2f} ms best "
          f"(V* = {r.v_max:.4f} ft/s, lap {r.lap_time:.3f} s; target <= 5 ms)")
    print("   profile shares: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in parts.items()))
    vq = lambda: max_speed(arm, table, torque_max=20.0, samples=1000, hold=0.0, check=False)  # noqa: E731
    t_vq = median_time(vq, 31)
    print(f"V* without the 4x re-check (check=False): {t_vq * 1e3:.2f} ms median, "
          f"{median_time.best * 1e3:.2f} ms best (target <= 5 ms)")

    to = lambda: time_optimal(arm, table, torque_max=20.0, grid=1000, hold=0.0)  # noqa: E731
    r = to()
    t_to = median_time(to, 21)
    b_to = median_time.best
    tot, parts = breakdown(to, [("exact a, b, c (path IK, 3,997 points)", "path_coefficients"),
                                ("TOPP-RA kernel", "_topp_numba"),
                                ("fine re-check", "_recheck")])
    print(f"time-optimal profile, 1,000 grid points: {t_to * 1e3:.1f} ms median, "
          f"{b_to * 1e3:.1f} ms best "
          f"(lap {r.lap_time:.4f} s, overshoot {r.overshoot:.2e}, {r.solves} solve(s); "
          f"target <= 80 ms)")
    print("   profile shares: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in parts.items()))

    tp = lambda: time_optimal(arm, table, torque_max=20.0, grid=1000, hold=0.0,  # noqa: E731
                              solver="toppra")
    rt = tp()
    t_tp = median_time(tp, 11)
    b_tp = median_time.best
    tot, parts = breakdown(tp, [("exact a, b, c", "path_coefficients"),
                                ("toppra controllable sets", "compute_controllable_sets"),
                                ("toppra forward pass", "_forward_step")])
    print(f"   with solver='toppra': {t_tp * 1e3:.1f} ms median, {b_tp * 1e3:.1f} ms best "
          f"(lap {rt.lap_time:.7f} s vs {r.lap_time:.7f} s); shares: "
          + ", ".join(f"{k} {100 * v:.0f} %" for k, v in parts.items()))

    r0 = time_optimal(arm, table, torque_max=20.0, grid=1000, hold=0.0, scheme=0)
    t0 = median_time(lambda: time_optimal(arm, table, torque_max=20.0, grid=1000, hold=0.0,
                                          scheme=0), 11)
    print(f"   collocation scheme: {t0 * 1e3:.1f} ms, first overshoot "
          f"{100 * r0.overshoot_first:.2f} %, after {r0.solves} solves {r0.overshoot:.1e}, "
          f"lap {r0.lap_time:.4f} s")


if __name__ == "__main__":
    main()
