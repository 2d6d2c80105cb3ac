"""Tuning defaults of the optimised redundancy (grids, starts, solver choices).

The numbers every other module of :mod:`robopt.redundancy` takes its defaults
from.  Angle offsets are in radians (absolute link angles); park points in path
units (ft or m); sample counts are dimensionless.
"""

from __future__ import annotations

import numpy as np


#: Default number of Fourier harmonics (closed path) / polynomial degree (open path).
DEFAULT_TERMS = 6
#: Samples of the optimisation's epigraph constraints.
DEFAULT_SAMPLES = 241
#: Samples of the final check of V*.
CHECK_SAMPLES = 8001
#: Smallest |sin| of the solved pair's relative angle allowed during the optimisation.
MIN_SIN = 1e-3
#: IPOPT Hessian: "limited-memory" (L-BFGS) is faster here than the exact one.
HESSIAN = "limited-memory"
#: Constant starts: offsets (rad) from the arm's initial held angles.
OFFSETS = (0.0, 0.5, -0.5, 1.0, -1.0, np.pi)
#: Crank starts: park points at these fractions of the path's centroid (toward the base).
PARKS = (0.95, 0.9)
#: method="free": nodes of the all-angle transcription, knots of the spline held angle.
FREE_NODES = 200
KNOTS = 200
#: method="free": coefficient starts solved by IPOPT before the all-angle stage, per
#: (turns, elbow) — those with the lowest peak ratio at the start (the all-angle stage
#: re-optimises every angle but keeps its start's turns and branch).
FREE_STARTS = 1
#: Scaled epigraph solves (coefficient stage of "ipopt"/"free", the fast polishes): the
#: ratios are divided by the start's peak ratio and the epigraph variable starts at this
#: (just above the peak: measured 86 -> 26 IPOPT iterations per coefficient start).
POLISH_Z0 = 1.05
#: A polish from a smooth start that ends more than this fraction below the all-angle
#: nodes' V* is followed by the unscaled polish from the fit to the nodes (the best kept).
NODE_GAP = 0.01
#: method="free": every coefficient start is first probed with this many IPOPT iterations
#: (scaled: the optima are reached in 26-29), then the FREE_CONTINUE best by their true peak
#: ratio are solved on to convergence from there.  5 and 10 rank the starts alike on the
#: 11 cases of bench/bench_freetime.py --suite (the same V* to 1e-6; 5 is 0.3 s faster cold).
FREE_PROBE_ITER = 5
FREE_CONTINUE = 1
#: Iteration cap of a fast polish (they converge in 17-71 from a smooth start; a stalled one
#: is cut short and the whole-graph polish follows if the gap to the nodes stays open).
FAST_ITER = 150
#: lap="open": the fast polishes start from the fit to the nodes only if its exact V* is at
#: least this fraction of the nodes' (the no-turn lap's fit gives 0.37 of 4.17 ft/s).
FIT_RATIO = 0.5
#: lap="open": epigraph samples per coefficient of the first (coarse) polish.
OPEN_COARSE = 4
#: IPOPT options of the fast polishes (scaled, warm-started from a smooth start).
FAST_POLISH = {"tol": 1e-6, "acceptable_tol": 1e-5, "mu_strategy": "adaptive"}
#: lap="open": the tool angle as a clamped cubic B-spline of (coefficients, exact
#: epigraph samples per coefficient), by full_turn.  Measured: the no-turn lap stalls
#: at (70, 16); the full turn gives 11.75 with (100, 10), 11.837 with (70, 16); a fit
#: on ~200 coefficients to the 201 nodes is ill-conditioned (it oscillates).
OPEN_SPLINE = {True: (70, 14), False: (100, 4)}
#: lap="open": wall-time cap (s) of the whole-graph polish from the fit to the nodes once
#: another candidate has verified (from a poor fit it is erratic: measured 3 s to 4.1636 on
#: the thesis ellipse, 70-160 s to a rejected iterate with the centre moved 1e-7 ft).
OPEN_WHOLE_SECONDS = 10.0
#: lap="open": wall-time cap (s) of the all-angle node solve (the thesis ellipse's take
#: < 1 s; a crank start far from a good lap took 68 s to a 2-turn lap at 0.09 ft/s, after
#: which the fallbacks of the fit find 3.9-4.9). A capped solve counts as not converged.
OPEN_NODES_SECONDS = 10.0
#: lap="open" starts: crank park at this fraction of the centroid; no-turn park point.
OPEN_CRANK = 0.95
OPEN_PARK = (1.5, 0.0)
