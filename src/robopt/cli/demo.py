"""robopt demo: the design cycle on the thesis example (what `make demo` runs)."""

from __future__ import annotations

import time
from pathlib import Path

from ..analysis import analyse, fourier_text, printout, to_csv, to_dict
from ..model import arm_to_dict, load_arm
from ..simulate import simulate
from ..torque import FourierTorque
from .common import to_json
from .simulate import _write_atomic

NAME = "demo"
HELP = "Run the thesis example end to end and write its results (what `make demo` runs)."
EXAMPLE = "robopt demo --out results/demo"

X_THESIS = (4.15, 10.33, 16.57, 5.94, 8.08, 12.51, 17.10, 8.36, 6.68, 5.09, 3.21, 7.80)


def register(p):
    here = Path(__file__).resolve().parents[3] / "examples" / "thesis-1984.toml"
    p.add_argument("--design", default=str(here), help="design file (default: the thesis example)")
    p.add_argument("--out", default="results/demo", help="output folder (default results/demo)")


def run(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    arm = load_arm(args.design)
    print(f"[1/2] analysis: {args.design}, the thesis's published torque models (§8.3)")
    t0 = time.process_time()
    model = FourierTorque(X_THESIS, arm.n)
    sim = simulate(arm, model, t_end=0.3567, samples=21)
    result = analyse(arm, sim)
    cpu = time.process_time() - t0
    text = printout(result, fourier_text(model.x, arm.n))
    data = to_dict(result, {"design": arm_to_dict(arm), "torque_model": {"type": "fourier", "x": list(X_THESIS)}})
    _write_atomic(out / "OUTPUT.txt", text)
    _write_atomic(out / "OUTPUT.csv", to_csv(result))
    _write_atomic(out / "OUTPUT.json", to_json(data) + "\n")
    print(f"      {sim.nsteps} integration steps, {cpu:.3f} CPU s")
    print("[2/2] results written:")
    for name in ("OUTPUT.txt", "OUTPUT.csv", "OUTPUT.json"):
        print(f"      {out / name}")
    return 0
