"""The analysis run (the thesis's ROB package, §8.2.1): integrate the motion
under a torque model, then the kinematics of every joint, CG and the end
effector, the motor torques and the pin forces — and the OUTPUT as CSV, JSON
and a readable printout (design data like fig. 19, torques like table 4).

Units: the design's (``arm.units``); angles in the series are absolute, in
degrees where the name says ``_deg`` and radians otherwise.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from .dynamics import kinetic_energy, motor_power, newton_euler, potential_energy
from .kinematics import Kinematics, kinematics
from .model import Arm, motor_names
from .simulate import Simulation


@dataclass(frozen=True)
class Analysis:
    """A simulated motion with its full kinematic and dynamic analysis."""

    arm: Arm
    sim: Simulation
    kin: Kinematics
    pin_force: np.ndarray  # (N, n, 2) force of body i-1 on link i at its proximal joint
    kinetic: np.ndarray    # (N,)
    potential: np.ndarray  # (N,)
    power: np.ndarray      # (N, n) motor power, torque x relative joint speed


def analyse(arm: Arm, sim: Simulation) -> Analysis:
    """Kinematics, pin forces and energies along a simulated motion."""
    kin = kinematics(arm, sim.t, sim.theta, sim.omega, sim.alpha)
    ne = newton_euler(arm, sim.theta, sim.omega, sim.alpha)
    return Analysis(arm=arm, sim=sim, kin=kin, pin_force=ne.pin_force,
                    kinetic=kinetic_energy(arm, sim.theta, sim.omega),
                    potential=potential_energy(arm, sim.theta),
                    power=motor_power(sim.torque, sim.omega))


#: The thesis's names of the motor torques: T12, T23, T34, … (robopt.model.motor_names).
torque_names = motor_names


def pin_names(n: int) -> list[str]:
    sep = "" if n < 9 else "_"
    return [f"F{i + 1}{sep}{i + 2}" for i in range(n)]


def to_dict(a: Analysis, extra: dict | None = None) -> dict:
    """Every series as plain lists (the JSON OUTPUT); keys documented in docs/output.md."""
    s, k = a.sim, a.kin
    u = a.arm.unit_names
    out = {
        "units": {"time": "s", "angle": "deg (theta_deg), rad elsewhere", "length": u["length"],
                  "speed": u["speed"], "torque": u["torque"], "force": u["force"],
                  "energy": f"{u['force']}*{u['length']}", "power": u["power"],
                  "angles": "absolute (each link from +x)"},
        "t": s.t,
        "theta_deg": np.degrees(s.theta),
        "omega": s.omega,
        "alpha": s.alpha,
        "torque_names": torque_names(a.arm.n),
        "torque": s.torque,
        "ee": k.ee.position[:, 0],
        "ee_velocity": k.ee.velocity[:, 0],
        "ee_speed": k.ee.speed[:, 0],
        "ee_acceleration": k.ee.acceleration[:, 0],
        "ee_rel": k.ee_rel.position[:, 0],
        "ee_rel_velocity": k.ee_rel.velocity[:, 0],
        "ee_rel_speed": k.ee_rel.speed[:, 0],
        "path_length": s.path_length,
        "joints": {"position": k.joints.position, "velocity": k.joints.velocity,
                   "acceleration": k.joints.acceleration},
        "cgs": {"position": k.cgs.position, "velocity": k.cgs.velocity,
                "acceleration": k.cgs.acceleration},
        "pin_force_names": pin_names(a.arm.n),
        "pin_force": a.pin_force,
        "pin_force_magnitude": np.linalg.norm(a.pin_force, axis=-1),
        "kinetic_energy": a.kinetic,
        "potential_energy": a.potential,
        "power": a.power,
        "integrator": {"method": "DOP853", "nfev": s.nfev, "nsteps": s.nsteps},
    }
    if extra:
        out.update(extra)
    return out


def csv_columns(a: Analysis) -> tuple[list[str], np.ndarray]:
    """Column names and the (N, ncol) table of the CSV OUTPUT."""
    n, s, k = a.arm.n, a.sim, a.kin
    names, cols = ["t"], [s.t[:, None]]

    def add(prefix_list, arr):
        names.extend(prefix_list)
        cols.append(arr.reshape(arr.shape[0], -1))

    idx = [str(i + 2) for i in range(n)]  # thesis numbering: link angles θ2, θ3, θ4
    add([f"theta{i}_deg" for i in idx], np.degrees(s.theta))
    add([f"omega{i}" for i in idx], s.omega)
    add([f"alpha{i}" for i in idx], s.alpha)
    add(torque_names(n), s.torque)
    for label, pm in (("P", k.ee), ("P_rel", k.ee_rel)):
        add([f"{label}_x", f"{label}_y"], pm.position[:, 0])
        add([f"{label}_vx", f"{label}_vy"], pm.velocity[:, 0])
        add([f"{label}_speed"], pm.speed[:, 0])
        add([f"{label}_ax", f"{label}_ay"], pm.acceleration[:, 0])
        add([f"{label}_acc"], pm.accel_magnitude[:, 0])
    for label, pm in (("J", k.joints), ("G", k.cgs)):
        for j in range(n):
            tag = f"{label}{j + 1}"
            add([f"{tag}_x", f"{tag}_y"], pm.position[:, j])
            add([f"{tag}_vx", f"{tag}_vy"], pm.velocity[:, j])
            add([f"{tag}_speed"], pm.speed[:, j])
            add([f"{tag}_ax", f"{tag}_ay"], pm.acceleration[:, j])
            add([f"{tag}_acc"], pm.accel_magnitude[:, j])
    for j, name in enumerate(pin_names(n)):
        add([f"{name}_x", f"{name}_y"], a.pin_force[:, j])
        add([name], np.linalg.norm(a.pin_force[:, j], axis=-1))
    add(["s"], s.path_length)
    add(["kinetic_energy", "potential_energy"], np.stack([a.kinetic, a.potential], axis=1))
    add([f"power_{t}" for t in torque_names(n)], a.power)
    return names, np.hstack(cols)


def to_csv(a: Analysis) -> str:
    names, table = csv_columns(a)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in table:
        w.writerow([repr(float(v)) for v in row])
    return buf.getvalue()


def fortran_e(x: float, digits: int = 3) -> str:
    """Format like FORTRAN's E9.3 as the thesis prints: .145E+02, -.245E+01."""
    if x == 0:
        return "." + "0" * digits + "E+00"
    e = math.floor(math.log10(abs(x))) + 1
    m = abs(x) / 10 ** e
    rounded = round(m, digits)
    if rounded >= 1.0:
        e += 1
        rounded = round(abs(x) / 10 ** e, digits)
    mant = f"{rounded:.{digits}f}"[1:]
    return f"{'-' if x < 0 else ''}{mant}E{e:+03d}"


def design_printout(arm: Arm) -> str:
    """The design data echoed like the thesis's fig. 19."""
    u = arm.unit_names
    lines = ["I N P U T   D A T A", "", "MASS OF THE LINKS ARE", ""]
    lines += [f" M({i + 1})= {fortran_e(lk.mass)} ({u['mass'].upper()})" for i, lk in enumerate(arm.links)]
    lines += ["", "THE MOMENT OF INERTIA OF THE LINKS ARE", ""]
    lines += [f" I({i + 1})= {fortran_e(lk.inertia)} ({u['inertia'].upper()})" for i, lk in enumerate(arm.links)]
    lines += ["", "THE CENTERS OF MASS ARE LOCATED AT", ""]
    lines += [f" R({i + 1})= {fortran_e(lk.cg)} ({u['length'].upper()})" for i, lk in enumerate(arm.links)]
    lines += ["", "THE LINK LENGTH ARE", ""]
    lines += [f" L({i + 1})= {fortran_e(lk.length)} ({u['length'].upper()})" for i, lk in enumerate(arm.links)]
    lines += ["", "THE INITIAL CONDITIONS ARE", ""]
    # links 1..n from the base, as in every output (docs/output.md, naming); absolute angles
    lines += [f" THETA({i + 1})= {fortran_e(math.degrees(t))} (DEG, ABSOLUTE)" for i, t in enumerate(arm.theta0)]
    lines += [f" THETA DOT({i + 1})= {fortran_e(w)} (RAD/SEC)" for i, w in enumerate(arm.omega0)]
    lines += ["", "THE WEB VELOCITY IS", "", f" V0= {fortran_e(arm.web_speed)} ({u['speed'].upper()})"]
    if any(arm.gravity):
        lines += ["", f"GRAVITY = ({arm.gravity[0]:g}, {arm.gravity[1]:g}) ({u['length'].upper()}/S**2)"]
    if any(arm.load_force) or arm.load_torque:
        lines += ["", f"END-EFFECTOR LOAD F = ({arm.load_force[0]:g}, {arm.load_force[1]:g}) "
                      f"({u['force'].upper()}), T = {arm.load_torque:g} ({u['torque'].upper()})"]
    limits = [(i, lk) for i, lk in enumerate(arm.links)
              if any(v is not None for v in (lk.theta_min_deg, lk.theta_max_deg, lk.torque_max, lk.speed_max))]
    if limits:
        lines += ["", "LIMITS"]
        for i, lk in limits:
            lines.append(f" LINK {i + 1}: theta [{lk.theta_min_deg}, {lk.theta_max_deg}] deg, "
                         f"|T| <= {lk.torque_max} ({u['torque'].upper()}), "
                         f"|speed| <= {lk.speed_max} (RAD/SEC)")
    return "\n".join(lines)


def torque_printout(t, torque) -> str:
    """Torque histories like the thesis's table 4."""
    n = torque.shape[1]
    head = "TIME".ljust(10) + "".join(name.ljust(11) for name in torque_names(n))
    lines = ["T O R Q U E   H I S T O R I E S :", "", head]
    for ti, row in zip(t, torque):
        lines.append(fortran_e(ti).ljust(10) + "".join(fortran_e(v).ljust(11) for v in row))
    return "\n".join(lines)


def printout(a: Analysis, model_text: str = "", every: int = 1) -> str:
    """The readable OUTPUT: design data, torque model, torque histories, end effector."""
    s, k = a.sim, a.kin
    sel = slice(None, None, max(1, every))
    parts = [design_printout(a.arm), ""]
    if model_text:
        parts += ["TORQUE MODELS", model_text, ""]
    parts += [torque_printout(s.t[sel], s.torque[sel]), ""]
    u = a.arm.unit_names
    lines = ["E N D - E F F E C T O R :", "",
             f"{'TIME':<10}{'XP':>10}{'YP':>10}{'YPR':>10}{'SPEED':>10}{'S':>10}"]
    for i in range(s.t.size)[sel]:
        p, pr = k.ee.position[i, 0], k.ee_rel.position[i, 0]
        lines.append(f"{s.t[i]:<10.4f}{p[0]:>10.4f}{p[1]:>10.4f}{pr[1]:>10.4f}"
                     f"{k.ee.speed[i, 0]:>10.4f}{s.path_length[i]:>10.4f}")
    lines += ["", f"(lengths in {u['length']}, speeds in {u['speed']}, torques in {u['torque']}, "
                  f"time in s; YPR = YP - V0*t, position on the web)"]
    pk = np.abs(s.torque).max(axis=0)
    lines += ["", "PEAK |TORQUE|: " + ", ".join(f"{nm} = {v:.4g}" for nm, v in zip(torque_names(a.arm.n), pk))
              + f" ({u['torque']})"]
    pf = np.linalg.norm(a.pin_force, axis=-1).max(axis=0)
    lines += ["PEAK PIN FORCE: " + ", ".join(f"{nm} = {v:.4g}" for nm, v in zip(pin_names(a.arm.n), pf))
              + f" ({u['force']})"]
    return "\n".join(parts + lines) + "\n"


def fourier_text(x, n: int) -> str:
    """The Fourier models written out like the thesis's §8.3 display."""
    from .torque import FourierTorque
    m = FourierTorque(tuple(x), n)
    a0, a, b, c = m.coefficients()
    out = []
    for i, name in enumerate(torque_names(n)):
        terms = "".join(f" + {a[i, k]:.4g}*COS({b[i, k]:.4g}*t) + {c[i, k]:.4g}*SIN({b[i, k]:.4g}*t)"
                        for k in range(a.shape[1]))
        out.append(f" {name} = {a0[i]:.4g}{terms}")
    return "\n".join(out)
