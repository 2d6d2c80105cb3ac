"""robopt runs: the project store's runs — list, show, compare, export."""

from __future__ import annotations

import argparse
import os
import sqlite3

from ..errors import InputError
from ..store import ENV_VAR, DEFAULT_FILE, STATUSES, Store, StoreError, plain, write_fallback
from .common import emit_json

NAME = "runs"
HELP = ("List, show, compare and export the runs in the project store "
        f"(SQLite; --store PATH, ${ENV_VAR}, or ./{DEFAULT_FILE}).")
EXAMPLE = ("robopt runs list --limit 10\n  robopt runs show 7 --json\n  robopt runs compare 7 8\n"
           "  robopt runs export 7 --out exported/run-7")


def add_store_option(p, nested: bool = False) -> None:
    # nested (an action's parser): SUPPRESS, so `runs --store X list` keeps X
    p.add_argument("--store", metavar="PATH", default=argparse.SUPPRESS if nested else None,
                   help=f"project store file (default: ${ENV_VAR} or ./{DEFAULT_FILE})")


def open_store(args, *, create: bool = False) -> Store:
    """The store named by --store / $ROBOPT_STORE / ./robopt.db; InputError if unusable."""
    path = getattr(args, "store", None) or os.environ.get(ENV_VAR) or DEFAULT_FILE
    try:
        return Store(path, create=create)
    except StoreError as exc:
        raise InputError("store", path, str(exc), "--store") from None


def register(p):
    add_store_option(p)
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    fmt = argparse.RawDescriptionHelpFormatter
    ls = sub.add_parser("list", help="the newest runs first", formatter_class=fmt,
                        epilog="example:\n  robopt runs list --kind synthesis --status done --json")
    ls.add_argument("--kind", help="only runs of this kind (analysis, synthesis, demo, ...)")
    ls.add_argument("--status", choices=STATUSES, metavar="STATUS",
                    help="only runs with this status: " + ", ".join(f"'{s}'" for s in STATUSES))
    ls.add_argument("--design", metavar="NAME", help="only runs of this design (any version)")
    ls.add_argument("--limit", type=int, default=20, help="at most N runs (default 20)")
    sh = sub.add_parser("show", help="one run: design, parameters, CPU times, summary",
                        formatter_class=fmt, epilog="example:\n  robopt runs show 7 --json --result")
    sh.add_argument("run_id", metavar="RUN_ID")
    sh.add_argument("--result", action="store_true", help="with --json: include the full result")
    cp = sub.add_parser("compare", help="runs side by side; the fields that differ first",
                        formatter_class=fmt, epilog="example:\n  robopt runs compare 7 8 9 --all")
    cp.add_argument("run_ids", metavar="RUN_ID", nargs="+")
    cp.add_argument("--all", action="store_true", help="show the equal fields too")
    ex = sub.add_parser("export", help="write run.json and CSV tables of a run",
                        formatter_class=fmt, epilog="example:\n  robopt runs export 7 --out exported/run-7")
    ex.add_argument("run_id", metavar="RUN_ID")
    ex.add_argument("--out", metavar="DIR", help="output folder (default exported/run-ID)")
    for sp in (ls, sh, cp, ex):
        add_store_option(sp, nested=True)
        sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _fmt(v, width=None) -> str:
    if isinstance(v, float):
        s = f"{v:.6g}"
    elif v is None:
        s = "-"
    else:
        s = str(v)
    return s if width is None else s[:width]


def _cpu_total(rec) -> float | None:
    vals = [v for v in (rec.get("cpu") or {}).values() if isinstance(v, (int, float))]
    return sum(vals) if vals else None


def _list(store, args) -> int:
    runs = store.list_runs(args.kind, status=args.status, limit=args.limit, design=args.design)
    if args.json:
        emit_json({"store": str(store.path), "runs": runs})
        return 0
    if not runs:
        print(f"no runs in {store.path}")
        return 0
    head = f"{'ID':>5}  {'KIND':<12}{'STATUS':<15}{'CREATED (UTC)':<21}{'CPU s':>9}  {'DESIGN':<24}{'PATH':<20}"
    print(head)
    for r in runs:
        design = f"{r['design']['name']} v{r['design']['version']}" if r["design"] else "-"
        path = f"{r['path']['name']} v{r['path']['version']}" if r["path"] else "-"
        cpu = _cpu_total(r)
        print(f"{r['id']:>5}  {_fmt(r['kind'], 11):<12}{r['status']:<15}{r['created'][:19]:<21}"
              f"{(f'{cpu:.3f}' if cpu is not None else '-'):>9}  {design[:23]:<24}{path[:19]:<20}")
    return 0


def _show(store, args) -> int:
    rec = store.get_run(args.run_id, with_result=bool(args.json and args.result))
    if args.json:
        emit_json(rec)
        return 0
    print(f"run {rec['id']}: {rec['kind']}, {rec['status']}" + (f" ({rec['message']})" if rec["message"] else ""))
    print(f"  created  {rec['created']}\n  finished {rec['finished'] or '-'}")
    for k in ("design", "path", "scenario"):
        if rec[k]:
            print(f"  {k:<8} {rec[k]['name']} v{rec[k]['version']} (id {rec[k + '_id']})")
    if rec["label"]:
        print(f"  label    {rec['label']}")
    from ..report.content import units_of, with_unit
    units = {}
    if rec["design_id"] is not None:
        units = units_of(store.get_design(rec["design_id"])["data"].get("units"))
    for part in ("params", "cpu", "summary"):
        if rec[part]:
            title = {"cpu": "CPU seconds"}.get(part, part)
            print(f"  {title}:")
            for k, v in rec[part].items():
                label = with_unit(k, units) if part != "cpu" else f"{k} (s)"
                print(f"    {label:<32} {_fmt(v)}")
            if part == "cpu" and _cpu_total(rec) is not None:
                print(f"    {'total (s)':<32} {_cpu_total(rec):.6g}")
    if rec["result_bytes"] is not None:
        print(f"  result   {rec['result_bytes']} bytes stored")
    return 0


def _compare(store, args) -> int:
    c = store.compare(args.run_ids)
    if args.json:
        emit_json({"runs": [r["id"] for r in c["runs"]], "fields": c["fields"], "differ": c["differ"]})
        return 0
    names = c["differ"] + ([k for k in c["fields"] if k not in c["differ"]] if args.all else [])
    ids = [r["id"] for r in c["runs"]]
    w = max([len(n) for n in names] + [5]) + 2
    print(f"{'field':<{w}}" + "".join(f"{'run ' + str(i):>16}" for i in ids))
    for n in names:
        vals = c["fields"][n]
        mark = "*" if n in c["differ"] else " "
        print(f"{n:<{w - 1}}{mark}" + "".join(f"{_fmt(v, 15):>16}" for v in vals))
    if not c["differ"]:
        print("(no differences)")
    elif not args.all:
        print(f"({len(c['differ'])} fields differ; --all shows the equal ones too)")
    return 0


def _export(store, args) -> int:
    rec = store.get_run(args.run_id)
    out = args.out or os.path.join("exported", f"run-{rec['id']}")
    from ..store import export_record
    files = export_record(rec, out)
    if args.json:
        emit_json({"run": rec["id"], "files": [str(f) for f in files]})
    else:
        for f in files:
            print(f)
    return 0


def run(args) -> int:
    store = open_store(args)
    try:
        return {"list": _list, "show": _show, "compare": _compare, "export": _export}[args.action](store, args)
    finally:
        store.close()


def add_record_option(p) -> None:
    """--store on a computing command: record the run there (or in $ROBOPT_STORE)."""
    p.add_argument("--store", metavar="PATH", default=None,
                   help=f"record this run in the project store PATH (default: ${ENV_VAR} if set; "
                        "otherwise the run is not recorded)")


def record_run(args, kind: str, *, design: dict | None = None, design_name: str = "",
               path: dict | None = None, path_name: str = "", scenario: dict | None = None,
               scenario_name: str = "", params: dict | None = None, result: dict,
               cpu: dict | None = None, summary: dict | None = None,
               status: str | None = None) -> int | None:
    """Save a finished CLI run in the store named by --store or $ROBOPT_STORE; None if neither.

    ``cpu``: CPU seconds per phase; when not given, the CPU time of the whole command
    (``command``: process CPU since :func:`robopt.cli.main` parsed the command line).
    ``status``: by default read from the result (``store.outcome_status``: 'not
    converged', 'infeasible' or 'done').  The run's id, its status and the store go to
    stderr, so a --json stdout stays one object."""
    import sys
    import time
    if not cpu:
        start = getattr(args, "cpu_start", None)
        cpu = {"command": time.process_time() - start} if start is not None else {}
    target = getattr(args, "store", None) or os.environ.get(ENV_VAR)
    if not target:
        return None
    st = None
    try:
        st = Store(target, create=True)
        did = st.save_design(design_name or "design", plain(design)) if design is not None else None
        pid = st.save_path(path_name or "path", plain(path)) if path is not None else None
        sid = st.save_scenario(scenario_name or "scenario", plain(scenario)) if scenario is not None else None
        with st.run(kind, did, pid, plain(params or {}), scenario_id=sid) as h:
            h.finish(plain(result), cpu or {}, plain(summary or {}), status=status)
    except (StoreError, sqlite3.Error) as exc:
        # a damaged, read-only or locked store: the computed result is kept in a fallback file
        fault = exc if isinstance(exc, StoreError) else st.fault(exc) if st else StoreError(str(exc))
        saved = write_fallback({"design": design, "path": path, "scenario": scenario, "params": params,
                                "result": result, "cpu": cpu, "summary": summary}, kind, str(fault))
        raise InputError("--store", target, f"{fault}; the result was written to {saved}",
                         "store") from None
    finally:
        if st is not None:
            try:
                st.close()
            except sqlite3.Error:
                pass
    note = "" if h.status == "done" else f" as '{h.status}'"
    print(f"robopt {args.command}: run {h.id} recorded in {target}{note}", file=sys.stderr)
    return h.id
