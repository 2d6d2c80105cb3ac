"""Regression tests for each hostile-input case of issue #17 (the web ones excepted).

Each case is replayed through the real CLI (``robopt.cli.main`` in-process, stderr
captured) and must end with exit 2 (bad input) or 1 (infeasible / not converged)
and ONE line on stderr — never a traceback, a hang or non-finite JSON.
"""

import json
import os
import sqlite3

import numpy as np
import pytest

from robopt import store as store_mod
from robopt.cli import common, main
from robopt.errors import ConvergenceError, InputError, NonFiniteError
from robopt.model import load_arm, thesis_arm
from robopt.simulate import simulate, simulate_to_lengths
from robopt.store import Store
from robopt.torque import FourierTorque

from reference import EXAMPLES, X_THESIS

D = str(EXAMPLES / "thesis-1984.toml")
ELLIPSE = str(EXAMPLES / "paths" / "ellipse.toml")
LINE = str(EXAMPLES / "paths" / "line.toml")
SCENARIO = EXAMPLES / "pickplace.toml"
X = ",".join(map(str, X_THESIS))

DESIGN = """units = "ft-slug-s"
[[link]]
length = 1.5
mass = {m1}
inertia = 0.1
cg = 0.86
[[link]]
length = 1.17
mass = 0.5
inertia = 0.178
cg = 0.76
[[link]]
length = 0.833
mass = 0.23
inertia = 0.065
cg = 0.604
[initial]
theta_deg = [0.0, 0.0, 0.0]
omega = {omega}
"""


def design(tmp_path, m1="0.25", omega="[0.0, 0.0, 0.0]", extra="", name="d.toml"):
    f = tmp_path / name
    f.write_text(extra + DESIGN.format(m1=m1, omega=omega))
    return str(f)


def cli(capsys, *argv):
    """(exit code, stdout, stderr) of one in-process run; argparse exits are caught."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys, *argv, code=2, needle=None):
    got, out, err = cli(capsys, *argv)
    lines = [ln for ln in err.strip().splitlines() if " recorded in " not in ln]
    assert got == code, (got, err)
    assert "Traceback" not in err and len(lines) == 1, err
    if needle:
        assert needle in lines[0], lines[0]
    return lines[0]


def scenario_file(tmp_path, text):
    (tmp_path / "pickplace-arm.toml").write_text((EXAMPLES / "pickplace-arm.toml").read_text())
    f = tmp_path / "scenario.toml"
    f.write_text(text)
    return str(f)


# --------------------------------------------------------------------------- numbers
def test_400_and_5000_digit_integers_in_design_path_scenario(tmp_path, capsys):
    for digits in (400, 5000):
        big = "9" * digits
        refused(capsys, "simulate", design(tmp_path, m1=big), "--fourier", X, needle="d.toml")
        p = tmp_path / "p.toml"
        p.write_text(f'type = "ellipse"\ncenter = [{big}, 0.0]\naxes = [1.0, 1.0]\n')
        refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="p.toml")
        text = SCENARIO.read_text().replace("speed = 1.0 ", f"speed = {big} ", 1)
        refused(capsys, "pickplace", scenario_file(tmp_path, text), needle="scenario.toml")


def test_huge_initial_speed_refused_at_input(tmp_path, capsys):
    line = refused(capsys, "simulate", design(tmp_path, omega="[1e300, 0, 0]"), "--fourier", X)
    assert "initial.omega (link 1)" in line and "at most 1e+06" in line


def test_expression_and_svg_numbers_out_of_range(tmp_path, capsys):
    p = tmp_path / "e.toml"
    p.write_text('type = "expression"\nx = "2 + 0.5*cos(u)"\ny = "sin(u)"\nu_range = [0, 1e308]\n')
    refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="u_range")
    s = tmp_path / "s.toml"
    s.write_text('type = "svg"\nd = "M 0 0 A 1e308 1e308 0 0 1 1 1"\n')
    refused(capsys, "maxspeed", D, "--path", s, "--torque-max", "20", needle="radii at most")


# --------------------------------------------------------------------------- types
def test_list_or_table_where_a_string_belongs(tmp_path, capsys):
    d = tmp_path / "u.toml"
    d.write_text(DESIGN.format(m1="0.25", omega="[0.0, 0.0, 0.0]").replace('units = "ft-slug-s"', "units = []"))
    refused(capsys, "simulate", d, "--fourier", X, needle="units")
    p = tmp_path / "t.toml"
    p.write_text('type = ["ellipse"]\ncenter = [2.6, 0]\naxes = [1, 1]\n')
    refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="type")
    text = SCENARIO.read_text().replace('description = "', 'description = {a = 1}\nold = "', 1)
    text = "\n".join(ln for ln in text.splitlines() if not ln.startswith("old = "))
    refused(capsys, "pickplace", scenario_file(tmp_path, text), needle="description")


# --------------------------------------------------------------------------- nesting
def test_deep_nesting_in_every_file_kind(tmp_path, capsys):
    deep = "x = " + "[" * 1000 + "]" * 1000 + "\n"
    refused(capsys, "simulate", design(tmp_path, extra=deep), "--fourier", X, needle="nested")
    p = tmp_path / "p.toml"
    p.write_text('type = "line"\nstart = [2, 0]\nend = [2.5, 0]\n' + deep.replace("x =", "y ="))
    refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="nested")
    refused(capsys, "pickplace", scenario_file(tmp_path, deep + SCENARIO.read_text()), needle="nested")
    j = tmp_path / "r.json"
    j.write_text("[" * 1000 + "]" * 1000)
    refused(capsys, "report", j, "--out", tmp_path / "rep", needle="nested")
    k = tmp_path / "k.toml"
    k.write_text(".".join(["a"] * 20_000) + " = 1\n")
    refused(capsys, "simulate", k, "--fourier", X, needle="dotted")


# --------------------------------------------------------------------------- reads
@pytest.mark.parametrize("dev", ["/dev/zero", "/dev/urandom"])
def test_devices_as_design_table_scenario_csv(dev, tmp_path, capsys):
    refused(capsys, "simulate", dev, "--fourier", X, needle="regular file")
    refused(capsys, "simulate", D, "--torque-table", dev, needle="regular file")
    refused(capsys, "pickplace", dev, needle="regular file")
    p = tmp_path / "c.toml"
    p.write_text(f'type = "csv"\nfile = "{dev}"\n')
    refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="regular file")
    from robopt.paths.dxf import read_dxf
    with pytest.raises(InputError, match="regular file"):
        read_dxf(dev)


def test_named_pipe_is_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "design.toml"
    os.mkfifo(fifo)
    refused(capsys, "simulate", fifo, "--fourier", X, needle="pipe")


def test_csv_field_over_the_csv_module_limit(tmp_path, capsys):
    (tmp_path / "big.csv").write_text('x,y\n"' + "1" * 200_000 + '",1\n2,1\n')
    p = tmp_path / "c.toml"
    p.write_text('type = "csv"\nfile = "big.csv"\n')
    refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="131072")


# --------------------------------------------------------------------------- work
def test_synthesize_starts_and_guess_bounded_at_input(capsys):
    refused(capsys, "synthesize", D, "--path", ELLIPSE, "--starts=100000000", needle="--starts")
    guess = ",".join(["1e308"] * 12)
    refused(capsys, "synthesize", D, "--path", ELLIPSE, "--starts=0", "--no-auto", f"--guess={guess}",
            needle="--guess")


def test_integrator_terminates_on_overflowing_torques():
    # The case that looped for ever: the step size became NaN and never fell below the minimum.
    arm = load_arm(D)
    big = FourierTorque(tuple([1e308] * 12), 3)
    sim, ok = simulate_to_lengths(arm, big, np.linspace(0.0, 4.88, 21), t_max=2.0)
    assert not ok
    with pytest.raises(ConvergenceError, match="non-finite|step"):
        simulate(arm, big, t_end=1.0)


def test_integrator_step_budget_reported():
    arm = thesis_arm()
    with pytest.raises(ConvergenceError, match="did not finish within 5 steps"):
        simulate(arm, FourierTorque(X_THESIS, 3), t_end=1.0, max_steps=5)


# --------------------------------------------------------------------------- non-finite output
def test_huge_bounds_refused_at_input(capsys):
    refused(capsys, "maxspeed", D, "--path", ELLIPSE, "--torque-max", "1e308", "--json", needle="--torque-max")
    refused(capsys, "plan", D, "--path", ELLIPSE, "--speed", "1e308", "--json", needle="--speed")


def test_shared_json_writer_refuses_non_finite(monkeypatch, capsys):
    with pytest.raises(NonFiniteError) as e:
        common.to_json({"peak": {"torque": [1.0, float("inf")]}})
    assert e.value.field == "peak.torque[1]"
    import robopt.cli.report as report_cmd
    monkeypatch.setattr(report_cmd, "run", lambda args: common.emit_json({"v_max": float("nan")}))
    line = refused(capsys, "report", "1", code=1, needle="v_max")
    assert "not finite" in line


def test_report_refuses_json_that_is_no_result(tmp_path, capsys):
    a = tmp_path / "a.json"
    a.write_text('{"a": 1}')
    refused(capsys, "report", a, "--out", tmp_path / "o", needle="robopt result")
    n = tmp_path / "n.json"
    n.write_text('{"t": [0, NaN], "theta_deg": [[0], [Infinity]]}')
    refused(capsys, "report", n, "--out", tmp_path / "o", needle="NaN")
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- store
def _fallback(folder):
    found = sorted(folder.glob("robopt-unsaved-*.json"))
    assert len(found) == 1
    return json.loads(found[0].read_text())


def _simulate_into(capsys, db, *extra):
    return refused(capsys, "simulate", D, "--fourier", X, "--samples", "11", "--store", db, *extra)


def test_damaged_store_keeps_the_result(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    db = tmp_path / "robopt.db"
    db.write_bytes(b"this is not an SQLite file at all " * 100)
    line = _simulate_into(capsys, db)
    assert "damaged" in line and "robopt-unsaved-analysis" in line
    saved = _fallback(tmp_path)
    assert saved["kind"] == "analysis" and len(saved["result"]["t"]) == 11


def test_read_only_store_keeps_the_result(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    db = tmp_path / "robopt.db"
    Store(db).close()
    real = sqlite3.connect
    # Root ignores file modes, so the store is opened read-only the way SQLite does it.
    monkeypatch.setattr(store_mod.sqlite3, "connect",
                        lambda path, **kw: real(f"file:{path}?mode=ro", uri=True, **kw))
    line = _simulate_into(capsys, db)
    assert "read-only" in line
    assert _fallback(tmp_path)["result"]["t"][-1] == pytest.approx(1.0)


def test_locked_store_keeps_the_result(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    db = tmp_path / "robopt.db"
    Store(db).close()
    monkeypatch.setenv("ROBOPT_STORE_TIMEOUT", "0.2")
    holder = sqlite3.connect(db, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        line = _simulate_into(capsys, db)
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    assert "locked" in line and "ROBOPT_STORE_TIMEOUT" in line
    assert _fallback(tmp_path)["kind"] == "analysis"


def test_bad_store_timeout_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROBOPT_STORE_TIMEOUT", "soon")
    refused(capsys, "runs", "list", "--store", tmp_path / "x.db", needle="ROBOPT_STORE_TIMEOUT")


def test_stale_running_run_is_abandoned_on_open(tmp_path):
    db = tmp_path / "robopt.db"
    with Store(db) as s:
        rid = s.start_run("analysis")
        dead = 2 ** 22 + 12345  # above pid_max's default: no such process
        s.conn.execute("UPDATE runs SET pid = ? WHERE id = ?", (dead, rid))
        live = s.start_run("analysis")  # this process: alive, left alone
    with Store(db) as s:
        assert s.abandoned == [rid]
        assert s.get_run(rid)["status"] == "abandoned" and "gone" in s.get_run(rid)["message"]
        assert s.get_run(live)["status"] == "running"


# --------------------------------------------------------------------------- argparse
@pytest.mark.parametrize("argv", [
    ["simulate", D],
    ["simulate", D, "--fourier", X, "--samples", "many"],
    ["simulate", D, "--fourier", X, "--interp", "spline"],
    ["synthesize", D],
    ["maxspeed", D, "--path", ELLIPSE, "--bogus"],
    ["runs", "list", "--limit", "x"],
    ["nonsense"],
])
def test_argparse_refusals_are_one_line(argv, capsys):
    line = refused(capsys, *argv)
    assert line.startswith("robopt") and ": error: " in line and "usage:" not in line


def test_ids_beyond_sqlite_integers_are_refused(tmp_path, capsys):
    db = tmp_path / "robopt.db"
    with Store(db) as s:
        s.start_run("analysis")
        big = 2 ** 63  # one past the largest SQLite INTEGER
        for call in (lambda: s.get_run(big), lambda: s.get_design(big), lambda: s.list_runs(limit=big),
                     lambda: s.start_run("analysis", design_id=big)):
            with pytest.raises(InputError, match="9223372036854775807"):
                call()
    huge = "9" * 20
    refused(capsys, "runs", "show", huge, "--store", db, needle="run id")
    refused(capsys, "runs", "list", "--limit", huge, "--store", db, needle="limit")
    refused(capsys, "report", huge, "--store", db, needle="run id")


@pytest.mark.parametrize("option", ["--speed=1e308", "--payload=1e308", "--noise=1e308", "--noise-dt=1e-320",
                                    "--omega-n=1e308"])
def test_float_options_of_every_command_bounded(option, capsys):
    # found by a sweep of every float option: these reached numpy/scipy as LinAlgError,
    # OverflowError or "cannot convert float NaN to integer"
    name = option.split("=")[0]
    refused(capsys, "playback", D, "--path", LINE, "--speed", "1", option, "--json", needle=name)


def test_simulate_at_only_time_zero(capsys):
    refused(capsys, "simulate", D, "--fourier", X, "--at", "0", needle="time > 0")
