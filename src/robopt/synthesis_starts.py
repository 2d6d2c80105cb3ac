"""Starting designs for the synthesis that need no insight (issue #12).

* :func:`planned_guesses` — the Fourier form fitted (:mod:`robopt.fourier_fit`) to
  the exact motor torques of planned motions along the path
  (:func:`robopt.timeopt.ramped_motion` + :func:`robopt.planning.path_torques`):
  several redundancy resolutions (tool or first link held) and timings (ramps
  from and to rest over half or a quarter of the path), the cruise speed chosen
  so the exact torques peak at the motors' bound (or at the thesis guess's
  scale); the held angle is the initial one, or the nearest of a few offsets
  from it with which the planner can follow the whole path.  Paths drawn on the moving web are planned relative to the web.
* :func:`resolved_motions` — exact motions that start at rest in the arm's own
  initial configuration, with a held angle moved away from singular poses
  (``robopt.ik.held_pair_ik``, a grid over the turn, the least peak torque) and
  timed either to rest at each corner of the path (a polyline's tool must stop
  there) or by the path's own parameter (few harmonics in the torques).
* :func:`extend_design` / :func:`residual_frequency` — the warm start of order
  K + 1 from the solution of order K: the old terms kept, a new small term per
  motor whose frequency is seeded from the spectrum of the remaining point
  residuals (variable projection on a frequency grid, as in fourier_fit).

Units: the design's (ft, lb·ft, s; frequencies rad/s).
"""

from __future__ import annotations

import itertools

import numpy as np

from .errors import RobotError
from .fourier_fit import fit_fourier
from .torque import fourier_size

#: timings of the planned starts: ramp distance as a fraction of the path length
RAMPS = (0.5, 0.25)
REDUNDANCIES = ("tool", "first")


#: held-angle offsets (deg) from the initial configuration's, tried in turn when
#: holding the initial angle cannot follow the whole path
HOLD_OFFSETS_DEG = (0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180)


def _planned_torques(arm, path, speed, ramp, redundancy, samples, hold):
    from .planning import path_torques
    from .timeopt import ramped_motion
    # a start guess only: on a path with corners its torques miss their impulses
    m = ramped_motion(arm, path, speed, ramp=ramp, samples=samples, redundancy=redundancy, hold=hold,
                      corners="ignore")
    return m.t, path_torques(arm, m)


def planned_motion_torques(arm, path, length, *, ramp_fraction=0.5, redundancy="tool",
                           bound=20.0, samples=161):
    """(t (N,), T (N, n), speed V, held angle offset deg) of a planned motion whose
    exact torques peak near ``bound`` (scalar or (n,), torque unit): two
    evaluations, the speed scaled by sqrt(bound / peak) each time (torques scale
    as V² without gravity, web or load).  The held angle is the initial
    configuration's, or the nearest of ``HOLD_OFFSETS_DEG`` away that follows the path."""
    from .errors import InfeasibleError
    bound = np.broadcast_to(np.asarray(bound, dtype=float), (arm.n,))
    ramp = ramp_fraction * length
    base = arm.theta0[-1] if redundancy == "tool" else arm.theta0[0]
    V = 2.0 * length  # a lap of about a second; faster if a slow lap leaves the workspace (web)
    found = None
    for offset in HOLD_OFFSETS_DEG:
        hold = base + np.radians(offset)
        for k in range(3):
            try:
                found = _planned_torques(arm, path, V * 3.0 ** k, ramp, redundancy, samples, hold)
                V *= 3.0 ** k
                break
            except InfeasibleError:
                continue
        if found is not None:
            break
    if found is None:
        raise ValueError("no planned motion along the path")
    t, T = found
    for _ in range(3):
        ratio = float(np.max(np.abs(T) / bound))
        if not np.isfinite(ratio) or ratio <= 0:
            raise ValueError("no torque along the planned motion")
        try:  # on the web a slower lap may leave the workspace: keep the last that did not
            t, T = _planned_torques(arm, path, V / np.sqrt(ratio), ramp, redundancy, samples, hold)
        except InfeasibleError:
            break
        V = V / np.sqrt(ratio)
    return t, T, V, offset


def planned_motions(arm, path, length, torque_max=None, peak=20.0, ramps=RAMPS,
                    redundancies=REDUNDANCIES):
    """[(label, t, T), ...]: the exact planned motions of :func:`planned_guesses`
    (independent of the order K: computed once per synthesis and fitted per K);
    ``path`` a Path or its ArcLengthTable (built once here, not per motion)."""
    from .planning import path_table
    if arm.n < 3:
        return []
    path = path_table(path)
    bound = np.asarray(torque_max, dtype=float) if torque_max is not None else peak
    out = []
    for ramp in ramps:
        for red in redundancies:
            try:
                t, T, V, off = planned_motion_torques(arm, path, length, ramp_fraction=ramp,
                                                      redundancy=red, bound=bound)
            except (RobotError, ValueError, np.linalg.LinAlgError, FloatingPointError):
                continue
            held = f"{red} held" + (f" {off:+d} deg" if off else "")
            out.append((f"planned: {held}, ramps {ramp:g} of the path, V {V:.3g}, lap {t[-1]:.3g} s",
                        t, T))
    return out


def fitted_guesses(motions, terms):
    """Yield (label, x): the Fourier form of ``terms`` terms fitted to each motion
    [(label, t, T), ...] in turn (motions the fit cannot follow are skipped)."""
    for label, t, T in motions:
        try:
            x = fit_fourier(t, T, terms)
        except (RobotError, ValueError, np.linalg.LinAlgError, FloatingPointError):
            continue
        if np.all(np.isfinite(x)):
            yield label, x


def fit_error(t, T, terms) -> float:
    """Relative rms error of the ``terms``-term Fourier fit of torques T (N, n) at
    t (N,): ‖fit − T‖ / ‖T‖ (inf if the fit fails) — how much of the motion's
    torque the model of that order can carry."""
    from .torque import FourierTorque
    try:
        x = fit_fourier(t, T, terms)
        F = np.asarray(FourierTorque(tuple(x), T.shape[1])(t), dtype=float)
    except (RobotError, ValueError, np.linalg.LinAlgError, FloatingPointError):
        return float("inf")
    F = F if F.shape == T.shape else F.T
    e = float(np.sqrt(((F - T) ** 2).sum() / max((T ** 2).sum(), 1e-300)))
    return e if np.isfinite(e) else float("inf")


def planned_guesses(arm, path, length, terms=1, torque_max=None, peak=20.0,
                    ramps=RAMPS, redundancies=REDUNDANCIES):
    """Yield (label, x): Fourier fits of exact planned motions (see module doc).
    Resolutions or timings the planner cannot follow are skipped."""
    yield from fitted_guesses(planned_motions(arm, path, length, torque_max, peak, ramps,
                                              redundancies), terms)


def residual_frequency(t, residuals, span=None, grid=None) -> float:
    """The frequency (rad/s) of the sinusoid that best fits the point residuals
    (N, 2) at times t (N,): per grid frequency the linear fit a0 + a cos bt + c sin bt
    to both coordinates; the frequency leaving the least squared residual."""
    t = np.asarray(t, dtype=float)
    R = np.asarray(residuals, dtype=float)
    span = float(span if span is not None else (t[-1] - t[0]))
    if grid is None:
        grid = np.linspace(0.5, 6.0, 45) * 2 * np.pi / max(span, 1e-9)
    best = (np.inf, grid[0])
    for b in grid:
        A = np.column_stack([np.ones_like(t), np.cos(b * t), np.sin(b * t)])
        coef, *_ = np.linalg.lstsq(A, R, rcond=None)
        e = float(((A @ coef - R) ** 2).sum())
        if e < best[0]:
            best = (e, b)
    return float(best[1])


def extend_design(x, n, terms, frequencies, amplitude=0.02) -> np.ndarray:
    """The design of order terms + 1: each motor's (a0, (a, b, c)_k) kept and a new
    term (a, b, c) = (ε, b_new, ε) appended, ε = ``amplitude`` × the motor's largest
    existing amplitude (a small but non-zero term, so its frequency has a gradient)."""
    P = np.asarray(x, dtype=float).reshape(n, 1 + 3 * terms)
    f = np.broadcast_to(np.asarray(frequencies, dtype=float), (n,))
    out = np.empty((n, 1 + 3 * (terms + 1)))
    out[:, :P.shape[1]] = P
    for i in range(n):
        amp = np.abs(P[i, 1:]).reshape(terms, 3)[:, [0, 2]].max() if terms else 1.0
        eps = amplitude * max(amp, 1e-3)
        out[i, -3:] = (eps, f[i], eps)
    assert out.size == fourier_size(n, terms + 1)
    return out.ravel()


# --------------------------------------------------------------------------
# Resolved starts: held angles chosen away from singularity, stops at corners
# --------------------------------------------------------------------------

#: an interior breakpoint where the path's tangent turns by more than this is a
#: corner, where the planned starts bring the tool to rest (deg)
CORNER_DEG = 20.0
#: candidate held angles per held link for the resolved starts (a grid over the turn)
HOLD_GRID = 24
#: the held angle moves from its initial value to the chosen one over this fraction
#: of the path (a quintic smoothstep in s), then stays
BLEND_FRACTION = 0.3
#: samples of the candidate held angles' motions when they are scored (peak torque)
SCORE_SAMPLES = 121
#: samples of the planned motion per piece between corners (at least 201 in all)
PIECE_SAMPLES = 64


def path_corners(table, min_turn_deg: float = CORNER_DEG) -> np.ndarray:
    """(C,) arc lengths of the path's interior breakpoints where the tangent turns
    by more than ``min_turn_deg`` (:func:`robopt.planning.tangent_kinks`, the planners'
    corners, with this coarser threshold: a start rests only at a marked corner)."""
    from .planning import tangent_kinks
    return np.sort(tangent_kinks(table, tol=np.radians(min_turn_deg))[0])


#: a smooth path's bends (:func:`path_bends`): local maxima of |curvature| at least
#: BEND_PEAK times its median along the path, each BEND_TURN_DEG of turning or more after
#: the bend before it (the path's start the first), and half that before the end
BEND_PEAK = 2.0
BEND_TURN_DEG = 100.0
#: ... or, where none stands out, the maxima above the median on a path that turns at
#: least WAVY_TURNS full turns at its median |curvature| (median |k| x length / 2 pi; of
#: suites J, K and L only the pie-crust edge, 5.4; all others 1.95 or less)
WAVY_TURNS = 3.0


def local_maxima(x, height: float) -> np.ndarray:
    """Indices of the local maxima of a finite 1-D ``x`` that are at least ``height``: a
    sample (or the middle of a run of equal samples, rounded down) with a lower one on
    either side, the ends excluded — ``scipy.signal.find_peaks(x, height=height)[0]``
    (tested equal), without the 0.5 s its import adds to every run (docs/decisions.md)."""
    x = np.asarray(x, dtype=float)
    first = np.concatenate([[0], np.flatnonzero(np.diff(x)) + 1])  # runs of equal samples
    last = np.concatenate([first[1:], [x.size]]) - 1
    v = x[first]
    inner = np.arange(1, first.size - 1)
    peak = inner[(v[inner] > v[inner - 1]) & (v[inner] > v[inner + 1])]
    mid = (first[peak] + last[peak]) // 2
    return mid[x[mid] >= height]


def path_bends(table, min_turn_deg: float = BEND_TURN_DEG, samples: int = 4001) -> np.ndarray:
    """(B,) arc lengths of a smooth path's bends, where its strokes rest (the crests of a
    wave: the local maxima of |curvature| that stand out, :data:`BEND_PEAK`, with at least
    ``min_turn_deg`` of turning, integral of |curvature| ds, since the bend before it and
    half that left to the end), on ``samples`` equal arc lengths (the maxima by
    :func:`local_maxima`); empty on a circle
    (constant curvature: no maximum stands out) or a gentle curve; on a wave of equally
    tight crests and troughs (:data:`WAVY_TURNS`) the maxima above the median."""
    s = np.linspace(0.0, table.total, samples)
    k = np.abs(table.curvature_at_s(s))
    if not np.all(np.isfinite(k)):
        return np.empty(0)
    turn = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    cand = local_maxima(k, np.nextafter(BEND_PEAK * np.median(k), np.inf))
    need = np.radians(min_turn_deg)
    if not cand.size and np.median(k) * table.total >= WAVY_TURNS * 2 * np.pi:
        # a wave whose every crest and trough is as tight (a pie-crust edge of arcs: |k|
        # 21-31 /ft along 1.58 ft, median 21; one model K = 6 F 1.2e-3 in 24 s): no bend
        # stands out, its maxima above the median are the bends
        cand = local_maxima(k, np.median(k))
    out, last = [], 0.0
    for i in cand:
        if turn[i] - last >= need and turn[-1] - turn[i] >= 0.5 * need:
            out.append(s[i])
            last = turn[i]
    return np.array(out)


def stop_timing(total: float, corners, lap: float, samples: int = 201):
    """(t, s, ṡ, s̈): rest to rest on each piece between the corners (cycloidal law
    s = L (τ − sin 2πτ / 2π) per piece), the piece times ∝ sqrt(length) (equal
    peak path accelerations) summing to ``lap`` s."""
    knots = np.concatenate([[0.0], np.asarray(corners, dtype=float), [total]])
    L = np.diff(knots)
    T = lap * np.sqrt(L) / np.sqrt(L).sum()
    per = max(PIECE_SAMPLES, int(np.ceil(samples / L.size)))
    ts, ss, sds, sdds, t0 = [], [], [], [], 0.0
    for j in range(L.size):
        last = j == L.size - 1
        tau = np.linspace(0.0, 1.0, per, endpoint=last)
        w = 2 * np.pi
        ss.append(knots[j] + L[j] * (tau - np.sin(w * tau) / w))
        sds.append(L[j] / T[j] * (1 - np.cos(w * tau)))
        sdds.append(L[j] / T[j] ** 2 * w * np.sin(w * tau))
        ts.append(t0 + T[j] * tau)
        t0 += T[j]
    t, s, sd, sdd = (np.concatenate(v) for v in (ts, ss, sds, sdds))
    return t, np.clip(s, 0.0, total), sd, sdd


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x ** 3 * (10 - 15 * x + 6 * x * x), 30 * x * x * (1 - x) ** 2, 60 * x * (1 - x) * (1 - 2 * x)


def held_sets(n: int):
    """{name: held link indices (0-based)}: the planners' 'tool' and 'first'
    resolutions, and for three links the middle link held too; for two links none
    ({"two-link": ()}: the pair's closed form on the initial branch)."""
    if n == 2:  # no redundancy: the two links in closed form, nothing held
        return {"two-link": ()}
    out = {"tool": tuple(range(2, n)), "first": tuple(range(n - 2))}
    if n == 3:
        out["middle"] = (1,)
    return out


#: a path whose bearing from the base (the polar angle of its points about J1) sweeps
#: this much or more (deg) also gets resolutions whose held links turn with the bearing
#: (:func:`bearing_sweep`): round the base a held absolute angle cannot keep the pair in
#: reach, a held angle relative to the bearing keeps the pose (a circle about the base:
#: the whole arm turns rigidly)
BEARING_SWEEP_DEG = 180.0


def bearing_sweep(table, samples: int = 401) -> float:
    """The range (max - min, deg) of the unwrapped bearing of the path's points from the
    base, atan2(y, x) (the path's own frame; 0 where a point is on the base)."""
    p = table.point_at_s(np.linspace(0.0, table.total, samples))
    b = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    return float(np.degrees(b.max() - b.min()))


def _bearing_of(p, p1, p2):
    """(b - b(0), b', b'') (N,) of the bearing b = atan2(y, x) of points p (N, 2) with
    derivatives p1, p2 in any one variable: b' = (x y' - y x') / r²."""
    x, y = p[:, 0], p[:, 1]
    r2 = np.maximum(x * x + y * y, 1e-300)
    c1 = x * p1[:, 1] - y * p1[:, 0]
    b1 = c1 / r2
    b2 = (x * p2[:, 1] - y * p2[:, 0]) / r2 - 2.0 * c1 * (x * p1[:, 0] + y * p1[:, 1]) / r2 ** 2
    b = np.unwrap(np.arctan2(y, x))
    return b - b[0], b1, b2


def resolved_rates(arm, table, s, held_index, h_end, blend=BLEND_FRACTION, follow=False, frames=None):
    """Exact θ, θ'(s), θ''(s) (N, n) along the path with the held links moving from
    their initial angles (the arm's θ0) to ``h_end`` over the first ``blend`` of the
    path (quintic smoothstep) — with ``follow``, plus the turn of the point's bearing
    from the base since the start (:func:`_bearing_of`, in s) — the pair on the initial
    configuration's branch; and the least |sin| of the pair (0 where a sample is out
    of reach); ``frames``: the path's (p, p', p'') at s if already known."""
    from .planning import path_frames
    hidx, h, h1, h2 = _held_blend(arm, held_index, h_end, s, blend * table.total)
    p, p1, p2 = path_frames(table, s) if frames is None else frames
    if follow:
        h, h1, h2 = _plus_bearing((h, h1, h2), _bearing_of(p, p1, p2))
    r, worst = _from_initial_branch(arm, p, hidx, h, (p1, p2), (h1, h2))
    return r.theta, r.rates[0], r.rates[1], worst


def _plus_bearing(held, bearing):
    """The held angles and their two derivatives, each (N, H), plus the bearing's turn and
    its derivatives in the same variable, each (N,) (:func:`_bearing_of`)."""
    return tuple(a + b[:, None] for a, b in zip(held, bearing))


def _held_blend(arm, held_index, h_end, s, length):
    """(indices, h, h'(s), h''(s)): the held angles from the arm's θ0 to ``h_end`` by a
    quintic smoothstep over the first ``length`` of arc length."""
    hidx = list(held_index)
    h0 = np.asarray(arm.theta0, dtype=float)[hidx]
    dh = np.asarray(h_end, dtype=float) - h0
    sb = max(length, 1e-12)
    g, g1, g2 = _smoothstep(np.asarray(s) / sb)
    return hidx, h0[None, :] + np.outer(g, dh), np.outer(g1 / sb, dh), np.outer(g2 / sb ** 2, dh)


def _initial_branches(arm, firsts, hidx, held_firsts):
    """(elbow (G,), distance (G,)): for each of G motions, from its first target
    ``firsts`` (G, 2) and held angles ``held_firsts`` (G, H) alone (the kernel is sample by
    sample: its angles there are the whole motion's), the elbow branch nearest the arm's
    initial configuration (+1 unless -1 is strictly nearer) and the largest angle (rad)
    between them — more than 1e-6: no branch starts there."""
    from .ik import pair_angles
    theta0 = np.asarray(arm.theta0)
    G = len(firsts)
    d = {e: np.abs(np.angle(np.exp(1j * (pair_angles(arm, firsts, hidx, held_firsts, elbow=e,
                                                      blocks=G)[0] - theta0)))).max(axis=1)
         for e in (1, -1)}
    elbow = np.where(d[-1] < d[1], -1, 1)
    return elbow, np.where(elbow == -1, d[-1], d[1])


def _least_sin(r, blk=slice(None)):
    """The least |sin| of the pair over the samples ``blk`` of a
    :class:`robopt.ik.PairIK` ``r`` (0 where a sample is out of reach)."""
    return 0.0 if np.any(r.reach[blk] <= 0) else float(r.sin_pair[blk].min())


def _from_initial_branch(arm, target, hidx, h, target_rates, held_rates):
    """The kernel :func:`robopt.ik.held_pair_ik` on the elbow branch that starts at the
    arm's initial configuration (ValueError if neither does, :func:`_initial_branches`),
    and the least |sin| of the pair (:func:`_least_sin`)."""
    from .ik import held_pair_ik
    h = np.broadcast_to(np.asarray(h, dtype=float), (np.shape(target)[0], len(hidx)))
    elbow, d = _initial_branches(arm, np.asarray(target)[:1], hidx, h[:1])
    if d[0] > 1e-6:
        raise ValueError("the resolution does not start at the arm's initial configuration")
    r = held_pair_ik(arm, target, hidx, h, elbow=int(elbow[0]), target_rates=target_rates,
                     held_rates=held_rates)
    return r, _least_sin(r)


def _rates_in_time(d1, d2, sd, sdd):
    """(θ̇, θ̈) (N, n) from θ'(s), θ''(s) (N, n) and the timing's ṡ, s̈ (N,)."""
    return d1 * sd[:, None], d2 * sd[:, None] ** 2 + d1 * sdd[:, None]


def natural_timing(path, table, lap: float, ramp_fraction: float = 0.25, samples: int = 241):
    """(t, s, ṡ, s̈): the path's own parameter u at a constant rate after a ramp from
    rest over ``ramp_fraction`` of the lap (the rate blended by a quintic
    smoothstep), u = 1 at ``lap`` s.  An ellipse, a Lissajous figure or an
    epicycle traced so is a sum of a few sinusoids in time: its exact torques
    have few harmonics, so the Fourier form fits them far better than a constant
    path speed's (whose torques peak with the curvature)."""
    tr = ramp_fraction * lap
    w = 1.0 / (lap - tr / 2)
    t = np.linspace(0.0, lap, samples)
    x = np.clip(t / max(tr, 1e-12), 0.0, 1.0)
    g, g1, _ = _smoothstep(x)
    u = np.where(t < tr, w * tr * (2.5 * x ** 4 - 3 * x ** 5 + x ** 6), w * tr / 2 + w * (t - tr))
    u = np.clip(u, 0.0, 1.0)
    ud, udd = w * g, np.where(t < tr, w * g1 / max(tr, 1e-12), 0.0)
    d1, d2 = path.derivative(u, 1), path.derivative(u, 2)
    sp = np.hypot(d1[:, 0], d1[:, 1])
    sd = sp * ud
    # d|p'|/du = p'.p''/|p'|; at a stationary sample (|p'| = 0) its one-sided limits are
    # -|p''| and +|p''|, and their mean 0 is taken (a start guess, not a reported figure)
    dsp = np.divide((d1 * d2).sum(axis=1), sp, out=np.zeros_like(sp), where=sp > 0)
    sdd = dsp * ud ** 2 + sp * udd
    return t, np.clip(table.s_of_u(u), 0.0, table.total), sd, sdd


def timing_law(kind, path, table, corners, lap, samples=201):
    """(t, s, ṡ, s̈) of a timing ``kind``: "stops" (:func:`stop_timing`) or
    "natural" (:func:`natural_timing`)."""
    if kind == "natural":
        return natural_timing(path, table, lap, samples=samples)
    return stop_timing(table.total, corners, lap, samples)


def resolved_torques(arm, path, table, corners, lap, held_index, h_end, kind="stops", samples=201,
                     web_speed=0.0, follow=False, timing=None):
    """(t, T (N, n), least |sin| of the pair): exact torques of the timing ``kind``
    (:func:`timing_law`) with the held angles of :func:`resolved_rates`.  With a
    ``web_speed`` v0 the path is drawn on the web: the tool's target is
    p(s(t)) + (0, v0 t), solved in time (``robopt.ik.held_pair_ik`` with rates in t),
    so that at a corner the tool rests on the moving fabric.  ``timing``: this timing's
    (t, s, ṡ, s̈) and the path's (p, p', p'') at s, if already known (:func:`shared_timing`:
    the same for every held angle tried)."""
    from .dynamics import inverse_dynamics
    if timing is None:
        t, s, sd, sdd = timing_law(kind, path, table, corners, lap, samples)
        frames = None
    else:
        (t, s, sd, sdd), frames = timing
    if not web_speed:
        th, d1, d2, worst = resolved_rates(arm, table, s, held_index, h_end, follow=follow,
                                           frames=frames)
        om, al = _rates_in_time(d1, d2, sd, sdd)
        return t, inverse_dynamics(arm, th, om, al), worst
    from .planning import path_frames
    hidx, h, h1, h2 = _held_blend(arm, held_index, h_end, s, BLEND_FRACTION * table.total)
    hd = h1 * sd[:, None]
    hdd = h2 * sd[:, None] ** 2 + h1 * sdd[:, None]
    p, p1, p2 = path_frames(table, s)
    q = p + np.outer(t, (0.0, web_speed))
    qd = p1 * sd[:, None] + np.array([0.0, web_speed])
    qdd = p2 * sd[:, None] ** 2 + p1 * sdd[:, None]
    if follow:  # the bearing of the moving target, in time
        h, hd, hdd = _plus_bearing((h, hd, hdd), _bearing_of(q, qd, qdd))
    r, worst = _from_initial_branch(arm, q, hidx, h, (qd, qdd), (hd, hdd))
    return t, inverse_dynamics(arm, r.theta, r.rates[0], r.rates[1]), worst


def shared_timing(kind, path, table, corners, lap, samples):
    """(timing, frames) for :func:`resolved_torques`'s ``timing``: the timing law
    (:func:`timing_law`) and the path's (p, p', p'') at its arc lengths (computed once
    for all the held angles a resolution tries: the same numbers each time)."""
    from .planning import path_frames
    law = timing_law(kind, path, table, corners, lap, samples)
    return law, path_frames(table, law[1])


def scored_ends(arm, table, scoring, held_index, ends, follow=False):
    """[(T (N, n), least |sin| of the pair) or None, ...]: :func:`resolved_torques` on the
    path at rest (no web) with ``timing=scoring`` (:func:`shared_timing`) for each held end
    angle in ``ends`` — the same numbers, the ends' samples in one inverse-kinematics and
    dynamics pass (each end's motion unwrapped on its own, its branch from its first
    sample); None where one by one it raises (no branch starts at the arm's initial
    configuration).  A pass that raises is redone one end at a time."""
    from .dynamics import inverse_dynamics
    from .errors import RobotError
    from .ik import held_pair_ik
    (_, s, sd, sdd), (p, p1, p2) = scoring
    N, G = s.size, len(ends)
    if not G:
        return []
    blends = [_held_blend(arm, held_index, h, s, BLEND_FRACTION * table.total) for h in ends]
    hidx = blends[0][0]
    if follow:
        bearing = _bearing_of(p, p1, p2)
        blends = [(hidx,) + _plus_bearing(b[1:], bearing) for b in blends]

    def one(k):
        try:
            return resolved_torques(arm, None, table, None, 1.0, held_index, ends[k], samples=N,
                                    follow=follow, timing=scoring)[1:]
        except (RobotError, ValueError, FloatingPointError):
            return None
    H = np.stack([b[1] for b in blends])            # (G, N, held)
    try:  # the branch of each end from its first sample (as _from_initial_branch)
        elbow, dist = _initial_branches(arm, np.repeat(p[:1], G, axis=0), hidx, H[:, 0])
    except (RobotError, ValueError, FloatingPointError):
        return [one(k) for k in range(G)]
    out = [None] * G
    for e in (1, -1):
        ks = [k for k in range(G) if elbow[k] == e and not dist[k] > 1e-6]
        if not ks:
            continue
        B = len(ks)
        try:
            r = held_pair_ik(arm, np.tile(p, (B, 1)), hidx, np.concatenate([H[k] for k in ks]),
                             elbow=e, target_rates=(np.tile(p1, (B, 1)), np.tile(p2, (B, 1))),
                             held_rates=(np.concatenate([blends[k][2] for k in ks]),
                                         np.concatenate([blends[k][3] for k in ks])), blocks=B)
            T = inverse_dynamics(arm, r.theta, *_rates_in_time(*r.rates, np.tile(sd, B), np.tile(sdd, B)))
        except (RobotError, ValueError, FloatingPointError):
            for k in ks:
                out[k] = one(k)
            continue
        for i, k in enumerate(ks):
            blk = slice(i * N, (i + 1) * N)
            out[k] = (T[blk], _least_sin(r, blk))
    return out


def resolved_motions(arm, path, table, torque_max=None, peak=20.0, grid=HOLD_GRID,
                     min_sin=0.05, per_set=2, kind="stops", web_speed=0.0):
    """[(label, t, T), ...]: exact motions that start at rest in the arm's initial
    configuration, timed by ``kind`` (:func:`timing_law`): "stops" rests at each
    corner of the path (:func:`path_corners`; one rest-to-rest lap when there is
    none), "natural" follows the path's own parameter (none for a path with
    corners, where the tool must stop); each resolution's held angle moved to
    the value on a ``grid`` over the turn whose exact torques peak least (away
    from singular poses: the pair's |sin| ≥ ``min_sin``), the initial value kept
    as a candidate; the ``per_set`` best per resolution, the least peak first
    across resolutions.  The lap makes the exact torques peak at the motors'
    bound (or ``peak``): torques ∝ 1 / lap² without gravity, load or web, so one
    evaluation at 1 s fixes it; otherwise (``web_speed`` v0: the path on the
    fabric, :func:`resolved_torques`) three more rescalings, keeping the last
    lap that stays in reach (a slow lap carries the path out of the workspace)."""
    from .errors import RobotError
    if arm.n < 2:
        return []
    corners = path_corners(table)
    if kind == "natural" and corners.size:
        return []
    bound = np.broadcast_to(np.asarray(torque_max if torque_max is not None else peak, dtype=float),
                            (arm.n,))
    exact = not (web_speed or any(arm.gravity) or any(arm.load_force) or arm.load_torque)
    unloaded = arm if exact else arm.with_(gravity=(0.0, 0.0), load_force=(0.0, 0.0), load_torque=0.0)

    def ratio_of(T):
        r = float(np.max(np.abs(T) / bound))
        return r if np.isfinite(r) and r > 0 else None
    # round the base, the held links may also turn with the point's bearing
    follows = (False, True) if arm.n > 2 and bearing_sweep(table) >= BEARING_SWEEP_DEG else (False,)
    cands = []
    try:
        scoring = shared_timing(kind, path, table, corners, 1.0, SCORE_SAMPLES)
    except (RobotError, ValueError, FloatingPointError):
        return []
    for (name, hidx), follow in itertools.product(held_sets(arm.n).items(), follows):
        h0 = np.asarray(arm.theta0, dtype=float)[list(hidx)]
        ends = [h0] + ([h0 + a for a in np.linspace(0, 2 * np.pi, grid, endpoint=False)[1:]]
                       if hidx else [])  # two links: nothing to hold, one motion
        scored = []
        # scored on the fabric at rest: the inertial torques at a 1 s lap
        for k, (h, res) in enumerate(zip(ends, scored_ends(unloaded, table, scoring, hidx, ends, follow))):
            if res is None:
                continue
            T, worst = res
            ratio = ratio_of(T)
            if worst >= min_sin and ratio is not None:
                scored.append((ratio, k, h))
        scored.sort(key=lambda c: c[0])
        cands += [(ratio, name, hidx, k, h, follow) for ratio, k, h in scored[:per_set]]
    cands.sort(key=lambda c: c[0])
    out = []
    for ratio, name, hidx, k, h, follow in cands:
        lap, found = float(np.sqrt(ratio)), None
        for _ in range(1 if exact else 4):
            try:
                t, T, worst = resolved_torques(arm, path, table, corners, lap, hidx, h, kind,
                                               web_speed=web_speed, follow=follow)
            except (RobotError, ValueError, FloatingPointError):
                break
            r = ratio_of(T)
            if worst < min_sin or r is None:
                break
            found = (lap, t, T)
            lap = lap * float(np.sqrt(r))
        if found is None:
            continue
        lap, t, T = found
        turn = np.degrees(h - np.asarray(arm.theta0, dtype=float)[list(hidx)])
        held = ("two links in closed form" if not hidx else
                f"{name} held" + (f" to {turn[0]:+.0f} deg" if k else "") + ("" if len(hidx) == 1 else " ...")
                + (" turning with the bearing from the base" if follow else ""))
        timing = ("natural timing" if kind == "natural" else
                  f"rests at {corners.size} corner(s)" if corners.size else "rest to rest")
        out.append((f"resolved: {held}, {timing}, lap {lap:.3g} s", t, T))
    return out


#: how the labels of the smooth stand-in motions begin
STAND_IN_LABEL = "resolved (smooth stand-in through the points):"


def stand_in_motions(arm, path, points, torque_max=None, peak=20.0, web_speed=0.0):
    """[(label, t, T), ...]: the :func:`resolved_motions` on the path's own timing
    ("natural") along a smooth stand-in of the path — the periodic (closed path) or
    not-a-knot cubic spline through the equal-arc points ``points`` (m + 1, 2) the
    structural error scores.  Only those points are matched, so a curve that cuts
    the corners between them is a fair target; its motion does not have to stop."""
    from .errors import RobotError
    from .paths import ArcLengthTable, SplinePath
    pts = np.asarray(points, dtype=float)
    closed = bool(np.hypot(*(pts[0] - pts[-1])) <= 1e-9 * max(1.0, float(np.abs(pts).max())))
    try:
        stand = SplinePath(pts[:-1] if closed else pts, closed=closed, frame=path.frame)
        table = ArcLengthTable(stand)
        out = resolved_motions(arm, stand, table, torque_max, peak, kind="natural", web_speed=web_speed)
    except (RobotError, ValueError, FloatingPointError):
        return []
    return [(label.replace("resolved:", STAND_IN_LABEL, 1), t, T)
            for label, t, T in out]


def resolved_guesses(arm, path, table, terms=1, torque_max=None, peak=20.0, kind="stops", **kw):
    # kw: grid, min_sin, per_set, web_speed (see resolved_motions)
    """Yield (label, x): Fourier fits of :func:`resolved_motions` at ``terms`` terms."""
    yield from fitted_guesses(resolved_motions(arm, path, table, torque_max, peak, kind=kind, **kw),
                              terms)
