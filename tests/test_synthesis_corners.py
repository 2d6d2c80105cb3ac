"""Default synthesis on paths with many corners (issue #12, corners12):
tests/suites/synthesis_corners.py (stars, polygons, a zig-zag, a cross, a square
wave, SVG paths mixing arcs and lines), a representative subset here (the whole
suite: bench/bench_synthesis_suite.py --corners); the high-order sweep from the
smooth stand-in; the warning when a converged result is above 1e-3 ft^2.

Every accepted result is checked by the independent re-simulation of
tests/suites/synthesis_paths.resimulated_error (robopt.simulate on 40001 equal
time steps, chord lengths, linear interpolation).
"""

import json

import numpy as np
import pytest

from robopt.cli import main
from robopt.model import arm_to_dict, thesis_arm
from robopt.paths import ArcLengthTable, Ellipse, Polyline, dumps_path
from robopt.synthesis import (ACCEPT_FT2, CORNER_MAX_TERMS, MAX_TERMS, SWEEP_CORNERS, SWEEP_ORDERS,
                              synthesize)
from robopt.synthesis_starts import path_corners

from suites.synthesis_corners import CORNERS, FAST_CORNERS, regular_polygon
from suites.synthesis_paths import (ACCEPT, assert_resimulation_agrees, default_synthesis_accepted,
                                    resimulated_error)

BY_NAME = {name: (path, arm) for name, path, arm in CORNERS}


def _signed_area(points):
    x, y = np.asarray(points).T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_corner_suite_is_varied_and_inside_the_workspace():
    assert len(CORNERS) >= 8 and set(FAST_CORNERS) <= set(BY_NAME)
    names = " ".join(BY_NAME)
    for word in ("10-vertex concave star", "{7/3}", "{5/2}", "octagon", "dodecagon", "zig-zag 10 teeth",
                 "cross outline (12 corners)", "square wave", "SVG", "clockwise"):
        assert word in names, word
    counts, areas, opened = [], [], 0
    for name, path, arm in CORNERS:
        table = ArcLengthTable(path)
        pts = table.equal_arc(400)[0]
        r = np.hypot(*pts.T)
        assert r.max() < arm.reach and r.min() > 0.5, name  # inside the fig. 19 arm's annulus
        counts.append(path_corners(table).size)
        if np.hypot(*(pts[0] - pts[-1])) > 1e-9:
            opened += 1
        else:
            areas.append(_signed_area(pts[:-1]))
    # many corners (the polylines' interior vertices, the SVG paths' sharp joins)
    assert sum(c >= 6 for c in counts) >= 6 and max(counts) >= 11
    assert opened >= 3 and any(a < 0 for a in areas) and any(a > 0 for a in areas)
    # sizes and places varied: path lengths 2.2 .. 5.5 ft, centres spread across the workspace
    lengths = [ArcLengthTable(p).total for _, p, _ in CORNERS]
    assert min(lengths) < 2.5 and max(lengths) > 5.0
    centres = np.array([ArcLengthTable(p).equal_arc(100)[0].mean(axis=0) for _, p, _ in CORNERS])
    assert np.ptp(centres[:, 0]) > 0.8 and np.ptp(centres[:, 1]) > 1.2


@pytest.mark.parametrize("name", FAST_CORNERS)
def test_default_synthesis_meets_the_acceptance_on_paths_with_many_corners(name):
    path, arm = BY_NAME[name]
    r, e, g = default_synthesis_accepted(arm, path)
    assert_resimulation_agrees(r, e, g)
    assert not r.warnings  # at or below the bar: nothing to warn about
    if name == "10-vertex concave star":
        # 9 interior corners, missed up to K = 3: in strokes (one model each, before the sweep)
        assert r.pieces and len(r.pieces) == 10 and r.x is None
        # one model only (--no-strokes): the order passes MAX_TERMS via the sweep from the stand-in
        # (with twice the default search: on a machine 1.4-1.8 x slower than the first the
        # sweep's K = 8 missed in its 10 s, and its K = 10 met the bar at 18.7 s of 20)
        one = synthesize(arm, path, strokes=False, time_limit=20.0)
        phases = {t["phase"] for t in one.terms_tried}
        assert "corner sweep" in phases and one.terms > MAX_TERMS and not one.pieces
        assert all(t["K"] <= CORNER_MAX_TERMS for t in one.terms_tried)
        assert one.converged and resimulated_error(one, path, 20)[0] <= ACCEPT


def test_a_smooth_path_keeps_the_old_order_range_and_no_sweep():
    r = synthesize(thesis_arm(), Ellipse(center=(2.2, 0.4), axes=(0.45, 0.8)))
    assert r.converged and r.terms <= MAX_TERMS
    assert all(t["phase"] != "corner sweep" for t in r.terms_tried)


def test_max_terms_caps_the_corner_sweep():
    # the 10-vertex star (9 interior corners >= SWEEP_CORNERS) with --max-terms 6: the
    # sweep runs after K = 3 but tries only its orders <= 6 (of 8, 10, 6, 9, 7: just 6)
    path, arm = BY_NAME["10-vertex concave star"]
    assert path_corners(ArcLengthTable(path)).size >= SWEEP_CORNERS
    # (10 s: at 6 s a machine 1.4 x slower than the first had not finished K = 3)
    r = synthesize(arm, path, max_terms=6, time_limit=10.0, strokes=False)
    sweep = [t["K"] for t in r.terms_tried if t["phase"] == "corner sweep"]
    assert sweep == [6] and [k for k in SWEEP_ORDERS if k <= 6] == [6]
    assert all(t["K"] <= 6 for t in r.terms_tried)


def test_a_converged_result_above_the_bar_says_so(tmp_path):
    # K = 1 on the octagon: the rms point error is ~0.013 ft (F ~ 3.6e-3 ft^2 over 21
    # points), inside a 0.2 x segment tolerance (0.024 ft) but above 1e-3 ft^2: exit 0,
    # and the message and JSON carry a warning naming F and the bar
    path = Polyline(regular_polygon((2.0, -0.6), 0.4, 8, start_deg=22.5), closed=True)
    r = synthesize(thesis_arm(), path, terms=1, tolerance=0.2)
    assert r.converged and r.structural_error > ACCEPT_FT2 == ACCEPT
    assert len(r.warnings) == 1 and f"F = {r.structural_error:.4g} ft^2" in r.warnings[0]
    assert "0.001 ft^2" in r.warnings[0] and r.message.startswith("converged; warning:")
    assert r.to_dict()["warnings"] == r.warnings
    # below the bar: no warning (the thesis's own K = 1 ellipse from the design's start)
    ok = synthesize(thesis_arm(), Ellipse(center=(2.2, 0.4), axes=(0.45, 0.8)), terms=1)
    assert ok.converged and ok.structural_error <= ACCEPT and ok.warnings == []
    assert ok.message == "converged"


def test_cli_json_reports_the_warning_and_exit_0(tmp_path, capsys):
    design, pfile = tmp_path / "d.toml", tmp_path / "p.toml"
    import tomli_w
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm())))
    pfile.write_text(dumps_path(Ellipse(center=(2.2, 0.4), axes=(0.45, 0.8))))
    rc = main(["synthesize", str(design), "--path", str(pfile), "--terms", "1", "--json", "--quiet"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["warnings"] == [] and data["structural_error"] <= ACCEPT


def test_without_stand_in_motions_the_sweep_is_skipped(monkeypatch):
    # the sweep starts from the smooth stand-in motions only: when there are none (the
    # spline through the points out of reach, say) it is skipped and the orders climb as
    # before, with no "no starting design" error
    import robopt.synthesis_starts as starts
    monkeypatch.setattr(starts, "stand_in_motions", lambda *a, **k: [])
    path, arm = BY_NAME["10-vertex concave star"]
    # (10 s: at 5 s a machine 1.4 x slower than the first reached K = 3 only, at 8 s K = 4)
    r = synthesize(arm, path, time_limit=10.0, strokes=False)
    assert r.terms_tried and all(t["phase"] != "corner sweep" for t in r.terms_tried)
    assert max(t["K"] for t in r.terms_tried) > 3 and np.isfinite(r.structural_error)


def test_many_corners_on_a_two_link_arm():
    # two links: the stand-in is the pair's closed form (synthesis_starts.held_sets(2)),
    # so the sweep runs there too; the result is re-generated from its design
    from robopt.model import Arm, Link
    arm = Arm(links=(Link(length=1.5, mass=0.5, inertia=0.1, cg=0.75),
                     Link(length=1.2, mass=0.3, inertia=0.05, cg=0.6)), units="ft-slug-s")
    path = Polyline(regular_polygon((1.8, 0.3), 0.3, 8), closed=True)
    r = synthesize(arm, path, time_limit=3.0, strokes=False)
    assert r.terms_tried and np.isfinite(r.structural_error)
    assert r.x.size == 2 * (1 + 3 * r.terms)


@pytest.mark.parametrize("value", ["0", "11", "-3"])
def test_cli_max_terms_out_of_range_is_one_line_exit_2(tmp_path, capsys, value):
    import tomli_w
    design, pfile = tmp_path / "d.toml", tmp_path / "p.toml"
    design.write_text(tomli_w.dumps(arm_to_dict(thesis_arm())))
    pfile.write_text(dumps_path(BY_NAME["octagon"][0]))
    rc = main(["synthesize", str(design), "--path", str(pfile), "--max-terms", value, "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "max_terms" in err and value in err and "[1, 10]" in err
