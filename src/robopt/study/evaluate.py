"""One evaluation: a pure function of (design, jobs, objectives) → a record.

Runs on a Dask worker; takes and returns plain dicts (picklable, JSON-able).
Every objective is the verified figure the corresponding command prints:

* ``vmax_tool`` — :func:`robopt.planning.max_speed` with the design's motor
  bounds (as ``robopt maxspeed DESIGN --path P``), accepted only when its
  re-check on a 4× finer grid stays within the bounds (max ratio <= 1 + 1e-6);
  otherwise it is run again with 4× the samples, and if that fails too the
  evaluation fails with the reason.
* ``vmax_optimal`` — :func:`robopt.redundancy.optimise_redundancy` (on a moving web
  :func:`robopt.redundancy.web.optimise_redundancy_web`; the
  command's defaults), whose V* is re-checked exactly by that function.
* ``lap_time_optimal`` — :func:`robopt.timeopt.time_optimal` (as ``robopt plan
  --time-optimal``), accepted when its fine re-check overshoot <= 0.005 (the
  command's ``within_bounds``).
* ``lap_free`` — :func:`robopt.freetime.min_time_free` (as ``robopt plan
  --min-time-free [--samples N] [--end E]``: ``lap_time``), accepted when IPOPT
  converged and the torques of the exact piecewise-cubic motion between the
  nodes stay within 1 + the job's ``free_recheck`` of the bounds.
* ``cycle_305mm`` — :func:`robopt.pickplace.optimal.point_move` out and back
  (as ``robopt move DESIGN --from X,Y --to X,Y --return``: ``duration``), the
  1.0 ft stroke of the study's ``[move]``; the move is verified by its own fine
  check (min_time keeps only verified moves), re-run here for the log.
* ``moving_mass``, ``motor_cost`` — from the design (exact).
* ``cycle_time_mean``, ``reject_rate`` — the pick & place station with the
  study's arm (and its motors' peak torques as the bounds, else the
  scenario's): ``Station.run`` over ``products`` and
  :func:`robopt.pickplace.station.max_sustained_reject_rate` over
  ``search_products`` — what ``robopt pickplace SCENARIO --products N
  --search-products M`` prints; its reach check is the scenario loader's.

Over several jobs V* is the smallest (the slowest job decides), a lap time
the largest.  Status: ``ok``; ``infeasible`` (a constraint fails: reach, the
motors' continuous torque or torque-speed line; ``reason`` says which);
``failed`` (an error; ``reason`` has the message).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from ..errors import RobotError
from ..model import arm_from_dict
from ..paths import ArcLengthTable, path_from_dict
from ..planning import Motor, check_motors, max_speed

VMAX_RECHECK = 1.0 + 1e-6
LAP_RECHECK = 0.005
#: points per node interval of the free-redundancy lap's torque re-check
FREE_FINE_PER_INTERVAL = 8


def _reach(arm, table):
    """None if every path point is within the annulus the arm reaches, else the reason."""
    pts = table.point_at_s(np.linspace(0.0, table.total, 2001))
    r = np.hypot(pts[:, 0], pts[:, 1])
    L = arm.lengths
    outer, inner = float(L.sum()), float(max(0.0, 2.0 * L.max() - L.sum()))
    if r.max() > outer:
        return f"reach: a path point is {r.max():.6g} from joint 1, beyond the reach {outer:.6g}"
    if r.min() < inner:
        return f"reach: a path point is {r.min():.6g} from joint 1, inside the dead zone {inner:.6g}"
    return None


def _vmax_tool(arm, table, job, tb):
    r = None
    for N in (job["samples"], 4 * (job["samples"] - 1) + 1):
        r = max_speed(arm, table, torque_max=tb, samples=N, redundancy=job["redundancy"],
                      hold=job["hold"], elbow=job["elbow"])
        if r.overshoot <= VMAX_RECHECK:
            return r
    raise RobotError(f"V* not verified: the 4x finer re-check reaches {r.overshoot:.6g} x the "
                     f"bound at {r.samples} samples")


def evaluate(task: dict) -> dict:
    """Evaluate one design for the study's jobs.

    ``task``: ``key``, ``point`` (variable values), ``design`` (design-file
    dict), ``info`` (from :func:`robopt.study.designs.build_design`),
    ``jobs`` (list of {path dict, torque_max or None, redundancy, hold (rad)
    or None, elbow, samples, grid}), ``objectives`` (names), ``constraints``.
    Returns ``key``, ``point``, ``status``, ``reason``, ``objectives``
    (name → value, design units), ``checks`` (per job: V* re-check ratio,
    motor ratios), ``seconds``, ``worker_pid`` (the process that ran it).
    """
    t0 = time.perf_counter()
    rec = {"key": task["key"], "point": task["point"], "status": "ok", "reason": None,
           "objectives": {}, "checks": []}
    try:
        _run(task, rec)
    except RobotError as exc:
        rec.update(status="failed", reason=f"{type(exc).__name__}: {exc}", objectives={})
    except Exception as exc:  # a bug or numerical breakdown: recorded, the study goes on
        rec.update(status="failed", reason=f"{type(exc).__name__}: {exc}", objectives={})
    rec["seconds"] = time.perf_counter() - t0
    rec["worker_pid"] = os.getpid()
    return rec


def _run(task, rec):
    arm = arm_from_dict(task["design"], source="study design")
    info, objs, cons = task["info"], task["objectives"], task["constraints"]
    motors = None if info["motor_limits"] is None else [Motor(**d) for d in info["motor_limits"]]
    values = {}
    if "moving_mass" in objs:
        values["moving_mass"] = info["moving_mass"]
    if "motor_cost" in objs:
        values["motor_cost"] = info["motor_cost"]
    need_v = "vmax_tool" in objs or (motors is not None and (cons.get("continuous_torque")
                                                            or cons.get("torque_speed")))
    for job in task["jobs"]:
        table = ArcLengthTable(path_from_dict(job["path"], allow_files=False))
        if cons.get("reach", True):
            why = _reach(arm, table)
            if why is not None:
                rec.update(status="infeasible", reason=f"{job['name']}: {why}")
                return
        tb = None if job["torque_max"] is None else np.asarray(job["torque_max"], float)
        check = {"job": job["name"]}
        if need_v:
            r = _vmax_tool(arm, table, job, tb)
            check["vmax_recheck"] = r.overshoot
            check["vmax_tool"] = r.v_max
            check["limiting_motor"] = r.limiting_name
            if "vmax_tool" in objs:
                values["vmax_tool"] = min(values.get("vmax_tool", math.inf), r.v_max)
            if motors is not None:
                mc = check_motors(arm, r.motion, motors, r.torque)
                check["motor_check"] = mc
                for m in mc:
                    if cons.get("continuous_torque") and m["rms_ratio"] > 1.0:
                        rec.update(status="infeasible", reason=(
                            f"{job['name']}: motor {m['motor']} continuous torque: RMS at V* is "
                            f"{m['rms_ratio']:.4g} x its continuous rating"))
                    elif cons.get("torque_speed") and m["curve_ratio"] > 1.0:
                        rec.update(status="infeasible", reason=(
                            f"{job['name']}: motor {m['motor']} torque-speed line exceeded "
                            f"{m['curve_ratio']:.4g} x at V*"))
        if "lap_time_optimal" in objs:
            from ..timeopt import time_optimal
            o = time_optimal(arm, table, torque_max=tb, grid=job["grid"],
                             redundancy=job["redundancy"], hold=job["hold"], elbow=job["elbow"])
            check["lap_recheck"] = o.overshoot
            if not o.overshoot <= LAP_RECHECK:
                raise RobotError(f"time-optimal lap not verified: the fine re-check exceeds the "
                                 f"bounds by {100 * o.overshoot:.3g} %")
            values["lap_time_optimal"] = max(values.get("lap_time_optimal", 0.0), o.lap_time)
        if "vmax_optimal" in objs:
            from ..planning import web_speed_of
            from ..redundancy import optimise_redundancy
            from ..redundancy.web import optimise_redundancy_web
            v0 = web_speed_of(arm, table, None)
            # on a moving web the seam is not closed in the robot's frame: Fourier tool angle
            method = "free" if table.path.closed and not v0 else "ipopt"
            bounds = tb if tb is not None else arm.torque_bounds()

            def optimise(t, **kw):
                return optimise_redundancy(arm, t, bounds, **{
                    "redundancy": "tool", "method": method, "elbow": job["elbow"], **kw})
            o = optimise_redundancy_web(arm, table, bounds, web_speed=v0, optimise=optimise,
                                        window=False)
            check["vmax_optimal_peak_ratio"] = o.peak_ratio
            values["vmax_optimal"] = min(values.get("vmax_optimal", math.inf), o.v_max)
        if "lap_free" in objs:
            o = _lap_free(arm, table, tb, job)
            check.update(o)
            values["lap_free"] = max(values.get("lap_free", 0.0), o["lap_free"])
        rec["checks"].append(check)
        if rec["status"] != "ok":
            return
    if "cycle_305mm" in objs:
        if not _cycle(arm, task.get("move"), cons, values, rec):
            return
    if task.get("pickplace") is not None and rec["status"] == "ok":
        if not _pickplace(arm, task["pickplace"], objs, cons, values, rec):
            return
    for k, v in values.items():
        if v is None or not math.isfinite(v):
            raise RobotError(f"objective {k} is not a finite number ({v})")
    rec["objectives"] = {k: float(values[k]) for k in objs}


def _fine_peak_ratio(arm, r, tb, per_interval=FREE_FINE_PER_INTERVAL):
    """max |T_i|/Tmax_i of the free-redundancy motion between its nodes: the angular
    accelerations are linear in time on each interval (the transcription's controls), so
    θ is cubic there; the torques are robopt.dynamics' of that exact motion."""
    from ..dynamics import inverse_dynamics
    h = np.diff(r.t)[:, None, None]
    s = np.linspace(0.0, 1.0, per_interval + 1)[None, :, None] * h      # (K, P+1, 1)
    a0, a1 = r.alpha[:-1, None, :], r.alpha[1:, None, :]
    w0, q0 = r.omega[:-1, None, :], r.theta[:-1, None, :]
    j = (a1 - a0) / h
    al = a0 + j * s
    om = w0 + a0 * s + j * s ** 2 / 2
    th = q0 + w0 * s + a0 * s ** 2 / 2 + j * s ** 3 / 6
    n = arm.n
    T = inverse_dynamics(arm, th.reshape(-1, n), om.reshape(-1, n), al.reshape(-1, n))
    return float(np.max(np.abs(T) / np.asarray(tb, float)))


def _lap_free(arm, table, tb, job) -> dict:
    """lap_free as ``robopt plan --min-time-free [--samples N] [--end E]`` prints it, accepted
    when IPOPT converged and the torques between the nodes (the exact piecewise-cubic motion)
    stay within 1 + ``free_recheck`` of the bounds (the transcription bounds them only at
    the nodes); else it is run once more on 2 (N − 1) + 1 nodes (at most 2001: the figure of
    ``--samples`` that many, recorded as ``lap_free_nodes``), and if that fails too the
    evaluation fails with the reason."""
    from ..freetime import min_time_free
    tol = job.get("free_recheck", 0.05)
    N = job["free_nodes"]
    for nodes in (N, min(2001, 2 * (N - 1) + 1)):
        r = min_time_free(arm, table.path, tb, nodes=nodes, end=job["free_end"],
                          resimulate=False)
        if not r.converged:
            raise RobotError(f"free-redundancy lap not converged on {nodes} nodes: IPOPT "
                             f"{r.message}")
        ratio = _fine_peak_ratio(arm, r, r.torque_max)
        if ratio <= 1.0 + tol:
            break
    else:
        raise RobotError(f"free-redundancy lap not verified: between the nodes the torques reach "
                         f"{ratio:.6g} x the bounds on {nodes} nodes (allowed 1 + {tol:g}, "
                         f"job.free_recheck); use more free_nodes")
    return {"lap_free": float(r.lap_time), "lap_free_fine_ratio": ratio, "lap_free_nodes": nodes,
            "lap_free_path_error": float(r.path_error_between)}


def _cycle(arm, mv, cons, values, rec) -> bool:
    """cycle_305mm as ``robopt move DESIGN --from X,Y --to X,Y --return`` prints it
    (``duration``); False if a stroke end is out of reach (with ``reach``)."""
    from ..errors import InputError
    from ..pickplace.optimal import check_move, point_move, reachable
    p0, p1 = np.asarray(mv["from"], float), np.asarray(mv["to"], float)
    if cons.get("reach", True):
        try:
            reachable(arm, p0, "move.from")
            reachable(arm, p1, "move.to")
        except InputError as exc:
            rec.update(status="infeasible", reason=f"305 mm stroke reach: {exc}")
            return False
    tm = mv["torque_max"]
    tm = arm.torque_bounds() if tm is None else np.asarray(tm, float)
    if tm is None:
        raise RobotError("cycle_305mm: the design does not bound every motor's torque")
    m = point_move(arm, p0, p1, tm, tool=mv["tool"], back=True, intervals=mv["intervals"],
                   max_starts=mv["starts"])
    ratio, lim, spd, _ = check_move(arm, m, tm)
    values["cycle_305mm"] = float(m.T)
    rec["checks"].append({"job": "move", "cycle_peak_ratio": ratio, "cycle_speed_ratio": spd,
                          "cycle_joint_limit_excess": lim, "cycle_start_class": m.start_class})
    return True


def _pickplace(arm, pp, objs, cons, values, rec) -> bool:
    """The pick & place objectives, as ``robopt pickplace`` computes them; False if infeasible."""
    from ..errors import InputError
    from ..pickplace.scenario import check_geometry
    from ..pickplace.station import Station, max_sustained_reject_rate
    sc = pp["scenario"]
    tb = arm.torque_bounds()
    sc = sc.with_(arm=arm, torque_max=sc.torque_max if tb is None else tb)
    if cons.get("reach", True):
        try:
            check_geometry(sc)
        except InputError as exc:
            rec.update(status="infeasible", reason=f"pick & place reach: {exc}")
            return False
    st = Station(sc)
    check = {"job": "pickplace"}
    if "cycle_time_mean" in objs:
        res = st.run(pp["products"], sc.seed, None, None, keep=False)
        values["cycle_time_mean"] = res.cycle_time_mean
        check.update(missed=res.missed, rejects=res.rejects)
    if "reject_rate" in objs:
        sust = max_sustained_reject_rate(sc, pp["search_products"], sc.seed, station=st)
        values["reject_rate"] = sust["rate"]
        check["reject_probability"] = sust["probability"]
    rec["checks"].append(check)
    return True
