"""Running a study on Dask, streaming every evaluation to the project store.

* The cluster: an embedded ``distributed.LocalCluster`` of ``workers``
  single-threaded worker processes by default, or an existing scheduler at
  ``scheduler`` (``tcp://host:port``; workers started with ``dask worker``).
* Each evaluation is :func:`robopt.study.evaluate.evaluate` of a plain dict
  (the design and the jobs) — a pure function, so any worker may run it.
* The study is a run of kind ``study`` in the store (params: the study, its
  fingerprint; result: the table, the front, the files written).  Every
  finished evaluation is appended at once (flushed, fsync-ed) to the
  sidecar evaluation log ``<store>.studies/<name>-<fingerprint>.jsonl`` —
  one JSON object per line — so a killed study loses nothing finished;
  ``resume=True`` reads the log and evaluates only the points not in it
  (failures of the cluster itself — a lost worker — are tried again).
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..store import Store, StoreError, plain
from . import methods
from .designs import build_design
from .evaluate import evaluate
from .spec import OBJECTIVE_UNITS, OBJECTIVES, Study

CLUSTER_FAILURE = "cluster:"


class EvaluationLog:
    """The append-only JSONL log of a study's evaluations (one record a line)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def load(self) -> dict:
        out = {}
        if not self.path.exists():
            return out
        with self.path.open(encoding="utf-8") as f:
            for line in f:
                line = line.strip()
                if not line:
                    continue
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:  # a line cut short by a kill
                    continue
                if isinstance(rec, dict) and "key" in rec:
                    out[rec["key"]] = rec
        return out

    def reset(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text("", encoding="utf-8")

    def append(self, rec: dict) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", encoding="utf-8") as f:
            f.write(json.dumps(plain(rec), allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())


def log_path(store_path, study: Study) -> Path:
    p = Path(store_path)
    return p.parent / (p.name + ".studies") / f"{study.name}-{study.digest()}.jsonl"


def make_client(scheduler: str | None, workers: int | None):
    """(client, cluster or None): an existing scheduler, or an embedded LocalCluster."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            return Client(scheduler, timeout="15s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError("--scheduler", scheduler, f"cannot connect to a Dask scheduler "
                             f"there ({type(exc).__name__}); start one with 'dask scheduler'",
                             "command line") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, worker_dashboard_address=None,
                           # no dashboard; the scheduler's health/metrics endpoint on loopback
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


@dataclass
class StudyResult:
    """What a study produced: every record (first-evaluation order), the front, the best."""

    study: Study
    records: list
    pareto: list            # indices into records
    best: int | None        # index into records
    run_id: int | None
    log_file: Path
    reused: int             # records taken from the log (resume)
    files: dict             # name -> path written
    seconds: float

    @property
    def failed(self) -> int:
        return sum(r["status"] == "failed" for r in self.records)

    @property
    def infeasible(self) -> int:
        return sum(r["status"] == "infeasible" for r in self.records)

    def pareto_list(self) -> list[dict]:
        return [{"design": self.records[i]["point"], "key": self.records[i]["key"],
                 "objectives": self.records[i]["objectives"]} for i in self.pareto]

    def summary(self) -> dict:
        units = units_of(self.study)
        best = None if self.best is None else self.records[self.best]
        return {
            "study": self.study.name,
            "evaluated": len(self.records),
            "failed": self.failed,
            "infeasible": self.infeasible,
            "reused": self.reused,
            "pareto": self.pareto_list(),
            "best": None if best is None else {"design": best["point"],
                                               "objectives": best["objectives"],
                                               "select": self.study.select},
            "best_design_file": self.files.get("best_design"),
            "objectives": [{"name": o, "sense": OBJECTIVES[o][0], "unit": units[o],
                            "description": OBJECTIVES[o][2]} for o in self.study.objectives],
            "variables": [v.name for v in self.study.variables],
            "method": self.study.method,
            "files": self.files,
            "log_file": str(self.log_file),
            "run_id": self.run_id,
            "seconds": self.seconds,
        }


def units_of(study: Study) -> dict:
    from ..model import UNITS
    u = UNITS[study.units]
    return {o: (u.get(OBJECTIVE_UNITS[o], OBJECTIVE_UNITS[o]) if OBJECTIVE_UNITS[o] else "price")
            for o in OBJECTIVES}


def make_task(study: Study, point: dict, key: str) -> dict:
    design, info = build_design(study, point)
    return {"key": key, "point": point, "design": design, "info": info,
            "objectives": list(study.objectives), "constraints": dict(study.constraints),
            "pickplace": None if study.pickplace is None else {
                k: study.pickplace[k] for k in ("scenario", "products", "search_products")},
            "jobs": [{"name": j.name, "path": j.path, "torque_max": j.torque_max,
                      "redundancy": j.redundancy, "hold": j.hold, "elbow": j.elbow,
                      "samples": j.samples, "grid": j.grid, "free_nodes": j.free_nodes,
                      "free_end": j.free_end, "free_recheck": j.free_recheck}
                     for j in study.jobs],
            "move": study.move}


def run_study(study: Study, *, store_path, scheduler: str | None = None,
              workers: int | None = None, resume: bool = False, out_dir=None,
              progress=None, client=None) -> StudyResult:
    """Evaluate the study on Dask; write the table, the front and the best design.

    ``progress(done, total, record)`` is called after each evaluation
    (``total`` is the size of the current batch; a whole NSGA-II run has
    ``generations`` batches).  ``client``: an existing ``distributed.Client``
    (then ``scheduler`` and ``workers`` are ignored and it is not closed).
    Raises InputError for an unusable store or scheduler.
    """
    t0 = time.perf_counter()
    try:
        store = Store(store_path, create=True)
    except StoreError as exc:
        raise InputError("store", str(store_path), str(exc), "--store") from None
    log = EvaluationLog(log_path(store.path, study))
    done = log.load() if resume else {}
    if not resume:
        log.reset()
    done = {k: r for k, r in done.items()
            if not (r.get("status") == "failed" and str(r.get("reason", "")).startswith(
                CLUSTER_FAILURE))}
    reused_keys: set = set()
    order: list[str] = []
    records: dict = {}
    own = client is None
    cluster = None
    run_id = None
    try:
        if own:
            client, cluster = make_client(scheduler, workers)
        with store:
            did = store.save_design(study.name + "-base", plain(study.base))
            pid = (store.save_path(study.jobs[0].name, plain(study.jobs[0].path))
                   if study.jobs else None)
            run_id = store.start_run("study", did, pid, plain({
                "study": study.source, "name": study.name, "fingerprint": study.digest(),
                "method": study.method, "objectives": list(study.objectives),
                "variables": [v.name for v in study.variables], "log_file": str(log.path),
                "resume": resume, "scheduler": scheduler or "embedded LocalCluster",
                "workers": len(client.scheduler_info().get("workers", {}))}), label=study.name)

            def evaluate_batch(points):
                from distributed import as_completed
                keys = [methods.point_key(p) for p in points]
                futures, fut_key, pending = [], {}, set()
                total = len(set(keys) - set(records))  # new to this run (the log's included)
                count = 0

                def finish(k, rec):  # a new evaluation (or failure): logged, kept, counted
                    nonlocal count
                    log.append(rec)
                    records[k] = rec
                    order.append(k)
                    count += 1
                    if progress:
                        progress(count, total, rec)

                for p, k in zip(points, keys):
                    if k in records or k in pending:
                        continue
                    if k in done:
                        records[k] = done[k]
                        reused_keys.add(k)
                        order.append(k)
                        count += 1
                        if progress:
                            progress(count, total, done[k])
                        continue
                    try:
                        task = make_task(study, p, k)
                    except Exception as exc:  # the design itself is invalid (e.g. cg > length)
                        finish(k, {"key": k, "point": p, "status": "failed", "objectives": {},
                                 "checks": [], "seconds": 0.0,
                                 "reason": f"{type(exc).__name__}: {exc}"})
                        continue
                    f = client.submit(evaluate, task, key=f"robopt-eval-{study.digest()}-{k}",
                                      pure=False)
                    futures.append(f)
                    fut_key[f.key] = k
                    pending.add(k)
                point_of = dict(zip(keys, points))
                for f in as_completed(futures):
                    k = fut_key[f.key]
                    try:
                        rec = f.result()
                    except Exception as exc:  # the cluster lost it (a worker died, ...)
                        rec = {"key": k, "point": point_of[k], "status": "failed",
                               "objectives": {}, "checks": [], "seconds": 0.0,
                               "reason": f"{CLUSTER_FAILURE} {type(exc).__name__}: {exc}"}
                    f.release()
                    finish(k, rec)
                return [records[k] for k in keys]

            if study.method["kind"] == "nsga2":
                methods.nsga2(study, evaluate_batch)
            else:
                evaluate_batch(methods.fixed_points(study))
            recs = [records[k] for k in order]
            result = _finish(study, recs, run_id, log.path, len(reused_keys), out_dir, t0)
            store.finish_run(run_id, plain({**result.summary(), "table": table_rows(study, recs)}),
                             cpu={"evaluations": float(sum(r.get("seconds", 0.0) for r in recs)),
                                  "wall": result.seconds},
                             summary=plain({k: result.summary()[k] for k in
                                            ("evaluated", "failed", "infeasible")}
                                           | {"pareto": len(result.pareto),
                                              "best": result.summary()["best"]}))
            return result
    except BaseException as exc:
        if run_id is not None:
            try:
                with Store(store_path) as st:
                    st.fail_run(run_id, f"{type(exc).__name__}: {exc}; {len(records)} evaluations "
                                        f"kept in {log.path}: run again with --resume")
            except Exception:
                pass
        raise
    finally:
        store.close()
        if own and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _finish(study, recs, run_id, log_file, reused, out_dir, t0) -> StudyResult:
    ok = [i for i, r in enumerate(recs) if r["status"] == "ok"]
    objs = np.array([[recs[i]["objectives"][o] for o in study.objectives] for i in ok])
    front = [ok[j] for j in methods.pareto_indices(objs, study.senses())] if ok else []
    best = None
    if front:
        j = study.objectives.index(study.select)
        sign = -1.0 if study.senses()[j] == "max" else 1.0
        best = min(front, key=lambda i: (sign * recs[i]["objectives"][study.select], i))
    files = {}
    if out_dir is not None:
        files = write_outputs(study, recs, front, best, out_dir)
    return StudyResult(study, recs, front, best, run_id, Path(log_file), reused, files,
                       time.perf_counter() - t0)


def table_rows(study: Study, recs) -> list[dict]:
    """One flat row per evaluated design: variables, status, objectives, reason."""
    rows = []
    for r in recs:
        row = {"key": r["key"], "status": r["status"]}
        row.update({v.name: r["point"].get(v.name) for v in study.variables})
        row.update({o: r["objectives"].get(o) for o in study.objectives})
        row["reason"] = r.get("reason") or ""
        row["seconds"] = r.get("seconds", 0.0)
        rows.append(row)
    return rows


def write_outputs(study: Study, recs, front, best, out_dir) -> dict:
    """evaluations.csv / .json, pareto.json and best.toml in ``out_dir``; name -> path."""
    import tomli_w
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = table_rows(study, recs)
    units = units_of(study)
    cols = ["key", "status"] + [v.name for v in study.variables] + \
        [f"{o} [{units[o]}]" for o in study.objectives] + ["reason", "seconds"]
    with (out / "evaluations.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for row in rows:
            w.writerow([row["key"], row["status"]] + [row[v.name] for v in study.variables]
                       + ["" if row[o] is None else repr(float(row[o])) for o in study.objectives]
                       + [row["reason"], f"{row['seconds']:.4f}"])
    meta = {"study": study.name, "units": {o: units[o] for o in study.objectives},
            "senses": dict(zip(study.objectives, study.senses()))}
    (out / "evaluations.json").write_text(json.dumps(plain({**meta, "rows": rows}),
                                                     allow_nan=False, indent=1), encoding="utf-8")
    (out / "pareto.json").write_text(json.dumps(plain({**meta, "pareto": [
        {"key": recs[i]["key"], "design": recs[i]["point"], "objectives": recs[i]["objectives"]}
        for i in front]}), allow_nan=False, indent=1), encoding="utf-8")
    files = {"table_csv": str(out / "evaluations.csv"), "table_json": str(out / "evaluations.json"),
             "pareto_json": str(out / "pareto.json")}
    if best is not None:
        design, info = build_design(study, recs[best]["point"])
        design["name"] = f"{study.name}: best by {study.select}"
        head = [f"# Best design of study '{study.name}' by {study.select} "
                f"({OBJECTIVES[study.select][0]}imise), written by robopt study.",
                f"# Units: {study.units}; angles in degrees, absolute."]
        for o in study.objectives:
            head.append(f"# {o} = {recs[best]['objectives'][o]!r} {units[o]}")
        head.append(f"# variables: {json.dumps(recs[best]['point'])}")
        if info["motors"] is not None:
            head.append(f"# motors T12.. : {', '.join(info['motors'])}; gear {info['gear']}")
        text = "\n".join(head) + "\n" + tomli_w.dumps(_finite(design))
        (out / "best.toml").write_text(text, encoding="utf-8")
        files["best_design"] = str(out / "best.toml")
    return files


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError("non-finite value in a design")
    return obj
