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
    # the run is in the project store and has a report with the animation
    from robopt.store import Store
    with Store(out / "robopt.db", create=False) as st:
        runs = st.list_runs()
        assert len(runs) == 1 and runs[0]["status"] == "done"
        assert st.get_run(runs[0]["id"])["result"]["synthesis"]["structural_error"] == syn["structural_error"]
    html = (out / "report" / "report.html").read_text()
    assert "data:image/gif;base64," in html and "http://" not in html and "https://" not in html
