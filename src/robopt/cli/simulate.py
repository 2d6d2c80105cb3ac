"""robopt simulate: the analysis run (thesis ROB) under a torque model."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..analysis import analyse, fourier_text, printout, to_csv, to_dict
from ..errors import InputError
from ..files import read_json, read_text
from ..model import arm_to_dict, load_arm
from ..simulate import DEFAULT_ATOL, DEFAULT_RTOL, simulate
from ..torque import FourierTorque, TabulatedTorque, model_from_record
from ..validate import MAX_MAGNITUDE, number
from .common import emit_json, parse_floats, to_json, write_atomic
from .runs import add_record_option, record_run

NAME = "simulate"
HELP = ("Integrate the arm's motion under Fourier or tabulated motor torques and report "
        "kinematics, torques and pin forces (the thesis's analysis run). Units: the design file's.")
EXAMPLE = ("robopt simulate examples/thesis-1984.toml "
           "--fourier 4.15,10.33,16.57,5.94,8.08,12.51,17.10,8.36,6.68,5.09,3.21,7.80 "
           "--t-end 0.3567 --samples 21")

MAX_TABLE_BYTES = 5_000_000


def register(p):
    p.add_argument("design", help="design file (TOML, see docs/design-file.md)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--fourier", metavar="X1,X2,...",
                     help="Fourier torque model: per motor a0 then (a_k, b_k, c_k) per term; "
                          "lb*ft (or N*m) and rad/s")
    src.add_argument("--torque-table", metavar="FILE.csv",
                     help="tabulated torques: CSV with columns t, T12, T23, ... (header optional)")
    src.add_argument("--synthesis", metavar="RESULT.json",
                     help="the model a synthesis returned (robopt synthesize --json): its Fourier X, "
                          "or its strokes' models in turn; starts from its initial angles "
                          "(theta0_deg) and runs to its last point's time unless --t-end")
    p.add_argument("--interp", choices=("cubic", "linear"), default="cubic",
                   help="interpolation of a torque table (default cubic)")
    p.add_argument("--t-end", type=float, default=None, metavar="S",
                   help="end time in s (default: 1 s, or the table's last time)")
    p.add_argument("--at", metavar="t1,t2,...", help="sample at these times (s) instead of a grid")
    p.add_argument("--samples", type=int, default=201, help="grid points on [0, t-end] (default 201)")
    p.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    p.add_argument("--atol", type=float, default=DEFAULT_ATOL, help=f"absolute tolerance (default {DEFAULT_ATOL:g})")
    p.add_argument("--out", metavar="DIR", help="write OUTPUT.csv, OUTPUT.json and OUTPUT.txt into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_record_option(p)


def read_torque_table(filename: str, kind: str, n: int) -> TabulatedTorque:
    text = read_text(filename, limit=MAX_TABLE_BYTES, field="torque-table")  # bounded, regular files only
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = [x.strip() for x in line.replace(";", ",").split(",")]
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            vals = [float(x) for x in parts]
        except ValueError:
            if not rows:
                continue  # header
            raise InputError(f"line {lineno}", line, "must be comma-separated numbers", filename) from None
        if len(vals) != n + 1:
            raise InputError(f"line {lineno}", line, f"needs {n + 1} columns: t and {n} torques", filename)
        for j, v in enumerate(vals):  # finite and |x| <= 1e15, as every number robopt reads
            number(v, f"line {lineno} column {j + 1} ({'t' if j == 0 else f'T{j}{j + 1}'})", filename,
                   max_abs=MAX_MAGNITUDE)
        rows.append(vals)
    if len(rows) < 2:
        raise InputError("torque-table", filename, "needs at least 2 rows of numbers", filename)
    a = np.asarray(rows)
    try:
        return TabulatedTorque(tuple(a[:, 0].tolist()), tuple(map(tuple, a[:, 1:].tolist())), kind=kind)
    except InputError as exc:
        raise InputError(exc.field, exc.value, exc.allowed, filename) from None


def synthesis_model(filename: str, arm):
    """(arm at the record's initial angles, model, its last point's time) from a synthesis
    record (``robopt synthesize --json``): ``pieces`` (a model in strokes) or ``x``."""
    data = read_json(filename)
    if not isinstance(data, dict) or (data.get("x") is None and not data.get("pieces")):
        raise InputError("synthesis", filename, "a synthesis record (robopt synthesize --json) with "
                         "'x' or 'pieces'", filename)
    model = model_from_record(data, arm.n, source=filename)
    th = data.get("theta0_deg")
    if th is not None:
        if not isinstance(th, list) or len(th) != arm.n:
            raise InputError("theta0_deg", th, f"{arm.n} angles (deg), one per link", filename)
        th = [number(v, f"theta0_deg[{j}]", filename, max_abs=MAX_MAGNITUDE) for j, v in enumerate(th)]
        arm = arm.with_(theta0=tuple(np.radians(th)), omega0=(0.0,) * arm.n)
    times = data.get("times")
    end = (number(times[-1], "times", filename, positive=True, max_abs=MAX_MAGNITUDE)
           if isinstance(times, list) and times else 1.0)
    return arm, model, end


def run(args) -> int:
    arm = load_arm(args.design)
    if args.fourier is not None:
        model = FourierTorque(tuple(parse_floats(args.fourier, "--fourier")), arm.n)
        model_text = fourier_text(model.x, arm.n)
        default_end = 1.0
        model_json = {"type": "fourier", "x": list(model.x), "terms": model.terms}
    elif args.synthesis is not None:
        arm, model, default_end = synthesis_model(args.synthesis, arm)
        if isinstance(model, FourierTorque):
            model_text = fourier_text(model.x, arm.n)
            model_json = {"type": "fourier", "x": list(model.x), "terms": model.terms,
                          "file": args.synthesis}
        else:
            model_text = "\n".join(f" stroke {j + 1} from t = {t0:.4g} s for {d:.4g} s:\n"
                                   + fourier_text(pc.x, arm.n)
                                   for j, (t0, d, pc) in enumerate(zip(model.starts, model.durations,
                                                                       model.pieces)))
            model_json = {"type": "strokes", "pieces": model.to_dict(), "file": args.synthesis}
    else:
        model = read_torque_table(args.torque_table, args.interp, arm.n)
        model_text = f" tabulated from {args.torque_table} ({args.interp})"
        default_end = float(model._t[-1])
        model_json = {"type": "table", "file": args.torque_table, "interp": args.interp}
    at = parse_floats(args.at, "--at") if args.at is not None else None
    t_end = args.t_end if args.t_end is not None else default_end
    c0 = time.process_time()
    sim = simulate(arm, model, t_end=t_end, at=at, samples=args.samples,
                   rtol=args.rtol, atol=args.atol)
    cpu = time.process_time() - c0
    result = analyse(arm, sim)
    extra = {"design": arm_to_dict(arm), "torque_model": model_json,
             "tolerances": {"rtol": args.rtol, "atol": args.atol}}
    data = to_dict(result, extra)
    record_run(args, "analysis", design=arm_to_dict(arm), design_name=arm.name or Path(args.design).stem,
               params={"torque_model": model_json, "rtol": args.rtol, "atol": args.atol},
               result=data, cpu={"analysis": cpu}, summary={"t_end": float(sim.t[-1]),
                                                              "steps": sim.nsteps})
    text = printout(result, model_text)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        _write_atomic(out / "OUTPUT.json", to_json(data) + "\n")
        _write_atomic(out / "OUTPUT.csv", to_csv(result))
        _write_atomic(out / "OUTPUT.txt", text)
    if args.json:
        emit_json(data)
    else:
        sys.stdout.write(text)
        if args.out:
            print(f"\nOUTPUT written to {args.out}/OUTPUT.txt, OUTPUT.csv, OUTPUT.json")
    return 0


_write_atomic = write_atomic  # one implementation: robopt.cli.common
