"""Study report: Pareto plots (objective pairs), parallel coordinates, one HTML page.

    from robopt.report.study import build_study_report
    build_study_report(result, "results/study")   # result: robopt.study.StudyResult

Writes ``pareto_<a>_<b>.png`` for every pair of objectives, ``parallel.png``
(variables and objectives of every feasible design, the front in colour) and
``report.html`` (self-contained: the figures inlined, the front as a table).
"""

from __future__ import annotations

import base64
import html
import itertools
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .figures import render


def _label(name, units):
    u = units.get(name, "")
    return f"{name} [{u}]" if u else name


def pair_figures(result) -> list[tuple[str, Figure]]:
    """One scatter per objective pair: every feasible design, the front joined and marked."""
    from ..study.runner import units_of
    study, recs = result.study, result.records
    units = units_of(study)
    ok = [r for r in recs if r["status"] == "ok"]
    front = [recs[i] for i in result.pareto]
    out = []
    objs = list(study.objectives)
    pairs = list(itertools.combinations(objs, 2)) or [(objs[0], None)]
    for a, b in pairs:
        fig = Figure(figsize=(6.0, 4.5), dpi=100)
        ax = fig.add_subplot(1, 1, 1)
        if b is None:  # one objective: its value per evaluation
            ax.plot(range(len(ok)), [r["objectives"][a] for r in ok], ".", color="0.6",
                    label="feasible designs")
            ax.set_xlabel("evaluation")
            ax.set_ylabel(_label(a, units))
        else:
            ax.plot([r["objectives"][a] for r in ok], [r["objectives"][b] for r in ok], ".",
                    color="0.6", label=f"feasible designs ({len(ok)})")
            fa = np.array([r["objectives"][a] for r in front])
            fb = np.array([r["objectives"][b] for r in front])
            order = np.argsort(fa)
            ax.plot(fa[order], fb[order], "o-", color="tab:red",
                    label=f"Pareto front ({len(front)}, all objectives)")
            if result.best is not None:
                best = recs[result.best]["objectives"]
                ax.plot([best[a]], [best[b]], "*", ms=16, color="tab:blue",
                        label=f"chosen (best {study.select})")
            ax.set_xlabel(_label(a, units))
            ax.set_ylabel(_label(b, units))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{study.name}: {a}" + (f" vs {b}" if b else ""))
        fig.tight_layout()
        out.append((f"pareto_{a}_{b}" if b else f"objective_{a}", fig))
    return out


def parallel_figure(result) -> Figure | None:
    """Parallel coordinates: each numeric variable and objective scaled to [0, 1]."""
    from ..study.runner import units_of
    study, recs = result.study, result.records
    units = units_of(study)
    ok = [i for i, r in enumerate(recs) if r["status"] == "ok"]
    if not ok:
        return None
    cols, labels = [], []
    for v in study.variables:
        vals = [recs[i]["point"][v.name] for i in ok]
        if v.categorical:
            idx = {c: k for k, c in enumerate(v.choices)}
            cols.append([idx[x] for x in vals])
            labels.append(f"{v.name}\n({'/'.join(v.choices)})")
        else:
            cols.append(vals)
            labels.append(v.name)
    for o in study.objectives:
        cols.append([recs[i]["objectives"][o] for i in ok])
        labels.append(_label(o, units))
    A = np.array(cols, dtype=float).T
    lo, hi = A.min(axis=0), A.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    S = (A - lo) / span
    fig = Figure(figsize=(max(6.0, 1.3 * len(labels)), 4.5), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(labels))
    front = set(result.pareto)
    for row, i in zip(S, ok):
        if i not in front:
            ax.plot(x, row, color="0.75", lw=0.6)
    for row, i in zip(S, ok):
        if i in front:
            ax.plot(x, row, color="tab:red", lw=1.5)
    ax.set_xticks(x)
    ax.set_xticklabels(labels, fontsize=7)
    for k in range(len(labels)):
        ax.annotate(f"{lo[k]:.4g}", (x[k], 0), fontsize=6, ha="center", va="top")
        ax.annotate(f"{hi[k]:.4g}", (x[k], 1), fontsize=6, ha="center", va="bottom")
    ax.set_ylim(-0.08, 1.08)
    ax.set_yticks([])
    ax.set_title(f"{study.name}: feasible designs (grey), Pareto front (red); axes min..max")
    fig.tight_layout()
    return fig


def build_study_report(result, out_dir) -> Path:
    """Write the figures and ``report.html`` in ``out_dir``; returns the HTML path."""
    from ..study.runner import units_of
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = pair_figures(result)
    par = parallel_figure(result)
    if par is not None:
        figs.append(("parallel", par))
    imgs = []
    for name, fig in figs:
        data = render(fig, "png")
        (out / f"{name}.png").write_bytes(data)
        imgs.append((name, base64.b64encode(data).decode()))
    s = result.summary()
    study = result.study
    units = units_of(study)
    e = html.escape
    head = [e(v) for v in s["variables"]] + [e(_label(o, units)) for o in study.objectives]
    rows = []
    for p in s["pareto"]:
        cells = [p["design"][v] for v in s["variables"]] + [p["objectives"][o]
                                                            for o in study.objectives]
        rows.append("<tr>" + "".join(f"<td>{e(c) if isinstance(c, str) else f'{c:.6g}'}</td>"
                                     for c in cells) + "</tr>")
    best = s["best"]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>robopt study {e(study.name)}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;"
        "text-align:right}img{max-width:100%}</style></head><body>",
        f"<h1>Design study {e(study.name)}</h1>",
        f"<p>Method {e(study.method['kind'])}; {s['evaluated']} designs evaluated "
        f"({s['reused']} from the log), {s['infeasible']} infeasible, {s['failed']} failed; "
        f"units {e(study.units)}.  Objectives: "
        + ", ".join(f"{e(o['name'])} ({o['sense']}imise, {e(o['unit'])})" for o in s["objectives"])
        + ".</p>",
    ]
    if best is not None:
        parts.append(f"<p>Chosen design (best {e(best['select'])} on the front): "
                     f"{e(str(best['design']))} &rarr; {e(str(best['objectives']))}; written to "
                     f"<code>{e(str(s['best_design_file']))}</code>.</p>")
    parts.append(f"<h2>Pareto front ({len(s['pareto'])} designs)</h2><table><tr>"
                 + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + "".join(rows) + "</table>")
    for name, b64 in imgs:
        parts.append(f"<h2>{e(name)}</h2><img alt='{e(name)}' src='data:image/png;base64,{b64}'>")
    parts.append("<p>Every evaluated design: <code>evaluations.csv</code>, "
                 "<code>evaluations.json</code>.</p></body></html>")
    path = out / "report.html"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
