"""Default synthesis on the varied path suites (issue #12), through the CLI.

For every path of tests/suites/synthesis_paths.py (the development suite, the
fig. 19 arm) and, with ``--held-out``, of tests/suites/synthesis_heldout.py (the
held-out suite: other paths and two other arms), the design and the path are
written to TOML files and the DEFAULT command is run in this process:

    robopt synthesize DESIGN.toml --path PATH.toml --json --quiet

and reported per path: the exit code, the model order K used, the structural
error per K, the error re-computed by an independent re-simulation of the
returned model (ft^2), wall and CPU seconds; then the success rate (exit 0 and
re-simulated error <= 1e-3 ft^2, the issue's acceptance) and the median / max
times.  The time budgets inside the synthesis run on CPU time, so what is
tried does not depend on the machine's load; wall time does.

    .venv/bin/python bench/bench_synthesis_suite.py [--held-out | --both | --third | --all] [--workers N] [name ...]

``--corners`` runs tests/suites/synthesis_corners.py (paths with many corners: stars,
polygons, a zig-zag, a cross, a square wave, SVG paths mixing arcs and lines; corners12).
``--probe`` runs tests/suites/synthesis_probe.py (a fourth set, for development).
``--thesis`` times the thesis ellipse from the thesis guess instead.
``--third`` runs tests/suites/synthesis_heldout2.py (the generalisation guard, written
before the tuning of synth12c); ``--all`` the three suites.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import numpy as np  # noqa: E402
import tomli_w  # noqa: E402

from robopt.cli import main as cli  # noqa: E402
from robopt.model import arm_to_dict, thesis_arm  # noqa: E402
from robopt.paths import dumps_path  # noqa: E402
from robopt.synthesis import synthesize  # noqa: E402
from suites.synthesis_heldout import HELD_OUT  # noqa: E402
from suites.synthesis_corners import CORNERS  # noqa: E402
from suites.synthesis_heldout2 import HELD_OUT2  # noqa: E402
from suites.synthesis_probe import PROBE  # noqa: E402
from suites.synthesis_paths import SUITE, resimulated_error  # noqa: E402

ACCEPT = 1e-3  # ft^2


class _Result:
    """What resimulated_error needs of a synthesis result, from the JSON."""

    def __init__(self, data, arm):
        self.arm = arm.with_(theta0=tuple(np.radians(data["theta0_deg"])))
        self.x = None if data["x"] is None else np.array(data["x"])
        self.pieces = data.get("pieces", [])  # a model in strokes
        self.times = np.array(data["times"])


def run_one(name, path, arm, tmp, extra=()):
    design, pfile = Path(tmp) / "design.toml", Path(tmp) / "path.toml"
    design.write_text(tomli_w.dumps(arm_to_dict(arm)))
    pfile.write_text(dumps_path(path))
    out = io.StringIO()
    t0, c0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(out):
        rc = cli(["synthesize", str(design), "--path", str(pfile), "--json", "--quiet", *extra])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    data = json.loads(out.getvalue())
    r = _Result(data, arm)
    e = resimulated_error(r, path, data["segments"])[0] if r.times.size else float("inf")
    ok = rc == 0 and e <= ACCEPT
    per_k = " ".join(f"K{t['K']}:{t['error']:.2g}" for t in data["terms_tried"])
    print(f"{name:45s} {'ok  ' if ok else 'FAIL'} exit {rc} K={data['terms']} "
          f"F={data['structural_error']:.3g} resim {e:.3g}  wall {wall:5.2f} s  cpu {cpu:5.2f} s  "
          f"load {os.getloadavg()[0]:.1f}  "
          f"[{per_k}]", flush=True)
    if rc != 0:
        print("    " + data["message"][:400], flush=True)
    return ok, wall, cpu


def summary(label, rows):
    if not rows:
        return
    n = len(rows)
    succ = sum(ok for ok, _, _ in rows)
    walls, cpus = [w for _, w, _ in rows], [c for _, _, c in rows]
    print(f"{label}: success {succ}/{n}; wall median {statistics.median(walls):.2f} s, "
          f"max {max(walls):.2f} s; cpu median {statistics.median(cpus):.2f} s, max {max(cpus):.2f} s",
          flush=True)


def thesis_ellipse(runs=7):
    """The thesis ellipse from the thesis guess (examples/paths/ellipse.toml, fig. 19 arm):
    median CPU seconds of ``runs`` runs after one warm-up (target <= 0.2 s)."""
    from robopt.paths import load_path
    from robopt.synthesis import thesis_guess
    path = load_path(Path(__file__).resolve().parents[1] / "examples" / "paths" / "ellipse.toml")
    synthesize(thesis_arm(), path, guess=thesis_guess(3))
    cpus = []
    for _ in range(runs):
        c0 = time.process_time()
        r = synthesize(thesis_arm(), path, guess=thesis_guess(3))
        cpus.append(time.process_time() - c0)
    print(f"thesis ellipse from the thesis guess: median {statistics.median(cpus):.3f} s CPU "
          f"(min {min(cpus):.3f}) of {runs}; F = {r.structural_error:.3g} ft^2, K = {r.terms}, "
          f"{r.nfev} evaluations", flush=True)


def main(argv):
    if "--thesis" in argv:
        thesis_ellipse()
        return
    held = "--held-out" in argv or "--both" in argv or "--all" in argv
    third = "--third" in argv or "--all" in argv
    probe = "--probe" in argv
    corners = "--corners" in argv
    dev = "--all" in argv or not ({"--held-out", "--third", "--probe", "--corners"} & set(argv))
    extra = []
    if "--workers" in argv:
        extra = ["--workers", argv[argv.index("--workers") + 1]]
    names = [a for a in argv if not a.startswith("--") and a not in extra]
    synthesize(thesis_arm(), SUITE[5][1], segments=10)  # warm-up: JIT cache load
    suites = []
    if dev:
        suites.append(("development suite", [(nm, p, thesis_arm().with_(web_speed=v)) for nm, p, v in SUITE]))
    if held:
        suites.append(("held-out suite", HELD_OUT))
    if third:
        suites.append(("third (held-out 2) suite", HELD_OUT2))
    if corners:
        suites.append(("corners suite", CORNERS))
    if probe:
        suites.append(("probe set", PROBE))
    with tempfile.TemporaryDirectory() as tmp:
        for label, suite in suites:
            rows = [run_one(nm, p, arm, tmp, extra) for nm, p, arm in suite if not names or any(s in nm for s in names)]
            summary(label, rows)


if __name__ == "__main__":
    main(sys.argv[1:])
