"""robopt synthesize: the thesis's optimal synthesis of Fourier torque models."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..analysis import fourier_text, torque_names
from ..model import arm_to_dict, load_arm
from ..paths import load_path
from ..synthesis import synthesize
from ..validate import MAX_GUESS, MAX_STARTS, integer
from .common import emit_json, parse_floats, torque_bounds_option
from .runs import add_record_option, record_run

NAME = "synthesize"
HELP = ("Synthesise Fourier torque models that make the end effector trace a desired path "
        "(structural error at equal arc length, thesis §4.2). Units: the design file's.")
EXAMPLE = ("robopt synthesize examples/thesis-1984.toml --path examples/paths/ellipse.toml "
           "--segments 20 --guess 10,10,10,10,10,10,10,10,5,5,5,5")


def register(p):
    p.add_argument("design", help="design file (TOML)")
    p.add_argument("--path", required=True, help="desired path file (TOML, see docs/paths.md)")
    p.add_argument("--segments", type=int, default=20, help="equal-arc-length segments m (default 20)")
    p.add_argument("--terms", type=int, default=1, help="Fourier terms per motor K (default 1, the thesis)")
    p.add_argument("--guess", metavar="X1,...", help="initial design vector (tried first)")
    p.add_argument("--speed", type=float, help="constant desired speed SPD along the path (length/s)")
    p.add_argument("--speed-weight", type=float, default=1.0, help="weight of the speed term (default 1)")
    p.add_argument("--starts", type=int, default=3,
                   help=f"further starts: thesis pattern, x2, random (default 3, at most {MAX_STARTS})")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--torque-max", metavar="T1,T2,...", help="|torque| bound per motor (default: the design's)")
    p.add_argument("--end-exact", action="store_true",
                   help="equality constraint: the generated path ends exactly at the desired end point")
    p.add_argument("--no-auto", action="store_true",
                   help="skip the automatic starts (Fourier fits of exact rest-to-rest torques)")
    p.add_argument("--polish", action="store_true", help="iterate to a tight tolerance (slower)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


def _progress_printer(enabled):
    if not enabled:
        return None

    def show(iteration, error, elapsed, label=""):
        sys.stderr.write(f"\r  iteration {iteration:4d}   error {error:11.4e}   {elapsed:6.2f} s {label:12s}")
        sys.stderr.flush()
    return show


def result_dict(r, arm, path_file, segments, terms) -> dict:
    return {
        "x": r.x, "structural_error": r.structural_error, "initial_error": r.initial_error,
        "position_rms": r.position_rms,
        "desired": r.desired, "generated": r.generated, "times": r.times, "speeds": r.speeds,
        "seconds": r.seconds, "converged": r.converged, "message": r.message, "nfev": r.nfev,
        "segments": segments, "terms": terms, "path": path_file,
        "torque_names": torque_names(arm.n),
        "start_ik": r.start_ik, "theta0_deg": np.degrees(r.arm.theta0),
        "starts": [{k: v for k, v in s.items()} for s in r.starts],
        "violations": r.violations, "reached": r.reached,
        "units": {"length": arm.unit_names["length"], "torque": arm.unit_names["torque"],
                  "time": "s", "frequency": "rad/s"},
    }


def table5_text(r) -> str:
    lines = ["S T R U C T U R A L   E R R O R :", "",
             f"{'TIME':>8}{'XPU':>10}{'XPG':>10}{'YPU':>10}{'YPG':>10}"]
    for t, d, g in zip(r.times, r.desired, r.generated):
        lines.append(f"{t:8.4f}{d[0]:10.4f}{g[0]:10.4f}{d[1]:10.4f}{g[1]:10.4f}")
    lines.append(f"STRUCTURAL ERROR FUNCTION = {r.structural_error:.6g}")
    return "\n".join(lines)


def run(args) -> int:
    arm = load_arm(args.design)
    path = load_path(args.path)
    integer(args.starts, "--starts", "command line", lo=0, hi=MAX_STARTS)  # bounded work (docs/limits.md)
    guess = parse_floats(args.guess, "--guess", max_abs=MAX_GUESS) if args.guess is not None else None
    tmax = (torque_bounds_option(args.torque_max, arm, required=True, design=args.design)
            if args.torque_max is not None else None)
    live = sys.stderr.isatty() and not args.json
    t0 = time.perf_counter()
    r = synthesize(arm, path, segments=args.segments, terms=args.terms, guess=guess,
                   speed=args.speed, speed_weight=args.speed_weight, starts=args.starts,
                   seed=args.seed, torque_max=tmax, polish=args.polish,
                   end_point=args.end_exact, auto=not args.no_auto,
                   progress=_progress_printer(live))
    if live:
        sys.stderr.write("\n")
    data = result_dict(r, arm, args.path, args.segments, args.terms)
    record_run(args, "synthesis", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               path=path.to_dict(), path_name=path.name or Path(args.path).stem,
               params={"segments": args.segments, "terms": args.terms, "guess": guess,
                       "speed": args.speed, "torque_max": tmax, "starts": args.starts, "seed": args.seed},
               result=data, cpu={"synthesis": r.seconds},
               summary={"structural_error": r.structural_error, "converged": r.converged,
                        "lap_time": float(r.times[-1]) if r.times.size else None})
    if args.json:
        emit_json(data)
    else:
        if r.start_ik:
            print("The initial configuration does not start on the path: start solved by inverse "
                  "kinematics, THETA = " + ", ".join(f"{v:.4f}" for v in np.degrees(r.arm.theta0)) + " deg")
        print(f"Optimum design variables X ({r.x.size}):")
        print("  " + ", ".join(f"{v:.4f}" for v in r.x))
        print(fourier_text(r.x, arm.n))
        print()
        print(table5_text(r))
        print()
        for s in r.starts:
            print(f"start '{s['guess']}': error {s['initial_error']:.4g} -> {s['error']:.4g}")
        print(f"{r.message}; {r.nfev} evaluations, {time.perf_counter() - t0:.2f} s")
        for k, v in r.violations.items():
            print(f"largest violation of the {k} bounds: {v:.4g}")
    return 0 if r.converged else 1
