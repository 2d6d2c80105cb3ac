"""Default synthesis on the varied path suite (issue #12).

Runs `robopt.synthesis.synthesize` with default settings (20 segments, automatic
model order, automatic starts) on every path of tests/suites/synthesis_paths.py
with the thesis's fig. 19 arm, and reports per path: converged, the model order K
used, the structural error per K, the error re-computed by an independent
re-simulation (ft^2), wall and CPU seconds; then the success rate (converged and
re-simulated error <= 1e-3 ft^2) and the median / max times.  The time budgets
inside the synthesis run on CPU time, so what is tried does not depend on the
machine's load; wall time does.

    .venv/bin/python bench/bench_synthesis_suite.py [name ...]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from robopt.model import thesis_arm  # noqa: E402
from robopt.synthesis import synthesize  # noqa: E402
from suites.synthesis_paths import SUITE, resimulated_error  # noqa: E402

ACCEPT = 1e-3  # ft^2


def main(names=()):
    synthesize(thesis_arm(), SUITE[5][1], segments=10)  # warm-up: JIT cache load
    rows = []
    for name, path, v in SUITE:
        if names and name not in names:
            continue
        arm = thesis_arm().with_(web_speed=v)
        t0, c0 = time.perf_counter(), time.process_time()
        r = synthesize(arm, path)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        e, _ = resimulated_error(r, path, 20) if r.times.size else (float("inf"), None)
        ok = r.converged and e <= ACCEPT
        per_k = " ".join(f"K{t['K']}:{t['error']:.2g}" for t in r.terms_tried)
        print(f"{name:30s} {'ok  ' if ok else 'FAIL'} K={r.terms} F={r.structural_error:.3g} "
              f"resim {e:.3g}  wall {wall:5.2f} s  cpu {cpu:5.2f} s  [{per_k}]", flush=True)
        rows.append((ok, wall, cpu))
    n = len(rows)
    succ = sum(ok for ok, _, _ in rows)
    walls, cpus = [w for _, w, _ in rows], [c for _, _, c in rows]
    print(f"success {succ}/{n}; wall median {statistics.median(walls):.2f} s, max {max(walls):.2f} s; "
          f"cpu median {statistics.median(cpus):.2f} s, max {max(cpus):.2f} s")


if __name__ == "__main__":
    main(tuple(sys.argv[1:]))
