"""Study file validation, the link model, the methods, the Pareto front, one evaluation.

No Dask here (tests/test_study_dask.py runs the real engine).  Reference
values: closed forms stated at each test (tube mass and inertia, parallel-axis
theorem, V* ∝ sqrt(Tmax) of the closed form T = V² τ(s), brute-force
dominance), or the figure the corresponding command prints (its JSON).
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from robopt.cli import main
from robopt.errors import InputError
from robopt.model import arm_from_dict, load_arm
from robopt.study import (build_design, evaluate, fixed_points, load_study, pareto_indices,
                          point_key, study_from_dict)
from robopt.study.runner import make_task as task_of

EX = Path("examples").resolve()
CATALOGUE = [
    {"name": "A", "peak_torque": 10.0, "continuous_torque": 6.0, "no_load_speed": 1e6,
     "mass": 0.0, "rotor_inertia": 0.0, "price": 100.0},
    {"name": "B", "peak_torque": 25.0, "continuous_torque": 15.0, "no_load_speed": 1e6,
     "mass": 0.1, "rotor_inertia": 0.002, "price": 250.0},
]


def base(**over):
    d = {"name": "t", "design": str(EX / "thesis-1984.toml"), "objectives": ["vmax_tool", "moving_mass"],
         "motor": [dict(m) for m in CATALOGUE], "motors": {"choice": "A"},
         "job": {"path": str(EX / "paths" / "ellipse.toml")},
         "variable": [{"name": "link[0].length", "min": 1.5, "max": 1.6, "steps": 2},
                      {"name": "motor", "choices": ["A", "B"]}],
         "constraints": {"continuous_torque": False}}
    d.update(over)
    return d


def test_example_study_loads():
    st = load_study("examples/study.toml")
    assert st.objectives == ("vmax_tool", "moving_mass")
    assert [v.name for v in st.variables] == ["link[0].length", "link[1].length",
                                              "link[2].length", "motor"]
    assert len(fixed_points(st)) == 3 * 3 * 3 * 3
    assert st.units == "ft-slug-s"


@pytest.mark.parametrize("change,field", [
    ({"bogus": 1}, "bogus"),
    ({"objectives": ["speed"]}, "objectives"),
    ({"objectives": []}, "objectives"),
    ({"variable": [{"name": "link[7].length", "min": 1, "max": 2}]}, "variable[0].name"),
    ({"variable": [{"name": "link[0].width", "min": 1, "max": 2}]}, "variable[0].name"),
    ({"variable": [{"name": "link[0].length", "min": 2, "max": 1}]}, "variable[0].max"),
    ({"variable": [{"name": "link[0].length", "min": "a", "max": 1}]}, "variable[0].min"),
    ({"variable": [{"name": "motor", "choices": ["Z"]}]}, "variable[0].choices"),
    ({"motors": {"choice": "Q"}}, "motors.choice"),
    ({"method": {"kind": "annealing"}}, "method.kind"),
    ({"method": {"kind": "sobol", "samples": 0}}, "method.samples"),
    ({"method": {"kind": "grid", "population": 5}}, "method.population"),
    ({"select": "motor_cost"}, "select"),
    ({"job": {"path": str(EX / "paths" / "ellipse.toml"), "torque_max": 5}}, "job.torque_max"),
    ({"link_model": {"kind": "tube", "outer_diameter": 0.1, "wall": 0.2, "density": 1}},
     "link_model.wall"),
    ({"constraints": {"reach": "yes"}}, "constraints.reach"),
])
def test_bad_study_names_field_value_and_allowed(change, field):
    with pytest.raises(InputError) as e:
        study_from_dict(base(**change), source="s.toml")
    assert e.value.field == field
    assert "s.toml" in str(e.value) and e.value.allowed


def test_no_motors_needs_torque_bounds():
    d = base()
    del d["motor"], d["motors"]
    d["variable"] = d["variable"][:1]
    with pytest.raises(InputError) as e:
        study_from_dict(d, source="s.toml")
    assert e.value.field == "job.torque_max"


def test_cli_bad_study_is_one_line_exit_2(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(f'design = "{EX / "thesis-1984.toml"}"\nobjectives = ["vmax_tool"]\n'
                 '[job]\npath = "nope.toml"\ntorque_max = 20\n'
                 '[[variable]]\nname = "link[0].length"\nmin = 1\nmax = 2\n')
    assert main(["study", str(f), "--store", str(tmp_path / "r.db")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nope.toml" in err and "Traceback" not in err
    assert main(["study", "examples/study.toml", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["study", "examples/study.toml", "--scheduler", "not an address"]) == 2
    assert "--scheduler" in capsys.readouterr().err


def test_tube_link_model_closed_form():
    d = base(link_model={"kind": "tube", "outer_diameter": 0.1, "wall": 0.01, "density": 15.0,
                         "tool_mass": 0.05})
    st = study_from_dict(d, source="s.toml")
    design, info = build_design(st, {"link[0].length": 1.6, "motor": "B"})
    D, d_in, rho = 0.1, 0.08, 15.0
    for i, L in enumerate([1.6, 1.17, 0.833]):
        mt = rho * math.pi * (D ** 2 - d_in ** 2) / 4 * L          # tube mass
        It = mt * (L ** 2 / 12 + (D ** 2 + d_in ** 2) / 16)        # about its centre
        pts = [(0.1, L)] if i < 2 else [(0.05, L)]                 # next motor B / the tool
        m = mt + pts[0][0]
        cg = (mt * L / 2 + pts[0][0] * L) / m
        inertia = It + mt * (L / 2 - cg) ** 2 + pts[0][0] * (L - cg) ** 2 + 0.002  # + rotor, G = 1
        lk = design["link"][i]
        assert lk["length"] == L
        assert lk["mass"] == pytest.approx(m, rel=1e-13)
        assert lk["cg"] == pytest.approx(cg, rel=1e-13)
        assert lk["inertia"] == pytest.approx(inertia, rel=1e-13)
        assert lk["torque_max"] == 25.0
    assert info["moving_mass"] == pytest.approx(sum(lk["mass"] for lk in design["link"]))
    assert info["motor_cost"] == 750.0
    arm_from_dict(design)  # a valid design


def test_given_model_keeps_cg_fraction_and_gears_scale_limits():
    d = base(variable=[{"name": "link[1].length", "values": [1.3]},
                       {"name": "gear[2]", "min": 1, "max": 4}])
    st = study_from_dict(d, source="s.toml")
    design, info = build_design(st, {"link[1].length": 1.3, "gear[2]": 3.0})
    assert design["link"][1]["cg"] == pytest.approx(0.76 * 1.3 / 1.17, rel=1e-14)
    assert design["link"][2]["torque_max"] == 30.0 and design["link"][0]["torque_max"] == 10.0
    assert design["link"][2]["speed_max"] == pytest.approx(1e6 / 3)
    assert info["gear"] == [1.0, 1.0, 3.0]


def test_vmax_scales_with_sqrt_of_the_gear():
    """Motor A has no rotor inertia, no mass and no speed limit: the closed form
    T = V² τ(s) gives V* ∝ sqrt(G) when every joint's torque bound is G x peak."""
    d = base(variable=[{"name": "gear[0]", "values": [1.0, 4.0]},
                       {"name": "gear[1]", "values": [1.0, 4.0]},
                       {"name": "gear[2]", "values": [1.0, 4.0]}])
    st = study_from_dict(d, source="s.toml")
    v = {}
    for g in (1.0, 4.0):
        p = {"gear[0]": g, "gear[1]": g, "gear[2]": g}
        rec = evaluate(task_of(st, p, point_key(p)))
        assert rec["status"] == "ok", rec["reason"]
        v[g] = rec["objectives"]["vmax_tool"]
    assert v[4.0] / v[1.0] == pytest.approx(2.0, rel=1e-9)


def test_objectives_are_the_commands_figures(tmp_path, capsys):
    """vmax_tool = `robopt maxspeed DESIGN --path P --json` v_max and lap_time_optimal =
    `robopt plan DESIGN --path P --time-optimal --json` lap_time, on the written design."""
    from robopt.study.runner import write_outputs
    d = base(objectives=["vmax_tool", "lap_time_optimal", "moving_mass", "motor_cost"])
    d["job"]["hold_deg"] = 10.0
    st = study_from_dict(d, source="s.toml")
    p = {"link[0].length": 1.6, "motor": "B"}
    rec = evaluate(task_of(st, p, point_key(p)))
    assert rec["status"] == "ok", rec["reason"]
    files = write_outputs(st, [rec], [0], 0, tmp_path)
    best = files["best_design"]
    path = str(EX / "paths" / "ellipse.toml")
    assert main(["maxspeed", best, "--path", path, "--hold-deg", "10", "--json"]) == 0
    ms = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["vmax_tool"] == ms["v_max"]
    assert main(["plan", best, "--path", path, "--hold-deg", "10", "--time-optimal", "--json"]) == 0
    pl = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["lap_time_optimal"] == pl["lap_time"] and pl["within_bounds"]
    arm = load_arm(best)
    assert rec["objectives"]["moving_mass"] == pytest.approx(float(arm.masses.sum()), rel=1e-14)
    assert rec["objectives"]["motor_cost"] == 750.0
    # the time-optimal lap cannot be slower than the constant-speed lap at V*, nor the reverse
    assert rec["objectives"]["lap_time_optimal"] <= ms["lap_time"] * (1 + 1e-9)


def test_failed_and_infeasible_are_recorded_with_reasons():
    d = base(variable=[{"name": "link[0].cg", "values": [0.5, 9.0]},
                       {"name": "link[2].length", "values": [0.833, 0.2]}])
    st = study_from_dict(d, source="s.toml")
    ok = {"link[0].cg": 0.5, "link[2].length": 0.833}
    bad_cg = {"link[0].cg": 9.0, "link[2].length": 0.833}
    short = {"link[0].cg": 0.5, "link[2].length": 0.2}
    assert evaluate(task_of(st, ok, "k"))["status"] == "ok"
    r = evaluate(task_of(st, short, "k"))
    assert r["status"] == "infeasible" and "reach" in r["reason"] and r["objectives"] == {}
    with pytest.raises(InputError) as e:  # the runner records this as a failed evaluation
        arm_from_dict(build_design(st, bad_cg)[0])
    assert "cg" in str(e.value)


def test_grid_sobol_lhs_points():
    st = study_from_dict(base(method={"kind": "grid", "steps": 3}), source="s.toml")
    pts = fixed_points(st)
    assert len(pts) == 2 * 2                      # steps = 2 given on the variable
    assert {p["link[0].length"] for p in pts} == {1.5, 1.6}
    for kind in ("sobol", "lhs"):
        st = study_from_dict(base(method={"kind": kind, "samples": 16, "seed": 3}),
                             source="s.toml")
        a, b = fixed_points(st), fixed_points(st)
        assert a == b and len(a) == 16            # seeded: the same points
        x = np.array([p["link[0].length"] for p in a])
        assert np.all((1.5 <= x) & (x <= 1.6))
        assert {p["motor"] for p in a} == {"A", "B"}
        if kind == "lhs":  # one sample in each of the 16 strata of [min, max]
            assert sorted(np.floor((x - 1.5) / 0.1 * 16).astype(int)) == list(range(16))
        st2 = study_from_dict(base(method={"kind": kind, "samples": 16, "seed": 4}),
                              source="s.toml")
        assert fixed_points(st2) != a


def test_pareto_matches_brute_force_dominance():
    rng = np.random.default_rng(5)
    for trial in range(20):
        F = rng.integers(0, 6, size=(40, 3)).astype(float)   # ties on purpose
        senses = ["max", "min", "min"]
        G = F * np.array([-1, 1, 1])
        brute = [i for i in range(len(F)) if not any(
            np.all(G[j] <= G[i]) and np.any(G[j] < G[i]) for j in range(len(F)))]
        assert pareto_indices(F, senses) == brute


def test_point_key_is_stable():
    assert point_key({"a": 1.0, "m": "B"}) == point_key({"m": "B", "a": 1.0 + 1e-15})
    assert point_key({"a": 1.0}) != point_key({"a": 1.001})


def test_an_error_inside_an_evaluation_is_a_failed_record():
    st = study_from_dict(base(), source="s.toml")
    p = {"link[0].length": 1.5, "motor": "A"}
    task = task_of(st, p, "k")
    task["jobs"][0]["path"] = {"type": "circle", "center": [2.0, 0.0], "radius": -1.0}
    r = evaluate(task)
    assert r["status"] == "failed" and "radius" in r["reason"] and r["objectives"] == {}



class _Stream:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_bar_on_a_terminal_and_lines_otherwise():
    from robopt.cli.study import Progress
    recs = [{"status": s} for s in ["ok"] * 30 + ["failed"] * 5 + ["infeasible"] * 5]
    for tty in (True, False):
        stream = _Stream(tty)
        bar = Progress(stream)
        for i, r in enumerate(recs, 1):
            bar(i, len(recs), r)
        last = stream.text.replace("\r", "\n").strip().splitlines()[-1]
        assert "40/40" in last and "ok 30" in last and "failed 5" in last and "infeasible 5" in last
        if tty:
            assert stream.text.count("\r") == 40 and "[" + "#" * 30 + "]" in last
        else:
            assert "\r" not in stream.text and len(stream.text.splitlines()) == 20


def test_pickplace_objectives_are_robopt_pickplace_figures(tmp_path, capsys):
    """A [pickplace] job: cycle_time_mean and reject_rate are what `robopt pickplace` prints for
    the scenario with the study's design (written back) in place of the scenario's arm."""
    from robopt.study.runner import write_outputs
    f = tmp_path / "pp.toml"
    f.write_text(f'design = "{EX / "pickplace-arm.toml"}"\n'
                 'objectives = ["cycle_time_mean", "reject_rate", "moving_mass"]\n'
                 f'[pickplace]\nscenario = "{EX / "pickplace.toml"}"\nproducts = 30\n'
                 'search_products = 20\n'
                 '[[variable]]\nname = "link[1].length"\nvalues = [1.25]\n'
                 '[[variable]]\nname = "link[0].mass"\nvalues = [0.4]\n')
    st = load_study(f)
    p = {"link[1].length": 1.25, "link[0].mass": 0.4}
    rec = evaluate(task_of(st, p, point_key(p)))
    assert rec["status"] == "ok", rec["reason"]
    best = write_outputs(st, [rec], [0], 0, tmp_path)["best_design"]
    scen = (EX / "pickplace.toml").read_text().replace('design = "pickplace-arm.toml"',
                                                        f'design = "{best}"')
    assert best in scen
    (tmp_path / "scen.toml").write_text(scen)
    code = main(["pickplace", str(tmp_path / "scen.toml"), "--products", "30",
                 "--search-products", "20", "--json"])
    assert code in (0, 1)
    out = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["cycle_time_mean"] == out["cycle_time_mean"] > 0
    assert rec["objectives"]["reject_rate"] == out["max_sustained_reject_rate"] > 0
    # a home far outside the reach makes the design infeasible, with the loader's reason
    p2 = {"link[1].length": 1.25, "link[0].mass": 0.4}
    task = task_of(st, p2, "k")
    task["pickplace"]["scenario"] = task["pickplace"]["scenario"].with_(
        home=np.array([9.0, 0.0]))
    r = evaluate(task)
    assert r["status"] == "infeasible" and "arm.home" in r["reason"]


def test_pickplace_objective_needs_a_scenario():
    with pytest.raises(InputError) as e:
        study_from_dict(base(objectives=["reject_rate"]), source="s.toml")
    assert e.value.field == "objectives" and "pickplace" in e.value.allowed
