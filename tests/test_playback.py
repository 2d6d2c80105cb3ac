"""Playback of planned torques on a true arm: open loop vs feedback under model error."""

import numpy as np
import pytest

from robopt.model import thesis_arm
from robopt.paths import load_path
from robopt.planning import path_torques, timed_motion
from robopt.playback import ModelError, playback, true_arm

from reference import EXAMPLES


@pytest.fixture(scope="module")
def plan():
    arm = thesis_arm()
    path = load_path(EXAMPLES / "paths" / "half-circle.toml")
    m = timed_motion(arm, path, 6.0, samples=201)  # 0.47 s at 6 ft/s, tool held at 0°
    return arm, m, path_torques(arm, m)


def test_exact_torques_reproduce_the_path_open_loop(plan):
    # No model error: the open-loop re-simulation of the inverse-dynamics torques
    # tracks the plan.  What remains is the cubic-spline interpolation of the
    # torques between the 201 plan samples (h = 2.4 ms) and the integrator
    # (rtol 1e-7): measured 1.3e-5 ft; bound 1e-4 ft.
    arm, m, T = plan
    out = playback(arm, m.t, m.theta, m.omega, m.alpha, T, controllers=("open",),
                   model_error=ModelError(payload=0.0, inertia_scale=1.0, noise=0.0))
    assert out["open"].tracking_error.max() < 1e-4


def test_feedback_beats_open_loop_under_model_error(plan):
    # payload +20 % of the last link's mass at the tip, inertia −10 %, torque noise 2 %
    arm, m, T = plan
    err = ModelError(payload=0.2, inertia_scale=0.9, noise=0.02, noise_dt=0.02, seed=7)
    out = playback(arm, m.t, m.theta, m.omega, m.alpha, T, model_error=err)
    e = {k: v.summary()["path_error_max"] for k, v in out.items()}
    assert e["open"] > 10 * e["pd"]          # open loop drifts off the path
    assert e["computed"] <= e["pd"] * 1.05   # the model-based law does at least as well
    assert e["pd"] < 0.02                    # feedback holds the path to 0.02 ft here
    # deterministic for a seed
    again = playback(arm, m.t, m.theta, m.omega, m.alpha, T, model_error=err, controllers=("open",))
    np.testing.assert_array_equal(again["open"].theta, out["open"].theta)


def test_payload_lumping_closed_form():
    # A point mass mp at the tip: total mass m + mp, first moment m r + mp L,
    # inertia about the new CG by the parallel-axis theorem.
    arm = thesis_arm()
    t = true_arm(arm, ModelError(payload=0.2, inertia_scale=0.9, noise=0.0))
    lk, tk = arm.links[-1], t.links[-1]
    mp = 0.2 * lk.mass
    assert tk.mass == pytest.approx(lk.mass + mp)
    assert tk.mass * tk.cg == pytest.approx(lk.mass * lk.cg + mp * lk.length)
    i_tip = 0.9 * lk.inertia + lk.mass * (lk.length - lk.cg) ** 2  # about the tip, before the payload
    assert tk.inertia + tk.mass * (lk.length - tk.cg) ** 2 == pytest.approx(i_tip)
    assert t.links[0].inertia == pytest.approx(0.9 * arm.links[0].inertia)


def test_cli_playback_json(capsys):
    import json
    from robopt.cli import main
    rc = main(["playback", str(EXAMPLES / "thesis-1984.toml"), "--path", str(EXAMPLES / "paths" / "line.toml"),
               "--speed", "8", "--samples", "101", "--noise", "0", "--controllers", "open,computed", "--json"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["controllers"]) == {"open", "computed"}
    assert data["controllers"]["computed"]["path_error_max"] < data["controllers"]["open"]["path_error_max"]
    assert main(["playback", str(EXAMPLES / "thesis-1984.toml"), "--path", str(EXAMPLES / "paths" / "line.toml"),
                 "--speed", "-1"]) == 2
    assert main(["playback", str(EXAMPLES / "thesis-1984.toml"), "--path", str(EXAMPLES / "paths" / "line.toml"),
                 "--speed", "8", "--controllers", "magic"]) == 2


def test_torque_max_saturates_the_motors(plan):
    arm, m, T = plan
    err = ModelError(payload=0.2, inertia_scale=0.9, noise=0.0)
    free = playback(arm, m.t, m.theta, m.omega, m.alpha, T, controllers=("open", "pd"), model_error=err)
    peak = np.abs(T).max(axis=0)
    # a bound far above every torque the run applies changes nothing
    big = playback(arm, m.t, m.theta, m.omega, m.alpha, T, controllers=("open", "pd"), model_error=err,
                   torque_max=100 * peak)
    for k in ("open", "pd"):
        np.testing.assert_array_equal(big[k].ee, free[k].ee)
        assert big[k].summary()["saturated_fraction"] == [0.0, 0.0, 0.0]
    # half the plan's peak: the applied torques never exceed the bound, some samples sit
    # at it, and the arm then leaves the path further than without the limit
    low = playback(arm, m.t, m.theta, m.omega, m.alpha, T, controllers=("open",), model_error=err,
                   torque_max=0.5 * peak)["open"]
    assert np.all(np.abs(low.torque) <= 0.5 * peak + 1e-12)
    frac = low.summary()["saturated_fraction"]
    assert all(0 < f < 1 for f in frac)
    assert low.path_error.max() > free["open"].path_error.max()
    with pytest.raises(Exception, match="torque_max"):
        playback(arm, m.t, m.theta, m.omega, m.alpha, T, torque_max=[1.0, -1.0, 1.0])


def test_cli_playback_torque_max_and_store(tmp_path, capsys):
    import json
    from robopt.cli import main
    from robopt.store import Store
    db = str(tmp_path / "p.db")
    argv = ["playback", str(EXAMPLES / "thesis-1984.toml"), "--path", str(EXAMPLES / "paths" / "half-circle.toml"),
            "--speed", "3", "--samples", "61", "--noise", "0", "--controllers", "open", "--store", db]
    assert main(argv + ["--json"]) == 0
    free = json.loads(capsys.readouterr().out)
    peak = free["plan_peak_torque"]
    # a bound below the plan's own peak: exit 1, the run recorded as infeasible
    tm = ",".join(f"{0.8 * p:.6g}" for p in peak)
    assert main(argv + ["--torque-max", tm, "--json"]) == 1
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert data["within_bounds"] is False and max(data["plan_peak_ratio"]) == pytest.approx(1 / 0.8, rel=1e-5)
    assert "T12" in cap.err and "lb*ft" in cap.err
    with Store(db) as st:
        runs = st.list_runs()
        assert [r["status"] for r in runs] == ["infeasible", "done"]
        rec = st.get_run(runs[1]["id"])
    assert rec["kind"] == "playback" and rec["cpu"]["playback"] > 0
    assert len(rec["result"]["t"]) == 61 and rec["result"]["torque_names"] == ["T12", "T23", "T34"]
    assert main(argv + ["--torque-max", "1,2"]) == 2
    assert "--torque-max" in capsys.readouterr().err
