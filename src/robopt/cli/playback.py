"""robopt playback: planned torques on a true arm, open loop and with feedback."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model import arm_to_dict, load_arm
from ..paths import ArcLengthTable, load_path
from ..planning import motor_names, path_torques, timed_motion
from ..playback import CONTROLLERS, ModelError, playback
from .common import emit_json, torque_bounds_option
from .runs import add_record_option, record_run

NAME = "playback"
HELP = ("Plan the path at a constant speed (exact inverse kinematics and dynamics), then play "
        "the torques back on an arm with model error — open loop, feedforward + PD, computed "
        "torque — and report the path error of each. Units: the design file's.")
EXAMPLE = ("robopt playback examples/thesis-1984.toml --path examples/paths/half-circle.toml "
           "--speed 6 --payload 0.2 --inertia-scale 0.9 --noise 0.02")


def register(p):
    p.add_argument("design", help="design file (TOML)")
    p.add_argument("--path", required=True, help="desired path (TOML)")
    p.add_argument("--speed", type=float, required=True, help="constant path speed V (length/s)")
    p.add_argument("--redundancy", choices=("tool", "first"), default="tool",
                   help="held angle: the tool's or the first link's (default tool)")
    p.add_argument("--hold-deg", type=float, help="held absolute angle, degrees (default: initial)")
    p.add_argument("--samples", type=int, default=401, help="plan samples (default 401)")
    p.add_argument("--payload", type=float, default=0.2,
                   help="payload at the tip, fraction of the last link's mass (default 0.2)")
    p.add_argument("--inertia-scale", type=float, default=0.9,
                   help="true inertias / model inertias (default 0.9)")
    p.add_argument("--noise", type=float, default=0.02,
                   help="torque noise std, fraction of each motor's peak torque (default 0.02)")
    p.add_argument("--noise-dt", type=float, default=0.005, help="noise hold interval, s (default 0.005)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--omega-n", type=float, help="closed-loop natural frequency, rad/s")
    p.add_argument("--controllers", default=",".join(CONTROLLERS),
                   help=f"comma-separated subset of {','.join(CONTROLLERS)}")
    p.add_argument("--torque-max", metavar="T1,T2,...",
                   help="motor torque limits |T12|, |T23|, ... (one for all, or one per motor; "
                        "the design's torque unit): the applied torques saturate there, and a "
                        "plan that needs more exits 1 (default: no limit)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


# fields of robopt.playback -> the options they come from
_OPTIONS = {"payload": "--payload", "inertia_scale": "--inertia-scale", "noise": "--noise",
            "noise_dt": "--noise-dt", "seed": "--seed", "torque_max": "--torque-max",
            "controller": "--controllers"}


def run(args) -> int:
    arm = load_arm(args.design)
    path = load_path(args.path)
    table = ArcLengthTable(path)
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise InputError("--speed", args.speed, "must be a finite speed > 0", "command line")
    ctrl = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    for c in ctrl:
        if c not in CONTROLLERS:
            raise InputError("--controllers", c, f"must be among {', '.join(CONTROLLERS)}", "command line")
    hold = math.radians(args.hold_deg) if args.hold_deg is not None else None
    tmax = torque_bounds_option(args.torque_max, arm, required=False) if args.torque_max is not None else None
    c0 = time.process_time()
    m = timed_motion(arm, table, args.speed, samples=args.samples, redundancy=args.redundancy, hold=hold)
    T = path_torques(arm, m)
    c1 = time.process_time()
    poly = table.point_at_s(np.linspace(0.0, table.total, 4001))
    try:  # the model's checks (ranges, noise intervals) name the option they came from
        err = ModelError(payload=args.payload, inertia_scale=args.inertia_scale, noise=args.noise,
                         noise_dt=args.noise_dt, seed=args.seed)
        out = playback(arm, m.t, m.theta, m.omega, m.alpha, T, model_error=err, controllers=ctrl,
                       omega_n=args.omega_n, path_points=poly, web_speed=m.web_speed,
                       torque_max=tmax)
    except InputError as exc:
        if exc.source is not None or exc.field not in _OPTIONS:
            raise
        raise InputError(_OPTIONS[exc.field], exc.value, exc.allowed, "command line") from None
    c2 = time.process_time()
    u = arm.unit_names
    names = motor_names(arm.n)
    peak = np.abs(T).max(axis=0)
    result = {"lap_time": float(m.t[-1]), "speed": args.speed,
              "model_error": {"payload": err.payload, "inertia_scale": err.inertia_scale,
                              "noise": err.noise, "noise_dt": err.noise_dt, "seed": err.seed},
              "controllers": {k: v.summary() for k, v in out.items()},
              "motors": names, "plan_peak_torque": peak.tolist(),
              "units": {"length": u["length"], "torque": u["torque"], "time": "s",
                        "speed": u["speed"]}}
    code = 0
    if tmax is not None:
        ratio = peak / tmax
        result["torque_max"] = tmax.tolist()
        result["plan_peak_ratio"] = ratio.tolist()
        result["within_bounds"] = bool(ratio.max() <= 1.005)
        if not result["within_bounds"]:
            k = int(np.argmax(ratio))
            print(f"robopt playback: the plan at {args.speed:g} {u['speed']} needs |{names[k]}| = "
                  f"{peak[k]:.4g} {u['torque']} > Tmax {tmax[k]:.4g} {u['torque']} "
                  f"({ratio[k]:.4f} x); the playback saturates there", file=sys.stderr)
            code = 1
    # the stored run carries the planned series too (report figures, series.csv)
    stored = {**result, "t": m.t, "theta_deg": np.degrees(m.theta), "omega": m.omega,
              "alpha": m.alpha, "torque": T, "torque_names": names, "ee": m.points, "s": m.s,
              "design": arm_to_dict(arm),
              "path_error": {k: v.path_error for k, v in out.items()},
              "tracking_error": {k: v.tracking_error for k, v in out.items()}}
    record_run(args, "playback", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               path=table.path.to_dict(), path_name=table.path.name or Path(args.path).stem,
               params={"speed": args.speed, "redundancy": args.redundancy, "hold_deg": args.hold_deg,
                       "samples": args.samples, "controllers": list(ctrl),
                       "torque_max": None if tmax is None else tmax.tolist(),
                       "model_error": result["model_error"], "omega_n": args.omega_n},
               result=stored, cpu={"plan": c1 - c0, "playback": c2 - c1},
               summary={"lap_time": result["lap_time"],
                        **{f"path_error_max_{k}": v["path_error_max"]
                           for k, v in result["controllers"].items()}})
    if args.json:
        emit_json(result)
        return code
    print(f"plan: {args.path} at {args.speed:g} {u['speed']}, lap {m.t[-1]:.4g} s, {args.redundancy} held")
    print(f"true arm: payload {err.payload:g} x last link mass, inertia x {err.inertia_scale:g}, "
          f"torque noise {err.noise:g} x peak (held {err.noise_dt:g} s, seed {err.seed})")
    print(f"plan peak |T|: " + ", ".join(f"{nm} = {v:.4g}" for nm, v in zip(names, peak))
          + f" {u['torque']}" + ("" if tmax is None else "; Tmax " + ", ".join(
              f"{v:.4g}" for v in tmax) + f" {u['torque']} (applied torques saturate)"))
    sat = "" if tmax is None else f"{'at Tmax (' + '/'.join(names) + ')':>24}"
    print(f"{'controller':<10}{'max path err':>14}{'rms path err':>14}{'max tracking':>14}{sat}"
          f"   (errors in {u['length']}{'; at Tmax: fraction of samples' if tmax is not None else ''})")
    for k, v in out.items():
        s = v.summary()
        fr = "" if tmax is None else f"{'/'.join(f'{x:.2f}' for x in s['saturated_fraction']):>24}"
        print(f"{k:<10}{s['path_error_max']:>14.4g}{s['path_error_rms']:>14.4g}{s['tracking_error_max']:>14.4g}{fr}")
    return code
