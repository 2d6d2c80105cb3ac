"""The feasible constant-speed window on a moving web (issue #11, item 4).

On a web moving at v0 a path is feasible at constant speed V only inside a window:
too slow and the fabric carries the path out of reach during the lap, too fast and a
torque bound is exceeded.  Each end is checked independently here with
robopt.planning.timed_motion and path_torques just inside and just outside.
"""

import numpy as np
import pytest

from robopt.errors import InfeasibleError
from robopt.model import thesis_arm
from robopt.paths import Ellipse
from robopt.planning import EmptyWindowError, max_speed, path_torques, timed_motion

TMAX = 20.0


@pytest.fixture(scope="module")
def arm():
    return thesis_arm()


def _feasible(arm, path, V, v0):
    try:
        m = timed_motion(arm, path, V, samples=4001, web_speed=v0)
    except InfeasibleError:
        return False, "reach"
    return bool(np.abs(path_torques(arm, m)).max() <= TMAX * (1 + 5e-3)), "torque"


def test_issue_case_is_an_empty_window_with_reasons(arm):
    """The thesis ellipse on a web at 0.2 ft/s: its right end (3.5, 0) is at the edge of
    the tool-held reach, so the fabric carries it out at any speed — said so, never a
    speed of 1e-18."""
    path = Ellipse((2.65, 0.0), (0.85, 0.7), frame="web")
    with pytest.raises(EmptyWindowError, match="reach at every speed") as exc:
        max_speed(arm, path, torque_max=TMAX, web_speed=0.2)
    assert exc.value.limits["low"]["kind"] == "reach"
    assert "e-18" not in str(exc.value)


def test_window_ends_checked_independently(arm):
    path = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    r = max_speed(arm, path, torque_max=TMAX, web_speed=0.2)
    lo, hi = r.window
    assert r.v_max == hi and lo < hi
    assert r.peak_ratio <= 1.005
    assert _feasible(arm, path, hi * 0.999, 0.2)[0]
    assert not _feasible(arm, path, hi * 1.01, 0.2)[0]
    assert _feasible(arm, path, lo * 1.001, 0.2)[0]
    assert not _feasible(arm, path, lo * 0.99, 0.2)[0]
    d = r.to_dict()
    assert d["window"] == [lo, hi]
    assert d["window_limits"]["high"]["kind"] == "torque"
    assert d["window_limits"]["high"]["motor"] == "T12"


def test_narrow_window_found(arm):
    """At 0.5 ft/s the window is under 1 % wide: the coarse probes (19 % apart) miss it,
    the fine probe of the gap between 'reach' and 'torque' finds it."""
    path = Ellipse((2.5, 0.0), (0.85, 0.7), frame="web")
    r = max_speed(arm, path, torque_max=TMAX, web_speed=0.5)
    lo, hi = r.window
    assert (hi - lo) / hi < 0.02
    mid = 0.5 * (lo + hi)
    assert _feasible(arm, path, mid, 0.5)[0]


def test_web_at_rest_has_no_window(arm):
    path = Ellipse((2.65, 0.0), (0.85, 0.7))
    r = max_speed(arm, path, torque_max=TMAX)
    assert r.window is None and r.to_dict()["window"] is None
