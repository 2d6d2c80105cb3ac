"""Default synthesis on a two-link arm (no redundancy): the exact-motion starts come from
the pair's closed form on the initial branch (synthesis_starts.resolved_motions with
held_sets(2) = {"two-link": ()}); before, a two-link arm had only the thesis pattern and
random starts, and a figure eight exited 1 after 15 s at F = 3.3 ft^2."""

import numpy as np
import pytest

from robopt.model import Arm, Link
from robopt.paths import ArcLengthTable, Ellipse, ExpressionPath
from robopt.synthesis_starts import held_sets, resolved_motions
from suites.synthesis_paths import default_synthesis_accepted

TWO = Arm(links=(Link(length=1.6, mass=0.3, inertia=0.1, cg=0.8),
                 Link(length=1.4, mass=0.25, inertia=0.08, cg=0.7)), units="ft-slug-s",
          name="two-link")
EIGHT = ExpressionPath("2.0+0.4*sin(u)", "0.1+0.2*sin(2*u)", u_range=(0, 2 * np.pi))


def test_two_links_hold_nothing():
    assert held_sets(2) == {"two-link": ()}


def test_two_link_exact_motion_traces_the_path():
    from robopt.synthesis import start_on_path
    from robopt.kinematics import end_effector
    table = ArcLengthTable(EIGHT)
    arm, _ = start_on_path(TWO, table.point_at_s(np.array([0.0]))[0])
    (label, t, T), = resolved_motions(arm, EIGHT, table)[:1]
    assert "two links" in label and np.all(np.isfinite(T)) and t[0] == 0.0
    # the motion the torques belong to rests at both ends (rest to rest, no corners)
    from robopt.synthesis_starts import stop_timing
    _, s, sd, _ = stop_timing(table.total, [], t[-1], samples=t.size)
    assert abs(sd[0]) < 1e-12 and abs(sd[-1]) < 1e-9


@pytest.mark.parametrize("path", [EIGHT, Ellipse(center=(2.0, 0.3), axes=(0.4, 0.25))],
                         ids=["figure eight", "ellipse"])
def test_default_synthesis_two_link(path):
    r, e, _ = default_synthesis_accepted(TWO, path)
    assert any("two links" in d["guess"] for d in r.starts)
