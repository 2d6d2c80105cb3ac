"""robopt study: a design study (sweep or NSGA-II) on Dask; the Pareto front and the best design.

Units: the base design's (ft-slug-s or m-kg-s).  Exit 0 ok, 1 no design of
the study is feasible, 2 bad input (study file, design, paths, catalogue,
options, scheduler).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from ..errors import InfeasibleError, InputError
from ..store import DEFAULT_FILE, ENV_VAR
from .common import emit_json

NAME = "study"
HELP = ("Design study: vary link lengths, masses, motors and gears over a grid, Sobol/LHS "
        "samples or NSGA-II, evaluate on Dask (embedded LocalCluster or --scheduler), record in "
        "the store; writes the table, the Pareto front, the best design and an HTML report.")
EXAMPLE = "robopt study examples/study.toml --workers 2 --out results/study"

_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s/]+$|^[A-Za-z0-9_.\-\[\]:]+:\d+$")


def register(p):
    p.add_argument("study", help="study file (TOML, see docs/studies.md)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: an "
                        "embedded LocalCluster of worker processes)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes of the embedded cluster (default: the CPU count)")
    p.add_argument("--resume", action="store_true",
                   help="continue a killed or interrupted study: evaluate only the points not "
                        "yet in its evaluation log")
    p.add_argument("--store", metavar="PATH", default=None,
                   help=f"project store the study is recorded in (default: ${ENV_VAR} or "
                        f"./{DEFAULT_FILE}); evaluations go to PATH.studies/")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for evaluations.csv/.json, pareto.json, best.toml, report.html "
                        "(default: the study's [output] dir, else ./study-NAME)")
    p.add_argument("--no-report", action="store_true", help="do not write the HTML report")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


class Progress:
    """A bar on a terminal, otherwise a line every ~5 % (stderr)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.counts = {"ok": 0, "infeasible": 0, "failed": 0}
        self.batch = 0

    def __call__(self, done, total, rec):
        if done == 1:
            self.batch += 1
        self.counts[rec["status"]] = self.counts.get(rec["status"], 0) + 1
        c = self.counts
        tail = f"{done}/{total}  ok {c['ok']}  infeasible {c['infeasible']}  failed {c['failed']}"
        head = f"batch {self.batch}: " if self.batch > 1 else ""
        if self.tty:
            width = 30
            fill = int(width * done / max(total, 1))
            self.stream.write(f"\rrobopt study: {head}[{'#' * fill}{'.' * (width - fill)}] {tail}")
            if done == total:
                self.stream.write("\n")
        elif done == total or done % max(1, total // 20) == 0:
            self.stream.write(f"robopt study: {head}{tail}\n")
        self.stream.flush()


#: Most worker processes of the embedded cluster (each is a Python process of ~150 MB).
MAX_WORKERS = 64


def _check_out_dir(out: Path, field: str) -> None:
    """The output folder is usable (a folder, or creatable) BEFORE any evaluation runs."""
    if out.exists() and not out.is_dir():
        raise InputError(field, str(out), "must be a folder (this is a file)", "command line")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(field, str(out), f"must be a folder robopt can create ({exc.strerror or exc})",
                         "command line") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(field, str(out), "must be a writable folder", "command line")


def run(args) -> int:
    from ..study import load_study, run_study
    study = load_study(args.study)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError("--workers", args.workers, f"must be from 1 to {MAX_WORKERS}", "command line")
    if args.scheduler is not None:
        if not _ADDRESS.match(args.scheduler):
            raise InputError("--scheduler", args.scheduler, "must be a scheduler address such "
                             "as tcp://127.0.0.1:8786", "command line")
        if args.workers is not None:
            raise InputError("--workers", args.workers, "applies only to the embedded cluster "
                             "(not with --scheduler)", "command line")
    store = args.store or os.environ.get(ENV_VAR) or DEFAULT_FILE
    out = Path(args.out or study.output or f"study-{study.name}")
    _check_out_dir(out, "--out" if args.out else "output.dir" if study.output else "--out")
    if args.resume:
        from ..study import log_path
        log = log_path(store, study)
        if not log.exists():
            print(f"robopt study: --resume: no evaluation log {log} for this study (a changed "
                  "study file has a new fingerprint); starting afresh", file=sys.stderr)
    result = run_study(study, store_path=store, scheduler=args.scheduler, workers=args.workers,
                       resume=args.resume, out_dir=out, progress=Progress())
    summary = result.summary()
    if not args.no_report:
        from ..report.study import build_study_report
        summary["files"]["report"] = str(build_study_report(result, out))
    print(f"robopt study: run {result.run_id} recorded in {store}", file=sys.stderr)
    if args.json:
        emit_json(summary)
    else:
        _print(result, summary)
    if not result.pareto:
        raise InfeasibleError(f"no design of the study is feasible ({summary['evaluated']} "
                              f"evaluated, {summary['infeasible']} infeasible, "
                              f"{summary['failed']} failed); see {summary['files']['table_csv']}")
    return 0


def _print(result, s):
    from ..study.runner import units_of
    units = units_of(result.study)
    objs = result.study.objectives
    lines = [f"robopt study: {s['study']} ({s['method']['kind']})",
             f"  evaluated {s['evaluated']} designs ({s['reused']} from the log), "
             f"{s['infeasible']} infeasible, {s['failed']} failed; {s['seconds']:.1f} s",
             f"  Pareto front ({len(s['pareto'])} designs):"]
    names = s["variables"]
    lines.append("    " + "  ".join(f"{n:>14s}" for n in names) + "  "
                 + "  ".join(f"{o + ' [' + units[o] + ']':>22s}" for o in objs))
    for p in s["pareto"]:
        vals = [p["design"][n] for n in names]
        lines.append("    " + "  ".join(f"{v:>14.6g}" if not isinstance(v, str) else f"{v:>14s}"
                                       for v in vals) + "  "
                     + "  ".join(f"{p['objectives'][o]:>22.6g}" for o in objs))
    if s["best"] is not None:
        lines.append(f"  best by {s['best']['select']}: {s['best_design_file']}")
    for k, v in s["files"].items():
        if k != "best_design":
            lines.append(f"  {k}: {v}")
    sys.stdout.write("\n".join(lines) + "\n")
