"""Reports of runs: figures (PNG/SVG), the animation (GIF, MP4 with ffmpeg) and a
self-contained HTML page.  The only part of robopt that imports matplotlib
(Agg backend).

    from robopt.report import build_report
    html_path = build_report(store.get_run(7), "reports/run-7")
"""

from __future__ import annotations

import time
from pathlib import Path

from .content import Parts, parts_of

__all__ = ["build_report", "write_figures", "parts_of", "Parts"]


def write_figures(obj: dict, out_dir, fmt: str = "png") -> list[Path]:
    """Write every figure of a run record / result dict as ``<name>.png`` or ``.svg``."""
    from .figures import figures, render
    if fmt not in ("png", "svg"):
        raise ValueError("format must be png or svg")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, _, fig in figures(parts_of(obj)):
        path = out / f"{name}.{fmt}"
        tmp = out / f"{name}.tmp.{fmt}"
        tmp.write_bytes(render(fig, fmt))
        tmp.replace(path)
        files.append(path)
    return files


def build_report(obj: dict, out_dir, *, animate: bool = True, frames: int = 60, fps: int = 20,
                 dpi: int = 100, figure_format: str | None = None, mp4: bool | None = None,
                 timings: dict | None = None) -> Path:
    """Build ``out_dir/report.html`` for a run record (Store.get_run) or a result dict.

    Also writes the data (run.json and the CSV tables of ``store.write_export``), the
    animation (animation.gif, animation.mp4 with the bundled ffmpeg of imageio-ffmpeg)
    and, with ``figure_format`` 'png' or 'svg', every figure as a file.  Everything is
    built in a temporary folder and moved into ``out_dir`` only when complete
    (``store.staging_dir``): a failed report writes nothing.  Returns the HTML path.
    ``mp4``: None = when an ffmpeg is available, True = required (an error if none).
    ``timings`` (a dict) receives the seconds spent on figures, animation, total.
    """
    from ..store import staging_dir
    out = Path(out_dir)
    with staging_dir(out) as tmp:
        _build(obj, tmp, animate=animate, frames=frames, fps=fps, dpi=dpi,
               figure_format=figure_format, mp4=mp4, timings=timings)
    return out / "report.html"


def _build(obj, out: Path, *, animate, frames, fps, dpi, figure_format, mp4, timings) -> None:
    from .. import __version__
    from ..store import write_export
    from .figures import figures, render
    from .html import page

    t0 = time.perf_counter()
    p = parts_of(obj)
    built = figures(p)
    figs = [(n, c, render(f, "png")) for n, c, f in built]
    t1 = time.perf_counter()
    anim, note = None, ""
    if animate:
        from .animation import NoMotion
        from .animation import animate as _animate
        try:
            info = _animate(p, out, frames=frames, fps=fps, dpi=dpi, mp4=mp4)
            anim = dict(info, data=info["gif"].read_bytes(),
                        mp4=info["mp4"].name if info.get("mp4") else None)
        except NoMotion as exc:
            note = f"No animation: {exc}."
    else:
        note = "Animation not requested."
    t2 = time.perf_counter()
    files = [f.name for f in write_export(obj, out)]
    if figure_format:
        if figure_format not in ("png", "svg"):
            raise ValueError("format must be png or svg")
        (out / "figures").mkdir(exist_ok=True)
        for (n, _, data), (_, _, fig) in zip(figs, built):  # the page's own figures, once
            f = out / "figures" / f"{n}.{figure_format}"
            f.write_bytes(data if figure_format == "png" else render(fig, "svg"))
            files.append(f"figures/{f.name}")
    text = page(p, figs, anim, note, files, __version__)
    path = out / "report.html"
    tmp = out / "report.html.tmp"
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    if timings is not None:
        timings.update({"figures": t1 - t0, "animation": t2 - t1, "total": time.perf_counter() - t0})
