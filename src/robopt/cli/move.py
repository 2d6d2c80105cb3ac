"""``robopt move``: the minimum-time point-to-point move between two tip points.

All joints free, configurations free (or the tool angle given), rest to rest,
under the motor torque bounds (and the design's joint limits and speed limits);
CasADi/IPOPT multiple shooting over several configuration classes, the best
verified move kept (robopt.pickplace.optimal, docs/pickplace.md).  Every
printed figure is from the fine check (torques by robopt.dynamics on the exact
motion), and the move is re-simulated open loop with its torques.  Exit 0 ok,
1 no verified move, 2 bad input (e.g. an unreachable point).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model import load_arm
from .common import emit_json, parse_floats, torque_bounds_option

NAME = "move"
HELP = "minimum-time point-to-point move of the tip under the torque bounds (all joints free)"
EXAMPLE = "robopt move examples/thesis-1984.toml --from 2,-0.5 --to 2,0.5 --torque-max 20 --return"

EXIT_OK, EXIT_FAIL, EXIT_INPUT = 0, 1, 2


def register(parser) -> None:
    parser.add_argument("design", help="design file (TOML)")
    parser.add_argument("--from", dest="src", required=True, metavar="X,Y",
                        help="start point of the tip, design length unit (arm at rest)")
    parser.add_argument("--to", dest="dst", required=True, metavar="X,Y",
                        help="end point of the tip (arm at rest)")
    parser.add_argument("--torque-max", metavar="T[,T,T]",
                        help="|T12|, |T23|, |T34| bounds, design torque unit (one value for all); "
                             "default: the design's torque_max")
    parser.add_argument("--return", dest="back", action="store_true",
                        help="out and back: the move, then back to the start (duration = both)")
    parser.add_argument("--tool-deg", type=float, metavar="A",
                        help="absolute angle of the last link at both ends, degrees (default free)")
    parser.add_argument("--jerk-max", metavar="J[,J,J]",
                        help="bound on |dT/dt| per motor, torque unit per s (smooth move; "
                             "default: bang-bang)")
    parser.add_argument("--smooth", action="store_true",
                        help="continuous-torque variant (piecewise-cubic angles) without a rate bound")
    parser.add_argument("--torque-speed", choices=("none", "linear"), default="none",
                        help="linear: motors with speed_max follow |T| <= Tmax (1 - |w|/speed_max)")
    parser.add_argument("--intervals", type=int, default=60, metavar="N",
                        help="shooting intervals (default 60; 10..400)")
    parser.add_argument("--starts", type=int, default=24, metavar="N",
                        help="starts over the configuration classes (default 24; 1..500)")
    parser.add_argument("--samples", type=int, default=401, metavar="N",
                        help="samples of the printed/JSON motion (default 401; 2..20000)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from ..pickplace.optimal import reachable, solve_move
    arm = load_arm(args.design)
    p0 = np.array(parse_floats(args.src, "--from", count=2))
    p1 = np.array(parse_floats(args.dst, "--to", count=2))
    reachable(arm, p0, "--from")
    reachable(arm, p1, "--to")
    if np.hypot(*(p1 - p0)) <= 1e-9 * arm.reach:  # nothing to move: the solver would only shrink T
        raise InputError("--to", args.dst, f"must differ from --from = {args.src} (a move of positive "
                         "length)", "command line")
    tm = torque_bounds_option(args.torque_max, arm, required=True, design=args.design)
    jm = None
    if args.jerk_max is not None:
        v = parse_floats(args.jerk_max, "--jerk-max")
        if len(v) not in (1, arm.n) or any(x <= 0 for x in v):
            raise InputError("--jerk-max", args.jerk_max,
                             f"needs 1 or {arm.n} comma-separated numbers > 0", "command line")
        jm = np.array(v * arm.n if len(v) == 1 else v)
    if not 10 <= args.intervals <= 400:
        raise InputError("--intervals", args.intervals, "must be an integer 10..400", "command line")
    if not 1 <= args.starts <= 500:
        raise InputError("--starts", args.starts, "must be an integer 1..500", "command line")
    if not 2 <= args.samples <= 20000:
        raise InputError("--samples", args.samples, "must be an integer 2..20000", "command line")
    tool = None
    if args.tool_deg is not None:
        if not math.isfinite(args.tool_deg):
            raise InputError("--tool-deg", args.tool_deg, "must be a finite angle", "command line")
        tool = math.radians(args.tool_deg)
        if arm.n < 3:
            raise InputError("--tool-deg", args.tool_deg, "needs an arm of 3 or more links",
                             "command line")
    res = solve_move(arm, p0, p1, tm, tool=tool, back=args.back, jerk_max=jm,
                     smooth=args.smooth, intervals=args.intervals,
                     torque_speed=args.torque_speed, max_starts=args.starts)
    out = {"design": str(args.design), **res.to_dict(args.samples)}
    if args.json:
        emit_json(out)
    else:
        print(_text(out, arm.unit_names))
    return EXIT_OK


def _text(o, u) -> str:
    T = u["torque"]
    lines = [f"move {o['from']} -> {o['to']} {u['length']}{' and back' if o['return'] else ''} "
             f"({o['policy']}, |T| <= {', '.join(f'{v:g}' for v in o['torque_max'])} {T})",
             f"duration {o['duration']:.4f} s" + (f" (one way {o['one_way']:.4f} s)" if o["return"] else ""),
             "peak torque (fine check): " + ", ".join(f"{k} {v:.3f} {T}" for k, v in o["peak_torque"].items())
             + f"; max |T|/bound {o['peak_ratio']:.5f}",
             f"start class {o['start_class']} (best of {o['starts']} starts, "
             f"{o['starts_converged']} verified)",
             "start theta " + ", ".join(f"{v:.2f}" for v in o["theta_start_deg"]) + " deg; end theta "
             + ", ".join(f"{v:.2f}" for v in o["theta_end_deg"]) + " deg (absolute)",
             f"open-loop re-simulation: max angle deviation {o['resim_error']:.3g} rad, "
             f"tip {o['resim_tip_error']:.3g} {u['length']}",
             f"solve {o['wall_time']:.3g} s"]
    return "\n".join(lines)
