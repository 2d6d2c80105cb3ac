"""Slide 2: the arm moving over the conveyor, with a clock in real time.

The arm is drawn from ``kinematics.joint_positions`` at each frame's angles;
the web (fabric) is a band with stripes moving at the web speed along +y at
the conveyor's line (design ``web.x``; without one, a band over the path
region).  The desired and generated curves, and the trace of the pen, are
drawn on the web frame: a point (x, y − v₀t) of the fabric is at
(x, y − v₀t + v₀t_frame) on the screen, so with v₀ ≠ 0 they travel with the
fabric.  GIF via matplotlib.animation + Pillow; MP4 (H.264) with the ffmpeg binary
that imageio-ffmpeg bundles (a dependency, so it works on a fresh machine), or an
``ffmpeg`` on PATH when that package has no binary for the platform.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.collections import LineCollection
from matplotlib.patches import Rectangle

from ..errors import InputError, RobotError
from ..kinematics import end_effector, joint_positions
from ..model import arm_from_dict
from .content import Parts
from .figures import new_figure

FRAMES = 60
FPS = 20
DPI = 100
SIZE = (5.0, 4.0)  # inches: 500 x 400 px at 100 dpi


class NoMotion(ValueError):
    """The result holds no motion to animate (no analysis and no synthesis model)."""


def motion_of(p: Parts, frames: int = FRAMES):
    """(arm, frame times (F,), theta (F, n) rad, pen (N, 3): t, x, y_rel) for the animation."""
    if p.design is None:
        raise NoMotion("no design in the result: cannot draw the arm")
    try:
        arm = arm_from_dict(p.design, source="the result's design")
    except InputError as exc:
        raise NoMotion(f"the design cannot be drawn ({exc})") from None
    a = p.analysis
    if a is not None:
        t = np.asarray(a["t"], dtype=float)
        th = np.radians(np.asarray(a["theta_deg"], dtype=float).reshape(t.size, -1))
    else:
        s = p.synthesis
        if not s or (s.get("x") is None and not s.get("pieces")) or not s.get("times"):
            raise NoMotion("no analysis series and no synthesised model to simulate")
        from ..simulate import simulate
        from ..torque import model_from_record
        if s.get("theta0_deg"):
            arm = arm.with_(theta0=tuple(np.radians(s["theta0_deg"])))
        model = model_from_record(s, arm.n)  # one Fourier model, or one per stroke
        sim = simulate(arm, model, t_end=float(s["times"][-1]), samples=max(frames, 101))
        t, th = sim.t, sim.theta
    if th.shape[1] != arm.n:
        raise NoMotion(f"the series have {th.shape[1]} angles, the design {arm.n} links")
    ft = np.linspace(t[0], t[-1], frames)
    fth = np.column_stack([np.interp(ft, t, th[:, j]) for j in range(arm.n)])
    ee = end_effector(arm, th)
    ee = ee[:, 0] if ee.ndim == 3 else ee
    pen = np.column_stack([t, ee[:, 0], ee[:, 1] - arm.web_speed * t])
    return arm, ft, fth, pen


def desired_curve(path_fields):
    """(points (201, 2) at t = 0, drawn on the web?) of a run's desired path, or None."""
    if not isinstance(path_fields, dict):
        return None
    try:
        from ..paths import path_from_dict
        path = path_from_dict(path_fields, allow_files=False)
        return np.asarray(path.sample(201), dtype=float), path.frame == "web"
    except Exception:  # noqa: BLE001 - a stored path that no longer loads: draw without it
        return None


def ffmpeg_exe() -> str | None:
    """The ffmpeg binary: imageio-ffmpeg's bundled one, else ``ffmpeg`` on PATH, else None."""
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def animate(p: Parts, out_dir, *, frames: int = FRAMES, fps: int = FPS, dpi: int = DPI,
            size=SIZE, mp4: bool | None = None, name: str = "animation") -> dict:
    """Write ``animation.gif`` and ``animation.mp4`` (``mp4``: None = when an ffmpeg is
    available, True = required, False = no); returns what was written."""
    if frames < 2:
        raise ValueError("an animation needs at least 2 frames")
    t0 = time.perf_counter()
    arm, ft, fth, pen = motion_of(p, frames)
    v = float(arm.web_speed)
    J = joint_positions(arm, fth)                 # (F, n + 1, 2): J1..Jn, P
    J = np.concatenate([np.zeros((frames, 1, 2)), J], axis=1) if not np.allclose(J[:, 0], 0) else J
    s = p.synthesis
    curves = []  # (label, points at t = 0, colour, style, moves with the web)
    if s is not None:
        curves = [("desired", np.asarray(s["desired"], float).reshape(-1, 2), "tab:blue", "o-",
                   True),
                  ("generated", np.asarray(s["generated"], float).reshape(-1, 2), "tab:red", "s--",
                   True)]
    else:
        desired = desired_curve(p.path)
        if desired is not None:
            curves = [("desired", desired[0], "tab:blue", "-", desired[1])]

    # extent: every joint at every frame, the curves and pen trace at start and end
    pts = [J.reshape(-1, 2)]
    for _, c, _, _, moves in curves:
        w = v if moves else 0.0
        pts += [c + [0, w * ft[0]], c + [0, w * ft[-1]]]
    pts.append(np.column_stack([pen[:, 1], pen[:, 2] + v * ft[-1]]))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.08 * max(hi - lo) + 1e-9
    lo, hi = lo - pad, hi + pad

    # the conveyor band
    web = (p.design or {}).get("web") or {}
    region = np.vstack([c for _, c, _, _, _ in curves] + [pen[:, 1:]])
    rx0, rx1 = region[:, 0].min(), region[:, 0].max()
    margin = 0.1 * arm.reach
    if web.get("x") is not None:
        xc = float(web["x"])
        half = max(abs(rx1 - xc), abs(rx0 - xc)) + margin
        bx0, bx1 = xc - half, xc + half
    else:
        bx0, bx1 = rx0 - margin, rx1 + margin
    lo[0], hi[0] = min(lo[0], bx0), max(hi[0], bx1)
    spacing = (hi[1] - lo[1]) / 12

    fig = new_figure(size=size, dpi=dpi)
    ax = fig.add_subplot()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    u = p.units
    L = f" ({u['length']})" if u.get("length") else ""
    ax.set_xlabel("x" + L)
    ax.set_ylabel("y" + L)
    ax.add_patch(Rectangle((bx0, lo[1] - 10 * spacing), bx1 - bx0, hi[1] - lo[1] + 20 * spacing,
                           facecolor="#f3ead7", edgecolor="#b59a6a", lw=1.0, zorder=0))
    stripes = LineCollection([], colors="#c9b48a", lw=1.0, zorder=1)
    ax.add_collection(stripes)
    lines = {}
    for label, c, color, style, _ in curves:
        lines[label], = ax.plot(c[:, 0], c[:, 1], style, color=color, ms=3, lw=1.0,
                                label=label, zorder=2)
    trace, = ax.plot([], [], "-", color="tab:green", lw=1.5, label="pen trace", zorder=3)
    arm_line, = ax.plot([], [], "o-", color="0.15", lw=3, ms=5, mfc="white", zorder=4)
    ax.plot([0], [0], marker="^", color="0.15", ms=12, zorder=5)
    dur = float(ft[-1] - ft[0])
    slow = (frames / fps) / dur if dur > 0 else 1.0
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", family="monospace",
                    fontsize=9, bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.6"}, zorder=6)
    ax.set_title(f"web speed V0 = {v:g} {u.get('speed') or 'length/s'}; links 1..{arm.n}, "
                 f"absolute angles", fontsize=9)
    ax.legend(loc="lower right", fontsize="x-small")

    def update(i):
        t = ft[i]
        off = (v * t) % spacing if v else 0.0
        ys = np.arange(lo[1] - 2 * spacing + off, hi[1] + 2 * spacing, spacing)
        stripes.set_segments([[(bx0, y), (bx1, y)] for y in ys])
        for label, c, _, _, moves in curves:
            lines[label].set_data(c[:, 0], c[:, 1] + (v * t if moves else 0.0))
        k = np.searchsorted(pen[:, 0], t, side="right")
        trace.set_data(pen[:k, 1], pen[:k, 2] + v * t)
        arm_line.set_data(J[i, :, 0], J[i, :, 1])
        clock.set_text(f"t = {t:7.4f} s\n{slow:.1f}x slower" if slow > 1.05 else f"t = {t:7.4f} s")
        return [stripes, trace, arm_line, clock, *lines.values()]

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    images = _render_frames(fig, update, frames, [stripes, *lines.values(), trace, arm_line, clock])
    gif = out / f"{name}.gif"
    tmp = out / f"{name}.tmp.gif"
    writer = FrameWriter(fps=fps)
    writer.write_gif(images, tmp)
    tmp.replace(gif)
    written = {"gif": gif, "mp4": None, "frames": frames, "fps": fps,
               "size_px": images[0].size, "slow_motion": slow}
    exe = ffmpeg_exe() if mp4 is not False else None
    if mp4 and exe is None:
        raise RobotError("MP4 requested but no ffmpeg found (install imageio-ffmpeg>=0.5)")
    if exe is not None:
        m = out / f"{name}.mp4"
        tmp4 = out / f"{name}.tmp.mp4"
        try:
            writer.write_mp4(images, tmp4, exe)
            tmp4.replace(m)
            written["mp4"] = m
        except (OSError, subprocess.SubprocessError) as exc:
            tmp4.unlink(missing_ok=True)
            if mp4:
                raise RobotError(f"MP4 not written: ffmpeg failed ({exc})") from None
            written["mp4_error"] = str(exc)  # a broken ffmpeg must not lose the GIF
    written["seconds"] = time.perf_counter() - t0
    return written


def _render_frames(fig, update, frames, animated):
    """Draw the static parts once, then blit the moving artists per frame (fast)."""
    from PIL import Image
    for a in animated:
        a.set_animated(True)
    canvas = fig.canvas
    canvas.draw()                      # layout and static background
    fig.set_layout_engine("none")      # keep the layout fixed from now on
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for i in range(frames):
        update(i)
        canvas.restore_region(background)
        for a in animated:
            fig.draw_artist(a)
        buf = np.asarray(canvas.buffer_rgba())
        images.append(Image.fromarray(buf[..., :3].copy()))
    for a in animated:
        a.set_animated(False)
    return images


class FrameWriter(animation.AbstractMovieWriter):
    """A matplotlib movie writer fed with ready frames: GIF by Pillow, MP4 by ffmpeg."""

    def __init__(self, fps=FPS):
        super().__init__(fps=fps)

    def setup(self, fig, outfile, dpi=None):  # pragma: no cover - protocol only
        super().setup(fig, outfile, dpi)

    def grab_frame(self, **savefig_kwargs):  # pragma: no cover - protocol only
        raise RobotError("FrameWriter writes prepared frames (write_gif/write_mp4), it does not grab them")

    def finish(self):  # pragma: no cover - protocol only
        pass

    def write_gif(self, images, path):
        palette = images[0].quantize(colors=255, method=2)
        frames = [im.quantize(palette=palette, dither=0) for im in images]
        frames[0].save(str(path), format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(round(1000 / self.fps)), loop=0, optimize=False, disposal=1)

    def write_mp4(self, images, path, exe: str | None = None):
        exe = exe or ffmpeg_exe()
        if exe is None:
            raise OSError("no ffmpeg binary")
        w, h = images[0].size
        w2, h2 = w - w % 2, h - h % 2
        cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(self.fps), "-i", "-",
               "-vf", f"crop={w2}:{h2}:0:0", "-pix_fmt", "yuv420p", "-vcodec", "libx264", "-f", "mp4", str(path)]
        data = b"".join(im.tobytes() for im in images)
        subprocess.run(cmd, input=data, check=True, timeout=120, capture_output=True)
