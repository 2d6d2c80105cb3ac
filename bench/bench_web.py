"""Web API latency while jobs run (issues #17.4 and #15.5).

Starts the web app as its own process on a free loopback port (``robopt serve``,
jobs in worker processes; with ``--threads`` the old in-process thread jobs, for
the ratio), then measures request latency seen by clients that each send
``GET /api/health`` and ``POST /api/designs/validate`` (the thesis design) back to
back:

1. 50 parallel clients, no job running;
2. 50 parallel clients while two maximum-size syntheses run (100 segments, 4
   terms, automatic guesses, 10 starts, polish — the API's caps); one that ends
   within the phase is replaced at once, so two run throughout;
3. one client while the same two syntheses run.

Each loaded phase is repeated ``--repeats`` times; medians over the repeats of
p50/p95/max are printed (milliseconds).  Targets: phase 2 p95 <= 50 ms, phase 3
p95 <= 20 ms.  The clients are asyncio tasks (httpx) in this process.

    .venv/bin/python bench/bench_web.py [--seconds 6] [--repeats 3] [--period 0.25] [--threads]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
failed: list[float] = []  # requests of the last load() that got no 200 (errors, dropped connections)
BIG = {"segments": 100, "terms": 4, "guess": "auto", "starts": 10, "polish": True}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(store: str, threads: bool):
    port = free_port()
    if threads:
        code = ("import uvicorn, sys; from robopt.web import create_app; "
                f"uvicorn.run(create_app({store!r}, isolate=False), host='127.0.0.1', port={port}, "
                "log_level='warning')")
        cmd = [sys.executable, "-c", code]
    else:
        cmd = [str(Path(sys.executable).with_name("robopt")), "serve", "--port", str(port), "--store", store]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    base = f"http://127.0.0.1:{port}"
    t0 = time.time()
    while True:
        try:
            if httpx.get(base + "/api/health", timeout=1).status_code == 200:
                return proc, base
        except httpx.HTTPError:
            pass
        if proc.poll() is not None or time.time() - t0 > 60:
            raise SystemExit(f"server did not start: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.1)


async def load(base: str, clients: int, seconds: float, design: dict, period: float = 0.25) -> list[float]:
    """Each client sends a request every ``period`` s (random phase; 0: back to back)."""
    lat: list[float] = []
    failed.clear()
    body = json.dumps({"design": design})
    end = time.perf_counter() + seconds

    async def one(c: httpx.AsyncClient):
        k = 0
        nxt = time.perf_counter() + random.uniform(0, period)
        while time.perf_counter() < end:
            if period:
                await asyncio.sleep(max(0.0, nxt - time.perf_counter()))
                nxt += period
            t = time.perf_counter()
            try:
                if k % 2 == 0:
                    r = await c.get(base + "/api/health")
                else:
                    r = await c.post(base + "/api/designs/validate", content=body,
                                     headers={"content-type": "application/json"})
                ok = r.status_code == 200
            except httpx.HTTPError:  # a dropped connection counts, it does not end the bench
                ok = False
            lat.append(time.perf_counter() - t)
            if not ok:
                failed.append(time.perf_counter() - t)
            k += 1
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(timeout=30, limits=limits) as c:
        await asyncio.gather(*(one(c) for _ in range(clients)))
    return lat


def stats(lat: list[float]) -> dict:
    q = statistics.quantiles(lat, n=100, method="inclusive")
    return {"n": len(lat), "p50": 1e3 * statistics.median(lat), "p95": 1e3 * q[94], "max": 1e3 * max(lat),
            "failed": len(failed)}


def submit(base, design, path) -> int:
    r = httpx.post(base + "/api/jobs", json={"kind": "synthesize", "design": design, "path": path,
                                             "params": BIG}, timeout=30)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def status(base, i) -> str:
    return httpx.get(f"{base}/api/jobs/{i}", timeout=30).json()["status"]


def submit_two(base, design, path) -> list[int]:
    ids = [submit(base, design, path) for _ in range(2)]
    t0 = time.time()
    while any(status(base, i) != "running" for i in ids):
        if time.time() - t0 > 60:
            raise SystemExit("the syntheses did not start")
        time.sleep(0.1)
    time.sleep(1.0)  # past the workers' start-up
    return ids


async def keep_two(base, design, path, ids: list[int], seconds: float) -> int:
    """While the phase lasts, replace a synthesis that ends by a new one, so that two run
    throughout; returns how many were started in the phase."""
    started = 0
    end = time.perf_counter() + seconds
    async with httpx.AsyncClient(timeout=30) as c:
        while time.perf_counter() < end:
            await asyncio.sleep(0.2)
            for k, i in enumerate(ids):
                if (await c.get(f"{base}/api/jobs/{i}")).json()["status"] != "running":
                    r = await c.post(base + "/api/jobs", json={"kind": "synthesize", "design": design,
                                                               "path": path, "params": BIG})
                    ids[k] = r.json()["id"]
                    started += 1
    return started


async def loaded(base, clients, seconds, design, path, ids, period):
    lat, started = await asyncio.gather(load(base, clients, seconds, design, period),
                                        keep_two(base, design, path, ids, seconds))
    return lat, started


def cancel(base, ids):
    for i in ids:
        httpx.post(f"{base}/api/jobs/{i}/cancel", timeout=30)
    time.sleep(1.2)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=6.0, help="length of each measured phase (s)")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each loaded phase")
    ap.add_argument("--period", type=float, default=0.25, help="s between a client's requests (0: back to back)")
    ap.add_argument("--threads", action="store_true", help="jobs on threads in the server (the old way)")
    args = ap.parse_args(argv if argv is not None else [])
    with tempfile.TemporaryDirectory() as tmp:
        proc, base = start_server(os.path.join(tmp, "store.db"), args.threads)
        try:
            ex = httpx.get(base + "/api/examples", timeout=30).json()
            design, path = ex["designs"]["thesis-1984"], ex["paths"]["ellipse"]
            asyncio.run(load(base, 5, 1.0, design))  # warm-up
            rows = {"idle, 50 clients": [stats(asyncio.run(load(base, 50, args.seconds, design, args.period)))]}
            for label, clients in (("2 syntheses, 50 clients", 50), ("2 syntheses, 1 client", 1)):
                rows[label] = []
                for _ in range(args.repeats):
                    ids = submit_two(base, design, path)
                    lat, started = asyncio.run(loaded(base, clients, args.seconds, design, path, ids,
                                                      args.period))
                    if started:
                        print(f"note: {started} synthesis(es) ended during '{label}' and were "
                              "replaced at once, keeping two running")
                    cancel(base, ids)
                    rows[label].append(stats(lat))
        finally:
            proc.terminate()
            proc.wait(10)
    mode = "thread jobs (isolate=False)" if args.threads else "process jobs (robopt serve)"
    print(f"web API latency, {mode}; health + design validation, a request per client every "
          f"{args.period:g} s, {args.seconds:g} s per phase, "
          f"medians of {args.repeats} repeats (ms)")
    print(f"{'phase':28s}{'requests':>10s}{'p50':>9s}{'p95':>9s}{'max':>9s}{'failed':>8s}")
    out = {}
    for label, rs in rows.items():
        med = {k: statistics.median(r[k] for r in rs) for k in ("n", "p50", "p95", "max")}
        med["failed"] = sum(r["failed"] for r in rs)
        out[label] = med
        print(f"{label:28s}{med['n']:10.0f}{med['p50']:9.1f}{med['p95']:9.1f}{med['max']:9.1f}{med['failed']:8d}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
