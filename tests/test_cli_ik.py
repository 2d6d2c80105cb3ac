"""``robopt ik`` through robopt.cli.main, with the subcommand registered here.

The example design examples/pickplace-arm.toml is the thesis's pick & place
arm (L = 1.5, 1.33, 0.67 ft; SPEC §6).  Reference numbers: thesis table 6.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import robopt.cli as cli

DESIGN = str(Path(__file__).resolve().parents[1] / "examples" / "pickplace-arm.toml")


@pytest.fixture(autouse=True)
def register_ik(monkeypatch):
    # cli/__init__.py registers subcommands in COMMANDS; "ik" is added there
    # separately, so the tests register it (and only it) themselves.
    monkeypatch.setattr(cli, "COMMANDS", ["ik"])


def run(capsys, *argv):
    code = cli.main(["ik", DESIGN, *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_table6_text(capsys):
    code, out, err = run(capsys, "--target", "2.5,0", "--guess", "-10,60")
    assert code == 0, err
    lines = out.splitlines()
    header = next(line for line in lines if line.strip().startswith("ITER"))
    assert header.split() == ["ITER", "THETA(2)", "THETA(3)", "F(1)", "F(2)"]
    rows = [line.split() for line in lines if line[:4].strip().isdigit()]
    assert [r[0] for r in rows] == ["0", "1", "2", "3", "4"]
    # Thesis table 6, iteration 1: −38.65, 112.3; F = −.2152, −.2106.
    assert float(rows[1][1]) == pytest.approx(-38.65, abs=0.005)
    assert float(rows[1][2]) == pytest.approx(112.3, abs=0.05)
    assert float(rows[1][3]) == pytest.approx(-0.2152, abs=5e-5)
    assert "FINAL ANGLES" in out and "THETA(2) = -29.29" in out and "THETA(3) = 103.8" in out


def test_defaults_are_the_thesis_problem(capsys):
    # Defaults: method newton, --fix-first 0, guess (−10, 60) — thesis table 6.
    code, out, _ = run(capsys, "--target", "2.5,0", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["method"] == "newton"
    assert data["iterations"][0]["theta_deg"] == pytest.approx([0.0, -10.0, 60.0])
    assert len(data["iterations"]) == 5


def test_json_fields(capsys):
    code, out, _ = run(capsys, "--target", "2.5,0", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["converged"] is True
    assert data["theta_deg"] == pytest.approx([0.0, -29.287, 103.816], abs=1e-3)
    assert data["ee"] == pytest.approx([2.5, 0.0], abs=1e-6)
    assert data["free"] == [1, 2]
    it = data["iterations"][2]
    assert set(it) == {"theta_deg", "error"} and len(it["error"]) == 2
    assert it["error"] == pytest.approx([-0.01522, 0.007849], abs=5e-6)  # thesis table 6


@pytest.mark.parametrize("spelling", [["--target", "-1.8,1.3"], ["--target=-1.8,1.3"]])
def test_negative_target_both_spellings(capsys, spelling):
    code, out, err = run(capsys, *spelling, "--method", "damped", "--json")
    assert code == 0, err
    assert json.loads(out)["ee"] == pytest.approx([-1.8, 1.3], abs=1e-8)


@pytest.mark.parametrize("spelling", [["--fix-first", "180"], ["--fix-first=180"]])
def test_fix_first_and_negative_guess(capsys, spelling):
    code, out, err = run(capsys, "--target", "-1.8,1.3", *spelling, "--guess", "-150,100", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["theta_deg"][0] == pytest.approx(180.0)
    assert data["ee"] == pytest.approx([-1.8, 1.3], abs=1e-6)


def test_unreachable_exits_2_naming_target_and_reach(capsys):
    # With θ1 = 0 held, (−1.8, 1.3) is 3.55 from the first link's tip: out of reach.
    code, out, err = run(capsys, "--target", "-1.8,1.3")
    assert code == 2 and out == ""
    assert "(-1.8, 1.3)" in err and "unreachable" in err and "0.66 to 2" in err


def test_unreachable_beyond_full_reach(capsys):
    code, _, err = run(capsys, "--target", "4,0", "--method", "damped")
    assert code == 2 and "(4, 0)" in err and "3.5" in err


@pytest.mark.parametrize("bad", [["--target", "2.5"], ["--target", "2.5,x"],
                                 ["--target", "2.5,0", "--guess", "1"],
                                 ["--target", "2.5,0", "--elbow", "up"],
                                 ["--target", "2.5,0", "--fix-first", "1,2"],
                                 ["--target", "2.5,0", "--tol", "-1"],
                                 ["--target", "2.5,0", "--method", "analytic", "--tol", "1e-3"]])
def test_bad_input_exits_2(capsys, bad):
    code, _, err = run(capsys, *bad)
    assert code == 2
    assert "error" in err and "Traceback" not in err


def test_analytic_elbow_branches(capsys):
    code, out, _ = run(capsys, "--target", "2.5,0", "--method", "analytic", "--json")
    assert code == 0
    down = json.loads(out)["theta_deg"]
    assert down == pytest.approx([0.0, -29.287, 103.816], abs=1e-3)  # thesis table 6 branch
    code, out, _ = run(capsys, "--target", "2.5,0", "--method", "analytic", "--elbow", "up",
                       "--json")
    assert code == 0
    assert json.loads(out)["theta_deg"] == pytest.approx([0.0, 29.287, -103.816], abs=1e-3)


def test_singular_guess_exits_1_with_history(capsys):
    code, out, err = run(capsys, "--target", "2.5,0", "--guess", "0,0", "--json")
    assert code == 1
    assert "singular" in err
    data = json.loads(out)
    assert data["converged"] is False and len(data["iterations"]) == 1


def test_missing_design_exits_2(capsys):
    code = cli.main(["ik", "no-such-file.toml", "--target", "1,1"])
    _, err = capsys.readouterr()
    assert code == 2 and "no-such-file.toml" in err


@pytest.mark.parametrize("plan_spelling,old_spelling", [("1", "down"), ("-1", "up")])
def test_elbow_takes_plans_spelling(capsys, plan_spelling, old_spelling):
    # plan/maxspeed spell the branch --elbow 1|-1; ik accepts that and keeps down|up.
    # Branch +1: relative angle of the last link θ3 − θ2 in [0, 180] deg (ik.analytic_angles).
    got = {}
    for spelling in (plan_spelling, old_spelling):
        code, out, err = run(capsys, "--target", "2.5,0", "--method", "analytic", "--elbow", spelling,
                             "--json")
        assert code == 0, err
        got[spelling] = json.loads(out)["theta_deg"]
    assert got[plan_spelling] == got[old_spelling]
    rel = got[plan_spelling][2] - got[plan_spelling][1]
    assert (rel > 0) == (plan_spelling == "1")


def test_hold_deg_is_fix_first(capsys):
    # plan's --hold-deg names the held absolute angle; ik's --fix-first stays an alias
    a = run(capsys, "--target", "-1.8,1.3", "--hold-deg", "180", "--guess", "-150,100", "--json")
    b = run(capsys, "--target", "-1.8,1.3", "--fix-first", "180", "--guess", "-150,100", "--json")
    assert a[0] == b[0] == 0
    da, db = json.loads(a[1]), json.loads(b[1])
    assert da["theta_deg"] == db["theta_deg"] and da["theta_deg"][0] == pytest.approx(180.0)
    # links numbered 1..n: the solved links 2 and 3, the JSON's 0-based "free" kept
    assert da["free"] == [1, 2] and da["free_links"] == [2, 3]
    code, _, err = run(capsys, "--target", "2.5,0", "--hold-deg", "1,2")
    assert code == 2 and "--hold-deg" in err and "Traceback" not in err
