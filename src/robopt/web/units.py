"""Unit-system changes of a design (ft-slug-s <-> m-kg-s) for the design form.

The factors are the package's own (``robopt.urdf.TO_SI``: 1 ft = 0.3048 m,
1 slug = 14.593902937206364 kg, 1 lb = 1 slug·ft/s²); angles (degrees), angular
speeds (rad/s) and times (s) do not change.  Each converted number is rounded
to 12 significant digits (the form shows it; a round trip is exact to 1e-12
relative).  The converted design describes the same physical arm: its
torques are the old ones times the torque factor (tested against the inverse
dynamics in tests/test_web_projects.py).
"""

from __future__ import annotations

import copy

from ..model import UNITS, arm_to_dict
from ..urdf import TO_SI
from .runs import build_arm

FORCE_SI = {"ft-slug-s": TO_SI["ft-slug-s"]["mass"] * TO_SI["ft-slug-s"]["length"], "m-kg-s": 1.0}


def factors(src: str, dst: str) -> dict[str, float]:
    """Multiply a value in ``src`` units by these to get ``dst`` units, per quantity."""
    a, b = TO_SI[src], TO_SI[dst]
    out = {k: a[k] / b[k] for k in ("length", "mass", "inertia", "torque")}
    out["speed"] = out["accel"] = out["length"]
    out["force"] = FORCE_SI[src] / FORCE_SI[dst]
    return out


def _r(v: float) -> float:
    return float(f"{float(v):.12g}")


def convert_design(design: dict, units: str) -> dict:
    """The design (validated first, as the CLI would) in the unit system ``units``
    ("ft-slug-s" or "m-kg-s"), validated again.  Same units: returned normalised."""
    arm = build_arm(design)
    d = copy.deepcopy(arm_to_dict(arm))
    if units not in UNITS:
        from ..errors import InputError
        raise InputError("units", units, f"must be one of {', '.join(UNITS)}", "request")
    f = factors(arm.units, units)
    for lk in d["link"]:
        for key, q in (("length", "length"), ("cg", "length"), ("mass", "mass"),
                       ("inertia", "inertia"), ("torque_max", "torque")):
            if key in lk:
                lk[key] = _r(lk[key] * f[q])
    web = d.get("web", {})
    if "speed" in web:
        web["speed"] = _r(web["speed"] * f["speed"])
    if "x" in web:
        web["x"] = _r(web["x"] * f["length"])
    if "gravity" in d:
        d["gravity"] = [_r(g * f["accel"]) for g in d["gravity"]]
    if "load" in d:
        d["load"] = {"force": [_r(x * f["force"]) for x in d["load"]["force"]],
                     "torque": _r(d["load"]["torque"] * f["torque"])}
    d["units"] = units
    build_arm(d, "converted design")
    return d
