"""What the web jobs run: thin wrappers around the package's public API.

No physics here — each function resolves validated inputs, calls robopt's own
functions (synthesize, simulate/analyse, max_speed, time_optimal,
ramped_motion, the pick & place Station), and stores the run in the project
store exactly as the CLI would (kind, design, path, params, result, CPU times,
summary).  The series the slides draw (``anim``: times and joint positions)
come from :func:`robopt.kinematics.joint_positions`.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from ..analysis import analyse, to_dict
from ..errors import InputError
from ..kinematics import joint_positions
from ..model import Arm, arm_from_dict, arm_to_dict
from ..paths import ArcLengthTable, Polyline, SplinePath, path_from_dict, points_from_json_data
from ..records import RUN_KINDS, synthesis_record
from ..planning import actuator_sizing, max_speed, motor_names, path_torques
from ..simulate import simulate
from ..store import Store
from ..synthesis import synthesize, thesis_guess
from ..timeopt import ramped_motion, time_optimal

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
ANIM_FRAMES = 241  # samples of the animation series per run


# ----------------------------------------------------------------------------- inputs
def build_arm(design: dict, source: str = "design") -> Arm:
    if not isinstance(design, dict):
        raise InputError("design", type(design).__name__, "must be a JSON object (the design file's tables)", source)
    return arm_from_dict(design, source=source)


def build_path(data: dict, source: str = "path"):
    """A Path from a path dict (docs/paths.md, no file references) or a sketch
    ``{"polylines": [[[x, y], ...], ...], "curve": "spline"|"polyline"}``."""
    if not isinstance(data, dict):
        raise InputError("path", type(data).__name__, "must be a JSON object", source)
    if "polylines" in data:
        extra = set(data) - {"polylines", "curve", "name", "frame", "scale", "grid", "units"}
        if extra:
            raise InputError(sorted(extra)[0], data[sorted(extra)[0]],
                             "unknown key of a sketch; allowed: polylines, curve, name, frame, scale, grid, units",
                             source)
        pts = points_from_json_data({"polylines": data["polylines"]}, source=source)
        curve = data.get("curve", "spline")
        if curve not in ("spline", "polyline"):
            raise InputError("curve", curve, "must be 'spline' or 'polyline'", source)
        common = {k: data[k] for k in ("name", "frame") if k in data}
        cls = SplinePath if curve == "spline" else Polyline
        return cls(pts, **common)
    return path_from_dict(data, source=source, allow_files=False)


def preview(path, samples: int = 201) -> dict:
    table = ArcLengthTable(path)
    pts = path.sample(samples)
    return {"points": pts, "length": float(table.total), "closed": bool(path.closed),
            "start": path.start, "end": path.end, "frame": path.frame, "dict": path.to_dict()}


def torque_vector(value, arm: Arm, field: str = "torque_max", required: bool = False):
    if value is None:
        tb = arm.torque_bounds()
        if tb is None and required:
            raise InputError(field, None, "is required: the design does not give torque_max for every link",
                             "request")
        return tb
    vals = value if isinstance(value, list) else [value]
    if len(vals) not in (1, arm.n):
        raise InputError(field, value, f"needs 1 or {arm.n} numbers", "request")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InputError(field, value, "values must be finite numbers > 0", "request")
    return np.array(vals * arm.n if len(vals) == 1 else vals, dtype=float)


def hold_vector(value, arm: Arm):
    if value is None:
        return None
    vals = value if isinstance(value, list) else [value]
    if len(vals) not in (1, max(arm.n - 2, 1)):
        raise InputError("hold_deg", value, f"needs 1 or {max(arm.n - 2, 1)} angles (degrees)", "request")
    return np.radians(np.asarray(vals, dtype=float))


# ----------------------------------------------------------------------------- outputs
def anim_series(arm: Arm, t, theta) -> dict:
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if t.size > ANIM_FRAMES:
        idx = np.unique(np.linspace(0, t.size - 1, ANIM_FRAMES).round().astype(int))
        t, theta = t[idx], theta[idx]
    return {"t": t, "joints": joint_positions(arm, theta), "web_speed": arm.web_speed,
            "reach": arm.reach}


def _save(store: Store, kind, arm, design_name, path, path_name, params, result, cpu, summary):
    did = store.save_design(design_name or arm.name or "web design", arm_to_dict(arm))
    pid = None
    if path is not None:
        pid = store.save_path(path_name or getattr(path, "name", None) or "web path", path_data(path))
    rid = store.start_run(kind, did, pid, params, label="web")
    store.finish_run(rid, result, cpu, summary)
    return rid


def path_data(path) -> dict:
    d = path.to_dict()
    return d


# ----------------------------------------------------------------------------- jobs
def run_synthesis(job, store: Store, arm: Arm, path, p: dict, names: dict):
    guess = p.get("guess")
    if guess == "thesis":
        guess = thesis_guess(arm.n, p.get("terms") or 1)
    elif guess == "auto" or guess is None:
        guess = None
    t0, c0 = time.perf_counter(), time.process_time()
    r = synthesize(arm, path, segments=p.get("segments", 20), terms=p.get("terms"), guess=guess,
                   speed=p.get("speed"), starts=p.get("starts", 3), seed=p.get("seed", 0),
                   torque_max=p.get("torque_max"), end_point=p.get("end_exact", False),
                   polish=p.get("polish", False), progress=job.report)
    c1 = time.process_time()
    job.check()
    arm0 = r.arm
    sim = simulate(arm0, r.torque_model(), t_end=float(r.times[-1]), samples=201)
    res = analyse(arm0, sim)
    c2 = time.process_time()
    syn = synthesis_record(r, arm, names.get("path") or "web", p.get("segments", 20), r.terms)
    m = min(len(r.generated), len(r.desired))
    syn["point_errors"] = np.linalg.norm(np.asarray(r.generated[:m]) - np.asarray(r.desired[:m]), axis=1)
    model = ({"type": "strokes", "pieces": r.pieces} if r.pieces else {"type": "fourier", "x": list(r.x)})
    data = to_dict(res, {"design": arm_to_dict(arm0), "torque_model": model,
                         "synthesis": syn,
                         "cpu_seconds": {"synthesis": c1 - c0, "analysis": c2 - c1}})
    data["anim"] = anim_series(arm0, sim.t, sim.theta)
    data["anim"]["desired"] = r.desired
    data["anim"]["ee"] = data["ee"]
    data["anim"]["ee_t"] = sim.t
    data["anim"]["desired_on_web"] = path.frame == "web"
    summary = {"structural_error": r.structural_error, "initial_error": r.initial_error,
               "converged": r.converged, "lap_time": float(r.times[-1]), "message": r.message,
               "position_rms": r.position_rms, "wall_seconds": time.perf_counter() - t0,
               "terms": r.terms, "terms_tried": r.terms_tried}
    rid = _save(store, RUN_KINDS["synthesize"], arm, names.get("design"), path, names.get("path"),
                {**{k: v for k, v in p.items() if k != "torque_max"}, "source": "web"}, data,
                {"synthesis": c1 - c0, "analysis": c2 - c1}, summary)
    return rid, summary


def _motion_data(arm, table, motion, torque, tb, method, overshoot, extra=None):
    T, ne = path_torques(arm, motion, pins=True)
    if torque is None:
        torque = T
    u = arm.unit_names
    within = None if (tb is None or overshoot is None) else bool(overshoot <= 0.005)
    data = {
        "method": method, "lap_time": float(motion.t[-1] - motion.t[0]),
        "path_length": float(table.total), "t": motion.t, "s": motion.s,
        "theta_deg": np.degrees(motion.theta), "omega": motion.omega, "alpha": motion.alpha,
        "torque": torque, "torque_names": motor_names(arm.n), "pin_force": ne.pin_force,
        "ee": motion.points, "torque_max": None if tb is None else np.asarray(tb).tolist(),
        "peak_torque": np.abs(torque).max(axis=0), "overshoot": overshoot, "within_bounds": within,
        "sizing": actuator_sizing(arm, motion, torque), "hold_deg": np.degrees(motion.ik.hold),
        "elbow": motion.ik.elbow, "frame": table.path.frame, "web_speed": motion.web_speed,
        "design": arm_to_dict(arm),
        "units": {"length": u["length"], "speed": u["speed"], "time": "s", "torque": u["torque"],
                  "force": u["force"], "power": u["power"], "angle": "deg"},
    }
    data.update(extra or {})
    data["anim"] = anim_series(arm, motion.t, motion.theta)
    # the desired curve as report.animation.desired_curve reads it: its points at t = 0 and whether
    # they are on the fabric (frame "web") — the page's animation moves them with the web then
    data["anim"]["desired"] = table.path.sample(201)
    data["anim"]["desired_on_web"] = table.path.frame == "web"
    data["anim"]["ee"] = motion.points
    data["anim"]["ee_t"] = motion.t
    return data


def run_plan(job, store: Store, arm: Arm, path, p: dict, names: dict):
    table = ArcLengthTable(path)
    kw = dict(redundancy=p.get("redundancy", "tool"), hold=hold_vector(p.get("hold_deg"), arm),
              elbow=p.get("elbow"))
    c0 = time.process_time()
    extra = None
    if p.get("mode", "time_optimal") == "time_optimal" and path.frame == "web" and arm.web_speed:
        # the moving web: the (s, t) planner (robopt.webtime); every figure from its fine check
        from types import SimpleNamespace
        from ..planning import Motion
        from ..webtime import web_time_optimal
        tb = torque_vector(p.get("torque_max"), arm, required=True)
        # start and end at rest on the web, as `robopt plan --time-optimal` on a moving web
        r = web_time_optimal(arm, table, torque_max=tb, grid=p.get("samples") or 201,
                             start="web", end="web", **kw)
        m = r.motion
        motion = Motion(m["t"], m["s"], float("nan"), r.web_speed, m["ee"], m["theta"],
                        m["omega"], m["alpha"], SimpleNamespace(hold=r.hold, elbow=r.elbow))
        torque, method, overshoot = m["torque"], r.method, r.peak_ratio - 1.0
        extra = {"ee_rel": m["ee_rel"], "start": r.start, "end": r.end,
                 "peak_ratio": r.peak_ratio, "bounds_scale": r.scale}
    elif p.get("mode", "time_optimal") == "time_optimal":
        tb = torque_vector(p.get("torque_max"), arm, required=True)
        r = time_optimal(arm, table, torque_max=tb, grid=p.get("samples") or 201, **kw)
        # the verified (fine-check) motion, not the solver's grid (issue #10)
        motion, torque = r.fine_motion, r.fine_motion_torque
        method, overshoot = r.method, r.overshoot
        extra = {"peak_ratio": r.peak_ratio, "bounds_scale": r.scale}
    else:
        V = p.get("speed")
        if V is None:
            raise InputError("speed", None, "is required for mode 'speed'", "request")
        ramp = p.get("ramp") or 0.0
        if ramp > 0.5 * table.total:
            raise InputError("ramp", ramp, f"must be from 0 to half the path length ({0.5 * table.total:.6g})",
                             "request")
        tb = torque_vector(p.get("torque_max"), arm)
        N = p.get("samples") or 201
        motion = ramped_motion(arm, table, V, ramp=ramp, samples=N, **kw)
        torque = None
        method = f"constant speed {V:g}" + (f", quintic ramps of {ramp:g}" if ramp else "")
        overshoot = None
        if tb is not None:
            kw["elbow"] = motion.ik.elbow
            fine = ramped_motion(arm, table, V, ramp=ramp, samples=4 * (N - 1) + 1, **kw)
            overshoot = float((np.abs(path_torques(arm, fine)) / tb).max() - 1.0)
    job.check()
    data = _motion_data(arm, table, motion, torque, tb, method, overshoot, extra)
    cpu = {"plan": time.process_time() - c0}
    summary = {"lap_time": data["lap_time"], "method": method, "within_bounds": data["within_bounds"],
               "peak_torque": data["peak_torque"].tolist()}
    rid = _save(store, "plan", arm, names.get("design"), path, names.get("path"), p, data, cpu, summary)
    return rid, summary


def run_maxspeed(job, store: Store, arm: Arm, path, p: dict, names: dict):
    table = ArcLengthTable(path)
    tb = torque_vector(p.get("torque_max"), arm, required=True)
    c0 = time.process_time()
    r = max_speed(arm, table, torque_max=tb, samples=p.get("samples") or 201,
                  redundancy=p.get("redundancy", "tool"), hold=hold_vector(p.get("hold_deg"), arm),
                  elbow=p.get("elbow"))
    job.check()
    extra = {"v_max": r.v_max, "limiting_motor": {"name": r.limiting_name, "index": r.limiting_motor,
                                                  "kind": r.limit_kind},
             "limiting_s": r.limiting_s, "limiting_point": r.limiting_point, "overshoot_4x": r.overshoot,
             "peak_ratio": r.peak_ratio,
             "window": None if r.window is None else list(r.window), "window_limits": r.window_limits}
    data = _motion_data(arm, table, r.motion, r.torque, tb, r.method, None, extra)
    summary = {"v_max": r.v_max, "limiting_motor": r.limiting_name, "limit_kind": r.limit_kind,
               "lap_time": r.lap_time}
    rid = _save(store, "maxspeed", arm, names.get("design"), path, names.get("path"), p, data,
                {"maxspeed": time.process_time() - c0}, summary)
    return rid, summary


# -- pick & place -------------------------------------------------------------------
def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if isinstance(v, int) else repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise InputError("design", type(v).__name__, "values must be numbers, strings or lists", "request")


def design_toml(d: dict) -> str:
    """TOML text of a validated design dict (arm_to_dict's layout)."""
    lines = []
    for k, v in d.items():
        if not isinstance(v, (dict, list)) or (isinstance(v, list) and not any(isinstance(x, dict) for x in v)):
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in d.items():
        if isinstance(v, list) and any(isinstance(x, dict) for x in v):
            for item in v:
                lines.append(f"[[{k}]]")
                lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in item.items()]
        elif isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def build_scenario(scenario: dict, arm: Arm):
    """A validated Scenario from the scenario's tables and a design (no file names from the client)."""
    from ..pickplace.scenario import scenario_from_dict
    if not isinstance(scenario, dict):
        raise InputError("scenario", type(scenario).__name__, "must be a JSON object", "scenario")
    data = {k: v for k, v in scenario.items() if k != "design"}
    with tempfile.TemporaryDirectory(prefix="robopt-web-") as tmp:
        (Path(tmp) / "design.toml").write_text(design_toml(arm_to_dict(arm)), encoding="utf-8")
        return scenario_from_dict({**data, "design": "design.toml"}, "scenario", base=Path(tmp))


def run_pickplace(job, store: Store, arm: Arm, scenario: dict, p: dict, names: dict):
    from ..pickplace.station import Station
    sc = build_scenario(scenario, arm)
    c0 = time.process_time()
    st = Station(sc)
    products = p.get("products") or min(sc.products, 200)
    res = st.run(products, p.get("seed"), p.get("reject_probability"), p.get("policy"), keep=True)
    job.check()
    summary = res.summary()
    # the event log the slide animates: every catch with its moves sampled in joint space
    catches, ts, qs = [], [], []
    for c in res.catches:
        t_ge = c.t_grasp + sc.grasp_dwell
        segs = [("intercept", c.t_start, c.intercept), ("carry", t_ge, c.carry)]
        if c.ret is not None:
            segs.append(("return", c.t_release_end, c.ret))
        for name, t0, mv in segs:
            tt, q, *_ = mv.grid(25)
            ts.append(tt + t0)
            qs.append(q)
        catches.append({"product": c.index, "t_start": c.t_start, "t_grasp": c.t_grasp,
                        "t_grasp_end": t_ge, "t_release_start": t_ge + c.carry.T,
                        "t_release_end": c.t_release_end, "grasp_y": c.grasp_y, "belt_speed": c.speed,
                        "cycle_time": c.cycle_time})
    S_all, flags = st.stream(products, sc.seed if p.get("seed") is None else p["seed"],
                             sc.reject_probability if p.get("reject_probability") is None
                             else p["reject_probability"])
    arm_path = None
    if ts:
        t = np.concatenate(ts)
        q = np.concatenate(qs)
        arm_path = {"t": t, "joints": joint_positions(sc.arm, q)}
    home = joint_positions(sc.arm, st.home.q[None, :])[0]
    data = {"summary": summary, "catches": catches,
            "missed_list": [{"product": k, "reason": r} for k, r in res.missed_list],
            "products": {"S": S_all, "reject": flags.astype(bool)},
            "belt": {"x": sc.belt.x, "direction": sc.belt.direction, "work_area": [sc.belt.y_lo, sc.belt.y_hi],
                     "detect_y": sc.detect_y, "speed": sc.speed,
                     "segments": [list(s) for s in res.belt.segments] if res.belt else []},
            "place": {"kind": sc.place_kind, "position": sc.place, "velocity": sc.place_velocity},
            "grasp_dwell": sc.grasp_dwell, "release_dwell": sc.release_dwell,
            "arm_path": arm_path, "home_joints": home, "reach": sc.arm.reach,
            "design": arm_to_dict(sc.arm), "scenario": {k: v for k, v in scenario.items() if k != "design"},
            "units": {"time": "s", "length": sc.arm.unit_names["length"]}}
    sid = store.save_scenario(names.get("scenario") or "web scenario", data["scenario"])
    did = store.save_design(names.get("design") or sc.arm.name or "web design", arm_to_dict(sc.arm))
    rid = store.start_run("pickplace", did, None, p, scenario_id=sid, label="web")
    store.finish_run(rid, data, {"pickplace": time.process_time() - c0},
                     {k: summary[k] for k in ("products", "rejects", "caught", "missed", "throughput",
                                              "utilisation")})
    return rid, summary


# ----------------------------------------------------------------------------- in a worker process
JOBS = {"synthesize": run_synthesis, "plan": run_plan, "maxspeed": run_maxspeed, "pickplace": run_pickplace}


def execute(job, store_path: str, kind: str, design: dict, path, params: dict, names: dict):
    """A job's whole work, in its worker process: rebuild the inputs (validated by the
    server at submission; plain dicts cross the process boundary), run, store the run."""
    if kind == "animation":
        from .media import run_animation_job
        return run_animation_job(job, store_path, params["run_id"])
    if kind == "study":
        from .studies import run_study_job
        return run_study_job(job, store_path, design, path, params, names)
    arm = build_arm(design)
    target = path if kind == "pickplace" else build_path(path)
    store = Store(store_path)
    try:
        return JOBS[kind](job, store, arm, target, params, names)
    finally:
        close = getattr(store, "close", None)
        if callable(close):
            close()


# ----------------------------------------------------------------------------- examples
def examples() -> dict:
    """The thesis design and paths, and the pick & place scenario, for the page's menus."""
    from ..model import read_toml, thesis_arm
    out = {"designs": {}, "paths": {}, "scenarios": {}, "studies": {}}
    try:
        out["designs"]["thesis-1984"] = read_toml(EXAMPLES / "thesis-1984.toml")
        out["designs"]["pickplace-arm"] = read_toml(EXAMPLES / "pickplace-arm.toml")
        for f in sorted((EXAMPLES / "paths").glob("*.toml")):
            d = read_toml(f)
            if "file" not in d:
                out["paths"][f.stem] = d
        sc = read_toml(EXAMPLES / "pickplace.toml")
        sc.pop("design", None)
        out["scenarios"]["pickplace"] = sc
        out["studies"] = {"study": (EXAMPLES / "study.toml").read_text(encoding="utf-8")}
    except InputError:
        pass
    if not out["designs"]:
        out["designs"]["thesis-1984"] = arm_to_dict(thesis_arm())
    if not out["paths"]:
        out["paths"]["ellipse"] = {"name": "thesis ellipse (tables 4-5)", "type": "ellipse",
                                   "center": [2.65, 0.0], "axes": [0.85, 0.7], "start_deg": 0.0,
                                   "sweep_deg": 360.0}
    return out
