"""Free-redundancy benchmarks (issue: exact path generation — redundancy, time-optimal motion).

Fig. 19 arm, thesis ellipse (centre (2.65, 0), semi-axes 0.85, 0.7, from (3.5, 0)
counter-clockwise), |T| <= 20 lb*ft each motor.

1. Optimised redundancy at constant speed (robopt.redundancy): V* with the last
   link allowed one full turn (issue: 11.9 ft/s) and without (issue: 4.2 ft/s),
   re-checked on a fine grid; fixed orientation 1.7996 ft/s.
2. Free-redundancy minimum time (robopt.freetime) on 201 nodes, from rest to a
   free end speed (issue: 0.378 s), with a 0.036 ft band (issue: 0.298 s), and
   rest to rest; build vs solve time (target <= 2 s including the build);
   open-loop re-simulation error with node torques and with refined tables.
Run with `python bench/bench_freetime.py` (or bench/run_all.py); `--issue16`, `--cold [N]`
(issue #16 item 7: N fresh processes per case), `--suite [case numbers]`, `--min-time`.
"""

from __future__ import annotations

import time

import numpy as np

from robopt.dynamics import inverse_dynamics
from robopt.freetime import SOLVERS, min_time_free
from robopt.model import thesis_arm
from robopt.paths import Ellipse
from robopt.redundancy import optimise_redundancy

ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))
#: the thesis ellipse traced clockwise (from (3.5, 0))
CLOCKWISE = Ellipse((2.65, 0.0), (0.85, 0.7), sweep_deg=-360.0)


def pickplace_arm():
    """The thesis's pick & place arm (fig. 23, examples/pickplace-arm.toml)."""
    from pathlib import Path
    from robopt.model import load_arm
    return load_arm(Path(__file__).parent.parent / "examples" / "pickplace-arm.toml")


def redundancy(arm, terms, method="ipopt"):
    for full in (True, False):
        t0 = time.perf_counter()
        r = optimise_redundancy(arm, ELLIPSE, 20.0, full_turn=full, terms=terms, method=method)
        dt = time.perf_counter() - t0
        s = np.linspace(0.0, r.s[-1], 40001)
        T = r.v_max ** 2 * inverse_dynamics(arm, *r.ik_at(s))
        free = "" if r.free_v_max is None else f", all-angle nodes {r.free_v_max:.4f} ft/s"
        print(f"redundancy ({method}), full turn {'allowed' if full else 'forbidden'}, "
              f"{terms} harmonics: "
              f"V* = {r.v_max:.4f} ft/s ({r.v_max / r.fixed_v_max:.2f}x fixed "
              f"{r.fixed_v_max:.4f}), turns {int(r.turns[0])}, limiting {r.limiting_name} "
              f"at s = {r.limiting_s:.3f}, max|T|/Tmax on 40,001 points {np.abs(T).max() / 20:.9f}, "
              f"{len(r.guesses)} starts{free}, {dt:.1f} s")


def freetime(arm, nodes):
    for end, band in (("free", 0.0), ("free", 0.036), ("rest", 0.0)):
        SOLVERS.clear()  # measure the build too
        t0 = time.perf_counter()
        r = min_time_free(arm, ELLIPSE, 20.0, nodes=nodes, band=band, end=end, resim_refine=16)
        dt = time.perf_counter() - t0
        print(f"min time, end {end}, band {band} ft, {nodes} nodes: lap {r.lap_time:.4f} s "
              f"(best start: {r.best_guess}), peak |T|/Tmax {r.peak_ratio:.9f}, path error at "
              f"nodes {r.path_error_max:.2e} ft, between nodes {r.path_error_between:.2e} ft, "
              f"open-loop re-simulation (16 torque points per interval) {r.resim_error_max:.2e} ft; "
              f"build {r.seconds_build:.2f} s, IPOPT {r.seconds_solve:.2f} s, total {dt:.2f} s")
        for g in r.guesses:
            print(f"    {g['label']}: {g['lap_time']:.4f} s, {g['status']}, {g['seconds']:.2f} s")
    # the fastest path to the figure: the single most promising start
    SOLVERS.clear()
    t0 = time.perf_counter()
    r = min_time_free(arm, ELLIPSE, 20.0, nodes=nodes, end="free", max_guesses=1)
    dt = time.perf_counter() - t0
    print(f"min time, one start (crank), {nodes} nodes: lap {r.lap_time:.4f} s, build "
          f"{r.seconds_build:.2f} s, IPOPT {r.seconds_solve:.2f} s, total {dt:.2f} s; "
          f"re-simulation on the node torques {r.resim_error_max:.2e} ft")


def resimulation(arm, nodes):
    r = min_time_free(arm, ELLIPSE, 20.0, nodes=nodes, end="free", max_guesses=2,
                      resim_refine=16)
    print(f"re-simulation, {nodes} nodes, 16 exact torques per interval: lap {r.lap_time:.4f} s, "
          f"path error between nodes {r.path_error_between:.2e} ft, open loop "
          f"{r.resim_error_max:.2e} ft (end {r.resim_end_error:.2e} ft); build "
          f"{r.seconds_build:.2f} s, IPOPT {r.seconds_solve:.2f} s")


def issue16(arm, repeats=3):
    """Issue #16 item 7: optimised redundancy cold (targets <= 3 s, V* 11.12 / 11.82) and
    free-redundancy minimum time with a cached solver (target <= 1 s); medians."""
    import statistics
    for label, kw in (("periodic, free method", dict(method="free")),
                      ("open lap", dict(lap="open"))):
        c0, t0 = time.process_time(), time.perf_counter()
        r = optimise_redundancy(arm, ELLIPSE, 20.0, **kw)
        print(f"optimised redundancy ({label}), cold: V* = {r.v_max:.4f} ft/s, "
              f"{time.perf_counter() - t0:.1f} s wall, {time.process_time() - c0:.1f} s CPU")
    issue16_min_time(arm, repeats)


COLD = """
import time
c0, t0 = time.process_time(), time.perf_counter()
from robopt.model import thesis_arm
from robopt.paths import Ellipse
from robopt.redundancy import optimise_redundancy
c1, t1 = time.process_time(), time.perf_counter()
r = optimise_redundancy(thesis_arm(), Ellipse((2.65, 0.0), (0.85, 0.7)), 20.0, **{kw})
print(r.v_max, time.perf_counter() - t1, time.process_time() - c1, t1 - t0)
"""


def issue16_cold(repeats=3):
    """Issue #16 item 7, cold: each run a fresh process (the robopt on this process's
    path, e.g. PYTHONPATH=old/src for the code before), the call timed inside it (wall and
    CPU; the imports apart); medians of ``repeats`` and the load average before/after."""
    import os
    import statistics
    import subprocess
    import sys
    with open("/proc/loadavg") as f:
        print(f"load average: {f.read().split()[:3]}")
    for label, kw in (("periodic, free method", 'dict(method="free")'),
                      ("open lap", 'dict(lap="open")')):
        vs, ws, cs, im = [], [], [], []
        for _ in range(repeats):
            out = subprocess.run([sys.executable, "-c", COLD.replace("{kw}", kw)],
                                 capture_output=True, text=True, check=True,
                                 env=dict(os.environ)).stdout.split()
            v, w, c, i = map(float, out[-4:])
            vs.append(v)
            ws.append(w)
            cs.append(c)
            im.append(i)
        print(f"optimised redundancy ({label}), cold, {repeats} fresh processes: V* "
              f"{', '.join(f'{v:.6f}' for v in vs)} ft/s; median {statistics.median(ws):.2f} s "
              f"wall (runs {', '.join(f'{w:.2f}' for w in ws)}), {statistics.median(cs):.2f} s "
              f"CPU; imports {statistics.median(im):.2f} s")
    with open("/proc/loadavg") as f:
        print(f"load average at the end: {f.read().split()[:3]}")


def issue16_min_time(arm, repeats=5):
    """The min-time half of issue16: 201 nodes, end free, cached solvers (target <= 1 s),
    wall and CPU medians of ``repeats`` (at least 5) cached calls, the starts' IPOPT
    iterations and seconds, the verification figures and the load average.

    What is cached: the built solvers only (robopt.freetime.SOLVERS, per arm, path, node
    count, band and boundary kinds).  Every timed call is a fresh start: its own guesses
    from the IK, the coarse multi-start, the refinement from the coarse answer, the fine
    torque check; nothing is carried over from the previous call's solution."""
    import statistics
    repeats = max(5, int(repeats))
    with open("/proc/loadavg") as f:
        print(f"load average: {f.read().split()[:3]}")
    for mg in (1, None):
        min_time_free(arm, ELLIPSE, 20.0, nodes=201, end="free", max_guesses=mg,
                      resimulate=False)  # builds and caches the solvers
        ts, cs = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            r = min_time_free(arm, ELLIPSE, 20.0, nodes=201, end="free", max_guesses=mg,
                              resimulate=False)
            ts.append(time.perf_counter() - t0)
            cs.append(time.process_time() - c0)
        its = [g["iterations"] for g in r.guesses if g["iterations"] > 0]
        ipopt = [round(g["seconds"], 3) for g in r.guesses if g["iterations"] > 0]
        print(f"min time, 201 nodes, end free, {'one start' if mg else 'all starts'}, cached "
              f"solver: lap {r.lap_time:.5f} s (verified: peak ratio {r.peak_ratio:.5f}, bounds "
              f"x{r.bounds_scale:.4f}, path error between nodes {r.path_error_between:.1e} ft); "
              f"median of {repeats} {statistics.median(ts):.3f} s wall, "
              f"{statistics.median(cs):.3f} s CPU, best {min(ts):.3f} s; IPOPT iterations {its}, "
              f"seconds {ipopt}")
    with open("/proc/loadavg") as f:
        print(f"load average at the end: {f.read().split()[:3]}")


def suite(arm):
    """Optimised redundancy (method="free", default starts) off the thesis's ellipse:
    V* and CPU time per case (tests/test_redundancy_speed.py holds the figures of the
    code before issue #16 item 7 for the first two)."""
    import sys
    from robopt.paths import Circle, Line, SplinePath
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent.parent / "tests"))
    from suites.synthesis_paths import rounded_rectangle
    cases = [
        ("ellipse (2.3, 0.4), axes 0.6 x 0.45", arm, Ellipse((2.3, 0.4), (0.6, 0.45)),
         dict(method="free")),
        ("off-centre circle (2.2, -0.5), r 0.5", arm, Circle((2.2, -0.5), 0.5),
         dict(method="free")),
        ("rounded rectangle 1.2 x 0.8, r 0.2", arm,
         SplinePath(rounded_rectangle((2.1, 0.2), 1.2, 0.8, 0.2), closed=True),
         dict(method="free")),
        ("thesis ellipse, arm masses x1.5, inertias x0.7", arm.scaled(mass=1.5, inertia=0.7),
         ELLIPSE, dict(method="free")),
        ("line (3, 0.5)-(1.5, 0.2), ipopt", arm, Line((3.0, 0.5), (1.5, 0.2)), dict()),
        # red16 (added before any tuning): another arm, a clockwise path, a small circle,
        # and open laps off the thesis case
        ("ellipse (2.3, 0.3), axes 0.7 x 0.5, pick & place arm (fig. 23)", pickplace_arm(),
         Ellipse((2.3, 0.3), (0.7, 0.5)), dict(method="free")),
        ("thesis ellipse clockwise", arm, CLOCKWISE, dict(method="free")),
        ("small circle (2.4, 0.3), r 0.2", arm, Circle((2.4, 0.3), 0.2), dict(method="free")),
        ("open lap, thesis ellipse, no turn", arm, ELLIPSE, dict(lap="open", full_turn=False)),
        ("open lap, thesis ellipse clockwise", arm, CLOCKWISE, dict(lap="open")),
        ("open lap, off-centre circle (2.2, -0.5), r 0.5", arm, Circle((2.2, -0.5), 0.5),
         dict(lap="open")),
    ]
    only = [a for a in sys.argv[2:] if not a.startswith("-")]
    for number, (label, a, path, kw) in enumerate(cases, 1):
        if only and str(number) not in only:
            continue
        c0, t0 = time.process_time(), time.perf_counter()
        r = optimise_redundancy(a, path, 20.0, **kw)
        print(f"suite {number}: {label}: V* = {r.v_max:.6f} ft/s, "
              f"{time.perf_counter() - t0:.1f} s wall, "
              f"{time.process_time() - c0:.1f} s CPU")


def main():
    import sys
    arm = thesis_arm()
    if "--issue16" in sys.argv:
        issue16(arm)
        return
    if "--suite" in sys.argv:
        suite(arm)
        return
    if "--cold" in sys.argv:
        issue16_cold(int(sys.argv[sys.argv.index("--cold") + 1])
                     if len(sys.argv) > sys.argv.index("--cold") + 1 else 3)
        return
    if "--min-time" in sys.argv:
        issue16_min_time(arm)
        return
    freetime(arm, 201)
    resimulation(arm, 301)
    redundancy(arm, 16)
    redundancy(arm, 6, method="free")


if __name__ == "__main__":
    main()
