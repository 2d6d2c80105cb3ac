"""``robopt pickplace``: simulate the pick & place station over a shift.

Reads a scenario (docs/pickplace.md), simulates ``--products`` products
(default: the scenario's ``stream.products``) and prints the counts, the
missed rejects with their reasons, cycle times, arm utilisation, belt
slow-down and throughput, and the highest reject rate the station sustains
at full belt speed.  Exit 0 when every reject was caught, 1 when some were
missed, 2 for bad input.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from pathlib import Path

from ..errors import InputError
from ..pickplace.scenario import MAX_PRODUCTS, load_scenario
from ..pickplace.station import Station, max_sustained_reject_rate
from .common import emit_json, parse_floats
from .runs import add_record_option, record_run

NAME = "pickplace"
HELP = "pick & place station: intercept rejects on belt 1, discard them, simulate a shift"
EXAMPLE = "robopt pickplace examples/pickplace.toml --products 2000 --seed 1 --json"

EXIT_OK, EXIT_FAIL, EXIT_INPUT = 0, 1, 2


def register(parser) -> None:
    parser.add_argument("scenario", help="scenario file (TOML)")
    parser.add_argument("--products", type=int, metavar="N",
                        help="products to simulate (default: stream.products)")
    parser.add_argument("--seed", type=int, metavar="S", help="random seed (default: stream.seed)")
    parser.add_argument("--reject-probability", type=float, metavar="P",
                        help="override stream.reject_probability")
    parser.add_argument("--policy", choices=("slow", "none"), help="override belt.policy")
    parser.add_argument("--belt-accel", type=float, metavar="A",
                        help="override belt.acceleration: speed changes ramp at |dV/dt| <= A "
                             "(length/s^2, > 0)")
    parser.add_argument("--belt-speed", type=float, metavar="V",
                        help="override belt.speed V1 (design speed unit, > 0); the product "
                             "spacing (ft) is kept, so stream.rate scales with V1")
    parser.add_argument("--search-products", type=int, default=300, metavar="N",
                        help="products per run of the sustained-reject-rate search "
                             "(default 300; 0 skips the search)")
    parser.add_argument("--moves", choices=("smooth", "library", "optimal"), default="smooth",
                        help="smooth: septic moves (default); library / optimal: minimum-time "
                             "moves from the precomputed library, verified, septic fallback")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="where the move library is cached (default: not cached)")
    parser.add_argument("--workers", type=int, default=2, metavar="N",
                        help="worker processes building the library (default 2; 1..8)")
    parser.add_argument("--library-grid", metavar="NY,NV", default="9,5",
                        help="library grid: pick points along the work area, belt speeds from "
                             "0 to V1 (default 9,5)")
    parser.add_argument("--sweep", metavar="SPEC",
                        help="belt_speed=A:B:N,reject_probability=C:D:M: run the grid, write "
                             "--out (CSV or JSON) and a heat map PNG (--heatmap)")
    parser.add_argument("--out", metavar="FILE", help="sweep table, .csv or .json")
    parser.add_argument("--heatmap", metavar="PNG", help="sweep heat map (missed %%, caught/h)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_record_option(parser)


def run(args) -> int:
    sc = load_scenario(args.scenario)
    if args.products is not None and not 1 <= args.products <= MAX_PRODUCTS:
        raise InputError("--products", args.products, f"must be an integer 1..{MAX_PRODUCTS}",
                         "command line")
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed", args.seed, "must be an integer >= 0", "command line")
    p = args.reject_probability
    if p is not None and not 0.0 <= p <= 1.0:
        raise InputError("--reject-probability", p, "must be in [0, 1]", "command line")
    if not 0 <= args.search_products <= 100_000:
        raise InputError("--search-products", args.search_products, "must be 0..100000",
                         "command line")
    if args.belt_speed is not None:
        v = args.belt_speed
        if not (math.isfinite(v) and 0 < v <= 100):
            raise InputError("--belt-speed", v, "must be a speed in (0, 100]", "command line")
        sc = sc.with_(speed=float(v), rate=sc.rate * v / sc.speed)
    if args.belt_accel is not None:
        if not (math.isfinite(args.belt_accel) and args.belt_accel > 0):
            raise InputError("--belt-accel", args.belt_accel, "must be a finite number > 0",
                             "command line")
        sc = sc.with_(belt_acceleration=float(args.belt_accel))
    if not 1 <= args.workers <= 8:
        raise InputError("--workers", args.workers, "must be an integer 1..8", "command line")
    grid = parse_floats(args.library_grid, "--library-grid", count=2)
    if not all(float(g).is_integer() and 2 <= g <= 60 for g in grid):
        raise InputError("--library-grid", args.library_grid, "needs two integers 2..60",
                         "command line")
    ny, nv = int(grid[0]), int(grid[1])
    lib_kw = dict(moves=args.moves, cache_dir=args.cache_dir, workers=args.workers,
                  y_points=ny, speed_fractions=tuple(np.linspace(0.0, 1.0, nv)))
    if args.sweep is not None:
        return _sweep(args, sc, lib_kw)
    t0 = time.perf_counter()
    st = Station(sc, **lib_kw)
    res = st.run(args.products, args.seed, p, args.policy, keep=False)
    wall = time.perf_counter() - t0
    sust = None
    if args.search_products:
        sust = max_sustained_reject_rate(sc, args.search_products,
                                         sc.seed if args.seed is None else args.seed, station=st)
    u = sc.arm.unit_names
    out = {"scenario": str(args.scenario), **res.summary(),
           "missed_list": [{"product": k, "reason": r} for k, r in res.missed_list],
           "max_sustained_reject_rate": None if sust is None else sust["rate"],
           "max_sustained_reject_probability": None if sust is None else sust["probability"],
           "max_sustained_reject_probability_resolution": None if sust is None else sust["resolution"],
           "max_sustained_reject_rate_resolution": None if sust is None else sust["rate_resolution"],
           "belt_speed": sc.speed, "rate": sc.rate, "moves": args.moves,
           "belt_acceleration": sc.belt_acceleration,
           "place": sc.place_kind, "policy": args.policy or sc.policy,
           "seed": sc.seed if args.seed is None else args.seed,
           "wall_time": wall,
           "units": {"time": "s", "length": u["length"], "speed": u["speed"],
                     "throughput": "products/s", "max_sustained_reject_rate": "rejects/s",
                     "utilisation": "fraction of the run", "torque": u["torque"],
                     "phase_share": "fraction of the run", "belt_speed": u["speed"],
                     "belt_acceleration": u["length"] + "/s^2",
                     "rate": "products/s"}}
    from ..model import arm_to_dict, read_toml
    record_run(args, "pickplace", design=arm_to_dict(sc.arm), design_name=sc.arm.name or "pickplace arm",
               scenario=read_toml(args.scenario), scenario_name=Path(args.scenario).stem,
               params={"products": args.products, "seed": out["seed"], "policy": out["policy"]},
               result=out, cpu={"simulation": wall},
               summary={k: out[k] for k in ("products", "rejects", "caught", "missed")})
    if args.json:
        emit_json(out)
    else:
        print(_text(out))
    if res.missed:  # exit 1 says why, in one line
        reasons = ", ".join(f"{k} {r}" for r, k in sorted(out["missed_reasons"].items()))
        print(f"robopt pickplace: {res.missed} of {res.rejects} rejects missed ({reasons})", file=sys.stderr)
    return EXIT_OK if res.missed == 0 else EXIT_FAIL


def _text(o) -> str:
    lines = [f"scenario {o['scenario']} (policy {o['policy']}, place {o['place']}, seed {o['seed']})",
             f"products {o['products']}, rejects {o['rejects']}, caught {o['caught']}, "
             f"missed {o['missed']}"]
    for r, k in sorted(o["missed_reasons"].items()):
        lines.append(f"  missed ({r}): {k}")
    lines += [f"cycle time mean {o['cycle_time_mean']:.4g} s, max {o['cycle_time_max']:.4g} s; "
              f"arm utilisation {100 * o['utilisation']:.1f} %",
              f"belt 1 slowed for {o['belt_slowdown_time']:.4g} s of {o['duration']:.4g} s; "
              f"throughput {o['throughput']:.4g} products/s (nominal {o['nominal_throughput']:.4g},"
              f" loss {100 * o['throughput_loss']:.2f} %)",
              f"plan time mean {1e3 * o['plan_time_mean']:.3g} ms, max "
              f"{1e3 * o['plan_time_max']:.3g} ms, median {1e3 * o['plan_time_median']:.3g} ms "
              f"(moves {o['moves']}, {o['fallbacks']} septic fallbacks); run {o['wall_time']:.3g} s"]
    lines.append("share of the run: " + ", ".join(f"{k} {100 * v:.1f} %"
                                                  for k, v in o["phase_share"].items()))
    if o["max_sustained_reject_rate"] is not None:
        res = o["max_sustained_reject_probability_resolution"]
        p = o["max_sustained_reject_probability"]
        rate, rres = o["max_sustained_reject_rate"], o["max_sustained_reject_rate_resolution"]
        if res == 0:
            lines.append(f"highest reject rate sustained at full belt speed: every product "
                         f"(p = 1), {rate:.3g} rejects/s")
        else:
            lines.append(f"highest reject rate sustained at full belt speed: "
                         f"{_to(rate, rres)} rejects/s (p = {_to(p, res)}; bisection resolution "
                         f"{_to(res, res)} in p, {_to(rres, rres)} rejects/s)")
    return "\n".join(lines)


def _to(x: float, res: float) -> str:
    """x printed to the decimals its resolution supports (one significant digit of res)."""
    if res <= 0 or not math.isfinite(res):
        return f"{x:.4g}"
    d = max(0, -math.floor(math.log10(res)))
    return f"{x:.{d}f}"


def parse_sweep(text: str) -> dict:
    """'belt_speed=A:B:N,reject_probability=C:D:M' -> {name: values}."""
    allowed = {"belt_speed": (1e-6, 100.0), "reject_probability": (0.0, 1.0)}
    out = {}
    for part in [p for p in str(text).split(",") if p.strip()]:
        name, _, spec = part.partition("=")
        name = name.strip()
        if name not in allowed or name in out:
            raise InputError("--sweep", text, "needs belt_speed=A:B:N and/or "
                             "reject_probability=C:D:M, each once", "command line")
        bits = spec.split(":")
        try:
            a, b, n = float(bits[0]), float(bits[1]), int(bits[2])
        except (ValueError, IndexError):
            raise InputError("--sweep", part, "must be NAME=A:B:N (numbers, N an integer)",
                             "command line") from None
        lo, hi = allowed[name]
        if len(bits) != 3 or not (lo <= a <= hi and lo <= b <= hi) or not 1 <= n <= 50 or \
                not (math.isfinite(a) and math.isfinite(b)):
            raise InputError("--sweep", part, f"{name} values must be in [{lo:g}, {hi:g}], "
                             "N in 1..50", "command line")
        out[name] = np.linspace(a, b, n)
    if not out:
        raise InputError("--sweep", text, "is empty", "command line")
    return out


def _sweep(args, sc, lib_kw) -> int:
    grid = parse_sweep(args.sweep)
    speeds = grid.get("belt_speed", np.array([sc.speed]))
    probs = grid.get("reject_probability",
                     np.array([sc.reject_probability if args.reject_probability is None
                               else args.reject_probability]))
    if args.out is not None and not str(args.out).lower().endswith((".csv", ".json")):
        raise InputError("--out", args.out, "must end in .csv or .json", "command line")
    if args.heatmap is not None and not str(args.heatmap).lower().endswith(".png"):
        raise InputError("--heatmap", args.heatmap, "must end in .png", "command line")
    seed = sc.seed if args.seed is None else args.seed
    rows = []
    for v in speeds:
        s2 = sc.with_(speed=float(v), rate=sc.rate * float(v) / sc.speed)
        st = Station(s2, **lib_kw)
        for p in probs:
            r = st.run(args.products, seed, float(p), args.policy, keep=False)
            hours = r.duration / 3600.0
            rows.append({"belt_speed": float(v), "reject_probability": float(p),
                         "products": r.products, "rejects": r.rejects, "caught": r.caught,
                         "missed": r.missed,
                         "missed_percent": 100.0 * r.missed / r.rejects if r.rejects else 0.0,
                         "caught_per_hour": r.caught / hours if hours > 0 else 0.0,
                         "throughput": r.throughput, "utilisation": r.utilisation,
                         "cycle_time_mean": r.cycle_time_mean, "duration": r.duration,
                         "missed_reasons": r.missed_reasons})
    u = sc.arm.unit_names
    out = {"scenario": str(args.scenario), "moves": args.moves, "seed": seed,
           "policy": args.policy or sc.policy, "rows": rows,
           "units": {"belt_speed": u["speed"], "missed_percent": "% of rejects",
                     "caught_per_hour": "rejects/h", "throughput": "products/s",
                     "cycle_time_mean": "s", "duration": "s"}}
    if args.out:
        _write_table(args.out, out)
    if args.heatmap:
        from ..report.heatmap import sweep_heatmap
        sweep_heatmap(rows, args.heatmap, speed_unit=u["speed"])
    if args.json:
        emit_json(out)
    else:
        print(f"sweep of {args.scenario} (moves {args.moves}, seed {seed}): "
              f"belt speed [{u['speed']}], reject probability, missed %, caught per hour")
        for r in rows:
            print(f"  {r['belt_speed']:.3g} {u['speed']}  p {r['reject_probability']:.3g}: missed "
                  f"{r['missed_percent']:.1f} % of {r['rejects']} rejects, caught "
                  f"{r['caught_per_hour']:.0f} per hour")
    return EXIT_OK


def _write_table(path, out) -> None:
    import csv
    import json
    if str(path).lower().endswith(".json"):
        from .common import to_json
        Path(path).write_text(to_json(out) + "\n")
        return
    keys = [k for k in out["rows"][0] if k != "missed_reasons"] + ["missed_reasons"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in out["rows"]:
            w.writerow([json.dumps(r[k], sort_keys=True) if k == "missed_reasons" else r[k]
                        for k in keys])
