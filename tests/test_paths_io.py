"""TOML path files, CSV and JSON point lists: round trips and error messages."""

import json
import tomllib

import numpy as np
import pytest

from reference import EXAMPLES

from robopt.errors import InputError
from robopt.paths import (
    MAX_FILE_BYTES, MAX_POINTS, Arc, Ellipse, EllipticalArc, ExpressionPath, Line, Polyline, SplinePath,
    dumps_path, load_path, path_from_dict, read_points, save_path, write_points_csv, write_points_json,
)


def write(tmp_path, text, name="path.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.mark.parametrize("name, cls", [
    ("ellipse", Ellipse), ("half-circle", Arc), ("line", Line), ("elliptical-arc", EllipticalArc)])
def test_examples_load(name, cls):
    path = load_path(EXAMPLES / "paths" / f"{name}.toml")
    assert type(path) is cls and path.frame == "absolute" and path.name
    np.testing.assert_allclose(path.start, [3.5, 0.0], atol=1e-15)  # all four start at (3.5, 0)


ROUND_TRIP = [
    Line((3.5, 0), (1.5, 0), frame="web", name="cut"),
    Ellipse((2.65, 0), (0.85, 0.7), rotation_deg=10.0),
    EllipticalArc((1, 0), (2.5, 1), 0, 90),
    Arc((2.6, 0), 0.9, 0, 180),
    Polyline([[0, 0], [1, 0], [1, 1]], closed=True),
    SplinePath([[0, 0], [1, 0.3], [2, 0.1], [3, 1.0]], smoothing=1e-3),
    ExpressionPath("2.65 + 0.85*cos(u)", "0.7*sin(u)", (0, 6.283185307179586)),
]


@pytest.mark.parametrize("path", ROUND_TRIP, ids=lambda p: type(p).__name__)
def test_toml_round_trip(path, tmp_path):
    save_path(path, tmp_path / "p.toml")
    back = load_path(tmp_path / "p.toml")
    assert type(back) is type(path) and back.frame == path.frame and back.name == path.name
    assert back.to_dict() == path.to_dict()
    u = np.linspace(0, 1, 11)
    np.testing.assert_array_equal(back.point(u), path.point(u))


def test_dumps_is_valid_toml():
    assert tomllib.loads(dumps_path(ROUND_TRIP[0]))["frame"] == "web"


@pytest.mark.parametrize("text, field, message", [
    ('type = "ellipse"\ncenter = [2.65, 0.0]\naxes = [0.85, 0.7]\ncolour = "red"\n', "colour", "known field"),
    ('type = "ellipse"\ncenter = [2.65, 0.0]\n', "axes", "required"),
    ('type = "ellipse"\ncenter = [2.65]\naxes = [0.85, 0.7]\n', "center", "exactly 2"),
    ('type = "ellipse"\ncenter = "origin"\naxes = [0.85, 0.7]\n', "center", "list of 2"),
    ('type = "ellipse"\ncenter = [2.65, 0.0]\naxes = [0.85, -0.7]\n', "axes[1]", "> 0"),
    ('type = "ellipse"\ncenter = [2.65, nan]\naxes = [0.85, 0.7]\n', "center[1]", "finite"),
    ('type = "circle"\ncenter = [0, 0]\nradius = 0\n', "radius", "> 0"),
    ('type = "circle"\ncenter = [0, 0]\nradius = inf\n', "radius", "finite"),
    ('type = "circle"\ncenter = [0, 0]\nradius = true\n', "radius", "a number"),
    ('type = "arc"\ncenter = [0, 0]\nradius = 1\nstart_deg = 0\nsweep_deg = 0\n', "sweep_deg", "non-zero"),
    ('type = "arc"\ncenter = [0, 0]\nradius = 1\nstart_deg = 0\n', "sweep_deg", "required"),
    ('type = "spiral"\n', "type", "one of"),
    ('center = [0, 0]\n', "type", "one of"),
    ('type = "line"\nstart = [0, 0]\nend = [1, 0]\nframe = "belt"\n', "frame", "'absolute' or 'web'"),
    ('type = "line"\nstart = [0, 0]\nend = [1, 0]\nname = 3\n', "name", "a string"),
    ('type = "polyline"\npoints = [[0, 0], [1]]\n', "points[1]", "exactly 2"),
    ('type = "polyline"\npoints = [[0, 0]]\n', "points", "at least 2"),
    ('type = "spline"\npoints = [[0, 0], [1, 1], [2, 0]]\nclosed = "yes"\n', "closed", "true or false"),
    ('type = "expression"\nx = "u.__class__"\ny = "u"\n', "x", "attribute access"),
    ('type = "expression"\nx = "u"\ny = "log(u)"\n', "y", "finite values"),
    ('type = "expression"\nx = "u"\ny = "u"\nu_range = [0, 0]\n', "u_range", "different"),
    ('type = "csv"\nfile = "missing.csv"\n', "file", "readable"),
    ('type = "csv"\nfile = "pts.csv"\nscale = -1\n', "scale", "> 0"),
    ('type = "svg"\n', "d", "exactly one"),
    ('type = "svg"\nd = "M 0 0 L 1 1"\nsamples = 1e9\n', "samples", "integer"),
    ('type = "svg"\nd = "M 0 0 L 1 1"\nid = "a"\n', "id", "only with"),
    ('type = "ellipse"\ncenter = [2.65, 0.0\n', "toml", "valid TOML"),
])
def test_toml_errors_name_file_and_field(tmp_path, text, field, message):
    f = write(tmp_path, text)
    with pytest.raises(InputError, match=message) as info:
        load_path(f)
    assert info.value.field == field
    assert info.value.source == str(f) and str(f) in str(info.value)


def test_frame_and_name_recorded(tmp_path):
    f = write(tmp_path, 'type = "line"\nstart = [3.5, 0]\nend = [1.5, 0]\nframe = "web"\nname = "cut 1"\n')
    path = load_path(f)
    assert path.frame == "web" and path.name == "cut 1"


def test_hyphenated_type_accepted():
    path = path_from_dict({"type": "elliptical-arc", "center": [1, 0], "axes": [2.5, 1], "start_deg": 0,
                           "sweep_deg": 90})
    assert isinstance(path, EllipticalArc)


def test_files_can_be_disallowed(tmp_path):
    with pytest.raises(InputError, match="no file references"):
        path_from_dict({"type": "csv", "file": "/etc/passwd"}, source="web request", allow_files=False)


# -- CSV and JSON ---------------------------------------------------------------------
POINTS = np.array([[3.5, 0.0], [3.1, 0.45], [2.65, 0.7], [0.1 + 0.2, -1e-17], [1.8, 0.0]])


@pytest.mark.parametrize("header", [True, False])
def test_csv_round_trip(tmp_path, header):
    write_points_csv(tmp_path / "p.csv", POINTS, header=header)
    np.testing.assert_array_equal(read_points(tmp_path / "p.csv"), POINTS)  # bit for bit


def test_json_round_trip(tmp_path):
    write_points_json(tmp_path / "p.json", POINTS)
    np.testing.assert_array_equal(read_points(tmp_path / "p.json"), POINTS)
    write_points_json(tmp_path / "s.json", polylines=[POINTS[:2], POINTS[2:]])
    np.testing.assert_array_equal(read_points(tmp_path / "s.json"), POINTS)  # strokes joined in order


def test_csv_header_comments_and_column_order(tmp_path):
    f = write(tmp_path, "# sketch 3\ny, x, pen\n\n0.0, 3.5, 1\n0.5, 3.0, 1\n", "p.csv")
    np.testing.assert_array_equal(read_points(f), [[3.5, 0.0], [3.0, 0.5]])


@pytest.mark.parametrize("text, field, message", [
    ("x,y\n1,2\n3\n", "line 3", "two numbers"),
    ("x,y\n1,2\n3,four\n", "line 3", "a number"),
    ("1,2\n3,nan\n", "line 2", "finite"),
    ("a,b\n1,2\n3,4\n", "line 1", "header"),
    ("x,y\n1,2\n", "points", "at least 2"),
])
def test_csv_errors(tmp_path, text, field, message):
    f = write(tmp_path, text, "p.csv")
    with pytest.raises(InputError, match=message) as info:
        read_points(f)
    assert info.value.field == field and info.value.source == str(f)


@pytest.mark.parametrize("data, field", [
    ({"pts": [[0, 0], [1, 1]]}, "json"),
    ({"points": [[0, 0], [1, 1]], "extra": 1}, "json"),
    ({"points": [[0, 0], [1, "a"]]}, "points[1][1]"),
    ({"polylines": []}, "polylines"),
    ([[0, 0]], "points"),
])
def test_json_errors(tmp_path, data, field):
    f = write(tmp_path, json.dumps(data), "p.json")
    with pytest.raises(InputError) as info:
        read_points(f)
    assert info.value.field == field


def test_toml_imports_relative_files(tmp_path):
    write_points_csv(tmp_path / "pts.csv", POINTS)
    write_points_json(tmp_path / "pts.json", polylines=[POINTS[:3], POINTS[3:]])
    (tmp_path / "sub").mkdir()
    for kind in ("csv", "json"):
        f = write(tmp_path / "sub", f'type = "{kind}"\nfile = "../pts.{kind}"\nscale = 2.0\noffset = [1, 0]\n')
        path = load_path(f)
        assert isinstance(path, SplinePath)
        np.testing.assert_allclose(path.start, 2 * POINTS[0] + [1, 0])
        np.testing.assert_allclose(path.end, 2 * POINTS[-1] + [1, 0], atol=1e-15)


def test_point_count_capped(tmp_path):
    f = tmp_path / "big.json"
    f.write_text(json.dumps({"points": [[0, i] for i in range(MAX_POINTS + 1)]}))
    with pytest.raises(InputError, match=f"at most {MAX_POINTS}"):
        read_points(f)


def test_file_size_capped(tmp_path):
    f = tmp_path / "huge.csv"
    f.write_text("x,y\n" + "1.000000,2.000000\n" * (MAX_FILE_BYTES // 18 + 1))
    with pytest.raises(InputError, match="at most"):
        read_points(f)
