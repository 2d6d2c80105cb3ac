"""The report's animation of a plan on the moving web draws the desired seam moving with
the fabric (issue #11, item 5), from a real `robopt plan --store` run."""

import re

import numpy as np

from robopt.cli import main
from robopt.report.animation import desired_curve
from robopt.report.content import parts_of
from robopt.store import Store

SEAM = ('name = "seam"\ntype = "ellipse"\ncenter = [2.5, 0.0]\naxes = [0.85, 0.7]\n'
        'frame = "web"\n')


def test_web_plan_report_draws_the_seam_on_the_fabric(tmp_path, capsys):
    design = tmp_path / "arm.toml"
    design.write_text(re.sub(r"(?m)^speed = 0\.0", "speed = 0.3",
                             open("examples/thesis-1984.toml").read()))
    path = tmp_path / "seam.toml"
    path.write_text(SEAM)
    db = tmp_path / "s.db"
    assert main(["plan", str(design), "--path", str(path), "--time-optimal", "--torque-max",
                 "20", "--samples", "41", "--store", str(db)]) == 0
    rec = Store(db).get_run(1)
    parts = parts_of(rec)
    pts, moves = desired_curve(parts.path)
    assert moves  # drawn on the web: it moves with the fabric in the animation
    f = ((pts[:, 0] - 2.5) / 0.85) ** 2 + (pts[:, 1] / 0.7) ** 2
    assert np.abs(f - 1).max() < 1e-9
    out = tmp_path / "rep"
    assert main(["report", "1", "--store", str(db), "--out", str(out), "--no-mp4"]) == 0
    assert (out / "animation.gif").stat().st_size > 0
