"""robopt plan: the exact motion along a path — ramped constant speed or time-optimal.

``--speed V`` times the path at constant speed V relative to the web, with
optional smooth ramps from and to rest (``--ramp S``: distance of each ramp);
``--time-optimal`` gives the fastest rest-to-rest profile under the motor
torque bounds (TOPP-RA on the exact path, torques re-checked between grid
points); ``--min-time-free`` (redundancy free, another module) when built in.
Output: joint motion, motor torques, pin forces, end-effector points, lap time
and actuator sizing.  Units: the design file's; angles on the command line in
degrees, absolute.  Exit 0 ok, 1 the path is unreachable or singular, no
profile is feasible, or (``--speed``) the motion exceeds the torque bounds;
2 bad input.
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import InputError
from ..model import load_arm
from ..paths import ArcLengthTable, load_path
from ..planning import (DEFAULT_SAMPLES, Motor, actuator_sizing, check_motors, motor_names,
                        path_torques)
from ..timeopt import DEFAULT_GRID, RAMP_SHAPES, ramped_motion, time_optimal
from .common import elbow_value, emit_json, parse_floats, torque_bounds_option
from .runs import add_record_option, record_run

NAME = "plan"
HELP = ("Exact motion along a path: constant speed with smooth ramps from and to rest, or the "
        "time-optimal rest-to-rest profile under motor torque bounds; torques, pin forces, lap "
        "time, sizing. Units: the design file's.")
EXAMPLE = ("robopt plan examples/thesis-1984.toml --path examples/paths/ellipse.toml "
           "--time-optimal --torque-max 20,20,20 --redundancy tool --hold-deg 0")

#: Re-check refinement of a constant-speed plan against the torque bounds.
SPEED_CHECK = 4


def register(p):
    p.add_argument("design", help="design file (TOML, see docs/design-file.md)")
    p.add_argument("--path", required=True, metavar="PATH.toml",
                   help="desired path (TOML, see docs/paths.md); frame 'web' moves with the web")
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--speed", metavar="V",
                      help="constant speed along the path relative to the web, length/s")
    mode.add_argument("--time-optimal", action="store_true",
                      help="fastest rest-to-rest profile under the torque bounds (held angles)")
    mode.add_argument("--min-time-free", action="store_true",
                      help="fastest motion with the redundancy left free (if built in)")
    p.add_argument("--torque-max", metavar="T1,T2,...",
                   help="|T| bound per motor (one value for all, or one per motor), torque unit; "
                        "default: each link's torque_max in the design (required for "
                        "--time-optimal if the design has none)")
    p.add_argument("--redundancy", choices=("tool", "first"), default="tool",
                   help="which angles are held: 'tool' the last n-2 links (tool orientation), "
                        "'first' the first n-2 links (default tool)")
    p.add_argument("--hold-deg", metavar="A[,B...]",
                   help="held absolute angle(s), degrees (default: the design's initial angles)")
    p.add_argument("--elbow", type=elbow_value, default=None, metavar="1|-1",
                   help="branch of the solved pair (default: nearest the initial configuration)")
    p.add_argument("--ramp", metavar="S", default=None,
                   help="with --speed: distance of each ramp from and to rest, length unit "
                        "(default 0: constant speed from the start)")
    p.add_argument("--ramp-shape", choices=RAMP_SHAPES, default="quintic",
                   help="speed blend of the ramps (default quintic)")
    p.add_argument("--samples", type=int, default=None,
                   help=f"samples: times for --speed (default {DEFAULT_SAMPLES}), grid points for "
                        f"--time-optimal (default {DEFAULT_GRID})")
    p.add_argument("--motor", metavar="PEAK,CONT,NOLOAD[;...]", default=None,
                   help="check a motor: peak torque, continuous (RMS) torque, no-load joint speed "
                        "(rad/s) — one triple for every joint or one per joint separated by ';'")
    p.add_argument("--band", metavar="D", default=None,
                   help="--min-time-free: the end effector may stray up to D (length) from the path")
    p.add_argument("--start", choices=("web", "rest"), default=None,
                   help="--time-optimal / --min-time-free: 'web' at rest relative to the fabric "
                        "(the tip moving with the web; default on a moving web), 'rest' at rest "
                        "in the robot's frame (default otherwise); see docs/moving-web.md")
    p.add_argument("--end", choices=("free", "rest", "web", "periodic"), default=None,
                   help="--min-time-free: 'free' (default), 'rest' or 'web'; --time-optimal: "
                        "'rest' (default; 'web' on a moving web), 'web', 'free' or 'periodic' "
                        "(closed paths: end path speed = start's)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


def _positive(text, option):
    v = parse_floats(text, option, count=1)[0]
    if v <= 0:
        raise InputError(option, text, "must be > 0", "command line")
    return v


def _torque_max(args, arm, required):
    return torque_bounds_option(args.torque_max, arm, required=required, design=args.design)


def _hold(args, arm):
    if args.hold_deg is None:
        return None
    h = parse_floats(args.hold_deg, "--hold-deg")
    if len(h) not in (1, arm.n - 2):
        raise InputError("--hold-deg", args.hold_deg,
                         (f"needs 1 or {arm.n - 2} angles (degrees)" if arm.n > 3 else "needs 1 angle (degrees)"), "command line")
    return np.radians(h)


def _min_time_free(args, arm, table, tb) -> int:
    """--min-time-free: every joint free (robopt.freetime, CasADi + IPOPT)."""
    from ..freetime import min_time_free
    from ..planning import Motion
    band = 0.0 if args.band is None else parse_floats(args.band, "--band", count=1)[0]
    if band < 0:
        raise InputError("--band", args.band, "must be >= 0 (a length)", "command line")
    nodes = args.samples or 201
    if not 11 <= nodes <= 2001:
        raise InputError("--samples", nodes, "must be from 11 to 2001 nodes for --min-time-free",
                         "command line")
    end = args.end or "free"
    if end == "periodic":
        raise InputError("--end", end, "--min-time-free takes free, rest or web", "command line")
    from ..freetime import VERIFY_POINTS as RESIM_POINTS
    # re-simulated with the exact torques of the returned (piecewise-cubic) motion, the same
    # points per interval as the torque check: node torques alone, linearly interpolated,
    # drift up to mm on a fast seam (4e-3 ft against 1.6e-5 on a figure-eight at 0.95 s)
    r = min_time_free(arm, table.path, tb, nodes=nodes, band=band, end=end, start=args.start,
                      resim_refine=RESIM_POINTS)
    # a Motion for the sizing (no held angle: ik is None)
    motion = Motion(r.t, r.u, float("nan"), 0.0, r.ee, r.theta, r.omega, r.alpha, None)
    T, ne = path_torques(arm, motion, pins=True)
    # peaks and sizing of the verified motion: the piecewise-cubic motion between the nodes
    from ..freetime import VERIFY_POINTS
    m = r.motion
    fine = Motion(m["t"], m["s"], float("nan"), 0.0, None, m["theta"], m["omega"], m["alpha"],
                  None)
    Tf = m["torque"]
    u = arm.unit_names
    data = {
        "method": f"free-redundancy minimum time (direct transcription, {r.nodes} nodes, "
                  f"start {r.start}, end {r.end}" + (f", band {band:g}" if band else "")
                  + (f", web {r.web_speed:g} {arm.unit_names['speed']}" if r.web_speed else "")
                  + ")",
        "lap_time": r.lap_time, "path_length": float(table.total),
        "t": r.t, "u": r.u, "theta_deg": np.degrees(r.theta), "omega": r.omega, "alpha": r.alpha,
        "torque": r.torque, "pin_force": ne.pin_force, "ee": r.ee, "motors": motor_names(arm.n),
        "torque_max": np.asarray(tb).tolist(), "peak_torque": np.abs(Tf).max(axis=0),
        "peak_ratio": r.peak_ratio, "peak_ratio_nodes": r.peak_ratio_nodes,
        "bounds_scale": r.bounds_scale, "sizing": actuator_sizing(arm, fine, Tf),
        "path_error_max": r.path_error_max, "path_error_between": r.path_error_between,
        "resim_error_max": r.resim_error_max, "resim_points": RESIM_POINTS, "band": band, "end": r.end, "start": r.start,
        "web_speed": r.web_speed, "ee_rel": r.ee_rel,
        "guesses": [{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                     for k, v in g.items()} for g in r.guesses],
        "best_guess": r.best_guess, "converged": r.converged,
        "message": r.message, "seconds_build": r.seconds_build, "seconds_solve": r.seconds_solve,
        "samples": int(r.t.size),
        "units": {"length": u["length"], "time": u["time"], "torque": u["torque"],
                  "force": u["force"], "power": u["power"], "angle": "deg", "omega": "rad/s",
                  "alpha": "rad/s^2"},
    }
    code = 0 if r.converged else 1
    _record(args, arm, table, data)
    if args.json:
        emit_json(data)
        return code
    lines = [f"robopt plan: {arm.name or args.design} on {table.path.name or args.path}",
             f"  method    : {data['method']}",
             f"  lap time  = {r.lap_time:.6g} s  (best of {len(r.guesses)} starts: {r.best_guess})",
             f"  peak |T|  = {', '.join(f'{v:.4g}' for v in data['peak_torque'])} {u['torque']}"
             f" (the whole motion, {VERIFY_POINTS} points per node interval); max |T|/Tmax = "
             f"{r.peak_ratio:.6f}" + (f"; node bounds tightened x{r.bounds_scale:.5f} for it"
                                      if r.bounds_scale < 1 else ""),
             f"  distance from the path: nodes {r.path_error_max:.2e}, between nodes "
             f"{r.path_error_between:.2e}, open-loop re-simulation {r.resim_error_max:.2e} {u['length']} "
             f"(the motion's torques at {RESIM_POINTS} points per interval)",
             f"  CasADi build {r.seconds_build:.2f} s, IPOPT {r.seconds_solve:.2f} s; {r.message}"]
    for g in r.guesses:
        lap = g.get("lap_time")
        ok = lap is not None and np.isfinite(lap)
        lines.append(f"    start {g['label']}: {g['status']}" + (f", lap {lap:.4g} s" if ok else ""))
    sys.stdout.write("\n".join(lines) + "\n")
    return code


def _web_time_optimal(args, arm, table, tb, hold) -> int:
    """--time-optimal on a moving web, or with other start/end states (robopt.webtime)."""
    from ..planning import Motion
    from ..webtime import DEFAULT_GRID as WEB_GRID, web_time_optimal
    moving = table.path.frame == "web" and bool(arm.web_speed)
    start = args.start or ("web" if moving else "rest")
    end = args.end or ("web" if moving else "rest")
    grid = args.samples or WEB_GRID
    if not 3 <= grid <= 5000:
        raise InputError("--samples", grid, "must be from 3 to 5000 grid points for "
                         "--time-optimal on a moving web", "command line")
    r = web_time_optimal(arm, table, torque_max=tb, grid=grid, redundancy=args.redundancy,
                         hold=hold, elbow=args.elbow, start=start, end=end)
    m = r.motion
    motion = Motion(m["t"], m["s"], float("nan"), r.web_speed, m["ee"], m["theta"], m["omega"],
                    m["alpha"], None)
    T, ne = path_torques(arm, motion, pins=True)
    sizing = actuator_sizing(arm, motion, m["torque"])
    motor_check = _motor_check(args, arm, motion, m["torque"])
    u = arm.unit_names
    data = {**r.to_dict(), "method": r.method, "path_length": float(table.total),
            "pin_force": ne.pin_force, "motors": motor_names(arm.n),
            "peak_torque": r.torque_peak, "sizing": sizing, "sdot": m["sd"],
            "samples": int(m["t"].size), "frame": table.path.frame,
            "units": {"length": u["length"], "speed": u["speed"], "time": u["time"],
                      "torque": u["torque"], "force": u["force"], "power": u["power"],
                      "angle": "deg", "omega": "rad/s", "alpha": "rad/s^2"}}
    code = 0
    if motor_check is not None:
        data["motor_check"] = motor_check
        if not all(mc["ok"] for mc in motor_check):
            code = 1
    _record(args, arm, table, data)
    if args.json:
        emit_json(data)
        return code
    tu = u["torque"]
    lines = [f"robopt plan: {arm.name or args.design} on {table.path.name or args.path}",
             f"  path length {table.total:.6g} {u['length']} ({table.path.frame} frame, web "
             f"{r.web_speed:g} {u['speed']}); start {start}, end {end}",
             f"  method    : {r.method}",
             f"  lap time  = {r.lap_time:.6g} {u['time']}",
             f"  peak |T|  = {', '.join(f'{v:.4g}' for v in r.torque_peak)} {tu} (from the fine "
             f"check; max |T|/Tmax = {r.peak_ratio:.6f})"]
    if r.scale < 1:
        lines.append(f"  bounds tightened by a factor {r.scale:.6g} in the solve so that they hold "
                     f"between grid points")
    lines += ["", f"  {'motor':6s} {'Tmax':>10s} {'peak |T|':>10s} {'RMS T':>10s} "
              f"{'peak |w|':>10s} {'peak |P|':>10s}"]
    for i, name in enumerate(sizing["motor"]):
        lines.append(f"  {name:6s} {tb[i]:10.4g} {sizing['peak_torque'][i]:10.4g} "
                     f"{sizing['rms_torque'][i]:10.4g} {sizing['peak_speed'][i]:10.4g} "
                     f"{sizing['peak_power'][i]:10.4g}")
    lines.append(f"  (torque {tu}, joint speed rad/s, power {u['power']})")
    sys.stdout.write("\n".join(lines) + "\n")
    return code


def run(args) -> int:
    arm = load_arm(args.design)
    if arm.n < 3:
        raise InputError("link", arm.n, "plan needs at least 3 links", args.design)
    table = ArcLengthTable(load_path(args.path))
    hold = _hold(args, arm)
    if args.samples is not None and not 2 <= args.samples <= 100_000:
        raise InputError("--samples", args.samples, "must be from 2 to 100000", "command line")
    if args.ramp is not None and args.speed is None:
        raise InputError("--ramp", args.ramp, "applies only with --speed", "command line")
    kw = dict(redundancy=args.redundancy, hold=hold, elbow=args.elbow)
    overshoot = None
    topt = None  # the time-optimal result: its figures come from its fine check
    if args.min_time_free:
        return _min_time_free(args, arm, table, _torque_max(args, arm, True))
    if args.band is not None:
        raise InputError("--band", args.band, "applies only with --min-time-free",
                         "command line")
    if (args.start or args.end) and not args.time_optimal:
        raise InputError("--start" if args.start else "--end", args.start or args.end,
                         "applies only with --time-optimal or --min-time-free", "command line")
    moving = table.path.frame == "web" and bool(arm.web_speed)
    if args.time_optimal and (moving or (args.start or "rest") != "rest"
                              or (args.end or "rest") != "rest"):
        return _web_time_optimal(args, arm, table, _torque_max(args, arm, True), hold)
    if args.time_optimal:
        tb = _torque_max(args, arm, True)
        grid = args.samples or DEFAULT_GRID
        if grid < 3:
            raise InputError("--samples", args.samples, "needs at least 3 grid points for "
                             "--time-optimal", "command line")
        try:
            r = time_optimal(arm, table, torque_max=tb, grid=grid, **kw)
        except InputError as exc:
            if exc.field == "path.frame":
                raise InputError("--time-optimal", args.path, exc.allowed, "command line") from None
            raise
        motion, torque, method, overshoot = r.motion, r.torque, r.method, r.overshoot
        topt = r
    else:
        V = _positive(args.speed, "--speed")
        ramp = 0.0 if args.ramp is None else parse_floats(args.ramp, "--ramp", count=1)[0]
        if ramp < 0 or ramp > 0.5 * table.total:
            raise InputError("--ramp", args.ramp, f"must be from 0 to half the path length "
                             f"({0.5 * table.total:.6g})", "command line")
        tb = _torque_max(args, arm, False)
        N = args.samples or DEFAULT_SAMPLES
        motion = ramped_motion(arm, table, V, ramp=ramp, shape=args.ramp_shape, samples=N, **kw)
        torque = path_torques(arm, motion)
        kw["elbow"] = motion.ik.elbow
        method = (f"constant speed {V:g}" + (f", {args.ramp_shape} ramps of {ramp:g} from and to "
                                             "rest" if ramp > 0 else ""))
        if tb is not None:
            fine = ramped_motion(arm, table, V, ramp=ramp, shape=args.ramp_shape,
                                 samples=SPEED_CHECK * (N - 1) + 1, **kw)
            overshoot = float((np.abs(path_torques(arm, fine)) / tb).max() - 1.0)
    T, ne = path_torques(arm, motion, pins=True)
    if torque is None:
        torque = T
    if topt is not None:  # sizing, peaks and motor checks from the verified (fine) motion
        sizing, peak = topt.sizing, np.asarray(topt.peak_torque)
        motor_check = _motor_check(args, arm, topt.fine_motion, topt.fine_motion_torque)
        peak_pin = np.linalg.norm(path_torques(arm, topt.fine_motion, pins=True)[1].pin_force,
                                  axis=2).max(axis=0)
    else:
        sizing = actuator_sizing(arm, motion, torque)
        peak = np.abs(torque).max(axis=0)
        motor_check = _motor_check(args, arm, motion, torque)
        peak_pin = ne.pin_force_magnitude.max(axis=0)
    u = arm.unit_names
    within = None if (tb is None or overshoot is None) else bool(overshoot <= 0.005)
    lap = float(motion.t[-1] - motion.t[0])
    data = {
        "method": method,
        "lap_time": lap,
        "path_length": float(table.total),
        "t": motion.t,
        "s": motion.s,
        "sdot": getattr(motion, "sdot", None),
        "theta_deg": np.degrees(motion.theta),
        "omega": motion.omega,
        "alpha": motion.alpha,
        "torque": torque,
        "pin_force": ne.pin_force,
        "ee": motion.points,
        "motors": motor_names(arm.n),
        "torque_max": None if tb is None else np.asarray(tb).tolist(),
        "peak_torque": peak,
        "overshoot": overshoot,
        "within_bounds": within,
        "sizing": sizing,
        "redundancy": args.redundancy,
        "hold_deg": np.degrees(motion.ik.hold),
        "elbow": motion.ik.elbow,
        "samples": int(motion.t.size),
        "frame": table.path.frame,
        "web_speed": motion.web_speed,
        "units": {"length": u["length"], "speed": u["speed"], "time": u["time"],
                  "torque": u["torque"], "force": u["force"], "power": u["power"],
                  "angle": "deg", "omega": "rad/s", "alpha": "rad/s^2"},
    }
    if data["sdot"] is None:
        del data["sdot"]
    if topt is not None:
        data.update({k: v for k, v in topt.to_dict().items()
                     if k in ("peak_ratio", "overshoot_first", "bounds_scale", "solves",
                              "grid_points", "check_points", "converged", "message")})
    code = 0
    if motor_check is not None:
        data["motor_check"] = motor_check
        bad = [f"{m['motor']} ({', '.join(m['failed'])})" for m in motor_check if not m["ok"]]
        if bad:
            print(f"robopt plan: the motor is too small for {'; '.join(bad)}", file=sys.stderr)
            code = 1
    if within is False:
        print(f"robopt plan: the motion exceeds the torque bounds by {100 * overshoot:.3g} % "
              "(re-checked on a 4x finer grid)" + (f": {topt.message}" if topt else ""),
              file=sys.stderr)
        code = 1
    _record(args, arm, table, data)
    if args.json:
        emit_json(data)
        return code
    tu, su, lu = u["torque"], u["speed"], u["length"]
    lines = [
        f"robopt plan: {arm.name or args.design} on {table.path.name or args.path}",
        f"  path length {table.total:.6g} {lu} ({table.path.frame} frame"
        + (f", web {motion.web_speed:g} {su}" if motion.web_speed else "") + ")",
        f"  held ({args.redundancy}): "
        f"{', '.join(f'{d:.6g}' for d in np.degrees(motion.ik.hold))} deg; "
        f"elbow {motion.ik.elbow:+d}; {motion.t.size} samples",
        f"  method    : {method}",
        f"  lap time  = {lap:.6g} {u['time']}",
        f"  peak |T|  = {', '.join(f'{v:.4g}' for v in peak)} {tu}"
        + (" (from the fine check)" if topt is not None else ""),
    ]
    if overshoot is not None:
        lines.append(f"  re-check between samples: max |T|/Tmax - 1 = {overshoot:+.3e}")
    if topt is not None and topt.scale < 1:
        lines.append(f"  bounds tightened by a factor {topt.scale:.6g} in the solve so that they "
                     f"hold between grid points (first solve exceeded them by "
                     f"{100 * topt.overshoot_first:.3g} %)")
    lines += ["", f"  {'motor':6s} {'Tmax':>10s} {'peak |T|':>10s} {'RMS T':>10s} "
              f"{'peak |w|':>10s} {'peak |P|':>10s} {'peak pin':>10s}"]
    for i, name in enumerate(sizing["motor"]):
        tm = "-" if tb is None else f"{tb[i]:.4g}"
        lines.append(f"  {name:6s} {tm:>10s} {sizing['peak_torque'][i]:10.4g} "
                     f"{sizing['rms_torque'][i]:10.4g} {sizing['peak_speed'][i]:10.4g} "
                     f"{sizing['peak_power'][i]:10.4g} {peak_pin[i]:10.4g}")
    lines.append(f"  (torque {tu}, joint speed rad/s, power {u['power']}, pin force {u['force']})")
    if motor_check is not None:
        lines += ["", f"  motor check: {'motor':6s} {'peak':>8s} {'RMS':>8s} {'T-w line':>9s}  result"]
        for m in motor_check:
            cr = "beyond" if m["curve_ratio"] is None else f"{m['curve_ratio']:.3f}"
            lines.append(f"               {m['motor']:6s} {m['peak_ratio']:8.3f} {m['rms_ratio']:8.3f} "
                         f"{cr:>9s}  {'ok' if m['ok'] else 'FAILS: ' + ', '.join(m['failed'])}")
        lines.append("  (ratios of need to rating; the torque-speed line is Tpeak (1 - |w| / w_noload))")
    sys.stdout.write("\n".join(lines) + "\n")
    return code



def _record(args, arm, table, data):
    from pathlib import Path
    from ..model import arm_to_dict
    record_run(args, "plan", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               path=table.path.to_dict(), path_name=table.path.name or Path(args.path).stem,
               params={"method": data["method"], "torque_max": data.get("torque_max"),
                       "redundancy": getattr(args, "redundancy", None)}, result=data,
               summary={"lap_time": data["lap_time"], "method": data["method"]})


def _motor_check(args, arm, motion, torque):
    """--motor: the planned motion against a motor's peak, continuous and torque-speed limits."""
    if args.motor is None:
        return None
    groups = [g for g in args.motor.split(";") if g.strip()]
    if len(groups) not in (1, arm.n):
        raise InputError("--motor", args.motor, f"needs 1 or {arm.n} ';'-separated triples",
                         "command line")
    motors = []
    for g in groups:
        peak, cont, w0 = parse_floats(g, "--motor", count=3)
        try:
            motors.append(Motor(peak, cont, w0))
        except InputError as exc:
            raise InputError("--motor", args.motor, f"{exc.field} {exc.allowed}", "command line") from None
    res = check_motors(arm, motion, motors[0] if len(motors) == 1 else motors, torque)
    for m in res:  # beyond the no-load speed the line gives no torque at all
        if not np.isfinite(m["curve_ratio"]):
            m["curve_ratio"] = None
    return res
