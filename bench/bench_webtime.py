"""Time-optimal motion on the moving web, the tool held (issue #11, item 7).

The fig. 19 arm, |T| <= 20 lb·ft, tool held at its initial angle, the thesis
ellipse's axes (0.85, 0.7) centred at (2.5, 0), start at rest on the web:

1. robopt.webtime.web_time_optimal at 201 and 1,000 collocation points, v0 = 0.3
   ft/s, end at rest on the web: cold (model built) and warm (cached solver);
   the issue's target is <= 200 ms for the profile at 1,000 points.
2. The same at v0 = 0 beside robopt.timeopt.time_optimal (TOPP-RA, the peer):
   same discretised problem, so the laps agree and the ratio is the price of the
   general (s, t) formulation.
3. Free-redundancy minimum time on the same web (robopt.freetime.min_time_free, issue #11
   items 3 and 7): the issue's table (100 nodes, end free, v0 = 0 / 0.5 / 1 / 2 ft/s) with
   the default call (multi-start on 41 nodes, refined on 100, torques verified between the
   nodes): cold (solvers built) and cached wall times, the lap against the table, the
   open-loop re-simulation (16 exact torques per interval) relative to the web.
Medians over repeats.  Run with `make bench` or `python bench/bench_webtime.py`
(`--min-time` for part 3 only).
"""

from __future__ import annotations

import statistics
import time

from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, Ellipse
from robopt.timeopt import time_optimal
from robopt.webtime import web_time_optimal


def timed(fn, repeats):
    ts, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), out


ISSUE_LAP = {0.0: 0.3487, 0.5: 0.3408, 1.0: 0.3326, 2.0: 0.3173}


def web_min_time(arm, repeats=3):
    from robopt.freetime import SOLVERS, min_time_free
    from robopt.paths import Ellipse
    path = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    with open("/proc/loadavg") as f:
        print(f"load average at the start: {f.read().split()[:3]}")
    for v0, lap in ISSUE_LAP.items():
        SOLVERS.clear()
        t0 = time.perf_counter()
        cold = min_time_free(arm, path, 20.0, nodes=100, end="free", web_speed=v0,
                             resimulate=False)
        t_cold = time.perf_counter() - t0
        med, best, r = timed(lambda: min_time_free(arm, path, 20.0, nodes=100, end="free",
                                                   web_speed=v0, resimulate=False), repeats)
        rs = min_time_free(arm, path, 20.0, nodes=100, end="free", web_speed=v0, resim_refine=16)
        print(f"web min time v0={v0}: lap {r.lap_time:.5f} s (issue {lap}, "
              f"{100 * (r.lap_time / lap - 1):+.2f} %), peak ratio {r.peak_ratio:.5f}, bounds x"
              f"{r.bounds_scale:.4f}; cold {t_cold:.2f} s (build {cold.seconds_build:.2f} s), "
              f"cached median {med:.2f} s (best {best:.2f} s); re-simulation "
              f"{rs.resim_error_max:.1e} ft, between nodes {rs.path_error_between:.1e} ft")
    with open("/proc/loadavg") as f:
        print(f"load average at the end: {f.read().split()[:3]}")


def main(repeats: int = 3) -> None:
    import sys
    arm = thesis_arm()
    if "--min-time" in sys.argv:
        web_min_time(arm, repeats)
        return
    table = ArcLengthTable(Ellipse((2.5, 0.0), (0.85, 0.7), frame="web"))
    for K in (201, 1000):
        t0 = time.perf_counter()
        cold = web_time_optimal(arm, table, torque_max=20, grid=K, web_speed=0.3, end="web")
        t_cold = time.perf_counter() - t0
        med, best, r = timed(lambda: web_time_optimal(arm, table, torque_max=20, grid=K,
                                                      web_speed=0.3, end="web"), repeats)
        print(f"web time-optimal K={K} v0=0.3: lap {r.lap_time:.5f} s, peak ratio "
              f"{r.peak_ratio:.5f}; cold {t_cold:.3f} s (build {cold.build_seconds:.3f} s), "
              f"warm median {med:.3f} s (best {best:.3f} s)")
        med0, _, r0 = timed(lambda: web_time_optimal(arm, table, torque_max=20, grid=K,
                                                     web_speed=0.0, end="web"), repeats)
        medp, _, rp = timed(lambda: time_optimal(arm, table, torque_max=20, grid=K,
                                                 web_speed=0.0), repeats)
        print(f"  v0=0: webtime {r0.lap_time:.6f} s in {med0:.3f} s; TOPP-RA {rp.lap_time:.6f} s "
              f"in {medp:.4f} s; ratio {med0 / medp:.0f}x")
    web_min_time(arm, repeats)


if __name__ == "__main__":
    main()
