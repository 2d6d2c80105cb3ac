"""Design data: the arm, its links, motors and the web — frozen and validated.

Conventions
-----------
* Links are numbered from the base outward, 0-based in code (the thesis calls
  them links 2, 3, 4 with the ground as body 1).
* Angles are **absolute** (each link's angle from the +x axis), radians inside
  the package; files and printouts use degrees in fields named ``*_deg``.
* Units are those named by ``Arm.units``: ``"ft-slug-s"`` (thesis: ft, slug,
  s, lb, lb·ft) or ``"m-kg-s"`` (m, kg, s, N, N·m).  Nothing is converted.
* The web (fabric conveyor) moves at constant ``web_speed`` along +y.
* The end-effector load (``load_force``, ``load_torque``) is what the end
  effector exerts *on the workpiece* (thesis eq. 4.66: the motors must supply
  it); zero for free motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from . import files
from .errors import InputError
from .validate import MAX_MAGNITUDE, choice, keys, link_field, number, string, vector

UNITS = {
    "ft-slug-s": {"length": "ft", "mass": "slug", "inertia": "slug*ft^2", "force": "lb",
                  "torque": "lb*ft", "speed": "ft/s", "time": "s", "power": "lb*ft/s"},
    "m-kg-s": {"length": "m", "mass": "kg", "inertia": "kg*m^2", "force": "N",
               "torque": "N*m", "speed": "m/s", "time": "s", "power": "W"},
}

MAX_LINKS = 12
MAX_FILE_BYTES = 1_000_000


@dataclass(frozen=True)
class Link:
    """One rigid link with a revolute joint (and its motor) at its proximal end.

    Parameters
    ----------
    length : distance between the link's joints (or joint and end effector).
    mass : link mass.
    inertia : moment of inertia about the link's centre of gravity.
    cg : distance of the centre of gravity from the proximal joint, along the link.
    theta_min_deg, theta_max_deg : optional bounds on the link's absolute angle.
    torque_max : optional bound on |torque| of the motor at the proximal joint.
    speed_max : optional bound on |relative joint speed| of that motor, rad/s.
    """

    length: float
    mass: float
    inertia: float
    cg: float
    theta_min_deg: float | None = None
    theta_max_deg: float | None = None
    torque_max: float | None = None
    speed_max: float | None = None


@dataclass(frozen=True)
class Arm:
    """An n-link planar revolute arm with its initial state and the web.

    ``theta0`` (rad, absolute) and ``omega0`` (rad/s) give the initial state;
    ``gravity`` is the acceleration of gravity in the arm's plane (zero for the
    thesis's horizontal arm).
    """

    links: tuple[Link, ...]
    units: str = "ft-slug-s"
    theta0: tuple[float, ...] = ()
    omega0: tuple[float, ...] = ()
    web_speed: float = 0.0
    gravity: tuple[float, float] = (0.0, 0.0)
    load_force: tuple[float, float] = (0.0, 0.0)
    load_torque: float = 0.0
    name: str = ""
    workspace_x: float | None = None  # the conveyor's line x = TR, informative

    def __post_init__(self):
        n = len(self.links)
        if not self.theta0:
            object.__setattr__(self, "theta0", (0.0,) * n)
        if not self.omega0:
            object.__setattr__(self, "omega0", (0.0,) * n)

    # --- arrays used by the numerics (computed once) -----------------------
    @property
    def n(self) -> int:
        return len(self.links)

    @cached_property
    def lengths(self) -> np.ndarray:
        return np.array([lk.length for lk in self.links], dtype=float)

    @cached_property
    def masses(self) -> np.ndarray:
        return np.array([lk.mass for lk in self.links], dtype=float)

    @cached_property
    def inertias(self) -> np.ndarray:
        return np.array([lk.inertia for lk in self.links], dtype=float)

    @cached_property
    def cgs(self) -> np.ndarray:
        return np.array([lk.cg for lk in self.links], dtype=float)

    @cached_property
    def lever(self) -> np.ndarray:
        """(n, n) lever arms: ``lever[i, j]`` = how far link j's angle moves CG i.

        ``L_j`` if j < i, ``r_i`` if j == i, 0 if j > i.  The CG of link i is at
        ``sum_j lever[i, j] * (cos th_j, sin th_j)``.
        """
        n = self.n
        ell = np.zeros((n, n))
        for i in range(n):
            ell[i, :i] = self.lengths[:i]
            ell[i, i] = self.cgs[i]
        return ell

    @cached_property
    def mass_coeffs(self) -> np.ndarray:
        """(n, n) symmetric c_ij with M(θ)_ij = c_ij cos(θ_i − θ_j) (SPEC §2)."""
        c = np.einsum("k,ki,kj->ij", self.masses, self.lever, self.lever)
        c[np.diag_indices(self.n)] += self.inertias
        return c

    @cached_property
    def first_moments(self) -> np.ndarray:
        """(n,) s_j = Σ_i m_i lever[i, j]: the mass moment that gravity acts through."""
        return self.masses @ self.lever

    @property
    def reach(self) -> float:
        return float(self.lengths.sum())

    @property
    def unit_names(self) -> dict[str, str]:
        return UNITS[self.units]

    def torque_bounds(self) -> np.ndarray | None:
        """(n,) |T| bounds per motor, or None if any motor has none."""
        b = [lk.torque_max for lk in self.links]
        return None if any(v is None for v in b) else np.array(b, dtype=float)

    def with_(self, **changes) -> "Arm":
        """A copy with fields replaced (validated again)."""
        data = {f: getattr(self, f) for f in self.__dataclass_fields__}
        data.update(changes)
        arm = Arm(**data)
        validate_arm(arm, source="Arm.with_")
        return arm

    def scaled(self, mass: float = 1.0, inertia: float = 1.0) -> "Arm":
        """A copy with every mass and/or inertia multiplied (model-error studies)."""
        links = tuple(Link(**{**lk.__dict__, "mass": lk.mass * mass,
                              "inertia": lk.inertia * inertia}) for lk in self.links)
        return self.with_(links=links)


# --------------------------------------------------------------------------
# Loading and validation
# --------------------------------------------------------------------------

_LINK_KEYS = {"length", "mass", "inertia", "cg", "theta_min_deg", "theta_max_deg",
              "torque_max", "speed_max", "name"}
_TOP_KEYS = {"units", "name", "link", "initial", "web", "gravity", "load", "description"}
_INITIAL_KEYS = {"theta_deg", "omega"}
_WEB_KEYS = {"speed", "x"}
_LOAD_KEYS = {"force", "torque"}


#: Bounds of the design file's numbers (design units; docs/limits.md).  Values
#: outside them are refused at input: they are no arm, and would overflow later.
LIMITS = {
    "length": (0, 1e6), "mass": (0, 1e9), "inertia": (0, 1e9),
    "angle_deg": 1e5, "torque_max": (0, 1e12), "speed_max": (0, 1e9),
    "omega": 1e6, "speed": 1e6, "position": 1e6, "gravity": 1e6, "force": 1e12, "torque": 1e12,
}


def _number(value, field_name, source, *, positive=False, nonneg=False, limit=None):
    if isinstance(limit, tuple):  # (0, hi): > 0 and <= hi
        return number(value, field_name, source, positive=True, hi=limit[1])
    return number(value, field_name, source, positive=positive, nonneg=nonneg,
                  max_abs=limit if limit is not None else MAX_MAGNITUDE)


def _vector(value, field_name, source, length, limit=None, per_link=False):
    return vector(value, field_name, length, source, per_link=per_link,
                  max_abs=limit if limit is not None else MAX_MAGNITUDE)


def _check_keys(table, allowed, where, source):
    keys(table, allowed, where, source)


def motor_names(n: int) -> list[str]:
    """The thesis's names of the n motors, T12, T23, T34, ... (T_i,i+1: the motor between
    body i and body i + 1, body 1 the ground); from 9 links on with an underscore (T9_10)."""
    sep = "" if n < 9 else "_"
    return [f"T{i + 1}{sep}{i + 2}" for i in range(n)]


def arm_from_dict(data: dict, source: str = "<design>") -> Arm:
    """Build and validate an :class:`Arm` from a parsed design file (see docs/design-file.md).

    Numbers are checked against :data:`LIMITS`; messages name links 1..n.
    """
    if not isinstance(data, dict):
        raise InputError("design", data, "must be a table of fields (a design file)", source)
    _check_keys(data, _TOP_KEYS, "", source)
    units = choice(data.get("units", "ft-slug-s"), "units", UNITS, source)
    raw_links = data.get("link")
    if not isinstance(raw_links, list) or not (2 <= len(raw_links) <= MAX_LINKS):
        raise InputError("link", raw_links, f"needs 2 to {MAX_LINKS} [[link]] tables", source)
    links = []
    for i, raw in enumerate(raw_links):
        where = link_field(i)
        _check_keys(raw, _LINK_KEYS, where, source)
        for key in ("length", "mass", "inertia", "cg"):
            if key not in raw:
                raise InputError(f"{where}.{key}", None, "is required", source)
        kw = {k: _number(raw[k], f"{where}.{k}", source, limit=LIMITS[k])
              for k in ("length", "mass", "inertia")}
        kw["cg"] = _number(raw["cg"], f"{where}.cg", source, limit=LIMITS["length"][1])
        for k in ("theta_min_deg", "theta_max_deg"):
            if k in raw:
                kw[k] = _number(raw[k], f"{where}.{k}", source, limit=LIMITS["angle_deg"])
        for k in ("torque_max", "speed_max"):
            if k in raw:
                kw[k] = _number(raw[k], f"{where}.{k}", source, limit=LIMITS[k])
        if "name" in raw:
            string(raw["name"], f"{where}.name", source, max_len=200)
        links.append(Link(**kw))
    n = len(links)
    initial = data.get("initial", {})
    _check_keys(initial, _INITIAL_KEYS, "initial", source)
    theta0 = tuple(math.radians(v) for v in
                   _vector(initial.get("theta_deg", [0.0] * n), "initial.theta_deg", source, n,
                           LIMITS["angle_deg"], per_link=True))
    omega0 = _vector(initial.get("omega", [0.0] * n), "initial.omega", source, n, LIMITS["omega"],
                     per_link=True)
    web = data.get("web", {})
    _check_keys(web, _WEB_KEYS, "web", source)
    web_speed = _number(web.get("speed", 0.0), "web.speed", source, limit=LIMITS["speed"])
    web_x = _number(web["x"], "web.x", source, limit=LIMITS["position"]) if "x" in web else None
    gravity = _vector(data.get("gravity", [0.0, 0.0]), "gravity", source, 2, LIMITS["gravity"])
    load = data.get("load", {})
    _check_keys(load, _LOAD_KEYS, "load", source)
    load_force = _vector(load.get("force", [0.0, 0.0]), "load.force", source, 2, LIMITS["force"])
    load_torque = _number(load.get("torque", 0.0), "load.torque", source, limit=LIMITS["torque"])
    name = string(data.get("name", ""), "name", source, max_len=200)
    if "description" in data:
        string(data["description"], "description", source, max_len=10_000)
    arm = Arm(links=tuple(links), units=units, theta0=theta0, omega0=omega0,
              web_speed=web_speed, gravity=gravity, load_force=load_force,
              load_torque=load_torque, name=name, workspace_x=web_x)
    validate_arm(arm, source)
    return arm


def validate_arm(arm: Arm, source: str = "<arm>") -> None:
    """Check the physical consistency of an arm; raise InputError on the first problem."""
    if not 2 <= arm.n <= MAX_LINKS:
        raise InputError("link", arm.n, f"needs 2 to {MAX_LINKS} links", source)
    for i, lk in enumerate(arm.links):
        where = link_field(i)
        for key in ("length", "mass", "inertia"):
            v = getattr(lk, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{where}.{key}", v, "must be a finite number > 0", source)
        if not (math.isfinite(lk.cg) and 0.0 <= lk.cg <= lk.length):
            raise InputError(f"{where}.cg", lk.cg,
                             f"must lie on the link, in [0, length = {lk.length}]", source)
        lo, hi = lk.theta_min_deg, lk.theta_max_deg
        if lo is not None and hi is not None and lo >= hi:
            raise InputError(f"{where}.theta_min_deg", lo,
                             f"must be < theta_max_deg = {hi}", source)
    for key in ("theta0", "omega0"):
        v = getattr(arm, key)
        if len(v) != arm.n:
            raise InputError(key, v, f"must have {arm.n} values, one per link", source)
    for i, (lk, th) in enumerate(zip(arm.links, arm.theta0)):
        d = math.degrees(th)
        if lk.theta_min_deg is not None and d < lk.theta_min_deg - 1e-9:
            raise InputError(f"initial.theta_deg[{i}]", d, label=f"initial.theta_deg (link {i + 1})",
                             allowed=f"below link {i + 1} theta_min_deg = {lk.theta_min_deg}", source=source)
        if lk.theta_max_deg is not None and d > lk.theta_max_deg + 1e-9:
            raise InputError(f"initial.theta_deg[{i}]", d, label=f"initial.theta_deg (link {i + 1})",
                             allowed=f"above link {i + 1} theta_max_deg = {lk.theta_max_deg}", source=source)


def read_toml(filename: str | Path, max_bytes: int = MAX_FILE_BYTES) -> dict:
    """Parse a TOML file, turning every failure into an InputError naming the file.

    Bounded (:mod:`robopt.files`): only a regular file of at most ``max_bytes``
    is read; nesting and dotted keys are checked before parsing.
    """
    return files.read_toml(filename, limit=max_bytes)


def load_arm(filename: str | Path) -> Arm:
    """Load a design file (TOML); see docs/design-file.md for the format."""
    return arm_from_dict(read_toml(filename), source=str(filename))


def arm_to_dict(arm: Arm) -> dict:
    """The design as a TOML-ready dict (inverse of :func:`arm_from_dict`)."""
    links = []
    for lk in arm.links:
        d = {"length": lk.length, "mass": lk.mass, "inertia": lk.inertia, "cg": lk.cg}
        for k in ("theta_min_deg", "theta_max_deg", "torque_max", "speed_max"):
            v = getattr(lk, k)
            if v is not None:
                d[k] = v
        links.append(d)
    out = {"units": arm.units}
    if arm.name:
        out["name"] = arm.name
    out["link"] = links
    out["initial"] = {"theta_deg": [math.degrees(t) for t in arm.theta0],
                      "omega": list(arm.omega0)}
    out["web"] = {"speed": arm.web_speed}
    if arm.workspace_x is not None:
        out["web"]["x"] = arm.workspace_x
    if any(arm.gravity):
        out["gravity"] = list(arm.gravity)
    if any(arm.load_force) or arm.load_torque:
        out["load"] = {"force": list(arm.load_force), "torque": arm.load_torque}
    return out


def thesis_arm() -> Arm:
    """The path-generation arm of the thesis's fig. 19 (ft, slug, s), at rest at 0°."""
    m, inertia = (0.25, 0.5, 0.23), (0.1, 0.178, 0.065)
    r, length = (0.86, 0.76, 0.604), (1.5, 1.17, 0.833)
    links = tuple(Link(length=L, mass=mm, inertia=ii, cg=rr)
                  for L, mm, ii, rr in zip(length, m, inertia, r))
    return Arm(links=links, units="ft-slug-s", name="thesis fig. 19")
