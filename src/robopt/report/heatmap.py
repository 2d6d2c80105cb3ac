"""Heat map of a pick & place sweep (``robopt pickplace --sweep``): missed % of rejects over
belt speed × reject probability, each cell annotated with the rejects caught per hour.

Built on :class:`matplotlib.figure.Figure` with the Agg canvas (no pyplot); returns the Figure
so tests can read the plotted data back.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def sweep_grid(rows):
    """(speeds, probabilities, missed % (np, nv), caught per hour (np, nv)) from sweep rows."""
    vs = sorted({r["belt_speed"] for r in rows})
    ps = sorted({r["reject_probability"] for r in rows})
    M = np.full((len(ps), len(vs)), np.nan)
    C = np.full_like(M, np.nan)
    for r in rows:
        i, j = ps.index(r["reject_probability"]), vs.index(r["belt_speed"])
        M[i, j] = r["missed_percent"]
        C[i, j] = r["caught_per_hour"]
    return np.array(vs), np.array(ps), M, C


def sweep_heatmap(rows, path=None, speed_unit: str = "ft/s") -> Figure:
    """Draw (and save to ``path`` as PNG if given) the sweep's heat map."""
    vs, ps, M, C = sweep_grid(rows)
    fig = Figure(figsize=(7.0, 4.6), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    top = max(1.0, float(np.nanmax(M)))
    im = ax.imshow(M, origin="lower", aspect="auto", cmap="Reds", vmin=0.0, vmax=top)
    ax.set_xticks(range(vs.size), [f"{v:.3g}" for v in vs])
    ax.set_yticks(range(ps.size), [f"{p:.3g}" for p in ps])
    ax.set_xlabel(f"belt 1 speed V1 ({speed_unit})")
    ax.set_ylabel("reject probability (per product)")
    ax.set_title("missed rejects (% of rejects); cell text: caught per hour")
    for i in range(ps.size):
        for j in range(vs.size):
            if np.isfinite(M[i, j]):
                ax.text(j, i, f"{M[i, j]:.0f} %\n{C[i, j]:.0f}/h", ha="center", va="center",
                        fontsize=7, color="black" if M[i, j] < 0.6 * top else "white")
    fig.colorbar(im, ax=ax, label="missed (% of rejects)")
    if path is not None:
        fig.savefig(path, format="png")
    return fig


__all__ = ["sweep_grid", "sweep_heatmap"]
