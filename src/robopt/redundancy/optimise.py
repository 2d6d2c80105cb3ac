"""optimise_redundancy: the held angles that maximise the top constant speed V*.

Validates the arguments, builds the starts (constant offsets, cranks, user
guesses), solves the epigraph problem of :mod:`robopt.redundancy.transcriptions`
from each (``method`` "ipopt", "slsqp" or "free"; ``lap`` "periodic" or "open"),
verifies the best by :func:`robopt.redundancy.check.exact_check` and returns a
:class:`robopt.redundancy.result.RedundancyResult`.

Units: design units (ft or m, s; torques lb·ft or N·m), arc length s in path-length units;
angles are ABSOLUTE link angles in radians, links indexed 0..n−1 inside (1..n and motors
T12, T23, ... in outputs).  Input ``torque_max`` in lb·ft (or N·m); V* in length/s.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import ConvergenceError, InfeasibleError, InputError
from ..model import Arm
from ..optimal import accepted, solve_seconds
from ..planning import max_speed, motor_names, path_table, refuse_kinks, torque_bounds
from .bases import basis
from .check import exact_check, unloaded_arm
from .defaults import (CHECK_SAMPLES, DEFAULT_SAMPLES, DEFAULT_TERMS, FAST_POLISH, FREE_NODES,
                       FAST_ITER, FIT_RATIO, FREE_CONTINUE, FREE_PROBE_ITER, FREE_STARTS, KNOTS, MIN_SIN, NODE_GAP, OFFSETS, OPEN_COARSE, OPEN_CRANK,
                       OPEN_NODES_SECONDS, OPEN_PARK, OPEN_SPLINE, OPEN_WHOLE_SECONDS, PARKS, POLISH_Z0)
from .held import HeldAngle, fit_held_angle, held_angle_ik, pair_ik
from .result import RedundancyResult
from .transcriptions import (epigraph_solver, free_nodes, open_nodes, open_polish,
                             ratio_function, slsqp_epigraph, spline_polish)


def _layout(n, redundancy):
    if redundancy == "tool":
        return list(range(2, n)), (0, 1)
    if redundancy == "first":
        return list(range(n - 2)), (n - 2, n - 1)
    raise InputError("redundancy", redundancy, "must be 'tool' or 'first'", "redundancy")



def optimise_redundancy(arm: Arm, path, torque_max=None, *, redundancy="tool", full_turn=True,
                        terms=DEFAULT_TERMS, samples=DEFAULT_SAMPLES,
                        check_samples=CHECK_SAMPLES, elbow=None, guesses=None,
                        min_sin=MIN_SIN, maxiter=200, compare=True,
                        offsets=OFFSETS, parks=PARKS, method="ipopt",
                        periodic=None, nodes=FREE_NODES, knots=KNOTS, lap="periodic",
                        open_knots=None) -> RedundancyResult:
    """Held angles h(s) that maximise the top constant speed V* along ``path``.

    Parameters
    ----------
    arm : Arm, n ≥ 3 links; gravity, web and load are ignored (closed form
        T = V² τ(s), as :func:`robopt.planning.max_speed` with ``method="closed"``).
    path : robopt.paths Path or ArcLengthTable (absolute frame).
    torque_max : (n,) or scalar |T| bounds; default the links' ``torque_max``.
    redundancy : "tool" (links 2..n−1 vary, links 0, 1 solved) or "first"
        (links 0..n−3 vary, the last two solved).
    full_turn : closed paths only — True lets the outermost varying link (the
        tool for "tool", link 0 for "first") make one whole turn (±2π) over the
        lap; False forces every held angle back to its start (total change 0).
    terms : harmonics per held angle (closed path: 1 + 2·terms coefficients) or
        polynomial degree (open path: terms + 1 coefficients).
    samples : K, samples of the epigraph constraints during the optimisation.
    check_samples : samples of the final evaluation of V* (then polished).
    elbow : ±1 to fix the pair's branch; default both are tried.
    guesses : optional extra starts, each a callable s -> (N, n − 2) held angles
        (fitted onto the basis) with an optional ``turns`` attribute.
    min_sin : the pair's |sin(relative angle)| is kept ≥ this at the samples.
    compare : also compute the fixed-hold V* of :func:`robopt.planning.max_speed`.
    offsets : constant starts, offsets (rad) from the arm's initial held angles.
    parks : crank starts (full turn allowed): the outermost varying link points
        from ``f`` × the path's centroid to p(s), for each f.
    periodic : closed paths — True (default): the held angle is a Fourier
        series (plus the turns), so the motion repeats lap after lap with
        continuous rates; False: a Legendre polynomial of degree ``terms``
        constrained only to h(S) − h(0) = 2π·turns (one lap, rates at the ends free).
    method : "ipopt" (CasADi/IPOPT, L-BFGS Hessian; default) or "slsqp" (SciPy
        SLSQP with the exact CasADi Jacobians: faster per start but it stalls
        when a step leaves the arm's reach — measured 3.2 vs 4.0 ft/s) or "free"
        (closed periodic paths: the IPOPT stage — for each number of turns and
        branch, from the ``FREE_STARTS`` starts with the lowest peak ratio before
        solving; the others are listed unsolved —
        then (1) every joint angle free on
        ``nodes`` nodes in s — end effector on the path at each node, periodic
        fourth-order finite differences for θ', θ'', the pair kept on the best
        start's branch — warm-started from it (its V*, on finite differences,
        is ``free_v_max``), then (2) the held angle as a periodic cubic B-spline
        on ``knots`` knots fitted to the coefficient solution and polished by the
        exact epigraph (4 samples per knot; scaled, warm-started); only if that
        ends more than ``NODE_GAP`` below (1)'s V*, also the spline fitted to (1),
        polished on the whole-graph build; the best exactly checked V* is returned).
    nodes, knots : grids of ``method="free"``.
    lap : "periodic" (default; everything above) or "open": ONE open lap of a
        closed path — every joint angle free on ``nodes`` + 1 nodes s = 0..S, no
        periodicity and no branch constraint (end poses and rates free), fourth-
        order central differences inside and one-sided fourth-order stencils at
        the first/last two nodes, the end effector on p(s_k); started from the
        crank (the tool from 0.95 × the centroid to p(s), full_turn=True) or with
        the tool's joint parked at (1.5, 0) (full_turn=False), pair on elbow +1;
        then the tool angle as a clamped (non-periodic) cubic B-spline of
        ``open_knots`` coefficients (default by full_turn, ``OPEN_SPLINE``) fitted to the
        nodes, the first two links by the closed form, polished by the exact epigraph
        (if the fit keeps ``FIT_RATIO`` of the nodes' V*: on ``OPEN_COARSE`` samples per
        coefficient, then on the full count, both scaled; if that ends more than
        ``NODE_GAP`` below the nodes' V* or the fit is poor: the periodic lap's
        coefficient optimum (``method="ipopt"``, same ``full_turn``, its elbow) — a
        feasible open lap too — fitted by the spline and polished (fast, scaled); if the
        gap is still open, the whole-graph polish from the fit), every candidate
        checked exactly and the best returned (so the open lap's V* is never below the
        periodic coefficient optimum's when that one verifies).
        ``redundancy="tool"`` and n = 3 only.

    Returns
    -------
    RedundancyResult (the best start; every start is listed in ``guesses``).

    Raises
    ------
    InputError : bad arguments.   ConvergenceError : no start gives a feasible
    (reachable, non-singular) motion.
    """
    t_start = time.perf_counter()
    if not isinstance(arm, Arm) or arm.n < 3:
        raise InputError("arm", getattr(arm, "n", arm), "must be an Arm with at least 3 links",
                         "redundancy")
    table = path_table(path)
    refuse_kinks(table, "no constant top speed V* with optimised redundancy")
    tb, _ = torque_bounds(arm, torque_max)
    held_idx, pair = _layout(arm.n, redundancy)
    for name, v, lo in (("terms", terms, 0), ("samples", samples, 16),
                        ("check_samples", check_samples, 101), ("maxiter", maxiter, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 100_000:
            raise InputError(name, v, f"must be an integer from {lo} to 100000", "redundancy")
    if elbow not in (None, 1, -1):
        raise InputError("elbow", elbow, "must be +1, -1 or None", "redundancy")
    if not (isinstance(min_sin, (int, float)) and 0 <= min_sin < 1):
        raise InputError("min_sin", min_sin, "must be in [0, 1)", "redundancy")
    if not isinstance(full_turn, bool):
        raise InputError("full_turn", full_turn, "must be True or False", "redundancy")
    closed = bool(table.path.closed)
    if lap not in ("periodic", "open"):
        raise InputError("lap", lap, "must be 'periodic' or 'open'", "redundancy")
    if lap == "open":
        if not closed or redundancy != "tool" or arm.n != 3:
            raise InputError("lap", lap, "'open' needs a closed path, redundancy='tool' and "
                             "a 3-link arm", "redundancy")
        M, per_knot = OPEN_SPLINE[full_turn]
        M = M if open_knots is None else open_knots
        for name, v, lo in (("nodes", nodes, 40), ("open_knots", M, 8)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 5000:
                raise InputError(name, v, f"must be an integer from {lo} to 5000", "redundancy")
        res, rescued = _open_lap(arm, table, tb, full_turn, int(nodes), int(M), per_knot,
                                 min_sin, maxiter, check_samples, compare, t_start)
        if rescued and full_turn and open_knots is None:
            # the crank's start needed the fallbacks: a lap without the turn is allowed
            # too and may be faster (measured: a closed spline "pebble", 3.92 with the
            # crank's fallbacks, 4.89 without a turn)
            Mn, pn = OPEN_SPLINE[False]
            try:
                alt, _ = _open_lap(arm, table, tb, False, int(nodes), Mn, pn, min_sin, maxiter,
                                   check_samples, compare, t_start)
            except ConvergenceError:
                alt = None
            if alt is not None:
                tried = res.guesses + alt.guesses
                if alt.v_max > res.v_max:
                    res = dataclasses.replace(alt, full_turn=True)
                res = dataclasses.replace(res, guesses=tried)
        return dataclasses.replace(res, seconds=time.perf_counter() - t_start)
    periodic = closed if periodic is None else (bool(periodic) and closed)
    # a closed lap with a non-periodic basis: h(S) − h(0) = 2π turns, rates free
    close_rows = None
    if closed and not periodic:
        e0, e1 = (basis(np.array([x]), terms + 1, table.total, False)[0][0]
                  for x in (0.0, table.total))
        close_rows = np.kron(np.eye(len(held_idx)), (e1 - e0)[None, :])
    S = table.total
    m = len(held_idx)
    B = 1 + 2 * terms if periodic else terms + 1
    outer = len(held_idx) - 1 if redundancy == "tool" else 0
    free_arm = unloaded_arm(arm)
    sk = np.linspace(0.0, S, int(samples), endpoint=not periodic)
    pk, p1k, p2k = table.frame_at_s(sk)

    # ---- one CasADi/IPOPT epigraph problem, parameters (turns, elbow) ---------------
    if method not in ("slsqp", "ipopt", "free"):
        raise InputError("method", method, "must be 'slsqp', 'ipopt' or 'free'", "redundancy")
    if method == "free":
        if not periodic:
            raise InputError("method", method, "'free' needs a closed path (periodic)",
                             "redundancy")
        for name, v, lo in (("nodes", nodes, 40), ("knots", knots, 8)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or v > 5000:
                raise InputError(name, v, f"must be an integer from {lo} to 5000", "redundancy")
    ratio_fn, jac_fn = ratio_function(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk,
                                       p1k, p2k, tb, jacobian=method == "slsqp")
    probe = method == "free" and FREE_PROBE_ITER < maxiter
    if method in ("ipopt", "free"):
        # scaled: the ratios over the start's peak ratio (the last parameter), z from 1.05;
        # method="free" first probes every start with FREE_PROBE_ITER iterations and then
        # continues the FREE_CONTINUE best (`full`)
        full, nx = epigraph_solver(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk,
                                   p1k, p2k, tb, maxiter, close_rows, scaled=True)
        solver = full
        if probe:
            solver, _ = epigraph_solver(arm, free_arm, held_idx, pair, B, periodic, S, sk, pk,
                                        p1k, p2k, tb, FREE_PROBE_ITER, close_rows, scaled=True)
    nclose = 0 if close_rows is None else close_rows.shape[0]
    K = sk.size
    nt = arm.n * K

    # ---- starts -------------------------------------------------------------------
    theta0 = np.asarray(arm.theta0, dtype=float)
    starts = []  # (label, turns (m,), coeffs (m, B))
    turn_options = [0]
    if closed and full_turn:
        turn_options += [1, -1]
    centre = table.point_at_s(np.linspace(0, S, 401)).mean(axis=0)
    sg = np.linspace(0, S, 401, endpoint=not periodic)
    for k in turn_options:
        turns = np.zeros(m)
        turns[outer] = k
        if k == 0:
            for c0 in offsets:
                C = np.zeros((m, B))
                C[:, 0] = theta0[held_idx] + c0
                starts.append((f"constant {math.degrees(c0):+.0f} deg", turns, C))
            starts += _reaching_starts(arm, table, held_idx, redundancy, sg, B, S, periodic, turns)
            continue
        # crank: the outermost varying link points from a park point near the path's
        # centre (pulled toward the base by a few per cent) to p(s)
        for f in parks:
            park = centre * f
            d = table.point_at_s(sg) - park
            ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
            wind = (ang[-1] - ang[0] + (ang[1] - ang[0])) / (2 * np.pi)
            if round(wind) != k:
                continue
            if redundancy == "first":  # link 0 turning: crank about the base
                ang = np.unwrap(np.arctan2(table.point_at_s(sg)[:, 1], table.point_at_s(sg)[:, 0]))
            C = np.zeros((m, B))
            for j in range(m):
                C[j] = fit_held_angle(ang if j == outer else np.full_like(ang, theta0[held_idx[j]]),
                                  sg, B, S, periodic, turns[j])
            starts.append((f"crank {k:+d} turn about {f:.2f} x centre", turns, C))
    for g in guesses or ():
        vals = np.asarray(g(sg), dtype=float).reshape(sg.size, -1)
        turns = np.asarray(getattr(g, "turns", np.zeros(m)), dtype=float).reshape(m)
        C = np.stack([fit_held_angle(vals[:, j], sg, B, S, periodic, turns[j]) for j in range(m)])
        starts.append((getattr(g, "label", "user guess"), turns, C))
    elbows = (1, -1) if elbow is None else (elbow,)

    tried = []
    best = None
    msin2 = min_sin ** 2
    # every start's peak ratio before solving (one kernel evaluation each)
    runs = []
    for label, turns, C in starts:
        for e in elbows:
            par = np.r_[turns, e]
            tau0, reach0 = (np.asarray(v).ravel() for v in ratio_fn(C.ravel(), par))
            ok0 = bool(np.all(np.isfinite(tau0)) and reach0.min() >= 0)
            runs.append((label, turns, C, e, float(np.max(np.abs(tau0))) if ok0 else math.inf))
    solved = {}
    probes = []  # method="free": (peak ratio, x, turns, elbow, label) after the probe
    if method == "free":
        # the all-angle stage re-optimises every angle but keeps the turns and the pair's
        # branch of its start: solve, for each (turns, elbow), the FREE_STARTS starts with
        # the lowest peak ratio before solving (the rest are listed unsolved)
        runs.sort(key=lambda r: r[4])
    for label, turns, C, e, z0 in runs:
        group = (tuple(turns), e)
        if method == "free" and solved.get(group, 0) >= FREE_STARTS and math.isfinite(z0):
            tried.append({"label": label, "turns": int(turns[outer]), "elbow": e,
                          "v_max": 0.0,
                          "status": f"not solved (initial peak ratio {z0:.4g}; a start with "
                                    "the same turns and branch and a lower one was solved)"})
            continue
        par = np.r_[turns, e]
        x0c = C.ravel()
        rec = {"label": label, "turns": int(turns[outer]), "elbow": e}
        if not math.isfinite(z0):
            rec.update(v_max=0.0, status="start unreachable")
            tried.append(rec)
            continue
        if method in ("ipopt", "free"):
            res = solver(x0=np.r_[x0c, POLISH_Z0], p=np.r_[par, z0],
                         lbg=np.r_[np.full(2 * nt, 0.0), np.full(K, msin2),
                                   np.zeros(nclose)],
                         ubg=np.r_[np.full(2 * nt + K, np.inf), np.zeros(nclose)])
            x = np.asarray(res["x"]).ravel()
            status = solver.stats()["return_status"]
        else:
            x, status = slsqp_epigraph(ratio_fn, jac_fn, np.r_[x0c, z0], par, msin2, maxiter,
                               close_rows)
        tau, reach = (np.asarray(v).ravel() for v in ratio_fn(x[:-1], par))
        ok = bool(np.all(np.isfinite(tau)) and reach.min() >= msin2 * 0.999)
        z = float(np.max(np.abs(tau))) if ok else math.inf
        if probe:
            status = f"probe, {FREE_PROBE_ITER} iterations: {status}"
        rec.update(v_max=1 / math.sqrt(z) if ok and z > 0 else 0.0,
                   status=status if ok else "unreachable or singular")
        if ok and (best is None or z < best[0]):
            best = (z, x[:-1].reshape(m, B), turns, e)
        if ok and probe:
            probes.append((z, x[:-1], turns, e, label))
        solved[group] = solved.get(group, 0) + ok
        tried.append(rec)
    if probe and probes:
        best = None
        for z1, x1, turns, e, label in sorted(probes, key=lambda r: r[0])[:FREE_CONTINUE]:
            par = np.r_[turns, e]
            res = full(x0=np.r_[x1, POLISH_Z0], p=np.r_[par, z1],
                       lbg=np.r_[np.full(2 * nt, 0.0), np.full(K, msin2), np.zeros(nclose)],
                       ubg=np.r_[np.full(2 * nt + K, np.inf), np.zeros(nclose)])
            x = np.asarray(res["x"]).ravel()[:-1]
            tau, reach = (np.asarray(v).ravel() for v in ratio_fn(x, par))
            ok = bool(np.all(np.isfinite(tau)) and reach.min() >= msin2 * 0.999)
            z = float(np.max(np.abs(tau))) if ok else math.inf
            if not ok or z > z1:  # keep the probe's iterate
                x, z = x1, z1
            tried.append({"label": f"{label}, continued", "turns": int(turns[outer]),
                          "elbow": e, "v_max": 1 / math.sqrt(z),
                          "status": full.stats()["return_status"] if ok else
                          "unreachable or singular (the probe's iterate kept)"})
            if best is None or z < best[0]:
                best = (z, x.reshape(m, B), turns, e)
    if best is None:
        raise ConvergenceError(f"no start gave a reachable, non-singular motion "
                               f"({len(tried)} tried: {[r['label'] for r in tried]})")
    _, C, turns, e = best
    ha = HeldAngle(C, turns, S, periodic)
    zmax, where, th, d1, d2, tau = exact_check(arm, free_arm, table, ha, held_idx, pair, e, tb,
                                                check_samples)
    tried.append({"label": f"the best coefficient solution ({B} coefficients per held angle), "
                           "exact check", "turns": int(turns[outer]), "elbow": e,
                  "v_max": 1 / math.sqrt(zmax), "status": "exact check", "exact": True})
    s = np.linspace(0.0, S, int(check_samples))
    free_v = None
    if method == "free":
        # ---- (1) all angles free on nodes, (2) spline held angle, exact epigraph ----
        sn = np.arange(int(nodes)) * (S / int(nodes))
        thn = held_angle_ik(arm, table, ha, held_idx, pair, e, np.r_[sn, S])[0]
        wind = np.round((thn[-1] - thn[0]) / (2 * np.pi))
        Xn, zf, st = free_nodes(arm, table, thn[:-1], wind, pair, e, tb, min_sin, maxiter * 5)
        rec = {"label": f"free angles on {int(nodes)} nodes", "turns": int(turns[outer]),
               "elbow": e, "v_max": 1 / math.sqrt(zf) if zf > 0 else 0.0, "status": st}
        tried.append(rec)
        if accepted(st) and zf > 0:
            free_v = rec["v_max"]
            src = Xn[:, held_idx].T
        else:
            src = thn[:-1, held_idx].T
        # (2) the held angle as a periodic cubic B-spline on `knots` knots, polished on the
        # exact epigraph: first from the coefficient solution (smooth: scaled, warm-started,
        # FAST_POLISH), then — only if that ends more than NODE_GAP below the nodes' V* —
        # from the fit to the nodes (the unscaled polish); the best verified V* is kept
        M = int(knots)
        sf = np.arange(4 * M) * (S / (4 * M))
        hf = ha(sf)[0].T
        starts_p = [("from the coefficient solution",
                     np.stack([fit_held_angle(hf[j], sf, M, S, True, turns[j], "spline")
                               for j in range(m)]), "mapped", FAST_POLISH)]
        fallback = ("from the all-angle nodes",
                    np.stack([fit_held_angle(src[j], sn, M, S, True, turns[j], "spline")
                              for j in range(m)]), "sx", None)
        while starts_p:
            how, Cs, build, opts = starts_p.pop(0)
            fast = build == "mapped"
            rec = {"label": f"spline held angle, {M} knots, {how}", "turns": int(turns[outer]),
                   "elbow": e}
            try:
                Cs, st = spline_polish(arm, table, Cs, turns, held_idx, pair, e, tb, msin2,
                                       FAST_ITER if fast else maxiter * 5, scaled=fast,
                                       options=opts, build=build)
                has = HeldAngle(Cs, turns, S, True, "spline")
                got = exact_check(arm, free_arm, table, has, held_idx, pair, e, tb,
                                  check_samples)
                rec.update(v_max=1 / math.sqrt(got[0]), status=st, exact=True)
                if got[0] < zmax:
                    ha = has
                    zmax, where, th, d1, d2, tau = got
            except (InfeasibleError, ValueError) as exc:
                rec.update(v_max=0.0, status=f"rejected: {exc}")
            tried.append(rec)
            if fallback is not None and free_v is not None and \
                    1 / math.sqrt(zmax) < free_v * (1 - NODE_GAP):
                starts_p.append(fallback)
            fallback = None
    V = 1.0 / math.sqrt(zmax)
    T = V * V * tau
    fixed = None
    if compare:
        try:
            fixed = float(max_speed(arm, table, torque_max=tb, redundancy=redundancy,
                                    method="closed", samples=1001).v_max)
        except Exception:  # noqa: BLE001 - the comparison is informative only
            fixed = None
    sin_rel = np.abs(np.sin(th[:, pair[1]] - th[:, pair[0]]))
    for g in tried:  # the other figures are on a transcription's samples or nodes
        g.setdefault("exact", False)
    return RedundancyResult(
        v_max=V, lap_time=S / V, s=s, points=table.point_at_s(s), theta=th, dtheta=d1,
        ddtheta=d2, torque=T, held=tuple(held_idx), pair=pair, held_angle=ha, turns=turns,
        elbow=e, redundancy=redundancy, full_turn=full_turn, limiting_motor=where[1],
        limiting_name=motor_names(arm.n)[where[1]], limiting_s=where[0],
        limiting_point=table.point_at_s(np.array([where[0]]))[0], torque_max=tb,
        peak_torque=np.abs(T).max(axis=0), peak_ratio=float(np.max(np.abs(T) / tb)),
        min_sin=float(sin_rel.min()), fixed_v_max=fixed, guesses=tried,
        seconds=time.perf_counter() - t_start, free_v_max=free_v, _arm=arm, _table=table)


def _reaching_starts(arm, table, held_idx, redundancy, sg, B, S, periodic, turns):
    """Starts for a path the design's initial held angle cannot follow (3-link arms):
    the held angle of :func:`robopt.holds.reaching_hold` (constant, or varying along
    the path); [] when the initial angle reaches every point."""
    from ..holds import reaching_hold
    if arm.n != 3:
        return []
    h0 = float(np.asarray(arm.theta0, dtype=float)[held_idx[0]])
    got = reaching_hold(arm, table.point_at_s(sg), h0, redundancy)
    if got is None or got[0] == "none":
        return []
    kind, h = got
    if kind == "constant":
        C = np.zeros((1, B))
        C[0, 0] = h0 + float(np.angle(np.exp(1j * (h - h0))))
        return [(f"constant {math.degrees(h):.0f} deg (in reach)", turns, C)]
    return [("varying in reach", turns, fit_held_angle(h, sg, B, S, periodic, turns[0])[None, :])]


def _open_lap(arm, table, tb, full_turn, nodes, M, per_knot, min_sin, maxiter, check_samples,
              compare, t_start):
    """optimise_redundancy(lap="open"): open node transcription, then an exact spline."""
    S = table.total
    N = nodes + 1
    held_idx, pair, e = [2], (0, 1), 1
    free_arm = unloaded_arm(arm)
    s = np.linspace(0.0, S, N)
    p, p1, p2 = table.frame_at_s(s)
    if full_turn:
        park = OPEN_CRANK * table.point_at_s(np.linspace(0, S, 401)).mean(axis=0)
        label = f"crank about {OPEN_CRANK:.2f} x centre"
    else:
        park = np.asarray(OPEN_PARK, dtype=float)
        label = f"tool joint parked at ({park[0]:g}, {park[1]:g})"
    d = p - park
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    z = np.zeros((N, 1))
    th0 = pair_ik(arm, held_idx, pair, e, ang[:, None], z, z, p, p1, p2)[0]
    tried = []
    Xn, zf, st = open_nodes(arm, table, th0, tb, maxiter * 5,
                            min(solve_seconds(), OPEN_NODES_SECONDS))
    free_v = 1 / math.sqrt(zf) if accepted(st) and zf > 0 else None
    src_h = Xn[:, 2] if free_v is not None else ang
    turns = np.array([float(np.round((src_h[-1] - src_h[0]) / (2 * np.pi)))])
    tried.append({"label": f"open lap, {label}, free angles on {N} nodes",
                  "turns": int(turns[0]), "elbow": e, "v_max": free_v or 0.0, "status": st})
    C = fit_held_angle(src_h, s, M, S, False, 0.0, "ospline")[None, :]
    # the fit itself, then the exact epigraph on OPEN_COARSE samples per coefficient (scaled),
    # then on `per_knot` from there (scaled, FAST_POLISH); only if that ends more than
    # NODE_GAP below the nodes' V*: the unscaled polish from the fit.  Each is checked
    # exactly; the best verified V* is kept (a polish may only improve it).
    best = None

    def verified(Cc, label, status, elb=e, nturns=None):
        nonlocal best
        ha_c = HeldAngle(Cc, np.zeros(1), S, False, "ospline")
        nt = int(turns[0]) if nturns is None else int(nturns)
        try:
            got = exact_check(arm, free_arm, table, ha_c, held_idx, pair, elb, tb, check_samples)
        except InfeasibleError as exc:
            tried.append({"label": label, "turns": nt, "elbow": elb, "v_max": 0.0,
                          "status": f"rejected: {exc}"})
            return
        tried.append({"label": label, "turns": nt, "elbow": elb,
                      "v_max": 1 / math.sqrt(got[0]), "status": status, "exact": True})
        if best is None or got[0] < best[0][0]:
            best = (got, ha_c, elb, nt)

    def gap():
        return best is None or free_v is None or 1 / math.sqrt(best[0][0]) < free_v * (1 - NODE_GAP)

    name = f"open spline tool angle, {M} coefficients"
    verified(C, f"{name}, fitted to the nodes", "fit")
    fit_v = 1 / math.sqrt(best[0][0]) if best else 0.0
    if free_v is not None and fit_v >= FIT_RATIO * free_v:  # a usable start: the fast path
        coarse = min(OPEN_COARSE, per_knot)
        C1, st = open_polish(arm, table, C, held_idx, pair, e, tb, min_sin ** 2, FAST_ITER,
                             coarse, scaled=True, build="mapped")
        verified(C1, f"{name}, {coarse} samples each", st)
        if per_knot > coarse:
            C2, st = open_polish(arm, table, best[1].coeffs, held_idx, pair, e, tb,
                                 min_sin ** 2, FAST_ITER, per_knot, scaled=True,
                                 options=FAST_POLISH, build="mapped")
            verified(C2, f"{name}, {per_knot} samples each", st)
    rescued = gap()
    if rescued:
        # the fit to the nodes is poor where the nodes ride the reach (a small error in the
        # tool angle there sends the pair out of reach or its rates far up): start from the
        # periodic lap's smooth coefficient optimum instead, itself a feasible open lap
        try:
            per = optimise_redundancy(arm, table, tb, full_turn=full_turn, min_sin=min_sin,
                                      maxiter=maxiter, compare=False, method="ipopt",
                                      check_samples=check_samples)
        except (ConvergenceError, InfeasibleError):
            per = None
        if per is not None:
            sp = np.linspace(0.0, S, 8 * M + 1)  # well over M: a fit, not an interpolation
            Cp = fit_held_angle(per.held_angle(sp)[0][:, 0], sp, M, S, False, 0.0, "ospline")[None, :]
            pt = int(np.round(per.turns[0]))
            verified(Cp, f"{name}, fitted to the periodic lap's optimum ({per.v_max:.6g})", "fit",
                     per.elbow, pt)
            if best is not None and best[1].coeffs is Cp:
                C4, st = open_polish(arm, table, Cp, held_idx, pair, per.elbow, tb, min_sin ** 2,
                                     FAST_ITER, per_knot, scaled=True, options=FAST_POLISH,
                                     build="mapped")
                verified(C4, f"{name}, {per_knot} samples each, from the periodic lap", st,
                         per.elbow, pt)
    if gap():
        cap = None if best is None else {"max_wall_time": min(solve_seconds(), OPEN_WHOLE_SECONDS)}
        C3, st = open_polish(arm, table, C, held_idx, pair, e, tb, min_sin ** 2, maxiter * 5,
                             per_knot, options=cap)
        verified(C3, f"{name}, {per_knot} samples each (whole-graph polish from the fit)", st)
    if best is None:
        raise ConvergenceError("no open-lap spline held angle stayed in the arm's reach "
                               "between samples")
    (zmax, where, th, d1, d2, tau), ha, e, nt = best
    turns = np.array([float(nt)])
    V = 1.0 / math.sqrt(zmax)
    T = V * V * tau
    fixed = None
    if compare:
        try:
            fixed = float(max_speed(arm, table, torque_max=tb, redundancy="tool",
                                    method="closed", samples=1001).v_max)
        except Exception:  # noqa: BLE001 - the comparison is informative only
            fixed = None
    sc = np.linspace(0.0, S, int(check_samples))
    sin_rel = np.abs(np.sin(th[:, pair[1]] - th[:, pair[0]]))
    for g in tried:  # the other figures are on a transcription's samples or nodes
        g.setdefault("exact", False)
    result = RedundancyResult(
        v_max=V, lap_time=S / V, s=sc, points=table.point_at_s(sc), theta=th, dtheta=d1,
        ddtheta=d2, torque=T, held=tuple(held_idx), pair=pair, held_angle=ha, turns=turns,
        elbow=e, redundancy="tool", full_turn=full_turn, limiting_motor=where[1],
        limiting_name=motor_names(arm.n)[where[1]], limiting_s=where[0],
        limiting_point=table.point_at_s(np.array([where[0]]))[0], torque_max=tb,
        peak_torque=np.abs(T).max(axis=0), peak_ratio=float(np.max(np.abs(T) / tb)),
        min_sin=float(sin_rel.min()), fixed_v_max=fixed, guesses=tried,
        seconds=time.perf_counter() - t_start, free_v_max=free_v, lap="open",
        _arm=arm, _table=table)
    return result, rescued
