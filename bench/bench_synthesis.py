"""Synthesis benchmark (issue: synthesis §5).

The thesis ellipse (fig. 19 arm, 20 segments) from the thesis's guess 8x10., 4x5.
(1984: 711 CPU s; target <= 1 s wall).  Reports where the time goes — the
compiled simulation, the rest of the error evaluation (Python/NumPy), the
optimiser — and how it scales with segments and Fourier terms.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from robopt.model import thesis_arm
from robopt.paths import Ellipse
from robopt import synthesis as S


def run_once(segments=20, terms=1):
    arm = thesis_arm()
    path = Ellipse(center=(2.65, 0.0), axes=(0.85, 0.7))
    guess = S.thesis_guess(3, terms) if terms == 1 else None
    t0 = time.perf_counter()
    r = S.synthesize(arm, path, segments=segments, terms=terms, guess=guess, starts=1 if guess is None else 0)
    return time.perf_counter() - t0, r


def timed_run():
    """One run with the compiled integration and the residual timed inside it."""
    acc = {"generate": 0.0, "residuals": 0.0}
    gen, resid = S.SynthesisProblem.generate, S.SynthesisProblem.residuals

    def g(self, x):
        t0 = time.perf_counter()
        out = gen(self, x)
        acc["generate"] += time.perf_counter() - t0
        return out

    def r(self, x):
        t0 = time.perf_counter()
        out = resid(self, x)
        acc["residuals"] += time.perf_counter() - t0
        return out

    S.SynthesisProblem.generate, S.SynthesisProblem.residuals = g, r
    try:
        dt, res = run_once()
    finally:
        S.SynthesisProblem.generate, S.SynthesisProblem.residuals = gen, resid
    return dt, res, acc


def main():
    run_once()  # warm-up: JIT compilation
    times, res = [], None
    for _ in range(7):
        dt, res = run_once()
        times.append(dt)
    med = statistics.median(times)
    print(f"thesis ellipse, 20 segments, thesis guess: median {med:.3f} s wall "
          f"(min {min(times):.3f}, max {max(times):.3f}), F = {res.structural_error:.3g} "
          f"(thesis 0.000771), {res.nfev} evaluations; 1984: 711 CPU s -> {711 / med:.0f}x")
    dt, res, acc = timed_run()
    sim, rest = acc["generate"], acc["residuals"] - acc["generate"]
    print(f"  where the time goes (one run, {dt:.3f} s): compiled simulation {sim / dt:.0%} "
          f"({sim / res.nfev * 1e6:.0f} us a run), rest of the error evaluation {rest / dt:.0%}, "
          f"optimiser, start-up IK and path table {(dt - sim - rest) / dt:.0%}")
    for m in (10, 20, 40, 80):
        dt, r = run_once(segments=m)
        print(f"  segments {m:3d}: {dt:.3f} s, F = {r.structural_error:.3g}, {r.nfev} evaluations")
    for K in (1, 2):
        dt, r = run_once(terms=K)
        print(f"  terms {K}: {dt:.3f} s, F = {r.structural_error:.3g}, {r.nfev} evaluations")


if __name__ == "__main__":
    main()
