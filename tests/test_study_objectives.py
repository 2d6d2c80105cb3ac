"""The objectives cycle_305mm and lap_free (issue #14 item 1) are the commands' figures.

Reference: what `robopt move DESIGN --from X,Y --to X,Y --return --json` prints as
``duration`` and `robopt plan DESIGN --path P --min-time-free --json` prints as
``lap_time``, on the design the study writes back (best.toml), with the same reduced
settings (few starts / intervals / nodes, to keep the suite fast).  Equality is
exact: the same deterministic IPOPT run on the same design.
"""

from __future__ import annotations

import json

import pytest

from robopt.cli import main
from robopt.errors import InputError
from robopt.study import evaluate, point_key, study_from_dict
from robopt.study.runner import make_task, write_outputs
from test_study_file import EX, base


def _eval(st, p):
    rec = evaluate(make_task(st, p, point_key(p)))
    return rec


def test_cycle_305mm_and_lap_free_are_the_commands_figures(tmp_path, capsys):
    d = base(objectives=["cycle_305mm", "lap_free", "moving_mass"])
    d["move"] = {"starts": 3, "intervals": 30}
    # min_time_free verifies between the nodes itself (tightening the node bounds), so 41
    # nodes pass the study's re-check without refinement
    d["job"].update(free_nodes=41, free_recheck=0.1)
    st = study_from_dict(d, source="s.toml")
    assert st.move["from"] == (2.0, -0.5) and st.move["to"] == (2.0, 0.5)   # issue #13 default
    assert study_from_dict(base(objectives=["cycle_305mm"]), source="s.toml").move[
        "starts"] == 24                                  # robopt move's defaults otherwise
    p = {"link[0].length": 1.6, "motor": "B"}
    rec = _eval(st, p)
    assert rec["status"] == "ok", rec["reason"]
    best = write_outputs(st, [rec], [0], 0, tmp_path)["best_design"]
    assert main(["move", best, "--from", "2,-0.5", "--to", "2,0.5", "--return",
                 "--starts", "3", "--intervals", "30", "--samples", "11", "--json"]) == 0
    mv = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["cycle_305mm"] == mv["duration"]
    assert mv["peak_ratio"] <= 1.0 + 1e-9       # the move's fine check (within the bounds)
    path = str(EX / "paths" / "ellipse.toml")
    chk = [c for c in rec["checks"] if "lap_free" in c][0]
    assert chk["lap_free_nodes"] == 41
    assert main(["plan", best, "--path", path, "--min-time-free", "--samples", "41",
                 "--json"]) == 0
    pl = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["lap_free"] == pl["lap_time"] and pl["converged"]
    # the re-check between the nodes is never below the node figure, and within its tolerance
    assert pl["peak_ratio_nodes"] - 1e-12 <= chk["lap_free_fine_ratio"] <= 1.1
    assert chk["lap_free_fine_ratio"] <= pl["peak_ratio"] + 1e-12  # the library checks finer
    # the thesis fig. 19 arm's 1.0 ft stroke, out and back at 20 lb*ft, is 0.389 s (issue #13,
    # independent CasADi run): motor B (25 lb*ft peak) on a longer link 1 cannot be 2x off it
    assert 0.2 < rec["objectives"]["cycle_305mm"] < 0.6


def test_cycle_305mm_without_motors_uses_the_move_torque_bound(tmp_path, capsys):
    """No motors: [move] torque_max is the bound, as `robopt move --torque-max` takes it,
    at another placement (still a 1.0 ft stroke)."""
    d = base(objectives=["cycle_305mm"], variable=[{"name": "link[0].length", "values": [1.5]}],
             constraints={}, move={"starts": 2, "intervals": 30, "torque_max": 10.0,
                                   "from": [1.8, 0.2], "to": [1.8, 1.2]})
    del d["motor"], d["motors"], d["job"]
    st = study_from_dict(d, source="s.toml")
    p = {"link[0].length": 1.5}
    rec = _eval(st, p)
    assert rec["status"] == "ok", rec["reason"]
    best = write_outputs(st, [rec], [0], 0, tmp_path)["best_design"]
    assert main(["move", best, "--from", "1.8,0.2", "--to", "1.8,1.2", "--return",
                 "--torque-max", "10", "--starts", "2", "--intervals", "30", "--samples", "11",
                 "--json"]) == 0
    mv = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["cycle_305mm"] == mv["duration"]
    assert max(mv["peak_torque"].values()) <= 10.0 * (1 + 1e-9)


def test_lap_free_recheck_can_fail_and_unreachable_stroke_is_infeasible(monkeypatch):
    import robopt.freetime
    # min_time_free's own tightening off: the 41-node motion (bounded at the nodes and the
    # interval midpoints) is then over between the nodes, and the study's re-check says so
    monkeypatch.setattr(robopt.freetime, "MAX_TIGHTEN", 0)
    d = base(objectives=["lap_free"])
    d["job"].update(free_nodes=41, free_recheck=0.0)
    st = study_from_dict(d, source="s.toml")
    rec = _eval(st, {"link[0].length": 1.6, "motor": "B"})
    assert rec["status"] == "failed" and "between the nodes" in rec["reason"]
    d = base(objectives=["cycle_305mm"], move={"from": [4.0, -0.5], "to": [4.0, 0.5]})
    st = study_from_dict(d, source="s.toml")
    rec = _eval(st, {"link[0].length": 1.5, "motor": "A"})
    assert rec["status"] == "infeasible" and "move.from" in rec["reason"]


@pytest.mark.parametrize("move,field", [
    ({"from": [2.0, 0.0], "to": [2.0, 0.5]}, "move.to"),          # a 0.5 ft stroke
    ({"from": [2.0], "to": [2.0, 0.5]}, "move.from"),
    ({"starts": 0}, "move.starts"),
    ({"intervals": 5}, "move.intervals"),
    ({"torque_max": 20}, "move.torque_max"),                       # refused with motors
    ({"speed": 1}, "move.speed"),
])
def test_bad_move_table_names_the_field(move, field):
    with pytest.raises(InputError) as e:
        study_from_dict(base(objectives=["cycle_305mm"], move=move), source="s.toml")
    assert e.value.field == field and "s.toml" in str(e.value)


@pytest.mark.parametrize("job,field", [
    ({"free_nodes": 5}, "job.free_nodes"), ({"free_end": "stop"}, "job.free_end"),
    ({"free_recheck": -1}, "job.free_recheck"), ({"free_recheck": 2}, "job.free_recheck")])
def test_bad_free_keys_name_the_field(job, field):
    d = base(objectives=["lap_free"])
    d["job"].update(job)
    with pytest.raises(InputError) as e:
        study_from_dict(d, source="s.toml")
    assert e.value.field == field


def test_move_only_with_cycle_objective_and_fingerprint_stable():
    with pytest.raises(InputError) as e:
        study_from_dict(base(move={}), source="s.toml")
    assert e.value.field == "move"
    a = study_from_dict(base(), source="s.toml").digest()
    d = base()
    d["job"].update(free_nodes=201, free_end="free", free_recheck=0.05)   # the defaults
    assert study_from_dict(d, source="s.toml").digest() == a
    d["job"]["free_nodes"] = 101
    assert study_from_dict(d, source="s.toml").digest() != a


def test_example_cycle_study_loads():
    from robopt.study import fixed_points, load_study
    st = load_study("examples/study-cycle.toml")
    assert st.objectives == ("cycle_305mm", "lap_free", "motor_cost")
    assert st.move["from"] == (2.0, -0.5) and st.move["starts"] == 24
    assert st.jobs[0].free_nodes == 201 and st.jobs[0].free_end == "free"
    assert len(fixed_points(st)) == 2 * 2 * 3


def test_cycle_305mm_is_unit_invariant(tmp_path):
    """The same arm in m-kg-s (exact conversions: 1 ft = 0.3048 m, 1 slug = 14.593902937 kg,
    1 lb*ft = 1.3558179483 N*m) gets the default stroke in metres and the same time (s),
    up to IPOPT's tolerance on the differently scaled problem (1e-4)."""
    import tomli_w
    from robopt.model import arm_to_dict, load_arm
    ft, slug, lbft = 0.3048, 14.593902937, 1.3558179483
    d = arm_to_dict(load_arm(EX / "thesis-1984.toml"))
    d["units"] = "m-kg-s"
    for lk in d["link"]:
        lk.update(length=lk["length"] * ft, cg=lk["cg"] * ft, mass=lk["mass"] * slug,
                  inertia=lk["inertia"] * slug * ft * ft)
    (tmp_path / "si.toml").write_text(tomli_w.dumps(d))
    out = {}
    for name, design, tm, var in (("ft", str(EX / "thesis-1984.toml"), 20.0, 1.5),
                                  ("si", str(tmp_path / "si.toml"), 20.0 * lbft, 1.5 * ft)):
        s = base(design=design, objectives=["cycle_305mm"], constraints={},
                 variable=[{"name": "link[0].length", "values": [var]}],
                 move={"starts": 3, "intervals": 30, "torque_max": tm})
        del s["motor"], s["motors"], s["job"]
        st = study_from_dict(s, source="s.toml")
        if name == "si":
            assert st.move["from"] == pytest.approx((2 * ft, -0.5 * ft), rel=1e-15)
        rec = _eval(st, {"link[0].length": var})
        assert rec["status"] == "ok", rec["reason"]
        out[name] = rec["objectives"]["cycle_305mm"]
    assert out["si"] == pytest.approx(out["ft"], rel=1e-4)


def test_vmax_optimal_is_the_maxspeed_commands_figure(tmp_path, capsys):
    """vmax_optimal (2 s a design since issue #16 item 7) is what `robopt maxspeed
    best.toml --path P --redundancy optimal --json` prints as v_max on the design the study
    writes back: the same deterministic run (exact equality), verified by the command's exact
    fine check (peak ratio <= 1)."""
    st = study_from_dict(base(objectives=["vmax_optimal", "moving_mass"]), source="s.toml")
    rec = _eval(st, {"link[0].length": 1.6, "motor": "B"})
    assert rec["status"] == "ok", rec["reason"]
    best = write_outputs(st, [rec], [0], 0, tmp_path)["best_design"]
    assert main(["maxspeed", best, "--path", str(EX / "paths" / "ellipse.toml"),
                 "--redundancy", "optimal", "--json"]) == 0
    ms = json.loads(capsys.readouterr().out)
    assert rec["objectives"]["vmax_optimal"] == ms["v_max"]
    chk = [c for c in rec["checks"] if "vmax_optimal_peak_ratio" in c][0]
    assert chk["vmax_optimal_peak_ratio"] == ms["peak_ratio"] and ms["peak_ratio"] <= 1.0 + 1e-9
    # the optimised redundancy is never slower than holding the tool (the held-tool V* is a
    # feasible point of its search)
    assert main(["maxspeed", best, "--path", str(EX / "paths" / "ellipse.toml"), "--json"]) == 0
    assert ms["v_max"] >= json.loads(capsys.readouterr().out)["v_max"]
