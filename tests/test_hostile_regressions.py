"""Regression tests for the failures the independent hostile-input probe found (issue #17,
bench/probe_hostile.py): each case is replayed through the real CLI in-process (or the loader
it reaches) and must end with exit 2 (bad input) or 1 (infeasible / budget used up) and ONE line
on stderr naming the field, the value and what is allowed — never a traceback or a hang.
Each test names the probe case it pins.
"""

import copy
import tomllib

import numpy as np
import pytest

from robopt.errors import ConvergenceError, InfeasibleError, InputError, one_line
from robopt.paths import path_from_dict
from robopt.study.spec import study_from_dict
from robopt.validate import MAX_INT, string

from reference import EXAMPLES
from test_hostile import cli, refused

D = str(EXAMPLES / "thesis-1984.toml")
HALF = str(EXAMPLES / "paths" / "half-circle.toml")
STUDY = tomllib.loads((EXAMPLES / "study.toml").read_text())


# --------------------------------------------------------------------------- study files
def study(change):
    data = copy.deepcopy(STUDY)
    change(data)
    return lambda: study_from_dict(data, str(EXAMPLES / "study.toml"), EXAMPLES)


@pytest.mark.parametrize("name, change, field, needle", [
    # a list or table where a name belongs: was TypeError (unhashable type) from a dict lookup
    ("objective a list", lambda d: d.update(objectives=[["vmax_tool"]]), "objectives", "must be one of"),
    ("objective a table", lambda d: d.update(objectives=[{}]), "objectives", "must be one of"),
    ("motor choice a list", lambda d: d["variable"][3].update(choices=[["S-10"]]), "variable[3].choices",
     "a catalogue motor"),
    ("motors.choice lists", lambda d: d.update(motors={"choice": [[1], [2], [3]]}), "motors.choice",
     "a catalogue motor"),
    ("repeated motor", lambda d: d["variable"][3].update(choices=["S-10", "S-10"]), "variable[3].choices",
     "must not repeat"),
    # numbers beyond the design file's limits (robopt.model.LIMITS) or the global 1e15: were accepted
    ("length 1e300", lambda d: d["variable"][0].update(max=1e300), "variable[0].max", "at most 1e+15"),
    ("length 1e7", lambda d: d["variable"][0].update(max=1e7), "variable[0].max", "<= 1e+06"),
    ("length values 1e300", lambda d: (d["variable"][0].pop("min"), d["variable"][0].pop("max"),
                                       d["variable"][0].update(values=[1.5, 2e6])), "variable[0].values",
     "<= 1e+06"),
    ("repeated values", lambda d: (d["variable"][0].pop("min"), d["variable"][0].pop("max"),
                                   d["variable"][0].update(values=[1.5, 1.5])), "variable[0].values",
     "must not repeat"),
    ("hold 1e300 deg", lambda d: d["job"].update(hold_deg=1e300), "job.hold_deg", "1e+15"),
    ("hold 1e6 deg", lambda d: d["job"].update(hold_deg=1e6), "job.hold_deg", "at most 100000"),
    ("gear 1e300", lambda d: d.update(motors={"gear": 1e300}), "motors.gear", "1e+15"),
    ("tool mass 1e300", lambda d: d.update(link_model={"kind": "given", "tool_mass": 1e300}),
     "link_model.tool_mass", "1e+15"),
    # wrong types that were accepted
    ("description a table", lambda d: d.update(description={"a": 1}), "description", "must be a string"),
    ("job name a table", lambda d: d["job"].update(name={"a": 1}), "job.name", "must be a string"),
    ("elbow 1.0", lambda d: d["job"].update(elbow=1.0), "job.elbow", "1 or -1"),
])
def test_study_file_values_refused_by_name(name, change, field, needle):
    with pytest.raises(InputError) as info:
        study(change)()
    assert info.value.field.startswith(field), (name, info.value.field)
    assert needle in str(info.value) and "\n" not in str(info.value), (name, str(info.value))


def test_study_file_still_loads():
    """The checks above refuse only the bad values: the example study loads unchanged."""
    s = study(lambda d: None)()
    assert [v.name for v in s.variables] == ["link[0].length", "link[1].length", "link[2].length", "motor"]
    assert s.jobs[0].hold == (0.0,)


def test_study_out_is_checked_before_any_evaluation(tmp_path, capsys):
    # probe "study out file": --out naming a file used to evaluate all 81 designs, then fail
    line = refused(capsys, "study", EXAMPLES / "study.toml", "--out", D, "--store", tmp_path / "s.db",
                   "--workers", "1", needle="--out")
    assert "must be a folder" in line
    assert not (tmp_path / "s.db.studies").exists()  # nothing was evaluated


def test_study_workers_bounded(tmp_path, capsys):
    refused(capsys, "study", EXAMPLES / "study.toml", "--workers", "65", "--store", tmp_path / "s.db",
            needle="from 1 to 64")


# --------------------------------------------------------------------------- torque tables
@pytest.mark.parametrize("value, needle", [("nan", "finite"), ("1e308", "at most 1e+15"), ("inf", "finite")])
def test_torque_table_numbers_finite_and_bounded(tmp_path, capsys, value, needle):
    # probe "torque table tt_inf": a 1e308 torque was a ValueError traceback from the spline
    f = tmp_path / "t.csv"
    f.write_text(f"t,T12,T23,T34\n0,1,1,1\n0.1,{value},1,1\n0.2,1,1,1\n")
    line = refused(capsys, "simulate", D, "--torque-table", f, needle="line 3 column 2 (T12)")
    assert needle in line


# --------------------------------------------------------------------------- DXF
def _dxf(tmp_path, entities, units=None):
    (tmp_path / "d.dxf").write_text("  0\nSECTION\n  2\nENTITIES\n" + entities + "  0\nENDSEC\n  0\nEOF\n")
    spec = {"type": "dxf", "file": "d.dxf", "scale": 0.01, "offset": [2.0, 0.0]}
    if units is not None:
        spec["units"] = units
    return lambda: path_from_dict(spec, source=str(tmp_path / "p.toml"), base_dir=tmp_path)


def _line(x1, y1, x2, y2):
    return f"  0\nLINE\n  8\n0\n 10\n{x1}\n 20\n{y1}\n 30\n0\n 11\n{x2}\n 21\n{y2}\n 31\n0\n"


@pytest.mark.parametrize("entities, needle", [
    (_line(0, 0, 1e300, 1e300), "x = 1e+300: must be a number of magnitude at most 1e+15"),
    (_line(0, 0, "nan", 0), "x = nan: must be a finite number"),
    ("  0\nARC\n  8\n0\n 10\n0\n 20\n0\n 30\n0\n 40\n1e300\n 50\n0\n 51\n90\n", "radius = 1e+300"),
])
def test_dxf_numbers_finite_and_bounded(tmp_path, entities, needle):
    # probe "path dxf_huge": a line to (1e300, 1e300) was a ValueError traceback (maxspeed)
    with pytest.raises(InputError, match="LINE|ARC") as info:
        _dxf(tmp_path, entities)()
    assert needle in str(info.value) and info.value.field == "entity"


def test_dxf_units_a_list(tmp_path):
    with pytest.raises(InputError, match="must be one of 'in', 'ft'") as info:
        _dxf(tmp_path, _line(0, 0, 100, 0), units=["ft"])()
    assert info.value.field == "units"


def test_dxf_parser_message_is_one_line(tmp_path):
    # found by test_fuzz_formats.test_dxf_text: ezdxf's message quotes the broken line
    (tmp_path / "d.dxf").write_text("  0\nSECTION\n0  2\nENTITIES\n  0\nENDSEC\n  0\nEOF\n")
    spec = {"type": "dxf", "file": "d.dxf"}
    with pytest.raises(InputError, match="a valid DXF file") as info:
        path_from_dict(spec, source=str(tmp_path / "p.toml"), base_dir=tmp_path)
    assert "\n" not in str(info.value)


# --------------------------------------------------------------------------- SVG
def test_svg_spline_of_huge_coordinates_without_overflow():
    # found by test_fuzz_formats.test_svg_path_data: 2000 * 1.4e308 overflowed in the sample count
    p = path_from_dict({"type": "svg", "d": "M 0 0 1e308 1e308", "curve": "spline", "scale": 1e-300})
    pts = np.asarray(p.sample(50))
    assert np.all(np.isfinite(pts)) and np.ptp(pts[:, 0]) > 0


def test_imported_path_beyond_range_refused_before_the_arc_length(tmp_path, capsys):
    # SVG path data takes any finite number; 1e308 x scale 0.01 was a ValueError traceback from the
    # arc-length spline (maxspeed): the built path of any path file is checked against 1e15
    p = tmp_path / "p.toml"
    p.write_text('type = "svg"\nd = "M 0 0 L 1e308 0 L 1e308 1e308"\nscale = 0.01\n')
    line = refused(capsys, "maxspeed", D, "--path", p, "--torque-max", "20", needle="p.toml")
    assert "field 'path' = 'points out to 1e+306'" in line and "<= 1e+15" in line


# --------------------------------------------------------------------------- messages
def test_messages_are_one_line_whatever_they_quote(capsys):
    e = InputError("d", "x", "a valid file (line\n  2 is\tbroken)", "p.toml")
    assert str(e) == "p.toml: field 'd' = 'x': a valid file (line 2 is broken)"
    assert one_line("a\n\nb", limit=20) == "a b" and one_line("x" * 50, limit=10) == "xxxxxxx..."


@pytest.mark.parametrize("value", ["a\x01b", "a\x00", "\x7f", "x\ud800"])
def test_strings_without_control_characters(value):
    with pytest.raises(InputError, match="without control characters"):
        string(value, "name", "d.toml")
    assert string("tab\tnewline\n é 😀", "name") == "tab\tnewline\n é 😀"


def test_export_name_and_design_name_with_control_characters(tmp_path, capsys):
    # probe "export name control": a \x01 in the robot name made a URDF no XML parser reads
    refused(capsys, "export", D, "--format", "urdf", "--name", "a\x01b", needle="control characters")
    d = tmp_path / "d.toml"
    d.write_text((EXAMPLES / "thesis-1984.toml").read_text().replace('name = "thesis fig. 19"',
                                                                     'name = "arm\\u0001"'))
    refused(capsys, "export", d, "--format", "urdf", needle="control characters")


# --------------------------------------------------------------------------- bounded work
@pytest.mark.parametrize("option, value, needle", [
    ("--payload", "1e15", "from 0 to 1000"),          # probe: hung over 60 s
    ("--noise", "1e15", "from 0 to 10"),              # probe: hung over 60 s
    ("--omega-n", "1e15", "<= 10000 rad/s"),          # probe: hung over 60 s
    ("--noise-dt", "1e-300", "at most 20000 noise intervals"),  # probe: "Maximum allowed dimension" traceback
    ("--inertia-scale", "1e-9", "from 0.001 to 1000"),
])
def test_playback_model_error_ranges(capsys, option, value, needle):
    line = refused(capsys, "playback", D, "--path", HALF, "--speed", "1", "--samples", "21", option, value,
                   needle="omega_n" if option == "--omega-n" else option)  # omega_n: the older spelling
    assert needle in line


def test_playback_has_an_evaluation_budget():
    from robopt.model import thesis_arm
    from robopt.paths import ArcLengthTable, load_path
    from robopt.planning import path_torques, timed_motion
    from robopt.playback import MAX_EVALUATIONS, playback
    arm = thesis_arm()
    m = timed_motion(arm, ArcLengthTable(load_path(HALF)), 1.0, samples=21)
    T = path_torques(arm, m)
    with pytest.raises(ConvergenceError, match="budget of the playback is used up") as info:
        playback(arm, m.t, m.theta, m.omega, m.alpha, T, controllers=("open",), max_evaluations=200)
    assert "stopped at t = " in str(info.value)
    assert MAX_EVALUATIONS >= 100_000  # a default run needs ~83,000 evaluations (docs/limits.md)


@pytest.mark.parametrize("argv", [
    ["pickplace", str(EXAMPLES / "pickplace.toml"), "--seed", "9" * 30],       # probe: accepted, ran
    ["playback", D, "--path", HALF, "--speed", "1", "--seed", "9" * 400],      # probe: accepted, ran 43 s
    ["synthesize", D, "--path", HALF, "--seed", str(MAX_INT + 1)],             # probe: accepted, ran
    ["runs", "list", "--limit", "1" + "0" * 30],
])
def test_integer_options_at_most_2_63(capsys, argv):
    line = refused(capsys, *argv, needle="2^63 - 1")
    assert "must be an integer of magnitude at most" in line


def test_move_of_zero_length_refused_at_once(capsys):
    # probe "move same point": 24 starts of a degenerate optimisation, over 60 s
    refused(capsys, "move", D, "--from", "2,0", "--to", "2,0", "--torque-max", "20",
            needle="must differ from --from")


def test_pickplace_exit_1_says_why(capsys):
    # probe "pickplace belt-speed 1e-300": exit 1 with nothing on stderr
    code, out, err = cli(capsys, "pickplace", EXAMPLES / "pickplace.toml", "--products", "5",
                         "--search-products", "0", "--belt-speed", "1e-9")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 1 and len(lines) == 1 and "rejects missed (" in lines[0], err


def test_cli_prints_a_multi_line_failure_as_one_line(monkeypatch, capsys):
    from robopt.cli import simulate as sim_cmd

    def failing(args):
        raise InfeasibleError("first line\nsecond line")
    monkeypatch.setattr(sim_cmd, "run", failing)
    code, out, err = cli(capsys, "simulate", D, "--fourier", "1,1,1")
    assert code == 1 and err == "robopt simulate: first line second line\n"


def test_no_command_is_one_line_on_stderr(capsys):
    # probe "no command": exit 2 with the help on stdout and nothing on stderr
    code, out, err = cli(capsys)
    assert code == 2 and "usage: robopt" in out
    assert err.count("\n") == 1 and "a command is required" in err and "study" in err
