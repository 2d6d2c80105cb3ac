"""One study point → a design file dict, with its motors, moving mass and cost.

The link model (docs/studies.md):

* ``given`` — each link keeps the base design's mass and inertia unless a
  variable sets them; when a length changes, the cg keeps its fraction of the
  length (cg / L) unless a variable sets it.
* ``tube`` — a uniform tube of outer diameter D, wall w and density ρ:
  m = ρ π (D² − d²) / 4 · L, d = D − 2w, cg = L / 2,
  I = m (L² / 12 + (D² + d²) / 16) about the cg.

Then, in both models, point masses are added and the link's mass, cg and
inertia recombined (parallel-axis theorem): the stator of the motor at joint
i + 1 (motor T_{i+1,i+2}) at the distal end of link i (``motors_carried``),
and ``tool_mass`` at the end of the last link.  The motor at joint 1 (T12)
stands on the ground.  The rotor inertia reflected through the gear,
G² J_rotor, is added to the inertia of the link the motor drives (the
rotor's coupling to the link carrying it is neglected: an approximation good
when G² J_rotor ≪ the link's inertia; stated in docs/studies.md).

With motors, each link of the written design carries ``torque_max`` = G ×
peak torque and ``speed_max`` = no-load speed / G (rad/s at the joint), so
``robopt maxspeed DESIGN.toml --path ...`` needs no ``--torque-max``.
"""

from __future__ import annotations

import copy
import math

from ..planning import Motor
from .spec import Study


def _tube(L, lm):
    D, w, rho = lm["outer_diameter"], lm["wall"], lm["density"]
    d = D - 2.0 * w
    m = rho * math.pi * (D * D - d * d) / 4.0 * L
    return m, L / 2.0, m * (L * L / 12.0 + (D * D + d * d) / 16.0)


def _combine(m0, cg0, I0, points):
    """Link (m0, cg0, I0 about its cg) plus point masses [(m, x)] → (m, cg, I about cg)."""
    m = m0 + sum(pm for pm, _ in points)
    cg = (m0 * cg0 + sum(pm * x for pm, x in points)) / m
    inertia = I0 + m0 * (cg0 - cg) ** 2 + sum(pm * (x - cg) ** 2 for pm, x in points)
    return m, cg, inertia


def point_motors(study: Study, point: dict):
    """(motor names per joint or None, gear ratios per joint) at a point."""
    n = study.n
    names = list(study.motor_choice) if study.motor_choice is not None else None
    gear = list(study.gear)
    for v in study.variables:
        if v.kind == "motor":
            if names is None:
                names = [point[v.name]] * n
            if v.index is None:
                names = [point[v.name]] * n
            else:
                names[v.index] = point[v.name]
        elif v.kind == "gear":
            gear[v.index] = float(point[v.name])
    return names, gear


def build_design(study: Study, point: dict) -> tuple[dict, dict]:
    """The design dict (design-file form) for ``point`` and its info:
    ``moving_mass``, ``motor_cost`` (None without motors), ``motors`` (names),
    ``gear``, ``motor_limits`` (per joint, at the joint: peak, continuous,
    no-load speed) — all in the design's units."""
    n = study.n
    base = study.base
    lm = study.link_model
    design = copy.deepcopy(base)
    links = design["link"]
    over = {}
    for v in study.variables:
        if v.kind in ("length", "cg", "mass", "inertia"):
            over[(v.index, v.kind)] = float(point[v.name])
    names, gear = point_motors(study, point)
    motors = [study.catalogue[nm] for nm in names] if names is not None else None
    for i, lk in enumerate(links):
        L0 = base["link"][i]["length"]
        L = over.get((i, "length"), L0)
        if lm["kind"] == "tube":
            m0, cg0, I0 = _tube(L, lm)
        else:
            m0 = over.get((i, "mass"), lk["mass"])
            I0 = over.get((i, "inertia"), lk["inertia"])
            cg0 = over.get((i, "cg"), lk["cg"] * L / L0)
        pts = []
        if motors is not None and lm["motors_carried"] and i + 1 < n:
            pts.append((motors[i + 1].mass, L))
        if i == n - 1 and lm["tool_mass"] > 0:
            pts.append((lm["tool_mass"], L))
        m, cg, inertia = _combine(m0, cg0, I0, [p for p in pts if p[0] > 0])
        if motors is not None:
            inertia += gear[i] ** 2 * motors[i].rotor_inertia
        if L < cg <= L * (1 + 1e-12) or -1e-12 * L <= cg < 0.0:  # rounding at the ends only
            cg = min(max(cg, 0.0), L)
        lk.update(length=L, mass=m, cg=cg, inertia=inertia)
        if motors is not None:
            lk["torque_max"] = gear[i] * motors[i].peak_torque
            lk["speed_max"] = motors[i].no_load_speed / gear[i]
    info = {
        "moving_mass": float(sum(lk["mass"] for lk in links)),
        "motor_cost": None if motors is None else float(sum(m.price for m in motors)),
        "motors": names,
        "gear": gear,
        "motor_limits": None if motors is None else [
            {"peak_torque": g * m.peak_torque, "continuous_torque": g * m.continuous_torque,
             "no_load_speed": m.no_load_speed / g} for m, g in zip(motors, gear)],
    }
    return design, info


def joint_motors(info: dict) -> list[Motor] | None:
    """The motors as :class:`robopt.planning.Motor` at the joints (after the gears)."""
    if info["motor_limits"] is None:
        return None
    return [Motor(**d) for d in info["motor_limits"]]
