"""robopt demo: the design cycle on the thesis example (what `make demo` runs).

Design data and desired curve in -> synthesis from the thesis's initial guess
-> full analysis -> OUTPUT files -> project store -> report with the
animation, with the CPU time of each phase (thesis fig. 14).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..analysis import analyse, fourier_text, printout, to_csv, to_dict
from ..model import arm_to_dict, load_arm
from ..paths import load_path
from ..report import build_report
from ..store import Store
from ..simulate import simulate
from ..synthesis import synthesize, thesis_guess
from ..torque import FourierTorque
from .common import emit_json, to_json, write_atomic
from .synthesize import result_dict, table5_text

NAME = "demo"
HELP = "Run the thesis example end to end and write its results (what `make demo` runs)."
EXAMPLE = "robopt demo --out results/demo"

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def register(p):
    p.add_argument("--design", default=str(EXAMPLES / "thesis-1984.toml"),
                   help="design file (default: the thesis's fig. 19 arm)")
    p.add_argument("--path", default=str(EXAMPLES / "paths" / "ellipse.toml"),
                   help="desired path (default: the thesis's ellipse)")
    p.add_argument("--segments", type=int, default=20, help="segments (default 20, as the thesis)")
    p.add_argument("--out", default="results/demo", help="output folder (default results/demo)")
    p.add_argument("--store", metavar="PATH", default=None,
                   help="project store file (default: OUT/robopt.db)")
    p.add_argument("--no-animation", action="store_true", help="skip the animated GIF (faster)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (files, run id, error, CPU times) instead of progress")


def run(args) -> int:
    if args.json:  # progress lines go nowhere; one JSON object at the end
        import contextlib
        import io
        with contextlib.redirect_stdout(io.StringIO()):
            summary = _cycle(args)
        emit_json(summary)
        return 0 if summary["converged"] else 1
    return 0 if _cycle(args)["converged"] else 1


def _cycle(args) -> dict:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    arm = load_arm(args.design)
    path = load_path(args.path)
    print(f"design  {args.design}\npath    {args.path} ({args.segments} segments)")
    print("[1/5] synthesis of Fourier torque models from the thesis's guess 8 x 10., 4 x 5.")
    c0 = time.process_time()
    live = sys.stdout.isatty()

    def show(i, e, el, label=""):
        if live:
            sys.stdout.write(f"\r      iteration {i:4d}   error {e:11.4e}   {el:6.2f} s")
            sys.stdout.flush()

    r = synthesize(arm, path, segments=args.segments, guess=thesis_guess(arm.n), progress=show)
    c1 = time.process_time()
    if live:
        print()
    print(f"      structural error {r.initial_error:.4g} -> {r.structural_error:.4g} "
          f"(thesis: 15.37 -> 0.000771 in 711 CPU s); {r.message}")
    print("[2/5] full analysis of the synthesised motion")
    model = FourierTorque(tuple(r.x), arm.n)
    arm0 = r.arm  # started on the path by inverse kinematics if needed
    sim = simulate(arm0, model, t_end=float(r.times[-1]), samples=201)
    result = analyse(arm0, sim)
    c2 = time.process_time()
    text = "\n".join([printout(result, fourier_text(r.x, arm.n), every=10), table5_text(r, arm.unit_names['length']), "",
                      f"CPU TIME: synthesis T2 - T1 = {c1 - c0:.3f} s, analysis T3 - T2 = {c2 - c1:.3f} s", ""])
    print("[3/5] writing the OUTPUT")
    data = to_dict(result, {"design": arm_to_dict(arm0), "torque_model": {"type": "fourier", "x": list(r.x)},
                            "synthesis": result_dict(r, arm, args.path, args.segments, 1),
                            "cpu_seconds": {"synthesis": c1 - c0, "analysis": c2 - c1}})
    write_atomic(out / "OUTPUT.txt", text)
    write_atomic(out / "OUTPUT.csv", to_csv(result))
    write_atomic(out / "OUTPUT.json", to_json(data) + "\n")
    print("[4/5] saving the run in the project store")
    store_path = Path(args.store) if args.store else out / "robopt.db"
    with Store(store_path) as st:
        did = st.save_design(arm.name or Path(args.design).stem, arm_to_dict(arm))
        pid = st.save_path(Path(args.path).stem, path.to_dict())
        with st.run("demo", did, pid, {"segments": args.segments, "guess": "thesis"}) as h:
            h.finish(data, {"synthesis": c1 - c0, "analysis": c2 - c1},
                     {"structural_error": r.structural_error, "converged": r.converged,
                      "lap_time": float(r.times[-1])})
        rid = h.id
        print(f"      run {rid} in {store_path}")
        print("[5/5] report" + ("" if args.no_animation else " with the animation of arm and conveyor"))
        record = st.get_run(rid)
    html = build_report(record, out / "report", animate=not args.no_animation)
    c3 = time.process_time()
    print(f"      CPU time: synthesis {c1 - c0:.3f} s, analysis {c2 - c1:.3f} s, "
          f"store and report {c3 - c2:.3f} s")
    print("results:")
    for name in ("OUTPUT.txt", "OUTPUT.csv", "OUTPUT.json"):
        print(f"      {out / name}")
    print(f"      report: {html}")
    print(f"      store:  {store_path}  (robopt runs list --store {store_path})")
    return {"converged": r.converged, "structural_error": r.structural_error, "run_id": rid,
            "store": str(store_path), "report": str(html),
            "output": [str(out / n) for n in ("OUTPUT.txt", "OUTPUT.csv", "OUTPUT.json")],
            "cpu_seconds": {"synthesis": c1 - c0, "analysis": c2 - c1, "store_and_report": c3 - c2}}
