"""Synthesis in strokes: one Fourier model per stretch between corners (issue #12).

A single Fourier model per motor turns the arm smoothly; a path with more
sharp corners than its terms can follow (a 10-tooth zig-zag, a {7/3} star, a
square wave) stays out of its reach at any order the budget allows.  Here the
path is cut at its corners (:func:`robopt.synthesis_starts.path_corners`) and
each stroke between two corners is synthesised as a path of its own
(:class:`robopt.paths.PathPiece`):

- the motion continues from the state the stroke before ended in (the arm's
  angles and rates there, the path length carried on), so the whole motion is
  one continuous motion of the arm;
- each stroke adds the residual ``sqrt(END_SPEED_WEIGHT)`` × its speed at its
  end (relative to the web on the fabric) to its structural error, so it
  arrives at the corner nearly at rest and the next stroke can turn (the last
  one too: without it the optimiser flung the last stroke of a zig-zag through
  in 27 ms, arriving at 5 ft/s);
- each stroke's model has its own clock and its own order (K = 1 ..
  ``STROKE_MAX_TERMS``, automatic as for the whole path, warm-started from the
  order below and from the stroke before), its starts those of the whole
  path's synthesis (the exact motions' fits, resting at its ends);
- on the moving web a stroke begun at time t is drawn where the fabric has
  carried it by then (the piece moved by V t), so each stroke's problem is an
  ordinary one from its own t = 0; its starts are timed to keep pace with the
  fabric, which carries the path out of the arm's reach (``stroke_time_left``),
  and with the arm at rest on the moving web the strokes follow a launch
  (:mod:`robopt.synthesis_launch`).

Together the strokes' models are one :class:`robopt.torque.PiecewiseFourierTorque`
(``pieces``: duration, order and X of each).  Everything reported — the
generated points on the user's m segments, their times and speeds, the
structural error F — is re-simulated from that model through
:func:`robopt.simulate.simulate_to_lengths`, not taken from the strokes'
solves.  Units: the design's (ft, s in the thesis); angles absolute, rad.
"""

from __future__ import annotations

import dataclasses
import itertools
import time

import numpy as np

from .kinematics import end_effector
from .torque import FourierTorque, PiecewiseFourierTorque

#: a stroke is solved on at least this many equal-arc segments at K = 1, and on at least
#: STROKE_DENSITY per user segment it spans (more at higher orders:
#: :func:`robopt.synthesis.solve_segments`)
STROKE_SEGMENTS = 8
STROKE_DENSITY = 2
#: the strokes' automatic order goes up to this K
STROKE_MAX_TERMS = 3
#: s^2: the end-speed residual is 0.1 s x the speed at a corner (0.01 ft/s weighs as 1 mm)
END_SPEED_WEIGHT = 0.1
#: s of CPU: one start of one stroke is cut short after this; one stroke takes at most
#: max(STROKE_CAP_MIN, STROKE_CAP_SHARE x its share of the strokes' budget left)
STROKE_START_SECONDS = 1.0
STROKE_CAP_MIN = 2.5  # (1.5 s: the SVG tab's half-circle stroke, 2.1 s at K = 2, missed: F 1.2e-3)
#: ... on the web (2.5 s there: a web-corners suite's wall median 5.8 s -> 9.9 s, nothing gained)
STROKE_CAP_MIN_WEB = 1.5
STROKE_CAP_SHARE = 1.25
#: a stroke's start ends at its aim (robopt.synthesis.STOP_SHARE; measured: 0.25 of it
#: made the 10-tooth zig-zag's strokes 2-5 take 2-3.5 s each, and the budget ran out)
STROKE_STOP_SHARE = 1.0
#: a stroke's mean squared point error must be at most this share of the whole path's
#: allowed mean (the strokes' errors add up; the last points of one are the first of the next)
STROKE_SHARE = 0.5

#: when the budget ends, the strokes left are still solved within GRACE_SECONDS =
#: STROKES_GRACE x STROKE_GRACE_SECONDS more, each its share, at most STROKE_GRACE_SECONDS,
#: while the share is at least STROKE_GRACE_MIN (measured: a 5-tooth web zig-zag whose 10
#: strokes took 10.0 s ran out at the 9th, and the whole was lost to the single model's F
#: 0.35; session 7: a fine wave's 16 strokes, most 0.1-0.3 s from the stroke before's model,
#: ran out with 5 left in 1 run of 3 when only the last 2 were allowed)
STROKES_GRACE = 2
STROKE_GRACE_SECONDS = 1.5
GRACE_SECONDS = STROKES_GRACE * STROKE_GRACE_SECONDS
STROKE_GRACE_MIN = 0.2

#: s of CPU: the strokes' budget, per stroke (on the web: STROKE_SECONDS_WEB), at least and
#: at most
STROKE_SECONDS = 0.75
STROKE_SECONDS_WEB = 1.5
STROKE_SECONDS_MIN = 6.0
STROKE_SECONDS_MAX = 12.0


def stroke_budget(corners: int, web: bool = False) -> float:
    """CPU seconds for the strokes of a path with ``corners`` corners (measured: a
    straight stroke takes 0.1–0.5 s at K = 1, a half circle's up to 2 s at K = 2–3; on
    the web 1.5 s each: the 0.5 ft/s hexagon's six in 9.3 s)."""
    per = STROKE_SECONDS_WEB if web else STROKE_SECONDS
    return min(max(per * (corners + 1), STROKE_SECONDS_MIN), STROKE_SECONDS_MAX)


#: on the moving web a stroke is timed to keep pace with the fabric: its starts' laps at
#: most PACE_SHARE of the time left for it (the time until the first point still to draw
#: leaves the arm's reach, shared by length: stroke_time_left)
PACE_SHARE = 0.7


def web_exit_times(arm, points) -> np.ndarray:
    """(N,) the time (s from t = 0) at which each point drawn on the fabric (relative
    positions at t = 0, moving at ``arm.web_speed`` along y) leaves the arm's reach
    (|P| <= the sum of the link lengths); inf if it never does, 0 if it starts outside."""
    V = arm.web_speed
    R = float(arm.lengths.sum())
    x, y = points[:, 0], points[:, 1]
    h = np.sqrt(np.maximum(R * R - x * x, 0.0))
    with np.errstate(divide="ignore"):
        t = np.where(V > 0, (h - y) / V, (-h - y) / V) if V != 0 else np.full(x.shape, np.inf)
    return np.where(np.abs(x) >= R, 0.0, np.maximum(t, 0.0))


def stroke_time_left(exits, s_points, s0, t_glob, length) -> float:
    """The time a stroke of ``length`` begun at path length ``s0`` and time ``t_glob`` may
    take to keep pace: the tightest (exit time − t_glob) / (length to that point) over the
    points still to draw, times its length; inf if none leaves the reach."""
    ahead = s_points > s0 + 1e-12
    if not np.any(ahead) or not np.any(np.isfinite(exits[ahead])):
        return float("inf")
    pace = np.min((exits[ahead] - t_glob) / (s_points[ahead] - s0))
    return float(max(pace, 0.0) * length)


def stroke_knots(total: float, corners) -> np.ndarray:
    """(P + 1,) arc lengths 0, the corners', S: the strokes' ends."""
    c = np.asarray(corners, dtype=float)
    c = c[(c > 1e-9 * total) & (c < total * (1 - 1e-9))]
    return np.concatenate([[0.0], np.sort(c), [total]])


def _grace_share(deadline, now, left: int) -> float:
    """CPU seconds for each of ``left`` strokes still to solve past the budget's end
    ``deadline``, at ``now``: an equal share of what is left of GRACE_SECONDS."""
    return (deadline + GRACE_SECONDS - now) / left


def order_deadline(mine, K):
    """The order K's share of a stroke's budget ending at ``mine``: an equal share of
    what is left for each order still to try (K = 1 .. STROKE_MAX_TERMS; measured: on the
    web zig-zag after the launch, strokes whose K = 1 starts took the whole cap never
    tried K = 2)."""
    from .synthesis import budget_clock
    now = budget_clock()
    return now + max(0.0, mine - now) / (STROKE_MAX_TERMS - K + 1)


def _cheap_first(setup, K, seed, tmax):
    """A stroke's fresh starts at order K: the rest-to-rest fits first (two exact motions,
    :func:`robopt.synthesis.automatic_guesses`; on the web the planned motions), then the whole path's
    starts (:func:`robopt.synthesis.order_guesses`: the exact motions over a grid of held
    angles, ~0.5 s of CPU per stroke to compute — measured: with them first a path of 8
    strokes spent 4 s before its first solve)."""
    from .synthesis import automatic_guesses, order_guesses
    from .synthesis_starts import fitted_guesses
    seen = set()
    # on the web the planned motions (constant speed relative to the fabric, ramps from
    # and to rest on it: 0.04 s for four) instead of the absolute rest-to-rest fits
    first = (fitted_guesses(setup.exact_motions("planned", tmax), K) if setup.web else
             automatic_guesses(setup.arm, setup.table, K, tmax))
    for label, g in first:
        seen.add(label)
        yield label, g
    yield from order_guesses(setup, K, [], [], True, 1, seed, tmax, skip=seen)


def _end_state(problem, x):
    """(duration, θ (n,), ω (n,)) where the stroke's motion covers its length."""
    t, Y, _ = problem.generate(x)
    n = problem.arm.n
    return float(t[-1]), Y[-1, :n].copy(), Y[-1, n:2 * n].copy()


def resimulate(problem, model, t_max: float):
    """The generated times, points and speeds of ``model`` on ``problem``'s m + 1
    desired points (path length k S / m; relative to the web as the problem says:
    :meth:`robopt.synthesis.SynthesisProblem.points`), from
    :func:`robopt.simulate.simulate_to_lengths`: (t, points, speeds, reached)."""
    from .simulate import simulate_to_lengths
    targets = np.linspace(0.0, problem.length, problem.desired.shape[0])
    sim, ok = simulate_to_lengths(problem.arm, model, targets, t_max, rtol=problem.rtol, atol=problem.atol)
    p, spd = problem.points(sim.t, np.column_stack([sim.theta, sim.omega]))
    return sim.t, p, spd, bool(ok)


def synthesize_strokes(setup, corners, *, order_tol: float, deadline, progress=None, events=None,
                       tmax=None, ftol: float = 1e-2, seed: int = 0, carry: bool = False,
                       bar: float | None = None):
    """The whole path as strokes between ``corners`` (arc lengths), one Fourier
    model each (module docstring).  ``setup`` is the whole path's
    :class:`robopt.synthesis.SynthesisSetup` (arm at rest on the path's start, its
    problem's keywords); ``order_tol`` the structural error aimed at on the user's
    points; ``deadline`` the budget clock's end (no new start after it; the strokes left
    then share ``GRACE_SECONDS`` more); ``carry``: a stroke may use what the strokes
    before it left unspent of their share of the error (for a smooth path's bends, not
    at corners).  ``corners`` may be any split points: the strokes rest there.  ``bar``
    (optional, >= ``order_tol``): a stroke whose best meets its share of this error tries
    no higher order (they were for the stricter ``order_tol``).

    Returns (result, strokes): a :class:`robopt.synthesis.SynthesisResult` whose
    ``pieces`` hold the model (``x`` is None), and one record per stroke
    (``stroke``, ``s_start``, ``s_end``, ``terms``, ``error``, ``end_speed``,
    ``seconds``, ``starts``); result None if a stroke found no motion that covers it.
    """
    from .paths import ArcLengthTable, PathPiece
    from .synthesis import (SynthesisSetup, budget_clock, order_problem, solve_segments,
                            synthesize_problem, warm_starts)
    t_start = time.perf_counter()
    arm0, table, path = setup.arm, setup.table, setup.path
    n = arm0.n
    knots = stroke_knots(table.total, corners)
    P = knots.size - 1
    user_points = setup.kw["desired"].shape[0]
    # a stroke's aim (aim_of, below): its share of the error per point, STROKE_SHARE x tol /
    # user_points, or its lag; with ``carry`` (the strokes of a smooth path, between its
    # bends) what the strokes before left unspent of their share of the error is this
    # one's too; spent: their errors (user points x mean squared error). Measured: strokes
    # that each chased their share took 2-3 s on a fine wave's hard ones, 13.6-14.3 s in
    # all, F 2.5e-5; with the carry 8.3-8.6 s, F 3.7e-5-9.5e-5. Not at corners, where a
    # stroke that stops early ends off its corner and the next starts off it: the corners
    # suite's square wave 9.4 s F 6.8e-5 -> 14.9 s F 4.6e-4 (its strokes ran out), its SVG
    # keyhole 10.4 s F 3.1e-4 -> 12.9 s F 8.6e-4
    spent = 0.0
    u_knots = table.u_of_s(knots)
    u_knots[0], u_knots[-1] = 0.0, 1.0
    base_kw = {k: v for k, v in setup.kw.items() if k not in ("desired", "end_point")}
    cur, t_glob = arm0, 0.0
    models, durations, records, all_starts, nfev = [], [], [], [], 0
    prev_x = {}
    v0 = arm0.web_speed if setup.web else 0.0
    s_points = np.linspace(0.0, table.total, user_points)
    exits = web_exit_times(arm0, setup.kw["desired"]) if v0 else np.full(user_points, np.inf)
    for j in range(P):
        ts = time.perf_counter()
        last = j == P - 1
        piece = PathPiece(path, u_knots[j], u_knots[j + 1], offset=(0.0, v0 * t_glob))
        ptable = ArcLengthTable(piece)
        kw = dict(base_kw, end_point=bool(last and setup.kw.get("end_point")),
                  end_speed_weight=END_SPEED_WEIGHT)
        # a long stroke (an arc and lines between two corners) is solved on more points
        seg = max(STROKE_SEGMENTS, int(np.ceil(STROKE_DENSITY * setup.segments * ptable.total / table.total)))
        sub = SynthesisSetup(cur, piece, ptable, seg, setup.web, False, dict(kw, desired=ptable.equal_arc(seg)[0]))
        # the starts' exact motions begin exactly where the arm is (they start in its initial
        # configuration, to 1e-6 rad): the stroke moved by the stroke before's end error
        # (~1e-4 length units); the problems keep the stroke itself
        shift = end_effector(cur, np.asarray(cur.theta0))[0] - piece.start
        # the stroke begins where the stroke before left the tool, |shift| off its start: a
        # lag that decays linearly over the stroke, sum of |shift|^2 (1 - k/m)^2 ~ |shift|^2
        # (m + 1) / 3, is as good as it can do (measured: after the web's launch the first
        # strokes began 5 mm off and spent their whole cap on a target they could not reach)
        lag = float(shift @ shift) / 3.0
        # the stroke's aim, a mean squared point error: its share, or its lag; with ``carry``
        # also what the strokes before left unspent
        here = max(user_points * (knots[j + 1] - knots[j]) / table.total, 1.0)  # user points in it
        def aim_of(tol, carried):
            a = max(STROKE_SHARE * tol / user_points, lag)
            if carried:
                a = max(a, (STROKE_SHARE * tol * knots[j + 1] / table.total - spent) / here)
            return a
        aim = aim_of(order_tol, carry)
        # ... and its share of the bar with what the strokes before left of theirs (at corners
        # too): once met, no higher order is tried for the aim (session 11: a 5-point star's
        # last stroke met it at K = 1 in 3 s, then spent 15 s on K = 2 and 3 for an aim 5 x
        # lower that no start reached, the path at F 1.0e-4; the corners suite's square wave,
        # its 11th stroke 8.5 s at K = 2 and 3 above its own share, the path at F 2.0e-4)
        bar_aim = aim if bar is None else max(aim, aim_of(bar, True))
        moved = PathPiece(path, u_knots[j], u_knots[j + 1], offset=np.array([0.0, v0 * t_glob]) + shift)
        starts_setup = SynthesisSetup(cur, moved, ptable.translated(moved), seg, setup.web, False,
                                      dict(kw, desired=sub.kw["desired"] + shift))
        left = stroke_time_left(exits, s_points, knots[j], t_glob, ptable.total)
        if np.isfinite(left) and left > 0 and tmax is None:
            # keep pace with the fabric: the starts (without motor bounds) timed for a torque
            # that brings their laps inside PACE_SHARE of the time left (torques ~ 1 / lap^2;
            # measured: timed for 20 lb ft the web zig-zag's strokes took 0.25-0.6 s each and
            # its last ones, carried to the edge of the reach, failed; a motion bound to the
            # time left as well changed nothing)
            laps = [t[-1] for _, t, _ in starts_setup.exact_motions("planned", None)]
            if laps and min(laps) > PACE_SHARE * left:
                starts_setup.peak *= (min(laps) / (PACE_SHARE * left)) ** 2
                starts_setup.motions.clear()
        best = None  # (mean squared point error, points error, K, result, problem)
        # one stroke may take at most 1.25 x its share of what is left (at least
        # STROKE_CAP_MIN): a stroke stuck just above its target (the arrow's fourth: 2e-4
        # against 2.1e-4, 18 starts in 5.6 s; the web hexagon's first, whose hook from
        # rest it cannot remove: 15 starts in 3.8 s) must not starve the strokes after it
        now = budget_clock()
        cap = STROKE_CAP_MIN_WEB if setup.web else STROKE_CAP_MIN
        mine = min(deadline, now + max(cap, STROKE_CAP_SHARE * (deadline - now) / (P - j)))
        if now > deadline:
            # after the budget: each stroke left its share of the grace, at most
            # STROKE_GRACE_SECONDS (two left: 1.5 s each, as before)
            mine = now + min(STROKE_GRACE_SECONDS, _grace_share(deadline, now, P - j))
        for K in range(1, STROKE_MAX_TERMS + 1):
            m = solve_segments(n, K, seg)
            problem = order_problem(sub, K, m)
            plain = dataclasses.replace(problem, end_speed_weight=0.0)
            warm = warm_starts(sub, best[3]) if best is not None and best[3].terms == K - 1 else []
            if K in prev_x:
                warm = [(f"stroke {j} K={K}: the stroke before's model", prev_x[K])] + warm
            guesses = itertools.chain(warm, _cheap_first(starts_setup, K, seed, tmax))
            r = synthesize_problem(problem, guesses, progress=progress, target=aim * (m + 1), ftol=ftol,
                                   stage=f"stroke {j + 1}/{P} K={K} ", events=events,
                                   deadline=order_deadline(mine, K),
                                   start_seconds=STROKE_START_SECONDS, target_error=plain.error,
                                   stop_share=STROKE_STOP_SHARE)
            nfev += r.nfev
            for d in r.starts:
                d["stroke"] = j
            all_starts.extend(r.starts)
            # r is re-generated from its design (synthesize_problem): its points, speeds and
            # bound violations are the stroke's; its error without the end-speed residual
            # is that of its points
            if r.reached and r.generated.shape == problem.desired.shape:
                # the orders' points differ in number (solve_segments): compared per point
                e = float(((r.generated - problem.desired) ** 2).sum())
                if best is None or e / (m + 1) < best[0]:
                    best = (e / (m + 1), e, K, r, problem)
            if best is not None and best[0] <= bar_aim or budget_clock() > mine:
                break
        if best is None:
            return None, records
        _, e, K, r, problem = best
        spent += best[0] * here
        dur, th, om = _end_state(problem, r.x)
        records.append({"stroke": j, "s_start": float(knots[j]), "s_end": float(knots[j + 1]),
                        "terms": int(K), "error": e, "end_speed": float(r.speeds[-1]),
                        "duration": dur, "seconds": time.perf_counter() - ts,
                        "starts": len(r.starts), "violations": r.violations})
        if events:
            events({"event": "stroke", **{k: v for k, v in records[-1].items() if k != "violations"},
                    "strokes": P, "elapsed": time.perf_counter() - t_start})
        models.append(FourierTorque(tuple(r.x), n))
        durations.append(dur)
        prev_x[K] = np.asarray(r.x, dtype=float)
        cur = cur.with_(theta0=tuple(float(v) for v in th), omega0=tuple(float(v) for v in om))
        t_glob += dur
        now = budget_clock()
        if now > deadline and not last and _grace_share(deadline, now, P - j - 1) < STROKE_GRACE_MIN:
            return None, records
    model = PiecewiseFourierTorque(tuple(models), tuple(durations))
    viol = {}
    for rec in records:
        for k, v in rec["violations"].items():
            viol[k] = max(viol.get(k, 0.0), v)
    result = piecewise_result(setup, model, 1.5 * t_glob + 1.0, viol,
                              seconds=time.perf_counter() - t_start, nfev=nfev,
                              initial_error=float(records[0]["error"]), starts=all_starts,
                              terms=max(rec["terms"] for rec in records), pieces=model.to_dict(),
                              strokes=records)
    return result, records


def piecewise_result(setup, model, t_max: float, violations: dict, ok: bool = True, **fields):
    """A model in pieces (``model``, a :class:`robopt.torque.PiecewiseFourierTorque`) as
    the :class:`robopt.synthesis.SynthesisResult` of the whole path of ``setup``: its
    generated points, times, speeds and F re-simulated from rest on the user's points
    (:func:`resimulate`), converged if it covers the path, ``violations`` (the pieces'
    worst bound violations) are within 1e-6 and ``ok``; ``fields`` the rest (``pieces``,
    ``strokes``, ``terms``, ``starts``, ``seconds``, ``nfev``, ``initial_error``)."""
    from .synthesis import SynthesisResult, order_problem
    desired = setup.kw["desired"]
    t, g, spd, reached = resimulate(order_problem(setup, 1), model, t_max)
    full = g.shape[0] == desired.shape[0]
    err = float(((g - desired) ** 2).sum()) if full else float("inf")
    feasible = all(v <= 1e-6 for v in violations.values())
    converged = bool(reached and full and feasible and ok)
    msg = ("converged" if converged else
           "the generated path does not reach the desired length" if not reached else
           "constraint violated at the best design")
    return SynthesisResult(x=None, structural_error=err, desired=desired, generated=g, times=t,
                           speeds=spd, converged=converged, message=msg,
                           violations=dict(violations), reached=reached, arm=setup.arm, **fields)
