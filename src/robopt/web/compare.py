"""Two or more runs side by side (the Runs tab's *Compare*): ``Store.compare`` (every
params/cpu/summary/design field per run, and which differ) plus, per run, the curves the
page overlays — motor torques and joint angles against time, the end effector's path
and the desired one — and its key figures, each with its unit.

Store reads only (no physics): the curves are the run's stored series, thinned to at
most :data:`CURVE_POINTS` samples (every k-th sample, the last one kept).
"""

from __future__ import annotations

import numpy as np

from ..store import Store

CURVE_POINTS = 400
#: key figures shown side by side: (result/summary key, label, unit kind)
FIGURES = (("lap_time", "lap time", "time"), ("path_length", "path length", "length"),
           ("structural_error", "structural error", None), ("position_rms", "rms point error", "length"),
           ("v_max", "V* (max constant speed)", "speed"), ("limiting_motor", "limited by", None),
           ("within_bounds", "within torque bounds", None), ("method", "method", None),
           ("throughput", "throughput", "per_s"), ("caught", "rejects caught", None),
           ("missed", "missed", None), ("utilisation", "arm utilisation", None))


def _thin(seq, n=CURVE_POINTS):
    if seq is None:
        return None
    a = list(seq)
    if len(a) <= n:
        return a
    idx = np.unique(np.linspace(0, len(a) - 1, n).round().astype(int))
    return [a[i] for i in idx]


def _units(res: dict, design: dict | None) -> dict:
    u = dict(res.get("units") or {})
    if "torque" not in u or "length" not in u:
        ft = (design or {}).get("units", "ft-slug-s") == "ft-slug-s"
        u.setdefault("length", "ft" if ft else "m")
        u.setdefault("torque", "lb*ft" if ft else "N*m")
        u.setdefault("speed", "ft/s" if ft else "m/s")
    u.setdefault("time", "s")
    return u


def run_view(rec: dict) -> dict:
    """The compare view of one stored run: its curves (thinned) and key figures."""
    res = rec.get("result") or {}
    summ = rec.get("summary") or {}
    design = res.get("design") or (rec.get("design") or {}).get("data")
    u = _units(res, design)
    anim = res.get("anim") or {}
    syn = res.get("synthesis") or {}
    figures = []
    for key, label, kind in FIGURES:
        v = summ.get(key, res.get(key))
        if v is None and key in syn:
            v = syn[key]
        if isinstance(v, dict) and "name" in v:
            v = v["name"]
        if v is None or isinstance(v, (list, dict)):
            continue
        unit = {"time": "s", "per_s": "products/s"}.get(kind, u.get(kind) if kind else "")
        figures.append({"key": key, "label": label, "value": v, "unit": unit or ""})
    peak = res.get("peak_torque")
    if peak is None and res.get("torque"):
        peak = np.abs(np.asarray(res["torque"], dtype=float)).max(axis=0).tolist()
    names = res.get("torque_names") or []
    if peak is not None:
        for nm, v in zip(names, peak):
            figures.append({"key": f"peak_torque.{nm}", "label": f"peak |{nm}|", "value": float(v),
                            "unit": u.get("torque", "")})
    curves = None
    if res.get("t") and res.get("torque"):
        curves = {"t": _thin(res["t"]), "torque": _thin(res["torque"]), "torque_names": names,
                  "theta_deg": _thin(res.get("theta_deg"))}
    path = {"ee": _thin(anim.get("ee") or res.get("ee")), "desired": _thin(anim.get("desired"))}
    label = f"run {rec['id']} · {rec['kind']}"
    if rec.get("design"):
        label += f" · {rec['design']['name']} v{rec['design']['version']}"
    return {"id": rec["id"], "kind": rec["kind"], "status": rec["status"], "label": label,
            "units": u, "figures": figures, "curves": curves, "path": path}


def compare_runs(store: Store, ids) -> dict:
    """``Store.compare(ids)`` with each run's :func:`run_view` under ``views`` (same order)."""
    out = store.compare(ids)
    out["views"] = [run_view(store.get_run(i)) for i in ids]
    return out
