"""robopt simulate: JSON keys, files written, exit codes, no traceback."""

import json
import subprocess
import sys

import numpy as np
import pytest

from robopt.cli import main

from reference import EXAMPLES, X_THESIS

X = ",".join(str(v) for v in X_THESIS)
DESIGN = str(EXAMPLES / "thesis-1984.toml")


def test_json_has_the_documented_series(capsys):
    assert main(["simulate", DESIGN, "--fourier", X, "--t-end", "0.3567", "--samples", "5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("t", "theta_deg", "omega", "alpha", "ee", "ee_rel", "torque", "pin_force"):
        assert key in data
    assert np.shape(data["torque"]) == (5, 3) and np.shape(data["ee"]) == (5, 2)
    assert np.shape(data["pin_force"]) == (5, 3, 2)
    assert data["ee"][0] == pytest.approx([3.503, 0.0])
    assert data["torque"][0] == pytest.approx([4.15 + 10.33, 8.08 + 12.51, 6.68 + 5.09])


def test_at_times_and_output_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", DESIGN, "--fourier", X, "--at", "0,0.1,0.2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "T O R Q U E" in text and "M(1)= .250E+00 (SLUG)" in text
    data = json.loads((out / "OUTPUT.json").read_text())
    assert data["t"] == [0.0, 0.1, 0.2]
    lines = (out / "OUTPUT.csv").read_text().splitlines()
    assert lines[0].startswith("t,theta2_deg,theta3_deg,theta4_deg") and len(lines) == 4
    assert "PEAK PIN FORCE" in (out / "OUTPUT.txt").read_text()


def test_tabulated_torques_from_csv(tmp_path, capsys):
    table = tmp_path / "torque.csv"
    table.write_text("t,T12,T23,T34\n0,1,0,0\n0.5,1,0,0\n")
    assert main(["simulate", DESIGN, "--torque-table", str(table), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["t"][-1] == 0.5 and data["torque"][-1] == [1.0, 0.0, 0.0]


@pytest.mark.parametrize("args, needle", [
    (["--fourier", "1,2"], "fourier"),
    (["--fourier", X, "--at", "-1,2"], "at"),
    (["--fourier", X, "--t-end", "nan"], "t_end"),
    (["--fourier", "1,2,x"], "--fourier"),
    (["--fourier", X, "--rtol", "0"], "rtol"),
])
def test_bad_options_exit_2_with_a_message(capsys, args, needle):
    assert main(["simulate", DESIGN, *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_bad_design_file_exit_2_in_a_real_process(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('units = "ft-slug-s"\n[[link]]\nlength = 1\nmass = -1\ninertia = 1\ncg = 0.5\n'
                   '[[link]]\nlength = 1\nmass = 1\ninertia = 1\ncg = 0.5\n')
    r = subprocess.run([sys.executable, "-m", "robopt", "simulate", str(bad), "--fourier", "0,0,0,0,0,0,0,0"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "link 1.mass" in r.stderr and "-1" in r.stderr and "> 0" in r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_negative_values_after_options(capsys):
    # Values may start with '-': both spellings work.
    assert main(["simulate", DESIGN, "--fourier", "-1,0,0,0,0,0,0,0,0,0,0,0", "--t-end", "0.1",
                 "--samples", "2", "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    assert main(["simulate", DESIGN, "--fourier=-1,0,0,0,0,0,0,0,0,0,0,0", "--t-end=0.1",
                 "--samples=2", "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert a["torque"] == b["torque"] and a["torque"][0] == [-1.0, 0.0, 0.0]


def test_printout_numbers_links_from_one(tmp_path, capsys):
    # One naming (docs/output.md): links 1..n in the printout as in ik and the tables.
    # The thesis design with initial angles of our own (10, -20, 30 deg), read back.
    text = (EXAMPLES / "thesis-1984.toml").read_text()
    assert "theta_deg = [0.0, 0.0, 0.0]" in text
    design = tmp_path / "d.toml"
    design.write_text(text.replace("theta_deg = [0.0, 0.0, 0.0]", "theta_deg = [10.0, -20.0, 30.0]"))
    assert main(["simulate", str(design), "--fourier", ",".join(["0"] * 12), "--t-end", "0.01",
                 "--samples", "2"]) == 0
    out = capsys.readouterr().out
    for i, th in enumerate((10.0, -20.0, 30.0)):
        line = next(x for x in out.splitlines() if x.startswith(f" THETA({i + 1})="))
        assert float(line.split("=")[1].split()[0]) == pytest.approx(th, rel=1e-3)  # 3 digits printed
    assert " THETA(4)=" not in out
    assert "T12" in out and "T34" in out
