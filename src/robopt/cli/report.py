"""robopt report: a self-contained HTML report (figures, animation) of a stored run."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from ..errors import InputError
from ..files import read_json
from .common import emit_json
from .runs import add_store_option, open_store

NAME = "report"
HELP = ("Build the report of a run: an HTML page with the design data, characteristic curves, "
        "the animation and the desired vs generated curves (or PNG/SVG figures). "
        "RUN_ID is a run in the store, or an OUTPUT.json file.")
EXAMPLE = "robopt report 7 --out reports/run-7\n  robopt report results/demo/OUTPUT.json --format png"

MAX_JSON_BYTES = 200_000_000

#: Top-level keys of the results robopt writes (one is needed to make a report of a JSON file).
RESULT_KEYS = {"t", "theta_deg", "desired", "generated", "times", "x", "structural_error", "v_max",
               "lap_time", "peak_torque", "motion", "design", "result", "kind", "status",
               "products", "caught", "sizing", "actuator_sizing", "pick_place", "analysis", "method"}


def register(p):
    p.add_argument("run_id", metavar="RUN_ID", help="run id in the store, or a result JSON file")
    p.add_argument("--out", metavar="DIR", help="output folder (default reports/run-ID)")
    p.add_argument("--format", choices=("html", "png", "svg"), default="html",
                   help="html: the report (figures embedded, also written as PNG); "
                        "png/svg: the figures only (default html)")
    p.add_argument("--no-animation", action="store_true", help="skip the animation (faster)")
    p.add_argument("--frames", type=int, default=60, help="animation frames (default 60)")
    p.add_argument("--fps", type=int, default=20, help="animation frames per second (default 20)")
    mp4 = p.add_mutually_exclusive_group()
    mp4.add_argument("--mp4", dest="mp4", action="store_true", default=None,
                     help="require the MP4 video (H.264, imageio-ffmpeg's bundled ffmpeg); "
                          "default: written whenever an ffmpeg is available")
    mp4.add_argument("--no-mp4", dest="mp4", action="store_false", help="GIF only")
    add_store_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _load(args):
    f = Path(args.run_id)
    if f.suffix.lower() == ".json" or (not args.run_id.strip().isdigit() and f.exists()):
        # bounded, regular files only, depth checked, NaN/Infinity refused (robopt.files)
        data = read_json(f, limit=MAX_JSON_BYTES, source=args.run_id)
        if not isinstance(data, dict):
            raise InputError("RUN_ID", args.run_id, "must hold a JSON object", "command line")
        if not RESULT_KEYS & set(data):
            raise InputError("RUN_ID", args.run_id, "must be a robopt result (OUTPUT.json, --json "
                             "output or a run record): none of its keys is one robopt writes",
                             "command line")
        return data, f.stem
    store = open_store(args)
    try:
        rec = store.get_run(args.run_id)
    finally:
        store.close()
    if rec["status"] == "running":
        print(f"robopt report: warning: run {rec['id']} is still running (or was interrupted)",
              file=sys.stderr)
    return rec, f"run-{rec['id']}"


def run(args) -> int:
    if not 2 <= args.frames <= 2000:
        raise InputError("--frames", args.frames, "must be between 2 and 2000", "command line")
    if not 1 <= args.fps <= 100:
        raise InputError("--fps", args.fps, "must be between 1 and 100", "command line")
    if args.mp4 and args.no_animation:
        raise InputError("--mp4", "with --no-animation", "needs the animation (drop --no-animation)",
                         "command line")
    obj, stem = _load(args)
    out = Path(args.out or os.path.join("reports", stem))
    live = sys.stderr.isatty() and not args.json
    t0 = time.perf_counter()
    from ..report import build_report, write_figures
    if live:
        sys.stderr.write(f"building the {args.format} report in {out} ...\n")
    if args.format == "html":
        timings = {}
        html = build_report(obj, out, animate=not args.no_animation, frames=args.frames,
                            fps=args.fps, figure_format="png", timings=timings, mp4=args.mp4)
        files = sorted(str(p) for p in out.rglob("*") if p.is_file())
        info = {"html": str(html), "files": files, "seconds": timings}
    else:
        files = write_figures(obj, out, args.format)
        info = {"html": None, "files": [str(f) for f in files],
                "seconds": {"total": time.perf_counter() - t0}}
    if args.json:
        emit_json(info)
    elif info["html"]:
        print(info["html"])
    else:
        for f in info["files"]:
            print(f)
    return 0
