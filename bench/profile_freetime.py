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

``--suite``: the 14-case suite of docs/benchmarks.md (free16) instead — paths, arms, end
states and web speeds the planner was not tuned on; per case and for one start / all starts
the lap, the verified peak ratio, the bounds scale and the CPU time of a cached call.

Run with ``python bench/profile_freetime.py`` (``--ipopt`` for part 2 too, ``--suite``).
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


def suite_cases():
    """(label, arm, path, keywords) of the suite."""
    from robopt.model import Arm, Link
    from robopt.paths import Arc, Circle, CompositePath, Line
    arm = thesis_arm()

    def rounded_rectangle(cx, cy, a, b, r):
        return CompositePath([
            Line((cx + a, cy), (cx + a, cy + b - r)), Arc((cx + a - r, cy + b - r), r, 0, 90),
            Line((cx + a - r, cy + b), (cx - a + r, cy + b)),
            Arc((cx - a + r, cy + b - r), r, 90, 90),
            Line((cx - a, cy + b - r), (cx - a, cy - b + r)),
            Arc((cx - a + r, cy - b + r), r, 180, 90),
            Line((cx - a + r, cy - b), (cx + a - r, cy - b)),
            Arc((cx + a - r, cy - b + r), r, 270, 90), Line((cx + a, cy - b + r), (cx + a, cy))])
    s_curve = CompositePath([Arc((2.2, 0.3), 0.3, -90, 180), Arc((2.2, 0.9), 0.3, 270, -180)],
                            frame="web")
    other = Arm(links=tuple(Link(length=L, mass=m, inertia=i, cg=c) for L, m, i, c in
                            zip((1.3, 1.3, 0.6), (0.3, 0.4, 0.15), (0.12, 0.15, 0.04),
                                (0.7, 0.7, 0.35))), units="ft-slug-s", name="other arm")
    web = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    return [
        ("thesis ellipse, end free, 201", arm, ELLIPSE, dict(nodes=201, end="free")),
        ("thesis ellipse, rest to rest, 201", arm, ELLIPSE, dict(nodes=201, end="rest")),
        ("thesis ellipse, band 0.036 ft, 201", arm, ELLIPSE,
         dict(nodes=201, end="free", band=0.036)),
        ("thesis ellipse, end free, 101", arm, ELLIPSE, dict(nodes=101, end="free")),
        ("thesis ellipse, end free, 401", arm, ELLIPSE, dict(nodes=401, end="free")),
        ("circle (2.2, -0.5) r 0.5, 201", arm, Circle((2.2, -0.5), 0.5),
         dict(nodes=201, end="free")),
        ("ellipse (2.3, 0.4) 0.6 x 0.45, rest, 151", arm, Ellipse((2.3, 0.4), (0.6, 0.45)),
         dict(nodes=151, end="rest")),
        ("line (3, 0.5)-(1.5, 0.2), rest, 201", arm, Line((3.0, 0.5), (1.5, 0.2)),
         dict(nodes=201, end="rest")),
        ("thesis ellipse, masses x1.5, inertias x0.7, 201", arm.scaled(mass=1.5, inertia=0.7),
         ELLIPSE, dict(nodes=201, end="free")),
        ("thesis ellipse, gravity -y, 201", arm.with_(gravity=(0.0, -32.17)), ELLIPSE,
         dict(nodes=201, end="free")),
        ("rounded rectangle (B-spline), 121", arm, rounded_rectangle(2.4, 0.0, 0.5, 0.35, 0.15),
         dict(nodes=121, end="free")),
        ("S-curve, other arm, web 1 ft/s, 81", other, s_curve,
         dict(nodes=81, end="free", web_speed=1.0)),
        ("issue #11 ellipse, web 1 ft/s, 201", arm, web,
         dict(nodes=201, end="free", web_speed=1.0)),
        ("issue #11 ellipse, web 2 ft/s, end web, 100", arm, web,
         dict(nodes=100, end="web", web_speed=2.0)),
    ]


def suite() -> None:
    from robopt.errors import RobotError
    from robopt.freetime import min_time_free
    for label, a, p, kw in suite_cases():
        for mg in (1, None):
            what = "one start" if mg else "all starts"
            try:
                min_time_free(a, p, 20.0, max_guesses=mg, resimulate=False, **kw)
                c0 = time.process_time()
                r = min_time_free(a, p, 20.0, max_guesses=mg, resimulate=False, **kw)
                c = time.process_time() - c0
            except RobotError as exc:
                print(f"{label}, {what}: {type(exc).__name__}: {str(exc)[:120]}", flush=True)
                continue
            its = [g["iterations"] for g in r.guesses if g["iterations"] > 0]
            print(f"{label}, {what}: lap {r.lap_time:.6f} s, peak ratio {r.peak_ratio:.5f}, "
                  f"bounds x{r.bounds_scale:.4f}, converged {r.converged}, {c:.2f} s CPU, "
                  f"iterations {its}", flush=True)


def main() -> None:
    import robopt.freetime as ft
    if "--suite" in sys.argv:
        suite()
        return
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
