"""Static figures of a report (slides 1 and 3): characteristic curves from an
analysis dict, desired vs generated curves with per-point errors from a
synthesis dict, actuator sizing bars.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas
(no pyplot, no global state: safe in a server thread).  Each builder returns
the Figure so tests can read the plotted data back.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg", force=False)

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..store import motor_names, series_columns  # noqa: E402
from .content import Parts  # noqa: E402

SIZE = (6.4, 3.6)  # inches
DPI = 100


def new_figure(size=SIZE, dpi=DPI) -> Figure:
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _unit(u: str) -> str:
    return f" ({u})" if u else ""


def _names(prefix: str, n: int, given=None) -> list[str]:
    """Motor / pin names: the result's own if they fit, else T12, T23, ... (F12, ...)."""
    if given and len(given) == n:
        return list(given)
    return [prefix + nm[1:] for nm in motor_names(n)]


def link_labels(symbol: str, n: int) -> list[str]:
    """θ1 … θn: links numbered 1..n from the base (docs/output.md, naming)."""
    return [f"{symbol}{i + 1} (link {i + 1})" for i in range(n)]


def _series_figure(t, Y, labels, title, ylabel, xlabel="time t (s)") -> Figure:
    fig = new_figure()
    ax = fig.add_subplot()
    Y = np.asarray(Y, dtype=float).reshape(len(t), -1)
    for j in range(Y.shape[1]):
        ax.plot(t, Y[:, j], label=labels[j], lw=1.6)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if Y.shape[1] > 1:
        ax.legend(loc="best", fontsize="small")
    return fig


def torque_figure(a: dict, u: dict) -> Figure:
    t = np.asarray(a["t"], dtype=float)
    T = np.asarray(a["torque"], dtype=float).reshape(t.size, -1)
    return _series_figure(t, T, _names("T", T.shape[1], a.get("torque_names") or a.get("motors")),
                          "Motor torque histories", "torque" + _unit(u.get("torque", "")))


def angle_figure(a: dict, u: dict) -> Figure:
    t = np.asarray(a["t"], dtype=float)
    th = np.asarray(a["theta_deg"], dtype=float).reshape(t.size, -1)
    return _series_figure(t, th, link_labels("θ", th.shape[1]),
                          "Link angles (absolute, from +x)", "angle (deg)")


def speed_figure(a: dict, u: dict) -> Figure:
    t = np.asarray(a["t"], dtype=float)
    w = np.asarray(a["omega"], dtype=float).reshape(t.size, -1)
    return _series_figure(t, w, link_labels("ω", w.shape[1]),
                          "Link angular speeds (absolute)", "angular speed (rad/s)")


def ee_speed_figure(a: dict, u: dict) -> Figure:
    t = np.asarray(a["t"], dtype=float)
    cols, labels = [np.asarray(a["ee_speed"], dtype=float)], ["|v_P| absolute"]
    rel = series_columns(a, "ee_rel_speed", t.size)
    if rel is not None and not np.allclose(a["ee_rel_speed"], a["ee_speed"]):
        cols.append(np.asarray(a["ee_rel_speed"], dtype=float))
        labels.append("|v_P| relative to the web")
    return _series_figure(t, np.column_stack(cols), labels, "End-effector speed",
                          "speed" + _unit(u.get("speed", "")))


def pin_force_figure(a: dict, u: dict) -> Figure:
    t = np.asarray(a["t"], dtype=float)
    F = series_columns(a, "pin_force_magnitude", t.size)
    if F is None:  # plans store the force vectors (N, n, 2) only
        P = series_columns(a, "pin_force", t.size)
        F = np.linalg.norm(P.reshape(t.size, -1, 2), axis=2)
    return _series_figure(t, F, _names("F", F.shape[1], a.get("pin_force_names")),
                          "Pin forces |F|", "force" + _unit(u.get("force", "")))


def playback_error_figure(res: dict, u: dict):
    """The path (contour) error of each playback controller over time, or None."""
    t = res.get("t")
    errs = res.get("path_error")
    if not isinstance(t, list) or not isinstance(errs, dict):
        return None
    cols = {k: series_columns(errs, k, len(t)) for k in errs}
    cols = {k: v for k, v in cols.items() if v is not None and v.shape[1] == 1}
    if not cols:
        return None
    return _series_figure(np.asarray(t, dtype=float), np.hstack(list(cols.values())), list(cols),
                          "Playback: distance from the desired path", "path error" + _unit(u.get("length", "")))


def synthesis_curves_figure(s: dict, u: dict, web: bool = False) -> Figure:
    """Desired (equal-arc-length points) and generated curves, each pair joined."""
    d = np.asarray(s["desired"], dtype=float).reshape(-1, 2)
    g = np.asarray(s["generated"], dtype=float).reshape(-1, 2)
    m = min(len(d), len(g))
    fig = new_figure(size=(6.4, 4.8))
    ax = fig.add_subplot()
    ax.plot(d[:, 0], d[:, 1], "o-", color="tab:blue", ms=4, lw=1.2, label="desired P_D")
    ax.plot(g[:, 0], g[:, 1], "s--", color="tab:red", ms=3.5, lw=1.2, label="generated P_G")
    for k in range(m):
        ax.plot([d[k, 0], g[k, 0]], [d[k, 1], g[k, 1]], color="0.4", lw=0.8)
    L = _unit(u.get("length", ""))
    ax.set_xlabel("x" + L)
    ax.set_ylabel(("y − v₀t (on the web)" if web else "y") + L)
    L2 = f" {u['length']}²" if u.get("length") else ""
    ax.set_title(f"Desired and generated curves (structural error "
                 f"{float(s.get('structural_error', np.nan)):.4g}{L2})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def synthesis_error_figure(s: dict, u: dict) -> Figure:
    d = np.asarray(s["desired"], dtype=float).reshape(-1, 2)
    g = np.asarray(s["generated"], dtype=float).reshape(-1, 2)
    m = min(len(d), len(g))
    err = np.linalg.norm(d[:m] - g[:m], axis=1)
    fig = new_figure()
    ax = fig.add_subplot()
    k = np.arange(m)
    ax.plot(k, err, "o-", color="tab:purple", ms=4, lw=1.2, label="|P_D − P_G|")
    ax.set_xlabel("point k (equal arc length)")
    ax.set_ylabel("error" + _unit(u.get("length", "")))
    ax.set_title("Per-point error")
    ax.grid(True, alpha=0.3)
    return fig


def sizing_figure(z: dict, u: dict) -> Figure:
    names = _names("T", len(z["peak_torque"]), z.get("motor"))
    zu = z.get("units") or {}
    fig = new_figure()
    ax = fig.add_subplot()
    x = np.arange(len(names))
    ax.bar(x - 0.2, z["peak_torque"], 0.4, label="peak |T|")
    if "rms_torque" in z:
        ax.bar(x + 0.2, z["rms_torque"], 0.4, label="RMS T")
    ax.set_xticks(x, names)
    ax.set_ylabel("torque" + _unit(zu.get("torque", u.get("torque", ""))))
    ax.set_title("Actuator sizing")
    ax.legend(fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    return fig


def figures(p: Parts) -> list[tuple[str, str, Figure]]:
    """(name, caption, figure) of every figure the parts support, in slide order."""
    u = p.units
    out = []
    a = p.analysis
    if a is not None:
        for name, cap, fn, key in (
                ("torques", "Torque histories (as the thesis's table 4)", torque_figure, "torque"),
                ("angles", "Joint angles", angle_figure, "theta_deg"),
                ("speeds", "Joint speeds", speed_figure, "omega"),
                ("ee_speed", "End-effector speed", ee_speed_figure, "ee_speed"),
                ("pin_forces", "Pin forces", pin_force_figure, "pin_force_magnitude")):
            rows = len(a["t"])
            ok = series_columns(a, key, rows) is not None
            if key == "pin_force_magnitude" and not ok:
                P = series_columns(a, "pin_force", rows)
                ok = P is not None and P.shape[1] % 2 == 0
            if ok:
                out.append((name, cap, fn(a, u)))
    pe = playback_error_figure(p.result, u) if isinstance(p.result, dict) else None
    if pe is not None:
        out.append(("playback_errors", "Path error of each controller (playback)", pe))
    s = p.synthesis
    if s is not None:
        web = bool(((p.design or {}).get("web") or {}).get("speed"))
        out.append(("synthesis_curves", "Desired and generated curves (thesis table 5, fig. 21)",
                    synthesis_curves_figure(s, u, web)))
        out.append(("synthesis_errors", "Per-point structural error", synthesis_error_figure(s, u)))
    z = p.sizing
    if z is not None and "peak_torque" in z:
        out.append(("sizing", "Actuator sizing", sizing_figure(z, u)))
    return out


def render(fig: Figure, fmt: str = "png") -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=fig.dpi)
    return buf.getvalue()
