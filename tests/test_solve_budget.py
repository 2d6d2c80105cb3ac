"""Every IPOPT solve has a wall-time budget (issue #17, item 3): $ROBOPT_SOLVE_SECONDS,
default robopt.optimal.DEFAULT_SOLVE_SECONDS; a solve cut by it is not converged and the
command exits 1 in one line, a bad value exits 2."""

import os
import subprocess
import sys

from robopt.optimal import DEFAULT_SOLVE_SECONDS, ipopt_options

CMD = [sys.executable, "-m", "robopt", "plan", "examples/thesis-1984.toml", "--path",
       "examples/paths/ellipse.toml", "--min-time-free", "--torque-max", "20", "--samples", "41"]


def _run(value):
    env = dict(os.environ, ROBOPT_SOLVE_SECONDS=value)
    return subprocess.run(CMD, capture_output=True, text=True, env=env, timeout=300)


def test_default_budget_in_every_preset(monkeypatch):
    monkeypatch.delenv("ROBOPT_SOLVE_SECONDS", raising=False)
    for preset in ("shared", "epigraph", "nodes"):
        assert ipopt_options(preset)["max_wall_time"] == DEFAULT_SOLVE_SECONDS


def test_budget_stops_the_solve_with_exit_1():
    r = _run("1e-4")
    assert r.returncode == 1, r.stderr
    assert "WallTime" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_bad_budget_exit_2():
    r = _run("soon")
    assert r.returncode == 2 and "ROBOPT_SOLVE_SECONDS" in r.stderr
    assert "Traceback" not in r.stderr
