"""``robopt ik``: inverse kinematics for one target (thesis pick & place, method 1).

Prints the Newton–Raphson history in the form of thesis table 6 (ITER,
THETA(k) of the solved links, F(1), F(2) = generated − desired) and the final
absolute angles.  Link numbers in the table are 1-based from the base, as in
the thesis's fig. 23 and every other output; the JSON's ``free`` keeps its 0-based
indices (public interface) and ``free_links`` gives the same links numbered 1..n.
Options spelt as in ``robopt plan``: ``--elbow 1|-1`` (``down|up`` kept),
``--hold-deg`` (``--fix-first`` kept).  Exit 0 on success, 1 when
the solver does not converge, 2 for bad input or an unreachable target.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from .. import ik
from ..errors import InputError
from ..model import load_arm
from .common import emit_json, parse_floats

NAME = "ik"
HELP = "inverse kinematics: joint angles that put the end effector on a target"
EXAMPLE = "robopt ik examples/pickplace-arm.toml --target 2.5,0 --guess -10,60"

METHODS = ("newton", "analytic", "damped")
ELBOWS = {"down": 1, "up": -1, "1": 1, "+1": 1, "-1": -1}  # plan's 1|-1, ik's down|up
EXIT_OK, EXIT_FAIL, EXIT_INPUT = 0, 1, 2


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("design", help="design file (TOML)")
    parser.add_argument("--target", required=True, metavar="X,Y",
                        help="desired end-effector position, in the design's length unit")
    parser.add_argument("--method", choices=METHODS, default="newton",
                        help="newton: thesis method 1 (NLSYS, forward-difference Jacobian); "
                             "analytic: closed form; damped: damped least squares, any "
                             "number of free links, joint limits clamped (default: newton)")
    parser.add_argument("--hold-deg", "--fix-first", dest="fix_first", metavar="DEG[,DEG...]",
                        help="held absolute angle(s) of the first n-2 links, degrees (one value "
                             "for all, or n-2 values); default 0 as in the thesis for newton and "
                             "analytic; damped holds nothing unless given")
    parser.add_argument("--guess", metavar="A,B",
                        help="initial absolute angles of the free links, degrees (newton default "
                             "-10,60 as thesis table 6; damped default: several starts)")
    parser.add_argument("--elbow", choices=("1", "-1", "down", "up"), metavar="1|-1",
                        help="branch for --method analytic, as plan's --elbow: 1 (or down) = the "
                             "thesis's table 6 branch (positive relative angle of the last link; "
                             "default), -1 (or up) = mirror")
    parser.add_argument("--tol", type=float, metavar="TOL",
                        help="stop when max|F| <= TOL (length unit); default 1e-6 (newton), "
                             "1e-9 (damped)")
    parser.add_argument("--max-iter", type=int, metavar="N",
                        help="most iterations (default 50 newton, 200 damped)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    arm = load_arm(args.design)
    target = parse_floats(args.target, "--target", count=2)
    opts = _solver_options(args, arm.n)
    try:
        result = _solve(arm, target, args, opts)
        code = EXIT_OK
    except ik.UnreachableError as exc:
        unit = arm.unit_names["length"]
        print(f"robopt ik: error: {exc} ({unit}; arm reach {arm.reach:g} {unit})", file=sys.stderr)
        return EXIT_INPUT
    except ik.IKConvergenceError as exc:
        result, code = exc.result, EXIT_FAIL
        print(f"robopt ik: {exc}", file=sys.stderr)
    if args.json:
        emit_json(_as_json(arm, result, args.design))
    else:
        print(_table(arm, result, opts["held_deg"]))
    return code


def _solver_options(args, n: int) -> dict:
    """Validated held angles, guess and tolerances from the command line."""
    method = args.method
    if args.elbow is not None and method != "analytic":
        raise InputError("--elbow", args.elbow, "applies only to --method analytic", "command line")
    if method == "analytic":
        for opt, value in (("--guess", args.guess), ("--tol", args.tol),
                           ("--max-iter", args.max_iter)):
            if value is not None:
                raise InputError(opt, value, "is not used by --method analytic", "command line")
    if args.tol is not None and not (math.isfinite(args.tol) and args.tol > 0):
        raise InputError("--tol", args.tol, "must be a finite number > 0", "command line")
    if args.max_iter is not None and not 1 <= args.max_iter <= 100_000:
        raise InputError("--max-iter", args.max_iter, "must be an integer 1..100000",
                         "command line")
    held = _held_deg(args.fix_first, n, hold_by_default=method != "damped")
    n_free = n - len(held)
    guess = None
    if args.guess is not None:
        guess = parse_floats(args.guess, "--guess", count=n_free)
    elif method == "newton":
        guess = [-10.0, 60.0]  # thesis table 6
    return {"held_deg": held, "guess_deg": guess, "elbow": ELBOWS[args.elbow or "down"]}


def _held_deg(text, n: int, hold_by_default: bool) -> list[float]:
    """Held angles (deg) of links 0..n-3, or [] when nothing is held."""
    if text is None:
        return [0.0] * (n - 2) if hold_by_default else []
    if n < 3:
        raise InputError("--hold-deg", text, "a 2-link arm has no link to hold", "command line")
    vals = parse_floats(text, "--hold-deg")
    if len(vals) == 1:
        vals = vals * (n - 2)
    if len(vals) != n - 2:
        raise InputError("--hold-deg", text, (f"needs 1 or {n - 2} comma-separated degrees" if n > 3 else "needs 1 angle (degrees)"),
                         "command line")
    return vals


def _solve(arm, target, args, opts) -> ik.IKResult:
    """Dispatch to the chosen solver."""
    held = opts["held_deg"]
    kw = {k: v for k, v in (("tol", args.tol), ("max_iter", args.max_iter)) if v is not None}
    if args.method == "newton":
        return ik.newton_fixed_first(arm, target, first_deg=held or 0.0,
                                     guess_deg=opts["guess_deg"], **kw)
    if args.method == "analytic":
        return ik.analytic_result(arm, target, np.radians(held) if held else 0.0, opts["elbow"])
    fixed = {i: math.radians(v) for i, v in enumerate(held)}
    guess = None
    if opts["guess_deg"] is not None:
        guess = np.radians(held + list(opts["guess_deg"]))
    return ik.solve_ik(arm, target, guess, fixed=fixed, **kw)


def _table(arm, result: ik.IKResult, held_deg) -> str:
    """Thesis table 6 layout: ITER, THETA(k) of the free links, F(1), F(2)."""
    unit = arm.unit_names["length"]
    tx, ty = result.target
    lines = [f"method {result.method}; desired position (XP, YP) = ({tx:g}, {ty:g}) {unit}"]
    if held_deg:
        lines.append("held: " + ", ".join(f"THETA({i + 1}) = {v:g}" for i, v in enumerate(held_deg))
                     + " deg")
    head = ["ITER"] + [f"THETA({i + 1})" for i in result.free] + ["F(1)", "F(2)"]
    lines.append(f"{head[0]:>4}" + "".join(f"{h:>12}" for h in head[1:]))
    for k, (th, f) in enumerate(result.iterations):
        lines.append(f"{k:>4}" + "".join(f"{th[i]:>12.4f}" for i in result.free)
                     + "".join(f"{v:>12.4E}" for v in f))
    final = ", ".join(f"THETA({i + 1}) = {v:.4g}" for i, v in enumerate(result.theta_deg))
    lines.append(f"FINAL ANGLES (deg, absolute): {final}")
    ex, ey = result.ee
    lines.append(f"reached ({ex:.6g}, {ey:.6g}) {unit}; {result.message}")
    lines.append(f"(THETA: absolute link angles, deg, links 1..{arm.n} from the base; "
                 f"F(1), F(2) = generated - desired, {unit})")
    return "\n".join(lines)


def _as_json(arm, result: ik.IKResult, design: str) -> dict:
    return {
        "design": str(design),
        "method": result.method,
        "units": arm.units,
        "target": result.target,
        "theta_deg": result.theta_deg,
        "free": list(result.free),
        "free_links": [i + 1 for i in result.free],
        "iterations": [{"theta_deg": th, "error": f} for th, f in result.iterations],
        "converged": result.converged,
        "ee": result.ee,
        "error": result.error,
        "message": result.message,
    }
