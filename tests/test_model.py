"""Design files: the shipped example loads; bad input names file, field, value, allowed."""

import math

import pytest

from robopt.errors import InputError
from robopt.model import arm_from_dict, arm_to_dict, load_arm

from reference import EXAMPLES, THESIS


def test_shipped_thesis_example_is_fig19():
    arm = load_arm(EXAMPLES / "thesis-1984.toml")
    ref = THESIS["fig19_design"]
    assert list(arm.masses) == ref["mass"]
    assert list(arm.inertias) == ref["inertia_about_cg"]
    assert list(arm.cgs) == ref["cg_from_proximal_joint"]
    assert list(arm.lengths) == ref["length"]
    assert arm.theta0 == (0.0, 0.0, 0.0) and arm.omega0 == (0.0, 0.0, 0.0)
    assert arm.web_speed == ref["web_speed"] and arm.units == "ft-slug-s"


def _base():
    return {"units": "ft-slug-s",
            "link": [{"length": 1.5, "mass": 0.25, "inertia": 0.1, "cg": 0.86},
                     {"length": 1.17, "mass": 0.5, "inertia": 0.178, "cg": 0.76}]}


def test_round_trip_with_options():
    d = _base()
    d["link"][0].update(theta_min_deg=-90.0, theta_max_deg=90.0, torque_max=20.0, speed_max=30.0)
    d["initial"] = {"theta_deg": [10.0, -20.0], "omega": [0.5, 0.0]}
    d["web"] = {"speed": 1.25}
    d["gravity"] = [0.0, -32.174]
    d["load"] = {"force": [1.0, 2.0], "torque": 0.5}
    arm = arm_from_dict(d, "t.toml")
    assert arm.theta0[0] == pytest.approx(math.radians(10.0))
    assert arm_from_dict(arm_to_dict(arm), "again") == arm


@pytest.mark.parametrize("mutate, field, allowed", [
    (lambda d: d["link"][0].update(mass=-1.0), "link 1.mass", "> 0"),
    (lambda d: d["link"][1].update(inertia=0), "link 2.inertia", "> 0"),
    (lambda d: d["link"][0].update(length=0.0), "link 1.length", "> 0"),
    (lambda d: d["link"][0].update(cg=2.0), "link 1.cg", "[0, length"),
    (lambda d: d["link"][0].update(cg=-0.1), "link 1.cg", "[0, length"),
    (lambda d: d["link"][0].update(mass=float("nan")), "link 1.mass", "finite"),
    (lambda d: d["link"][0].update(mass=float("inf")), "link 1.mass", "finite"),
    (lambda d: d["link"][0].update(mass="heavy"), "link 1.mass", "number"),
    (lambda d: d["link"][0].update(colour="red"), "link 1.colour", "unknown key"),
    (lambda d: d.update(units="furlong-stone-fortnight"), "units", "one of"),
    (lambda d: d.update(initial={"theta_deg": [0.0, 0.0, 0.0]}), "initial.theta_deg", "list of 2"),
    (lambda d: d.update(web={"speed": 1.0, "colour": 2}), "web.colour", "unknown key"),
    (lambda d: d.update(gravity=[0.0]), "gravity", "list of 2"),
    (lambda d: d.update(link=d["link"][:1]), "link", "2 to"),
    (lambda d: d["link"][0].update(theta_min_deg=10.0, theta_max_deg=0.0), "theta_min_deg", "<"),
    (lambda d: d["link"][0].pop("cg"), "link 1.cg", "required"),
])
def test_bad_input_names_field_value_and_allowed(mutate, field, allowed):
    d = _base()
    mutate(d)
    with pytest.raises(InputError) as err:
        arm_from_dict(d, "design.toml")
    msg = str(err.value)
    assert msg.startswith("design.toml: ") and field in msg and allowed in msg


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(InputError, match="cannot be read"):
        load_arm(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("units = \n")
    with pytest.raises(InputError, match="valid TOML"):
        load_arm(bad)
