"""Held angles that keep a path in reach (3-link arms: one held absolute angle).

The planners resolve a 3-link arm's redundancy by holding one absolute link angle h
(the tool's, ``redundancy="tool"``, or the first link's, ``"first"``) and solving the
other two links in closed form.  Whether a point p can be reached for a given h is
the two-link condition on the distance d from the pair's base to its target:
``cos φ = (d² − a² − b²) / (2 a b)`` must lie in [−1, 1], φ the pair's relative
angle; its margin is ``sin² φ = 1 − cos² φ`` (negative: out of reach, near 0:
stretched or folded).  This module scores a grid of held angles at every sample of a
path at once and picks

* :func:`constant_hold` — the one constant h that keeps the whole path in reach with
  the largest least margin (None if there is none);
* :func:`reaching_hold` — which of the two a start needs (none if the initial angle
  reaches every point);
* :func:`varying_hold` — a held angle varying along the path, h(s_k), in reach at
  every sample with a margin, least varying: a shortest path through the feasible
  (sample, angle) grid by dynamic programming (cost Σ (Δh / half a grid cell)² per
  step plus ``penalty`` / margin per sample: with penalty 1 the path keeps to the middle
  of the feasible band, so a smooth fit of it stays in reach — measured on a 6 ft line
  over the base, least margin 0.73 against 0.07 with penalty 1e-3), the angle wrapping
  round the turn.

Used for start guesses and for advice when the design's initial angle cannot follow
a path.  Units: the design's length unit; angles ABSOLUTE, radians.
"""

from __future__ import annotations

import numpy as np


def pair_margin(arm, points, h, redundancy: str = "tool") -> np.ndarray:
    """sin² of the solved pair's relative angle at ``points`` (N, 2) for each held angle
    ``h`` (G,), shape (N, G); negative where the point is out of reach. 3-link arms."""
    if arm.n != 3:
        raise ValueError("pair_margin: a 3-link arm")
    L = np.asarray(arm.lengths, dtype=float)
    h = np.atleast_1d(np.asarray(h, dtype=float))
    u = np.stack([np.cos(h), np.sin(h)], axis=-1)[None, :, :]          # (1, G, 2)
    p = np.asarray(points, dtype=float)[:, None, :]                    # (N, 1, 2)
    if redundancy == "tool":   # links 1, 2 from the base to p − L3 u(h)
        a, b, rel = L[0], L[1], p - L[2] * u
    elif redundancy == "first":  # links 2, 3 from L1 u(h) to p
        a, b, rel = L[1], L[2], p - L[0] * u
    else:
        raise ValueError(f"redundancy {redundancy!r}: 'tool' or 'first'")
    c = ((rel ** 2).sum(axis=-1) - a * a - b * b) / (2 * a * b)
    return 1.0 - c * c


def constant_hold(arm, points, redundancy: str = "tool", min_sin: float = 0.05,
                  grid: int = 360, scored: int = 201):
    """The constant held angle (rad, in [0, 2π)) on a ``grid`` over the turn that keeps
    every point in reach with the largest least margin, if that margin is at least
    ``min_sin``²; else None.  The grid is scored on at most ``scored`` of the points
    (evenly spaced) and the best few angles are then checked on all of them, so a
    planner's fine grid costs no more than a coarse one."""
    pts = np.asarray(points, dtype=float)
    h = np.linspace(0.0, 2 * np.pi, int(grid), endpoint=False)
    sub = pts[np.unique(np.linspace(0, len(pts) - 1, min(len(pts), int(scored))).astype(int))]
    worst = pair_margin(arm, sub, h, redundancy).min(axis=0)
    for k in np.argsort(worst)[::-1][:8]:
        if worst[k] < min_sin ** 2:
            break
        if pair_margin(arm, pts, h[k:k + 1], redundancy).min() >= min_sin ** 2:
            return float(h[k])
    return None


def varying_hold(arm, points, redundancy: str = "tool", min_sin: float = 0.05,
                 grid: int = 144, max_step: int = 6, penalty: float = 1.0):
    """A held angle per point, h (N,) rad (continuous, unwrapped), keeping every point
    in reach with |sin φ| ≥ ``min_sin``, least varying (see the module doc); None if no
    path through the feasible grid exists with steps of at most ``max_step`` grid
    cells (2π ``max_step`` / ``grid`` rad) between neighbouring points."""
    pts = np.asarray(points, dtype=float)
    N = pts.shape[0]
    hg = np.linspace(0.0, 2 * np.pi, int(grid), endpoint=False)
    m = pair_margin(arm, pts, hg, redundancy)                          # (N, G)
    ok = m >= min_sin ** 2
    if not np.all(ok.any(axis=1)):
        return None
    node = np.where(ok, penalty / np.maximum(m, 1e-12), np.inf)
    steps = np.arange(-int(max_step), int(max_step) + 1)
    cost = node[0].copy()
    back = np.zeros((N, hg.size), dtype=np.int64)
    for k in range(1, N):
        # candidate predecessors j - d for every step d (cyclic over the turn)
        cand = np.stack([np.roll(cost, d) + (d / 2.0) ** 2 for d in steps])   # (D, G)
        best = np.argmin(cand, axis=0)
        cost = cand[best, np.arange(hg.size)] + node[k]
        back[k] = steps[best]
        if not np.isfinite(cost).any():
            return None
    j = int(np.argmin(cost))
    if not np.isfinite(cost[j]):
        return None
    idx = np.empty(N, dtype=np.int64)
    idx[-1] = j
    for k in range(N - 1, 0, -1):
        idx[k - 1] = (idx[k] - back[k][idx[k]]) % hg.size
    return np.unwrap(hg[idx])


def reaching_hold(arm, points, h0: float, redundancy: str = "tool"):
    """What a start needs when the initial held angle ``h0`` (rad) may leave the reach:
    None if ``h0`` keeps every point in reach; else ("constant", h) with
    :func:`constant_hold`'s angle, or ("varying", h (N,)) with :func:`varying_hold`'s
    (continuous, on the branch of 2π nearest ``h0``), or ("none", None)."""
    pts = np.asarray(points, dtype=float)
    if pair_margin(arm, pts, [h0], redundancy).min() > 0:
        return None
    h = constant_hold(arm, pts, redundancy)
    if h is not None:
        return "constant", h
    hv = varying_hold(arm, pts, redundancy)
    if hv is None:
        return "none", None
    return "varying", hv - 2 * np.pi * np.round((hv[0] - h0) / (2 * np.pi))

