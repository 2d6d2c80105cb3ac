"""Study benchmark (issue #14): evaluations per second on 1 and 2 Dask workers per objective kind.

The fig. 19 arm on the thesis ellipse with the example catalogue (examples/motors.toml), a
Sobol study of the three link lengths and the motor; per objective kind, the same N points on
an embedded LocalCluster of 1 and of 2 worker processes (cluster started and warmed outside the
timing; the timing includes building the designs, Dask scheduling, the store and the
evaluation log), and serially in this process without Dask.

    python bench/bench_study.py            # N = 64 (lap/vmax), 8 (vmax_optimal skipped by default)
    python bench/bench_study.py --optimal  # also vmax_optimal on 4 points
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "examples"

BODY = """
name = "bench-{kind}"
design = "{ex}/thesis-1984.toml"
objectives = [{objs}]
[catalogue]
file = "{ex}/motors.toml"
[job]
path = "{ex}/paths/ellipse.toml"
hold_deg = 0.0
[constraints]
continuous_torque = false
[[variable]]
name = "link[0].length"
min = 1.55
max = 1.7
[[variable]]
name = "link[1].length"
min = 1.2
max = 1.35
[[variable]]
name = "link[2].length"
min = 0.8
max = 1.0
[[variable]]
name = "motor"
[method]
kind = "sobol"
samples = {n}
seed = 1
"""

KINDS = {"mass+cost only": ('"moving_mass", "motor_cost"', 256),
         "vmax_tool": ('"vmax_tool", "moving_mass"', 64),
         "lap_time_optimal": ('"lap_time_optimal", "moving_mass"', 64),
         "vmax_optimal": ('"vmax_optimal", "moving_mass"', 4)}


def study(kind, tmp):
    from robopt.study import load_study
    objs, n = KINDS[kind]
    f = Path(tmp) / f"{kind.replace(' ', '_').replace('+', '_')}.toml"
    f.write_text(BODY.format(kind=kind.replace(" ", "_").replace("+", "_"), ex=EX, objs=objs, n=n))
    return load_study(f)


def main(argv=()):
    from distributed import Client, LocalCluster
    from robopt.study import evaluate, fixed_points, make_task, point_key, run_study
    kinds = [k for k in KINDS if k != "vmax_optimal" or "--optimal" in argv]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for w in (1, 2):
            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None,
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            client = Client(cluster)
            start = time.perf_counter() - t0
            for kind in kinds:
                st = study(kind, tmp)
                # warm every worker (imports, compiled kernels) on this kind
                run_study(st, store_path=Path(tmp) / "warm.db", client=client)
                t1 = time.perf_counter()
                r = run_study(st, store_path=Path(tmp) / f"w{w}.db", client=client)
                dt = time.perf_counter() - t1
                cpu = sum(x["seconds"] for x in r.records)
                rows.append((kind, w, len(r.records), dt, len(r.records) / dt, cpu / len(r.records)))
                print(f"{kind:18s} workers {w}: {len(r.records):4d} evaluations in {dt:7.2f} s = "
                      f"{len(r.records) / dt:7.2f} eval/s (mean {1e3 * cpu / len(r.records):.1f} ms "
                      f"per evaluation on the worker); cluster start {start:.1f} s", flush=True)
            client.close()
            cluster.close()
        for kind in kinds:  # serial, in this process, no Dask
            st = study(kind, tmp)
            pts = fixed_points(st)
            evaluate(make_task(st, pts[0], "warm"))
            t1 = time.perf_counter()
            for p in pts:
                evaluate(make_task(st, p, point_key(p)))
            dt = time.perf_counter() - t1
            print(f"{kind:18s} serial, no Dask: {len(pts) / dt:7.2f} eval/s", flush=True)
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
