"""``robopt pickplace`` through robopt.cli.main (the subcommand registered here)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import robopt.cli as cli

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "examples" / "pickplace.toml")


@pytest.fixture(autouse=True)
def register(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ["pickplace"])


def run(capsys, *argv):
    code = cli.main(["pickplace", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_keys_and_exit_ok(capsys):
    code, out, err = run(capsys, SCENARIO, "--products", "60", "--seed", "3", "--json",
                         "--search-products", "40")
    assert code == 0, err
    o = json.loads(out)
    for k in ("products", "rejects", "caught", "missed", "missed_reasons", "cycle_time_mean",
              "cycle_time_max", "utilisation", "belt_slowdown_time", "throughput",
              "max_sustained_reject_rate", "units"):
        assert k in o
    assert o["products"] == 60 and o["caught"] + o["missed"] == o["rejects"]


def test_text_and_missed_exit_1(capsys):
    code, out, err = run(capsys, SCENARIO, "--products", "40", "--seed", "1", "--policy", "none",
                         "--reject-probability", "0.6", "--search-products", "0")
    assert code == 1
    assert "missed (window closed)" in out


def test_bad_option_exit_2(capsys):
    code, out, err = run(capsys, SCENARIO, "--products", "0")
    assert code == 2 and "--products" in err


def test_bad_scenario_exit_2(capsys, tmp_path):
    text = Path(SCENARIO).read_text().replace('policy = "slow"', 'policy = "fast"')
    text = text.replace('design = "pickplace-arm.toml"',
                        f'design = "{ROOT / "examples" / "pickplace-arm.toml"}"')
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    code, out, err = run(capsys, str(bad))
    assert code == 2
    assert "bad.toml" in err and "belt.policy" in err and "'fast'" in err and "slow" in err


def test_missing_file_exit_2(capsys, tmp_path):
    code, out, err = run(capsys, str(tmp_path / "nope.toml"))
    assert code == 2 and "nope.toml" in err
