"""Free-redundancy minimum time with a cached solver (issue #16 item 7): what is cached, and
that the faster refinement reaches the same optimum.

* Only the built solver is cached: a second identical call (solver from the cache, no
  build) repeats the first one's solves exactly — same iterations, same lap — so its
  timing is that of a fresh start, not of a warm start from the previous answer.
* The refinement (coarse-grid start, slowed to meet the torque rows, solved with the
  warm-start options: fixed barrier from 1e-6, MUMPS without permuting scaling) reaches
  the optimum that a direct solve on the full grid with the default options reaches from
  the same start (an independent route; both to IPOPT's tol 1e-10).
* Without gravity and loads at rest the problem is homogeneous in time (every torque goes
  as 1/tf²), so the optimum under bounds scaled by c is the unscaled optimum slowed by
  1/sqrt(c): the verified call's tightening uses that instead of a re-solve, checked here
  against IPOPT solving the problem with the bounds c·Tmax.
* distance_to_path against the nearest of 200,001 samples of the curve (a k-d tree).
"""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from robopt.dynamics import inverse_dynamics
from robopt.freetime import SOLVERS, distance_to_path, min_time_free
from robopt.model import thesis_arm
from robopt.paths import Circle, Ellipse, ExpressionPath, Line

ARM = thesis_arm()
ELLIPSE = Ellipse((2.65, 0.0), (0.85, 0.7))
NODES = 61  # > 41: a coarse multi-start grid, then the refinement
KW = dict(nodes=NODES, end="free", max_guesses=1, resimulate=False)


@pytest.fixture(scope="module")
def unverified():
    """Cold (solvers built) and cached calls, node torques bounded only (verify=False)."""
    SOLVERS.clear()
    cold = min_time_free(ARM, ELLIPSE, 20.0, verify=False, **KW)
    cached = min_time_free(ARM, ELLIPSE, 20.0, verify=False, **KW)
    return cold, cached


def test_the_cached_call_repeats_the_fresh_solves(unverified):
    cold, cached = unverified
    assert cold.converged and cached.converged
    assert cold.seconds_build > 0 and cached.seconds_build == 0
    assert len(cold.guesses) == len(cached.guesses) == 2  # the coarse start, its refinement
    assert [g["iterations"] for g in cached.guesses] == [g["iterations"] for g in cold.guesses]
    assert cached.lap_time == pytest.approx(cold.lap_time, rel=1e-13, abs=0)
    np.testing.assert_allclose(cached.theta, cold.theta, rtol=0, atol=1e-11)


def test_refinement_reaches_the_full_grid_optimum(unverified):
    cold, _ = unverified
    direct = min_time_free(ARM, ELLIPSE, 20.0, verify=False, coarse=None, **KW)
    assert direct.converged and len(direct.guesses) == 1  # no coarse stage
    assert cold.best_guess.startswith(direct.best_guess)  # the same start
    # both KKT points to tol 1e-10 (measured 1.1e-10 s apart on 61 and 81 nodes)
    assert cold.lap_time == pytest.approx(direct.lap_time, rel=1e-8)
    np.testing.assert_allclose(cold.theta, direct.theta, atol=1e-5)
    assert cold.peak_ratio_nodes <= 1 + 1e-8 and direct.peak_ratio_nodes <= 1 + 1e-8


def test_tightened_bounds_give_the_slowed_optimum(unverified):
    cold, _ = unverified
    r = min_time_free(ARM, ELLIPSE, 20.0, **KW)  # verified between the nodes
    assert r.converged and r.bounds_scale < 1.0  # on 61 nodes the cubic overshoots between
    # the torques of the returned motion, recomputed here, within the 0.5 % of the check
    m = r.motion
    assert np.abs(inverse_dynamics(ARM, m["theta"], m["omega"], m["alpha"])).max() <= 20.0 * 1.005
    # homogeneous in time (no gravity, no loads, at rest): lap(c Tmax) = lap(Tmax) / sqrt(c);
    # the tightening uses it instead of a new solve, so check it against IPOPT solving the
    # problem with the bounds c Tmax from scratch
    assert not any(ARM.gravity) and not any(ARM.load_force) and not ARM.load_torque
    assert r.lap_time == pytest.approx(cold.lap_time / math.sqrt(r.bounds_scale), rel=1e-12)
    tight = min_time_free(ARM, ELLIPSE, 20.0 * r.bounds_scale, verify=False, **KW)
    assert tight.converged
    assert r.lap_time == pytest.approx(tight.lap_time, rel=1e-8)
    np.testing.assert_allclose(r.theta, tight.theta, atol=1e-5)


EIGHT = ExpressionPath("2.4 + 0.5*cos(u)", "0.4*sin(2*u)", u_range=(0.0, 2 * np.pi))


@pytest.mark.parametrize("path", [ELLIPSE, Circle((2.2, -0.5), 0.5), Line((3.0, 0.5), (1.5, 0.2)),
                                  EIGHT], ids=["ellipse", "circle", "line", "figure-eight"])
def test_distance_matches_brute_force(path):
    """300 points (two blocks of the nearest-sample search) within 0.2 of the curve, against
    the least distance to 200,001 samples (SciPy's k-d tree): that overestimates the true
    distance d by at most h²/(8 d) (1 + κ d) for a sample spacing h and curvature κ (the
    distance to a chord's nearest sample), so brute − computed ∈ [−1e-12, 2 h² / (8 d)]."""
    rng = np.random.default_rng(7)
    u = rng.random(300)
    d1 = path.derivative(u, 1)
    nrm = np.stack([d1[:, 1], -d1[:, 0]], axis=1) / np.hypot(*d1.T)[:, None]
    off = rng.uniform(-0.2, 0.2, 300)
    off = np.where(np.abs(off) < 1e-3, 1e-3, off)
    pts = path.point(u) + off[:, None] * nrm
    got = distance_to_path(path, pts)
    us = np.linspace(0.0, 1.0, 200001)
    ps = path.point(us)
    h = float(np.max(np.hypot(*np.diff(ps, axis=0).T)))
    brute = cKDTree(ps).query(pts)[0]  # the nearest sample, by an independent search
    assert np.all(brute - got >= -1e-12)
    assert np.all(brute - got <= 2 * h * h / (8 * got) + 1e-12)
