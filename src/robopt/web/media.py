"""MP4 of a run's animation (issue #15 item 6): made by a web job in a worker process with
the report's own animation (``robopt.report.animation.animate``: the arm over the moving
conveyor, the desired curve on the fabric, a clock; H.264 with imageio-ffmpeg's bundled
ffmpeg) and kept beside the store, ``<store>.media/run-<id>.mp4``, named by the integer run
id only.  ``GET /api/runs/{id}/animation.mp4`` serves it.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..errors import InputError

NO_MOTION_KINDS = ("pickplace", "study")   # their slides animate other things (or nothing)


def media_dir(store_path) -> Path:
    p = Path(store_path)
    return p.parent / (p.name + ".media")


def mp4_file(store_path, run_id: int) -> Path:
    return media_dir(store_path) / f"run-{int(run_id)}.mp4"


def run_animation_job(job, store_path: str, run_id: int):
    """The job: the run's animation as MP4 (all or nothing: written to a temporary name, then
    renamed); returns (run_id, summary)."""
    from ..report.animation import NoMotion, animate
    from ..report.content import parts_of
    from ..store import Store
    with Store(store_path) as store:
        rec = store.get_run(run_id)
    job.check()
    out = media_dir(store_path)
    out.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=".tmp-") as tmp:
        try:
            info = animate(parts_of(rec), tmp, mp4=True)
        except NoMotion as exc:
            raise InputError("run", run_id, f"has no motion to animate ({exc})", "request") from None
        job.check()
        target = mp4_file(store_path, run_id)
        Path(info["mp4"]).replace(target)
    return int(run_id), {"mp4": f"/api/runs/{int(run_id)}/animation.mp4", "bytes": target.stat().st_size,
                         "frames": info["frames"], "fps": info["fps"]}
