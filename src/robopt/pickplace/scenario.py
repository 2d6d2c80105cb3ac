"""The pick & place scenario file (TOML): arm, belt 1, the place, dwells, product stream.

See docs/pickplace.md for the format.  Every field is validated; bad input
raises :class:`robopt.errors.InputError` naming the file, the field, the
value and what is allowed.  Units are the design's (ft-slug-s: ft, ft/s, s,
slug, lb·ft).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model import Arm, load_arm, read_toml
from ..validate import MAX_MAGNITUDE, integer, number, string
from .intercept import Belt

TOP = {"design", "description", "arm", "belt", "grasp", "release", "bin", "conveyor2", "stream"}
ARM = {"torque_max", "elbow", "home", "payload"}
BELT = {"x", "direction", "speed", "work_area", "detect", "policy", "slow_levels", "acceleration"}
DWELL = {"dwell"}
BIN = {"position"}
CONV2 = {"position", "speed", "angle_deg"}
STREAM = {"rate", "jitter", "reject_probability", "seed", "products"}
POLICIES = ("slow", "none")
MAX_PRODUCTS = 1_000_000


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated pick & place scenario (design units).

    ``place_velocity`` is zero for a bin (release at rest) and V2 along the
    second conveyor for ``place_kind == "conveyor2"``; ``place`` is where the
    release dwell starts.  ``slow_levels`` are the belt-1 speeds (fractions of
    ``speed``) the reactive policy may fall back to, highest first.
    """

    arm: Arm
    torque_max: np.ndarray
    elbow: int
    home: np.ndarray
    payload: float
    belt: Belt
    speed: float
    detect_y: float
    policy: str
    slow_levels: tuple[float, ...]
    grasp_dwell: float
    release_dwell: float
    place_kind: str
    place: np.ndarray
    place_velocity: np.ndarray
    rate: float
    jitter: float
    reject_probability: float
    seed: int
    products: int
    source: str = "<scenario>"
    #: belt 1's acceleration limit for speed changes (length/s²); None: instantaneous
    belt_acceleration: float | None = None

    def with_(self, **kw) -> "Scenario":
        return replace(self, **kw)


def _num(v, field, src, lo=None, hi=None, lo_open=False, what=""):
    try:  # one validation layer: finite, no overflow from huge integers, |v| <= MAX_MAGNITUDE
        v = number(v, field, src, max_abs=MAX_MAGNITUDE)
    except InputError as exc:
        raise InputError(field, exc.value, exc.allowed + what, src) from None
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise InputError(field, v, f"must be {'>' if lo_open else '>='} {lo:g}" + what, src)
    if hi is not None and v > hi:
        raise InputError(field, v, f"must be <= {hi:g}" + what, src)
    return v


def _pair(v, field, src):
    if not isinstance(v, list) or len(v) != 2:
        raise InputError(field, v, "must be a list of 2 numbers [x, y]", src)
    return np.array([_num(x, f"{field}[{i}]", src) for i, x in enumerate(v)])


def _table(data, key, allowed, src, required=False):
    t = data.get(key)
    if t is None:
        if required:
            raise InputError(key, None, "is required (a table)", src)
        return {}
    if not isinstance(t, dict):
        raise InputError(key, t, "must be a table", src)
    for k in t:
        if k not in allowed:
            raise InputError(f"{key}.{k}", t[k], f"unknown key; allowed: {', '.join(sorted(allowed))}",
                             src)
    return t


def load_scenario(filename: str | Path) -> Scenario:
    """Read and validate a scenario file; the design path is relative to the file."""
    path = Path(filename)
    return scenario_from_dict(read_toml(path), str(path), base=path.parent)


def scenario_from_dict(data: dict, source: str = "<scenario>", base: Path | None = None) -> Scenario:
    src = source
    for k in data:
        if k not in TOP:
            raise InputError(k, data[k], f"unknown key; allowed: {', '.join(sorted(TOP))}", src)
    if "description" in data:
        string(data["description"], "description", src, max_len=10_000)
    design = data.get("design")
    if not isinstance(design, str) or not design:
        raise InputError("design", design, "is required: the design file (TOML), relative to "
                                           "the scenario", src)
    dpath = (base or Path(".")) / design
    if not dpath.is_file():
        raise InputError("design", design, f"must name an existing design file ({dpath} not found)",
                         src)
    arm = load_arm(dpath)
    if arm.n < 3:
        raise InputError("design", design, "needs an arm of at least 3 links", src)

    a = _table(data, "arm", ARM, src)
    tm = a.get("torque_max")
    if tm is None:
        tb = arm.torque_bounds()
        if tb is None:
            raise InputError("arm.torque_max", None, "is required (or torque_max on every "
                                                      "[[link]] of the design)", src)
    else:
        vals = tm if isinstance(tm, list) else [tm] * arm.n
        if len(vals) != arm.n:
            raise InputError("arm.torque_max", tm, f"must be one number or {arm.n} numbers", src)
        tb = np.array([_num(v, f"arm.torque_max[{i}]", src, 0, lo_open=True)
                       for i, v in enumerate(vals)])
    elbow = a.get("elbow", 1)
    if elbow not in (1, -1) or isinstance(elbow, bool):
        raise InputError("arm.elbow", elbow, "must be 1 or -1", src)
    payload = _num(a.get("payload", 0.0), "arm.payload", src, 0.0)

    b = _table(data, "belt", BELT, src, required=True)
    for k in ("x", "speed", "work_area"):
        if k not in b:
            raise InputError(f"belt.{k}", None, "is required", src)
    bx = _num(b["x"], "belt.x", src)
    direction = b.get("direction", "+y")
    if direction not in ("+y", "-y"):
        raise InputError("belt.direction", direction, "must be \"+y\" or \"-y\"", src)
    d = 1 if direction == "+y" else -1
    speed = _num(b["speed"], "belt.speed", src, 0, lo_open=True)
    wa = _pair(b["work_area"], "belt.work_area", src)
    if not wa[0] < wa[1]:
        raise InputError("belt.work_area", b["work_area"], "must be [y_min, y_max] with "
                                                            "y_min < y_max", src)
    belt = Belt(bx, d, float(wa[0]), float(wa[1]))
    detect = _num(b.get("detect", belt.upstream), "belt.detect", src)
    if (detect - belt.upstream) * d > 1e-12:
        raise InputError("belt.detect", detect, "must be at or upstream of the work area's "
                                                 f"entry y = {belt.upstream:g}", src)
    policy = b.get("policy", "slow")
    if policy not in POLICIES:
        raise InputError("belt.policy", policy, f"must be one of {', '.join(POLICIES)}", src)
    levels = b.get("slow_levels", [0.75, 0.5, 0.25, 0.0])
    if not isinstance(levels, list) or not levels or len(levels) > 20:
        raise InputError("belt.slow_levels", levels, "must be a list of 1 to 20 fractions", src)
    levels = tuple(_num(v, f"belt.slow_levels[{i}]", src, 0.0, 1.0) for i, v in enumerate(levels))
    if list(levels) != sorted(levels, reverse=True) or levels[0] >= 1.0:
        raise InputError("belt.slow_levels", list(levels),
                         "must be fractions of belt.speed in [0, 1), decreasing", src)

    acc = b.get("acceleration")
    if acc is not None:
        acc = _num(acc, "belt.acceleration", src, 0, lo_open=True)

    g = _table(data, "grasp", DWELL, src)
    r = _table(data, "release", DWELL, src)
    gd = _num(g.get("dwell", 0.05), "grasp.dwell", src, 0.0, 10.0)
    rd = _num(r.get("dwell", 0.05), "release.dwell", src, 0.0, 10.0)

    has_bin, has_c2 = "bin" in data, "conveyor2" in data
    if has_bin == has_c2:
        raise InputError("bin/conveyor2", None, "exactly one of [bin] or [conveyor2] is required",
                         src)
    if has_bin:
        t = _table(data, "bin", BIN, src)
        if "position" not in t:
            raise InputError("bin.position", None, "is required", src)
        place, vplace, kind = _pair(t["position"], "bin.position", src), np.zeros(2), "bin"
    else:
        t = _table(data, "conveyor2", CONV2, src)
        for k in ("position", "speed", "angle_deg"):
            if k not in t:
                raise InputError(f"conveyor2.{k}", None, "is required", src)
        place = _pair(t["position"], "conveyor2.position", src)
        v2 = _num(t["speed"], "conveyor2.speed", src, 0.0)
        ang = math.radians(_num(t["angle_deg"], "conveyor2.angle_deg", src, -360, 360))
        base = math.pi / 2 if d > 0 else -math.pi / 2  # belt 1's direction
        vplace = v2 * np.array([math.cos(base + ang), math.sin(base + ang)])
        kind = "conveyor2"
    home = _pair(a["home"], "arm.home", src) if "home" in a else \
        belt.point(0.5 * (belt.y_lo + belt.y_hi))

    s = _table(data, "stream", STREAM, src, required=True)
    if "rate" not in s:
        raise InputError("stream.rate", None, "is required (products per second at belt.speed)",
                         src)
    rate = _num(s["rate"], "stream.rate", src, 0, lo_open=True)
    jitter = _num(s.get("jitter", 0.0), "stream.jitter", src, 0.0, 0.99)
    p = _num(s.get("reject_probability", 0.05), "stream.reject_probability", src, 0.0, 1.0)
    seed = s.get("seed", 0)
    seed = integer(seed, "stream.seed", src, lo=0, hi=2**63 - 1)
    products = s.get("products", 1000)
    if isinstance(products, bool) or not isinstance(products, int) or not 1 <= products <= MAX_PRODUCTS:
        raise InputError("stream.products", products, f"must be an integer 1..{MAX_PRODUCTS}", src)
    sc = Scenario(arm, tb, int(elbow), home, payload, belt, speed, detect, policy, levels, gd, rd,
                  kind, place, vplace, rate, jitter, p, seed, products, src, acc)
    check_geometry(sc)
    return sc


def check_geometry(sc: Scenario) -> None:
    """Home, place and the belt's work area must be reachable with link 0 pointed at them."""
    from ..ik import UnreachableError
    from .moves import hold_toward, tracking_state
    pts = [("arm.home", sc.home), (f"{sc.place_kind}.position", sc.place),
           (f"{sc.place_kind}.position (end of the release dwell)",
            sc.place + sc.place_velocity * sc.release_dwell)]
    for y in np.linspace(sc.belt.y_lo, sc.belt.y_hi, 9):
        pts.append(("belt.work_area", sc.belt.point(y)))
    for field, p in pts:
        try:
            tracking_state(sc.arm, p, (0.0, 0.0), hold_toward(p), sc.elbow)
        except (UnreachableError, Exception) as exc:  # noqa: BLE001 - reported as input
            raise InputError(field, [round(float(v), 6) for v in p],
                             f"must be reachable with link 0 pointed at the point ({exc})",
                             sc.source) from None


__all__ = ["Scenario", "load_scenario", "scenario_from_dict", "check_geometry", "POLICIES"]
