"""Arc-length tables of paths with stationary points (cusps, retracted Bézier handles)
against their regular counterparts: table build, u_of_s + frame_at_s on 10,000 points, and
one time-optimal plan through a retracted handle.  Medians of ``--repeat`` runs (CPU time).

    .venv/bin/python bench/bench_stationary.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robopt.model import thesis_arm
from robopt.paths import ArcLengthTable, ExpressionPath, path_from_svg
from robopt.timeopt import time_optimal


def drawing(n, retracted):
    c = 0 if retracted else 1
    d = "M 0 0 " + " ".join(f"C {10 * k + c} {c} {10 * k + 5} 5 {10 * k + 10} 0" for k in range(n))
    return path_from_svg(d, scale=0.0001, offset=(1.8, 0.0))


CASES = {
    "ellipse-like expression (regular)": lambda: ExpressionPath("2.2+0.4*cos(u)", "0.4*sin(u)", (0, 2 * math.pi)),
    "astroid (4 cusps)": lambda: ExpressionPath("2.2+0.4*cos(u)**3", "0.4*sin(u)**3", (0, 2 * math.pi)),
    "heart (2 cusps)": lambda: ExpressionPath(
        "2.2+0.03*16*sin(u)**3", "0.03*(13*cos(u)-5*cos(2*u)-2*cos(3*u)-cos(4*u))", (0, 2 * math.pi)),
    "SVG 2000 cubics (regular)": lambda: drawing(2000, False),
    "SVG 2000 cubics (retracted handles)": lambda: drawing(2000, True),
}


def cpu(f):
    t0 = time.process_time()
    out = f()
    return time.process_time() - t0, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'path':40s} {'stationary':>10s} {'build ms':>9s} {'frame 1e4 ms':>12s}")
    for name, make in CASES.items():
        path = make()
        builds, frames = [], []
        for _ in range(args.repeat):
            dt, table = cpu(lambda: ArcLengthTable(path))
            builds.append(dt)
            s = np.linspace(0.0, table.total, 10_000)
            frames.append(cpu(lambda: table.frame_at_s(s))[0])
        print(f"{name:40s} {table.stationary_u.size:10d} {1e3 * np.median(builds):9.1f} "
              f"{1e3 * np.median(frames):12.1f}")
    arm = thesis_arm()
    handle = path_from_svg("M 0 0 L 50 0 C 50 0 100 0 150 -40", scale=0.008, offset=(1.8, -0.3))
    runs = [cpu(lambda: time_optimal(arm, handle, torque_max=20.0)) for _ in range(args.repeat)]
    r = runs[-1][1]
    print(f"time_optimal, line + retracted cubic: {1e3 * np.median([t for t, _ in runs]):.0f} ms CPU, "
          f"lap {r.lap_time:.6g} s, {r.solves} solve(s), peak ratio {r.peak_ratio:.6f}")


if __name__ == "__main__":
    main()
