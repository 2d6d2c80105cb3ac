"""The study file (TOML, docs/studies.md): what is varied, for which job, judged how.

Every problem is an :class:`robopt.errors.InputError` naming the file, the
field, the value and what is allowed.  Units are the base design's
(ft-slug-s or m-kg-s); motor speeds are rad/s, prices a plain number.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..files import read_text
from ..model import LIMITS, arm_from_dict, arm_to_dict, read_toml
from ..paths import load_path
from ..validate import MAX_DEPTH, magnitudes, nesting, number, string, vector

# objective name -> (sense, needs a path job, description)
OBJECTIVES = {
    "vmax_tool": ("max", True, "V*, top constant speed with the tool angle held (robopt maxspeed)"),
    "vmax_optimal": ("max", True, "V*, optimised redundancy (robopt maxspeed --redundancy optimal)"),
    "lap_time_optimal": ("min", True, "time-optimal rest-to-rest lap (robopt plan --time-optimal)"),
    "moving_mass": ("min", False, "total moving mass: links and the motors they carry"),
    "motor_cost": ("min", False, "sum of the motors' catalogue prices"),
    "reject_rate": ("max", False, "highest sustained reject rate of the pick & place station "
                                  "(robopt pickplace: max_sustained_reject_rate)"),
    "cycle_time_mean": ("min", False, "mean pick & place cycle time over the shift "
                                      "(robopt pickplace: cycle_time_mean)"),
    "cycle_305mm": ("min", False, "305 mm (1.0 ft) stroke out and back, rest to rest, minimum "
                                  "time (robopt move --return: duration)"),
    "lap_free": ("min", True, "free-redundancy minimum-time lap (robopt plan --min-time-free: "
                              "lap_time)"),
}
PICKPLACE_OBJECTIVES = ("reject_rate", "cycle_time_mean")
OBJECTIVE_UNITS = {"vmax_tool": "speed", "vmax_optimal": "speed", "lap_time_optimal": "time",
                   "moving_mass": "mass", "motor_cost": "", "reject_rate": "rejects/s",
                   "cycle_time_mean": "time", "cycle_305mm": "time", "lap_free": "time"}
METHODS = ("grid", "sobol", "lhs", "nsga2")
LINK_MODELS = ("given", "tube")
MAX_EVALUATIONS = 1_000_000
_TOP = {"name", "description", "design", "job", "pickplace", "move", "link_model", "motor", "catalogue", "motors",
        "variable", "constraints", "objectives", "method", "select", "output"}
_JOB = {"path", "torque_max", "redundancy", "hold_deg", "elbow", "samples", "grid", "name",
        "free_nodes", "free_end", "free_recheck"}
_MOVE = {"from", "to", "tool_deg", "torque_max", "intervals", "starts"}
#: the 305 mm stroke of the 25/305/25 mm cycle: 1.0 ft (issue #13), within 0.5 %
STROKE_FT = 1.0
STROKE_TOL = 0.005
#: default placement (issue #13): from (2, -0.5) ft to (2, 0.5) ft
MOVE_FROM_FT = (2.0, -0.5)
MOVE_TO_FT = (2.0, 0.5)
_FT = {"ft-slug-s": 1.0, "m-kg-s": 0.3048}
_LINK_MODEL = {"kind", "outer_diameter", "wall", "density", "tool_mass", "motors_carried"}
_MOTOR = {"name", "peak_torque", "continuous_torque", "no_load_speed", "mass", "rotor_inertia",
          "price"}
_MOTORS = {"choice", "gear"}
_VARIABLE = {"name", "min", "max", "steps", "values", "choices"}
_CONSTRAINTS = {"reach", "continuous_torque", "torque_speed"}
_METHOD = {"kind", "samples", "seed", "population", "generations", "steps"}
_VAR_RE = re.compile(r"^(link\[(\d+)\]\.(length|cg|mass|inertia)|gear\[(\d+)\]|motor(\[(\d+)\])?)$")


def _keys(table, allowed, where, src):
    if not isinstance(table, dict):
        raise InputError(where, table, "must be a table", src)
    for k in table:
        if k not in allowed:
            raise InputError(f"{where}.{k}" if where else k, table[k],
                             f"unknown key; allowed: {', '.join(sorted(allowed))}", src)


def _int(value, fieldname, src, lo, hi):
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InputError(fieldname, value, f"must be an integer from {lo} to {hi}", src)
    return int(value)


def _name_in(value, fieldname, names, what, src):
    """``value`` if it is a string naming one of ``names`` (a list or table is refused by
    name, never a TypeError from a dict lookup)."""
    if not isinstance(value, str) or value not in names:
        raise InputError(fieldname, value, f"must be {what}: {', '.join(sorted(names)) or '(none)'}", src)
    return value


def _str(value, fieldname, src, allowed=None):
    if not isinstance(value, str) or not value or len(value) > 200:
        raise InputError(fieldname, value, "must be a non-empty string of at most 200 characters",
                         src)
    if allowed is not None and value not in allowed:
        raise InputError(fieldname, value, f"must be one of {', '.join(allowed)}", src)
    return value


@dataclass(frozen=True)
class MotorSpec:
    """A catalogue motor, at its own shaft (before the gear).

    peak_torque, continuous_torque : torque unit.  no_load_speed : rad/s.
    mass : mass unit (the stator, carried by the link before the joint).
    rotor_inertia : inertia unit, about the shaft.  price : any currency.
    """

    name: str
    peak_torque: float
    continuous_torque: float
    no_load_speed: float
    mass: float
    rotor_inertia: float
    price: float


@dataclass(frozen=True)
class Variable:
    """One design variable: ``kind`` 'length' | 'cg' | 'mass' | 'inertia' | 'gear' | 'motor'.

    ``index`` is the 0-based link/joint (None: a motor for every joint).
    Continuous: ``lo``, ``hi``, grid ``steps`` or explicit ``values``.
    Motor: ``choices`` (catalogue names)."""

    name: str
    kind: str
    index: int | None
    lo: float | None = None
    hi: float | None = None
    steps: int | None = None
    values: tuple | None = None
    choices: tuple[str, ...] | None = None

    @property
    def categorical(self) -> bool:
        return self.kind == "motor"

    def grid_values(self, default_steps: int) -> list:
        if self.categorical:
            return list(self.choices)
        if self.values is not None:
            return list(self.values)
        k = self.steps or default_steps
        if k == 1:
            return [0.5 * (self.lo + self.hi)]
        return [float(f"{self.lo + (self.hi - self.lo) * i / (k - 1):.12g}") for i in range(k)]

    def from_unit(self, u: float):
        """Map u in [0, 1) to a value (categorical: floor(u·k))."""
        if self.categorical:
            k = len(self.choices)
            return self.choices[min(k - 1, max(0, int(math.floor(u * k))))]
        if self.values is not None:
            k = len(self.values)
            return self.values[min(k - 1, max(0, int(math.floor(u * k))))]
        return float(self.lo + (self.hi - self.lo) * min(max(u, 0.0), 1.0))


@dataclass(frozen=True)
class Job:
    """A path to run along: the path (dict, design units), the torque bounds
    (None: from the motors), redundancy, held angles (rad), elbow, samples/grid."""

    name: str
    path: dict
    torque_max: tuple[float, ...] | None
    redundancy: str = "tool"
    hold: tuple[float, ...] | None = None
    elbow: int | None = None
    samples: int = 1001
    grid: int = 1000
    free_nodes: int = 201
    free_end: str = "free"
    free_recheck: float = 0.05


@dataclass(frozen=True)
class Study:
    """A validated study (see docs/studies.md)."""

    name: str
    source: str
    base: dict                       # the base design as a design-file dict
    jobs: tuple[Job, ...]
    link_model: dict
    catalogue: dict                  # name -> MotorSpec
    motor_choice: tuple[str, ...] | None
    gear: tuple[float, ...]
    variables: tuple[Variable, ...]
    constraints: dict
    objectives: tuple[str, ...]
    method: dict
    select: str
    output: str | None
    units: str = "ft-slug-s"
    pickplace: dict | None = None    # {"scenario": Scenario, "file", "products", "search_products"}
    move: dict | None = None         # {"from", "to", "tool" (rad) | None, "torque_max" | None,
                                     #  "intervals", "starts"} (cycle_305mm)
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.base["link"])

    def senses(self) -> list[str]:
        return [OBJECTIVES[o][0] for o in self.objectives]

    def digest(self) -> str:
        """A fingerprint of everything that decides the evaluations (for --resume)."""
        pp = None if self.pickplace is None else {
            "file_text": self.pickplace["file_text"], "design": self.pickplace["design_text"],
            "products": self.pickplace["products"],
            "search_products": self.pickplace["search_products"]}
        jobs = [{k: v for k, v in j.__dict__.items()
                 if k not in _JOB_NEW or v != _JOB_NEW[k]} for j in self.jobs]
        data = {"base": self.base, "jobs": jobs, "pickplace": pp,
                "link_model": self.link_model,
                "catalogue": {k: v.__dict__ for k, v in sorted(self.catalogue.items())},
                "motor_choice": self.motor_choice, "gear": self.gear,
                "variables": [v.__dict__ for v in self.variables],
                "constraints": self.constraints, "objectives": self.objectives,
                "method": self.method}
        if self.move is not None:   # absent for studies without it: their fingerprints stay
            data["move"] = self.move
        text = json.dumps(data, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


#: Job fields added after the first release, with their defaults (kept out of the
#: fingerprint at the default, so older evaluation logs still resume)
_JOB_NEW = {"free_nodes": 201, "free_end": "free", "free_recheck": 0.05}


def _motor(raw, where, src) -> MotorSpec:
    _keys(raw, _MOTOR, where, src)
    for k in _MOTOR:
        if k not in raw:
            raise InputError(f"{where}.{k}", None, "is required", src)
    kw = {"name": _str(raw["name"], f"{where}.name", src)}
    for k in ("peak_torque", "continuous_torque", "no_load_speed"):
        kw[k] = number(raw[k], f"{where}.{k}", src, positive=True)
    for k in ("mass", "rotor_inertia", "price"):
        kw[k] = number(raw[k], f"{where}.{k}", src, nonneg=True)
    if kw["continuous_torque"] > kw["peak_torque"]:
        raise InputError(f"{where}.continuous_torque", kw["continuous_torque"],
                         f"must be <= peak_torque = {kw['peak_torque']}", src)
    return MotorSpec(**kw)


def _catalogue(data, base_dir, src) -> dict:
    rows = []
    if "catalogue" in data:
        cat = data["catalogue"]
        _keys(cat, {"file"}, "catalogue", src)
        f = cat.get("file")
        if not isinstance(f, str):
            raise InputError("catalogue.file", f, "must be a file name (TOML with [[motor]] rows)",
                             src)
        fpath = (base_dir / f)
        fsrc = str(fpath)
        cdata = read_toml(fpath)
        _keys(cdata, {"motor", "description", "units"}, "", fsrc)
        raw = cdata.get("motor")
        if not isinstance(raw, list) or not raw:
            raise InputError("motor", raw, "needs one or more [[motor]] tables", fsrc)
        rows += [(r, f"motor[{i}]", fsrc) for i, r in enumerate(raw)]
    if "motor" in data:
        raw = data["motor"]
        if not isinstance(raw, list) or not raw:
            raise InputError("motor", raw, "needs one or more [[motor]] tables", src)
        rows += [(r, f"motor[{i}]", src) for i, r in enumerate(raw)]
    out = {}
    for raw, where, s in rows:
        m = _motor(raw, where, s)
        if m.name in out:
            raise InputError(f"{where}.name", m.name, "must be unique in the catalogue", s)
        out[m.name] = m
    return out


def _job(raw, where, n, base_dir, src, motors: bool) -> Job:
    _keys(raw, _JOB, where, src)
    if "path" not in raw:
        raise InputError(f"{where}.path", None, "is required (a path file, docs/paths.md)", src)
    pf = raw["path"]
    if not isinstance(pf, str):
        raise InputError(f"{where}.path", pf, "must be a path file name", src)
    path = load_path(base_dir / pf)
    tm = None
    if "torque_max" in raw:
        if motors:
            raise InputError(f"{where}.torque_max", raw["torque_max"],
                             "not allowed with motors: the bounds are the motors' peak torques "
                             "times the gear ratios", src)
        v = raw["torque_max"]
        tm = ((number(v, f"{where}.torque_max", src, positive=True),) * n
              if not isinstance(v, list) else vector(v, f"{where}.torque_max", n, src,
                                                     positive=True))
    elif not motors:
        raise InputError(f"{where}.torque_max", None, "is required when the study has no motors "
                         "([motors] choice or a motor variable)", src)
    red = _str(raw.get("redundancy", "tool"), f"{where}.redundancy", src, ("tool", "first"))
    hold = None
    if "hold_deg" in raw:
        h = raw["hold_deg"]
        h = h if isinstance(h, list) else [h]
        if len(h) not in (1, n - 2):
            raise InputError(f"{where}.hold_deg", raw["hold_deg"],
                             f"needs 1 or {n - 2} angles (degrees)", src)
        hold = tuple(math.radians(number(x, f"{where}.hold_deg", src, max_abs=LIMITS["angle_deg"]))
                     for x in h)
    elbow = raw.get("elbow")
    if elbow is not None and (type(elbow) is not int or elbow not in (1, -1)):
        raise InputError(f"{where}.elbow", elbow, "must be 1 or -1", src)
    samples = _int(raw.get("samples", 1001), f"{where}.samples", src, 11, 100_000)
    grid = _int(raw.get("grid", 1000), f"{where}.grid", src, 3, 100_000)
    free_nodes = _int(raw.get("free_nodes", 201), f"{where}.free_nodes", src, 11, 2001)
    free_end = _str(raw.get("free_end", "free"), f"{where}.free_end", src, ("free", "rest"))
    free_recheck = number(raw.get("free_recheck", 0.05), f"{where}.free_recheck", src, nonneg=True)
    if free_recheck > 1.0:
        raise InputError(f"{where}.free_recheck", free_recheck, "must be from 0 to 1 (a fraction "
                         "of the torque bounds)", src)
    name = string(raw.get("name", path.name or Path(pf).stem), f"{where}.name", src, max_len=200)
    return Job(name, path.to_dict(), tm, red, hold, elbow, samples, grid, free_nodes,
               free_end, free_recheck)


def _point2(v, fieldname, src):
    if not isinstance(v, list) or len(v) != 2:
        raise InputError(fieldname, v, "must be [x, y] (design length unit)", src)
    return tuple(number(x, fieldname, src) for x in v)


def _move(raw, n, units, base_has_bounds, motors, src) -> dict:
    """[move]: the placement of the 305 mm stroke (cycle_305mm), as ``robopt move`` takes it."""
    _keys(raw, _MOVE, "move", src)
    ft = _FT.get(units, 1.0)
    p0 = _point2(raw["from"], "move.from", src) if "from" in raw else \
        tuple(ft * x for x in MOVE_FROM_FT)
    p1 = _point2(raw["to"], "move.to", src) if "to" in raw else \
        tuple(ft * x for x in MOVE_TO_FT)
    stroke = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    want = STROKE_FT * ft
    if abs(stroke - want) > STROKE_TOL * want:
        raise InputError("move.to", list(p1), f"must be 305 mm ({want:g} design length units) "
                         f"from move.from = {list(p0)} within {100 * STROKE_TOL:g} %; it is "
                         f"{stroke:.6g}", src)
    tool = None
    if "tool_deg" in raw:
        tool = math.radians(number(raw["tool_deg"], "move.tool_deg", src, max_abs=LIMITS["angle_deg"]))
    tm = None
    if "torque_max" in raw:
        if motors:
            raise InputError("move.torque_max", raw["torque_max"], "not allowed with motors: the "
                             "bounds are the motors' peak torques times the gear ratios", src)
        v = raw["torque_max"]
        tm = ((number(v, "move.torque_max", src, positive=True),) * n
              if not isinstance(v, list) else vector(v, "move.torque_max", n, src, positive=True))
    elif not motors and not base_has_bounds:
        raise InputError("move.torque_max", None, "is required: the study has no motors and the "
                         "base design does not bound every motor's torque", src)
    intervals = _int(raw.get("intervals", 60), "move.intervals", src, 10, 400)
    starts = _int(raw.get("starts", 24), "move.starts", src, 1, 500)
    return {"from": p0, "to": p1, "tool": tool, "torque_max": tm, "intervals": intervals,
            "starts": starts}


def _bounded(value, fieldname, kind, src) -> float:
    """A value of a continuous variable, within the design file's limits for its kind
    (robopt.model.LIMITS: length/cg <= 1e6, mass/inertia <= 1e9); gears > 0."""
    hi = LIMITS["length" if kind == "cg" else kind][1] if kind != "gear" else None
    return number(value, fieldname, src, positive=kind != "cg", nonneg=True, hi=hi)


def _variable(raw, where, n, catalogue, link_model, src) -> Variable:
    _keys(raw, _VARIABLE, where, src)
    name = raw.get("name")
    m = _VAR_RE.match(name) if isinstance(name, str) else None
    if m is None:
        raise InputError(f"{where}.name", name, "must be link[i].length, link[i].cg, "
                         "link[i].mass, link[i].inertia, gear[i], motor or motor[i] "
                         "(i from 0, the link/joint number minus 1)", src)
    if m.group(2) is not None:
        kind, index = m.group(3), int(m.group(2))
    elif m.group(4) is not None:
        kind, index = "gear", int(m.group(4))
    else:
        kind, index = "motor", (int(m.group(6)) if m.group(6) is not None else None)
    if index is not None and not 0 <= index < n:
        raise InputError(f"{where}.name", name, f"index must be from 0 to {n - 1} "
                         f"(the design has {n} links)", src)
    if link_model == "tube" and kind in ("cg", "mass", "inertia"):
        raise InputError(f"{where}.name", name, "the tube link model derives cg, mass and "
                         "inertia; vary link lengths, motors or gears", src)
    if kind == "motor":
        if not catalogue:
            raise InputError(f"{where}.name", name, "a motor variable needs a catalogue "
                             "([[motor]] rows or [catalogue] file)", src)
        ch = raw.get("choices", sorted(catalogue))
        if not isinstance(ch, list) or not ch:
            raise InputError(f"{where}.choices", ch, "must be a list of catalogue names", src)
        for c in ch:
            _name_in(c, f"{where}.choices", catalogue, "a catalogue motor", src)
        if len(set(ch)) != len(ch):
            raise InputError(f"{where}.choices", ch, "must not repeat a motor", src)
        for k in ("min", "max", "steps", "values"):
            if k in raw:
                raise InputError(f"{where}.{k}", raw[k], "a motor variable takes only choices",
                                 src)
        return Variable(name, kind, index, choices=tuple(ch))
    if "choices" in raw:
        raise InputError(f"{where}.choices", raw["choices"], "only motor variables take choices",
                         src)
    if "values" in raw:
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise InputError(f"{where}.values", vals, "must be a non-empty list of numbers", src)
        vals = tuple(_bounded(v, f"{where}.values", kind, src) for v in vals)
        if len(set(vals)) != len(vals):
            raise InputError(f"{where}.values", list(vals), "must not repeat a value", src)
        return Variable(name, kind, index, min(vals), max(vals), None, vals)
    for k in ("min", "max"):
        if k not in raw:
            raise InputError(f"{where}.{k}", None, "is required (or give values = [...])", src)
    lo = _bounded(raw["min"], f"{where}.min", kind, src)
    hi = _bounded(raw["max"], f"{where}.max", kind, src)
    if hi < lo:
        raise InputError(f"{where}.max", hi, f"must be >= min = {lo}", src)
    steps = _int(raw["steps"], f"{where}.steps", src, 1, 1000) if "steps" in raw else None
    return Variable(name, kind, index, lo, hi, steps)


def study_from_dict(data: dict, source: str = "<study>", base_dir: Path | None = None) -> Study:
    """Validate a parsed study file; relative file names are resolved against ``base_dir``."""
    src = source
    base_dir = Path(base_dir or ".")
    _keys(data, _TOP, "", src)
    # one check of every value first: nesting, and every number finite and |x| <= 1e15
    # (robopt.validate; docs/limits.md) — the field checks below add the ranges
    nesting(data, "file", src, max_depth=MAX_DEPTH)
    magnitudes(data, "file", src)
    if "description" in data:
        string(data["description"], "description", src)
    name = _str(data.get("name", Path(source).stem), "name", src)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise InputError("name", name, "must use letters, digits, '_', '-', '.' only", src)
    if "design" not in data:
        raise InputError("design", None, "is required (the base design file)", src)
    dfile = data["design"]
    if not isinstance(dfile, str):
        raise InputError("design", dfile, "must be a design file name", src)
    dpath = base_dir / dfile
    arm = arm_from_dict(read_toml(dpath), source=str(dpath))
    n = arm.n
    if n < 3:
        raise InputError("design", dfile, "a study needs an arm of at least 3 links", src)
    base = arm_to_dict(arm)
    catalogue = _catalogue(data, base_dir, src)

    lm = data.get("link_model", {"kind": "given"})
    _keys(lm, _LINK_MODEL, "link_model", src)
    kind = _str(lm.get("kind", "given"), "link_model.kind", src, LINK_MODELS)
    link_model = {"kind": kind,
                  "tool_mass": number(lm.get("tool_mass", 0.0), "link_model.tool_mass", src,
                                      nonneg=True),
                  "motors_carried": lm.get("motors_carried", True)}
    if not isinstance(link_model["motors_carried"], bool):
        raise InputError("link_model.motors_carried", lm["motors_carried"], "must be true or false",
                         src)
    if kind == "tube":
        for k in ("outer_diameter", "wall", "density"):
            if k not in lm:
                raise InputError(f"link_model.{k}", None, "is required for the tube model", src)
            link_model[k] = number(lm[k], f"link_model.{k}", src, positive=True)
        if 2 * link_model["wall"] > link_model["outer_diameter"]:
            raise InputError("link_model.wall", link_model["wall"],
                             f"must be <= outer_diameter / 2 = {link_model['outer_diameter'] / 2}",
                             src)
    else:
        for k in ("outer_diameter", "wall", "density"):
            if k in lm:
                raise InputError(f"link_model.{k}", lm[k], "applies only to kind = 'tube'", src)

    motors_t = data.get("motors", {})
    _keys(motors_t, _MOTORS, "motors", src)
    choice = None
    if "choice" in motors_t:
        ch = motors_t["choice"]
        ch = [ch] * n if isinstance(ch, str) else ch
        if not isinstance(ch, list) or len(ch) != n:
            raise InputError("motors.choice", motors_t["choice"],
                             f"must be a catalogue name or a list of {n}", src)
        for c in ch:
            _name_in(c, "motors.choice", catalogue, "a catalogue motor", src)
        choice = tuple(ch)
    g = motors_t.get("gear", 1.0)
    gear = (number(g, "motors.gear", src, positive=True),) * n if not isinstance(g, list) else \
        vector(g, "motors.gear", n, src, positive=True)

    raw_vars = data.get("variable")
    if not isinstance(raw_vars, list) or not raw_vars:
        raise InputError("variable", raw_vars, "needs one or more [[variable]] tables", src)
    variables = tuple(_variable(r, f"variable[{i}]", n, catalogue, kind, src)
                      for i, r in enumerate(raw_vars))
    seen = set()
    for i, v in enumerate(variables):
        if v.name in seen:
            raise InputError(f"variable[{i}].name", v.name, "is given twice", src)
        seen.add(v.name)
    motor_vars = [v for v in variables if v.kind == "motor"]
    if any(v.index is None for v in motor_vars) and len(motor_vars) > 1:
        raise InputError("variable", "motor", "either one 'motor' (all joints) or 'motor[i]' "
                         "variables, not both", src)
    has_motors = choice is not None or bool(motor_vars)
    if motor_vars and choice is None and not any(v.index is None for v in motor_vars) \
            and len({v.index for v in motor_vars}) < n:
        raise InputError("motors.choice", None, "is required: the motor variables do not cover "
                         "every joint", src)
    if any(v.kind == "gear" for v in variables) and not has_motors:
        raise InputError("variable", "gear", "gear variables need motors", src)

    pickplace = _pickplace(data.get("pickplace"), base_dir, src) if "pickplace" in data else None
    raw_jobs = data.get("job")
    if isinstance(raw_jobs, dict):
        raw_jobs = [raw_jobs]
    raw_objs = data.get("objectives")
    wants_move = isinstance(raw_objs, list) and "cycle_305mm" in raw_objs
    if raw_jobs is None and (pickplace is not None or wants_move):
        raw_jobs = []
    if not isinstance(raw_jobs, list) or (not raw_jobs and pickplace is None and not wants_move):
        raise InputError("job", raw_jobs, "needs a [job] table (or [[job]] tables) with a path, "
                         "a [pickplace] scenario or the cycle_305mm objective", src)
    jobs = tuple(_job(r, f"job[{i}]" if len(raw_jobs) > 1 else "job", n, base_dir, src, has_motors)
                 for i, r in enumerate(raw_jobs))

    cons = data.get("constraints", {})
    _keys(cons, _CONSTRAINTS, "constraints", src)
    constraints = {"reach": True, "continuous_torque": has_motors, "torque_speed": False}
    for k, v in cons.items():
        if not isinstance(v, bool):
            raise InputError(f"constraints.{k}", v, "must be true or false", src)
        if k != "reach" and v and not has_motors:
            raise InputError(f"constraints.{k}", v, "needs motors", src)
        constraints[k] = v

    objs = data.get("objectives")
    if not isinstance(objs, list) or not objs:
        raise InputError("objectives", objs, f"must be a list of one or more of "
                         f"{', '.join(OBJECTIVES)}", src)
    for o in objs:
        if not isinstance(o, str) or o not in OBJECTIVES:
            raise InputError("objectives", o, f"must be one of {', '.join(OBJECTIVES)}", src)
    if len(set(objs)) != len(objs):
        raise InputError("objectives", objs, "must not repeat a name", src)
    if "motor_cost" in objs and not has_motors:
        raise InputError("objectives", "motor_cost", "needs motors", src)
    move = None
    if "move" in data and "cycle_305mm" not in objs:
        raise InputError("move", data["move"], "applies only with the cycle_305mm objective", src)
    if "cycle_305mm" in objs:
        move = _move(data.get("move", {}), n, arm.units, arm.torque_bounds() is not None,
                     has_motors, src)
    for o in objs:
        if OBJECTIVES[o][1] and not jobs:
            raise InputError("objectives", o, "needs a [job] with a path", src)
        if o in PICKPLACE_OBJECTIVES and pickplace is None:
            raise InputError("objectives", o, "needs a [pickplace] scenario", src)

    meth = data.get("method", {"kind": "grid"})
    _keys(meth, _METHOD, "method", src)
    mk = _str(meth.get("kind", "grid"), "method.kind", src, METHODS)
    method = {"kind": mk, "seed": _int(meth.get("seed", 0), "method.seed", src, 0, 2 ** 31 - 1)}
    if mk == "grid":
        method["steps"] = _int(meth.get("steps", 3), "method.steps", src, 1, 1000)
        for k in ("samples", "population", "generations"):
            if k in meth:
                raise InputError(f"method.{k}", meth[k], "does not apply to kind = 'grid'", src)
    elif mk in ("sobol", "lhs"):
        method["samples"] = _int(meth.get("samples", 64), "method.samples", src, 1, MAX_EVALUATIONS)
        for k in ("steps", "population", "generations"):
            if k in meth:
                raise InputError(f"method.{k}", meth[k], f"does not apply to kind = '{mk}'", src)
    else:
        method["population"] = _int(meth.get("population", 20), "method.population", src, 4, 10_000)
        method["generations"] = _int(meth.get("generations", 10), "method.generations", src,
                                     1, 10_000)
        for k in ("steps", "samples"):
            if k in meth:
                raise InputError(f"method.{k}", meth[k], "does not apply to kind = 'nsga2'", src)
        if method["population"] * method["generations"] > MAX_EVALUATIONS:
            raise InputError("method.generations", method["generations"],
                             f"population x generations must be at most {MAX_EVALUATIONS}", src)
    if mk == "grid":
        count = 1
        for v in variables:
            count *= len(v.grid_values(method["steps"]))
        if count > MAX_EVALUATIONS:
            raise InputError("method.steps", method["steps"], f"the grid has {count} points; at "
                             f"most {MAX_EVALUATIONS}", src)

    select = _str(data.get("select", objs[0]), "select", src, tuple(objs))
    out = data.get("output")
    if out is not None:
        if not isinstance(out, dict) or set(out) - {"dir"} or not isinstance(out.get("dir"), str):
            raise InputError("output", out, "must be a table with dir = \"FOLDER\"", src)
        out = str(base_dir / out["dir"])
    return Study(name, source, base, jobs, link_model, catalogue, choice, tuple(gear), variables,
                 constraints, tuple(objs), method, select, out, units=arm.units,
                 pickplace=pickplace, move=move)


def _pickplace(raw, base_dir, src) -> dict:
    """[pickplace]: a scenario file (docs/pickplace.md) whose arm the study replaces."""
    from ..pickplace.scenario import load_scenario
    _keys(raw, {"scenario", "products", "search_products"}, "pickplace", src)
    f = raw.get("scenario")
    if not isinstance(f, str):
        raise InputError("pickplace.scenario", f, "must be a scenario file name "
                         "(docs/pickplace.md)", src)
    path = base_dir / f
    sc = load_scenario(path)
    products = _int(raw.get("products", sc.products), "pickplace.products", src, 1, 1_000_000)
    search = _int(raw.get("search_products", 300), "pickplace.search_products", src, 1, 100_000)
    dfile = path.parent / read_toml(path)["design"]
    return {"scenario": sc, "file": str(path), "file_text": read_text(path),
            "design_text": read_text(dfile), "products": products,
            "search_products": search}


def load_study(filename) -> Study:
    """Read and validate a study file (docs/studies.md)."""
    p = Path(filename)
    return study_from_dict(read_toml(p), source=str(p), base_dir=p.parent)
