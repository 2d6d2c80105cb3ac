"""URDF export checked against two independent URDF libraries.

Pinocchio (``pin``) builds the model from the exported URDF; its RNEA and CRBA
must reproduce robopt's inverse dynamics and mass matrix to 1e-9 (relative),
after converting robopt's absolute angles to URDF's relative joint angles
(φ_1 = θ_1, φ_i = θ_i − θ_{i−1}) and the units to SI.  The generalised
forces on relative joints are exactly the motor torques T12, T23, … .
yourdfpy parses the same file and its forward kinematics of the tool frame
must match robopt's end effector.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from robopt.cli import main
from robopt.dynamics import inverse_dynamics, mass_matrix
from robopt.kinematics import end_effector
from robopt.model import Arm, Link, load_arm, thesis_arm
from robopt.urdf import TO_SI, urdf_string

pin = pytest.importorskip("pinocchio")


def _arms():
    rng = np.random.default_rng(14)
    yield "thesis fig. 19 (ft-slug-s)", thesis_arm()
    links = tuple(Link(length=float(L), mass=float(m), inertia=float(i), cg=float(c * L),
                       torque_max=50.0, speed_max=8.0)
                  for L, m, i, c in zip(rng.uniform(0.3, 1.2, 4), rng.uniform(0.5, 5, 4),
                                        rng.uniform(0.01, 0.4, 4), rng.uniform(0.1, 0.9, 4)))
    yield "random 4-link (m-kg-s)", Arm(links=links, units="m-kg-s", name="four")
    yield "2-link vertical, gravity (m-kg-s)", Arm(
        links=(Link(0.7, 2.0, 0.09, 0.3), Link(0.5, 1.2, 0.03, 0.2)), units="m-kg-s",
        gravity=(0.0, -9.81))
    yield "thesis arm, gravity (ft-slug-s)", thesis_arm().with_(gravity=(3.0, -32.174))
    yield "pickplace arm file", load_arm("examples/pickplace-arm.toml")


ARMS = list(_arms())


def _model(arm):
    model = pin.buildModelFromXML(urdf_string(arm))
    k = TO_SI[arm.units]
    model.gravity.linear = np.array([arm.gravity[0] * k["accel"], arm.gravity[1] * k["accel"], 0.0])
    return model


def _q(phi):
    return np.ravel(np.column_stack([np.cos(phi), np.sin(phi)]))


@pytest.mark.parametrize("label,arm", ARMS, ids=[a[0] for a in ARMS])
def test_pinocchio_rnea_and_crba_match_robopt(label, arm):
    model = _model(arm)
    data = model.createData()
    n = arm.n
    assert model.nv == n and model.nq == 2 * n   # continuous joints: (cos, sin) per joint
    k = TO_SI[arm.units]
    rng = np.random.default_rng(1984)
    S = np.tril(np.ones((n, n)))                  # θ = S φ
    for _ in range(25):
        phi, dphi, ddphi = rng.uniform(-3, 3, n), rng.uniform(-4, 4, n), rng.uniform(-20, 20, n)
        theta, omega, alpha = S @ phi, S @ dphi, S @ ddphi
        tau_pin = pin.rnea(model, data, _q(phi), dphi, ddphi) / k["torque"]
        tau_rob = inverse_dynamics(arm, theta, omega, alpha)[0]
        scale = max(1.0, np.abs(tau_rob).max())
        assert np.abs(tau_pin - tau_rob).max() <= 1e-9 * scale, (tau_pin, tau_rob)
        M_pin = pin.crba(model, data, _q(phi))
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        M_rob = S.T @ mass_matrix(arm, theta)[0] @ S * k["inertia"]
        assert np.abs(M_pin - M_rob).max() <= 1e-9 * np.abs(M_rob).max()


def test_yourdfpy_tool_frame_is_robopt_end_effector(tmp_path):
    yourdfpy = pytest.importorskip("yourdfpy")
    arm = load_arm("examples/thesis-1984.toml")
    out = tmp_path / "arm.urdf"
    assert main(["export", "examples/thesis-1984.toml", "--format", "urdf", "--out", str(out)]) == 0
    robot = yourdfpy.URDF.load(str(out), load_meshes=False, build_scene_graph=True)
    assert [j for j in robot.actuated_joint_names] == ["joint1", "joint2", "joint3"]
    rng = np.random.default_rng(7)
    for _ in range(10):
        theta = rng.uniform(-math.pi, math.pi, 3)
        phi = np.diff(np.concatenate([[0.0], theta]))
        robot.update_cfg(phi)
        T = robot.get_transform("tool", "base_link")
        p = end_effector(arm, theta)[0] * TO_SI[arm.units]["length"]
        assert np.allclose(T[:2, 3], p, rtol=0, atol=1e-12)
        assert abs(T[2, 3]) < 1e-15
        # the tool frame's x axis is the last link's absolute direction
        assert np.allclose(T[:2, 0], [math.cos(theta[-1]), math.sin(theta[-1])], atol=1e-12)


def test_urdf_limits_units_and_names():
    arm = load_arm("examples/pickplace-arm.toml").with_(units="m-kg-s")
    root = ET.fromstring(urdf_string(arm.with_(links=tuple(
        Link(**{**lk.__dict__, "torque_max": 12.5, "speed_max": 3.0}) for lk in arm.links))))
    joints = root.findall("joint")
    assert [j.get("name") for j in joints] == ["joint1", "joint2", "joint3", "tool_joint"]
    for j in joints[:3]:
        assert j.get("type") == "continuous"
        assert float(j.find("limit").get("effort")) == 12.5
        assert float(j.find("limit").get("velocity")) == 3.0
    # ft-slug-s converts: 1 slug = 14.5939 kg, 1 ft = 0.3048 m (NIST SP 811)
    root = ET.fromstring(urdf_string(thesis_arm()))
    l1 = root.find("link[@name='link1']/inertial")
    assert float(l1.find("mass").get("value")) == pytest.approx(0.25 * 14.5939029, rel=1e-8)
    assert float(l1.find("origin").get("xyz").split()[0]) == pytest.approx(0.86 * 0.3048, rel=1e-12)
    assert float(l1.find("inertia").get("izz")) == pytest.approx(0.1 * 14.5939029 * 0.3048 ** 2,
                                                                 rel=1e-8)


def test_export_cli_stdout_and_bad_input(capsys, tmp_path):
    assert main(["export", "examples/thesis-1984.toml"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("<?xml") and "<robot" in out
    bad = tmp_path / "bad.toml"
    bad.write_text("[[link]]\nlength = -1\nmass = 1\ninertia = 1\ncg = 0\n"
                   "[[link]]\nlength = 1\nmass = 1\ninertia = 1\ncg = 0\n")
    assert main(["export", str(bad), "--format", "urdf"]) == 2
    err = capsys.readouterr().err
    assert "link 1.length" in err and "Traceback" not in err
