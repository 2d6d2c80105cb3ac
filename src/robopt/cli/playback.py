"""robopt playback: planned torques on a true arm, open loop and with feedback."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model import load_arm
from ..paths import ArcLengthTable, load_path
from ..planning import path_torques, timed_motion
from ..playback import CONTROLLERS, ModelError, playback
from .common import emit_json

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
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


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
    m = timed_motion(arm, table, args.speed, samples=args.samples, redundancy=args.redundancy, hold=hold)
    T = path_torques(arm, m)
    err = ModelError(payload=args.payload, inertia_scale=args.inertia_scale, noise=args.noise,
                     noise_dt=args.noise_dt, seed=args.seed)
    poly = table.point_at_s(np.linspace(0.0, table.total, 4001))
    out = playback(arm, m.t, m.theta, m.omega, m.alpha, T, model_error=err, controllers=ctrl,
                   omega_n=args.omega_n, path_points=poly, web_speed=m.web_speed)
    u = arm.unit_names
    result = {"lap_time": float(m.t[-1]), "speed": args.speed,
              "model_error": {"payload": err.payload, "inertia_scale": err.inertia_scale,
                              "noise": err.noise, "noise_dt": err.noise_dt, "seed": err.seed},
              "controllers": {k: v.summary() for k, v in out.items()},
              "units": {"length": u["length"], "torque": u["torque"], "time": "s"}}
    if args.json:
        emit_json(result)
        return 0
    print(f"plan: {args.path} at {args.speed:g} {u['speed']}, lap {m.t[-1]:.4g} s, {args.redundancy} held")
    print(f"true arm: payload {err.payload:g} x last link mass, inertia x {err.inertia_scale:g}, "
          f"torque noise {err.noise:g} x peak (held {err.noise_dt:g} s, seed {err.seed})")
    print(f"{'controller':<10}{'max path err':>14}{'rms path err':>14}{'max tracking':>14}   ({u['length']})")
    for k, v in out.items():
        s = v.summary()
        print(f"{k:<10}{s['path_error_max']:>14.4g}{s['path_error_rms']:>14.4g}{s['tracking_error_max']:>14.4g}")
    return 0
