"""URDF export of a design, so the arm opens in ROS/MoveIt, Pinocchio or any URDF tool.

The planar arm becomes a serial chain in the x-y plane, joints about +z:

* ``base_link`` (the ground) — ``joint1`` (motor T12) — ``link1`` — ``joint2``
  (T23) — ``link2`` — … — ``linkn`` — ``tool_joint`` (fixed) — ``tool``.
* Joint i+1 sits at x = L_i in link i's frame; link i's centre of gravity
  at x = cg_i; ``izz`` = the link's inertia about its cg.  The out-of-plane
  moments ``ixx``, ``iyy`` do not enter planar motion; they are written
  equal to ``izz`` (a valid, positive-definite inertia) and are placeholders.
* URDF joint angles are **relative** (φ_i = θ_i − θ_{i−1}, φ_1 = θ_1), robopt's
  are absolute.  URDF joint efforts are then exactly robopt's motor torques
  T12, T23, … .
* Joints are ``continuous`` (robopt bounds are on absolute angles, which a
  URDF joint limit cannot express, except for joint 1: with
  ``theta_min_deg``/``theta_max_deg`` on link 1 joint 1 is ``revolute`` with
  those limits).  ``effort`` = ``torque_max`` and ``velocity`` = ``speed_max``
  where the design gives them.
* Units: URDF is SI.  An ``m-kg-s`` design is written as is; an
  ``ft-slug-s`` design is converted (1 ft = 0.3048 m, 1 slug =
  14.593902937 kg, 1 lb·ft = 1.3558179483 N·m).  Gravity is not part of a
  URDF: the design's in-plane gravity vector is given in a comment.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from .model import Arm

FT = 0.3048
SLUG = 14.593902937206364
LBF = SLUG * FT          # 1 lb = 1 slug·ft/s²  → N
TO_SI = {
    "ft-slug-s": {"length": FT, "mass": SLUG, "inertia": SLUG * FT * FT, "torque": LBF * FT,
                  "accel": FT},
    "m-kg-s": {"length": 1.0, "mass": 1.0, "inertia": 1.0, "torque": 1.0, "accel": 1.0},
}


def _f(x: float) -> str:
    return repr(float(x))


def urdf_string(arm: Arm, name: str | None = None) -> str:
    """The arm as a URDF document (str), SI units, relative joint angles."""
    k = TO_SI[arm.units]
    robot = ET.Element("robot", name=(name or arm.name or "robopt_arm").replace(" ", "_"))
    robot.append(ET.Comment(
        f" written by robopt from a {arm.units} design; SI units; joint angles relative "
        f"(phi_i = theta_i - theta_(i-1)); efforts = motor torques T12, T23, ...; in-plane gravity "
        f"of the design: ({_f(arm.gravity[0] * k['accel'])}, {_f(arm.gravity[1] * k['accel'])}) "
        f"m/s^2 "))
    ET.SubElement(robot, "link", name="base_link")
    parent, offset = "base_link", 0.0
    for i, lk in enumerate(arm.links, start=1):
        link = ET.SubElement(robot, "link", name=f"link{i}")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=f"{_f(lk.cg * k['length'])} 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_f(lk.mass * k["mass"]))
        izz = lk.inertia * k["inertia"]
        ET.SubElement(inertial, "inertia", ixx=_f(izz), ixy="0", ixz="0", iyy=_f(izz), iyz="0",
                      izz=_f(izz))
        L = lk.length * k["length"]
        vis = ET.SubElement(link, "visual")
        ET.SubElement(vis, "origin", xyz=f"{_f(L / 2)} 0 0", rpy="0 0 0")
        geo = ET.SubElement(vis, "geometry")
        ET.SubElement(geo, "box", size=f"{_f(L)} {_f(0.04 * L + 1e-3)} {_f(0.04 * L + 1e-3)}")
        limited = (i == 1 and lk.theta_min_deg is not None and lk.theta_max_deg is not None)
        joint = ET.SubElement(robot, "joint", name=f"joint{i}",
                              type="revolute" if limited else "continuous")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=f"link{i}")
        ET.SubElement(joint, "origin", xyz=f"{_f(offset)} 0 0", rpy="0 0 0")
        ET.SubElement(joint, "axis", xyz="0 0 1")
        lim = {}
        if lk.torque_max is not None:
            lim["effort"] = _f(lk.torque_max * k["torque"])
        if lk.speed_max is not None:
            lim["velocity"] = _f(lk.speed_max)
        if limited:
            lim.update(lower=_f(math.radians(lk.theta_min_deg)),
                       upper=_f(math.radians(lk.theta_max_deg)))
            lim.setdefault("effort", "0")
            lim.setdefault("velocity", "0")
        if lim:
            ET.SubElement(joint, "limit", **lim)
        parent, offset = f"link{i}", L
    ET.SubElement(robot, "link", name="tool")
    tj = ET.SubElement(robot, "joint", name="tool_joint", type="fixed")
    ET.SubElement(tj, "parent", link=parent)
    ET.SubElement(tj, "child", link="tool")
    ET.SubElement(tj, "origin", xyz=f"{_f(offset)} 0 0", rpy="0 0 0")
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


__all__ = ["urdf_string", "TO_SI", "FT", "SLUG"]
