"""robopt demo: the whole cycle on the thesis example writes a complete OUTPUT."""

import json

from robopt.cli import main


def test_demo_writes_output_with_thesis_level_error(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert str(out / "OUTPUT.txt") in text  # says where the results are
    data = json.loads((out / "OUTPUT.json").read_text())
    syn = data["synthesis"]
    assert syn["converged"] and syn["structural_error"] <= 0.000771  # thesis table 5
    assert len(data["t"]) == 201 and len(data["torque"][0]) == 3
    printed = (out / "OUTPUT.txt").read_text()
    assert "S T R U C T U R A L   E R R O R" in printed and "CPU TIME" in printed
    assert (out / "OUTPUT.csv").read_text().count("\n") == 202
