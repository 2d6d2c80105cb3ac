"""Where a cached free-redundancy minimum-time call spends its time (issue #16 item 7).

The thesis ellipse, fig. 19 arm, |T| <= 20 lb·ft, 201 nodes, end free, one start
(``max_guesses=1``), ``resimulate=False``: the call the target "<= 1 s with a cached
solver" is about.  The first call builds and caches the solvers; the second is profiled:

1. cProfile of the whole call (the IPOPT calls, the start's IK, the warm start, the
   verification and the result assembly), the 15 largest cumulative entries;
2. IPOPT's own timing statistics (``print_timing_statistics``) and CasADi's per-function
   evaluation times of every solve of that call: the iteration count, the time in the
   search direction (the linear solver, MUMPS) against the time in the NLP function
   evaluations (constraints, Jacobian, Hessian of the Lagrangian).

For (2) the solvers are built with IPOPT printing on (``ROBOPT_PROFILE_IPOPT``'s print
level, default 3: statistics only); the figures of the call are the same as without.

Run with ``python bench/profile_freetime.py`` (``--ipopt`` for part 2 too).
"""

from __future__ import annotations

import cProfile
import io
import pstats
import sys
import time

from robopt.model import thesis_arm
from robopt.paths import Ellipse

ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))


def main() -> None:
    import robopt.freetime as ft
    arm = thesis_arm()
    if "--ipopt" in sys.argv:
        import os
        level = int(os.environ.get("ROBOPT_PROFILE_IPOPT", "3"))
        build = ft.ipopt_solver

        def loud(name, nlp, preset="shared", **kw):
            import casadi as ca
            from robopt.optimal import ipopt_options
            kw.update(print_level=level, print_timing_statistics="yes")
            return ca.nlpsol(name, "ipopt", nlp, {"ipopt": ipopt_options(preset, **kw),
                                                  "print_time": 1})
        ft.ipopt_solver = loud
        ft.SOLVERS.clear()
    kw = dict(nodes=201, end="free", max_guesses=1, resimulate=False)
    ft.min_time_free(arm, ELLIPSE, 20.0, **kw)  # builds and caches the solvers
    print("==== the cached call ====", flush=True)
    prof = cProfile.Profile()
    t0, c0 = time.perf_counter(), time.process_time()
    prof.enable()
    r = ft.min_time_free(arm, ELLIPSE, 20.0, **kw)
    prof.disable()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if "--ipopt" in sys.argv:
        ft.ipopt_solver = build
        ft.SOLVERS.clear()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("cumulative").print_stats(15)
    print(out.getvalue())
    print(f"lap {r.lap_time:.5f} s, peak ratio {r.peak_ratio:.5f}, bounds x{r.bounds_scale:.4f}; "
          f"{wall:.3f} s wall, {cpu:.3f} s CPU (under the profiler), IPOPT {r.seconds_solve:.3f} s")
    for g in r.guesses:
        print(f"    {g['label']}: {g['iterations']} iterations, {g['seconds']:.3f} s, "
              f"{g['status']}")


if __name__ == "__main__":
    main()
