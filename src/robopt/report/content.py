"""What a report is made of: the parts found in a run record or a result dict.

Accepted inputs (all plain dicts, as stored or as written to OUTPUT.json):

* a run record from :meth:`robopt.store.Store.get_run` (keys ``id``, ``kind``,
  ``status``, ``result``, ``design``, ``cpu``, ``summary``, ...);
* an analysis result (``robopt.analysis.to_dict``: ``t``, ``theta_deg``, ...),
  possibly with ``design``, ``synthesis``, ``cpu_seconds`` (the demo's OUTPUT.json);
* a synthesis result (``robopt.cli.synthesize.result_dict``: ``desired``,
  ``generated``, ``times``, ...).

Optional parts recognised anywhere at the top of the result: ``sizing`` or
``actuator_sizing`` (``planning.actuator_sizing``), ``motors`` (a list of such
dicts per candidate), ``pick_place`` / ``pickplace`` / ``statistics`` (counts and
rates), ``analysis`` (a nested analysis dict).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..store import synthesis_part


@dataclass
class Parts:
    meta: dict = field(default_factory=dict)       # id, kind, status, created, ...
    analysis: dict | None = None
    synthesis: dict | None = None
    design: dict | None = None                      # model.arm_to_dict form
    sizing: dict | None = None
    pick_place: dict | None = None
    cpu: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)
    result: dict = field(default_factory=dict)
    path: dict | None = None                        # the desired path's file fields

    @property
    def title(self) -> str:
        m = self.meta
        name = (self.design or {}).get("name") or ""
        head = f"Run {m['id']}: {m.get('kind', '')}" if m.get("id") is not None else "ROBOPT result"
        return head + (f" — {name}" if name else "")

    @property
    def units(self) -> dict:
        u = {"time": "s", "length": "", "speed": "", "torque": "", "force": "", "power": ""}
        for src in ((self.synthesis or {}).get("units"), (self.analysis or {}).get("units")):
            if isinstance(src, dict):
                u.update({k: v for k, v in src.items() if isinstance(v, str)})
        if not u["length"] and self.design:
            u.update(units_of(self.design.get("units")))
        return u


# the unit of a figure, by its key (summary, key figures, pick & place statistics);
# "L" = the design's length unit, "V" its speed unit, "T" its torque unit
_KEY_UNITS = {
    "structural_error": "L²", "initial_error": "L²", "position_rms": "L", "path_length": "L",
    "path_error_max": "L", "path_error_rms": "L", "path_error_between": "L",
    "tracking_error_max": "L", "tracking_error_rms": "L", "resim_error_max": "L",
    "limiting_s": "L", "band": "L", "v_max": "V", "speed": "V", "fixed_v_max": "V",
    "web_speed": "V", "lap_time": "s", "t_end": "s", "duration": "s", "ramp": "s",
    "cycle_time_mean": "s", "cycle_time_max": "s", "belt_slowdown_time": "s",
    "plan_time_mean": "s", "plan_time_max": "s", "wall_time": "s", "seconds": "s",
    "seconds_build": "s", "seconds_solve": "s", "grasp_dwell": "s", "release_dwell": "s",
    "throughput": "products/s", "nominal_throughput": "products/s",
    "max_sustained_reject_rate": "rejects/s", "utilisation": "fraction of the run",
    "throughput_loss": "fraction of the nominal throughput",
    "max_sustained_reject_probability": "fraction of the products",
    "products": "count", "rejects": "count", "caught": "count", "missed": "count",
    "steps": "count", "nfev": "count", "segments": "count", "terms": "count",
    "samples": "count", "peak_ratio": "× the bound", "overshoot_4x": "× the bound",
    "peak_torque": "T", "torque_max": "T",
}


def unit_of(key: str, units: dict) -> str:
    """The unit of the figure named ``key`` ('' when unknown or dimensionless)."""
    u = _KEY_UNITS.get(key, "")
    if not u:
        if key.endswith("_deg"):
            u = "deg"
        elif key.startswith(("path_error", "tracking_error")):
            u = "L"
        elif key in ("omega_n",):
            u = "rad/s"
    length = units.get("length") or "length"
    return {"L": length, "L²": f"{length}²", "V": units.get("speed") or f"{length}/s",
            "T": units.get("torque") or "torque"}.get(u, u)


def with_unit(key: str, units: dict) -> str:
    """``key (unit)`` for a table row, the key alone when it has no unit."""
    u = unit_of(key, units)
    return f"{key} ({u})" if u else key


def units_of(system):
    """The unit names of a unit system ("ft-slug-s", default, or "m-kg-s")."""
    if system == "m-kg-s":
        return {"length": "m", "speed": "m/s", "torque": "N*m", "force": "N", "power": "W"}
    return {"length": "ft", "speed": "ft/s", "torque": "lb*ft", "force": "lb", "power": "lb*ft/s"}


def is_analysis(d) -> bool:
    """A dict with time series: ``t`` (at least 2 samples) and ``theta_deg`` of as many rows."""
    if not isinstance(d, dict) or not isinstance(d.get("t"), list) or len(d["t"]) < 2:
        return False
    from ..store import series_columns
    return (series_columns(d, "t", len(d["t"])) is not None
            and series_columns(d, "theta_deg", len(d["t"])) is not None)


def parts_of(obj: dict) -> Parts:
    """Split a run record or result dict into the parts a report shows."""
    if not isinstance(obj, dict):
        raise TypeError("a report needs a run record or a result dict")
    p = Parts()
    if "status" in obj and "result" in obj and "kind" in obj:  # a store record
        p.meta = {k: obj.get(k) for k in ("id", "kind", "status", "label", "created", "finished",
                                         "message", "host")}
        for k in ("design", "path", "scenario"):
            ref = obj.get(k)
            if isinstance(ref, dict):
                p.meta[k] = f"{ref.get('name')} v{ref.get('version')}"
        p.cpu = dict(obj.get("cpu") or {})
        p.summary = dict(obj.get("summary") or {})
        p.params = dict(obj.get("params") or {})
        result = obj.get("result") or {}
        ref = obj.get("design")
        if isinstance(ref, dict) and isinstance(ref.get("data"), dict):
            p.design = ref["data"]
        ref = obj.get("path")
        if isinstance(ref, dict) and isinstance(ref.get("data"), dict):
            p.path = ref["data"]
    else:
        result = obj
    p.result = result
    p.analysis = result if is_analysis(result) else (result.get("analysis") if is_analysis(result.get("analysis")) else None)
    p.synthesis = synthesis_part(result)
    if isinstance(result.get("design"), dict):
        p.design = result["design"]
    elif p.analysis is not None and isinstance(p.analysis.get("design"), dict):
        p.design = p.analysis["design"]
    for key in ("sizing", "actuator_sizing"):
        if isinstance(result.get(key), dict):
            p.sizing = result[key]
    for key in ("pick_place", "pickplace", "statistics"):
        if isinstance(result.get(key), dict):
            p.pick_place = result[key]
    if p.pick_place is None:
        # `robopt pickplace --json` puts its counts at the top level; the web
        # app's runs keep them under "summary"
        for cand in (result, result.get("summary")):
            if isinstance(cand, dict) and all(k in cand for k in ("products", "rejects", "caught", "missed")):
                p.pick_place = {k: v for k, v in cand.items() if not isinstance(v, (list, dict)) or k == "missed_reasons"}
                break
    if not p.cpu and isinstance(result.get("cpu_seconds"), dict):
        p.cpu = dict(result["cpu_seconds"])
    # a record from a file may hold anything: keep only the parts a report can draw
    p.sizing = clean_sizing(p.sizing)
    p.design = p.design if _drawable_design(p.design) else None
    if p.synthesis is not None:
        t = p.synthesis.get("times")
        if t is not None and (not isinstance(t, list) or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in t)):
            p.synthesis = {k: v for k, v in p.synthesis.items() if k != "times"}
    p.cpu = {k: v for k, v in p.cpu.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return p


def clean_sizing(z):
    """A sizing dict with only its per-motor numeric lists of one length (``peak_torque``'s),
    ``motor`` names if they fit, ``units`` if a dict; None when nothing is left."""
    if not isinstance(z, dict) or not isinstance(z.get("peak_torque"), list):
        return None

    def numeric(v):
        return isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                           for x in v)
    k = len(z["peak_torque"])
    if k == 0 or not numeric(z["peak_torque"]):
        return None
    out = {c: z[c] for c in ("peak_torque", "rms_torque", "peak_speed", "peak_power")
           if numeric(z.get(c)) and len(z[c]) == k}
    m = z.get("motor")
    if isinstance(m, list) and len(m) == k and all(isinstance(x, str) for x in m):
        out["motor"] = m
    if isinstance(z.get("units"), dict):
        out["units"] = {a: b for a, b in z["units"].items() if isinstance(b, str)}
    return out


def _drawable_design(d) -> bool:
    if not isinstance(d, dict):
        return False
    from ..errors import InputError
    from ..model import arm_from_dict
    try:
        arm_from_dict(d, source="the result's design")
    except (InputError, TypeError, ValueError, AttributeError, KeyError):
        return False
    return True
