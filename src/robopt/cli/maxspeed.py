"""robopt maxspeed: the fastest constant path speed the motors allow (exact method).

Inverse kinematics along the path (n − 2 angles held), the constant-speed
timing law and inverse dynamics give the motor torques exactly; V* is the
largest speed with |T_i| <= Tmax_i (and joint speeds <= Link.speed_max)
everywhere — a closed form without gravity, web motion or load, bisection
otherwise.  Units: the design file's; angles on the command line in degrees,
absolute.  Exit 0 ok, 1 the path is unreachable or singular for the held
angle (or no speed is feasible), 2 bad input.
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import InputError
from ..model import load_arm
from ..paths import ArcLengthTable, load_path
from ..planning import DEFAULT_SAMPLES, EmptyWindowError, actuator_sizing, max_speed
from .common import elbow_value, emit_json, parse_floats, torque_bounds_option
from .runs import add_record_option, record_run

NAME = "maxspeed"
HELP = ("Top constant speed along a path under motor torque bounds: exact inverse kinematics "
        "(held tool or first-link angle) and inverse dynamics; names the limiting motor and "
        "where it binds. Units: the design file's.")
EXAMPLE = ("robopt maxspeed examples/thesis-1984.toml --path examples/paths/ellipse.toml "
           "--torque-max 20,20,20 --redundancy tool --hold-deg 0")


def register(p):
    p.add_argument("design", help="design file (TOML, see docs/design-file.md)")
    p.add_argument("--path", required=True, metavar="PATH.toml",
                   help="desired path (TOML, see docs/paths.md); frame 'web' moves with the web")
    p.add_argument("--torque-max", metavar="T1,T2,...",
                   help="|T| bound per motor (one value for all, or one per motor), torque unit; "
                        "default: each link's torque_max in the design")
    p.add_argument("--redundancy", choices=("tool", "first", "optimal"), default="tool",
                   help="which angles are held: 'tool' the last n-2 links (tool orientation), "
                        "'first' the first n-2 links, 'optimal' the tool angle varies along the "
                        "path to maximise V* (robopt.redundancy; slower) (default tool)")
    p.add_argument("--no-full-turn", action="store_true",
                   help="--redundancy optimal: forbid the last link a whole turn over a closed lap")
    p.add_argument("--terms", type=int, default=6,
                   help="--redundancy optimal: harmonics of the varying angle (default 6)")
    p.add_argument("--optimiser", choices=("free", "fourier"), default="free",
                   help="--redundancy optimal on a closed path: 'free' (all angles free along s, "
                        "then an exact spline; best V*, ~20 s) or 'fourier' (faster) (default free)")
    p.add_argument("--lap", choices=("periodic", "open"), default="periodic",
                   help="--redundancy optimal on a closed path: 'periodic' (the motion repeats "
                        "lap after lap) or 'open' (one lap, end poses and rates free; the "
                        "issue's 11.9 / 4.2 ft/s) (default periodic)")
    p.add_argument("--hold-deg", metavar="A[,B...]",
                   help="held absolute angle(s), degrees (default: the design's initial angles)")
    p.add_argument("--elbow", type=elbow_value, default=None, metavar="1|-1",
                   help="branch of the solved pair (default: nearest the initial configuration)")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                   help=f"samples along the path (default {DEFAULT_SAMPLES})")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


def run(args) -> int:
    arm = load_arm(args.design)
    table = ArcLengthTable(load_path(args.path))
    torque_max = torque_bounds_option(args.torque_max, arm, required=True, design=args.design)
    hold = None
    if args.hold_deg is not None:
        h = parse_floats(args.hold_deg, "--hold-deg")
        if arm.n < 3 or len(h) not in (1, arm.n - 2):
            raise InputError("--hold-deg", args.hold_deg,
                             (f"needs 1 or {arm.n - 2} angles (degrees)" if arm.n > 3 else "needs 1 angle (degrees)"), "command line")
        hold = np.radians(h)
    if arm.n < 3:
        raise InputError("link", arm.n, "maxspeed needs at least 3 links", args.design)
    if not 2 <= args.samples <= 100_000:
        raise InputError("--samples", args.samples, "must be from 2 to 100000", "command line")
    if args.redundancy == "optimal":
        return _optimal(args, arm, table, torque_max)
    try:
        r = max_speed(arm, table, torque_max=torque_max, samples=args.samples,
                      redundancy=args.redundancy, hold=hold, elbow=args.elbow)
    except EmptyWindowError as exc:
        if not args.json:
            raise
        # the answer is "no speed": say why at each end, in the JSON too (exit 1)
        emit_json({"v_max": None, "window": None, "window_limits": exc.limits,
                   "converged": False, "message": str(exc), "frame": table.path.frame,
                   "web_speed": arm.web_speed if table.path.frame == "web" else 0.0})
        print(f"robopt maxspeed: {exc}", file=sys.stderr)
        return 1
    sizing = r.sizing
    u = arm.unit_names
    held = r.motion.ik.hold
    data = r.to_dict()
    data.update({
        "redundancy": args.redundancy,
        "hold_deg": np.degrees(held).tolist(),
        "elbow": r.motion.ik.elbow,
        "frame": table.path.frame,
        "units": {"length": u["length"], "speed": u["speed"], "time": u["time"],
                  "torque": u["torque"], "power": u["power"], "angle": "deg"},
    })
    _record(args, arm, table, data)
    if args.json:
        emit_json(data)
        return 0
    tu, su, lu = u["torque"], u["speed"], u["length"]
    lines = [
        f"robopt maxspeed: {arm.name or args.design} on {table.path.name or args.path}",
        f"  path length {r.path_length:.6g} {lu} ({table.path.frame} frame"
        + (f", web {r.motion.web_speed:g} {su}" if r.motion.web_speed else "") + ")",
        f"  held ({args.redundancy}): {', '.join(f'{d:.6g}' for d in np.degrees(held))} deg; "
        f"elbow {r.motion.ik.elbow:+d}; {r.samples} samples; {r.method}",
        f"  V*        = {r.v_max:.6g} {su} (verified)",
        *([f"  feasible constant speeds [{r.window[0]:.6g}, {r.window[1]:.6g}] {su}: "
           + "; ".join(f"{end} end: {(lim or {}).get('detail', 'open')}"
                       for end, lim in (("low", r.window_limits.get("low")),
                                        ("high", r.window_limits.get("high"))))]
          if r.window is not None and r.motion.web_speed else []),
        f"  lap time  = {r.lap_time:.6g} {u['time']}",
        f"  limited by {r.limiting_name} ({r.limit_kind}) at s = {r.limiting_s:.6g} {lu}, "
        f"point ({r.limiting_point[0]:.6g}, {r.limiting_point[1]:.6g})",
        f"  verified on {r.check_samples} points (4x finer, both sides of each breakpoint): "
        f"max |T|/Tmax = {r.peak_ratio:.6f}"
        + (f" after {r.refinements} grid refinement(s)" if r.refinements else ""),
        "",
        f"  {'motor':6s} {'Tmax':>10s} {'peak |T|':>10s} {'RMS T':>10s} "
        f"{'peak |w|':>10s} {'peak |P|':>10s}",
    ]
    for i, name in enumerate(sizing["motor"]):
        lines.append(f"  {name:6s} {r.torque_max[i]:10.4g} {sizing['peak_torque'][i]:10.4g} "
                     f"{sizing['rms_torque'][i]:10.4g} {sizing['peak_speed'][i]:10.4g} "
                     f"{sizing['peak_power'][i]:10.4g}")
    lines.append(f"  (torque {tu}, joint speed rad/s, power {u['power']}; peaks from the "
                 "verified motion)")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _optimal(args, arm, table, torque_max) -> int:
    """--redundancy optimal: the tool angle a smooth function of s maximising V*."""
    from ..redundancy import optimise_redundancy
    if not 1 <= args.terms <= 40:
        raise InputError("--terms", args.terms, "must be from 1 to 40", "command line")
    from ..planning import web_speed_of
    v0 = web_speed_of(arm, table, None)
    # on a moving web the seam is not closed in the robot's frame: the all-angle periodic
    # transcription ('free') does not apply; the Fourier tool angle or the open lap do
    method = "free" if (args.optimiser == "free" and table.path.closed and not v0) else "ipopt"
    opts = dict(redundancy="tool", full_turn=not args.no_full_turn, terms=args.terms,
                elbow=args.elbow, method=method, lap=args.lap)

    def optimise(tb, **kw):
        return optimise_redundancy(arm, tb, torque_max, **{**opts, **kw})
    if v0:
        from ..redundancy.web import optimise_redundancy_web
        r = optimise_redundancy_web(arm, table, torque_max, web_speed=v0, optimise=optimise)
    else:
        r = optimise(table)
    V = r.v_max
    sizing = actuator_sizing(arm, r.motion, r.torque)  # the verified motion at V*
    u = arm.unit_names
    data = r.to_dict()
    data.update({
        "path_length": float(table.total),
        "method": ("optimised redundancy: one open lap, all angles free along s, then an exact "
                   "open spline tool angle" if args.lap == "open" else
                   "optimised redundancy: all angles free along s, then an exact spline tool angle"
                   if method == "free" else "optimised redundancy: Fourier tool angle")
                  + " (CasADi/IPOPT epigraph, exact re-check)",
        "redundancy": "optimal", "terms": args.terms, "sizing": sizing,
        "frame": table.path.frame,
        "theta_deg": np.degrees(r.theta)[:: max(1, r.s.size // 400)],
        "units": {"length": u["length"], "speed": u["speed"], "time": u["time"],
                  "torque": u["torque"], "power": u["power"], "angle": "deg"},
    })
    _record(args, arm, table, data)
    if args.json:
        emit_json(data)
        return 0
    su, lu = u["speed"], u["length"]
    fixed = "" if r.fixed_v_max is None else f" ({V / r.fixed_v_max:.2f} x the held tool's {r.fixed_v_max:.5g})"
    lines = [
        f"robopt maxspeed: {arm.name or args.design} on {table.path.name or args.path}",
        f"  {data['method']}",
        f"  {'a full turn allowed' if not args.no_full_turn else 'no full turn'}; turns {list(data['turns'])}",
        *([f"  on the web at {v0:g} {su}: the tip on the moving seam (fixed point in V over "
           f"{len(r.web_steps)} re-optimisation(s), then exact)"] if v0 else []),
        f"  V*        = {V:.6g} {su}{fixed}" + (" (verified)" if v0 else ""),
        *([f"  feasible constant speeds [{r.window[0]:.6g}, {r.window[1]:.6g}] {su}: "
           + "; ".join(f"{end} end: {(r.window_limits.get(end) or {}).get('detail', 'open')}"
                       for end in ("low", "high"))] if v0 and r.window else []),
        f"  lap time  = {r.lap_time:.6g} {u['time']}",
        f"  limited by {r.limiting_name} at s = {r.limiting_s:.6g} {lu}; max |T|/Tmax = {r.peak_ratio:.8f}",
        f"  {len(r.guesses)} starts, {r.seconds:.1f} s",
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _record(args, arm, table, data):
    from pathlib import Path
    from ..model import arm_to_dict
    record_run(args, "maxspeed", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               path=table.path.to_dict(), path_name=table.path.name or Path(args.path).stem,
               params={"redundancy": args.redundancy, "torque_max": data.get("torque_max"),
                       "samples": args.samples}, result=data,
               summary={"v_max": data["v_max"], "lap_time": data["lap_time"],
                        "limiting_motor": data["limiting_motor"]["name"]})
