"""Bad input on every command: one line naming the problem, exit 2, no traceback, no hang."""

import pytest

from robopt.cli import main

from reference import EXAMPLES, X_THESIS

D = str(EXAMPLES / "thesis-1984.toml")
LINE = str(EXAMPLES / "paths" / "line.toml")
X = ",".join(map(str, X_THESIS))


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "{dir}", "--fourier", X], "cannot be read"),
    (["simulate", D, "--fourier", X, "--out", "/proc/robopt-no/x"], "cannot use"),
    (["simulate", D, "--torque-table", "{bin}"], "UTF-8"),
    (["synthesize", D, "--path", LINE, "--segments", "4"], "segments"),
    (["synthesize", D, "--path", LINE, "--seed", "-1"], "seed"),
    (["synthesize", D, "--path", LINE, "--starts", "-1"], "starts"),
    (["synthesize", D, "--path", LINE, "--speed-weight", "-1"], "speed_weight"),
    (["synthesize", D, "--path", LINE, "--torque-max", "0,0,0"], "torque-max"),
    (["synthesize", D, "--path", LINE, "--torque-max=-5,20,20"], "torque-max"),
    (["playback", D, "--path", LINE, "--speed", "5", "--omega-n", "nan"], "omega_n"),
    (["playback", D, "--path", LINE, "--speed", "5", "--omega-n", "-5"], "omega_n"),
    (["playback", D, "--path", LINE, "--speed", "5", "--controllers="], "controller"),
    (["playback", D, "--path", LINE, "--speed", "5", "--seed", "-1"], "seed"),
    (["maxspeed", "{dir}", "--path", LINE, "--torque-max", "20"], "cannot be read"),
    (["pickplace", "{dir}"], "cannot be read"),
    (["ik", "{dir}", "--target", "2.5,0"], "cannot be read"),
])
def test_bad_input_exits_2_with_a_message(argv, needle, tmp_path, capsys):
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    argv = [a.replace("{dir}", str(tmp_path)).replace("{bin}", str(binary)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
