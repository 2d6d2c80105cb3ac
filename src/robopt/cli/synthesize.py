"""robopt synthesize: the thesis's optimal synthesis of Fourier torque models."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..analysis import fourier_text
from ..model import arm_to_dict, load_arm
from ..paths import load_path
from ..synthesis import CORNER_MAX_TERMS, MAX_TERMS, SWEEP_CORNERS, TIME_LIMIT, synthesize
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
    p.add_argument("--terms", type=int, default=None,
                   help="Fourier terms per motor K, fixed (default: automatic, K = 1, 2, ... --max-terms "
                        "until the structural error meets the target; K = 1 is the thesis)")
    p.add_argument("--max-terms", type=int, default=None,
                   help=f"highest K the automatic model order tries (default {MAX_TERMS}; "
                        f"{CORNER_MAX_TERMS} on a path with {SWEEP_CORNERS} or more corners)")
    p.add_argument("--t-max", type=float, default=None,
                   help="longest motion considered, s (default 20)")
    p.add_argument("--time-limit", type=float, default=None,
                   help=f"no new start after this many seconds (default {TIME_LIMIT:g} s, "
                        f"4x with torque or angle bounds)")
    p.add_argument("--workers", type=int, default=1,
                   help="run the starts on this many worker processes (default 1: none; the result "
                        "is the serial one)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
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
    split = p.add_mutually_exclusive_group()
    split.add_argument("--no-strokes", action="store_true",
                       help="one Fourier model for the whole path: never split it into strokes between "
                            "its corners (one model each) when one model misses")
    split.add_argument("--strokes-only", action="store_true",
                       help="synthesise the path in strokes between its corners (a smooth path: its bends; "
                            "on the moving web from rest: after a launch) straight away (one Fourier "
                            "model each), without trying one model for the whole path first")
    p.add_argument("--polish", action="store_true", help="iterate to a tight tolerance (slower)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


class Progress:
    """Progress of a synthesis on stderr, per start and per model order K: a
    one-line bar redrawn in place on a terminal, plain lines otherwise.
    ``iteration`` is the library's ``progress`` callback, ``event`` its ``events``."""

    def __init__(self, stream=None, live=None):
        self.stream = stream or sys.stderr
        self.live = self.stream.isatty() if live is None else live
        self.best = float("inf")
        self.text = ""

    def _bar(self, line):
        width = 78
        self.stream.write("\r" + line[:width].ljust(width))
        self.stream.flush()

    def iteration(self, iteration, error, elapsed, label=""):
        self.best = min(self.best, error)
        if self.live:
            self._bar(f"{self.text} | it {iteration:4d} F {error:9.3e} {elapsed:6.1f} s")

    def event(self, ev):
        kind = ev.get("event")
        if kind == "start":
            self.text = f"K={ev['terms']} start {ev['index']}: {ev['label'][:32]}"
            if self.live:
                self._bar(self.text)
        elif kind == "done":
            line = (f"  K={ev['terms']} start {ev['index']} ({ev['label']}): F {ev['initial_error']:.4g} -> "
                    f"{ev['error']:.4g}, {ev['seconds']:.2f} s")
            if not self.live:
                self.stream.write(line + "\n")
        elif kind == "stroke":
            line = (f"  stroke {ev['stroke'] + 1}/{ev['strokes']}: K={ev['terms']}, F {ev['error']:.3g}, "
                    f"speed at its end {ev['end_speed']:.3g}, {ev['seconds']:.2f} s")
            if not self.live:
                self.stream.write(line + "\n")
            else:
                self._bar(line)
        elif kind == "order":
            line = (f"K={ev['K']} ({ev['phase']}): best structural error {ev['error']:.4g}, "
                    f"rms {ev['position_rms']:.3g}, {ev['starts']} starts, {ev['seconds']:.2f} s")
            self.stream.write(("\r" + " " * 78 + "\r" if self.live else "") + line + "\n")
        self.stream.flush()

    def close(self):
        if self.live:
            self.stream.write("\r" + " " * 78 + "\r")
            self.stream.flush()


def result_dict(r, arm, path_file, segments, terms) -> dict:
    """The JSON record (kept for callers; the result's own ``to_dict``)."""
    return r.to_dict(path=path_file)


def table5_text(r, length: str = "ft") -> str:
    """The thesis's table 5 (time s; desired XPU, YPU and generated XPG, YPG in ``length``)."""
    lines = ["S T R U C T U R A L   E R R O R :", "",
             f"{'TIME':>8}{'XPU':>10}{'XPG':>10}{'YPU':>10}{'YPG':>10}"
             f"   (s; {length})"]
    for t, d, g in zip(r.times, r.desired, r.generated):
        lines.append(f"{t:8.4f}{d[0]:10.4f}{g[0]:10.4f}{d[1]:10.4f}{g[1]:10.4f}")
    lines.append(f"STRUCTURAL ERROR FUNCTION = {r.structural_error:.6g} {length}²")
    return "\n".join(lines)


def run(args) -> int:
    arm = load_arm(args.design)
    path = load_path(args.path)
    integer(args.starts, "--starts", "command line", lo=0, hi=MAX_STARTS)  # bounded work (docs/limits.md)
    guess = parse_floats(args.guess, "--guess", max_abs=MAX_GUESS) if args.guess is not None else None
    tmax = (torque_bounds_option(args.torque_max, arm, required=True, design=args.design)
            if args.torque_max is not None else None)
    show = not args.quiet and (not args.json or sys.stderr.isatty())
    bar = Progress() if show else None
    t0 = time.perf_counter()
    try:
        r = synthesize(arm, path, segments=args.segments, terms=args.terms, guess=guess,
                       speed=args.speed, speed_weight=args.speed_weight, starts=args.starts,
                       seed=args.seed, torque_max=tmax, polish=args.polish,
                       end_point=args.end_exact, auto=not args.no_auto,
                       max_terms=args.max_terms, t_max=args.t_max, workers=args.workers,
                       strokes="only" if args.strokes_only else not args.no_strokes,
                       time_limit="auto" if args.time_limit is None else args.time_limit,
                       progress=bar.iteration if bar else None, events=bar.event if bar else None)
    finally:
        if bar:
            bar.close()
    data = result_dict(r, arm, args.path, args.segments, args.terms)
    record_run(args, "synthesis", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               path=path.to_dict(), path_name=path.name or Path(args.path).stem,
               params={"segments": args.segments, "terms": args.terms, "terms_used": r.terms,
                       "max_terms": args.max_terms, "guess": guess,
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
        if r.pieces:
            launch = bool(r.strokes and r.strokes[0].get("launch"))
            strokes = len(r.pieces) - launch
            print(f"Optimum model in {strokes} strokes between the path's corners, one Fourier "
                  f"model each on its own clock t (s from the stroke's start)"
                  + (", after a launch that brings the tool to rest on the moving fabric "
                     "(constant torques a0)" if launch else "") + ":")
            if launch:
                a0 = np.asarray(r.pieces[0]["x"]).reshape(arm.n, -1)[:, 0]
                bounded = tmax is not None or arm.torque_bounds() is not None
                print(" the launch plays " + ", ".join(f"{v:.4g}" for v in a0)
                      + f" {arm.unit_names['torque']} for {1e3 * r.pieces[0]['duration']:.3g} ms"
                      + ("" if bounded else " (no motor bounds: with --torque-max, or a torque_max "
                         "on each link, the launch takes longer within them)"))
            for j, (pc, st) in enumerate(zip(r.pieces, r.strokes), 1 - launch):
                print(f" {'launch' if st.get('launch') else f'stroke {j}'}: "
                      f"t = {pc['t_start']:.4f} .. {pc['t_start'] + pc['duration']:.4f} s, "
                      f"path length {st['s_start']:.4f} .. {st['s_end']:.4f} {arm.unit_names['length']}, "
                      f"K = {pc['terms']}, X ({len(pc['x'])}):")
                print("  " + ", ".join(f"{v:.4f}" for v in pc["x"]))
                print(fourier_text(pc["x"], arm.n))
        else:
            print(f"Optimum design variables X ({r.x.size}):")
            print("  " + ", ".join(f"{v:.4f}" for v in r.x))
            print(fourier_text(r.x, arm.n))
        print()
        print(table5_text(r, arm.unit_names['length']))
        print()
        for s in r.starts:
            print(f"start K={s.get('terms', r.terms)} '{s['guess']}': error {s['initial_error']:.4g} "
                  f"-> {s['error']:.4g}")
        unit = arm.unit_names["length"]
        print(f"Model order: K = {r.terms} term(s) per motor; structural error per K tried "
              f"({unit}^2): " + ", ".join(f"K={k['K']} {k['error']:.4g} ({k['seconds']:.2f} s)"
                                          for k in r.terms_tried))
        print(f"{r.message}; {r.nfev} evaluations, {time.perf_counter() - t0:.2f} s")
        for k, v in r.violations.items():
            print(f"largest violation of the {k} bounds: {v:.4g}")
    return 0 if r.converged else 1
